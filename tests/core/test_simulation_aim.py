"""Where a new kick aims (the depth band, the food, a guide or a path, the
glass, the bodies and the neighbours, random turning weaker near the glass),
how a guide or a path directs its fish, how ``advance`` runs the shot in
chunks, and how the output samples between ticks follow the closed-form
motion and fin (lifefish_addon/core/simulation.py)."""

import math

import numpy as np
import pytest

from lifefish_addon.core import social
from lifefish_addon.core.guides import Guide, Path
from lifefish_addon.core.motion_modules import (FREE_SWIMMING, NATURAL_SLOWDOWN,
                                                TARGET_SWIMMING)
from lifefish_addon.core.parameters import FishParameters, ParameterError
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import CONTROL_INTERVAL_S, Simulation, simulate
from lifefish_addon.core.tank import Aquarium, ClearanceGrid, Tank

FISH = FishParameters()
L = FISH.body_length_m
TICK = CONTROL_INTERVAL_S
BIG_TANK = Tank(center_m=(0.0, 0.0, 0.0), size_m=(400.0, 400.0, 400.0))
KICK_FIRST = (1.0, 0.0, 0.0, 0.0)
STRAIGHT = FISH.replace(phi_deflection_rad=0.0, theta_deflection_rad=0.0,
                        target_phi_deflection_rad=0.0, target_theta_deflection_rad=0.0,
                        force_jitter=0.0, module_duration_jitter=(0.0,) * 4,
                        wall_perception_body_lengths=0.0, initial_distribution=KICK_FIRST,
                        guide_spread=0.0, path_spread=0.0, guide_weight=1.0)
"""A fish that kicks first, without random deflections or jitter, blind to the
glass ahead: its first kick aims where it means to swim."""
SOCIAL = STRAIGHT.replace(social_attraction_rad=0.3, social_alignment_rad=0.2)


def first_tick(fish, position, yaw=None, tank=BIG_TANK, seed=1, **options):
    """A run after its first tick (every fish has chosen its first module)."""
    count = len(fish)
    simulation = Simulation(fish, fish_seeds(seed, count), tank, 1.0, 20,
                            initial_position_m=np.asarray(position, float),
                            initial_yaw_rad=np.zeros(count) if yaw is None else yaw,
                            **options)
    simulation._run_tick()
    return simulation


def still_guide(point, influence=1.0):
    return Guide(time_s=np.array([0.0, 100.0]), position_m=np.array([point, point], float),
                 influence=np.full(2, influence))


# --- the depth band -------------------------------------------------------------

def test_outside_its_depth_band_a_kick_aims_back_at_the_height_to_go_over_the_approach():
    tank = Tank(center_m=(0.0, 0.0, 5.0), size_m=(400.0, 400.0, 10.0))
    fish = STRAIGHT.replace(preferred_depth_fraction=0.5, depth_spread_fraction=0.2,
                            depth_approach_body_lengths=100.0)
    height = np.array([1.0, 9.0, 5.0])                 # below, above and inside the band
    simulation = first_tick([fish] * 3, np.column_stack((np.zeros(3), [0.0, 1.0, -1.0],
                                                         height)), tank=tank)
    low, high, approach = simulation._depth_band
    assert low[0] < 5.0 < high[0] and approach[0] == pytest.approx(6.0)
    pitch = simulation._aim_attitude[1]
    assert pitch[0] == pytest.approx(math.atan2(low[0] - 1.0, 6.0), abs=1e-9)
    assert pitch[1] == pytest.approx(math.atan2(high[1] - 9.0, 6.0), abs=1e-9)
    assert 0.3 < pitch[0] < fish.max_pitch_rad and -fish.max_pitch_rad < pitch[1] < -0.3
    assert pitch[2] == pytest.approx(0.0, abs=1e-12)


# --- the food ----------------------------------------------------------------------

