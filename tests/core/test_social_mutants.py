"""Crowding and the body walls on small hand-made schools: a body close
ahead crowds a fish whichever way it heads, one behind does not, and the
nearest body becomes a plane at its distance."""

import math

import numpy as np
import pytest

from lifefish_addon.core import perception, social

L = 0.03
SPACE_M = 0.6 * L
COS_HALF_FOV = math.cos(math.radians(60.0))     # 120 degrees of view


def crowd_of(position, forward, cos_half_fov=COS_HALF_FOV):
    position = np.array(position, float).T
    forward = np.array(forward, float).T
    count = position.shape[1]
    return social.crowding(position, forward, np.full(count, SPACE_M),
                           np.full(count, cos_half_fov))


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_body_close_ahead_crowds_the_fish_whichever_axis_it_heads_along(axis):
    """Two fish in file along ``axis``, both heading along it: the one
    behind has the other close ahead; the one in front has it behind."""
    heading = np.eye(3)[axis]
    crowd = crowd_of([np.zeros(3), 0.3 * L * heading], [heading, heading])
    assert crowd.crowded.tolist() == [True, False]
    np.testing.assert_allclose(crowd.offset_m[:, 0], 0.3 * L * heading)
    assert crowd.distance_m[0] == pytest.approx(0.3 * L)
    np.testing.assert_array_equal(crowd.offset_m[:, 1], 0.0)
    assert crowd.distance_m[1] == math.inf


def test_a_body_behind_a_diagonal_heading_does_not_crowd_the_fish():
    heading = [0.6, 0.8, 0.0]
    # Just right of the tail and a little forward in x: still behind (dot < 0).
    behind = [0.01 * L, -0.5 * L, 0.0]
    ahead = [0.3 * L, 0.4 * L, 0.0]
    crowd = crowd_of([[0, 0, 0], behind], [heading, [-1.0, 0.0, 0.0]])
    assert not crowd.crowded[0]
    crowd = crowd_of([[0, 0, 0], ahead], [heading, [1.0, 0.0, 0.0]])
    assert crowd.crowded[0]
    np.testing.assert_allclose(crowd.offset_m[:, 0], ahead)


def test_the_nearest_of_two_bodies_ahead_is_the_one_that_crowds():
    # Fish 0 has fish 1 (nearer) and fish 2 ahead; fish 1 has fish 2 ahead.
    position = [[0, 0, 0], [0.2 * L, 0.05 * L, 0], [0.45 * L, -0.05 * L, 0]]
    crowd = crowd_of(position, [[1.0, 0.0, 0.0]] * 3)
    np.testing.assert_allclose(crowd.offset_m[:, 0], position[1])
    assert crowd.distance_m[0] == pytest.approx(np.linalg.norm(position[1]))
    np.testing.assert_allclose(crowd.offset_m[:, 1], np.subtract(position[2], position[1]))
    assert crowd.crowded.tolist() == [True, True, False]


def test_the_nearest_body_is_a_wall_at_its_distance_facing_the_fish():
    position = [[0, 0, 0], [0.3 * L, 0.4 * L, 0], [3 * L, 0, 0]]
    forward = [[0.6, 0.8, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
    crowd = crowd_of(position, forward)
    walls = social.body_walls(crowd, np.array([2, 0]))
    assert walls.distance_m.shape == (1, 2) and walls.normal.shape == (3, 1, 2)
    assert walls.distance_m[0, 1] == pytest.approx(0.5 * L)
    np.testing.assert_allclose(walls.normal[:, 0, 1], [0.6, 0.8, 0.0])
    # Heading straight at it: the body is met head-on, incidence 1.
    assert walls.incidence(np.array([[0.0, 0.6], [0.0, 0.8], [0.0, 0.0]]))[0, 1] == (
        pytest.approx(1.0))
    # Fish 2 is alone: its body wall is beyond any personal space and turns nothing.
    assert walls.distance_m[0, 0] > 1e6
    np.testing.assert_array_equal(walls.normal[:, 0, 0], 0.0)
    rotation, closeness = perception.wall_turn(
        np.array([[1.0], [0.0], [0.0]]), walls.of(np.array([0])), np.array([SPACE_M]),
        np.array([COS_HALF_FOV]), np.array([1.0]), np.array([1.0]))
    np.testing.assert_array_equal(rotation, 0.0)
    assert closeness[0] == 0.0


def test_each_fish_keeps_its_own_most_influential_pairs():
    """Three query fish, the pairs shuffled: each keeps its ``count`` largest
    effects, counted within its own pairs whatever its place, and never a
    pair with no effect."""
    row = np.array([2, 0, 1, 2, 0, 1, 2, 1, 0, 2])
    effect = np.array([0.5, 0.1, 0.7, 0.9, 0.3, 0.2, 0.4, 0.6, 0.2, 0.0])
    count = np.array([1, 2, 5])[row]                # fish 0 keeps one pair, 1 two, 2 all
    picked = social._most_influential(row, effect, count)
    assert sorted(picked.tolist()) == sorted([4, 2, 7, 0, 3, 6])
