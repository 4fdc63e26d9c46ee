"""The paper's experiment patterns P1, P2, P3 (Table 2) are measurably apart.

One fixed run per pattern: 10 fish, 120 s, 24 fps, seed 7, the default tank.
The analysis must show, by a margin of at least MARGIN (a ratio):
- P3 the most intermittent: more switches between distinct modules per
  minute and a wider spread (std) of the acceleration change d|v|/dt than
  both P1 and P2;
- P2 and P3 more diverse in direction than P1: a higher mean turning rate.
"""

import numpy as np
import pytest

from lifefish_addon.core.analysis import analyze
from lifefish_addon.core.presets import load_preset
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import simulate
from lifefish_addon.core.tank import Tank

MARGIN = 1.5
"""Smallest accepted ratio between the compared figures."""

FISH, SECONDS, FPS, SEED = 10, 120.0, 24.0, 7


@pytest.fixture(scope="module")
def metrics():
    tank = Tank()
    seeds = fish_seeds(SEED, FISH)
    result = {}
    for name in ("P1", "P2", "P3"):
        traj = simulate([load_preset(name)] * FISH, seeds, tank, SECONDS, FPS,
                        seed=SEED)
        assert np.all(np.isfinite(traj.position))
        assert np.all(tank.contains(traj.position, -1e-9))
        result[name] = analyze(traj)
    return result


def test_p3_switches_module_most_often(metrics):
    rate = {name: m["modules"]["switches_per_min"]
            for name, m in metrics.items()}
    assert rate["P3"] >= MARGIN * rate["P1"], rate
    assert rate["P3"] >= MARGIN * rate["P2"], rate


def test_p3_has_the_widest_acceleration_spread(metrics):
    spread = {name: m["acceleration"]["std"] for name, m in metrics.items()}
    assert spread["P3"] >= MARGIN * spread["P1"], spread
    assert spread["P3"] >= MARGIN * spread["P2"], spread


def test_p2_and_p3_turn_more_than_p1(metrics):
    turning = {name: m["direction"]["turning_rate_rad_s"]
               for name, m in metrics.items()}
    assert turning["P2"] >= MARGIN * turning["P1"], turning
    assert turning["P3"] >= MARGIN * turning["P1"], turning


def test_p1_never_stops_on_purpose_and_p3_does(metrics):
    slowdown = {name: m["modules"]["fraction"][3]
                for name, m in metrics.items()}
    assert slowdown["P1"] == 0.0 and slowdown["P2"] == 0.0, slowdown
    assert slowdown["P3"] > 0.1, slowdown
