"""Species presets swim differently, measurably: a zebrafish against a
goldfish, simulated at fixed seeds and compared with the core's analysis.

Every comparison states its margin; the margins are design targets of the
presets (small fast darting fish against a large smooth cruiser), far wider
than the spread between seeds.
"""

import numpy as np
import pytest

from lifefish_addon.core import analysis, presets
from lifefish_addon.core.simulation import simulate
from lifefish_addon.core.tank import Tank

FISH = 5
SECONDS = 60.0
FPS = 24.0
TANK = Tank(center_m=(0.0, 0.0, 0.0), size_m=(1.2, 0.6, 0.5))


def run(name: str, first_seed: int):
    params = presets.load_preset(name)
    seeds = list(range(first_seed, first_seed + FISH))
    traj = simulate([params] * FISH, seeds, TANK, SECONDS, FPS,
                    seed=first_seed)
    return params, traj, analysis.analyze(traj)


@pytest.fixture(scope="module")
def zebrafish():
    return run("zebrafish", 11)


@pytest.fixture(scope="module")
def goldfish():
    return run("goldfish", 11)


def test_zebrafish_swim_faster_in_body_lengths_per_second(zebrafish, goldfish):
    zebra = zebrafish[2]["speed"]["mean_body_lengths_per_s"]
    gold = goldfish[2]["speed"]["mean_body_lengths_per_s"]
    assert zebra > 2.5 * gold, (zebra, gold)


def test_bursts_reach_but_never_pass_each_species_maximum_speed(zebrafish,
                                                              goldfish):
    for params, _, result in (zebrafish, goldfish):
        top = result["speed"]["max_body_lengths_per_s"]
        limit = params.max_speed_body_lengths_per_s
        assert top <= limit * (1 + 1e-9)
        assert top >= 0.7 * limit, (top, limit)


def test_tail_beat_follows_eq_2_for_each_species(zebrafish, goldfish):
    """F = U / (k L): the fitted stride of every fish is the preset's k
    within 5 %, and the mean beat frequency is the mean speed over k."""
    for params, _, result in (zebrafish, goldfish):
        k = params.stride_coefficient
        for fitted in result["tail_beat"]["stride_coefficient"]:
            assert fitted == pytest.approx(k, rel=0.05)
        expected_hz = result["speed"]["mean_body_lengths_per_s"] / k
        assert result["tail_beat"]["mean_frequency_hz"] == pytest.approx(
            expected_hz, rel=0.05)


def test_zebrafish_beat_their_tails_faster(zebrafish, goldfish):
    zebra = zebrafish[2]["tail_beat"]["mean_frequency_hz"]
    gold = goldfish[2]["tail_beat"]["mean_frequency_hz"]
    assert zebra > 2.0 * gold, (zebra, gold)


def test_zebrafish_are_burstier(zebrafish, goldfish):
    """More module switches per minute, a wider spread of acceleration (in
    body lengths per s^2) and less time cruising."""
    zebra, gold = zebrafish[2], goldfish[2]
    assert zebra["modules"]["switches_per_min"] > \
        2.0 * gold["modules"]["switches_per_min"]
    assert zebra["acceleration"]["std"] > 4.0 * gold["acceleration"]["std"]
    cruise = zebra["modules"]["names"].index("cruise")
    assert gold["modules"]["fraction"][cruise] > \
        3.0 * zebra["modules"]["fraction"][cruise]


def test_goldfish_range_more_in_depth(zebrafish, goldfish):
    """Goldfish pitch up and down more; zebrafish keep to a depth band."""
    zebra, gold = zebrafish[2]["direction"], goldfish[2]["direction"]
    assert gold["pitch_std_rad"] > 1.3 * zebra["pitch_std_rad"]
    assert gold["vertical_speed_fraction"] > \
        1.3 * zebra["vertical_speed_fraction"]


def test_the_difference_holds_for_other_seeds():
    """The speed and burstiness order does not depend on the seeds."""
    _, _, zebra = run("zebrafish", 101)
    _, _, gold = run("goldfish", 101)
    assert zebra["speed"]["mean_body_lengths_per_s"] > \
        2.5 * gold["speed"]["mean_body_lengths_per_s"]
    assert zebra["acceleration"]["std"] > 4.0 * gold["acceleration"]["std"]


@pytest.mark.parametrize("name", [info.name for info in presets.list_presets()
                                  if info.source == "shipped"])
def test_every_shipped_preset_simulates_inside_the_tank(name):
    params = presets.load_preset(name)
    traj = simulate([params] * 3, [1, 2, 3], TANK, 20.0, FPS)
    assert np.all(np.isfinite(traj.position))
    assert np.all(TANK.contains(traj.position))
    speed = np.linalg.norm(traj.velocity, axis=-1)
    assert speed.max() > 0.0
    assert speed.max() <= params.max_speed_m_s * (1 + 1e-9)
