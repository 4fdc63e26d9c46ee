"""A run's input checks and set-up, and what the tick does at the edges: the
glass holding a fish, food eaten, a kick lasting long enough for its turn,
braking for the glass ahead, and the outputs' documented types."""

import math

import numpy as np
import pytest

from lifefish_addon.core import analysis
from lifefish_addon.core.guides import Guide
from lifefish_addon.core.motion_modules import (ACCELERATION, CRUISE, FREE_SWIMMING,
                                                SLOWDOWN, TARGET_SWIMMING)
from lifefish_addon.core.parameters import FishParameters, ParameterError
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import Simulation, simulate
from lifefish_addon.core.tank import Aquarium, Tank
from lifefish_addon.core.water import BODY_MARGIN_BODY_LENGTHS

from simulation_fixtures import (BIG_TANK, CRUISE_FIRST, FISH, GLIDE_FIRST, KICK_FIRST,
                                 SLOWDOWN_FIRST, STRAIGHT, TANK, TICK, L, first_kick_yaw)

CUBE = Tank(center_m=(0.0, 0.0, 0.0), size_m=(2.0, 2.0, 2.0))


def yaw_of(forward):
    return np.arctan2(forward[..., 1], forward[..., 0])


# --- refused input ----------------------------------------------------------------

def test_a_run_without_fish_is_refused():
    with pytest.raises(ParameterError, match=r"^no fish to simulate$"):
        Simulation([], [], TANK, 1.0, 24)


@pytest.mark.parametrize("duration_s, fps, message", [
    (0.0, 24, r"^duration_s: must be a positive number, got 0\.0$"),
    (-1, 24, r"^duration_s: must be a positive number, got -1$"),
    (1.0, -3, r"^fps: must be a positive number, got -3$"),
    (1.0, math.inf, r"^fps: must be a positive number, got inf$"),
])
def test_a_duration_or_frame_rate_that_is_not_positive_is_refused_by_name(
        duration_s, fps, message):
    with pytest.raises(ParameterError, match=message):
        Simulation([FISH], [1], TANK, duration_s, fps)


def test_invalid_fish_parameters_are_refused_naming_the_fish_and_the_parameter():
    bad = FishParameters(body_length_m=-1.0)        # the constructor does not check
    with pytest.raises(ParameterError,
                       match=r"^fish 0: body_length_m: must be greater than 0 m, got -1"):
        Simulation([bad], [1], TANK, 1.0, 24)


def test_an_invalid_fish_after_a_shared_parameter_set_is_still_refused():
    # A school shares one set (checked once); the odd one out is still checked.
    bad = FishParameters(mass_kg=0.0)
    with pytest.raises(ParameterError, match=r"^fish 2: mass_kg: "):
        Simulation([FISH, FISH, bad], fish_seeds(1, 3), TANK, 1.0, 24)


def test_kinds_of_the_wrong_length_are_refused_by_name():
    with pytest.raises(ParameterError, match=r"^kinds: need one per fish \(2\), got 1$"):
        Simulation([FISH] * 2, fish_seeds(1, 2), TANK, 1.0, 24, kinds=[0])


def test_a_guide_assignment_of_the_wrong_length_is_refused_by_name():
    with pytest.raises(ParameterError,
                       match=r"^guide_of_fish: need one per fish \(2\), got 3$"):
        Simulation([FISH] * 2, fish_seeds(1, 2), TANK, 1.0, 24, guide_of_fish=[-1, -1, -1])


@pytest.mark.parametrize("index", [-2, 1])
def test_a_guide_index_below_none_or_past_the_list_is_refused(index):
    guide = Guide(np.array([0.0, 1.0]), np.zeros((2, 3)), np.ones(2))
    with pytest.raises(ParameterError, match=rf"^guide_of_fish: fish 1 names guide or path "
                                             rf"{index}, but there are 1$"):
        Simulation([FISH] * 2, fish_seeds(1, 2), TANK, 1.0, 24, guide_list=[guide],
                   guide_of_fish=[0, index])


