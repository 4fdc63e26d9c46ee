"""Issue 15's realism targets hold for every shipped preset at three fixed
seeds, in the realism benchmark's configuration (tests/core/preset_runs.py:
8 fish, 120 s, 30 fps and 24 fps, the default tank), measured on the
horizontal projection as benchmarks/realism.py prints them.

The ranges are the benchmark's data and each species preset's own stated
ranges (its ``# realism`` line), so a test fails exactly when the benchmark
marks a miss. At seeds 3-5 the figures sit inside them by these margins
(benchmark runs of this commit): skewness of the burst-and-coast swimmers
at least 0.85 above +0.5 and of the pectoral swimmers at least 0.44 inside
their bounds; median speeds at least 0.5 L/s inside their ranges; spectrum
slopes -1.06 to -1.47 (the range is -1.7 to -0.8); bursts 0.63-1.2 per
second (0.4-3); at most 5.2 glass-contact steps per fish per minute (10); at
most 7.2 % of tail beats in glides (10 %); tail beats at most 10 Hz at
30 fps and 8 Hz at 24 fps (15 and 12). The orderings add margins of their
own.
"""

import math

import pytest

from benchmarks import realism as benchmark
from lifefish_addon.core import presets
from preset_runs import SEEDS, figures, over_seeds

BURST_AND_COAST = ("zebrafish", "neon_tetra", "goldfish")
PECTORAL = ("sapphire_devil", "clownfish", "angelfish")

SKEW_ORDER_MARGIN = 0.6
"""The least skewness of a burst-and-coast swimmer exceeds the largest of a
pectoral swimmer by at least this much (measured: 0.87)."""


def stated(name: str) -> dict[str, tuple[float, float]]:
    return benchmark.preset_targets(presets.shipped_presets_dir() / f"{name}.toml")


def assert_in_range(name: str, figure: str, low: float, high: float) -> None:
    values = over_seeds(name, figure)
    assert all(low <= value <= high for value in values), (name, figure, values, (low, high))


def test_the_species_are_the_two_kinds_of_swimmer():
    assert set(BURST_AND_COAST + PECTORAL) == set(benchmark.SPECIES)


@pytest.mark.parametrize("name", benchmark.SPECIES)
def test_each_species_states_its_median_speed_and_skewness_ranges(name):
    """Burst-and-coast swimmers must be skewed positively (at least +0.5);
    the pectoral swimmers' ranges lie around zero, the sapphire devil's
    (the paper's fish, -0.0548) within -0.5..+0.5."""
    targets = stated(name)
    low, high = targets["median_speed"]
    assert 0.0 < low < high <= 10.0
    skew_low, skew_high = targets["acceleration_skewness"]
    if name in BURST_AND_COAST:
        assert skew_low >= 0.5 and skew_high == math.inf
    else:
        assert -1.0 <= skew_low < 0.0 < skew_high <= 1.0
    if name == "sapphire_devil":
        assert (skew_low, skew_high) == (-0.5, 0.5)


def test_a_preset_without_a_well_formed_realism_line_is_refused(tmp_path):
    missing = tmp_path / "missing.toml"
    missing.write_text('name = "missing"\n', encoding="utf-8")
    with pytest.raises(benchmark.TargetError, match="exactly one line"):
        benchmark.preset_targets(missing)
    reversed_range = tmp_path / "reversed.toml"
    reversed_range.write_text(
        "# realism = { median_speed = [3.0, 1.0], acceleration_skewness = [0.5, inf] }\n",
        encoding="utf-8")
    with pytest.raises(benchmark.TargetError, match="median_speed"):
        benchmark.preset_targets(reversed_range)


@pytest.mark.slow
@pytest.mark.parametrize("name", benchmark.SPECIES)
def test_skewness_of_the_acceleration_change_is_in_the_stated_range(name):
    assert_in_range(name, "acceleration_skewness", *stated(name)["acceleration_skewness"])


def test_burst_and_coast_swimmers_are_more_skewed_than_pectoral_swimmers():
    """Rare large kicks and long small decelerations against fin strokes
    braked as abruptly as they start."""
    least = min(min(over_seeds(name, "acceleration_skewness")) for name in BURST_AND_COAST)
    most = max(max(over_seeds(name, "acceleration_skewness")) for name in PECTORAL)
    assert least >= most + SKEW_ORDER_MARGIN, (least, most)


@pytest.mark.parametrize("name", benchmark.SPECIES)
def test_median_speed_is_in_the_stated_literature_range(name):
    assert_in_range(name, "median_speed", *stated(name)["median_speed"])


@pytest.mark.parametrize("name", benchmark.SPECIES)
def test_speed_spectrum_falls_off_near_one_over_f(name):
    assert_in_range(name, "speed_slope", *benchmark.SPECIES_TARGETS["speed_slope"])


@pytest.mark.parametrize("name", benchmark.SPECIES)
def test_bursts_per_second(name):
    assert_in_range(name, "bursts_per_s", *benchmark.SPECIES_TARGETS["bursts_per_s"])


@pytest.mark.parametrize("name", benchmark.PRESETS)
def test_the_glass_is_rarely_touched(name):
    assert_in_range(name, "glass_contact_steps_per_min",
                    *benchmark.OUTPUT_TARGETS["glass_contact_steps_per_min"])


@pytest.mark.parametrize("name", benchmark.PRESETS)
def test_the_tail_is_still_in_the_glides(name):
    assert_in_range(name, "glide_beat_fraction",
                    *benchmark.OUTPUT_TARGETS["glide_beat_fraction"])


@pytest.mark.parametrize("name", benchmark.PRESETS)
@pytest.mark.parametrize("fps", benchmark.CHECK_FPS)
def test_no_tail_beat_above_half_the_frame_rate(name, fps):
    assert_in_range(name, f"max_beat_hz_{fps:g}", 0.0, 0.5 * fps)


@pytest.mark.slow
@pytest.mark.parametrize("figure", benchmark.PATTERN_RANKED)
def test_patterns_rank_p1_p2_p3(figure):
    """Module switches per minute and the spread of the acceleration change,
    at every seed (test_patterns.py holds the margins)."""
    for seed in SEEDS:
        ranked = [figures(name, seed)[figure] for name in benchmark.PATTERNS]
        assert ranked == sorted(ranked) and len(set(ranked)) == 3, (figure, seed, ranked)


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_the_benchmark_table_marks_no_miss(seed):
    """The benchmark's own verdict on the same runs: one header and nine
    rows, none with a miss."""
    rows = benchmark.table({name: figures(name, seed) for name in benchmark.PRESETS})
    assert len(rows) == 1 + len(benchmark.PRESETS)
    assert not any("!" in row for row in rows), rows
