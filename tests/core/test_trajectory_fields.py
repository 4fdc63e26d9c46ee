"""What a simulation records besides the motion: the fish, the run's settings,
the tank and the food, as given (lifefish_addon/core/simulation.py, result)."""

import dataclasses

import numpy as np
import pytest

from lifefish_addon.core.parameters import FishParameters
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import CONTROL_INTERVAL_S, simulate
from lifefish_addon.core.tank import Tank

TANK = Tank(center_m=(0.1, -0.2, 0.5), size_m=(1.2, 0.8, 0.6))
SMALL = dataclasses.replace(FishParameters(), body_length_m=0.04, body_width_body_lengths=0.2)
LARGE = dataclasses.replace(FishParameters(), body_length_m=0.1, body_width_body_lengths=0.3)
FOOD = np.array([[0.3, 0.0, 0.5], [-0.2, -0.3, 0.4]])


@pytest.fixture(scope="module")
def run():
    seeds = fish_seeds(11, 2)
    # The large fish starts at speed, nose to the +x glass: the glass must hold it.
    trajectory = simulate([SMALL, LARGE], seeds, TANK, 1.0, 25.0, seed=11,
                          food_positions_m=FOOD,
                          initial_position_m=[[0.1, -0.2, 0.5], [0.6, -0.2, 0.5]],
                          initial_yaw_rad=[1.0, 0.0], initial_speed_m_s=[0.0, 0.4])
    return trajectory, seeds


def test_the_trajectory_records_its_fish_and_run(run):
    trajectory, seeds = run
    np.testing.assert_array_equal(trajectory.body_length, [0.04, 0.1])
    np.testing.assert_allclose(trajectory.body_width, [0.04 * 0.2, 0.1 * 0.3])
    np.testing.assert_array_equal(trajectory.fish_seed, np.asarray(seeds, dtype=np.uint64))
    assert trajectory.fps == 25.0
    assert trajectory.seed == 11
    assert trajectory.control_interval_s == CONTROL_INTERVAL_S
    assert trajectory.time.shape == (26,)


def test_the_trajectory_records_the_tank_and_the_food(run):
    trajectory, _ = run
    np.testing.assert_array_equal(trajectory.tank_center, [0.1, -0.2, 0.5])
    np.testing.assert_array_equal(trajectory.tank_size, [1.2, 0.8, 0.6])
    assert trajectory.tank_center.dtype == trajectory.tank_size.dtype == np.float64
    np.testing.assert_array_equal(trajectory.food_position, FOOD)


def test_the_trajectory_counts_the_ticks_the_glass_held_each_fish(run):
    trajectory, _ = run
    assert trajectory.constraint_hits.shape == (2,)
    assert trajectory.constraint_hits[0] == 0
    assert trajectory.constraint_hits[1] >= 1


def test_the_recorded_arrays_are_the_runs_own_not_the_callers(run):
    trajectory, _ = run
    trajectory.food_position[0, 0] = 99.0
    assert FOOD[0, 0] == 0.3


def test_a_tank_given_in_whole_metres_is_recorded_by_its_centre_and_size_in_floats():
    trajectory = simulate([FishParameters()], fish_seeds(1, 1),
                          Tank(center_m=(0, -2, 1), size_m=(2, 1, 3)), 0.1, 24.0)
    assert trajectory.tank_center.dtype == trajectory.tank_size.dtype == np.float64
    np.testing.assert_array_equal(trajectory.tank_center, [0.0, -2.0, 1.0])
    np.testing.assert_array_equal(trajectory.tank_size, [2.0, 1.0, 3.0])


def test_each_result_is_its_own_copy():
    from lifefish_addon.core.simulation import Simulation
    simulation = Simulation([FishParameters()], fish_seeds(1, 1), TANK, 0.2, 24.0,
                            food_positions_m=FOOD)
    first = simulation.result()
    first.food_position[0, 0] = 99.0
    assert simulation.result().food_position[0, 0] == 0.3


def test_the_recorded_fin_angle_is_eq_18_of_the_recorded_envelope_and_phase():
    trajectory = simulate([SMALL, LARGE], fish_seeds(12, 2), TANK, 0.5, 30.0)
    max_angle = np.array([SMALL.fin_max_angle_rad, LARGE.fin_max_angle_rad])[:, None]
    assert np.all(np.isfinite(trajectory.fin_angle))
    assert np.ptp(trajectory.fin_angle) > 0.0
    np.testing.assert_allclose(
        trajectory.fin_angle,
        max_angle * trajectory.tail_amplitude * np.sin(trajectory.fin_phase), atol=1e-15)
