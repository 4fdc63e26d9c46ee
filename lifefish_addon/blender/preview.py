"""A quick preview video of a scene: Workbench engine, small, MP4 (H.264).

Workbench renders on the CPU at about 0.1 s a frame at 480x270, so a preview
of a bake takes seconds to a minute; EEVEE needs a GPU and Cycles is far too
slow for a video. The scene's render settings are restored afterwards.
"""

from __future__ import annotations

import os
from pathlib import Path

import bpy

# (path from the scene, attribute) of every setting the preview changes, in
# the order they are set and restored: a video media type must be chosen
# before its file format (Blender 4.5+), and restored the same way round.
_CHANGED_SETTINGS = (
    ("render", "engine"),
    ("render", "resolution_x"),
    ("render", "resolution_y"),
    ("render", "resolution_percentage"),
    ("render", "filepath"),
    ("render", "use_file_extension"),
    ("render", "fps_base"),
    ("render.image_settings", "media_type"),
    ("render.image_settings", "file_format"),
    ("render.ffmpeg", "format"),
    ("render.ffmpeg", "codec"),
    ("render.ffmpeg", "constant_rate_factor"),
    ("", "frame_step"),
)


def _owner(scene: bpy.types.Scene, path: str):
    owner = scene
    for name in filter(None, path.split(".")):
        owner = getattr(owner, name)
    return owner


def _saved_settings(scene: bpy.types.Scene) -> list[tuple[object, str, object]]:
    """The current value of every setting in _CHANGED_SETTINGS that exists."""
    saved = []
    for path, attribute in _CHANGED_SETTINGS:
        owner = _owner(scene, path)
        if hasattr(owner, attribute):
            saved.append((owner, attribute, getattr(owner, attribute)))
    return saved


def _set_video_output(scene: bpy.types.Scene, filepath: str,
                      resolution: tuple[int, int], frame_step: int) -> None:
    render = scene.render
    render.engine = 'BLENDER_WORKBENCH'
    render.resolution_x, render.resolution_y = resolution
    render.resolution_percentage = 100
    render.filepath = filepath
    render.use_file_extension = False
    # Rendering every frame_step-th frame: stretch each so the video keeps real time.
    render.fps_base = render.fps_base * frame_step
    scene.frame_step = frame_step
    if hasattr(render.image_settings, "media_type"):
        render.image_settings.media_type = 'VIDEO'
    render.image_settings.file_format = 'FFMPEG'
    render.ffmpeg.format = 'MPEG4'
    render.ffmpeg.codec = 'H264'
    render.ffmpeg.constant_rate_factor = 'MEDIUM'


def render_preview(scene: bpy.types.Scene, filepath: str | os.PathLike,
                   resolution: tuple[int, int] = (480, 270),
                   frame_step: int = 1) -> Path:
    """Render the scene's frame range through its camera to an MP4 at ``filepath``.

    ``resolution`` is (width, height) in pixels (even numbers, as H.264 needs);
    ``frame_step`` renders every n-th frame (the video still plays in real time).
    The file appears only once complete (written beside it, then renamed).
    Raises ValueError for a scene without a camera or bad arguments, and
    RuntimeError when this Blender cannot write the video.
    """
    width, height = (int(value) for value in resolution)
    if width <= 0 or height <= 0 or width % 2 or height % 2:
        raise ValueError(
            f"preview: resolution must be two positive even numbers, got {width}x{height}")
    if int(frame_step) < 1:
        raise ValueError(f"preview: frame step must be at least 1, got {frame_step}")
    if scene.camera is None:
        raise ValueError(f"preview: scene '{scene.name}' has no camera")
    if not bpy.app.ffmpeg.supported:
        raise RuntimeError("preview: this Blender build cannot write video (no FFmpeg)")
    target = Path(filepath).resolve()
    partial = target.with_name(target.stem + ".partial" + target.suffix)
    saved = _saved_settings(scene)
    try:
        _set_video_output(scene, str(partial), (width, height), int(frame_step))
        bpy.ops.render.render(animation=True, scene=scene.name)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    finally:
        for owner, attribute, value in saved:
            setattr(owner, attribute, value)
    if not partial.is_file() or partial.stat().st_size == 0:
        partial.unlink(missing_ok=True)
        raise RuntimeError(f"preview: Blender wrote no video to {partial}")
    os.replace(partial, target)
    return target
