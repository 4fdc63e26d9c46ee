"""F-curves of an ID's action on every Blender from 4.2 to 5.0, written in bulk.

Blender 4.2 keeps F-curves on the action (``action.fcurves``). From 4.4 an
action has slots, layers and keyframe strips, and the F-curves of one
animated ID live in the strip's channelbag for that ID's slot; 5.0 removed
``action.fcurves``. Every function here tests for the capability
(``hasattr(action, "slots")``), never the version number.

Keys are written with ``keyframe_points.add`` and ``foreach_set``: one call
per F-curve, whatever the number of frames.
"""

from __future__ import annotations

from typing import Iterator

import bpy
import numpy as np

LAYER_NAME = "Layer"
"""Name of the layer a new slotted action gets (Blender's own default)."""


def is_slotted(action: bpy.types.Action) -> bool:
    """Whether the action has slots (Blender 4.4 and later)."""
    return hasattr(action, "slots")


def new_action(id_data: bpy.types.ID, name: str) -> bpy.types.Action:
    """A new, unassigned action ready to animate ``id_data``.

    On slotted actions it gets one slot for ``id_data`` (named after it), a
    layer and a keyframe strip with a channelbag for that slot.
    """
    action = bpy.data.actions.new(name)
    if is_slotted(action):
        slot = action.slots.new(id_data.id_type, id_data.name)
        strip = action.layers.new(LAYER_NAME).strips.new(type='KEYFRAME')
        strip.channelbag(slot, ensure=True)
    return action


def new_action_for(id_data: bpy.types.ID, name: str) -> bpy.types.Action:
    """A new action for ``id_data``, assigned to it (with its slot)."""
    action = new_action(id_data, name)
    assign_action(id_data, action, own_slot(action))
    return action


def own_slot(action: bpy.types.Action):
    """The slot :func:`new_action` made (None on actions without slots)."""
    if not is_slotted(action):
        return None
    return action.slots[0]


def assigned_action(id_data: bpy.types.ID) -> tuple[bpy.types.Action | None, str]:
    """The ID's current action and its slot identifier ('' without slots)."""
    animation = id_data.animation_data
    if animation is None or animation.action is None:
        return None, ""
    slot = getattr(animation, "action_slot", None)
    return animation.action, (slot.identifier if slot is not None else "")


def assign_action(id_data: bpy.types.ID, action: bpy.types.Action | None,
                  slot=None) -> None:
    """Make ``action`` the ID's action; ``slot`` is a slot or its identifier.

    Without a slot (or when the identifier no longer exists) Blender's own
    choice on assignment is kept.
    """
    animation = id_data.animation_data or id_data.animation_data_create()
    animation.action = action
    if action is None or not is_slotted(action) or not slot:
        return
    if isinstance(slot, str):
        slot = action.slots.get(slot)
        if slot is None:
            return
    animation.action_slot = slot


def _channelbag(action: bpy.types.Action, slot, create: bool):
    """The channelbag of ``slot`` in the action's first keyframe strip."""
    for layer in action.layers:
        for strip in layer.strips:
            if strip.type == 'KEYFRAME':
                bag = strip.channelbag(slot, ensure=create)
                if bag is not None:
                    return bag
    if not create:
        return None
    layer = action.layers[0] if len(action.layers) else action.layers.new(LAYER_NAME)
    strip = (layer.strips[0] if len(layer.strips)
             else layer.strips.new(type='KEYFRAME'))
    return strip.channelbag(slot, ensure=True)


def _find_slot(action: bpy.types.Action, id_data: bpy.types.ID):
    """The slot of ``action`` that animates ``id_data``, or None.

    The slot assigned to the ID if the action is its action, otherwise the
    first slot for the ID's type.
    """
    animation = id_data.animation_data
    if animation is not None and animation.action == action and animation.action_slot:
        return animation.action_slot
    for slot in action.slots:
        if slot.target_id_type in (id_data.id_type, 'UNSPECIFIED'):
            return slot
    return None


def fcurves_of(action: bpy.types.Action, id_data: bpy.types.ID | None = None
               ) -> Iterator[bpy.types.FCurve]:
    """Every F-curve of the action that animates ``id_data`` (all if None)."""
    if not is_slotted(action):
        yield from action.fcurves
        return
    slots = [_find_slot(action, id_data)] if id_data is not None else list(action.slots)
    for slot in slots:
        bag = None if slot is None else _channelbag(action, slot, create=False)
        if bag is not None:
            yield from bag.fcurves


def fcurve_for(action: bpy.types.Action, id_data: bpy.types.ID, data_path: str,
               index: int = 0, group_name: str = "") -> bpy.types.FCurve:
    """The F-curve ``data_path[index]`` of ``id_data`` in ``action``, made if missing.

    A new F-curve goes into the group ``group_name`` (made if missing).
    """
    if not is_slotted(action):
        fcurve = action.fcurves.find(data_path, index=index)
        if fcurve is None:
            fcurve = action.fcurves.new(data_path, index=index, action_group=group_name)
        return fcurve
    slot = _find_slot(action, id_data) or action.slots.new(id_data.id_type, id_data.name)
    bag = _channelbag(action, slot, create=True)
    fcurve = bag.fcurves.find(data_path, index=index)
    if fcurve is None:
        fcurve = bag.fcurves.new(data_path, index=index)
        if group_name:
            fcurve.group = bag.groups.get(group_name) or bag.groups.new(group_name)
    return fcurve


def interpolation_value(name: str) -> int:
    """The integer ``foreach_set`` expects for an interpolation name."""
    items = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items
    if name not in items:
        raise ValueError(f"interpolation must be one of {', '.join(items.keys())}, "
                         f"got {name!r}")
    return items[name].value


def write_fcurve(fcurve: bpy.types.FCurve, frames: np.ndarray, values: np.ndarray,
                 interpolation: str = "LINEAR") -> int:
    """Replace the F-curve's keys by exactly (frames[k], values[k]); returns the count.

    ``frames`` and ``values`` are (T,) arrays; frames must be increasing.
    """
    frames = np.asarray(frames, dtype=np.float32).ravel()
    values = np.asarray(values, dtype=np.float32).ravel()
    if frames.shape != values.shape:
        raise ValueError(f"frames {frames.shape} and values {values.shape} differ in length")
    interpolation_code = interpolation_value(interpolation)
    points = fcurve.keyframe_points
    if len(points):
        points.clear()
    count = frames.shape[0]
    points.add(count)
    co = np.empty(2 * count, dtype=np.float32)
    co[0::2] = frames
    co[1::2] = values
    points.foreach_set("co", co)
    points.foreach_set("interpolation",
                       np.full(count, interpolation_code, dtype=np.int32))
    fcurve.update()
    return count


def write_channels(action: bpy.types.Action, id_data: bpy.types.ID, data_path: str,
                   group_name: str, frames: np.ndarray, values: np.ndarray) -> int:
    """Key ``data_path[c]`` of ``id_data`` with column c of ``values`` (T, C)
    for every c (see :func:`write_fcurve`); returns the number of keys."""
    return sum(write_fcurve(fcurve_for(action, id_data, data_path, component, group_name),
                            frames, values[:, component])
               for component in range(values.shape[1]))


def read_fcurve(fcurve: bpy.types.FCurve) -> tuple[np.ndarray, np.ndarray]:
    """The keys of an F-curve as (frames (T,), values (T,)) float32 arrays."""
    count = len(fcurve.keyframe_points)
    co = np.empty(2 * count, dtype=np.float32)
    fcurve.keyframe_points.foreach_get("co", co)
    return co[0::2].copy(), co[1::2].copy()
