"""core/rotations against closed-form rotations and stated contracts.

These checks need neither bpy nor mathutils: every expected value is a
rotation written out by hand (a quarter turn about z, the cube's 24
rotations, the twin Euler solution), a docstring's promise (the defaults,
the angle ranges, +Y for a zero rotation) or an invariant (a batch gives
what its members give alone, float32 input is computed in double).
"""

import itertools
import math

import numpy as np
import pytest

from lifefish_addon.core import rotations as rot

HALF_SQRT2 = math.sqrt(0.5)


def rx(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rz(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def wrapped(angle):
    """Angles shifted by whole turns into [-pi, pi]."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def euler_in_order(order, first, middle, last):
    """(x, y, z) angles holding ``first``, ``middle``, ``last`` about the
    order's first, middle and last axis."""
    euler = np.zeros(3)
    for letter, angle in zip(order, (first, middle, last)):
        euler["XYZ".index(letter)] = angle
    return euler


def twin(angle):
    """The outer angle of the other Euler solution, in (-pi, pi]."""
    return angle - np.pi if angle > 0 else angle + np.pi


def twin_middle(angle):
    return np.pi - angle if angle >= 0 else -np.pi - angle


def cube_rotations():
    """The 24 rotations of a cube: signed permutation matrices of det +1."""
    matrices = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            matrix = np.zeros((3, 3))
            matrix[range(3), perm] = signs
            if np.linalg.det(matrix) > 0:
                matrices.append(matrix)
    return matrices


# --- defaults and error messages -------------------------------------------

def test_defaults_are_xyz_and_a_minus_y_forward_z_up_rig():
    """Euler functions default to 'XYZ' (Rz @ Ry @ Rx); axis_basis to a rig
    looking along -Y with +Z up."""
    euler = np.array([0.3, -0.2, 1.1])
    matrix = rz(1.1) @ ry(-0.2) @ rx(0.3)
    np.testing.assert_allclose(rot.euler_to_matrix(euler), matrix, atol=1e-12)
    np.testing.assert_allclose(rot.matrix_to_euler(matrix), euler, atol=1e-12)
    q = rot.matrix_to_quaternion(matrix)
    np.testing.assert_allclose(rot.quaternion_to_euler(q), euler, atol=1e-12)
    np.testing.assert_array_equal(rot.axis_basis(),
                                  [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("name, vector", [
    ("X", [1, 0, 0]), ("-X", [-1, 0, 0]), ("Y", [0, 1, 0]),
    ("-Y", [0, -1, 0]), ("Z", [0, 0, 1]), ("-Z", [0, 0, -1])])
def test_axis_vector_of_each_signed_name(name, vector):
    np.testing.assert_array_equal(rot.axis_vector(name), vector)


def test_errors_list_the_accepted_names():
    with pytest.raises(ValueError, match=r"one of X, -X, Y, -Y, Z, -Z, got 'W'"):
        rot.axis_vector("W")
    with pytest.raises(ValueError,
                       match=r"one of XYZ, XZY, YXZ, YZX, ZXY, ZYX, got 'xyz'"):
        rot.euler_to_matrix(np.zeros(3), "xyz")


# --- precision, scale and shapes ---------------------------------------------

def float32_cases():
    rng = np.random.default_rng(11)
    q = rng.normal(size=(5, 4)).astype(np.float32)
    euler = rng.uniform(-3.0, 3.0, size=(5, 3)).astype(np.float32)
    axis = rng.normal(size=(5, 3)).astype(np.float32)
    angle = rng.uniform(-3.0, 3.0, size=5).astype(np.float32)
    matrix = np.array([rz(z) @ ry(y) @ rx(x) for x, y, z in euler.astype(float)],
                      dtype=np.float32)
    cases = [
        ("multiply", lambda x: rot.quaternion_multiply(x, x[::-1]), q),
        ("normalize", rot.quaternion_normalize, q),
        ("to matrix", rot.quaternion_to_matrix, q),
        ("to euler", rot.quaternion_to_euler, q),
        ("to axis angle", rot.quaternion_to_axis_angle, q),
        ("from axis", lambda x: rot.quaternion_from_axis_angle(x, angle.astype(float)), axis),
        ("from angle", lambda x: rot.quaternion_from_axis_angle(axis.astype(float), x), angle),
        ("euler to matrix", rot.euler_to_matrix, euler),
        ("matrix to euler", rot.matrix_to_euler, matrix),
        ("matrix to quaternion", rot.matrix_to_quaternion, matrix),
    ]
    return [pytest.param(function, value, id=name) for name, function, value in cases]


@pytest.mark.parametrize("function, value", float32_cases())
def test_float32_input_is_computed_in_double_precision(function, value):
    """Blender hands over float32 buffers; the core works in float64 on them."""
    result = function(value)
    assert result.dtype == np.float64
    np.testing.assert_array_equal(result, function(value.astype(np.float64)))


def test_scaled_quaternions_give_the_same_rotation():
    """Matrices and Euler angles of a quaternion do not depend on its length."""
    q = rot.quaternion_from_axis_angle([1.0, 2.0, 2.0], 1.2)
    np.testing.assert_allclose(rot.quaternion_to_matrix(3.0 * q),
                               rot.quaternion_to_matrix(q), atol=1e-12)
    for order in rot.EULER_ORDERS:
        np.testing.assert_allclose(rot.quaternion_to_euler(3.0 * q, order),
                                   rot.quaternion_to_euler(q, order), atol=1e-12)
    np.testing.assert_allclose(rot.quaternion_to_axis_angle(3.0 * q),
                               [1.2, 1 / 3, 2 / 3, 2 / 3], atol=1e-12)


def test_quaternion_products_of_the_unit_quaternions_broadcast():
    """i j = k and friends; one quaternion times a batch either way round."""
    one, i, j, k = np.eye(4)
    np.testing.assert_array_equal(rot.quaternion_multiply(np.stack((i, j, k)), i),
                                  np.stack((-one, -k, j)))
    np.testing.assert_array_equal(rot.quaternion_multiply(i, np.stack((i, j, k))),
                                  np.stack((-one, k, -j)))


def test_normalize_and_from_axis_angle_of_single_values():
    np.testing.assert_allclose(rot.quaternion_normalize([1.0, 2.0, 2.0, 4.0]),
                               [0.2, 0.4, 0.4, 0.8], atol=1e-15)
    # A quarter turn about z; the axis need not be given as a unit vector.
    np.testing.assert_allclose(rot.quaternion_from_axis_angle([0.0, 0.0, 2.0], np.pi / 2),
                               [HALF_SQRT2, 0.0, 0.0, HALF_SQRT2], atol=1e-15)


def test_euler_to_matrix_keeps_two_leading_axes():
    euler = np.random.default_rng(2).uniform(-3.0, 3.0, size=(2, 3, 3))
    matrices = rot.euler_to_matrix(euler)
    assert matrices.shape == (2, 3, 3, 3)
    np.testing.assert_allclose(matrices[1, 2], rz(euler[1, 2, 2]) @ ry(euler[1, 2, 1])
                               @ rx(euler[1, 2, 0]), atol=1e-12)


# --- axis angle --------------------------------------------------------------

@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("q, expected", [
    ([1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]),
    ([HALF_SQRT2, 0.0, 0.0, HALF_SQRT2], [np.pi / 2, 0.0, 0.0, 1.0]),
    ([0.0, -2.0, 0.0, 0.0], [np.pi, -1.0, 0.0, 0.0])])
def test_axis_angle_of_single_quaternions(q, expected):
    """(angle, unit axis); a zero rotation gets +Y, with no 0/0 warning."""
    np.testing.assert_allclose(rot.quaternion_to_axis_angle(q), expected, atol=1e-15)


@pytest.mark.filterwarnings("error")
def test_axis_angle_of_a_batch_with_the_identity():
    q = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 3.0, 0.0], [0.5, 0.5, 0.5, 0.5]])
    expected = [[0.0, 0.0, 1.0, 0.0], [np.pi, 0.0, 1.0, 0.0],
                [2 * np.pi / 3, 1 / math.sqrt(3), 1 / math.sqrt(3), 1 / math.sqrt(3)]]
    np.testing.assert_allclose(rot.quaternion_to_axis_angle(q), expected, atol=1e-15)


# --- matrix to quaternion ----------------------------------------------------

@pytest.mark.parametrize("index", range(24))
def test_matrix_to_quaternion_of_each_cube_rotation(index):
    """The cube's rotations: quarter and half turns, where the diagonal
    combinations tie and a wrong pick divides by zero."""
    matrix = cube_rotations()[index]
    q = rot.matrix_to_quaternion(matrix)
    assert q.shape == (4,)
    assert q[0] >= 0
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=1e-15)
    np.testing.assert_allclose(rot.quaternion_to_matrix(q), matrix, atol=1e-15)