def test_a_fish_that_sees_food_aims_its_kick_at_the_foods_yaw_and_elevation():
    start = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    food = np.array([[0.08, 0.05, 0.03], [0.9, 1.06, 0.97]])
    simulation = first_tick([STRAIGHT] * 2, start, food_positions_m=food,
                            yaw=np.array([0.0, math.pi / 2]))
    offset = food - start
    yaw = np.arctan2(offset[:, 1], offset[:, 0])
    pitch = np.arctan2(offset[:, 2], np.hypot(offset[:, 0], offset[:, 1]))
    assert simulation._mode.tolist() == [TARGET_SWIMMING] * 2
    np.testing.assert_allclose(simulation._aim_attitude[0], yaw, atol=1e-9)
    np.testing.assert_allclose(simulation._aim_attitude[1], pitch, atol=1e-9)


# --- the glass ---------------------------------------------------------------------

NEAR_GLASS = np.array([[0.4, 0.0, 0.0]])
"""0.1 m from the glass of GLASS_TANK, heading straight at it (yaw 0)."""
GLASS_TANK = Tank(center_m=(0.0, 0.0, 0.0), size_m=(1.0, 400.0, 400.0))
RANDOM = STRAIGHT.replace(phi_deflection_rad=0.8)
"""Turns at random (the yaw only) on every kick."""


def aim_yaw(fish, position, seed, tank):
    return first_tick([fish], position, tank=tank, seed=seed)._aim_attitude[0, 0]


@pytest.mark.parametrize("seed", range(1, 9))
def test_near_the_glass_the_random_turn_is_weaker_and_keeps_its_side(seed):
    deflection = aim_yaw(RANDOM, [[0.0, 0.0, 0.0]], seed, BIG_TANK)       # far from all glass
    assert deflection != 0.0
    undamped = aim_yaw(RANDOM.replace(wall_random_damping=0.0), NEAR_GLASS, seed, GLASS_TANK)
    damped = aim_yaw(RANDOM.replace(wall_random_damping=1.0), NEAR_GLASS, seed, GLASS_TANK)
    kept = 1.0 - (undamped - damped) / deflection          # share of the random turn left
    assert 0.0 <= kept < 0.9


def test_heading_into_the_glass_a_fish_turns_away_on_the_side_of_its_random_turn():
    turns = []
    for seed in range(1, 11):
        deflection = aim_yaw(RANDOM, [[0.0, 0.0, 0.0]], seed, BIG_TANK)
        near = aim_yaw(RANDOM.replace(wall_random_damping=0.0), NEAR_GLASS, seed, GLASS_TANK)
        wall_turn = near - deflection
        assert np.sign(wall_turn) == np.sign(deflection), seed
        turns.append(wall_turn)
    turns = np.array(turns)
    assert (turns > 0).any() and (turns < 0).any()
    # Head-on the glass turns every fish by as much, whichever its side.
    np.testing.assert_allclose(np.abs(turns), abs(turns[0]), rtol=1e-9)


# --- the bodies -----------------------------------------------------------------------

def test_a_body_too_close_ahead_on_the_left_turns_the_kick_to_the_right():
    fish = STRAIGHT.replace(personal_space_body_lengths=2.0)
    simulation = first_tick([fish] * 2, [[0.0, 0.0, 0.0], [0.05, 0.02, 0.0]])
    assert simulation._aim_attitude[0, 0] < -0.05
    alone = first_tick([fish], [[0.0, 0.0, 0.0]])
    assert alone._aim_attitude[0, 0] == 0.0


# --- the neighbours ---------------------------------------------------------------------

