"""From a scene's LifeFish settings to a :class:`bake.BakeJob`.

Used by the Bake operator and by the command line's headless ``bake``.
Nothing here changes the scene: problems raise :class:`bake.BakeError`
with one message naming the fish and the problem.
"""

import bpy
import numpy as np
from mathutils import Vector

from ..core import presets
from ..core.parameters import FishParameters, ParameterError
from ..core.tank import Tank
from . import bake, properties

DEFAULT_TANK_MARGIN_BODY_LENGTHS = 10.0
"""A default tank reaches this many body lengths beyond the fish."""


def extension_package():
    """The extension's package name (``bl_ext.<repo>.lifefish``), or None
    when LifeFish was imported as a plain package (no extension)."""
    package = __package__.rsplit(".", 2)[0]
    return package if package.startswith("bl_ext.") else None


def user_preset_dir():
    """The folder of the user's own presets (kept across add-on upgrades),
    or None when LifeFish does not run as an installed extension."""
    package = extension_package()
    if package is None:
        return None
    return bpy.utils.extension_path_user(package, path="presets", create=True)


def load_preset(name_or_path):
    """A preset's :class:`FishParameters` (shipped, user or a file path)."""
    return presets.load_preset(name_or_path, user_preset_dir())


def tank_from_object(obj):
    """The tank spanned by an object's world-space bounding box."""
    corners = np.array([tuple(obj.matrix_world @ Vector(corner))
                        for corner in obj.bound_box])
    low, high = corners.min(axis=0), corners.max(axis=0)
    return _tank(0.5 * (low + high), high - low)


def tank_around(objects, body_length_m):
    """A default tank around ``objects``: at least the core's default size,
    reaching :data:`DEFAULT_TANK_MARGIN_BODY_LENGTHS` body lengths past them."""
    points = np.array([tuple(obj.matrix_world.translation) for obj in objects])
    low, high = points.min(axis=0), points.max(axis=0)
    margin = DEFAULT_TANK_MARGIN_BODY_LENGTHS * body_length_m
    size = np.maximum(high - low + 2.0 * margin, Tank().size_m)
    return _tank(0.5 * (low + high), size)


def _tank(center_m, size_m):
    """A Tank from numpy centre and size vectors (metres)."""
    return Tank(center_m=tuple(float(v) for v in center_m),
                size_m=tuple(float(v) for v in size_m))


def scene_tank(settings):
    """The tank of a scene's LifeFish settings: its object, or size + centre."""
    if settings.tank_object is not None:
        return tank_from_object(settings.tank_object)
    return Tank(center_m=tuple(settings.tank_center),
                size_m=tuple(settings.tank_size))


def food_positions(settings):
    """(M, 3) world locations of the objects in the food collection."""
    if settings.food_collection is None:
        return np.zeros((0, 3))
    return np.array([tuple(obj.matrix_world.translation)
                     for obj in settings.food_collection.all_objects],
                    dtype=float).reshape(-1, 3)


def frame_range(scene, frames=None):
    """(start, end) frames: given, the settings' own, or the scene's."""
    if frames is not None:
        return int(frames[0]), int(frames[1])
    settings = scene.lifefish
    if settings.use_scene_frame_range:
        return scene.frame_start, scene.frame_end
    return settings.frame_start, settings.frame_end


def _spec_from_item(item, parameters, seed):
    return bake.FishBakeSpec(
        obj=item.object, parameters=parameters, seed=seed,
        armature=item.armature, fin_bone=item.fin_bone or None,
        fin_axis=item.fin_axis, forward_axis=item.forward_axis,
        up_axis=item.up_axis)


def _spec_with_defaults(obj, parameters, seed):
    armature = properties.find_armature(obj)
    return bake.FishBakeSpec(
        obj=obj, parameters=parameters, seed=seed, armature=armature,
        fin_bone=properties.guess_fin_bone(armature) or None,
        fin_axis=properties.DEFAULT_FIN_AXIS,
        forward_axis=properties.DEFAULT_FORWARD_AXIS,
        up_axis=properties.DEFAULT_UP_AXIS)


