"""Neighbours on a grid, and the social heading change of a kick
(Calovi et al. 2018, Jiang et al. 2017)."""

import math

import numpy as np
import pytest

from lifefish_addon.core import social

from social_calls import L, turns


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_grid_pairs_are_every_pair_within_the_radius(seed):
    rng = np.random.default_rng(seed)
    position = rng.uniform(-0.5, 0.5, size=(3, 300))
    radius = 0.12
    grid = social.NeighbourGrid(position, radius)
    query = rng.choice(300, size=40, replace=False)
    row, neighbour, offset, distance = grid.pairs(query, np.full(40, radius))
    found = {(int(query[r]), int(n)) for r, n in zip(row, neighbour)}
    full = np.linalg.norm(position[:, query, None] - position[:, None, :], axis=0)
    expected = {(int(query[i]), int(j)) for i, j in zip(*np.nonzero(full < radius))
                if query[i] != j}
    assert found == expected
    np.testing.assert_allclose(offset, position[:, neighbour] - position[:, query[row]])
    np.testing.assert_allclose(distance, np.linalg.norm(offset, axis=0))


def one_turn(position, forward, fov=2 * math.pi, **options):
    """The turn of fish 0 with a field of view of ``fov`` (rad)."""
    return turns(position, forward, cos_half_fov=math.cos(fov / 2), **options)


def test_attraction_follows_calovis_form():
    d, psi = 4 * L, math.radians(50)
    turn = one_turn([[0, 0, 0], [d * math.cos(psi), d * math.sin(psi), 0]],
                    [[1, 0, 0], [1, 0, 0]], attraction=0.2)
    f = ((d - L) / L) / (1 + (d / (6.7 * L)) ** 2)
    expected = 0.2 * f * math.sin(psi) * (1 - 0.33 * math.cos(psi)) * (1 - 0.48 - 0.31)
    assert turn.yaw_rad[0] == pytest.approx(expected)
    # Inside the preferred distance it repels: a turn away.
    close = one_turn([[0, 0, 0], [0.3 * L, 0.3 * L, 0]], [[1, 0, 0], [1, 0, 0]],
                     attraction=0.2)
    assert close.yaw_rad[0] < 0


def test_alignment_follows_calovis_form():
    d, dphi = 3 * L, math.radians(40)
    turn = one_turn([[0, 0, 0], [0, -d, 0]], [[1, 0, 0], [math.cos(dphi), math.sin(dphi), 0]],
                    alignment=0.3)
    psi = -math.pi / 2
    expected = (0.3 * math.exp(-(d / (6.7 * L)) ** 2) * math.sin(dphi)
                * (1 + 0.3 * math.cos(2 * dphi))
                * (1 + 0.6 * math.cos(psi) - 0.32 * math.cos(2 * psi)))
    assert turn.yaw_rad[0] == pytest.approx(expected)


def test_only_the_most_influential_neighbours_count():
    fish = [[0, 0, 0], [0, 4 * L, 0], [0, -2 * L, 0], [4 * L, 0.5 * L, 0]]
    heading = [[1, 0, 0]] * 4
    each = [one_turn([fish[0], other], heading[:2], attraction=0.2).yaw_rad[0]
            for other in fish[1:]]
    strongest = np.argsort(-np.abs(each))
    one = one_turn(fish, heading, attraction=0.2, count=1).yaw_rad[0]
    two = one_turn(fish, heading, attraction=0.2, count=2).yaw_rad[0]
    assert one == pytest.approx(each[strongest[0]])
    assert two == pytest.approx(each[strongest[0]] + each[strongest[1]])


def test_neighbours_out_of_view_or_of_another_kind_do_not_count():
    fish = [[0, 0, 0], [-3 * L, 1 * L, 0]]                 # behind, a little to the left
    heading = [[1, 0, 0], [0, 1, 0]]
    assert one_turn(fish, heading, alignment=0.3).yaw_rad[0] != 0
    assert one_turn(fish, heading, alignment=0.3, fov=4.2).yaw_rad[0] == 0
    assert one_turn(fish, heading, alignment=0.3, kind=[0, 1], other=0.0).yaw_rad[0] == 0
    half = one_turn(fish, heading, alignment=0.3, kind=[0, 1], other=0.5).yaw_rad[0]
    assert half == pytest.approx(0.5 * one_turn(fish, heading, alignment=0.3).yaw_rad[0])


def test_neighbours_ahead_slow_a_lagging_fish_down_never_speed_it_past_two():
    ahead = one_turn([[0, 0, 0], [4 * L, 0, 0]], [[1, 0, 0]] * 2, speed_gain=1.0)
    behind = one_turn([[0, 0, 0], [-4 * L, 0, 0]], [[1, 0, 0]] * 2, speed_gain=1.0)
    assert ahead.speed_scale[0] > 1.0 > behind.speed_scale[0]
    far = one_turn([[0, 0, 0], [9 * L, 0, 0]], [[1, 0, 0]] * 2, speed_gain=5.0)
    assert far.speed_scale[0] == 2.0
    alone = one_turn([[0, 0, 0], [0.5, 0, 0]], [[1, 0, 0]] * 2, speed_gain=1.0)
    assert alone.speed_scale[0] == 1.0


def test_crowding_finds_the_nearest_body_in_view():
    position = np.array([[0, 0, 0], [0.4 * L, 0.1 * L, 0], [-0.3 * L, 0, 0],
                         [5 * L, 0, 0], [5 * L, 0.4 * L, 0]], float).T
    forward = np.array([[1, 0, 0]] * 5, float).T
    # 240 degrees of view: ahead and at the sides, not the 120 degrees behind.
    crowd = social.crowding(position, forward, np.full(5, 0.6 * L),
                            np.full(5, math.cos(2.1)))
    assert crowd.crowded[0] and not crowd.crowded[1] and crowd.crowded[2]
    assert crowd.crowded[3] and crowd.crowded[4]         # side by side: both see it
    np.testing.assert_allclose(crowd.offset_m[:, 0], position[:, 1])
    assert crowd.distance_m[0] == pytest.approx(np.linalg.norm(position[:, 1]))