def test_a_fish_without_neighbours_in_range_aims_as_it_means_to_swim():
    tank = Tank(center_m=(0.0, 0.0, 5.0), size_m=(400.0, 400.0, 10.0))
    fish = SOCIAL.replace(preferred_depth_fraction=0.5, depth_spread_fraction=0.2,
                          depth_approach_body_lengths=100.0)
    # Two fish far apart: neither has a neighbour to follow.
    simulation = first_tick([fish] * 2, [[0.0, 0.0, 1.0], [50.0, 0.0, 9.0]],
                            yaw=np.array([1.0, -2.0]), tank=tank)
    low, high, _ = simulation._depth_band
    np.testing.assert_allclose(simulation._aim_attitude[0], [1.0, -2.0], atol=1e-12)
    np.testing.assert_allclose(simulation._aim_attitude[1],
                               [math.atan2(low[0] - 1.0, 6.0), math.atan2(high[1] - 9.0, 6.0)],
                               atol=1e-12)


def test_a_neighbour_above_pulls_the_kick_up_and_the_one_above_down_a_little():
    simulation = first_tick([SOCIAL] * 2, [[0.0, 0.0, 0.0], [0.02, 0.05, 0.08]])
    pitch = simulation._aim_attitude[1]
    limit = SOCIAL.social_attraction_rad
    assert 0.0 < pitch[0] <= limit
    assert -limit <= pitch[1] < 0.0


def test_a_fish_fully_given_to_its_guide_ignores_its_neighbours():
    guide = still_guide([2.0, 0.0, 0.0])
    simulation = first_tick([SOCIAL] * 2, [[0.0, 0.0, 0.0], [0.02, 0.05, 0.08]],
                            guide_list=[guide], guide_of_fish=[0, -1])
    assert simulation._aim_attitude[:, 0] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert simulation._aim_attitude[1, 1] < 0.0          # the other still follows


# --- guides ------------------------------------------------------------------------------

def test_a_guided_fish_aims_at_its_guides_point_one_lead_ahead():
    moving = Guide(time_s=np.array([0.0, 1.0]), position_m=np.array([[1.0, 0.0, 0.0],
                                                                    [1.0, 2.0, 0.0]]),
                   influence=np.ones(2))
    unused = still_guide([-5.0, 0.0, 0.0])
    fish = STRAIGHT.replace(guide_lead_s=0.5)
    simulation = first_tick([fish], [[0.0, 0.0, 0.0]], guide_list=[unused, moving],
                            guide_of_fish=[1])
    # At t = 0 + 0.5 s the guide is at (1, 1, 0): 45 degrees to the left.
    assert simulation._aim_attitude[:, 0] == pytest.approx([math.pi / 4, 0.0], abs=1e-12)


def test_a_guide_at_half_influence_turns_the_aim_half_way():
    fish = STRAIGHT
    simulation = first_tick([fish], [[0.0, 0.0, 0.0]],
                            guide_list=[still_guide([0.0, 1.0, 0.0], influence=0.5)],
                            guide_of_fish=[0])
    assert simulation._aim_attitude[0, 0] == pytest.approx(math.pi / 4, abs=1e-12)


def test_a_fish_within_its_arrival_radius_or_without_a_guide_swims_free():
    goal = np.array([1.0, 0.5, 0.2])
    arrival = STRAIGHT.guide_arrival_body_lengths * L
    start = [goal - (0.5 * arrival, 0.0, 0.0), goal - (1.0, 0.0, 0.0), goal - (1.0, 0.0, 0.0)]
    run = simulate([STRAIGHT] * 3, fish_seeds(1, 3), BIG_TANK, 0.05, 20,
                   initial_position_m=np.array(start), initial_yaw_rad=np.zeros(3),
                   guide_list=[still_guide(goal)], guide_of_fish=[0, 0, -1])
    assert run.swimming_mode[:, 0].tolist() == [FREE_SWIMMING, TARGET_SWIMMING, FREE_SWIMMING]


