"""blender/preview.py: a Workbench MP4 of the scene, its render settings restored."""

import pytest

bpy = pytest.importorskip("bpy")

from lifefish_addon.blender import preview  # noqa: E402


def _settings(scene) -> dict:
    render = scene.render
    values = {
        "engine": render.engine, "resolution": (render.resolution_x, render.resolution_y),
        "percentage": render.resolution_percentage, "filepath": render.filepath,
        "extension": render.use_file_extension, "fps_base": render.fps_base,
        "format": render.image_settings.file_format, "container": render.ffmpeg.format,
        "codec": render.ffmpeg.codec, "frame_step": scene.frame_step,
    }
    if hasattr(render.image_settings, "media_type"):
        values["media_type"] = render.image_settings.media_type
    return values


@pytest.fixture
def scene():
    """A cube moving past a camera, frames 1-6."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    mesh = bpy.data.meshes.new("Cube")
    mesh.from_pydata([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], [],
                     [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
                      (1, 5, 7, 3)])
    cube = bpy.data.objects.new("Cube", mesh)
    scene.collection.objects.link(cube)
    for frame, x in ((1, -2.0), (6, 2.0)):
        cube.location = (x, 0.0, 0.0)
        cube.keyframe_insert("location", frame=frame)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = (0.0, -10.0, 4.0)
    camera.rotation_euler = (1.19, 0.0, 0.0)
    scene.camera = camera
    scene.frame_start, scene.frame_end = 1, 6
    scene.render.resolution_x, scene.render.resolution_y = 1000, 500
    scene.render.filepath = "//frames/"
    return scene


def test_preview_writes_an_mp4_and_restores_the_render_settings(scene, tmp_path):
    before = _settings(scene)
    written = preview.render_preview(scene, tmp_path / "preview.mp4", resolution=(160, 90),
                                     frame_step=2)
    assert written == (tmp_path / "preview.mp4").resolve()
    data = written.read_bytes()
    assert len(data) > 500 and data[4:8] == b"ftyp"
    assert _settings(scene) == before
    assert [path.name for path in tmp_path.iterdir()] == ["preview.mp4"]


def test_preview_without_camera_is_refused(scene, tmp_path):
    scene.camera = None
    with pytest.raises(ValueError, match="no camera"):
        preview.render_preview(scene, tmp_path / "preview.mp4")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("resolution, frame_step", [((161, 90), 1), ((0, 90), 1),
                                                    ((160, 90), 0)])
def test_preview_bad_arguments_are_refused(scene, tmp_path, resolution, frame_step):
    before = _settings(scene)
    with pytest.raises(ValueError):
        preview.render_preview(scene, tmp_path / "preview.mp4", resolution=resolution,
                               frame_step=frame_step)
    assert _settings(scene) == before
    assert list(tmp_path.iterdir()) == []
