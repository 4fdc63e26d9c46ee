"""Quaternions, matrices, Euler angles and rig axes of core/rotations.

The numpy-only checks run everywhere; the comparison with Blender's own
mathutils runs where bpy is installed.
"""

import math

import numpy as np
import pytest

from lifefish_addon.core import rotations as rot


def random_quaternions(count, seed=3):
    return rot.quaternion_normalize(np.random.default_rng(seed).normal(size=(count, 4)))


def gimbal_eulers(order, seed=5):
    """Euler angles with the middle axis at +-90 degrees, and near it."""
    rng = np.random.default_rng(seed)
    euler = rng.uniform(-3.0, 3.0, size=(60, 3))
    middle = rot._AXIS_INDEX[order[1]]
    euler[:, middle] = (np.pi / 2 * rng.choice([-1.0, 1.0], size=60)
                        + rng.choice([0.0, 1e-9, 1e-6, 1e-3], size=60))
    return euler


def test_product_matches_matrix_product():
    a, b = random_quaternions(50, 1), random_quaternions(50, 2)
    np.testing.assert_allclose(
        rot.quaternion_to_matrix(rot.quaternion_multiply(a, b)),
        rot.quaternion_to_matrix(a) @ rot.quaternion_to_matrix(b), atol=1e-12)


def test_conjugate_is_inverse():
    q = random_quaternions(20)
    identity = rot.quaternion_multiply(q, rot.quaternion_conjugate(q))
    np.testing.assert_allclose(identity, np.tile([1.0, 0, 0, 0], (20, 1)), atol=1e-12)


def test_matrix_is_a_rotation_of_the_right_handedness():
    q = rot.quaternion_from_axis_angle([0.0, 0.0, 1.0], np.pi / 2)
    np.testing.assert_allclose(rot.quaternion_to_matrix(q) @ [1.0, 0, 0], [0, 1.0, 0],
                               atol=1e-12)
    matrices = rot.quaternion_to_matrix(random_quaternions(30))
    np.testing.assert_allclose(matrices @ np.swapaxes(matrices, -1, -2),
                               np.broadcast_to(np.eye(3), (30, 3, 3)), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(matrices), 1.0, atol=1e-12)


def test_matrix_round_trip_including_half_turns():
    half_turns = rot.quaternion_from_axis_angle(
        rot.quaternion_normalize(np.random.default_rng(4).normal(size=(10, 3))),
        np.full(10, np.pi))
    q = np.concatenate((random_quaternions(200), half_turns))
    back = rot.matrix_to_quaternion(rot.quaternion_to_matrix(q))
    assert np.all(back[:, 0] >= 0)
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=-1)), 1.0, atol=1e-12)


def test_axis_angle_round_trip():
    q = random_quaternions(40)
    axis_angle = rot.quaternion_to_axis_angle(q)
    again = rot.quaternion_from_axis_angle(axis_angle[:, 1:], axis_angle[:, 0])
    np.testing.assert_allclose(np.abs(np.sum(again * q, axis=-1)), 1.0, atol=1e-12)


def test_hemisphere_continuity_makes_neighbours_agree_and_keeps_rotations():
    path = rot.quaternion_from_axis_angle([0.0, 0.0, 1.0], np.linspace(0, 6 * np.pi, 300))
    signs = np.where(np.random.default_rng(0).random(300) < 0.5, -1.0, 1.0)
    flipped = (path * signs[:, None])[None]
    fixed = rot.quaternion_continuity(flipped)
    assert np.all(np.sum(fixed[0, 1:] * fixed[0, :-1], axis=-1) >= 0)
    np.testing.assert_allclose(rot.quaternion_to_matrix(fixed),
                               rot.quaternion_to_matrix(flipped), atol=1e-12)
    referenced = rot.quaternion_continuity(flipped, reference=-path[:1])
    assert np.sum(referenced[0, 0] * -path[0]) > 0


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_euler_round_trip_every_order(order):
    q = random_quaternions(300)
    euler = rot.quaternion_to_euler(q, order)
    np.testing.assert_allclose(rot.euler_to_matrix(euler, order),
                               rot.quaternion_to_matrix(q), atol=1e-10)
    # At the pole Blender's rule treats cos(middle) < 16 float32 epsilons as
    # exactly 0, an error of at most about 2e-6.
    gimbal = gimbal_eulers(order)
    matrices = rot.euler_to_matrix(gimbal, order)
    np.testing.assert_allclose(
        rot.euler_to_matrix(rot.matrix_to_euler(matrices, order), order), matrices,
        atol=1e-5)