def test_a_guide_directs_its_fish_from_the_time_its_influence_starts():
    guide = Guide(time_s=np.array([0.0, 0.5, 0.55, 100.0]),
                  position_m=np.array([[20.0, 0.0, 0.0]] * 4), influence=np.array([0, 0, 1, 1.]))
    run = simulate([STRAIGHT] * 2, fish_seeds(2, 2), BIG_TANK, 1.0, 20,
                   initial_position_m=np.zeros((2, 3)), guide_list=[guide],
                   guide_of_fish=[0, -1])
    mode = run.swimming_mode[0]
    assert np.all(mode[run.time < 0.5 - 1e-9] == FREE_SWIMMING)
    assert np.all(mode[run.time > 0.55 - 1e-9] == TARGET_SWIMMING)
    assert np.all(run.swimming_mode[1] == FREE_SWIMMING)


def test_only_a_fish_directed_now_swims_harder_to_catch_up():
    far = still_guide([5.0, 0.0, 0.0])
    silent = still_guide([5.0, 1.0, 0.0], influence=0.0)
    fish = STRAIGHT.replace(force_n=0.001)
    start = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    simulation = first_tick([fish] * 3, start, guide_list=[far, silent],
                            guide_of_fish=[0, 1, -1])
    # 5 m behind a guide the catch-up is at its limit: twice the force.
    np.testing.assert_allclose(simulation._force_scale, [2.0, 1.0, 1.0])


def test_the_neighbours_pull_on_the_force_and_the_catch_up_multiply():
    fish = STRAIGHT.replace(social_speed_gain=0.5, social_attraction_rad=0.3)
    start = np.array([[0.0, 0.0, 0.0], [0.25, 0.0, 0.0]])   # a neighbour well ahead
    free = first_tick([fish] * 2, start)._force_scale[0]
    assert free != 1.0
    guided = first_tick([fish] * 2, start, guide_list=[still_guide([5.0, 0.0, 0.0])],
                        guide_of_fish=[0, -1])
    assert guided._force_scale[0] == pytest.approx(2.0 * free, rel=1e-12)


def test_a_wrong_path_assignment_is_refused_by_name():
    path = Path(points_m=np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    with pytest.raises(ParameterError, match=r"^path_of_fish: need one per fish \(2\), got 1"):
        Simulation([FISH] * 2, fish_seeds(1, 2), BIG_TANK, 0.1, 20, path_list=[path],
                   path_of_fish=[0])


# --- paths -------------------------------------------------------------------------------

LINE = Path(points_m=np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), radius_m=0.05)


@pytest.mark.parametrize("paths, index", [([LINE], 0), ([Path(points_m=np.array(
    [[0.0, 5.0, 0.0], [1.0, 5.0, 0.0]])), LINE], 1)])
def test_a_fish_on_a_path_aims_at_the_point_its_lookahead_ahead_on_the_line(paths, index):
    start = [[-0.5, 0.02, 0.0]]
    simulation = first_tick([STRAIGHT], start, path_list=paths, path_of_fish=[index])
    ahead = STRAIGHT.path_lookahead_body_lengths * L
    assert simulation._mode[0] == TARGET_SWIMMING
    assert simulation._aim_attitude[:, 0] == pytest.approx(
        [math.atan2(-0.02, ahead), 0.0], abs=1e-12)


def test_fish_on_a_path_spread_evenly_over_its_tube():
    count = 400
    fish = STRAIGHT.replace(path_spread=1.0)
    simulation = Simulation([fish] * count, fish_seeds(3, count), BIG_TANK, 0.1, 20,
                            initial_position_m=np.tile([-0.5, 0.0, 0.0], (count, 1)),
                            path_list=[LINE], path_of_fish=[0] * count)
    directing = simulation._directing
    directing.update(0.0, simulation._body.position)
    across = directing.target[1:] / LINE.radius_m                    # (2, N) in the tube
    np.testing.assert_allclose(directing.target[0], -0.5 + fish.path_lookahead_body_lengths * L)
    squared = np.sum(across * across, axis=0)
    assert squared.max() <= 1.0 + 1e-12 and squared.max() > 0.9
    # Evenly: in each quarter of the disk, r^2 is uniform (mean 1/2).
    quarter = (across[0] > 0).astype(int) + 2 * (across[1] > 0)
    for part in range(4):
        inside = squared[quarter == part]
        assert 70 < inside.size < 130
        assert abs(inside.mean() - 0.5) < 0.1, part


