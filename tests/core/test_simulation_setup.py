"""Setting up a run: where the fish start, the start values given for them,
the depth band they keep to, and the per-fish quantities taken from their
parameters (drag, mass, reach of the senses, the neighbours)."""

import math

import numpy as np
import pytest

from lifefish_addon.core import analysis
from lifefish_addon.core.motion_modules import (ACCELERATION, FREE_SWIMMING, SLOWDOWN,
                                                TARGET_SWIMMING)
from lifefish_addon.core.parameters import ParameterError
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import Simulation, simulate
from lifefish_addon.core.tank import Tank
from lifefish_addon.core.water import BODY_MARGIN_BODY_LENGTHS

from simulation_fixtures import (BIG_TANK, FISH, GLIDE_FIRST, KICK_FIRST, L, STRAIGHT,
                                 TANK, TICK, first_kick_yaw)


def starts(fish, seeds, tank):
    """(N, 3) the positions the fish start at (no step simulated)."""
    return Simulation(fish, seeds, tank, 0.05, 20)._body.position.T.copy()


def clearance(position, tank):
    """(N, 3) distance of each start from the nearer glass along each axis."""
    return np.minimum(position - tank.minimum_m, tank.maximum_m - position)


# --- random starts ------------------------------------------------------------

@pytest.mark.parametrize("base_seed", [1, 2, 3])
def test_random_starts_fill_the_water_up_to_one_and_a_half_body_lengths_off_the_glass(
        base_seed):
    count = 200
    position = starts([FISH] * count, fish_seeds(base_seed, count), TANK)
    off_glass = clearance(position, TANK)
    assert np.all(off_glass >= 1.5 * L - 1e-12)
    # Every side has starts near that margin, not only the middle of the tank.
    for axis in range(3):
        low_side = position[:, axis] - TANK.minimum_m[axis]
        high_side = TANK.maximum_m[axis] - position[:, axis]
        assert low_side.min() < 2.2 * L and high_side.min() < 2.2 * L, axis


def test_a_fish_starts_where_its_own_seed_puts_it_whoever_else_swims():
    seeds = fish_seeds(7, 3)
    together = starts([FISH] * 3, seeds, TANK)
    alone = starts([FISH], seeds[1:2], TANK)
    np.testing.assert_array_equal(together[1], alone[0])
    assert len({tuple(row) for row in together}) == 3


@pytest.mark.parametrize("base_seed", [4, 5])
def test_in_a_small_tank_random_starts_still_keep_one_and_a_half_body_lengths_off(base_seed):
    # A quarter of this tank is less than 1.5 body lengths on every axis.
    small = Tank(center_m=(0.0, 0.0, 0.125), size_m=(0.3, 0.3, 0.25))
    position = starts([FISH] * 60, fish_seeds(base_seed, 60), small)
    assert np.all(clearance(position, small) >= 1.5 * L - 1e-12)


@pytest.mark.parametrize("base_seed", [6, 7, 8])
def test_water_with_next_to_no_room_for_a_start_is_refused(base_seed):
    # Less than a micrometre of water lies 1.5 body lengths off the floor
    # and the surface: the random starts do not find it.
    shallow = Tank(center_m=(0.0, 0.0, 0.0), size_m=(1.2, 0.6, 3.0 * L + 2e-7))
    with pytest.raises(ParameterError, match=r"^fish 0: found no free water"):
        starts([FISH], fish_seeds(base_seed, 1), shallow)


def test_a_tank_too_low_for_any_start_names_the_first_fish_and_its_clearance():
    low_tank = Tank(center_m=(0.0, 0.0, 0.0), size_m=(1.2, 0.6, 0.15))
    longer = FISH.replace(body_length_m=0.07)
    with pytest.raises(ParameterError) as error:
        starts([FISH, longer], fish_seeds(1, 2), low_tank)
    assert str(error.value).startswith(
        f"fish 0: found no free water {1.5 * L:.3g} m from the glass")
    assert "too small or too crowded" in str(error.value)


# --- given starts ---------------------------------------------------------------