def test_matrix_to_quaternion_of_a_batch_of_cube_rotations():
    matrices = np.array(cube_rotations()).reshape(4, 6, 3, 3)
    q = rot.matrix_to_quaternion(matrices)
    assert q.shape == (4, 6, 4)
    np.testing.assert_allclose(rot.quaternion_to_matrix(q), matrices, atol=1e-15)


def test_matrix_to_quaternion_is_accurate_near_quarter_turns():
    """Quarter turns tilted by 1e-6 (each placement of the components
    (1, 1, 1e-6, 0)): the combination of the largest components is used, so
    the small one comes back to 1e-13, not to 1e-6 of its rounding."""
    q = rot.quaternion_normalize(np.array(sorted(set(
        itertools.permutations((1.0, 1.0, 1e-6, 0.0))))))
    back = rot.matrix_to_quaternion(rot.quaternion_to_matrix(q))
    np.testing.assert_allclose(back, q, atol=1e-13)


@pytest.mark.parametrize("matrix, expected", [
    (np.diag([1.0, -1.0, -1.0]), [0.0, 1.0, 0.0, 0.0]),
    (np.diag([-1.0, 1.0, -1.0]), [0.0, 0.0, 1.0, 0.0]),
    (np.diag([-1.0, -1.0, 1.0]), [0.0, 0.0, 0.0, 1.0])])