# --- advance ---------------------------------------------------------------------------

def test_advance_runs_whole_ticks_and_reports_its_progress():
    fish = [FISH] * 2
    options = {"initial_position_m": np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])}
    simulation = Simulation(fish, fish_seeds(4, 2), BIG_TANK, 1.0, 20, **options)  # 21 samples
    simulation.advance(0.001)                        # at least one tick
    assert simulation.progress == pytest.approx(1 / 21) and not simulation.done
    simulation.advance(0.25)                         # five ticks
    assert simulation.progress == pytest.approx(6 / 21)
    simulation.advance(0.5)
    assert simulation.progress == pytest.approx(16 / 21) and not simulation.done
    simulation.advance(10.0)                         # up to the end
    assert simulation.done and simulation.progress == 1.0
    whole = simulate(fish, fish_seeds(4, 2), BIG_TANK, 1.0, 20, **options)
    np.testing.assert_array_equal(simulation.result().position, whole.position)


def test_the_motion_at_common_times_is_the_same_at_any_frame_rate():
    start = np.array([[0.0, 0.0, 0.0], [0.3, 0.1, 0.0]])
    runs = {fps: simulate([FISH] * 2, fish_seeds(5, 2), BIG_TANK, 2.0, fps,
                          initial_position_m=start) for fps in (1, 24, 25, 60)}
    for fps, run in runs.items():
        at_seconds = run.position[:, ::fps]
        np.testing.assert_allclose(at_seconds, runs[1].position, atol=1e-9)
    np.testing.assert_allclose(runs[24].position[:, ::2], runs[60].position[:, ::5], atol=1e-9)


# --- the fin between ticks ---------------------------------------------------------------

def tick_samples(run, first, per_tick):
    """The samples of the tick starting at sample ``first`` (its end included),
    and their times from its start (s)."""
    inside = np.arange(first, first + per_tick + 1)
    return inside, run.time[inside] - run.time[first]


def assert_envelope_relaxes(run, inside, h, target, time_constant_s):
    """Fish 0's tail envelope over those samples relaxes exponentially from
    its value at the first one towards ``target``."""
    excess = run.tail_amplitude[0, inside[0]] - target
    np.testing.assert_allclose(run.tail_amplitude[0, inside],
                               target + excess * np.exp(-h / time_constant_s), rtol=1e-9)


def test_from_rest_a_strong_kick_beats_its_tail_at_its_terminal_speed_and_raises_it():
    fish = STRAIGHT.replace(force_n=1.0)
    run = simulate([fish], [1], BIG_TANK, 0.05, 200, initial_position_m=np.zeros((1, 3)))
    t = run.time[:10]
    # The thrust drives the kick to the maximum speed: the tail beats at it (eq. 17).
    np.testing.assert_allclose(run.fin_phase[0, :10],
                               fish.fin_phase_rate_rad_per_m * fish.max_speed_m_s * t,
                               rtol=1e-6, atol=1e-12)
    amplitude = fish.tail_amplitude[0]
    np.testing.assert_allclose(run.tail_amplitude[0, :10],
                               amplitude * (1.0 - np.exp(-t / fish.tail_rise_s)), rtol=1e-9)