def test_a_tank_side_of_exactly_one_body_length_is_refused():
    # Half a body length off each side leaves no room at all.
    exact = Tank(center_m=(0.0, 0.0, 0.0), size_m=(L, 1.0, 1.0))
    with pytest.raises(ParameterError, match=r"^tank: smaller than the fish; every side "
                                             r"must be longer than one body length$"):
        Simulation([FISH], [1], exact, 1.0, 24)


# --- set-up ------------------------------------------------------------------------

def test_an_aquarium_is_taken_as_well_as_a_bare_tank():
    seeds = fish_seeds(3, 2)
    in_tank = Simulation([FISH] * 2, seeds, TANK, 0.1, 20)
    in_aquarium = Simulation([FISH] * 2, seeds, Aquarium(tank=TANK), 0.1, 20)
    np.testing.assert_array_equal(in_aquarium._body.position, in_tank._body.position)


def test_the_seed_is_recorded_and_defaults_to_zero():
    assert simulate([FISH], [1], TANK, 0.05, 20).seed == 0
    assert simulate([FISH], [1], TANK, 0.05, 20, seed=7).seed == 7


@pytest.mark.parametrize("base_seed", [1, 2, 3])
def test_random_start_headings_are_level_and_spread_evenly_round_the_circle(base_seed):
    count = 1000
    forward = Simulation([FISH] * count, fish_seeds(base_seed, count), BIG_TANK, 0.05,
                         20)._body.forward.T
    np.testing.assert_allclose(forward[:, 2], 0.0, atol=1e-12)
    yaw = yaw_of(forward)
    quadrant = np.floor((yaw + math.pi) / (0.5 * math.pi)).astype(int) % 4
    share = np.bincount(quadrant, minlength=4) / count
    np.testing.assert_allclose(share, 0.25, atol=0.05)


def test_start_pitch_and_speed_beyond_their_limits_are_brought_within_them():
    fish = [FISH, FISH]
    run = simulate(fish, fish_seeds(1, 2), BIG_TANK, 0.05, 20,
                   initial_position_m=np.zeros((2, 3)), initial_yaw_rad=[0.0, 0.0],
                   initial_pitch_rad=[2.0, -2.0], initial_speed_m_s=[5.0, -0.1])
    pitch = np.arcsin(analysis.heading(run)[:, 0, 2])
    np.testing.assert_allclose(pitch, [FISH.max_pitch_rad, -FISH.max_pitch_rad], atol=1e-9)
    np.testing.assert_allclose(run.speed[:, 0], [FISH.max_speed_m_s, 0.0], atol=1e-12)


def test_start_values_left_out_give_a_level_fish_at_rest_that_is_not_turning():
    run = simulate([FISH] * 2, fish_seeds(4, 2), TANK, 0.05, 20)
    np.testing.assert_allclose(analysis.heading(run)[:, 0, 2], 0.0, atol=1e-12)
    np.testing.assert_array_equal(run.speed[:, 0], 0.0)
    np.testing.assert_array_equal(run.yaw_rate[:, 0], 0.0)
    np.testing.assert_array_equal(run.pitch_rate[:, 0], 0.0)


def test_outputs_counting_and_naming_things_are_integers():
    food = [[0.5 * L + 0.3 * L, 0.0, 0.0], [0.0, 1.0, 0.0]]
    run = simulate([FISH.replace(force_n=0.0)], [1], BIG_TANK, 0.1, 20,
                   food_positions_m=food, initial_position_m=np.zeros((1, 3)),
                   initial_yaw_rad=[0.0])
    for name in ("module", "swimming_mode", "food_eaten_by", "constraint_hits"):
        assert np.issubdtype(getattr(run, name).dtype, np.integer), name
    assert run.decision_from[0] == -1          # the first decision has no module before


def test_a_run_without_food_records_no_food_positions():
    run = simulate([FISH], [1], TANK, 0.05, 20)
    assert run.food_position.shape == (0, 3)
    assert run.food_eaten_time.shape == (0,) and run.food_eaten_by.shape == (0,)


