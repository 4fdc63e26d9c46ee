"""The arithmetic of directing and of the run-up, one step at a time: how hard
a fish behind its guide swims, how a guide's weight blends its aim, and what
the run-up keeps when it puts the fish back (lifefish_addon/core/simulation.py)."""

import dataclasses

import numpy as np
import pytest

from lifefish_addon.core import presets
from lifefish_addon.core.guides import Guide, Path
from lifefish_addon.core.parameters import FishParameters
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import Simulation, fish_interact

TANK_KWARGS = {"center_m": (0.0, 0.0, 0.5), "size_m": (2.0, 1.0, 1.0)}
FISH = dataclasses.replace(FishParameters(), guide_spread=0.0, guide_speed_gain=0.5,
                           guide_arrival_body_lengths=2.0, guide_weight=0.5)
GOAL = np.array([0.8, 0.0, 0.5])


def directed(positions, guide_of=None, path_of=None):
    from lifefish_addon.core.tank import Tank
    count = len(positions)
    guide = Guide(time_s=np.array([0.0, 10.0]), position_m=np.array([GOAL, GOAL]),
                  influence=np.ones(2))
    path = Path(points_m=np.array([[-0.8, 0.0, 0.5], [0.8, 0.0, 0.5]]), radius_m=0.05)
    simulation = Simulation([FISH] * count, fish_seeds(1, count), Tank(**TANK_KWARGS), 1.0, 24,
                            guide_list=[guide], path_list=[path],
                            guide_of_fish=guide_of or [0] * count, path_of_fish=path_of,
                            initial_position_m=np.asarray(positions, float))
    position = np.asarray(positions, float).T
    simulation._directing.update(0.0, position)
    return simulation._directing, position


def test_a_fish_behind_its_guide_swims_harder_the_farther_it_is_at_most_twice():
    arrival = FISH.guide_arrival_body_lengths * FISH.body_length_m
    gaps = np.array([0.5 * arrival, arrival, 2.0 * arrival, 2.5 * arrival, 40.0 * arrival])
    positions = [GOAL - [gap, 0.0, 0.0] for gap in gaps[:-1]] + [GOAL - [1.5, 0.0, 0.0]]
    directing, position = directed(positions)
    factor = directing.catch_up(np.arange(len(positions)), position)
    lag = np.linalg.norm(np.array(positions) - GOAL, axis=1) / arrival - 1.0
    expected = np.minimum(1.0 + FISH.guide_speed_gain * np.maximum(lag, 0.0), 2.0)
    np.testing.assert_allclose(factor, expected)
    np.testing.assert_allclose(factor[:4], [1.0, 1.0, 1.5, 1.75])
    assert factor[-1] == 2.0


def test_a_fish_on_a_path_keeps_its_pace_however_far_it_is():
    directing, position = directed([[-0.8, 0.4, 0.5], GOAL - [0.5, 0.0, 0.0]],
                                   guide_of=[-1, 0], path_of=[0, -1])
    factor = directing.catch_up(np.arange(2), position)
    assert factor[0] == 1.0
    assert factor[1] > 1.0


@pytest.mark.parametrize("offset, yaw_deg, pitch_deg", [
    ((0.0, 0.3, 0.0), 45.0, 0.0),      # the guide to the left: half-way round
    ((0.0, 0.0, 0.3), 0.0, 45.0),      # above: half-way up
    ((0.0, -0.4, 0.0), -45.0, 0.0),    # to the right
])
def test_the_guides_weight_blends_the_unit_vectors_of_the_aims(offset, yaw_deg, pitch_deg):
    # Two fish, the second with another gap, so that nothing mixes them.
    positions = [GOAL - np.array(offset), GOAL - np.array(offset) / 3.0]
    directing, position = directed(positions)
    yaw, pitch = directing.blend(np.arange(2), np.zeros(2), np.zeros(2), position)
    np.testing.assert_allclose(np.degrees(yaw), [yaw_deg] * 2, atol=1e-9)
    np.testing.assert_allclose(np.degrees(pitch), [pitch_deg] * 2, atol=1e-9)


def test_the_run_up_puts_the_fish_back_keeping_its_aim_relative_to_its_heading():
    from lifefish_addon.core.tank import Tank
    start = np.array([[-0.5, 0.0, 0.5], [0.5, 0.2, 0.4], [0.0, -0.3, 0.6]])
    yaw = np.array([0.3, 2.0, -1.0])
    simulation = Simulation([FishParameters()] * 3, fish_seeds(2, 3), Tank(**TANK_KWARGS), 1.0,
                            24, initial_position_m=start, initial_yaw_rad=yaw, preroll_s=2.0)
    while simulation._tick < 0:
        simulation._run_tick()
    aim_before = simulation._aim_attitude.copy()
    relative_aim = aim_before[0] - simulation._body.yaw
    assert np.abs(simulation._body.yaw - yaw).max() > 0.1      # the run-up turned them
    simulation._run_up()
    np.testing.assert_allclose(simulation._body.yaw, yaw)
    np.testing.assert_allclose(simulation._body.position, start.T)
    np.testing.assert_allclose(simulation._aim_attitude[0] - simulation._body.yaw, relative_aim,
                               atol=1e-12)
    np.testing.assert_array_equal(simulation._aim_attitude[1], aim_before[1])


def test_fish_interact_through_one_food_particle_but_one_fish_alone_does_not():
    solitary = FishParameters()
    assert fish_interact([solitary] * 2, food_count=1)
    assert not fish_interact([solitary] * 2, food_count=0)
    assert not fish_interact([solitary], food_count=3)
    assert fish_interact([presets.load_preset("neon_tetra")] * 2, food_count=0)


def test_a_fish_past_the_end_of_an_open_path_swims_free_and_one_before_it_is_directed():
    # The path runs from x = -0.8 to 0.8; the first fish is within its lookahead
    # of the end, the second well before it.
    directing, _ = directed([[0.79, 0.0, 0.5], [-0.5, 0.0, 0.5]], guide_of=[-1, -1],
                            path_of=[0, 0])
    assert directing.active.tolist() == [False, True]


@pytest.mark.parametrize("preroll_s", [0.0, 1.0])
def test_a_fishs_first_module_comes_from_the_initial_distribution_with_or_without_a_run_up(
        preroll_s):
    from lifefish_addon.core.tank import Tank
    # Every first module is a cruise; after a voluntary slowdown (the matrix's
    # last row, which a run-up's "no module yet" would index) never.
    never_cruise = ((0.5, 0.5, 0.0, 0.0),) * 4
    fish = dataclasses.replace(FishParameters(), initial_distribution=(0.0, 0.0, 1.0, 0.0),
                               free_transition=never_cruise, target_transition=never_cruise)
    simulation = Simulation([fish] * 6, fish_seeds(3, 6), Tank(**TANK_KWARGS), 1.0, 24,
                            preroll_s=preroll_s)
    simulation._run_tick()
    assert simulation._module.tolist() == [2] * 6
