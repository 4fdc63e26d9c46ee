"""The simulation loop: Markov statistics, tank, determinism, sampling, validation."""

import math

import numpy as np
import pytest

from lifefish_addon.core import analysis
from lifefish_addon.core.motion_modules import FREE_SWIMMING, TARGET_SWIMMING
from lifefish_addon.core.parameters import FishParameters, ParameterError
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import CONTROL_INTERVAL_S, Simulation, simulate
from lifefish_addon.core.tank import Tank

TANK = Tank(center_m=(0.0, 0.0, 0.25), size_m=(1.2, 0.6, 0.5))
BIG_TANK = Tank(center_m=(0.0, 0.0, 0.0), size_m=(400.0, 400.0, 400.0))

FREE = ((0.1, 0.2, 0.3, 0.4),
        (0.4, 0.3, 0.2, 0.1),
        (0.25, 0.25, 0.25, 0.25),
        (0.7, 0.0, 0.3, 0.0))
TARGET = ((0.0, 0.0, 1.0, 0.0),
          (0.5, 0.5, 0.0, 0.0),
          (0.0, 0.2, 0.0, 0.8),
          (1.0, 0.0, 0.0, 0.0))


def empirical_matrix(trajectory, mode):
    """Counts and row-normalised transition matrix of one swimming mode."""
    counts = analysis.transition_counts(trajectory.decision_from,
                                        trajectory.decision_to,
                                        trajectory.decision_mode)[mode]
    return counts, analysis.transition_matrices(counts)


def assert_matches_matrix(counts, empirical, expected):
    # Each row's frequencies are multinomial: allow 4 standard errors.
    expected = np.asarray(expected)
    totals = counts.sum(axis=1, keepdims=True)
    standard_error = np.sqrt(expected * (1 - expected) / totals)
    assert np.all(np.abs(empirical - expected) <= 4 * standard_error + 1e-12)


def test_free_swimming_transitions_follow_the_free_matrix():
    fish = FishParameters().replace(free_transition=FREE, target_transition=TARGET,
                                    wall_perception_body_lengths=0.0,
                                    decision_interval_s=0.05)
    trajectory = simulate([fish] * 20, fish_seeds(11, 20), BIG_TANK, 120.0, 10,
                          initial_position_m=np.zeros((20, 3)))
    assert np.all(trajectory.decision_mode == FREE_SWIMMING)
    counts, empirical = empirical_matrix(trajectory, FREE_SWIMMING)
    assert counts.sum() > 40000
    assert_matches_matrix(counts, empirical, FREE)


def test_target_swimming_uses_the_target_matrix():
    # A wall perceived from anywhere keeps every fish in target-oriented mode.
    fish = FishParameters().replace(free_transition=FREE, target_transition=TARGET,
                                    wall_perception_body_lengths=1000.0,
                                    field_of_view_rad=2 * math.pi,
                                    decision_interval_s=0.05)
    trajectory = simulate([fish] * 20, fish_seeds(12, 20), TANK, 120.0, 10)
    targeted = trajectory.decision_mode == TARGET_SWIMMING
    assert targeted.mean() > 0.95
    counts, empirical = empirical_matrix(trajectory, TARGET_SWIMMING)
    assert counts.sum() > 30000
    # Zero entries of the target matrix are never taken.
    assert np.all(counts[np.asarray(TARGET) == 0] == 0)
    assert_matches_matrix(counts, empirical, TARGET)


def test_first_module_follows_the_initial_distribution():
    fish = FishParameters().replace(initial_distribution=(0.1, 0.0, 0.6, 0.3))
    trajectory = simulate([fish] * 3000, fish_seeds(5, 3000), TANK, 0.1, 10)
    first = trajectory.decision_from < 0
    assert first.sum() == 3000
    frequency = np.bincount(trajectory.decision_to[first], minlength=4) / 3000
    np.testing.assert_allclose(frequency, (0.1, 0.0, 0.6, 0.3), atol=0.04)


def test_decision_interval_is_in_seconds_with_jitter():
    fish = FishParameters().replace(decision_interval_s=0.8,
                                    decision_interval_jitter=0.25)
    trajectory = simulate([fish] * 10, fish_seeds(2, 10), TANK, 60.0, 24)
    gaps = []
    for index in range(10):
        times = trajectory.decision_time[trajectory.decision_fish == index]
        gaps.append(np.diff(times))
    gaps = np.concatenate(gaps)
    # Durations are rounded to the control tick; stimuli (a wall) can
    # interrupt a module early, never make it longer.
    half_tick = 0.5 * CONTROL_INTERVAL_S
    assert gaps.max() <= 0.8 * 1.25 + half_tick + 1e-9
    uninterrupted = gaps[gaps >= 0.8 * 0.75 - half_tick - 1e-9]
    assert uninterrupted.size > 0.5 * gaps.size
    assert np.mean(uninterrupted) == pytest.approx(0.8, rel=0.08)