# --- food ------------------------------------------------------------------------

def test_eaten_food_is_gone_for_a_second_fish_chasing_it_and_uneaten_food_has_no_time():
    # Fish 0 holds still with the food just ahead of its snout; fish 1, 0.15 m
    # behind, sees the same particle and chases it. A particle far away stays.
    still = FISH.replace(force_n=0.0)
    food = [[0.8 * L, 0.0, 0.0], [0.0, 50.0, 0.0]]
    run = simulate([still, still], fish_seeds(1, 2), BIG_TANK, 0.3, 20,
                   food_positions_m=food, initial_position_m=[[0.0, 0.0, 0.0],
                                                              [-0.15, 0.0, 0.0]],
                   initial_yaw_rad=[0.0, 0.0])
    assert run.food_eaten_by.tolist() == [0, -1]
    assert run.food_eaten_time[0] == pytest.approx(TICK)
    assert run.food_eaten_time.shape == (2,) and math.isnan(run.food_eaten_time[1])
    assert run.swimming_mode[1, 0] == TARGET_SWIMMING
    # Once the particle is gone, nothing is left for the chaser to chase.
    assert np.all(run.swimming_mode[1, 2:] == FREE_SWIMMING)


# --- the glass -----------------------------------------------------------------------

def test_the_glass_holds_a_kicking_fish_and_turns_its_heading_along_at_the_turn_limit():
    # A blind fish kicks at 0.5 rad to the +x glass, its aim not turned by the
    # glass; it can turn 0.1 rad a tick.
    # The second fish is the same fish with its yaw given one turn further.
    fish = STRAIGHT.replace(initial_distribution=KICK_FIRST, max_angular_speed_rad_s=2.0,
                            wall_repulsion_rad=0.0, module_duration_s=(2.0, 0.45, 0.6, 0.3))
    bound = 1.0 - BODY_MARGIN_BODY_LENGTHS * L
    limit = 2.0 * TICK
    run = simulate([fish, fish], [5, 5], CUBE, 0.5, 20,
                   initial_position_m=[[bound - 0.01, -0.5, 0.0], [bound - 0.01, 0.3, 0.0]],
                   initial_yaw_rad=[0.5, 0.5 + 2.0 * math.pi],
                   initial_speed_m_s=[0.3, 0.3])
    x = run.position[0, :, 0]
    at_glass = np.abs(x - bound) < 1e-12
    first = int(np.argmax(at_glass))            # sample after the first tick it touched
    assert first >= 1 and not at_glass[:first].any()
    assert np.all(x <= bound + 1e-12)
    # Held on the glass, counted each tick it acts (the last tick, run for
    # the last sample, may touch too).
    assert at_glass.sum() >= 3
    assert at_glass.sum() <= run.constraint_hits[0] <= at_glass.sum() + 1
    heading = analysis.heading(run)[0]
    yaw = yaw_of(heading)
    # Not turning before, the heading turns along the glass by the limit...
    assert yaw[first - 1] == pytest.approx(0.5, abs=1e-9)
    assert yaw[first] == pytest.approx(0.5 + limit, abs=1e-9)
    np.testing.assert_allclose(heading[:, 2], 0.0, atol=1e-9)
    # ...never faster, and the turn it was making stops there.
    assert np.all(np.abs(np.diff(yaw)) <= limit + 1e-9)
    assert run.yaw_rate[0, first] == 0.0 and run.pitch_rate[0, first] == 0.0
    # The speed into the glass is gone: only the share along it is kept.
    assert run.speed[0, first] < 0.6 * run.speed[0, first - 1]
    # A yaw one turn further is the same heading: the same swim.
    np.testing.assert_allclose(run.position[1, :, 0], x, atol=1e-9)
    np.testing.assert_allclose(run.position[1, :, 1] - 0.3, run.position[0, :, 1] + 0.5,
                               atol=1e-9)
    assert run.constraint_hits[1] == run.constraint_hits[0]


