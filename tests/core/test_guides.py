"""Guides and paths as plain arrays (lifefish_addon/core/guides.py): where a
directed fish aims, checked against positions worked out by hand."""

import numpy as np
import pytest

from lifefish_addon.core import guides
from lifefish_addon.core.parameters import ParameterError

CORNER = guides.Path(points_m=np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.5, 0.0]]))
"""Open: 2 m along +x, then 0.5 m along +y (2.5 m in all; legs of other
lengths than 1 m, so that a length multiplied instead of divided shows)."""
SQUARE = guides.Path(points_m=np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.5, 0.0],
                                        [0.0, 0.5, 0.0]]), cyclic=True)
"""Closed: a 2 m x 0.5 m rectangle, 5 m round."""


def aim(path, positions, lookahead, lateral=None):
    positions = np.asarray(positions, float).T
    count = positions.shape[1]
    lateral = np.zeros((2, count)) if lateral is None else np.asarray(lateral, float)
    point, finished = guides.target_on_path(path, positions, np.full(count, lookahead)
                                            if np.ndim(lookahead) == 0 else
                                            np.asarray(lookahead, float), lateral)
    return point.T, finished


def test_the_target_is_the_lookahead_past_the_nearest_point_of_the_path():
    point, finished = aim(CORNER, [[0.4, 0.1, 0.0],      # beside the first leg
                                   [1.9, -0.05, 0.0],    # round the corner
                                   [2.05, 0.25, 0.0],    # beside the second leg
                                   [-0.3, 0.0, 0.0]],    # before the start
                          [0.3, 0.4, 0.1, 0.25])
    np.testing.assert_allclose(point, [[0.7, 0.0, 0.0], [2.0, 0.3, 0.0], [2.0, 0.35, 0.0],
                                       [0.25, 0.0, 0.0]], atol=1e-12)
    assert not finished.any()


def test_past_the_end_of_an_open_path_the_target_is_its_end_and_the_fish_is_done():
    point, finished = aim(CORNER, [[2.0, 0.45, 0.0], [2.0, 0.1, 0.0]], [0.2, 0.2])
    np.testing.assert_allclose(point[0], [2.0, 0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(point[1], [2.0, 0.3, 0.0], atol=1e-12)
    assert finished.dtype == bool
    assert finished.tolist() == [True, False]


def test_the_end_reached_exactly_counts_as_done():
    _, finished = aim(CORNER, [[2.0, 0.25, 0.0]], 0.25)
    assert finished.tolist() == [True]


def test_a_closed_path_wraps_round_and_is_never_done():
    point, finished = aim(SQUARE, [[0.05, 0.25, 0.0], [1.0, 0.52, 0.0]], [0.7, 0.1])
    # On the closing leg (0, 0.5) -> (0, 0) at 4.75 m; 0.7 m on is 0.45 m into the first.
    np.testing.assert_allclose(point[0], [0.45, 0.0, 0.0], atol=1e-12)
    # On the third leg (2, 0.5) -> (0, 0.5), halfway: 0.1 m on, towards x = 0.
    np.testing.assert_allclose(point[1], [0.9, 0.5, 0.0], atol=1e-12)
    assert not finished.any()


def test_the_lateral_offset_moves_the_target_across_and_up_the_tube():
    point, _ = aim(CORNER, [[0.4, 0.0, 0.0], [2.0, 0.1, 0.0]], 0.3,
                   lateral=[[0.1, 0.1], [0.05, -0.02]])
    # Along +x the horizontal normal is -y (heading x up), the upward one +z;
    # along +y it is +x.
    np.testing.assert_allclose(point[0], [0.7, -0.1, 0.05], atol=1e-12)
    np.testing.assert_allclose(point[1], [2.1, 0.4, -0.02], atol=1e-12)


def test_a_vertical_leg_takes_x_as_its_horizontal_normal():
    rising = guides.Path(points_m=np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2.0]]))
    point, _ = aim(rising, [[0.0, 0.0, 0.2]], 0.3, lateral=[[0.1], [0.2]])
    np.testing.assert_allclose(point[0], [0.1, -0.2, 0.5], atol=1e-12)


def test_path_segments_start_at_each_point_and_close_a_cyclic_path():
    start, vector, arc = SQUARE.segments()
    np.testing.assert_allclose(start, SQUARE.points_m)
    np.testing.assert_allclose(vector[-1], [0.0, -0.5, 0.0])
    np.testing.assert_allclose(arc, [0.0, 2.0, 2.5, 4.5])
    start, vector, arc = CORNER.segments()
    assert start.shape == vector.shape == (2, 3)
    np.testing.assert_allclose(arc, [0.0, 2.0])


GUIDE = guides.Guide(time_s=np.array([0.0, 1.0, 3.0]),
                     position_m=np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [1.0, 0.0, -1.0]]),
                     influence=np.array([0.0, 1.0, 0.5]))


def test_a_guide_moves_linearly_between_its_keys_and_holds_beyond_them():
    position, influence = GUIDE.at(0.5)
    np.testing.assert_allclose(position, [0.5, 1.0, 1.5])
    assert influence == pytest.approx(0.5)
    position, influence = GUIDE.at(2.0)
    np.testing.assert_allclose(position, [1.0, 1.0, 1.0])
    assert influence == pytest.approx(0.75)
    np.testing.assert_allclose(GUIDE.at(-1.0)[0], [0.0, 0.0, 0.0])
    assert GUIDE.at(9.0)[1] == pytest.approx(0.5)
    np.testing.assert_allclose(GUIDE.positions_at(np.array([0.5, 2.0, 9.0])),
                               [[0.5, 1.0, 1.0], [1.0, 1.0, 0.0], [1.5, 1.0, -1.0]])