def test_given_start_position_heading_and_speed_are_used_as_given():
    position = np.array([[0.1, -0.05, 0.2], [-0.3, 0.1, 0.3]])
    yaw, pitch, speed = np.array([1.0, -2.5]), np.array([0.2, -0.1]), np.array([0.1, 0.0])
    run = simulate([FISH] * 2, fish_seeds(3, 2), TANK, 0.05, 20, initial_position_m=position,
                   initial_yaw_rad=yaw, initial_pitch_rad=pitch, initial_speed_m_s=speed)
    np.testing.assert_allclose(run.position[:, 0], position, atol=1e-12)
    forward = analysis.heading(run)[:, 0]
    np.testing.assert_allclose(np.arctan2(forward[:, 1], forward[:, 0]), yaw, atol=1e-9)
    np.testing.assert_allclose(np.arcsin(forward[:, 2]), pitch, atol=1e-9)
    np.testing.assert_allclose(run.speed[:, 0], speed, atol=1e-12)


def test_one_fish_takes_plain_numbers_and_integer_positions():
    run = simulate([FISH], [5], TANK, 0.05, 20, initial_position_m=[[0, 0, 0.25]],
                   initial_yaw_rad=0.5, initial_pitch_rad=0.1, initial_speed_m_s=0.05)
    np.testing.assert_allclose(run.position[0, 0], (0.0, 0.0, 0.25), atol=1e-12)
    forward = analysis.heading(run)[0, 0]
    assert math.atan2(forward[1], forward[0]) == pytest.approx(0.5, abs=1e-9)
    assert run.speed[0, 0] == pytest.approx(0.05, abs=1e-12)


@pytest.mark.parametrize("name", ["initial_yaw_rad", "initial_pitch_rad",
                                  "initial_speed_m_s"])
def test_a_missing_or_wrong_number_of_start_values_is_refused_by_name(name):
    for values in ([0.0, None], [0.0, math.nan], [0.0, 0.1, 0.2]):
        with pytest.raises(ParameterError, match=rf"^{name}: need 2 finite values"):
            Simulation([FISH] * 2, fish_seeds(1, 2), TANK, 0.1, 20, **{name: values})


def test_a_start_position_of_the_wrong_shape_is_refused_by_name():
    with pytest.raises(ParameterError, match=r"^initial_position_m: need shape \(2, 3\)"):
        Simulation([FISH] * 2, fish_seeds(1, 2), TANK, 0.1, 20,
                   initial_position_m=[0.0, 0.0, 0.2])


@pytest.mark.parametrize("value", [math.nan, math.inf, None])
def test_a_start_position_that_is_not_a_number_is_refused_by_name(value):
    with pytest.raises(ParameterError, match=r"^initial_position_m: must be finite$"):
        Simulation([FISH], [1], TANK, 0.1, 20, initial_position_m=[[0.0, value, 0.2]])


def test_a_start_outside_the_water_is_refused_naming_the_fish_and_where_it_is():
    position = [[0.0, 0.0, 0.2], [2.000049, -0.05, 0.123456]]
    with pytest.raises(ParameterError) as error:
        Simulation([FISH] * 2, fish_seeds(1, 2), TANK, 0.1, 20, initial_position_m=position)
    assert str(error.value) == "fish 1: starts at (2.0, -0.05, 0.1235) m, outside the water"


# --- the preferred depth band ------------------------------------------------------

def test_the_depth_band_lies_where_each_fish_prefers_in_the_height_it_can_reach():
    raised = Tank(center_m=(0.0, 0.0, 1.0), size_m=(1.2, 0.6, 0.5))      # floor at 0.75 m
    low_swimmer = FISH.replace(preferred_depth_fraction=0.25, depth_spread_fraction=0.2,
                               depth_approach_body_lengths=3.0)
    high_swimmer = FISH.replace(body_length_m=0.08, preferred_depth_fraction=0.9,
                                depth_spread_fraction=0.1, depth_approach_body_lengths=5.0)
    fish = [low_swimmer, high_swimmer, FISH]
    band_low, band_high, approach = Simulation(fish, fish_seeds(2, 3), raised, 0.1, 20,
                                               initial_position_m=np.zeros((3, 3)) + (0, 0, 1)
                                               )._depth_band
    for index, (p, low, high) in enumerate(zip(fish[:2], band_low, band_high)):
        margin = BODY_MARGIN_BODY_LENGTHS * p.body_length_m
        bottom, surface = 0.75 + margin, 1.25 - margin       # where the centre can go
        centre = bottom + p.preferred_depth_fraction * (surface - bottom)
        width = p.depth_spread_fraction * (surface - bottom)
        assert low == pytest.approx(centre - 0.5 * width, abs=1e-12), index
        assert high == pytest.approx(centre + 0.5 * width, abs=1e-12), index
        assert approach[index] == pytest.approx(
            p.depth_approach_body_lengths * p.body_length_m, abs=1e-12)
    assert math.isnan(band_low[2]) and math.isnan(band_high[2])


