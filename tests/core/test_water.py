"""The water the fish's centres can use: a box tank in any orientation, water
and obstacles as clearance grids, and the walls each gives the fish."""

import numpy as np

from lifefish_addon.core.tank import Aquarium, ClearanceGrid, Tank
from lifefish_addon.core.water import (BoxWalls, BoxWater, CompositeWalls, GridWater,
                                       NormalWalls, Water)

# A tilted box: its axes (columns) in the world. World height of a point is
# the centre's plus (-dx + 2 dy + 2 dz) / 3 of its offset along the box's axes.
TILT = np.array([[2.0, -1.0, 2.0], [2.0, 2.0, -1.0], [-1.0, 2.0, 2.0]]) / 3.0
CENTER_M = np.array([0.5, -0.25, 1.0])
SIZE_M = (1.2, 0.6, 0.9)


def tilted_tank():
    return Tank(center_m=tuple(CENTER_M), size_m=SIZE_M, rotation=tuple(map(tuple, TILT)))


def world(offsets_m):
    """Offsets (3, N) from the centre along the tilted box's axes, as world points."""
    return CENTER_M[:, None] + TILT @ np.asarray(offsets_m, float)


def height_grid(heights_m, spacing_m=1.0, body_length_m=0.5, count=1):
    """Water whose clearance depends on height only: ``heights_m`` are the
    clearances at z = 0, spacing, 2 spacing, ... (trilinear in between)."""
    values = np.broadcast_to(np.asarray(heights_m, float), (2, 2, len(heights_m)))
    grid = ClearanceGrid(origin_m=(0.0, 0.0, 0.0), spacing_m=spacing_m, values_m=values.copy())
    return GridWater(grid, np.full(count, body_length_m))


def test_a_tilted_box_reaches_from_its_lowest_to_its_highest_corner():
    # Reachable half extents (0.6, 0.3, 0.45) less half a body length.
    water = BoxWater(tilted_tank(), np.array([0.1, 0.2]))
    low_m, high_m = water.height_range_m()
    reach_m = np.array([0.55 + 2 * 0.25 + 2 * 0.4, 0.5 + 2 * 0.2 + 2 * 0.35]) / 3
    assert low_m.shape == high_m.shape == (2,)
    np.testing.assert_allclose(low_m, 1.0 - reach_m, atol=1e-12)
    np.testing.assert_allclose(high_m, 1.0 + reach_m, atol=1e-12)


def test_an_upright_box_reaches_its_floor_and_lid_less_half_a_body():
    water = BoxWater(Tank(center_m=(0.0, 0.0, 0.25), size_m=(1.0, 1.0, 0.5)), np.array([0.1]))
    low_m, high_m = water.height_range_m()
    np.testing.assert_allclose(low_m, [0.05], atol=1e-12)
    np.testing.assert_allclose(high_m, [0.45], atol=1e-12)


def test_a_tilted_box_gives_each_fish_its_nearer_faces_in_the_world():
    # Reachable half extents: (0.55, 0.25, 0.4) for the first fish, (0.5, 0.2, 0.35).
    water = BoxWater(tilted_tank(), np.array([0.1, 0.2]))
    position_m = world([[0.5, -0.3], [-0.1, 0.15], [0.3, -0.3]])
    walls = water.walls(position_m, TILT[:, :2])
    np.testing.assert_allclose(walls.distance_m, [[0.05, 0.2], [0.15, 0.05], [0.1, 0.05]],
                               atol=1e-12)
    np.testing.assert_array_equal(walls.sign, [[1, -1], [-1, 1], [1, -1]])
    # Heading along the box's first axis: straight at the first fish's upper
    # face, straight away from the second fish's lower one.
    along_first_axis = np.repeat(TILT[:, :1], 2, axis=1)
    np.testing.assert_allclose(walls.incidence(along_first_axis), [[1, -1], [0, 0], [0, 0]],
                               atol=1e-12)
    # The nearest face's outward normal in the world.
    normal = walls.weighted_normal(np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]))
    np.testing.assert_allclose(normal, np.stack([TILT[:, 0], -TILT[:, 2]], axis=1), atol=1e-12)