@pytest.mark.parametrize("changes, message", [
    ({"time_s": np.array([0.0, 1.0, 1.0])}, "increasing sample times"),
    ({"time_s": np.array([[0.0, 1.0, 2.0]])}, "increasing sample times"),
    ({"time_s": np.zeros(0), "position_m": np.zeros((0, 3)), "influence": np.zeros(0)},
     "increasing sample times"),
    ({"position_m": np.zeros((2, 3))}, "one position and one influence"),
    ({"influence": np.zeros(2)}, "one position and one influence"),
    ({"position_m": np.array([[0.0, 0.0, np.nan]] * 3)}, "must be finite"),
    ({"influence": np.array([0.0, np.inf, 0.5])}, "must be finite"),
    ({"influence": np.array([0.0, 1.5, 0.5])}, "within 0 and 1"),
    ({"influence": np.array([-0.1, 1.0, 0.5])}, "within 0 and 1"),
])
def test_a_bad_guide_is_refused_by_name(changes, message):
    guide = guides.Guide(**{"time_s": GUIDE.time_s, "position_m": GUIDE.position_m,
                            "influence": GUIDE.influence, "name": "Leader", **changes})
    with pytest.raises(ParameterError, match=f"guide 'Leader': .*{message}"):
        guide.validate()


def test_a_good_guide_and_path_pass():
    GUIDE.validate()
    CORNER.validate()
    guides.Guide(time_s=np.array([0.0]), position_m=np.zeros((1, 3)),
                 influence=np.array([1.0])).validate()


@pytest.mark.parametrize("changes, message", [
    ({"points_m": np.array([[0.0, 0.0, 0.0]])}, "at least 2 points"),
    ({"points_m": np.zeros((3, 2))}, "at least 2 points"),
    ({"points_m": np.zeros(6)}, "at least 2 points"),
    ({"points_m": np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])}, "must be finite"),
    ({"radius_m": 0.0}, "radius must be positive"),
    ({"radius_m": float("nan")}, "radius must be positive"),
    ({"points_m": np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])},
     "coincide"),
])
def test_a_bad_path_is_refused_by_name(changes, message):
    path = guides.Path(**{"points_m": CORNER.points_m, "name": "Reef run", **changes})
    with pytest.raises(ParameterError, match=f"path 'Reef run': .*{message}"):
        path.validate()


def test_disk_offsets_cover_the_unit_disk_evenly():
    draws = np.random.default_rng(4).random((2, 20000))
    offset = guides.disk_offsets(*draws)
    radius = np.hypot(*offset)
    assert radius.max() <= 1.0
    # Even over the area: a quarter of the points within half the radius,
    # each half-plane holds half.
    assert np.mean(radius < 0.5) == pytest.approx(0.25, abs=0.02)
    assert np.mean(offset[0] > 0) == pytest.approx(0.5, abs=0.02)
    assert np.mean(offset[1] > 0) == pytest.approx(0.5, abs=0.02)
    np.testing.assert_allclose(guides.disk_offsets(np.array([1.0]), np.array([0.25])),
                               [[0.0], [1.0]], atol=1e-12)


def test_ball_offsets_cover_the_unit_ball_evenly():
    draws = np.random.default_rng(5).random((3, 20000))
    offset = guides.ball_offsets(*draws)
    radius = np.linalg.norm(offset, axis=0)
    assert radius.max() <= 1.0 + 1e-12
    # An eighth of the volume lies within half the radius.
    assert np.mean(radius < 0.5) == pytest.approx(0.125, abs=0.015)
    for axis in range(3):
        assert np.mean(offset[axis] > 0) == pytest.approx(0.5, abs=0.02)
    np.testing.assert_allclose(
        guides.ball_offsets(np.array([1.0]), np.array([0.5]), np.array([0.25])),
        [[0.0], [1.0], [0.0]], atol=1e-12)
    np.testing.assert_allclose(
        guides.ball_offsets(np.array([0.125]), np.array([1.0]), np.array([0.0])),
        [[0.0], [0.0], [0.5]], atol=1e-12)


def test_on_a_sloping_leg_the_tube_normals_are_level_and_square_to_it():
    sloping = guides.Path(points_m=np.array([[0.0, 0.0, 0.0], [1.2, 0.0, 1.6]]))
    point, _ = aim(sloping, [[0.3, 0.0, 0.4]], 0.5, lateral=[[0.1], [0.2]])
    # Tangent (0.6, 0, 0.8): the horizontal normal is -y, the upward one (-0.8, 0, 0.6).
    np.testing.assert_allclose(point[0], [0.6 - 0.16, -0.1, 0.8 + 0.12], atol=1e-12)


def test_outside_a_corner_the_nearest_point_is_the_corner_itself():
    # Beyond the end of the first leg, and as far from the corner as from
    # the line of that leg: the corner (2, 0) is the nearest point, 2 m along.
    point, _ = aim(CORNER, [[2.3, -0.3, 0.0]], 0.1)
    np.testing.assert_allclose(point[0], [2.0, 0.1, 0.0], atol=1e-12)