def test_decisions_fall_on_control_ticks():
    trajectory = simulate([FishParameters()] * 10, fish_seeds(4, 10), TANK, 20.0, 24)
    ticks = trajectory.decision_time / CONTROL_INTERVAL_S
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)
    # Module lengths are drawn in 0.5 s * (1 +- 0.4) and rounded to a tick;
    # walls can end one early, never later.
    gaps = np.concatenate([np.diff(trajectory.decision_time[trajectory.decision_fish == index])
                           for index in range(10)])
    assert gaps.min() >= CONTROL_INTERVAL_S - 1e-9
    assert gaps.max() <= 0.7 + 0.5 * CONTROL_INTERVAL_S + 1e-9


def test_fifty_fish_ten_minutes_stay_in_the_tank():
    trajectory = simulate([FishParameters()] * 50, fish_seeds(3, 50), TANK,
                          600.0, 24)
    for name in ("position", "quaternion", "velocity", "fin_angle"):
        assert np.all(np.isfinite(getattr(trajectory, name))), name
    assert np.all(TANK.contains(trajectory.position))
    # The last-resort constraint is counted, and rarely needed.
    steps = 50 * 600.0 / trajectory.time_step_s
    assert trajectory.constraint_hits.shape == (50,)
    assert trajectory.constraint_hits.sum() / steps < 0.01
    norms = np.linalg.norm(trajectory.quaternion, axis=-1)
    np.testing.assert_allclose(norms, 1.0, atol=1e-12)


def test_the_glass_holds_fish_that_never_see_it():
    # Blind to walls and at full speed, these fish reach the glass again and
    # again: the last-resort constraint must stop every one of them, every
    # step, half a body length from the glass.
    fish = FishParameters().replace(wall_perception_body_lengths=0.0,
                                    max_speed_body_lengths_per_s=12.0,
                                    force_n=0.003)
    count = 30
    trajectory = simulate([fish] * count, fish_seeds(8, count), TANK, 30.0, 120,
                          time_step_s=1.0 / 120)
    margin = 0.5 * fish.body_length_m
    assert np.all(trajectory.position >= TANK.minimum_m + margin - 1e-12)
    assert np.all(trajectory.position <= TANK.maximum_m - margin + 1e-12)
    assert np.all(trajectory.constraint_hits > 0)
    touching = ((np.abs(trajectory.position - (TANK.minimum_m + margin)) < 1e-12)
                | (np.abs(trajectory.position - (TANK.maximum_m - margin)) < 1e-12))
    # Every step the constraint acted leaves the fish on the bound.
    assert touching.any(axis=2).sum() >= trajectory.constraint_hits.sum()


def test_same_seed_same_output():
    arguments = ([FishParameters()] * 5, fish_seeds(42, 5), TANK, 20.0, 24)
    first, second = simulate(*arguments), simulate(*arguments)
    for name in ("position", "quaternion", "fin_angle", "module", "decision_to"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))


def test_different_seeds_differ():
    first = simulate([FishParameters()] * 3, fish_seeds(1, 3), TANK, 10.0, 24)
    second = simulate([FishParameters()] * 3, fish_seeds(2, 3), TANK, 10.0, 24)
    assert not np.allclose(first.position, second.position)


def test_an_eleventh_fish_leaves_the_first_ten_unchanged():
    ten = simulate([FishParameters()] * 10, fish_seeds(7, 10), TANK, 30.0, 24)
    eleven = simulate([FishParameters()] * 11, fish_seeds(7, 11), TANK, 30.0, 24)
    np.testing.assert_array_equal(ten.position, eleven.position[:10])
    np.testing.assert_array_equal(ten.module, eleven.module[:10])


def test_fish_differ_from_each_other():
    trajectory = simulate([FishParameters()] * 4, fish_seeds(9, 4), TANK, 10.0, 24)
    assert not np.allclose(trajectory.position[0], trajectory.position[1])


