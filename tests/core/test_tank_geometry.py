"""The aquarium's geometry: a box tank's checks and inside test, the clearance of a
box with obstacles, the trilinear clearance grid, food positions and the room
warnings. Small hand-made shapes whose answers are known exactly."""

import math

import numpy as np
import pytest

from lifefish_addon.core.parameters import ParameterError
from lifefish_addon.core.tank import (Aquarium, ClearanceGrid, Tank, room_warnings,
                                      validate_food)

QUARTER_TURN_Z = ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
"""90 degrees about z: the box's x axis points along the world's y."""


def rotation_about_z(angle_rad):
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))


def linear_grid(origin_m=(-1.0, -1.0, -1.0), spacing_m=0.5, samples=5,
                gradient=(1.0, 0.0, 0.0), offset_m=0.0, name="water"):
    """A grid of the linear field offset + gradient . p, which trilinear
    interpolation reproduces exactly."""
    axes = [origin + spacing_m * np.arange(samples) for origin in origin_m]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    values = offset_m + gradient[0] * x + gradient[1] * y + gradient[2] * z
    return ClearanceGrid(origin_m, spacing_m, values, name=name)


@pytest.mark.parametrize("tank, message", [
    (Tank(center_m=(0.0, 0.0)), r"^tank: centre and size need 3 values each$"),
    (Tank(size_m=(1.0, 1.0, 1.0, 1.0)), r"^tank: centre and size need 3 values each$"),
    (Tank(center_m=(math.nan, 0.0, 0.0)), r"^tank: centre and size must be finite$"),
    (Tank(center_m=(None, 0.0, 0.0)), r"^tank: centre and size must be finite$"),
    (Tank(size_m=(1.0, None, 1.0)), r"^tank: centre and size must be finite$"),
    (Tank(size_m=(1.0, 0.0, 1.0)), r"^tank: size must be positive on every axis"),
    (Tank(rotation=((1.0, 0.0), (0.0, 1.0))), r"^tank: rotation must be a 3x3 rotation matrix$"),
    (Tank(rotation=((None, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))),
     r"^tank: rotation must be a 3x3 rotation matrix$"),
    (Tank(rotation=((2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0))),
     r"^tank: rotation must be a 3x3 rotation matrix$"),
    (Tank(rotation=((1.0, 0.3, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))),
     r"^tank: rotation must be a 3x3 rotation matrix$"),
    (Tank(rotation=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0))),
     r"^tank: rotation must be a 3x3 rotation matrix$"),
], ids=["2-centre", "4-size", "nan-centre", "missing-centre", "missing-size", "flat",
        "2x2-rotation", "missing-rotation", "scaling", "shear", "mirror"])
def test_a_tank_with_no_inside_or_a_bad_rotation_is_refused(tank, message):
    with pytest.raises(ParameterError, match=message):
        tank.validate()