# --- per-fish quantities from the parameters --------------------------------------------

def test_a_kick_from_rest_accelerates_at_force_over_mass():
    fish = STRAIGHT.replace(force_n=0.005, initial_distribution=KICK_FIRST)
    run = simulate([fish], [1], BIG_TANK, 0.005, 200, initial_position_m=np.zeros((1, 3)),
                   initial_yaw_rad=[0.0], initial_speed_m_s=[0.0])
    acceleration = run.speed[0, 1] / run.time[1]                        # eq. 8
    assert acceleration == pytest.approx(fish.force_n / fish.mass_kg, rel=0.03)


def test_a_strong_kick_drives_the_fish_up_to_its_maximum_speed_and_no_faster():
    fish = STRAIGHT.replace(force_n=1.0, initial_distribution=KICK_FIRST,
                            module_duration_s=(1.0, 0.45, 0.6, 0.3))
    run = simulate([fish], [1], BIG_TANK, 0.95, 20, initial_position_m=np.zeros((1, 3)),
                   initial_speed_m_s=[0.0])
    assert run.speed.max() <= fish.max_speed_m_s * (1 + 1e-9)
    assert run.speed[0, -1] >= 0.98 * fish.max_speed_m_s


def test_a_glide_without_quadratic_drag_decays_with_the_glide_time_constant():
    fish = STRAIGHT.replace(drag_coefficient=0.0, initial_distribution=GLIDE_FIRST,
                            module_duration_s=(0.15, 2.0, 0.6, 0.3))
    run = simulate([fish], [1], BIG_TANK, 1.0, 10, initial_position_m=np.zeros((1, 3)),
                   initial_speed_m_s=[0.2])
    expected = 0.2 * np.exp(-run.time / fish.glide_time_constant_s)
    np.testing.assert_allclose(run.speed[0], expected, rtol=1e-3)


def test_inertia_follows_the_mass_and_the_rotation_radius():
    fish = [FISH, FISH.replace(mass_kg=0.01, rotation_radius_m=0.3)]
    derived = Simulation(fish, fish_seeds(1, 2), TANK, 0.1, 20)._fish
    for index, p in enumerate(fish):
        assert derived.inverse_inertia[index] == pytest.approx(         # I = m r^2, eq. 9
            1.0 / (p.mass_kg * p.rotation_radius_m ** 2), rel=1e-12)


@pytest.mark.parametrize("max_turn_rad_s", [4.0, 6.0])
def test_a_glide_straight_at_the_glass_brakes_when_its_turning_room_runs_out(max_turn_rad_s):
    # Heading straight in, the fish needs its turning radius v / omega_max,
    # plus a tick's travel, to turn along the glass.
    fish = STRAIGHT.replace(initial_distribution=GLIDE_FIRST, wall_lookahead_s=0.0,
                            drag_coefficient=0.0, module_duration_s=(0.15, 2.0, 0.6, 0.3),
                            max_angular_speed_rad_s=max_turn_rad_s)
    tank = Tank(center_m=(0.0, 0.0, 0.0), size_m=(2.0, 2.0, 2.0))
    bound = 1.0 - BODY_MARGIN_BODY_LENGTHS * L
    run = simulate([fish], [1], tank, 1.5, 20, initial_position_m=[[bound - 0.2, 0.0, 0.0]],
                   initial_yaw_rad=[0.0], initial_speed_m_s=[0.4])
    braking = np.flatnonzero(run.decision_to == SLOWDOWN)
    assert braking.size
    tick = int(round(run.decision_time[braking[0]] / TICK))     # one sample per tick
    room = bound - run.position[0, :, 0]
    needed = run.speed[0] * (1.0 / max_turn_rad_s + TICK)
    assert tick >= 1 and room[tick - 1] >= needed[tick - 1]
    assert room[tick] < needed[tick]


