"""The water on small hand-made cases: what the glass of an upright box and
of a clearance grid keeps of a heading, the room each fish has, and water
made of several parts (a box with obstacles, water of any shape)."""

import numpy as np
import pytest

from lifefish_addon.core.tank import Aquarium, ClearanceGrid, Tank
from lifefish_addon.core.water import BoxWater, GridWater, Water

# Reachable for a 0.2 m fish: x in [-0.4, 0.4], y in [-0.2, 0.2], z in [0.1, 0.4].
UPRIGHT = Tank(center_m=(0.0, 0.0, 0.25), size_m=(1.0, 0.6, 0.5))
BODY_M = 0.2
FLOOR_M, LID_M, SIDE_M = 0.1, 0.4, 0.4


def columns(*vectors):
    return np.array(vectors, float).T


def z_grid(clearance_m, spacing_m=1.0):
    """A grid over x, y in [0, spacing] whose clearance depends on height
    only: ``clearance_m`` at z = 0, spacing, 2 spacing, ... (linear between)."""
    values = np.broadcast_to(np.asarray(clearance_m, float), (2, 2, len(clearance_m)))
    return ClearanceGrid(origin_m=(0.0, 0.0, 0.0), spacing_m=spacing_m, values_m=values.copy())


def test_the_glass_a_fish_passes_takes_only_the_heading_into_it():
    water = BoxWater(UPRIGHT, np.full(5, BODY_M))
    position_m = columns((0.5, 0.0, 0.25), (0.5, 0.0, 0.25), (0.5, 0.0, 0.25),
                         (-0.5, 0.0, 0.25), (0.0, 0.0, 0.25))
    forward = columns((0.6, -0.8, 0.0),   # out through +x, sideways along the glass
                      (0.6, 0.0, -0.8),   # out through +x, down along the glass
                      (1.0, 0.0, 0.0),    # straight into the glass
                      (0.6, 0.8, 0.0),    # past -x but heading back in
                      (0.0, 0.0, 1.0))    # inside
    held_m, along, kept, touched = water.hold(position_m, forward)
    np.testing.assert_allclose(held_m[0], [SIDE_M, SIDE_M, SIDE_M, -SIDE_M, 0.0])
    np.testing.assert_allclose(held_m[1:], position_m[1:])
    np.testing.assert_allclose(along, columns((0, -1, 0), (0, 0, -1), (1, 0, 0),
                                              (0.6, 0.8, 0), (0, 0, 1)), atol=1e-12)
    np.testing.assert_allclose(kept, [0.8, 0.8, 0.0, 1.0, 1.0], atol=1e-12)
    np.testing.assert_array_equal(touched, [True, True, True, True, False])


def test_the_floor_or_lid_a_fish_rests_on_takes_nothing_when_it_passes_a_side():
    """A fish exactly on the floor (where the glass put it) that passes a
    side face: only the side takes its speed, as a fish on the floor that
    passes nothing keeps all of it."""
    water = BoxWater(UPRIGHT, np.full(3, BODY_M))
    position_m = columns((0.5, 0.0, FLOOR_M), (0.5, 0.0, LID_M), (0.0, 0.0, FLOOR_M))
    forward = columns((0.6, 0.0, -0.8), (0.6, 0.0, 0.8), (0.6, 0.0, -0.8))
    _, along, kept, touched = water.hold(position_m, forward)
    np.testing.assert_allclose(along, columns((0, 0, -1), (0, 0, 1), (0.6, 0, -0.8)),
                               atol=1e-12)
    np.testing.assert_allclose(kept, [0.8, 0.8, 1.0], atol=1e-12)
    np.testing.assert_array_equal(touched, [True, True, False])


def test_when_no_fish_touches_every_fish_keeps_its_whole_speed():
    forward = columns((1, 0, 0), (0, 1, 0), (0, 0, 1))
    box = BoxWater(UPRIGHT, np.full(3, BODY_M))
    grid = GridWater(z_grid([0.0, 1.0]), np.full(3, 0.5))
    for water, position_m in ((box, np.zeros((3, 3)) + [[0.0], [0.0], [0.25]]),
                              (grid, np.full((3, 3), 0.5))):
        held_m, along, kept, touched = water.hold(position_m, forward)
        assert kept.shape == touched.shape == (3,)
        np.testing.assert_array_equal(kept, np.ones(3))
        np.testing.assert_array_equal(touched, np.zeros(3, bool))
        np.testing.assert_array_equal(held_m, position_m)
        np.testing.assert_array_equal(along, forward)