def test_the_glass_of_a_tilted_box_holds_a_fish_on_its_face_sliding_along_it():
    water = BoxWater(tilted_tank(), np.array([0.1, 0.1]))
    # The first fish is 0.15 m past the upper face of the box's first axis,
    # heading into it at 0.6 and along it at 0.8; the second is well inside.
    position_m = world([[0.7, 0.1], [0.0, 0.1], [0.0, 0.1]])
    forward = TILT @ np.array([[0.6, 0.0], [0.8, 0.0], [0.0, 1.0]])
    held_m, along, kept, touched = water.hold(position_m, forward)
    np.testing.assert_allclose(held_m, world([[0.55, 0.1], [0.0, 0.1], [0.0, 0.1]]), atol=1e-12)
    np.testing.assert_allclose(along, np.stack([TILT[:, 1], TILT[:, 2]], axis=1), atol=1e-12)
    np.testing.assert_allclose(kept, [0.8, 1.0], atol=1e-12)
    np.testing.assert_array_equal(touched, [True, False])


def test_a_tilted_box_clamps_several_samples_per_fish_into_its_reachable_box():
    water = BoxWater(tilted_tank(), np.array([0.1, 0.2]))
    # Offsets (3, S=2, N=2) along the box's axes; the reachable half extents
    # are (0.55, 0.25, 0.4) and (0.5, 0.2, 0.35).
    offsets = np.array([[[0.9, 0.0], [-0.1, -0.6]],
                        [[0.0, 0.3], [0.1, 0.0]],
                        [[0.2, 0.0], [-0.5, 0.1]]])
    inside = np.array([[[0.55, 0.0], [-0.1, -0.5]],
                       [[0.0, 0.2], [0.1, 0.0]],
                       [[0.2, 0.0], [-0.4, 0.1]]])
    clamped_m = water.clamp(world(offsets.reshape(3, -1)).reshape(3, 2, 2))
    assert clamped_m.shape == (3, 2, 2)
    np.testing.assert_allclose(clamped_m, world(inside.reshape(3, -1)).reshape(3, 2, 2),
                               atol=1e-12)


def test_a_box_contains_its_reachable_inside_including_the_bound():
    # Reachable box +-0.375 on every axis for a 0.25 m fish.
    water = BoxWater(Tank(center_m=(0.0, 0.0, 0.0), size_m=(1.0, 1.0, 1.0)), np.full(4, 0.25))
    position_m = np.array([[0.1, 0.375, 0.376, 0.0],
                           [0.2, -0.375, 0.0, 0.0],
                           [-0.3, 0.0, 0.0, -0.5]])
    np.testing.assert_array_equal(water.contains(position_m), [True, True, False, False])


def test_a_tilted_box_contains_what_lies_inside_its_own_axes():
    water = BoxWater(tilted_tank(), np.full(3, 0.1))
    # Inside; past the second axis's upper face; in the world-aligned
    # box's corner but out of the tilted one.
    position_m = np.concatenate((world([[0.5, 0.0], [0.2, 0.3], [-0.35, 0.0]]),
                                 CENTER_M[:, None] + [[0.5], [0.2], [0.35]]), axis=1)
    np.testing.assert_array_equal(water.contains(position_m), [True, False, False])


def test_grid_water_contains_clearance_of_half_a_body_within_rounding():
    # Clearance equals height; a 0.5 m fish needs 0.25 m, less 1e-9 for rounding.
    water = height_grid([0.0, 1.0], body_length_m=0.5, count=5)
    height_m = np.array([0.5, 0.25, 0.25 - 1e-9, 0.2, 0.0])
    position_m = np.stack((np.full(5, 0.5), np.full(5, 0.5), height_m))
    np.testing.assert_array_equal(water.contains(position_m), [True, True, True, False, False])


