"""The social heading change of a kick, worked out by hand from Calovi et
al. 2018's forms (quoted in social.py): its shape in the neighbour's
heading and bearing, its independence of the fish's own heading, the pitch
towards a neighbour's elevation, the field of view in 3-D, the kind weight,
and the speed scale's weighted mean."""

import math

import numpy as np
import pytest

from lifefish_addon.core import social

from social_calls import D0, L, L_ALI, L_ATT, turns


def horizontal(yaw_deg, pitch_deg=0.0):
    yaw, pitch = math.radians(yaw_deg), math.radians(pitch_deg)
    return [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]


def f_att(d):
    return ((d - D0) / D0) / (1 + (d / L_ATT) ** 2)


def test_attraction_is_weakened_by_a_neighbour_heading_askew():
    """E_Att(dphi) = 1 - 0.48 cos dphi - 0.31 cos 2 dphi: a neighbour to the
    left (psi = 90 degrees, O_Att = 1) heading 60 or 120 degrees off."""
    d = 3 * L
    for dphi_deg, e_att in ((60.0, 1 - 0.48 * 0.5 + 0.31 * 0.5),      # 0.915
                            (120.0, 1 + 0.48 * 0.5 + 0.31 * 0.5)):    # 1.395
        turn = turns([[0, 0, 0], [0, d, 0]], [[1, 0, 0], horizontal(dphi_deg)],
                     attraction=0.2)
        assert turn.yaw_rad[0] == pytest.approx(0.2 * f_att(d) * e_att)
        assert turn.yaw_rad[0] > 0          # farther than d0: towards it, to the left


def test_alignment_is_strongest_with_a_neighbour_ahead_to_the_side():
    """E_Ali(psi) = 1 + 0.6 cos psi - 0.32 cos 2 psi, for a neighbour 60
    degrees to the left (1.46) and 120 degrees to the left (0.86)."""
    d, dphi = 2 * L, math.radians(40)
    o_ali = math.sin(dphi) * (1 + 0.3 * math.cos(2 * dphi))
    f_ali = math.exp(-(d / L_ALI) ** 2)
    for psi_deg, e_ali in ((60.0, 1 + 0.3 + 0.16), (120.0, 1 - 0.3 + 0.16)):
        psi = math.radians(psi_deg)
        turn = turns([[0, 0, 0], [d * math.cos(psi), d * math.sin(psi), 0]],
                     [[1, 0, 0], horizontal(40)], alignment=0.3)
        assert turn.yaw_rad[0] == pytest.approx(0.3 * f_ali * o_ali * e_ali)


@pytest.mark.parametrize("own_yaw_deg", [30.0, 135.0, -100.0])
def test_the_turn_and_pitch_depend_on_the_neighbour_relative_to_the_fish_only(own_yaw_deg):
    """A neighbour 50 degrees to the left, 4 L off horizontally and 1 L
    above, heading 40 degrees left of the fish: the same yaw and pitch
    whichever way the pair faces."""
    psi, dphi = math.radians(50), math.radians(40)
    bearing = math.radians(own_yaw_deg) + psi
    offset = [4 * L * math.cos(bearing), 4 * L * math.sin(bearing), L]
    d = math.sqrt(17) * L
    turn = turns([[0, 0, 0], offset], [horizontal(own_yaw_deg), horizontal(own_yaw_deg + 40)],
                 attraction=0.2, alignment=0.3)
    attraction = (0.2 * f_att(d) * math.sin(psi) * (1 - 0.33 * math.cos(psi))
                  * (1 - 0.48 * math.cos(dphi) - 0.31 * math.cos(2 * dphi)))
    alignment = (0.3 * math.exp(-(d / L_ALI) ** 2) * math.sin(dphi)
                 * (1 + 0.3 * math.cos(2 * dphi))
                 * (1 + 0.6 * math.cos(psi) - 0.32 * math.cos(2 * psi)))
    assert turn.yaw_rad[0] == pytest.approx(attraction + alignment)
    # Pitch: gamma_Att F_Att(d) sin(elevation), up towards the neighbour.
    assert turn.pitch_rad[0] == pytest.approx(0.2 * f_att(d) * (L / d))
    assert turn.pitch_rad[0] > 0


def test_a_near_neighbour_below_pitches_the_fish_away_down_is_up():
    """Inside d0 the attraction repels: a neighbour close below and to the
    left pitches the fish up, as far as gamma F_Att(d) sin(elevation)."""
    offset = [0.0, 0.4 * L, -0.3 * L]
    d = 0.5 * L
    turn = turns([[0, 0, 0], offset], [[1, 0, 0], [1, 0, 0]], attraction=0.2)
    assert turn.pitch_rad[0] == pytest.approx(0.2 * f_att(d) * (-0.3 * L / d))
    assert turn.pitch_rad[0] > 0 and turn.yaw_rad[0] < 0