def test_half_turns_about_the_axes_keep_the_positive_axis(matrix, expected):
    """w = 0 exactly: the sign is left as computed (Blender flips only w < 0)."""
    np.testing.assert_array_equal(rot.matrix_to_quaternion(matrix), expected)


# --- matrix and quaternion to Euler ------------------------------------------

TWIN_CASES = [  # (first, middle, last) angles of the first solution
    (0.3, -0.2, 1.1),     # the first solution is the smaller
    (0.5, 1.5, 3.0),      # the twin is smaller; outer angles in (0, 1] and > 1
    (2.8, 0.5, 2.8),      # middle angle in (0, 1)
    (-2.8, -0.5, -2.8),   # negative angles
    (2.5, 0.0, 2.5),      # middle exactly 0: the twin's middle is +pi
    (-2.5, 0.0, -0.4),    # the first is smaller again
]


def smaller_solution(first, middle, last):
    other = (twin(first), twin_middle(middle), twin(last))
    if sum(map(abs, other)) < abs(first) + abs(middle) + abs(last):
        return other
    return (first, middle, last)


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_to_euler_returns_the_smaller_of_the_two_solutions(order):
    """Of (a, b, c) and (a -+ pi, +-pi - b, c -+ pi), all in (-pi, pi], the
    one with the smaller sum of absolute angles (a batch of shape (2, 3))."""
    eulers = np.array([euler_in_order(order, *case) for case in TWIN_CASES])
    expected = np.array([euler_in_order(order, *smaller_solution(*case))
                         for case in TWIN_CASES]).reshape(2, 3, 3)
    matrices = rot.euler_to_matrix(eulers, order).reshape(2, 3, 3, 3)
    np.testing.assert_allclose(rot.matrix_to_euler(matrices, order), expected, atol=1e-12)
    # From a quaternion the middle angle 0 comes out as +-1e-17, so its twin
    # is +-pi: compare up to whole turns.
    q = rot.matrix_to_quaternion(matrices)
    np.testing.assert_allclose(wrapped(rot.quaternion_to_euler(q, order) - expected), 0.0,
                               atol=1e-12)


def exact_pole_matrix(order, first, sign):
    """The matrix of (first, sign * pi/2, 0) with its zero entries exactly 0."""
    matrix = rot.euler_to_matrix(euler_in_order(order, first, sign * np.pi / 2, 0.0), order)
    return np.where(np.abs(matrix) < 1e-15, 0.0, matrix)


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_euler_pair_twin_is_wrapped_and_is_the_first_at_the_pole(order):
    """The second solution (a + pi, pi - b, c + pi) lies in (-pi, pi]: a first
    angle exactly 0 turns into +pi; at the pole the pair is one solution."""
    matrix = rot.euler_to_matrix(euler_in_order(order, 0.0, 0.5, -0.3), order)
    first, second = rot._euler_pair(rot._matrix_elements(matrix), order)
    np.testing.assert_allclose(first, euler_in_order(order, 0.0, 0.5, -0.3), atol=1e-12)
    np.testing.assert_allclose(second, euler_in_order(order, np.pi, np.pi - 0.5,
                                                      np.pi - 0.3), atol=1e-12)
    pole = exact_pole_matrix(order, 0.7, 1.0)
    first, second = rot._euler_pair(rot._matrix_elements(pole), order)
    np.testing.assert_array_equal(second, first)


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_to_euler_at_the_gimbal_pole_puts_the_turn_on_the_first_axis(order, sign):
    """Exactly at the pole the last angle is 0 and the first carries the turn."""
    matrix = exact_pole_matrix(order, 0.7, sign)
    expected = euler_in_order(order, 0.7, sign * np.pi / 2, 0.0)
    np.testing.assert_allclose(rot.matrix_to_euler(matrix, order), expected, atol=1e-12)


