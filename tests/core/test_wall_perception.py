"""Walls off the heading's axis, by hand: glass to the side is seen and
turns the fish away whichever random side it drew, close corners and
double floors turn it no harder than one wall at the glass (Calovi et al.
2018: gamma_w f_w(d) O_w(theta), f_w at most 1), and the floor pitches it in
its own vertical plane."""

import math

import numpy as np
import pytest

from lifefish_addon.core import perception
from lifefish_addon.core.water import BoxWalls, NormalWalls

L = 0.06
INTERACTION_M = 2 * L
COS_HALF_FOV = math.cos(0.5 * 4.2)          # 240 degrees
GAMMA = 1.2


def heading(yaw_deg, pitch_deg=0.0):
    yaw, pitch = math.radians(yaw_deg), math.radians(pitch_deg)
    return np.array([[math.cos(pitch) * math.cos(yaw)], [math.cos(pitch) * math.sin(yaw)],
                     [math.sin(pitch)]])


def box(x=10.0, y=10.0, z=10.0, sign=(1.0, 1.0, 1.0)):
    """One fish's nearer faces at these distances, with these normal signs."""
    return BoxWalls(distance_m=np.array([[x], [y], [z]]), sign=np.array(sign)[:, None])


def turn(walls, direction, sign=1.0):
    return perception.wall_turn(direction, walls, np.array([INTERACTION_M]),
                                np.array([COS_HALF_FOV]), np.array([GAMMA]), np.array([sign]))


def o_w(theta):
    return math.sin(theta) * (1 + 0.7 * math.cos(2 * theta))


def f_w(d):
    return math.exp(-(d / INTERACTION_M) ** 2)


def test_any_wall_is_any_of_the_rows():
    flags = np.array([[True, False, False, False],
                      [False, True, False, False],
                      [False, False, True, False]])
    assert perception.any_wall(flags).tolist() == [True, True, True, False]


def test_glass_to_the_side_is_seen_when_heading_towards_it():
    walls = box(y=L)                      # the +y face near, the others far
    view = perception.see_walls(walls, heading(70), np.array([0.2]), np.array([3 * L]),
                                np.array([COS_HALF_FOV]), np.array([1 / 6.0]),
                                np.array([0.6]), 0.05)
    assert view.seen[0]
    away = perception.see_walls(walls, heading(-70), np.array([0.2]), np.array([3 * L]),
                                np.array([COS_HALF_FOV]), np.array([1 / 6.0]),
                                np.array([0.6]), 0.05)
    assert not away.seen[0]


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_side_wall_turns_the_fish_away_whatever_its_random_side(sign):
    """The +y glass at L, met at 30 degrees incidence from either side of
    its normal (headings 60 and 120 degrees): a turn of gamma f_w O_w(30
    degrees) away from it, right then left, whatever ``turn_sign``; the
    -y glass mirrors it."""
    expected = GAMMA * f_w(L) * o_w(math.radians(30))
    for walls, yaw_deg, away in ((box(y=L), 60.0, -1.0), (box(y=L), 120.0, 1.0),
                                 (box(y=L, sign=(1.0, -1.0, 1.0)), -60.0, 1.0)):
        rotation, closeness = turn(walls, heading(yaw_deg), sign)
        assert rotation[2, 0] == pytest.approx(away * expected)
        np.testing.assert_allclose(rotation[:2, 0], 0.0, atol=1e-12)
        assert closeness[0] == pytest.approx(f_w(L))


def test_the_closeness_is_that_of_the_nearest_wall_on_any_axis():
    for walls in (box(x=0.5 * L), box(y=0.5 * L), box(z=0.5 * L)):
        _, closeness = turn(walls, heading(40, 20))
        assert closeness[0] == pytest.approx(f_w(0.5 * L))