def test_each_fish_has_the_room_of_its_own_reachable_box():
    body_m = np.array([0.1, 0.3])
    expected_m = [0.5 - 0.1, 0.5 - 0.3]          # the tank's height, the shortest extent
    for water in (BoxWater(UPRIGHT, body_m), Water(Aquarium(tank=UPRIGHT), body_m)):
        room_m = water.room_m()
        assert room_m.shape == (2,)
        np.testing.assert_allclose(room_m, expected_m, atol=1e-12)


def test_the_walls_of_some_fish_keep_the_tilt_of_the_box():
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 deg about z
    tank = Tank(center_m=(0.0, 0.0, 0.25), size_m=(1.0, 0.6, 0.5), rotation=tuple(map(tuple, turn)))
    water = BoxWater(tank, np.full(2, BODY_M))
    # The box's first axis is the world's y: both fish lie near its upper face.
    position_m = columns((0.0, 0.35, 0.25), (-0.1, 0.3, 0.25))
    forward = columns((0.0, 1.0, 0.0), (0.0, 1.0, 0.0))
    walls = water.walls(position_m, forward)
    second = walls.of(np.array([1]))
    np.testing.assert_allclose(second.incidence(forward[:, 1:]), [[1.0], [0.0], [0.0]],
                               atol=1e-12)
    np.testing.assert_allclose(second.weighted_normal(np.array([[1.0], [0.0], [0.0]])),
                               [[0.0], [1.0], [0.0]], atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_an_upright_box_leaves_the_coordinates_it_does_not_hold_exactly_as_they_were(seed):
    tank = Tank(center_m=(0.37, -0.71, 0.43), size_m=(1.0, 0.6, 0.5))
    water = BoxWater(tank, np.full(40, BODY_M))
    rng = np.random.default_rng(seed)
    low, high = np.array([[0.37 - 0.4], [-0.71 - 0.2], [0.43 - 0.15]]), np.array(
        [[0.37 + 0.4], [-0.71 + 0.2], [0.43 + 0.15]])
    inside_m = rng.uniform(low, high, size=(3, 40))
    np.testing.assert_array_equal(water.clamp(inside_m), inside_m)
    past_m = inside_m.copy()
    past_m[0] = 2.0                                    # every fish past the +x face
    held_m, _, _, touched = water.hold(past_m, np.tile([[1.0], [0.0], [0.0]], 40))
    assert touched.all()
    np.testing.assert_array_equal(held_m[1:], inside_m[1:])


def test_a_grid_clamp_moves_a_point_onto_the_bound_across_a_bend_in_the_clearance():
    """Clearance -1 at z = 0, 0.2 at 1, 0.3 at 2: a 0.5 m fish needs 0.25 m,
    found at z = 1.5 (the first step up the steep slope stops short at the
    bend, the second reaches it); a point with room stays as it was."""
    water = GridWater(z_grid([-1.0, 0.2, 0.3]), np.full(2, 0.5))
    position_m = columns((0.5, 0.5, 0.5), (0.5, 0.5, 1.8))
    clamped_m = water.clamp(position_m)
    np.testing.assert_allclose(clamped_m, columns((0.5, 0.5, 1.5), (0.5, 0.5, 1.8)), atol=1e-9)
    assert water.contains(clamped_m).all()


def test_a_grid_glass_takes_only_the_heading_into_it_not_the_heading_back_out():
    water = GridWater(z_grid([0.0, 1.0]), np.full(3, 0.5))   # clearance = z, bound z = 0.25
    position_m = columns((0.5, 0.5, 0.1), (0.5, 0.5, 0.1), (0.5, 0.5, 0.25))
    forward = columns((0.6, 0.0, 0.8), (0.6, 0.0, -0.8), (0.6, 0.0, -0.8))
    held_m, along, kept, touched = water.hold(position_m, forward)
    np.testing.assert_allclose(held_m[2], [0.25, 0.25, 0.25], atol=1e-12)
    np.testing.assert_allclose(along, columns((0.6, 0, 0.8), (1, 0, 0), (0.6, 0, -0.8)),
                               atol=1e-12)
    # The third fish is exactly on the bound: in the water, not touching.
    np.testing.assert_allclose(kept, [1.0, 0.6, 1.0], atol=1e-12)
    np.testing.assert_array_equal(touched, [True, True, False])


def test_grid_walls_have_unit_normals_even_where_the_clearance_grows_slowly():
    water = GridWater(z_grid([0.0, 0.5, 1.0]), np.full(1, 0.5))    # clearance = z / 2
    walls = water.walls(columns((0.5, 0.5, 1.0)), columns((1.0, 0.0, 0.0)))
    np.testing.assert_allclose(walls.normal[:, :, 0], [[0, 0], [0, 0], [-1, -1]], atol=1e-12)
    np.testing.assert_allclose(walls.distance_m[:, 0], [0.25, 0.25], atol=1e-12)


def test_on_a_flat_floor_the_probe_sees_the_same_plane_as_the_nearest_point():
    """Heading down at the floor, one body length ahead the floor is
    nearer, but its tangent plane, seen from the fish, is the same."""
    water = GridWater(z_grid([0.0, 1.0, 2.0]), np.full(2, 0.5))    # a true distance to z = 0
    position_m = columns((0.2, 0.5, 1.0), (0.5, 0.2, 1.2))
    forward = columns((0.6, 0.0, -0.8), (0.0, 0.6, -0.8))
    walls = water.walls(position_m, forward)
    np.testing.assert_allclose(walls.distance_m, [[0.75, 0.95], [0.75, 0.95]], atol=1e-12)
    np.testing.assert_allclose(walls.incidence(forward), [[0.8, 0.8], [0.8, 0.8]], atol=1e-12)


def shaped_aquarium():
    """A 2 m tall box around water whose clearance is z - 0.5 (its surface
    at z = 0.5, the box's floor at 0)."""
    tank = Tank(center_m=(0.5, 0.5, 1.0), size_m=(1.0, 1.0, 2.0))
    return Aquarium(tank=tank, water=z_grid([-0.5, 0.5, 1.5]))


def test_water_of_any_shape_gives_its_own_walls_and_glass_not_the_boxes():
    water = Water(shaped_aquarium(), np.full(2, BODY_M))
    position_m = columns((0.5, 0.5, 1.0), (0.5, 0.5, 0.4))
    forward = columns((0.0, 0.6, -0.8), (1.0, 0.0, 0.0))
    walls = water.walls(position_m, forward)
    # The surface at z = 0.5, a fish's centre 0.1 m off it: the first fish is
    # 0.4 m off its bound (seen twice), the second below it.
    np.testing.assert_allclose(walls.distance_m, [[0.4, 0.0], [0.4, 0.0]], atol=1e-12)
    np.testing.assert_allclose(walls.incidence(forward), [[0.8, 0.0], [0.8, 0.0]], atol=1e-12)
    held_m, along, kept, touched = water.hold(position_m, forward)
    np.testing.assert_allclose(held_m[2], [1.0, 0.6], atol=1e-12)
    np.testing.assert_allclose(kept, [1.0, 1.0], atol=1e-12)
    np.testing.assert_array_equal(touched, [False, True])


def rock_bed_aquarium():
    """A 1 m box whose bottom 0.3 m are rock (obstacle clearance z - 0.3)."""
    tank = Tank(center_m=(0.5, 0.5, 0.5), size_m=(1.0, 1.0, 1.0))
    return Aquarium(tank=tank, obstacles=z_grid([-0.3, 0.7]))


def test_a_box_with_obstacles_gives_the_walls_of_both():
    water = Water(rock_bed_aquarium(), np.full(2, BODY_M))
    position_m = columns((0.85, 0.5, 0.6), (0.5, 0.2, 0.5))
    forward = columns((1.0, 0.0, 0.0), (0.0, 0.0, -1.0))
    walls = water.walls(position_m, forward)
    # The box's nearer faces (x, y, z), then the rock's two planes (its top
    # 0.4 m up for a fish's centre; the second fish's probe meets it).
    np.testing.assert_allclose(walls.distance_m,
                               [[0.05, 0.4], [0.4, 0.1], [0.3, 0.4], [0.2, 0.1], [0.2, 0.1]],
                               atol=1e-12)
    np.testing.assert_allclose(walls.incidence(forward),
                               [[1, 0], [0, 0], [0, 1], [0, 1], [0, 1]], atol=1e-12)


def test_the_glass_and_the_rock_each_take_their_share_of_the_speed():
    water = Water(rock_bed_aquarium(), np.full(4, BODY_M))
    position_m = columns((0.95, 0.5, 0.6), (0.5, 0.5, 0.35), (0.95, 0.5, 0.35),
                         (0.5, 0.5, 0.6))
    forward = columns((0.6, 0.0, 0.8),      # through the glass only
                      (1.0, 0.0, 0.0),      # into the rock's top only, along it
                      (0.6, 0.64, -0.48),   # through the glass and into the rock
                      (0.0, 1.0, 0.0))      # neither
    held_m, along, kept, touched = water.hold(position_m, forward)
    np.testing.assert_allclose(held_m, columns((0.9, 0.5, 0.6), (0.5, 0.5, 0.4),
                                               (0.9, 0.5, 0.4), (0.5, 0.5, 0.6)), atol=1e-12)
    np.testing.assert_allclose(along, columns((0, 0, 1), (1, 0, 0), (0, 1, 0), (0, 1, 0)),
                               atol=1e-12)
    np.testing.assert_allclose(kept, [0.8, 1.0, 0.64, 1.0], atol=1e-12)
    np.testing.assert_array_equal(touched, [True, True, True, False])