def test_to_euler_on_the_pole_threshold_counts_as_the_pole():
    """cos(middle) equal to the threshold (16 float32 epsilons) is the pole:
    the middle angle stays within [-pi/2, pi/2] and the last angle is 0."""
    eps = rot._GIMBAL_EPSILON
    matrix = rz(np.pi) @ ry(math.acos(eps)) @ rx(0.5)
    matrix[0, 0], matrix[1, 0] = -eps, 0.0
    euler = rot.matrix_to_euler(matrix)
    assert abs(euler[1]) <= np.pi / 2
    assert euler[2] == 0.0
    np.testing.assert_allclose(rot.euler_to_matrix(euler), matrix, atol=1e-5)


# --- quaternion continuity ---------------------------------------------------

def test_continuity_flips_only_negative_dots():
    """A sample at dot exactly 0 keeps its sign; one at dot -1 is flipped."""
    q = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0],
                  [0.0, -0.6, 0.8, 0.0]])
    expected = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.6, -0.8, 0.0]]
    np.testing.assert_array_equal(rot.quaternion_continuity(q), expected)


@pytest.mark.parametrize("reference, first_sign", [
    ([0.0, 1.0, 0.0, 0.0], 1.0),     # dot 0: keep
    ([0.6, 0.8, 0.0, 0.0], 1.0),     # dot 0.6: keep
    ([-0.6, 0.8, 0.0, 0.0], -1.0)])  # dot -0.6: flip
def test_continuity_reference_flips_the_first_sample_only_when_opposite(reference,
                                                                        first_sign):
    q = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0]])
    np.testing.assert_array_equal(rot.quaternion_continuity(q, reference=reference),
                                  first_sign * q)


def test_continuity_of_a_batch_is_that_of_each_member():
    rng = np.random.default_rng(7)
    q = rng.normal(size=(2, 3, 5, 4))
    reference = rng.normal(size=(2, 3, 4))
    batch = rot.quaternion_continuity(q, reference=reference)
    plain = rot.quaternion_continuity(q)
    for a, b in itertools.product(range(2), range(3)):
        np.testing.assert_array_equal(
            batch[a, b], rot.quaternion_continuity(q[a, b], reference=reference[a, b]))
        np.testing.assert_array_equal(plain[a, b], rot.quaternion_continuity(q[a, b]))


# --- continuous Euler --------------------------------------------------------

def test_continuous_euler_of_a_single_sample():
    q = rot.quaternion_from_axis_angle([1.0, 2.0, 2.0], 1.2)[None]
    np.testing.assert_allclose(rot.continuous_euler(q), rot.quaternion_to_euler(q),
                               atol=1e-15)


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_continuous_euler_follows_a_path_over_the_pole(order):
    """A path whose middle angle goes from below to beyond a quarter turn
    while the outer angles drift: the result is that path itself (the first
    solution, then its twin), for a batch of shape (2, 2) of such paths."""
    s = np.linspace(0.0, 1.0, 13)
    starts = np.array([[1.2, 1.3], [-1.25, -1.35]])
    middle = starts[..., None] + np.sign(starts)[..., None] * 0.6 * s
    outer_first = np.broadcast_to(1.0 + 0.2 * s, middle.shape)
    outer_last = np.broadcast_to(0.8 - 0.1 * s, middle.shape)
    path = np.zeros(middle.shape + (3,))
    for letter, angle in zip(order, (outer_first, middle, outer_last)):
        path[..., "XYZ".index(letter)] = angle
    q = rot.matrix_to_quaternion(rot.euler_to_matrix(path, order))
    np.testing.assert_allclose(rot.continuous_euler(q, order), path, atol=1e-9)


