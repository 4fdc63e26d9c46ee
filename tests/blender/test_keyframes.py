"""Version-aware F-curve access and the bulk key writer (blender/keyframes.py)."""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from lifefish_addon.blender import keyframes  # noqa: E402


@pytest.fixture(autouse=True)
def empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def new_empty(name="Fish"):
    obj = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def test_new_action_for_assigns_action_and_slot():
    obj = new_empty()
    action = keyframes.new_action_for(obj, "Fish_LifeFish")
    assert obj.animation_data.action == action
    current, slot_identifier = keyframes.assigned_action(obj)
    assert current == action
    if keyframes.is_slotted(action):
        assert len(action.slots) == 1
        assert obj.animation_data.action_slot == action.slots[0]
        assert slot_identifier == action.slots[0].identifier == "OBFish"
    else:
        assert slot_identifier == ""


def test_bulk_writer_writes_exactly_the_given_keys():
    obj = new_empty()
    action = keyframes.new_action_for(obj, "A")
    frames = np.arange(10, 410, dtype=float)
    values = np.sin(frames / 17.0) * 3.0
    fcurve = keyframes.fcurve_for(action, obj, "location", 2, "Object Transforms")
    assert keyframes.write_fcurve(fcurve, frames, values) == 400
    got_frames, got_values = keyframes.read_fcurve(fcurve)
    np.testing.assert_array_equal(got_frames, frames.astype(np.float32))
    np.testing.assert_array_equal(got_values, values.astype(np.float32))
    interpolations = {point.interpolation for point in fcurve.keyframe_points}
    assert interpolations == {'LINEAR'}
    assert fcurve.group is not None and fcurve.group.name == "Object Transforms"
    # Evaluating the scene gives the keys (linear in between).
    bpy.context.scene.frame_set(123)
    assert obj.location.z == pytest.approx(float(np.float32(values[113])), abs=1e-6)


def test_rewriting_replaces_the_keys_instead_of_adding():
    obj = new_empty()
    action = keyframes.new_action_for(obj, "A")
    fcurve = keyframes.fcurve_for(action, obj, "location", 0)
    keyframes.write_fcurve(fcurve, np.arange(100), np.zeros(100))
    keyframes.write_fcurve(fcurve, np.arange(5, 15), np.arange(10), "CONSTANT")
    frames, values = keyframes.read_fcurve(fcurve)
    np.testing.assert_array_equal(frames, np.arange(5, 15))
    np.testing.assert_array_equal(values, np.arange(10))
    assert {point.interpolation for point in fcurve.keyframe_points} == {'CONSTANT'}


def test_fcurve_for_finds_the_existing_curve_and_lists_it():
    obj = new_empty()
    action = keyframes.new_action_for(obj, "A")
    first = keyframes.fcurve_for(action, obj, "rotation_euler", 1, "Object Transforms")
    again = keyframes.fcurve_for(action, obj, "rotation_euler", 1, "Object Transforms")
    assert first == again
    keyframes.fcurve_for(action, obj, "location", 0)
    paths = sorted((fc.data_path, fc.array_index) for fc in keyframes.fcurves_of(action, obj))
    assert paths == [("location", 0), ("rotation_euler", 1)]


def test_pose_bone_curves_drive_the_bone():
    data = bpy.data.armatures.new("Rig")
    rig = bpy.data.objects.new("Rig", data)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    bone = data.edit_bones.new("tail fin")
    bone.tail = (0.0, 1.0, 0.0)
    bpy.ops.object.mode_set(mode='OBJECT')
    action = keyframes.new_action_for(rig, "Rig_LifeFish")
    path = f'pose.bones["{bpy.utils.escape_identifier("tail fin")}"].rotation_quaternion'
    angles = np.linspace(0.0, 1.0, 50)
    for index, values in enumerate((np.cos(angles / 2), np.zeros(50), np.zeros(50),
                                    np.sin(angles / 2))):
        keyframes.write_fcurve(keyframes.fcurve_for(action, rig, path, index, "tail fin"),
                               np.arange(1, 51), values)
    bpy.context.scene.frame_set(26)
    q = rig.pose.bones["tail fin"].rotation_quaternion
    assert q.w == pytest.approx(np.cos(angles[25] / 2), abs=1e-6)
    assert q.z == pytest.approx(np.sin(angles[25] / 2), abs=1e-6)


def test_unassigned_action_and_reassignment_with_slot():
    obj = new_empty()
    mine = keyframes.new_action(obj, "Mine")
    assert obj.animation_data is None
    keyframes.write_fcurve(keyframes.fcurve_for(mine, obj, "location", 0), [1, 2], [5.0, 6.0])
    other = keyframes.new_action_for(obj, "Other")
    keyframes.assign_action(obj, mine, keyframes.own_slot(mine))
    assert keyframes.assigned_action(obj)[0] == mine
    bpy.context.scene.frame_set(2)
    assert obj.location.x == pytest.approx(6.0)
    keyframes.assign_action(obj, other, keyframes.own_slot(other))
    assert keyframes.assigned_action(obj)[0] == other


def test_mismatched_arrays_and_unknown_interpolation_are_refused():
    obj = new_empty()
    fcurve = keyframes.fcurve_for(keyframes.new_action_for(obj, "A"), obj, "location", 0)
    with pytest.raises(ValueError, match="differ in length"):
        keyframes.write_fcurve(fcurve, np.arange(3), np.arange(4))
    with pytest.raises(ValueError, match="interpolation must be one of"):
        keyframes.write_fcurve(fcurve, np.arange(3), np.arange(3), "WOBBLY")
    assert len(fcurve.keyframe_points) == 0
