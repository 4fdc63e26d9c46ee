"""The simulation keeps the random-stream contract of random_streams and
decision.DecisionDraws: a fish's k-th decision (k = 0, 1, 2, ...) takes the
uniform draws of counter k on its own stream, channel by channel, so each
draw can be worked out from the fish's seed alone."""

import numpy as np
import pytest

from lifefish_addon.core import random_streams
from lifefish_addon.core.motion_modules import NATURAL_SLOWDOWN
from lifefish_addon.core.parameters import FishParameters
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import CONTROL_INTERVAL_S, Simulation

from simulation_fixtures import BIG_TANK

COUNT = 4
LONE = FishParameters()
"""Default fish, alone in a big tank: no neighbour pulls on the force
(social_speed_gain 0), no body or glass near enough to make it brake."""


def lone_fish_run(base_seed, duration_s):
    assert LONE.social_speed_gain == 0.0 and LONE.personal_space_body_lengths == 0.0
    start = np.arange(COUNT)[:, None] * np.array([0.0, 2.0, 0.0])       # 2 m apart
    seeds = fish_seeds(base_seed, COUNT)
    simulation = Simulation([LONE] * COUNT, seeds, BIG_TANK, duration_s, 20,
                            initial_position_m=start)
    return simulation, random_streams.stream_keys(seeds)


def draw(key, counter, channel):
    return random_streams.uniform_channels(np.array([key]), np.array([counter]),
                                           (channel,))[0, 0]


@pytest.mark.parametrize("base_seed", [1, 2, 3])
def test_each_decision_picks_its_module_with_the_fishs_draw_of_its_own_counter(base_seed):
    """Recomputed from the log: the k-th module a fish chose is the first
    whose cumulative probability (the initial distribution for k = 0, else
    the transition row of the mode and the module it left) exceeds the
    fish's module-choice draw of counter k."""
    simulation, keys = lone_fish_run(base_seed, 1.0)
    run = simulation.result()
    initial = np.cumsum(LONE.initial_distribution)
    matrices = np.cumsum(np.array([LONE.free_transition, LONE.target_transition]), axis=-1)
    for fish in range(COUNT):
        mine = np.flatnonzero(run.decision_fish == fish)
        assert mine.size >= 3
        for counter, entry in enumerate(mine):
            row = initial if counter == 0 else matrices[run.decision_mode[entry],
                                                        run.decision_from[entry]]
            u = draw(keys[fish], counter, random_streams.MODULE_CHOICE)
            expected = min(int(np.searchsorted(row, u, side="right")), 3)
            assert run.decision_to[entry] == expected, (fish, counter)


@pytest.mark.parametrize("base_seed", [1, 2])
def test_each_decision_scales_the_force_by_the_fishs_jitter_draw_of_its_own_counter(
        base_seed):
    """Tick by tick: a fish that has just made its k-th decision pushes with
    1 + (2u - 1) force_jitter times its force, u its force-jitter draw of
    counter k (no neighbour or guide scales it here)."""
    simulation, keys = lone_fish_run(base_seed, 1.0)
    made = np.zeros(COUNT, dtype=int)
    glides = steering = 0
    while not simulation.done:
        logged = len(simulation._decision_log)
        simulation.advance(CONTROL_INTERVAL_S)
        for entry in simulation._decision_log[logged:]:
            for fish, chosen in zip(entry[0], entry[3]):
                u = draw(keys[fish], made[fish], random_streams.FORCE_JITTER)
                expected = 1.0 + (2.0 * u - 1.0) * LONE.force_jitter
                assert simulation._force_scale[fish] == pytest.approx(expected, rel=1e-12)
                glides += chosen == NATURAL_SLOWDOWN
                steering += chosen != NATURAL_SLOWDOWN
                made[fish] += 1
    assert np.all(made >= 3) and glides >= 1 and steering >= 1


@pytest.mark.parametrize("base_seed", [1, 2, 3])
def test_a_fish_placed_without_a_heading_starts_at_the_yaw_of_its_own_stream(base_seed):
    """Yaw 0 = (2u - 1) pi, u the fish's INITIAL_YAW draw of counter 0: read
    from the first quaternion, which tells a yaw from the same yaw + 2 pi."""
    simulation, keys = lone_fish_run(base_seed, 0.1)
    simulation.advance(np.inf)
    first = simulation.result().quaternion[:, 0]                      # (N, 4) w, x, y, z
    for fish, key in enumerate(keys):
        yaw = (2.0 * draw(key, 0, random_streams.INITIAL_YAW) - 1.0) * np.pi
        np.testing.assert_allclose(first[fish], [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)],
                                   atol=1e-12)