def test_grid_water_holds_a_fish_on_the_bound_where_clearance_grows_slowly():
    # Clearance half the height: the bound for a 0.5 m fish is at z = 0.5 m.
    water = height_grid([0.0, 0.5], count=3)
    position_m = np.array([[0.5, 0.5, 0.5], [0.5, 0.5, 0.5], [0.25, 0.0, 0.75]])
    forward = np.array([[0.6, 0.6, 0.6], [0.0, 0.0, 0.0], [-0.8, -0.8, -0.8]])
    held_m, along, kept, touched = water.hold(position_m, forward)
    np.testing.assert_allclose(held_m, [[0.5, 0.5, 0.5], [0.5, 0.5, 0.5], [0.5, 0.5, 0.75]],
                               atol=1e-12)
    np.testing.assert_allclose(along, [[1.0, 1.0, 0.6], [0.0, 0.0, 0.0], [0.0, 0.0, -0.8]],
                               atol=1e-12)
    np.testing.assert_allclose(kept, [0.6, 0.6, 1.0], atol=1e-12)
    np.testing.assert_array_equal(touched, [True, True, False])


def test_grid_water_takes_a_second_step_where_the_clearance_flattens():
    # Clearance rises 0.5 per metre, then 0.125: one step along the gradient
    # from z = 0.5 stops at z = 1.125, short of the bound at z = 1.5 m.
    water = height_grid([0.0, 0.5, 0.625], body_length_m=1.125)
    held_m, _, _, touched = water.hold(np.array([[0.5], [0.5], [0.5]]), np.array([[1.0], [0.0],
                                                                                   [0.0]]))
    np.testing.assert_allclose(held_m, [[0.5], [0.5], [1.5]], atol=1e-12)
    assert touched[0]


def test_normal_walls_incidence_is_the_cosine_to_the_wall_normal():
    normal = np.array([2.0, 3.0, 6.0]) / 7
    walls = NormalWalls(distance_m=np.array([[0.1, 0.2]]),
                        normal=np.stack([normal, -normal], axis=1)[:, None, :])
    direction = np.array([[2.0, 2.0], [-1.0, -1.0], [2.0, 2.0]]) / 3
    np.testing.assert_allclose(walls.incidence(direction), [[13 / 21, -13 / 21]], atol=1e-12)
    np.testing.assert_allclose(walls.incidence(np.stack([normal, normal], axis=1)), [[1, -1]],
                               atol=1e-12)


def test_normal_walls_sum_their_normals_with_the_weights():
    # Two fish, three walls each: the first fish's along the world's axes,
    # the second's the opposite ways.
    axes = np.eye(3)[:, :, None]
    walls = NormalWalls(distance_m=np.ones((3, 2)), normal=np.concatenate((axes, -axes), axis=2))
    weight = np.array([[0.5, 1.0], [2.0, 0.0], [4.0, 3.0]])
    np.testing.assert_allclose(walls.weighted_normal(weight), [[0.5, -1.0], [2.0, 0.0],
                                                               [4.0, -3.0]])


def test_composite_walls_give_each_part_its_own_weights():
    box = BoxWalls(distance_m=np.ones((3, 1)), sign=np.array([[1.0], [-1.0], [1.0]]))
    x, y, z = np.eye(3)
    first = NormalWalls(distance_m=np.ones((2, 1)), normal=np.stack([x, y], axis=1)[:, :, None])
    second = NormalWalls(distance_m=np.ones((2, 1)), normal=np.stack([z, x], axis=1)[:, :, None])
    walls = CompositeWalls((box, first, second))
    weight = np.array([[1.0], [2.0], [3.0], [4.0], [5.0], [6.0], [7.0]])
    # Box (1, -2, 3), first (4, 5, 0), second (7, 0, 6).
    np.testing.assert_allclose(walls.weighted_normal(weight), [[12.0], [3.0], [9.0]])


def test_water_with_obstacles_contains_only_points_clear_of_both():
    # An obstacle fills x < 0 (clearance x); the box is +-0.375 for a 0.25 m fish.
    obstacle = ClearanceGrid(origin_m=(-0.5, -0.5, -0.5), spacing_m=1.0,
                             values_m=np.broadcast_to(np.array([-0.5, 0.5])[:, None, None],
                                                      (2, 2, 2)).copy(), name="obstacles")
    aquarium = Aquarium(tank=Tank(center_m=(0.0, 0.0, 0.0), size_m=(1.0, 1.0, 1.0)),
                        obstacles=obstacle)
    water = Water(aquarium, np.full(3, 0.25))
    position_m = np.array([[0.25, -0.25, 0.25], [0.0, 0.0, 0.0], [0.0, 0.0, 0.45]])
    np.testing.assert_array_equal(water.contains(position_m), [True, False, False])