def test_continuous_euler_batch_starts_each_run_on_its_smaller_solution():
    """Without a reference each run starts on its own smaller solution."""
    runs = [(1.2, 0.4, 1.2), (2.8, 0.5, 2.8)]
    steps = np.linspace(0.0, 0.2, 6)
    eulers = np.array([[np.array(run) + step for step in steps] for run in runs])
    q = rot.matrix_to_quaternion(rot.euler_to_matrix(eulers))
    euler = rot.continuous_euler(q)
    np.testing.assert_allclose(euler[:, 0], [smaller_solution(*run) for run in runs],
                               atol=1e-12)
    np.testing.assert_allclose(rot.euler_to_matrix(euler), rot.euler_to_matrix(eulers),
                               atol=1e-12)


def test_continuous_euler_reference_picks_the_nearer_solution_per_run():
    """A reference picks, per run, the solution nearer to it (wrapped), then
    whole turns put the first sample within half a turn of the reference.
    With first = (1.5, 1.0, 1.5): the reference -second is nearer the first
    solution, the reference -first nearer the second."""
    first = np.array([1.5, 1.0, 1.5])
    second = np.array([1.5 - np.pi, np.pi - 1.0, 1.5 - np.pi])
    steps = np.linspace(0.0, 0.1, 4)[:, None]
    q = rot.matrix_to_quaternion(rot.euler_to_matrix(np.stack((first + steps,
                                                               first + steps))))
    reference = np.stack((-second, -first))
    euler = rot.continuous_euler(q, reference=reference)
    np.testing.assert_allclose(wrapped(euler[0, 0] - first), 0.0, atol=1e-12)
    np.testing.assert_allclose(wrapped(euler[1, 0] - second), 0.0, atol=1e-12)
    assert np.all(np.abs(euler[:, 0] - reference) <= np.pi)


def test_continuous_euler_reference_shifts_by_whole_turns_only():
    """A reference off the first sample by less than half a turn (and by two
    whole turns on z) moves the first sample by the whole turns alone."""
    angles = np.linspace(0.1, 0.5, 5)
    q = rot.quaternion_from_axis_angle([0.0, 0.0, 1.0], angles)[None]
    reference = np.array([[0.05, -0.02, 4 * np.pi + 0.1]])
    euler = rot.continuous_euler(q, reference=reference)
    expected = np.zeros((1, 5, 3))
    expected[0, :, 2] = 4 * np.pi + angles
    np.testing.assert_allclose(euler, expected, atol=1e-12)


def path_through_the_pole(order, middle):
    """Quaternions of (first, middle, 0) angles with the first angle drifting;
    a middle angle of exactly pi/2 is a sample on the gimbal pole."""
    first = 0.4 + 0.5 * np.linspace(0.0, 1.0, middle.size)
    axes = np.eye(3)[["XYZ".index(letter) for letter in order]]
    q = rot.quaternion_multiply(rot.quaternion_from_axis_angle(axes[1], middle),
                                rot.quaternion_from_axis_angle(axes[0], first))
    path = np.zeros((middle.size, 3))
    path[:, "XYZ".index(order[0])] = first
    path[:, "XYZ".index(order[1])] = middle
    return q, path


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_continuous_euler_starting_on_the_pole(order):
    """A path that starts exactly on the pole and pitches back off it stays
    on the first solution (at the pole both are the same): the path itself,
    with or without a reference a whole turn away."""
    q, path = path_through_the_pole(order, np.pi / 2 - np.linspace(0.0, 0.3, 7))
    np.testing.assert_allclose(rot.continuous_euler(q, order), path, atol=1e-9)
    reference = path[0] + np.array([2 * np.pi, 0.0, 0.0])
    np.testing.assert_allclose(rot.continuous_euler(q, order, reference=reference),
                               path + np.array([2 * np.pi, 0.0, 0.0]), atol=1e-9)


@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_continuous_euler_over_a_sample_on_the_pole(order):
    """A path over the pole with one sample exactly on it: the solution changes
    once, at the pole, and the result is the path itself."""
    middle = np.concatenate((np.pi / 2 - np.linspace(0.3, 0.05, 6), [np.pi / 2],
                             np.pi / 2 + np.linspace(0.05, 0.3, 6)))
    q, path = path_through_the_pole(order, middle)
    np.testing.assert_allclose(rot.continuous_euler(q, order), path, atol=1e-9)