def test_in_a_glide_the_tail_beats_at_the_ticks_mean_speed_and_falls():
    fish = STRAIGHT.replace(force_n=0.01)
    fps = 200
    run = simulate([fish], [1], BIG_TANK, 0.6, fps, initial_position_m=np.zeros((1, 3)))
    per_tick = int(round(fps * TICK))
    starts = np.arange(0, run.time.size - per_tick, per_tick)
    gliding = starts[run.module[0, starts] == NATURAL_SLOWDOWN]
    assert gliding.size >= 5
    glide_amplitude = fish.tail_amplitude[NATURAL_SLOWDOWN]
    for first in gliding:
        inside, h = tick_samples(run, first, per_tick)
        mean_speed = 0.5 * (run.speed[0, first] + run.speed[0, first + per_tick])
        np.testing.assert_allclose(
            run.fin_phase[0, inside] - run.fin_phase[0, first],
            fish.fin_phase_rate_rad_per_m * mean_speed * h, rtol=1e-9, atol=1e-12)
        assert run.tail_amplitude[0, first] > glide_amplitude
        assert_envelope_relaxes(run, inside, h, glide_amplitude, fish.tail_fall_s)


# --- water of any shape --------------------------------------------------------------------

def test_fish_in_a_bowl_of_water_stay_in_it():
    spacing, extent, radius = 0.02, 0.3, 0.25
    axes = -extent + spacing * np.arange(int(round(2 * extent / spacing)) + 1)
    x, y, z = np.meshgrid(axes, axes, axes, indexing="ij")
    bowl = ClearanceGrid(origin_m=(-extent,) * 3, spacing_m=spacing,
                         values_m=radius - np.sqrt(x * x + y * y + z * z))
    aquarium = Aquarium(tank=Tank(center_m=(0.0, 0.0, 0.0), size_m=(0.6, 0.6, 0.6)),
                        water=bowl)
    run = simulate([FISH] * 2, fish_seeds(6, 2), aquarium, 1.0, 20,
                   initial_position_m=np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]))
    distance = np.linalg.norm(run.position, axis=2)
    assert np.all(distance <= radius + 1e-6)
    assert np.ptp(run.position[:, :, 0]) > 0.01


def test_in_a_kicks_last_tick_the_tail_falls_towards_the_glide_and_before_it_rises():
    fish = STRAIGHT.replace(force_n=0.01)
    fps = 200
    run = simulate([fish], [1], BIG_TANK, 2.0, fps, initial_position_m=np.zeros((1, 3)))
    per_tick = int(round(fps * TICK))
    starts = np.arange(0, run.time.size - per_tick, per_tick)
    module = run.module[0, starts]
    kick = module == 0                                                # ACCELERATION
    last = np.flatnonzero(kick[:-1] & ~kick[1:])                      # then a glide
    assert last.size >= 2 and np.all(kick[last - 1])                 # kicks of 2+ ticks
    glide_amplitude = fish.tail_amplitude[NATURAL_SLOWDOWN]
    kick_amplitude = fish.tail_amplitude[0]
    for index in last:
        for tick, target, time_constant in ((index - 1, kick_amplitude, fish.tail_rise_s),
                                            (index, glide_amplitude, fish.tail_fall_s)):
            inside, h = tick_samples(run, starts[tick], per_tick)
            assert_envelope_relaxes(run, inside, h, target, time_constant)
        assert run.tail_amplitude[0, starts[index] + per_tick] < run.tail_amplitude[
            0, starts[index]]


def test_fish_without_social_terms_never_search_for_neighbours(monkeypatch):
    built = []
    grid = social.NeighbourGrid

    def counting_grid(*args, **kwargs):
        built.append(1)
        return grid(*args, **kwargs)

    monkeypatch.setattr(social, "NeighbourGrid", counting_grid)
    start = np.array([[0.0, 0.0, 0.0], [3 * L, 0.0, 0.0]])
    simulate([STRAIGHT] * 2, fish_seeds(6, 2), BIG_TANK, 1.0, 20, initial_position_m=start)
    assert built == []
    simulate([SOCIAL] * 2, fish_seeds(6, 2), BIG_TANK, 1.0, 20, initial_position_m=start)
    assert built                                                      # the probe works