def test_a_close_corner_turns_the_fish_no_harder_than_one_wall_at_the_glass():
    """Both faces of the corner at L / 2: |W_h| = f_w sqrt 2 > 1, taken as 1.
    Heading 30 degrees, W_h at 45: theta_h = 15 degrees, whose sine counts
    as that of 30 (head-on), a turn to the right, away from the diagonal."""
    assert f_w(0.5 * L) * math.sqrt(2) > 1
    rotation, _ = turn(box(x=0.5 * L, y=0.5 * L), heading(30))
    expected = GAMMA * 1.0 * math.sin(math.radians(30)) * (1 + 0.7 * math.cos(math.radians(30)))
    assert rotation[2, 0] == pytest.approx(-expected)


def test_two_floors_close_below_pitch_the_fish_no_harder_than_one_at_the_glass():
    """A floor and a flat rock top beneath it, both facing down (W_z near
    -2, taken as -1): a fish diving 30 degrees (theta_v = 60) pitches up by
    gamma O_w(60 degrees), with no turn aside."""
    below = np.array([0.0, 0.0, -1.0])
    walls = NormalWalls(distance_m=np.array([[0.1 * L], [0.2 * L]]),
                        normal=np.stack([below, below], axis=1)[:, :, None])
    direction = heading(0, -30)
    rotation, _ = turn(walls, direction)
    assert np.linalg.norm(rotation[:, 0]) == pytest.approx(GAMMA * o_w(math.radians(60)))
    assert rotation[2, 0] == pytest.approx(0.0, abs=1e-12)
    assert rotation[1, 0] < 0                   # about the fish's left axis (+y): nose up


def test_the_floor_pitches_the_fish_in_its_own_vertical_plane():
    """Diving at 25 degrees, heading 30 degrees: the rotation is about the
    fish's left axis, so the nose rises and the compass heading stays."""
    direction = heading(30, -25)
    rotation, _ = turn(box(z=L, sign=(1.0, 1.0, -1.0)), direction)
    left = np.array([-math.sin(math.radians(30)), math.cos(math.radians(30)), 0.0])
    magnitude = GAMMA * f_w(L) * o_w(math.radians(65))
    np.testing.assert_allclose(rotation[:, 0], -magnitude * left, atol=1e-12)


def test_glass_exactly_alongside_is_neither_seen_nor_braked_for_however_near():
    """Yaw 0 beside the +y glass, 0.012 m off: closer than the 0.015 m a fish
    at 0.3 m/s covers before it reacts, so heading 1 degree into it, it must
    brake; swimming exactly along it (cos theta_w = 0), or 1 degree away,
    it sees nothing and need not brake."""
    walls = box(y=0.012)

    def view(yaw_deg):
        return perception.see_walls(walls, heading(yaw_deg), np.array([0.3]),
                                    np.array([3 * L]), np.array([COS_HALF_FOV]),
                                    np.array([1 / 6.0]), np.array([0.6]), 0.05)
    along = view(0)
    assert walls.incidence(heading(0))[1, 0] == 0.0
    assert not along.seen[0] and not along.must_brake[0] and not along.glass_ahead[0]
    assert view(1).must_brake[0]
    assert not view(-1).must_brake[0]


def test_glass_exactly_alongside_or_behind_does_not_turn_the_heading():
    """The +y glass at L: heading 1 degree into it turns the kick away (to
    the right) by gamma f_w O_w(89 degrees); exactly along it (theta_h = 90
    degrees), or 1 degree away from it, it is in view but does not turn."""
    walls = box(y=L)
    into, _ = turn(walls, heading(1))
    assert into[2, 0] == pytest.approx(-GAMMA * f_w(L) * o_w(math.radians(89)))
    assert walls.incidence(heading(0))[1, 0] == 0.0
    for yaw_deg in (0, -1):
        rotation, in_view = turn(walls, heading(yaw_deg))
        assert in_view[0] == pytest.approx(f_w(L))
        np.testing.assert_array_equal(rotation[:, 0], 0.0)