@pytest.mark.parametrize("fps", [24, 60])
def test_frame_rate_changes_sampling_not_motion(fps):
    reference = simulate([FishParameters()] * 3, fish_seeds(4, 3), TANK, 30.0, 12)
    sampled = simulate([FishParameters()] * 3, fish_seeds(4, 3), TANK, 30.0, fps)
    shared = slice(None, None, fps // 12)        # t = k / 12 s
    np.testing.assert_array_equal(sampled.time[shared], reference.time)
    np.testing.assert_allclose(sampled.position[:, shared], reference.position,
                               atol=1e-12)
    np.testing.assert_allclose(sampled.quaternion[:, shared], reference.quaternion,
                               atol=1e-12)
    np.testing.assert_array_equal(sampled.module[:, shared], reference.module)


def test_frame_rates_that_fall_between_steps_are_interpolated():
    fine = simulate([FishParameters()], [3], TANK, 5.0, 120)     # every step
    coarse = simulate([FishParameters()], [3], TANK, 5.0, 25)    # 4.8 steps
    assert coarse.sample_count == 126
    for index in range(1, coarse.sample_count):
        time = coarse.time[index]
        step = int(time * 120)
        weight = time * 120 - step
        expected = ((1 - weight) * fine.position[0, step]
                    + weight * fine.position[0, min(step + 1, fine.sample_count - 1)])
        np.testing.assert_allclose(coarse.position[0, index], expected, atol=1e-9)


def test_chunked_run_equals_one_call():
    arguments = ([FishParameters()] * 4, fish_seeds(8, 4), TANK, 12.0, 24)
    whole = simulate(*arguments)
    simulation = Simulation(*arguments)
    progress = []
    while not simulation.done:
        simulation.advance(1.0)
        progress.append(simulation.progress)
    chunked = simulation.result()
    assert progress == sorted(progress) and progress[-1] == 1.0
    np.testing.assert_array_equal(whole.position, chunked.position)


def test_output_shapes_and_units():
    trajectory = simulate([FishParameters()] * 2, [5, 6], TANK, 2.0, 24)
    assert trajectory.time.shape == (49,)
    assert trajectory.position.shape == (2, 49, 3)
    assert trajectory.quaternion.shape == (2, 49, 4)
    assert trajectory.velocity.shape == (2, 49, 3)
    assert trajectory.fin_angle.shape == (2, 49)
    assert set(np.unique(trajectory.module)) <= {0, 1, 2, 3}
    # The velocity is the body's forward axis times the speed: the position
    # advances along it.
    step = np.diff(trajectory.position, axis=1)
    mean_velocity = 0.5 * (trajectory.velocity[:, 1:] + trajectory.velocity[:, :-1])
    np.testing.assert_allclose(step, mean_velocity / 24, atol=2e-3 * 0.06)


def test_quaternions_are_sign_continuous():
    trajectory = simulate([FishParameters()] * 5, fish_seeds(6, 5), TANK, 60.0, 24)
    dots = np.sum(trajectory.quaternion[:, 1:] * trajectory.quaternion[:, :-1], axis=-1)
    assert np.all(dots > 0)


def test_fish_swim_to_food_and_eat_it():
    fish = FishParameters().replace(food_perception_body_lengths=30.0)
    food = np.array([[0.3, 0.1, 0.3], [-0.3, -0.1, 0.2], [0.0, 0.2, 0.35]])
    trajectory = simulate([fish] * 4, fish_seeds(21, 4), TANK, 60.0, 24,
                          food_positions_m=food)
    eaten = np.isfinite(trajectory.food_eaten_time)
    assert eaten.sum() >= 2
    for index in np.flatnonzero(eaten):
        fish_index = trajectory.food_eaten_by[index]
        sample = int(round(trajectory.food_eaten_time[index] * trajectory.fps))
        snout_distance = np.linalg.norm(trajectory.position[fish_index, sample]
                                        - food[index])
        assert snout_distance < fish.body_length_m * (0.5 + 0.4) + 0.02
    # Without food nothing is eaten and the arrays are empty.
    plain = simulate([fish], [1], TANK, 1.0, 24)
    assert plain.food_eaten_time.shape == (0,)


def test_perceived_food_puts_fish_in_target_mode():
    fish = FishParameters().replace(food_perception_body_lengths=50.0,
                                    field_of_view_rad=2 * math.pi,
                                    wall_perception_body_lengths=0.0)
    food = np.array([[0.5, 0.2, 0.4]])
    trajectory = simulate([fish], [1], TANK, 2.0, 24, food_positions_m=food,
                          initial_position_m=[[0, 0, 0.2]])
    assert trajectory.swimming_mode[0, 1:].mean() > 0.9


@pytest.mark.parametrize("call, message", [
    (lambda: simulate([], [], TANK, 1.0, 24), "no fish"),
    (lambda: simulate([FishParameters()], [1, 2], TANK, 1.0, 24), "one per fish"),
    (lambda: simulate([FishParameters()], [1], TANK, 0.0, 24), "duration_s"),
    (lambda: simulate([FishParameters()], [1], TANK, 1.0, -3), "fps"),
    (lambda: simulate([FishParameters()], [1], TANK, 1.0, math.nan), "fps"),
    (lambda: simulate([FishParameters()], [1], TANK, 1.0, 24, time_step_s=0.1),
     "longer than a frame"),
    (lambda: simulate([FishParameters()], [1], Tank(size_m=(1, 0, 1)), 1.0, 24),
     "empty tank"),
    (lambda: simulate([FishParameters()], [1], Tank(size_m=(0.05, 1, 1)), 1.0, 24),
     "smaller than the fish"),
    (lambda: simulate([FishParameters()], [1], TANK, 1.0, 24,
                      initial_position_m=[[5.0, 0.0, 0.0]]), "outside the tank"),
    (lambda: simulate([FishParameters()], [1], TANK, 1.0, 24,
                      food_positions_m=[[0.0, 9.0, 0.0]]), "food: particle 0"),
    (lambda: simulate([FishParameters()], [1], TANK, 1.0, 24,
                      initial_yaw_rad=[0.0, 1.0]), "initial_yaw_rad"),
    (lambda: simulate(["zebrafish"], [1], TANK, 1.0, 24), "fish 0"),
])
def test_invalid_runs_are_refused_before_simulating(call, message):
    with pytest.raises(ParameterError, match=message):
        call()
