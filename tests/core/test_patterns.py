"""The paper's experiment patterns P1, P2, P3 (Table 2) are measurably apart.

The realism benchmark's runs at seeds 3-5 (tests/core/preset_runs.py: 8
fish, 120 s, 30 fps, the default tank), held to margins smaller than the
measured gaps (given in each test) and far wider than the spread between
seeds:
- P3 the most intermittent, P1 the least: module switches per minute and
  the spread (std) of the acceleration change d|v|/dt rank P1 < P2 < P3;
- P1 and P2 hold a steady speed, P3 bursts and stops;
- P2 and P3 change direction far more often than P1, which swims straight
  and turns only at the glass.
"""

import pytest

from lifefish_addon.core.motion_modules import NATURAL_SLOWDOWN, SLOWDOWN
from preset_runs import analysed_over_seeds, over_seeds


@pytest.mark.slow
def test_p3_switches_module_most_often_and_p1_least():
    """Switches per minute: P1 about 6, P2 51-55, P3 160-164 (P2's rate is
    its free matrix's: 60 in open water)."""
    p1, p2, p3 = (over_seeds(name, "switches_per_min") for name in ("P1", "P2", "P3"))
    assert min(p2) >= 1.5 * max(p1), (p1, p2)
    assert min(p3) >= 2.0 * max(p2), (p2, p3)


def test_p3_has_the_widest_acceleration_spread_and_p1_the_narrowest():
    """Std of d|v|/dt (L/s^2): P1 0.49-0.51, P2 0.62-0.63, P3 6.3-6.4."""
    p1, p2, p3 = (over_seeds(name, "acceleration_std") for name in ("P1", "P2", "P3"))
    assert min(p2) >= 1.1 * max(p1), (p1, p2)
    assert min(p3) >= 3.0 * max(p2), (p2, p3)


def test_p1_and_p2_hold_a_steady_speed_and_p3_bursts():
    """5-95 percentile width of d|v|/dt: P1 1.8, P2 2.1-2.2, P3 21 L/s^2."""
    width = {name: analysed_over_seeds(name, "acceleration", "p5_p95_width")
             for name in ("P1", "P2", "P3")}
    assert max(width["P1"] + width["P2"]) <= 3.0, width
    assert min(width["P3"]) >= 10.0, width


def test_only_p3_coasts_and_stops_on_purpose():
    """P1 and P2 never choose natural or voluntary slowdown: they brake only
    when the glass forces it (at most 0.5 % of the time; 0-0.1 % measured);
    P3 spends about a third of its time coasting and a quarter stopping."""
    for name in ("P1", "P2"):
        for fraction in analysed_over_seeds(name, "modules", "fraction"):
            assert fraction[NATURAL_SLOWDOWN] == 0.0, (name, fraction)
            assert fraction[SLOWDOWN] <= 0.005, (name, fraction)
    for fraction in analysed_over_seeds("P3", "modules", "fraction"):
        assert fraction[SLOWDOWN] >= 0.15 and fraction[NATURAL_SLOWDOWN] >= 0.15, fraction


def test_p1_swims_straight_p2_and_p3_change_direction_often():
    """Median turn rate (deg/s): P1 1.1-1.6, P2 25-26, P3 17; and left-right
    turn reversals per minute: P1 1.8-2.2, P2 22-25, P3 42-43."""
    turn = {name: over_seeds(name, "median_turn_rate_deg_s") for name in ("P1", "P2", "P3")}
    assert max(turn["P1"]) <= 3.0, turn
    assert min(turn["P2"] + turn["P3"]) >= 10.0, turn
    reversals = {name: analysed_over_seeds(name, "direction", "turn_reversals_per_min")
                 for name in ("P1", "P2", "P3")}
    assert max(reversals["P1"]) <= 4.0, reversals
    assert min(reversals["P2"] + reversals["P3"]) >= 15.0, reversals
