"""Artist controls (core/artist.py): each moves its measured figure in the
documented direction, over several fixed seeds; a control not moved changes
nothing; bad values are refused naming the control."""

import math

import numpy as np
import pytest

from lifefish_addon.core import analysis, artist, presets
from lifefish_addon.core.artist import ArtistControls, apply, controls_from_dict
from lifefish_addon.core.parameters import FishParameters, ParameterError
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import simulate
from lifefish_addon.core.tank import Tank
from lifefish_addon.core.water import BODY_MARGIN_BODY_LENGTHS

SEEDS = (1, 2, 3)
TANK = Tank()
FISH = 10
SECONDS = 60.0
FPS = 24


def run(parameters, seed):
    return simulate([parameters] * FISH, fish_seeds(seed, FISH), TANK, SECONDS, FPS)


def realism(trajectory, parameters):
    return analysis.realism(trajectory, np.full(FISH, parameters.fin_max_angle_rad))


def figures(controls_list, seed, figure):
    """The figure of a run for each controls of ``controls_list``."""
    values = []
    for controls in controls_list:
        parameters = apply(FishParameters(), controls)
        values.append(figure(run(parameters, seed), parameters))
    return values


def median_speed(trajectory, parameters):
    return realism(trajectory, parameters)["median_speed"]


def bursts(trajectory, parameters):
    return realism(trajectory, parameters)["bursts_per_s"]


def mean_turning_rate(trajectory, _parameters):
    return float(np.mean(analysis.turning_rate_rad_s(trajectory)))


def median_height(trajectory, parameters):
    margin = BODY_MARGIN_BODY_LENGTHS * parameters.body_length_m
    low, high = TANK.minimum_m[2] + margin, TANK.maximum_m[2] - margin
    return float(np.median((trajectory.position[..., 2] - low) / (high - low)))


def strictly_increasing(values):
    return all(a < b for a, b in zip(values, values[1:]))


# --- neutral -----------------------------------------------------------------------

def test_controls_not_moved_change_nothing():
    parameters = FishParameters()
    assert apply(parameters, ArtistControls()) == parameters
    assert ArtistControls().moved() == {}
    # The spread alone, without a depth preference, changes nothing either.
    assert apply(parameters, ArtistControls(depth_spread=0.9)) == parameters


def test_activity_and_turn_tightness_at_one_half_keep_the_parameters():
    parameters = FishParameters()
    for controls in (ArtistControls(activity=0.5), ArtistControls(turn_tightness=0.5)):
        result = apply(parameters, controls)
        for name, value in parameters.to_dict().items():
            np.testing.assert_allclose(np.asarray(getattr(result, name), float)
                                       if value is not None else 0.0,
                                       np.asarray(value, float) if value is not None else 0.0,
                                       rtol=2e-3, err_msg=name)


# --- each control moves its figure ------------------------------------------------

def test_the_cruise_speed_is_the_nominal_speed_and_raises_the_max_speed():
    for speed in (0.5, 1.0, 2.0, 4.0):
        parameters = apply(FishParameters(),
                           ArtistControls(cruise_speed_body_lengths_per_s=speed))
        assert artist.nominal_speed(parameters) == pytest.approx(speed, rel=0.01)
        assert parameters.max_speed_body_lengths_per_s >= artist.PEAK_TO_CRUISE * speed


@pytest.mark.parametrize("seed", SEEDS)
def test_cruise_speed_raises_the_median_speed(seed):
    speeds = (1.0, 2.0, 3.0)
    measured = figures([ArtistControls(cruise_speed_body_lengths_per_s=c) for c in speeds],
                       seed, median_speed)
    assert strictly_increasing(measured)
    # The median follows the control: within 35 % of it.
    for control, value in zip(speeds, measured):
        assert value == pytest.approx(control, rel=0.35)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("cruise", (None, 1.0, 2.0))
def test_activity_raises_the_bursts_per_second(seed, cruise):
    levels = [ArtistControls(activity=a, cruise_speed_body_lengths_per_s=cruise)
              for a in (0.0, 0.5, 1.0)]
    assert strictly_increasing(figures(levels, seed, bursts))


def test_activity_kicks_harder_at_the_same_nominal_speed():
    base = FishParameters()
    forces, nominal = [], []
    for activity in (0.0, 0.5, 1.0):
        parameters = apply(base, ArtistControls(activity=activity))
        forces.append(parameters.force_n)
        nominal.append(artist.nominal_speed(parameters))
    assert strictly_increasing(forces)
    np.testing.assert_allclose(nominal, artist.nominal_speed(base), rtol=0.01)


@pytest.mark.parametrize("seed", SEEDS)
def test_turn_tightness_raises_the_mean_turning_rate(seed):
    levels = [ArtistControls(turn_tightness=t) for t in (0.0, 0.5, 1.0)]
    assert strictly_increasing(figures(levels, seed, mean_turning_rate))