def test_the_glass_holding_one_fish_leaves_a_turning_fish_in_open_water_as_it_was():
    held = STRAIGHT.replace(initial_distribution=KICK_FIRST, wall_repulsion_rad=0.0,
                            module_duration_s=(2.0, 0.45, 0.6, 0.3))
    turning = FISH.replace(initial_distribution=KICK_FIRST)
    bound = 1.0 - BODY_MARGIN_BODY_LENGTHS * L
    options = dict(initial_yaw_rad=[0.0], initial_speed_m_s=[0.2])
    alone = simulate([turning], [3], CUBE, 0.5, 20, initial_position_m=[[0.0, 0.0, 0.0]],
                     **options)
    together = simulate([held, turning], [5, 3], CUBE, 0.5, 20,
                        initial_position_m=[[bound - 0.01, 0.0, 0.5], [0.0, 0.0, 0.0]],
                        initial_yaw_rad=[0.5, 0.0], initial_speed_m_s=[0.3, 0.2])
    assert together.constraint_hits[0] >= 3 and np.abs(alone.yaw_rate[0]).max() > 0.1
    np.testing.assert_array_equal(together.position[1], alone.position[0])
    np.testing.assert_array_equal(together.yaw_rate[1], alone.yaw_rate[0])


def test_a_kick_towards_the_glass_is_not_ended_by_it_but_a_glide_is():
    # The glass lies 0.4 m ahead, in view (20 body lengths); a kick lasts its
    # 0.3 s, a glide heading in is cut short by the glass ahead or braking.
    seeing = STRAIGHT.replace(wall_perception_body_lengths=20.0, wall_lookahead_s=2.0,
                              module_duration_s=(0.3, 0.3, 0.6, 0.3))
    start = [[1.0 - BODY_MARGIN_BODY_LENGTHS * L - 0.4, 0.0, 0.0]]
    kick = simulate([seeing.replace(initial_distribution=KICK_FIRST)], [1], CUBE, 0.3, 20,
                    initial_position_m=start, initial_yaw_rad=[0.0],
                    initial_speed_m_s=[0.3])
    assert kick.decision_to[0] == ACCELERATION
    assert kick.decision_time[1] == pytest.approx(0.3)
    glide = simulate([seeing.replace(initial_distribution=GLIDE_FIRST)], [1], CUBE, 0.3, 20,
                     initial_position_m=start, initial_yaw_rad=[0.0],
                     initial_speed_m_s=[0.3])
    assert glide.decision_time[1] < 0.3 - 1e-9


def test_a_fish_that_keeps_personal_space_still_brakes_for_the_glass():
    fish = STRAIGHT.replace(initial_distribution=GLIDE_FIRST, wall_lookahead_s=0.0,
                            drag_coefficient=0.0, module_duration_s=(0.15, 2.0, 0.6, 0.3),
                            personal_space_body_lengths=1.0)
    bound = 1.0 - BODY_MARGIN_BODY_LENGTHS * L
    run = simulate([fish], [1], CUBE, 1.0, 20, initial_position_m=[[bound - 0.2, 0.0, 0.0]],
                   initial_yaw_rad=[0.0], initial_speed_m_s=[0.4])
    assert SLOWDOWN in run.decision_to.tolist()


# --- module choice --------------------------------------------------------------------

@pytest.mark.parametrize("first, turn_lasts", [(KICK_FIRST, True), (SLOWDOWN_FIRST, False),
                                               (CRUISE_FIRST, False)])
def test_a_kick_lasts_one_tick_longer_than_its_turn_other_modules_their_duration(
        first, turn_lasts):
    # Food a metre to the left: the module aims a quarter turn round; at
    # 5 rad/s, 0.25 rad a tick, the turn takes ceil(6.28) = 7 ticks.
    fish = STRAIGHT.replace(initial_distribution=first, max_angular_speed_rad_s=5.0,
                            food_perception_body_lengths=30.0,
                            module_duration_s=(0.1, 0.1, 0.1, 0.1))
    run = simulate([fish], [1], BIG_TANK, 0.5, 20, food_positions_m=[[0.0, 1.0, 0.0]],
                   initial_position_m=np.zeros((1, 3)), initial_yaw_rad=[0.0],
                   initial_speed_m_s=[0.1])
    assert run.swimming_mode[0, 0] == TARGET_SWIMMING
    expected_ticks = math.ceil(0.5 * math.pi / (5.0 * TICK)) + 1 if turn_lasts else 2
    assert run.decision_time[1] == pytest.approx(expected_ticks * TICK)


