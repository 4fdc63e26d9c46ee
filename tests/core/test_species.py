"""Species presets swim differently, measurably, and every shipped preset
simulates cleanly.

The comparisons use the realism benchmark's runs at seeds 3-5
(tests/core/preset_runs.py) and state their margins; each margin is smaller
than the measured gap (given in the test) and far wider than the spread
between seeds. Speed, tail beat and depth compare each species' own
swimming, its fish ignoring each other: a school sets its pace and its depth
by its neighbours (tests/core/test_schools.py checks the schools). The
clean-run check uses other seeds.
"""

import numpy as np
import pytest

from lifefish_addon.core import presets
from lifefish_addon.core.motion_modules import ACCELERATION, NATURAL_SLOWDOWN
from lifefish_addon.core.output import beat_frequency_cap_hz
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import simulate
from lifefish_addon.core.tank import Tank
from benchmarks import realism as benchmark
from preset_runs import analysed_over_seeds, over_seeds

SHIPPED = [info.name for info in presets.list_presets() if info.source == "shipped"]
SMALL = ("zebrafish", "neon_tetra")
BURST_AND_COAST = ("zebrafish", "neon_tetra", "goldfish")
PECTORAL = ("sapphire_devil", "clownfish", "angelfish")


def test_the_nine_presets_are_shipped():
    assert sorted(SHIPPED) == sorted(benchmark.PRESETS)


@pytest.mark.parametrize("seed", (21, 22))
@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_preset_simulates_cleanly_for_other_seeds(name, seed):
    """Finite, inside the tank, never above the preset's top speed, the fin
    within its largest angle and its beat within the frame rate's cap."""
    params = presets.load_preset(name)
    tank, fps = Tank(), 24.0
    traj = simulate([params] * 6, fish_seeds(seed, 6), tank, 30.0, fps, seed=seed)
    assert np.all(np.isfinite(traj.position)) and np.all(np.isfinite(traj.velocity))
    assert np.all(tank.contains(traj.position))
    speed = np.linalg.norm(traj.velocity, axis=-1)
    assert 0.0 < speed.max() <= params.max_speed_m_s * (1 + 1e-9)
    assert np.all(np.abs(traj.fin_angle) <= params.fin_max_angle_rad * (1 + 1e-9))
    beat_hz = np.diff(traj.fin_phase, axis=1) * fps / (2 * np.pi)
    assert beat_hz.max() <= beat_frequency_cap_hz(fps) * (1 + 1e-9)


def median_speed(name):
    return over_seeds(name, "median_speed", solitary=True)


@pytest.mark.slow
@pytest.mark.parametrize("small", SMALL)
def test_small_fish_swim_faster_in_body_lengths_than_large_ones(small):
    """Zebrafish and neon tetras (3.7-4.0 L/s) against goldfish (1.1) and
    angelfish (1.26-1.33): at least 2.5 and 2 times."""
    assert min(median_speed(small)) >= 2.5 * max(median_speed("goldfish"))
    assert min(median_speed(small)) >= 2.0 * max(median_speed("angelfish"))


@pytest.mark.parametrize("small", SMALL)
def test_small_fish_beat_their_tails_faster(small):
    """Mean tail-beat frequency (eq. 2, F = U / (k L)): 6.4-6.6 Hz against
    the goldfish's 2.6-2.7 Hz; at least 1.8 times."""
    beat = analysed_over_seeds(small, "tail_beat", "mean_frequency_hz", solitary=True)
    gold = analysed_over_seeds("goldfish", "tail_beat", "mean_frequency_hz",
                               solitary=True)
    assert min(beat) >= 1.8 * max(gold), (beat, gold)


def module_share(name, module):
    return [fraction[module] for fraction in analysed_over_seeds(name, "modules", "fraction")]


@pytest.mark.parametrize("name", BURST_AND_COAST)
def test_burst_and_coast_fish_coast_longer_than_they_kick(name):
    """Share of time coasting (natural slowdown) against kicking: 1.8-2.5
    times for these fish; at least 1.5."""
    for coast, kick in zip(module_share(name, NATURAL_SLOWDOWN),
                           module_share(name, ACCELERATION)):
        assert coast >= 1.5 * kick, (name, coast, kick)


@pytest.mark.parametrize("name", PECTORAL)
def test_pectoral_swimmers_stroke_more_than_they_coast(name):
    """They row on with their fins: time in fin strokes (acceleration) over
    time coasting is 1.3-1.9; at least 1.1."""
    for coast, kick in zip(module_share(name, NATURAL_SLOWDOWN),
                           module_share(name, ACCELERATION)):
        assert kick >= 1.1 * coast, (name, kick, coast)


@pytest.mark.parametrize("name", ("goldfish", "angelfish"))
def test_goldfish_and_angelfish_range_more_in_depth_than_zebrafish(name):
    """Spread of the pitch: goldfish 0.29 rad, angelfish 0.14 rad,
    zebrafish 0.06 rad; at least 1.8 times."""
    pitch = analysed_over_seeds(name, "direction", "pitch_std_rad", solitary=True)
    zebra = analysed_over_seeds("zebrafish", "direction", "pitch_std_rad", solitary=True)
    assert min(pitch) >= 1.8 * max(zebra), (pitch, zebra)


def test_the_sapphire_devil_ranges_less_in_depth_than_horizontally():
    """The paper's observation (2.1, Fig. 1): depth range over horizontal
    range 0.04-0.05; at most 0.2."""
    ratio = analysed_over_seeds("sapphire_devil", "direction", "depth_to_horizontal_range")
    assert max(ratio) <= 0.2, ratio