@pytest.mark.parametrize("rotation", [
    rotation_about_z(math.radians(3.0)),   # its determinant rounds to just below 1
    ((1.0, 1e-7, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),   # single-precision rounding
    QUARTER_TURN_Z,
])
def test_a_rotation_within_rounding_of_orthonormal_is_accepted(rotation):
    Tank(rotation=rotation).validate()


def test_a_box_contains_its_faces_and_a_margin_shrinks_it():
    tank = Tank(size_m=(1.2, 0.5, 0.5))
    points = np.array([(0.0, 0.0, 0.0), (-0.6, 0.0, 0.0), (0.6, 0.25, -0.25),
                       (0.61, 0.0, 0.0), (0.0, -0.26, 0.0)])
    np.testing.assert_array_equal(tank.contains(points), [True, True, True, False, False])
    inward = np.array([(0.55, 0.0, 0.0), (-0.55, 0.0, 0.0), (0.45, 0.0, 0.0)])
    np.testing.assert_array_equal(tank.contains(inward, 0.1), [False, False, True])


def test_a_single_point_gives_a_single_answer():
    tank = Tank()
    assert tank.contains(np.array((0.0, 0.0, 0.0))).shape == ()
    assert bool(tank.contains(np.array((0.0, 0.0, 0.0))))
    assert not bool(tank.contains(np.array((0.0, 0.0, 1.0))))


def test_a_rotated_box_contains_points_along_its_own_axes():
    """Turned a quarter about z, the long side of the box runs along the world's y."""
    tank = Tank(center_m=(1.0, 0.0, 0.0), size_m=(1.2, 0.5, 0.5), rotation=QUARTER_TURN_Z)
    points = np.array([(1.0, 0.55, 0.0), (1.0, -0.55, 0.1), (1.55, 0.0, 0.0)])
    np.testing.assert_array_equal(tank.contains(points), [True, True, False])
    assert tank.contains(points[:2]).shape == (2,)


def test_the_clearance_of_a_box_is_the_distance_to_its_nearest_face():
    aquarium = Aquarium(Tank(size_m=(1.2, 0.5, 0.5)))
    assert float(aquarium.clearance_m(np.array((0.0, 0.0, 0.0)))) == pytest.approx(0.25)
    grid_of_points = np.array([[(0.0, 0.0, 0.0), (0.5, 0.0, 0.0)],
                               [(0.0, 0.2, 0.0), (0.7, 0.0, 0.0)]])
    np.testing.assert_allclose(aquarium.clearance_m(grid_of_points),
                               [[0.25, 0.1], [0.05, -0.1]])


def test_an_obstacle_takes_its_room_out_of_the_box():
    """An obstacle filling x > 0.3 (clearance 0.3 - x outside it) in a box."""
    obstacle = linear_grid(gradient=(-1.0, 0.0, 0.0), offset_m=0.3, name="obstacles")
    aquarium = Aquarium(Tank(size_m=(1.2, 0.5, 0.5)), obstacles=obstacle)
    points = np.array([(0.0, 0.0, 0.0), (0.2, 0.0, 0.0), (0.4, 0.0, 0.0)])
    np.testing.assert_allclose(aquarium.clearance_m(points), [0.25, 0.1, -0.1])
    np.testing.assert_array_equal(aquarium.contains(points, 0.05), [True, True, False])


def test_an_aquarium_contains_a_point_with_exactly_the_margin():
    aquarium = Aquarium(Tank(size_m=(1.0, 0.5, 0.5)))
    centre = np.array((0.0, 0.0, 0.0))
    assert bool(aquarium.contains(centre, 0.25))
    assert not bool(aquarium.contains(centre, 0.26))


def test_the_grid_gradient_is_the_slope_of_its_interpolant():
    """Inside a cell the interpolant is linear along each axis, so a central
    difference within the cell is its exact derivative."""
    rng = np.random.default_rng(7)
    grid = ClearanceGrid((0.1, -0.2, 0.3), 0.5, rng.normal(size=(3, 3, 3)))
    points = np.array([(0.3, 0.1, 0.45), (0.8, 0.5, 1.0), (0.25, 0.65, 0.55)]).T
    gradient = grid.sample(points)[1]
    step = 1e-4
    for axis in range(3):
        shift = np.zeros((3, 1))
        shift[axis] = step
        slope = (grid.sample(points + shift)[0] - grid.sample(points - shift)[0]) / (2 * step)
        np.testing.assert_allclose(gradient[axis], slope, rtol=1e-6, atol=1e-9)
    corner = grid.sample(np.array([(0.1,), (-0.2,), (0.3,)]))[0]
    np.testing.assert_allclose(corner, [grid.values_m[0, 0, 0]])


def test_a_single_precision_grid_is_interpolated_in_double_precision():
    """A grid, its origin and the points handed over in float32 give exactly what
    their float64 copies give: nothing is rounded to single precision on the way."""
    rng = np.random.default_rng(11)
    single = rng.normal(size=(3, 3, 3)).astype(np.float32)
    origin = np.array((0.1, -0.3, 0.7), np.float32)
    points = (origin[:, None] + rng.uniform(0.0, 1.0, size=(3, 20))).astype(np.float32)
    value, gradient = ClearanceGrid(origin, 0.5, single).sample(points)
    expected = ClearanceGrid(origin.astype(float), 0.5, single.astype(float)).sample(
        points.astype(float))
    np.testing.assert_array_equal(value, expected[0])
    np.testing.assert_array_equal(gradient, expected[1])


def test_points_beyond_the_grid_take_the_values_at_its_border():
    grid = linear_grid(origin_m=(0.0, 0.0, 0.0), spacing_m=0.5, samples=3)   # x in [0, 1]
    points = np.array([(-0.75, 0.5, 0.5), (1.6, 0.5, 0.5), (0.25, 0.5, 0.5)]).T
    value, gradient = grid.sample(points)
    np.testing.assert_allclose(value, [0.0, 1.0, 0.25])
    np.testing.assert_allclose(gradient[0, 2], 1.0)


@pytest.mark.parametrize("origin_m, spacing_m, values_m, message", [
    ((0.0, 0.0, 0.0), 0.5, np.zeros((4, 4)),
     r"^rock: the distance grid must be 3-D, at least 2 samples a side, got shape \(4, 4\)$"),
    ((0.0, 0.0, 0.0), 0.5, np.zeros((1, 3, 3)),
     r"^rock: the distance grid must be 3-D, at least 2 samples a side, got shape \(1, 3, 3\)$"),
    ((0.0, 0.0, 0.0), 0.5, np.full((2, 2, 2), np.nan),
     r"^rock: the distance grid must be finite$"),
    ((0.0, 0.0, 0.0), 0.0, np.zeros((2, 2, 2)),
     r"^rock: the grid spacing must be positive$"),
    ((0.0, 0.0, 0.0), -0.1, np.zeros((2, 2, 2)),
     r"^rock: the grid spacing must be positive$"),
    ((0.0, 0.0, 0.0), math.inf, np.zeros((2, 2, 2)),
     r"^rock: the grid spacing must be positive$"),
    ((0.0, 0.0), 0.5, np.zeros((2, 2, 2)),
     r"^rock: the grid origin needs 3 finite values$"),
    ((0.0, math.nan, 0.0), 0.5, np.zeros((2, 2, 2)),
     r"^rock: the grid origin needs 3 finite values$"),
])
def test_a_bad_grid_is_refused_by_name(origin_m, spacing_m, values_m, message):
    with pytest.raises(ParameterError, match=message):
        ClearanceGrid(origin_m, spacing_m, values_m, name="rock").validate()


def test_the_smallest_grid_two_samples_a_side_is_accepted():
    ClearanceGrid((0.0, 0.0, 0.0), 0.5, np.zeros((2, 2, 2))).validate()


def test_food_positions_become_a_float_array_of_points():
    food = validate_food([[0, 0, 0], [0, 0, 0]], Tank())
    assert food.dtype == np.float64 and food.shape == (2, 3)
    assert validate_food([], Tank()).shape == (0, 3)


def test_food_outside_the_water_is_named_with_its_index_and_position():
    with pytest.raises(ParameterError, match=r"^food: particle 1 at \(2\.1235, 0\.0, -0\.1\) m "
                                             r"is outside the water$"):
        validate_food([(0.0, 0.0, 0.0), (2.123456, 0.0, -0.1)], Tank())


def test_food_that_is_not_finite_is_refused():
    with pytest.raises(ParameterError, match=r"^food: positions must be finite$"):
        validate_food([(0.0, math.nan, 0.0)], Tank())


def test_a_tank_exactly_four_body_lengths_across_is_room_enough():
    aquarium = Aquarium(Tank(size_m=(2.0, 1.0, 0.5)))
    assert room_warnings([0.125], [1.0], aquarium) == []
    (line,) = room_warnings([0.25], [1.0], aquarium)
    assert line.startswith("fish 0: the water is 0.5 m across at its narrowest, "
                           "2.0 body lengths of 0.25 m; it needs at least 1 m")


def test_wall_perception_reaching_the_middle_is_warned_about():
    aquarium = Aquarium(Tank(size_m=(2.0, 1.0, 0.5)))
    assert room_warnings([0.0625], [3.9], aquarium, names=["tetra"]) == []
    (line,) = room_warnings([0.0625], [4.0], aquarium, names=["tetra"])
    assert line.startswith("tetra: it perceives the glass from 0.25 m (4 body lengths), "
                           "past the middle of water 0.5 m across")