def cone_neighbour(forward, angle_deg, around_deg, distance):
    """A point ``distance`` off, ``angle_deg`` from ``forward`` (unit), in the
    direction ``around_deg`` about it."""
    forward = np.asarray(forward, float)
    side = np.cross(forward, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    up = np.cross(side, forward)
    around = math.radians(around_deg)
    across = math.cos(around) * side + math.sin(around) * up
    angle = math.radians(angle_deg)
    return distance * (math.cos(angle) * forward + math.sin(angle) * across)


@pytest.mark.parametrize("around_deg", [20.0, 110.0, 200.0, 290.0])
def test_the_field_of_view_is_a_cone_about_the_pitched_heading(around_deg):
    """Half-angle 60 degrees about a heading 25 degrees to the left and 35
    up: a neighbour 50 degrees off the heading counts fully, one 70 degrees
    off not at all, whichever side of the heading it is on."""
    forward = horizontal(25, 35)
    for angle_deg, in_view in ((50.0, True), (70.0, False)):
        place = cone_neighbour(forward, angle_deg, around_deg, 4 * L)
        fish = [[0, 0, 0], place]
        heading = [forward, horizontal(60)]
        seen = turns(fish, heading, attraction=0.2, alignment=0.3, cos_half_fov=0.5)
        everywhere = turns(fish, heading, attraction=0.2, alignment=0.3)
        assert everywhere.yaw_rad[0] != 0
        assert seen.yaw_rad[0] == (everywhere.yaw_rad[0] if in_view else 0.0)


def test_a_neighbour_of_the_own_kind_counts_fully_whatever_the_other_kind_weight():
    fish = [[0, 0, 0], [L, 2 * L, 0]]
    heading = [[1, 0, 0], horizontal(30)]
    full = turns(fish, heading, attraction=0.2, alignment=0.3, kind=[1, 1], other=1.0)
    assert full.yaw_rad[0] != 0
    for other in (0.0, 0.5):
        same = turns(fish, heading, attraction=0.2, alignment=0.3, kind=[1, 1], other=other)
        assert same.yaw_rad[0] == full.yaw_rad[0]


def test_the_speed_follows_the_kind_weighted_mean_pull_of_neighbours_behind_too():
    """exp(g mean(F_Att(d) cos psi)), the mean weighted by kind: one of its
    own kind 60 degrees to the left at 4 L, one of another kind (weight
    0.5) straight behind at 2 L, out of the 240 degree view."""
    psi = math.radians(60)
    fish = [[0, 0, 0], [4 * L * math.cos(psi), 4 * L * math.sin(psi), 0], [-2 * L, 0, 0]]
    turn = turns(fish, [[1, 0, 0]] * 3, kind=[0, 0, 1], other=0.5,
                 cos_half_fov=math.cos(2.1), speed_gain=0.3)
    mean = (f_att(4 * L) * 0.5 + 0.5 * f_att(2 * L) * -1.0) / 1.5
    assert turn.speed_scale[0] == pytest.approx(math.exp(0.3 * mean))
    assert 1.0 < turn.speed_scale[0] < 2.0


def test_each_kicking_fish_keeps_its_own_strongest_neighbour():
    """Two pairs far apart, one neighbour counted: each fish turns by its
    own neighbour, as if it kicked alone."""
    far = 20 * L
    fish = [[0, 0, 0], [0, 3 * L, 0], [far, 0, 0], [far, -2 * L, 0]]
    heading = [[1, 0, 0]] * 4
    both = turns(fish, heading, kick=(0, 2), attraction=0.2, count=1)
    first = turns(fish[:2], heading[:2], attraction=0.2, count=1)
    second = turns(fish[2:], heading[2:], attraction=0.2, count=1)
    assert both.yaw_rad[0] == pytest.approx(first.yaw_rad[0]) and first.yaw_rad[0] > 0
    assert both.yaw_rad[1] == pytest.approx(second.yaw_rad[0]) and second.yaw_rad[0] < 0


def test_pairs_with_no_effect_are_never_the_most_influential():
    row = np.array([0, 0, 0, 1])
    effect = np.array([0.0, 0.4, 0.0, 0.0])
    picked = social._most_influential(row, effect, np.full(4, 3))
    assert picked.tolist() == [1]


def test_the_speed_pull_is_a_weighted_mean_so_one_fish_of_another_kind_pulls_in_full():
    """One neighbour of another kind, weight 0.5, straight ahead at 3 d0: the
    mean pull is its attraction distance, (d - d0) / d0 / (1 + (d / l_att)^2),
    whatever its weight, and the speed scale exp(gain * pull)."""
    distance, gain = 3 * D0, 0.2
    pull = ((distance - D0) / D0) / (1.0 + (distance / L_ATT) ** 2)
    for other in (0.5, 0.25, 1.0):
        result = turns([[0, 0, 0], [distance, 0, 0]], [[1, 0, 0], [1, 0, 0]], kind=[0, 1],
                       other=other, speed_gain=gain)
        np.testing.assert_allclose(result.speed_scale, [math.exp(gain * pull)], rtol=1e-12)