def _item_parameters(item):
    try:
        return item.parameters.to_parameters()
    except ParameterError as error:
        raise bake.BakeError(f"fish '{item.object.name}': {error}") from None


def _update_world_matrices(scene):
    """Evaluate the scene so ``matrix_world`` follows locations set by a
    script since the last update (reading only; no data changes)."""
    if scene == bpy.context.scene and bpy.context.view_layer is not None:
        bpy.context.view_layer.update()
    else:
        scene.view_layers[0].update()


def job_from_scene(scene, objects=None, preset=None, seed=None, frames=None):
    """The bake job the scene's LifeFish settings describe.

    ``objects``: bake these objects instead of the scene's fish list (a
    mesh moved by its armature, or an armature riding under its mesh,
    counts as that one fish, see ``properties.fish_objects``); one that is
    not in the list gets the default parameters (or ``preset``),
    and when the scene has no LifeFish tank (no tank object, no fish list)
    the tank is a default one around the objects. ``preset`` (a name or a
    .toml path) replaces every fish's parameters; ``seed`` gives fish i the
    seed ``seed + i``; ``frames`` = (start, end) replaces the frame range.
    Returns ``(job, notes)``: notes are lines saying what was assumed.
    """
    settings = scene.lifefish
    notes = []
    _update_world_matrices(scene)
    try:
        preset_parameters = load_preset(preset) if preset else None
    except presets.PresetError as error:
        raise bake.BakeError(f"preset: {error}") from None
    items = list(settings.fish)
    for index, item in enumerate(items):
        if item.object is None:
            raise bake.BakeError(
                f"fish list entry {index + 1} has no object; remove it or "
                f"pick its object")
    specs = []
    if objects is None:
        if not items:
            raise bake.BakeError(
                "no fish to bake: add objects to the LifeFish fish list")
        for index, item in enumerate(items):
            parameters = preset_parameters or _item_parameters(item)
            fish_seed = item.seed if seed is None else seed + index
            specs.append(_spec_from_item(item, parameters, fish_seed))
    else:
        given = list(objects)
        if not given:
            raise bake.BakeError("no fish to bake: no objects given")
        objects = properties.fish_objects(given)
        for obj in given:
            if obj not in objects:
                notes.append(f"{obj.name}: moves with its rig; baked as "
                             f"part of '{properties.fish_object(obj).name}'")
        item_of = {item.object.name: item for item in items}
        for index, obj in enumerate(objects):
            item = item_of.get(obj.name)
            fish_seed = (seed + index if seed is not None
                         else item.seed if item is not None else index)
            if item is not None:
                parameters = preset_parameters or _item_parameters(item)
                specs.append(_spec_from_item(item, parameters, fish_seed))
            else:
                parameters = preset_parameters or FishParameters()
                specs.append(_spec_with_defaults(obj, parameters, fish_seed))
                notes.append(
                    f"{obj.name}: not in the LifeFish list; using "
                    f"{'preset ' + repr(preset) if preset else 'the default parameters'}"
                    f", seed {fish_seed}")
    if settings.tank_object is None and not items and objects is not None:
        body_length_m = max(spec.parameters.body_length_m for spec in specs)
        tank = tank_around(objects, body_length_m)
        notes.append(
            "no LifeFish tank in this file; using a default tank of "
            f"{' x '.join(f'{v:.3g}' for v in tank.size_m)} m around the "
            "fish")
    else:
        tank = scene_tank(settings)
    frame_start, frame_end = frame_range(scene, frames)
    fps = scene.render.fps / scene.render.fps_base
    job = bake.BakeJob(fish=specs, tank=tank,
                       food_positions_m=food_positions(settings),
                       frame_start=frame_start, frame_end=frame_end, fps=fps,
                       scene=scene)
    return job, notes