def test_glass_beyond_the_perception_distance_is_no_stimulus():
    # 3 body lengths of perception; the glass ahead of the first fish is 0.8 m
    # away, that ahead of the second 0.15 m.
    fish = FISH.replace(initial_distribution=GLIDE_FIRST)
    tank = Tank(center_m=(0.0, 0.0, 0.0), size_m=(2.0, 2.0, 2.0))
    run = simulate([fish] * 2, fish_seeds(1, 2), tank, 0.1, 20,
                   initial_position_m=[[0.2, 0.0, 0.0], [0.85, 0.0, 0.0]],
                   initial_yaw_rad=[0.0, 0.0])
    assert np.all(run.swimming_mode[0] == FREE_SWIMMING)
    assert run.swimming_mode[1, 0] == TARGET_SWIMMING


def test_food_at_the_snout_is_eaten_and_food_behind_the_head_is_not():
    still = FISH.replace(force_n=0.0)
    ahead = (0.5 + 0.3) * L                 # within the eat distance of the snout
    food = np.array([[ahead, 0.0, 0.0], [-0.5 * L, 0.0, 0.0]])
    run = simulate([still], [1], BIG_TANK, 0.2, 20, food_positions_m=food,
                   initial_position_m=np.zeros((1, 3)), initial_yaw_rad=[0.0])
    assert run.food_eaten_by.tolist() == [0, -1]
    assert run.food_eaten_time[0] == pytest.approx(0.05)


# --- neighbours ------------------------------------------------------------------

def test_attraction_turns_towards_a_neighbour_fading_over_the_attraction_range():
    # A neighbour 9 body lengths to the left, farther than the preferred
    # distance: F_Att = ((d - d0) / d0) / (1 + (d / l_Att)^2).
    attracted = STRAIGHT.replace(social_attraction_rad=0.5)
    beside = [0.0, 9.0 * L, 0.0]
    fading = first_kick_yaw(attracted.replace(attraction_range_body_lengths=6.7), beside)
    unfading = first_kick_yaw(attracted.replace(attraction_range_body_lengths=1e6), beside)
    assert fading > 0.05 and unfading > 0.05
    assert fading / unfading == pytest.approx(1.0 / (1.0 + (9.0 / 6.7) ** 2), rel=0.1)


def test_alignment_turns_towards_a_neighbours_heading_fading_over_the_alignment_range():
    # F_Ali = exp(-(d / l_Ali)^2) for a neighbour 9 body lengths away heading left.
    aligning = STRAIGHT.replace(social_alignment_rad=0.5)
    beside = [0.0, -9.0 * L, 0.0]
    fading = first_kick_yaw(aligning.replace(alignment_range_body_lengths=6.7), beside,
                            0.5 * math.pi)
    unfading = first_kick_yaw(aligning.replace(alignment_range_body_lengths=1e6), beside,
                              0.5 * math.pi)
    assert fading > 0.01 and unfading > 0.05
    assert fading / unfading == pytest.approx(math.exp(-(9.0 / 6.7) ** 2), rel=0.1)


def test_a_neighbour_inside_the_preferred_distance_repels():
    attracted = STRAIGHT.replace(social_attraction_rad=0.5, social_distance_body_lengths=3.0)
    assert first_kick_yaw(attracted, [0.0, 2.0 * L, 0.0]) < -0.01
    assert first_kick_yaw(attracted, [0.0, 4.0 * L, 0.0]) > 0.01


def test_a_neighbour_beyond_the_neighbour_range_is_not_seen():
    social = STRAIGHT.replace(social_attraction_rad=0.5, social_alignment_rad=0.5,
                              neighbour_range_body_lengths=10.0)
    assert abs(first_kick_yaw(social, [0.0, 11.0 * L, 0.0], 0.5 * math.pi)) < 1e-9
    assert first_kick_yaw(social, [0.0, 9.0 * L, 0.0], 0.5 * math.pi) > 0.05


def test_a_body_closer_ahead_than_the_personal_space_makes_the_fish_brake():
    spaced = STRAIGHT.replace(personal_space_body_lengths=1.0, initial_distribution=KICK_FIRST)
    for gap, brakes in ((3.0 * L, False), (0.8 * L, True)):
        run = simulate([spaced] * 2, fish_seeds(1, 2), BIG_TANK, 0.05, 20,
                       initial_position_m=[[0.0, 0.0, 0.0], [gap, 0.0, 0.0]],
                       initial_yaw_rad=[0.0, 0.0])
        first = run.decision_to[(run.decision_fish == 0) & (run.decision_from < 0)]
        assert first[0] == (SLOWDOWN if brakes else ACCELERATION), gap