def test_euler_order_convention_xyz_applies_x_first():
    euler = np.array([0.3, -0.2, 1.1])
    expected = (rot._axis_rotation(2, 1.1) @ rot._axis_rotation(1, -0.2)
                @ rot._axis_rotation(0, 0.3))
    np.testing.assert_allclose(rot.euler_to_matrix(euler, "XYZ"), expected, atol=1e-12)
    expected_zyx = (rot._axis_rotation(0, 0.3) @ rot._axis_rotation(1, -0.2)
                    @ rot._axis_rotation(2, 1.1))
    np.testing.assert_allclose(rot.euler_to_matrix(euler, "ZYX"), expected_zyx, atol=1e-12)


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_continuous_euler_has_no_jumps_over_many_turns_and_the_pole(order):
    # Spin about world Z three times while pitching through +-100 degrees,
    # which carries every order through its gimbal pole or a full turn.
    t = np.linspace(0.0, 1.0, 2000)
    yaw = rot.quaternion_from_axis_angle([0.0, 0.0, 1.0], 6 * np.pi * t)
    pitch = rot.quaternion_from_axis_angle([0.0, 1.0, 0.0], 1.75 * np.sin(2 * np.pi * t))
    roll = rot.quaternion_from_axis_angle([1.0, 0.0, 0.0], 0.4 * np.sin(6 * np.pi * t))
    q = rot.quaternion_multiply(rot.quaternion_multiply(yaw, pitch), roll)[None]
    euler = rot.continuous_euler(q, order)
    np.testing.assert_allclose(rot.euler_to_matrix(euler, order),
                               rot.quaternion_to_matrix(q), atol=1e-9)
    steps = np.abs(np.diff(euler[0], axis=0))
    # The largest honest step: the rotation moves at most ~0.05 rad a sample
    # here; near the pole the outer angles may move faster, never by a turn.
    assert steps.max() < 1.0, steps.max()


def test_continuous_euler_follows_the_reference_turns():
    q = rot.quaternion_from_axis_angle([0.0, 0.0, 1.0], np.linspace(0.0, 0.5, 10))[None]
    reference = np.array([[0.0, 0.0, 4 * np.pi]])
    euler = rot.continuous_euler(q, "XYZ", reference=reference)
    np.testing.assert_allclose(euler[0, :, 2], 4 * np.pi + np.linspace(0.0, 0.5, 10),
                               atol=1e-12)


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_continuous_euler_can_stay_on_the_second_solution(order):
    # (pi, pi, pi) is the identity written as the "other" solution; a
    # reference there keeps the whole run on that solution.
    angles = np.linspace(0.0, 0.6, 50)
    q = rot.quaternion_multiply(
        rot.quaternion_from_axis_angle([0.0, 0.0, 1.0], angles),
        rot.quaternion_from_axis_angle([1.0, 0.0, 0.0], 0.5 * angles))[None]
    euler = rot.continuous_euler(q, order, reference=np.array([[np.pi, np.pi, np.pi]]))
    np.testing.assert_allclose(euler[0, 0], [np.pi, np.pi, np.pi], atol=1e-9)
    np.testing.assert_allclose(rot.euler_to_matrix(euler, order),
                               rot.quaternion_to_matrix(q), atol=1e-9)
    assert np.abs(np.diff(euler[0], axis=0)).max() < 0.05


@pytest.mark.parametrize("forward, up", [
    ("-Y", "Z"), ("X", "Z"), ("Y", "Z"), ("-X", "Z"), ("Z", "Y"), ("-Z", "-X")])
def test_axis_basis_maps_forward_and_up_onto_the_body_frame(forward, up):
    basis = rot.axis_basis(forward, up)
    np.testing.assert_allclose(basis @ rot.axis_vector(forward), [1.0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(basis @ rot.axis_vector(up), [0, 0, 1.0], atol=1e-12)
    assert math.isclose(np.linalg.det(basis), 1.0)
    # core rotation @ correction: the rig's forward ends up on the body's.
    core = rot.quaternion_to_matrix(random_quaternions(1)[0])
    np.testing.assert_allclose((core @ basis) @ rot.axis_vector(forward), core[:, 0],
                               atol=1e-12)


def test_axis_basis_refuses_parallel_axes_and_unknown_names():
    with pytest.raises(ValueError, match="perpendicular"):
        rot.axis_basis("Y", "-Y")
    with pytest.raises(ValueError, match="axis must be one of"):
        rot.axis_basis("W", "Z")
    with pytest.raises(ValueError, match="Euler order"):
        rot.quaternion_to_euler(random_quaternions(1), "XXY")


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_matches_blender_mathutils(order):
    pytest.importorskip("bpy")
    import mathutils
    q = np.concatenate((
        random_quaternions(300, seed=9),
        np.array([mathutils.Euler(e, order).to_quaternion()[:] for e in gimbal_eulers(order)])))
    mine = rot.quaternion_to_euler(q, order)
    blender = np.array([mathutils.Quaternion(x).to_euler(order)[:] for x in q])
    # Same branch as Blender's to_euler, to float32 precision; ties between
    # the two solutions (equal sums) may pick either: compare the rotation.
    same = np.abs(mine - blender).max(axis=1) < 1e-4
    assert same.mean() > 0.99
    blender_matrices = np.array([mathutils.Euler(e, order).to_matrix() for e in mine])
    np.testing.assert_allclose(blender_matrices, rot.quaternion_to_matrix(q), atol=1e-5)
    np.testing.assert_allclose(
        np.array([mathutils.Quaternion(x).to_matrix() for x in q]),
        rot.quaternion_to_matrix(q), atol=1e-6)