@pytest.mark.parametrize("base_seed", [1, 2])
def test_the_force_of_each_kick_varies_by_its_jitter(base_seed):
    fish = STRAIGHT.replace(force_n=0.005, initial_distribution=KICK_FIRST, force_jitter=0.5)
    count = 3
    run = simulate([fish] * count, fish_seeds(base_seed, count), BIG_TANK, 0.005, 200,
                   initial_position_m=[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
                   initial_yaw_rad=[0.0] * count, initial_speed_m_s=[0.0] * count)
    ratio = (run.speed[:, 1] / run.time[1]) / (fish.force_n / fish.mass_kg)      # eq. 8
    assert np.all((ratio > 0.5 * 0.97) & (ratio < 1.5 * 1.03))
    assert np.ptp(ratio) > 0.05


def test_a_cruise_behind_its_guide_holds_up_to_twice_its_start_speed_and_no_more():
    # The guide is far ahead: the cruise speed is the start speed times the
    # catch-up limit. A second fish deciding often changes nothing of it.
    guide = Guide(np.array([0.0, 10.0]), np.array([[50.0, 0.0, 0.0]] * 2), np.ones(2))
    chaser = STRAIGHT.replace(initial_distribution=CRUISE_FIRST,
                              module_duration_s=(0.15, 0.45, 0.6, 0.3))
    busy = STRAIGHT.replace(initial_distribution=KICK_FIRST,
                            module_duration_s=(0.05, 0.05, 0.05, 0.05))
    run = simulate([chaser, busy], fish_seeds(1, 2), BIG_TANK, 0.6, 20,
                   initial_position_m=[[0.0, 0.0, 0.0], [0.0, 5.0, 0.0]],
                   initial_yaw_rad=[0.0, 0.0], initial_speed_m_s=[0.05, 0.05],
                   guide_list=[guide], guide_of_fish=[0, -1])
    cruising = run.module[0] == CRUISE
    assert cruising[:12].all()
    speed = run.speed[0, :12]
    assert np.all(speed <= 0.1 * (1 + 1e-9))
    assert speed[-1] > 0.07
    assert np.sum(run.decision_fish == 1) >= 10


# --- neighbours -------------------------------------------------------------------------

def test_a_fish_of_another_kind_with_no_weight_does_not_attract():
    attracted = STRAIGHT.replace(social_attraction_rad=0.5, other_kind_weight=0.0)
    beside = [0.0, 9.0 * L, 0.0]
    assert first_kick_yaw(attracted, beside, kinds=[0, 0]) > 0.05
    assert abs(first_kick_yaw(attracted, beside, kinds=[2, 1])) < 1e-9


def test_the_neighbours_pull_on_speed_alone_makes_a_fish_social():
    # No attraction or alignment: only the speed gain; a neighbour ahead
    # changes the cruise's speed from the lone fish's.
    pulled = STRAIGHT.replace(social_speed_gain=0.5, initial_distribution=CRUISE_FIRST)
    alone = simulate([pulled], [1], BIG_TANK, 0.3, 20, initial_position_m=np.zeros((1, 3)),
                     initial_yaw_rad=[0.0], initial_speed_m_s=[0.1])
    together = simulate([pulled, pulled.replace(force_n=0.0)], fish_seeds(1, 2), BIG_TANK,
                        0.3, 20, initial_position_m=[[0.0, 0.0, 0.0], [4.0 * L, L, 0.0]],
                        initial_yaw_rad=[0.0, 0.0], initial_speed_m_s=[0.1, 0.0])
    assert abs(together.speed[0, -1] - alone.speed[0, -1]) > 1e-3
