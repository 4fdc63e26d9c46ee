"""Nominal swimming and the cruise-speed solve (core/artist.py): the modules
are the free matrix's choices for the draws the simulation would give a fish
of seed NOMINAL_SEED; the nominal speed of fish whose speed is known in
closed form; with_cruise_speed's force gives the speed asked for."""

import re

import numpy as np
import pytest

from lifefish_addon.core import artist, decision
from lifefish_addon.core.motion_modules import ACCELERATION, CRUISE, NATURAL_SLOWDOWN, SLOWDOWN
from lifefish_addon.core.parameters import FishParameters, ParameterError
from lifefish_addon.core.random_streams import MODULE_CHOICE, stream_keys

CHOICE_COLUMN = decision.DECISION_CHANNELS.index(MODULE_CHOICE)


def only(module):
    """A distribution (or matrix row) that is certain of ``module``."""
    return tuple(1.0 if index == module else 0.0 for index in range(4))


def module_draws():
    """The simulation's module-choice draws of the fish of seed NOMINAL_SEED,
    one per decision."""
    draws = decision.DecisionDraws(stream_keys(np.array([artist.NOMINAL_SEED])))
    return np.array([draws.take(np.array([0]), np.array([counter]))[0, CHOICE_COLUMN]
                     for counter in range(artist.NOMINAL_DECISIONS)])


def modules_chosen_by_select_next(parameters, draws):
    """The simulation's choice (decision.select_next) for each draw: the
    first from the initial distribution, then from the current module's row."""
    initial = decision.cumulative_rows(np.array([parameters.initial_distribution]))
    rows = decision.cumulative_rows(np.array(parameters.free_transition))
    modules = [int(decision.select_next(initial, draws[:1])[0])]
    for draw in draws[1:]:
        modules.append(int(decision.select_next(rows[[modules[-1]]], np.array([draw]))[0]))
    return np.array(modules)


def cycle_from_slowdown(_draws):
    """Each module certain to follow the one before it, starting in slowdown."""
    return FishParameters().replace(
        initial_distribution=only(SLOWDOWN),
        free_transition=tuple(only((module + 1) % 4) for module in range(4)))


def draws_on_the_boundaries(draws):
    """The first draw exactly on the initial distribution's first boundary,
    the second exactly on the next row's second boundary: a draw equal to a
    cumulative probability picks the module above it."""
    rows = list(FishParameters().free_transition)
    rows[NATURAL_SLOWDOWN] = (0.0, draws[1], 1.0 - draws[1], 0.0)
    return FishParameters().replace(initial_distribution=(draws[0], 1.0 - draws[0], 0.0, 0.0),
                                    free_transition=tuple(rows))


def first_two_draws_disagree(draws):
    """An initial boundary between the first two draws: only the first draw
    decides the first module."""
    middle = 0.5 * (draws[0] + draws[1])
    return FishParameters().replace(initial_distribution=(middle, 1.0 - middle, 0.0, 0.0))


@pytest.mark.parametrize("make", [lambda _draws: FishParameters(), cycle_from_slowdown,
                                  draws_on_the_boundaries, first_two_draws_disagree],
                         ids=["default", "cycle", "boundaries", "first_draw"])
def test_nominal_modules_are_the_simulations_choices_at_their_mean_durations(make):
    draws = module_draws()
    parameters = make(draws)
    modules, seconds = artist.nominal_modules(parameters)
    np.testing.assert_array_equal(modules, modules_chosen_by_select_next(parameters, draws))
    np.testing.assert_array_equal(seconds, np.array(parameters.module_duration_s)[modules])


def kick_then_cruise(time_constant_s, kick_s, cruise_s):
    """A fish that starts with a kick and then kicks and cruises in turn, its
    force far above the thrust limit."""
    return FishParameters().replace(
        glide_time_constant_s=time_constant_s, force_n=1000.0,
        module_duration_s=(kick_s, cruise_s, cruise_s, cruise_s),
        initial_distribution=only(ACCELERATION),
        free_transition=(only(CRUISE), only(ACCELERATION), only(ACCELERATION),
                         only(ACCELERATION)))


@pytest.mark.parametrize("time_constant_s, kick_s, cruise_s", [
    (0.5, 8.0, 1.0),
    (1e-4, 0.003, 0.001),   # the counted decisions last under a second in all
])
def test_long_kicks_between_cruises_hold_the_maximum_speed(time_constant_s, kick_s, cruise_s):
    """A kick's thrust is capped where its terminal speed is the maximum
    speed (4.1, with the kick's drag B = gain / tau0); kicks many time
    constants long reach it, cruises hold it, so the mean is the maximum
    speed whatever the time scale."""
    parameters = kick_then_cruise(time_constant_s, kick_s, cruise_s)
    assert artist.nominal_speed(parameters) == pytest.approx(
        parameters.max_speed_body_lengths_per_s, rel=1e-9)