@pytest.mark.parametrize("seed", SEEDS)
def test_depth_preference_moves_the_median_height(seed):
    levels = [ArtistControls(depth_preference=depth, depth_spread=0.2)
              for depth in ("bottom", "mid_water", "surface")]
    heights = figures(levels, seed, median_height)
    assert strictly_increasing(heights)
    assert heights[0] < 0.35 and heights[2] > 0.65


def test_the_rules_set_the_documented_parameters():
    base = FishParameters()
    tight = apply(base, ArtistControls(turn_tightness=1.0))
    assert tight.max_angular_speed_rad_s == pytest.approx(2.0 * base.max_angular_speed_rad_s)
    assert tight.rotation_radius_m == pytest.approx(base.rotation_radius_m / math.sqrt(2.0))
    assert tight.phi_deflection_rad == pytest.approx(min(math.pi, 2.0 * base.phi_deflection_rad))
    skittish = apply(base, ArtistControls(activity=1.0))
    np.testing.assert_allclose(skittish.module_duration_s, np.array(base.module_duration_s) / 2)
    assert skittish.slowdown_translational_gain == pytest.approx(
        2.0 * base.slowdown_translational_gain)
    for name in ("free_transition", "target_transition"):
        before, after = np.array(getattr(base, name)), np.array(getattr(skittish, name))
        np.testing.assert_allclose(after.sum(axis=1), 1.0)
        assert np.all(after[:, 3] >= before[:, 3]) and np.all(after[:, 2] <= before[:, 2])
    surface = apply(base, ArtistControls(depth_preference="surface"))
    assert surface.preferred_depth_fraction == artist.DEPTH_FRACTIONS["surface"]
    assert surface.depth_spread_fraction == artist.DEFAULT_DEPTH_SPREAD
    school = presets.load_preset("neon_tetra")
    assert apply(school, ArtistControls(sociality=0.5)) == school
    loner = apply(school, ArtistControls(sociality=0.0))
    assert loner == school.replace(social_attraction_rad=0.0, social_alignment_rad=0.0,
                                   social_speed_gain=0.0)
    half = apply(school, ArtistControls(sociality=0.25))
    assert half.social_alignment_rad == pytest.approx(0.5 * school.social_alignment_rad)
    for name, value in artist.TIGHT_SCHOOL.items():
        assert getattr(apply(base, ArtistControls(sociality=1.0)), name) == pytest.approx(value)
        assert getattr(apply(base, ArtistControls(sociality=0.75)), name) == pytest.approx(
            0.5 * value)


def group_figures(parameters, seed, fish=20):
    traj = simulate([parameters] * fish, fish_seeds(seed, fish), Tank(), 90.0, 10.0, seed=seed)
    return analysis.analyze(traj)["group"]


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_sociality_takes_a_fish_out_of_its_school_or_puts_it_in_one(seed):
    school = presets.load_preset("neon_tetra")
    loner = group_figures(apply(school, ArtistControls(sociality=0.0)), seed)
    together = group_figures(school, seed)
    solitary = presets.load_preset("P3")
    alone = group_figures(solitary, seed)
    joined = group_figures(apply(solitary, ArtistControls(sociality=1.0)), seed)
    assert loner["polarisation"]["second_half_mean"] < 0.35
    assert together["polarisation"]["second_half_mean"] > 0.5
    # The paper's solitary P3, put in a school.
    assert (joined["polarisation"]["second_half_mean"]
            > alone["polarisation"]["second_half_mean"] + 0.15)
    assert (together["nearest_neighbour_body_lengths"]["median"]
            < loner["nearest_neighbour_body_lengths"]["median"])


# --- bad values ------------------------------------------------------------------------

@pytest.mark.parametrize("values, message", [
    ({"activity": 1.5}, "activity: must be at most 1"),
    ({"turn_tightness": -0.1}, "turn_tightness: must be at least 0"),
    ({"cruise_speed_body_lengths_per_s": 0.0}, "cruise_speed_body_lengths_per_s: must be "
                                               "greater than 0"),
    ({"cruise_speed_body_lengths_per_s": "fast"}, "must be a number"),
    ({"depth_preference": "sky"}, "depth_preference: must be one of surface, mid_water"),
    ({"depth_spread": math.nan}, "depth_spread: must be a finite number"),
    ({"sociality": 1.5}, "sociality: must be at most 1"),
    ({"schooling": 0.5}, "unknown artist control"),
])
def test_bad_controls_are_refused_naming_the_control(values, message):
    with pytest.raises(ParameterError, match=message):
        controls_from_dict(values)


def test_a_cruise_speed_for_a_fish_that_never_kicks_is_refused():
    never = FishParameters().replace(free_transition=((0, 1, 0, 0),) * 4,
                                     initial_distribution=(0, 1, 0, 0))
    with pytest.raises(ParameterError, match="never kicks"):
        apply(never, ArtistControls(cruise_speed_body_lengths_per_s=2.0))