def test_a_fish_that_kicks_for_ever_swims_just_under_its_maximum_speed():
    """One endless kick from rest, 240 kicks of 8 s, is one run, counted
    whole (before, no run was counted and its speed came out as 1e302): it
    reaches the maximum speed within a few time constants and holds it."""
    parameters = kick_then_cruise(0.5, 8.0, 1.0).replace(
        free_transition=(only(ACCELERATION),) * 4)
    speed = artist.nominal_speed(parameters)
    assert speed <= parameters.max_speed_body_lengths_per_s
    assert speed == pytest.approx(parameters.max_speed_body_lengths_per_s, rel=1e-3)


def test_a_fish_that_cruises_for_ever_after_one_kick_is_counted_over_the_cruise():
    """One kick of 16 time constants, then cruise for ever: its module stops
    changing within the warm-up, so its last run, the cruise at the kick's
    final speed (the maximum), is what is counted, not the kick from rest."""
    parameters = kick_then_cruise(0.5, 8.0, 1.0).replace(
        free_transition=(only(CRUISE),) * 4)
    assert artist.nominal_speed(parameters) == pytest.approx(
        parameters.max_speed_body_lengths_per_s, rel=1e-9)


def test_a_natural_glide_slows_with_the_natural_drag():
    """One long kick to the maximum speed v, then natural slowdown for ever
    with linear drag only: the glide is counted, v tau (1 - exp(-T / tau)) / T
    over its T = 239 glides of 1 s (eq. 8 with B = 1)."""
    parameters = kick_then_cruise(0.5, 8.0, 1.0).replace(
        drag_coefficient=0.0, free_transition=(only(NATURAL_SLOWDOWN),) * 4)
    glide_s = (artist.NOMINAL_DECISIONS - 1) * 1.0
    expected = (parameters.max_speed_body_lengths_per_s * 0.5
                * (1 - np.exp(-glide_s / 0.5)) / glide_s)
    assert artist.nominal_speed(parameters) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("time_scale", [1.0, 1e-3])
def test_glides_without_drag_keep_the_speed_of_a_first_kick_from_rest(time_scale):
    """A fish at rest that kicks once (thrust F/m for the kick's duration),
    then glides and cruises in turn without drag, swims at F/m * duration
    ever after; also when its counted decisions last under a second. (The
    closed form loses digits at such a low drag: 1e-3.)"""
    durations = tuple(time_scale * seconds for seconds in FishParameters().module_duration_s)
    parameters = FishParameters().replace(
        drag_coefficient=0.0, glide_time_constant_s=1e9, max_speed_body_lengths_per_s=1e12,
        module_duration_s=durations, initial_distribution=only(ACCELERATION),
        free_transition=(only(NATURAL_SLOWDOWN), only(CRUISE), only(NATURAL_SLOWDOWN),
                         only(NATURAL_SLOWDOWN)))
    kick_speed_m_s = parameters.force_n / parameters.mass_kg * durations[ACCELERATION]
    assert artist.nominal_speed(parameters) == pytest.approx(
        kick_speed_m_s / parameters.body_length_m, rel=1e-3)


@pytest.mark.parametrize("speed", [0.3, 1.0, 4.0])
def test_the_cruise_speeds_force_gives_that_nominal_speed(speed):
    """with_cruise_speed sets force_n so that the nominal speed is the one
    asked for (to 0.1 %: 129 thrusts tried), raises the maximum speed to
    PEAK_TO_CRUISE times it where that is higher, and changes nothing else."""
    base = FishParameters()
    result = artist.with_cruise_speed(base, speed)
    assert artist.nominal_speed(result) == pytest.approx(speed, rel=1e-3)
    assert result.max_speed_body_lengths_per_s == max(
        base.max_speed_body_lengths_per_s, artist.PEAK_TO_CRUISE * speed)
    assert result.replace(force_n=base.force_n,
                          max_speed_body_lengths_per_s=base.max_speed_body_lengths_per_s) == base


def test_a_slow_fish_gets_a_slow_cruise_speed_and_keeps_its_maximum_if_asked():
    """A fish whose fastest nominal swimming is under 1 L/s still gets its
    cruise speed; without raise_max_speed the maximum speed stays."""
    slow = FishParameters().replace(max_speed_body_lengths_per_s=0.5)
    result = artist.with_cruise_speed(slow, 0.1, raise_max_speed=False)
    assert artist.nominal_speed(result) == pytest.approx(0.1, rel=1e-3)
    assert result.max_speed_body_lengths_per_s == 0.5


def test_a_cruise_speed_for_a_fish_that_never_kicks_names_the_control_and_why():
    never = FishParameters().replace(free_transition=(only(NATURAL_SLOWDOWN),) * 4,
                                     initial_distribution=only(NATURAL_SLOWDOWN))
    with pytest.raises(ParameterError, match="^" + re.escape(
            "cruise_speed_body_lengths_per_s: the fish never kicks (its free matrix "
            "never enters acceleration), so no force gives it a cruise speed") + "$"):
        artist.with_cruise_speed(never, 2.0)
