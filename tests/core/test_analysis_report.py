"""The summaries of ``analyze`` and ``realism`` on tiny trajectories whose
figures are known in advance: the documented keys, each figure's value, and
the undefined cases that are None."""

import json
import math
import warnings

import numpy as np
import pytest

from lifefish_addon.core import analysis
from lifefish_addon.core.analysis import AnalysisError, analyze, realism
from lifefish_addon.core.trajectory import Trajectory


def make_trajectory(velocity_m_s, *, fps=10.0, yaw_rad=None, position_m=None,
                    body_length_m=0.25, start_s=0.0, time_s=None, module=None,
                    fin_phase=None, fin_angle=None, decisions=None, **fields):
    """A Trajectory from (N, T, 3) velocities; the heading turns by
    ``yaw_rad`` (N, T) about z, the position integrates the velocity unless
    given. ``fields`` override any other Trajectory field."""
    velocity = np.asarray(velocity_m_s, dtype=float)
    fish, samples, _ = velocity.shape
    yaw = np.zeros((fish, samples)) if yaw_rad is None else np.asarray(yaw_rad, float)
    if position_m is None:
        position_m = np.concatenate(
            (np.zeros((fish, 1, 3)), np.cumsum(velocity[:, :-1], axis=1) / fps), axis=1)
    quaternion = np.stack((np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)), -1)
    origin, target, mode = decisions if decisions is not None else ([], [], [])
    values = dict(
        time=start_s + np.arange(samples) / fps if time_s is None else time_s,
        position=np.asarray(position_m, dtype=float), quaternion=quaternion,
        velocity=velocity, yaw_rate=np.zeros((fish, samples)),
        pitch_rate=np.zeros((fish, samples)),
        fin_phase=np.zeros((fish, samples)) if fin_phase is None else fin_phase,
        tail_amplitude=np.ones((fish, samples)),
        fin_angle=np.zeros((fish, samples)) if fin_angle is None else fin_angle,
        module=np.zeros((fish, samples), np.int64) if module is None
        else np.asarray(module, np.int64),
        swimming_mode=np.zeros((fish, samples), dtype=np.int64),
        body_length=np.broadcast_to(np.asarray(body_length_m, float), (fish,)).copy(),
        fish_seed=np.arange(fish, dtype=np.uint64), fps=fps, seed=7,
        control_interval_s=0.05, tank_center=np.zeros(3),
        tank_size=np.array([1.2, 0.5, 0.5]),
        decision_fish=np.zeros(len(origin), dtype=np.int64),
        decision_time=np.zeros(len(origin)),
        decision_from=np.asarray(origin, dtype=np.int64),
        decision_to=np.asarray(target, dtype=np.int64),
        decision_mode=np.asarray(mode, dtype=np.int64),
        constraint_hits=np.zeros(fish, dtype=np.int64))
    values.update(fields)
    return Trajectory(**values)


def along_x(speed_m_s):
    """(N, T, 3) velocities along +x with the given (N, T) speeds."""
    speed = np.asarray(speed_m_s, dtype=float)
    return np.stack((speed, 0 * speed, 0 * speed), axis=-1)


# --- the documented layout ---------------------------------------------------

HISTOGRAM = {"edges", "counts"}
SERIES = {"mean", "second_half_mean", "window_s", "series"}
LAYOUT = {
    "speed": {"mean_body_lengths_per_s", "std_body_lengths_per_s",
              "p95_body_lengths_per_s", "max_body_lengths_per_s",
              "mean_m_per_s", "cv"},
    "acceleration": {"skewness", "mean", "std", "p5", "p95", "p5_p95_width",
                     "histogram"},
    "spectra": {"segment_s", "band_hz", "position_slope", "speed_slope",
                "speed_peak_hz", "speed_peak_excess_log10"},
    "modules": {"names", "fraction", "switches_per_min", "decisions_per_min",
                "dwell", "transitions"},
    "direction": {"turning_rate_rad_s", "yaw_rate_rad_s", "turn_threshold_rad_s",
                  "turn_reversals_per_min", "pitch_std_rad", "x_range_m",
                  "y_range_m", "z_range_m", "depth_to_horizontal_range",
                  "vertical_speed_fraction"},
    "tail_beat": {"slope_hz_per_body_length_per_s", "intercept_hz", "r2",
                  "stride_coefficient_consistency_check", "mean_frequency_hz"},
    "tank": {"constraint_hits", "constraint_hits_per_fish",
             "constraint_hits_per_fish_per_min"},
    "food": {"particles", "eaten", "eaten_by_fish", "mean_time_to_eat_s"},
    "group": {"polarisation", "milling_index", "nearest_neighbour_body_lengths",
              "overlap_fraction", "overlap_frame_fraction"},
}
DWELL = {"count", "mean_s", "median_s", "p10_s", "p90_s", "histogram"}
NEAREST = {"median", "p10", "p90", "beyond_search_fraction",
           "search_body_lengths", "histogram"}


def assert_layout(result):
    assert set(result) == {"fish", "seconds", "fps", "seed"} | set(LAYOUT)
    for group, keys in LAYOUT.items():
        assert set(result[group]) == keys, group
    assert set(result["acceleration"]["histogram"]) == HISTOGRAM
    assert set(result["modules"]["dwell"]) == set(analysis.MODULE_NAMES)
    for summary in result["modules"]["dwell"].values():
        assert set(summary) == DWELL
        assert set(summary["histogram"]) == HISTOGRAM
    assert set(result["group"]["polarisation"]) == SERIES
    assert set(result["group"]["milling_index"]) == SERIES
    assert set(result["group"]["nearest_neighbour_body_lengths"]) == NEAREST
    assert set(result["group"]["nearest_neighbour_body_lengths"]["histogram"]) == HISTOGRAM


@pytest.mark.parametrize("samples", [5, 40])
def test_analyze_has_every_documented_key_with_and_without_spectra(samples):
    """Every key of analyze's docstring, both when the run is too short for
    spectra (< 8 samples: all None) and when it is not; the dwell of a module
    with complete runs and of modules without any."""
    speed = 0.1 + 0.01 * np.arange(samples)
    velocity = along_x(np.stack((speed, speed)))
    position = np.zeros((2, samples, 3))
    position[1, :, 1] = 0.5
    module = (np.arange(samples) // 2 % 2)[None, :].repeat(2, axis=0)
    result = analyze(make_trajectory(velocity, position_m=position, module=module))
    assert_layout(result)
    if samples < 8:
        assert set(result["spectra"].values()) == {None}
    else:
        assert result["spectra"]["segment_s"] is not None
    dwell = result["modules"]["dwell"]
    assert dwell["natural slowdown"]["count"] > 0        # runs of 2 samples
    assert dwell["natural slowdown"]["mean_s"] == pytest.approx(0.2)
    assert dwell["cruise"]["count"] == 0


def test_realism_has_every_documented_key():
    """The ten figures named in realism's docstring, no more."""
    samples = 60
    trajectory = make_trajectory(along_x(np.full((1, samples), 0.2)), fps=20.0)
    assert set(realism(trajectory, [0.45])) == {
        "acceleration_skewness", "median_speed", "p95_speed",
        "median_turn_rate_deg_s", "bursts_per_s", "speed_slope",
        "glass_contact_steps_per_min", "glide_beat_fraction", "max_beat_hz",
        "half_frame_rate_hz"}


# --- analyze's input checks and the run's span ----------------------------------

@pytest.mark.parametrize("fps", [0.0, -2.0, math.inf, math.nan])
def test_analyze_refuses_a_frame_rate_that_is_not_positive_and_finite(fps):
    trajectory = make_trajectory(along_x(np.full((1, 5), 0.1)), fps=1.0)
    trajectory.fps = fps
    with pytest.raises(AnalysisError, match="fps must be positive"):
        analyze(trajectory)


def test_analyze_takes_three_samples_and_one_frame_per_second():
    """The least data the docstring allows: 3 samples, at 1 frame per second."""
    result = analyze(make_trajectory(along_x([[0.1, 0.2, 0.3]]), fps=1.0))
    assert result["fps"] == 1.0 and result["seconds"] == 2.0
    assert result["acceleration"]["mean"] == pytest.approx(0.4)     # 0.1 m/s / 0.25 m


def test_seconds_are_the_span_of_the_time_stamps_not_their_sum():
    trajectory = make_trajectory(along_x(np.full((1, 11), 0.1)), fps=2.0, start_s=100.0)
    assert analyze(trajectory)["seconds"] == pytest.approx(5.0)


# --- speed and acceleration ---------------------------------------------------

def test_speed_summary_of_a_speed_ramp():
    """Speeds 0, 0.01, ... 1 L/s: p95 0.95, max 1, mean 0.5, cv = std / mean."""
    speed_body_lengths = np.linspace(0.0, 1.0, 101)
    result = analyze(make_trajectory(along_x([0.25 * speed_body_lengths])))["speed"]
    std = np.sqrt((101 ** 2 - 1) / 12.0) * 0.01          # a uniform grid's spread
    assert result == pytest.approx({
        "mean_body_lengths_per_s": 0.5, "std_body_lengths_per_s": std,
        "p95_body_lengths_per_s": 0.95, "max_body_lengths_per_s": 1.0,
        "mean_m_per_s": 0.125, "cv": std / 0.5})


def test_acceleration_summary_of_accelerations_zero_to_two_hundred():
    """a = 0, 1, ... 200 L/s^2 (one fish): mean 100, sample std, percentiles;
    the histogram spans the 0.5-99.5 percentiles (1 to 199)."""
    fps = 2.0
    accelerations = np.arange(201.0)
    speed = np.concatenate(([0.0], np.cumsum(accelerations) / fps))   # L/s
    result = analyze(make_trajectory(along_x([0.25 * speed]), fps=fps))["acceleration"]
    assert result["mean"] == pytest.approx(100.0)
    assert result["std"] == pytest.approx(np.sqrt(201 * 202 / 12.0))  # ddof=1
    assert result["p5"] == pytest.approx(10.0)
    assert result["p95"] == pytest.approx(190.0)
    assert result["p5_p95_width"] == pytest.approx(180.0)
    assert result["skewness"] == pytest.approx(0.0, abs=1e-9)
    edges = result["histogram"]["edges"]
    assert len(edges) == analysis.ACCELERATION_BINS + 1
    assert edges[0] == pytest.approx(1.0) and edges[-1] == pytest.approx(199.0)
    assert sum(result["histogram"]["counts"]) == 199                 # 1 ... 199


def test_a_constant_acceleration_gets_a_histogram_one_unit_wide():
    """All a equal (1 L/s^2): the histogram runs from a - 0.5 to a + 0.5."""
    fps = 2.0
    speed = 0.5 * np.arange(12.0)                  # exact: a = 0.5 * fps = 1
    result = analyze(make_trajectory(along_x([0.25 * speed]), fps=fps))["acceleration"]
    assert result["histogram"]["edges"][0] == -0.5 + 1.0
    assert result["histogram"]["edges"][-1] == 0.5 + 1.0
    assert result["histogram"]["counts"][analysis.ACCELERATION_BINS // 2] == 11


def test_acceleration_skewness_needs_three_values():
    """Two accelerations: no skewness; three (0, 0, 3): eq. 1 gives sqrt(3)."""
    two = analyze(make_trajectory(along_x([[0.0, 0.0, 0.0]]), fps=2.0))
    assert two["acceleration"]["skewness"] is None
    three = analyze(make_trajectory(along_x([[0.0, 0.0, 0.0, 0.25 * 1.5]]), fps=2.0))
    assert three["acceleration"]["skewness"] == pytest.approx(math.sqrt(3.0))


# --- direction -----------------------------------------------------------------

def test_direction_of_a_zigzagging_fish_climbing_across_the_tank():
    """30 s (half a minute) of a fish that swims 0.1 m along x, 0.4 m along y
    and 0.2 m up at a constant velocity while its heading turns at 1 rad/s,
    left and right in turn every 5 s: 5 reversals, 10 per minute."""
    fps, samples = 2.0, 61
    step = np.array([0.1, 0.4, 0.2]) / (samples - 1)
    position = np.arange(samples)[None, :, None] * step
    velocity = np.broadcast_to(step * fps, (1, samples, 3))
    rate = np.where(np.arange(samples - 1) // 10 % 2 == 0, 1.0, -1.0)
    yaw = np.concatenate(([0.0], np.cumsum(rate) / fps))[None, :]
    result = analyze(make_trajectory(velocity, fps=fps, yaw_rad=yaw,
                                     position_m=position))["direction"]
    assert result["turn_reversals_per_min"] == pytest.approx(10.0)
    assert result["turning_rate_rad_s"] == pytest.approx(1.0)
    assert result["yaw_rate_rad_s"] == pytest.approx(1.0)
    assert result["turn_threshold_rad_s"] == analysis.TURN_RATE_THRESHOLD_RAD_S
    widths = 0.9 * np.array([0.1, 0.4, 0.2])          # 5-95 % of a straight run
    assert [result["x_range_m"], result["y_range_m"], result["z_range_m"]] == \
        pytest.approx(widths)
    assert result["depth_to_horizontal_range"] == pytest.approx(0.5)   # z / y
    assert result["vertical_speed_fraction"] == pytest.approx(
        0.2 / np.linalg.norm([0.1, 0.4, 0.2]))


def test_a_fish_that_only_rises_has_no_depth_to_horizontal_ratio():
    velocity = np.zeros((1, 20, 3))
    velocity[..., 2] = 0.05
    result = analyze(make_trajectory(velocity))["direction"]
    assert result["z_range_m"] > 0.0
    assert result["depth_to_horizontal_range"] is None
    assert result["vertical_speed_fraction"] == pytest.approx(1.0)


def test_a_still_fish_gives_none_for_its_undefined_ratios_without_warnings():
    """No motion, no food eaten: the ratios over speeds and ranges are None,
    computed without dividing by zero (no numpy warning)."""
    trajectory = make_trajectory(np.zeros((1, 20, 3)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = analyze(trajectory)
    assert result["speed"]["cv"] is None
    assert result["direction"]["depth_to_horizontal_range"] is None
    assert result["direction"]["vertical_speed_fraction"] is None
    assert result["food"]["mean_time_to_eat_s"] is None


def test_a_run_whose_clock_does_not_advance_has_no_rates_per_minute():
    """Time stamps all equal (zero minutes): every per-minute figure is None."""
    samples = 12
    module = np.repeat([[0, 1, 2]], 4, axis=1)
    trajectory = make_trajectory(
        along_x(np.full((1, samples), 0.1)), time_s=np.zeros(samples),
        yaw_rad=np.sin(np.arange(samples))[None, :], module=module,
        decisions=([-1, 0], [0, 1], [0, 0]),
        constraint_hits=np.array([2], dtype=np.int64))
    result = analyze(trajectory)
    assert result["seconds"] == 0.0
    assert result["modules"]["switches_per_min"] is None
    assert result["modules"]["decisions_per_min"] is None
    assert result["direction"]["turn_reversals_per_min"] is None
    assert result["tank"]["constraint_hits_per_fish_per_min"] is None
    assert result["tank"]["constraint_hits"] == 2


# --- modules, dwell, tank, food ------------------------------------------------

def test_module_fractions_and_rates_of_half_a_minute():
    """30 s of one fish in modules 0 then 1 (two switches); three decisions
    after the first one (from modules 0, 2 and 1): 6 per minute."""
    fps, samples = 2.0, 61
    module = np.zeros((1, samples), dtype=np.int64)
    module[0, 20:40] = 1
    trajectory = make_trajectory(
        along_x(np.full((1, samples), 0.1)), fps=fps, module=module,
        decisions=([-1, 0, 2, 1], [0, 2, 1, 0], [0, 0, 1, 1]))
    result = analyze(trajectory)["modules"]
    assert result["names"] == list(analysis.MODULE_NAMES)
    assert result["fraction"] == pytest.approx([41 / 61, 20 / 61, 0.0, 0.0])
    assert result["switches_per_min"] == pytest.approx(4.0)
    assert result["decisions_per_min"] == pytest.approx(6.0)


def test_dwell_summary_of_ten_runs_one_to_ten_seconds():
    result = analysis._dwell_summary(np.arange(1.0, 11.0))
    assert set(result) == DWELL
    assert result["count"] == 10 and result["mean_s"] == pytest.approx(5.5)
    assert [result["p10_s"], result["median_s"], result["p90_s"]] == \
        pytest.approx([1.9, 5.5, 9.1])
    assert result["histogram"]["edges"] == pytest.approx(
        np.linspace(0.0, 10.0, analysis.DWELL_BINS + 1))
    expected = [0] * analysis.DWELL_BINS          # bins 0.5 s wide from 0 s
    for seconds in range(1, 10):
        expected[2 * seconds] = 1                 # a run starts its own bin
    expected[-1] = 1                              # the longest: the last bin
    assert list(result["histogram"]["counts"]) == expected


def test_dwell_summary_without_runs_is_empty():
    assert analysis._dwell_summary(np.zeros(0)) == {
        "count": 0, "mean_s": None, "median_s": None, "p10_s": None,
        "p90_s": None, "histogram": {"edges": [], "counts": []}}


@pytest.mark.parametrize("dtype", [np.int64, float, np.int32])
def test_tank_counts_wall_hits_per_fish_per_minute_as_integers(dtype):
    """Two fish, 15 s, 3 and 1 hits: 4 hits / (2 fish * 0.25 min) = 8; the
    counts stay integers whatever the array's type."""
    trajectory = make_trajectory(along_x(np.full((2, 31), 0.1)), fps=2.0,
                                 constraint_hits=np.array([3, 1], dtype=dtype))
    result = analyze(trajectory)["tank"]
    assert result == {"constraint_hits": 4, "constraint_hits_per_fish": [3, 1],
                      "constraint_hits_per_fish_per_min": pytest.approx(8.0)}
    assert json.dumps(result["constraint_hits_per_fish"]) == "[3, 1]"


@pytest.mark.parametrize("dtype", [np.int64, float])
def test_food_counts_what_was_eaten_and_by_whom(dtype):
    """Four particles: two eaten by fish 0 (at 1 and 3 s), one never (NaN),
    one by a fish not in this trajectory (-1, at 5 s: eaten, by nobody here)."""
    trajectory = make_trajectory(
        along_x(np.full((2, 11), 0.1)), food_position=np.zeros((4, 3)),
        food_eaten_time=np.array([1.0, 3.0, np.nan, 5.0]),
        food_eaten_by=np.array([0, 0, -1, -1], dtype=dtype))
    assert analyze(trajectory)["food"] == {
        "particles": 4, "eaten": 3, "eaten_by_fish": [2, 0],
        "mean_time_to_eat_s": pytest.approx(3.0)}


# --- spectra -------------------------------------------------------------------

@pytest.mark.parametrize("seed", [1, 2, 3])
def test_spectra_of_a_random_walk_speed_with_a_one_hertz_beat(seed):
    """A random-walk speed falls as 1/f^2 (its position as 1/f^4); an added
    1 Hz oscillation is the largest excess over the fitted line. Without the
    oscillation realism reads the same slope as analyze (the fish swims
    level). 200 s at 10 Hz: 256-sample segments, 25.6 s."""
    fps, samples = 10.0, 2000
    walk = np.cumsum(np.random.default_rng(seed).normal(0.0, 0.02, (1, samples)), 1)
    speed = 2.0 + walk - walk.min()                                      # L/s
    plain = make_trajectory(along_x(0.25 * speed), fps=fps)
    spectra = analyze(plain)["spectra"]
    assert spectra["segment_s"] == pytest.approx(25.6)
    assert spectra["band_hz"] == list(analysis.SPECTRUM_BAND_HZ)
    assert spectra["speed_slope"] == pytest.approx(-2.0, abs=0.15)
    assert spectra["position_slope"] == pytest.approx(-4.0, abs=0.25)
    assert realism(plain, [0.45])["speed_slope"] == pytest.approx(spectra["speed_slope"])
    beat = speed + 0.5 * np.sin(2.0 * np.pi * 1.0 * np.arange(samples) / fps)
    spectra = analyze(make_trajectory(along_x(0.25 * beat), fps=fps))["spectra"]
    assert spectra["speed_peak_hz"] == pytest.approx(1.0, abs=1.0 / 25.6)
    assert spectra["speed_peak_excess_log10"] > 2.0


def test_eight_samples_are_enough_for_a_spectrum_of_one_segment():
    result = analyze(make_trajectory(along_x([0.1 + 0.01 * np.arange(8.0)]), fps=4.0))
    assert result["spectra"]["segment_s"] == pytest.approx(2.0)       # 8 / 4 Hz


SLOPE, INTERCEPT = -2.0, 0.3
FREQS = np.arange(0.0, 5.01, 0.25)


def power_law_with_bumps(bumps):
    """10^(SLOPE log10 f + INTERCEPT), times the factor of each bump {f: x};
    no power at 0 Hz."""
    psd = np.zeros(FREQS.size)
    psd[1:] = 10.0 ** (SLOPE * np.log10(FREQS[1:]) + INTERCEPT)
    for frequency, factor in bumps.items():
        psd[np.isclose(FREQS, frequency)] *= factor
    return psd


@pytest.mark.parametrize("peak_hz", [0.5, 1.25, 2.0])
def test_spectral_peak_is_the_largest_excess_inside_the_band(peak_hz):
    """A tenfold bump (one decade) at ``peak_hz`` in [0.5, 2] Hz, edges
    included, wins over larger ones outside the band; a bin without power
    is left out (no log of zero)."""
    psd = power_law_with_bumps({peak_hz: 10.0, 0.25: 100.0, 3.0: 100.0, 1.5: 0.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        peak, excess = analysis._spectral_peak(FREQS, psd, 0.5, 2.0, (SLOPE, INTERCEPT))
    assert peak == peak_hz
    assert excess == pytest.approx(1.0)


def test_spectral_peak_without_a_fit_is_undefined():
    assert analysis._spectral_peak(FREQS, power_law_with_bumps({}), 0.5, 2.0,
                                   None) == (None, None)


# --- tail beat, group ----------------------------------------------------------

def test_a_tail_beating_at_one_rate_whatever_the_speed_has_no_stride():
    """The fin phase grows 0.5 rad a frame at any speed: slope 0 Hz per L/s,
    so no stride coefficient (1/slope) rather than a division by zero."""
    fin_phase = 0.5 * np.arange(3.0)[None, :]
    trajectory = make_trajectory(along_x([[0.1, 0.2, 0.4]]), fps=4.0,
                                 fin_phase=fin_phase)
    result = analyze(trajectory)["tail_beat"]
    assert result["slope_hz_per_body_length_per_s"] == [0.0]
    assert result["stride_coefficient_consistency_check"] == [None]
    assert result["mean_frequency_hz"] == pytest.approx(0.5 * 4.0 / (2 * np.pi))


def test_group_of_two_fish_drifting_apart():
    """Fish 0 (0.1 m long) and fish 1 (0.2 m) 0.1, 0.2, 0.3 m apart: nearest
    distances 1, 2, 3 and 0.5, 1, 1.5 L; the quantiles are sample values; the
    histogram has 40 bins over 0-10 L."""
    position = np.zeros((2, 3, 3))
    position[1, :, 0] = [0.1, 0.2, 0.3]
    trajectory = make_trajectory(np.zeros((2, 3, 3)), position_m=position,
                                 body_length_m=[0.1, 0.2])
    nearest = analyze(trajectory)["group"]["nearest_neighbour_body_lengths"]
    pooled = [1.0, 2.0, 3.0, 0.5, 1.0, 1.5]
    for quantile in ("p10", "median", "p90"):
        assert min(abs(nearest[quantile] - value) for value in pooled) < 1e-9
    assert nearest["p10"] <= nearest["median"] <= nearest["p90"]
    assert nearest["beyond_search_fraction"] == 0.0
    assert nearest["search_body_lengths"] == analysis.NEIGHBOUR_SEARCH_BODY_LENGTHS
    assert nearest["histogram"]["edges"] == pytest.approx(
        np.linspace(0.0, analysis.NEIGHBOUR_SEARCH_BODY_LENGTHS,
                    analysis.NEIGHBOUR_BINS + 1))
    counts = nearest["histogram"]["counts"]
    assert len(counts) == analysis.NEIGHBOUR_BINS and sum(counts) == 6


@pytest.mark.parametrize("fps, window_s, windows", [(1.0, 1.0, 5), (24.0, 24 / 24.0, 1)])
def test_group_series_are_means_over_one_second_windows(fps, window_s, windows):
    """Two fish side by side swimming one way: polarisation 1 in every frame.
    At 1 Hz a window is one frame; a run shorter than a window keeps its
    first value as its series."""
    samples = 5
    position = np.zeros((2, samples, 3))
    position[1, :, 1] = 0.3
    trajectory = make_trajectory(along_x(np.full((2, samples), 0.1)), fps=fps,
                                 position_m=position)
    polarisation = analyze(trajectory)["group"]["polarisation"]
    assert polarisation["window_s"] == window_s
    assert polarisation["series"] == pytest.approx([1.0] * windows)
    assert polarisation["mean"] == pytest.approx(1.0)


# --- plain data ----------------------------------------------------------------

def test_plain_turns_numpy_values_into_python_ones():
    value = analysis._plain({"yes": np.True_, "no": False, 3: np.int64(3),
                             "x": np.float32(0.5), "inf": np.inf,
                             "rows": np.array([[1, 2]]), "name": "a"})
    assert value == {"yes": True, "no": False, "3": 3, "x": 0.5, "inf": None,
                     "rows": [[1, 2]], "name": "a"}
    assert type(value["yes"]) is bool and type(value["3"]) is int


# --- realism -------------------------------------------------------------------

def test_realism_figures_of_a_turning_swimmer_that_glides_half_the_time():
    """10 s at 20 Hz from t = 5 s: speed rising 1 to 3 L/s, heading turning
    at 0.5 rad/s, tail beating at 1 Hz (a visible stroke every 0.5 s, the
    last 10 of 20 in a glide module), 4 wall contacts in 1/20 s ticks
    (6 steps of 1/120 s each) over 1/6 min: 144 steps per minute."""
    fps, samples = 20.0, 201
    time = np.arange(samples) / fps
    speed = 1.0 + 0.01 * np.arange(samples)                              # L/s
    phase = (2.0 * np.pi * 1.0 * time)[None, :]
    module = np.zeros((1, samples), dtype=np.int64)
    module[0, 100:] = 1                                       # natural slowdown
    trajectory = make_trajectory(
        along_x([0.25 * speed]), fps=fps, start_s=5.0, yaw_rad=0.5 * time[None, :],
        fin_phase=phase, fin_angle=0.45 * np.sin(phase), module=module,
        constraint_hits=np.array([4], dtype=np.int64))
    figures = realism(trajectory, np.array([0.45]))
    assert figures["median_speed"] == pytest.approx(2.0)
    assert figures["p95_speed"] == pytest.approx(1.0 + 0.01 * 190)
    assert figures["median_turn_rate_deg_s"] == pytest.approx(math.degrees(0.5))
    assert figures["bursts_per_s"] == 0.0
    assert figures["glass_contact_steps_per_min"] == pytest.approx(144.0)
    assert figures["glide_beat_fraction"] == pytest.approx(0.5)
    assert figures["max_beat_hz"] == pytest.approx(1.0)
    assert figures["half_frame_rate_hz"] == 10.0


def test_realism_without_visible_tail_beats_has_no_glide_beats():
    """A tail held straight: no stroke, so none in a glide (0, not undefined)."""
    trajectory = make_trajectory(along_x(np.full((1, 60), 0.2)), fps=20.0,
                                 module=np.ones((1, 60)))
    assert realism(trajectory, [0.45])["glide_beat_fraction"] == 0.0


def test_food_times_may_be_a_plain_list_with_none_for_never_eaten():
    """The food log in its plain (JSON) form, None where a particle was never
    eaten, reads as NaN: not eaten."""
    trajectory = make_trajectory(along_x(np.full((2, 11), 0.1)),
                                 food_position=np.zeros((3, 3)),
                                 food_eaten_time=[2.0, None, 4.0],
                                 food_eaten_by=[1, -1, 1])
    assert analyze(trajectory)["food"] == {
        "particles": 3, "eaten": 2, "eaten_by_fish": [0, 2],
        "mean_time_to_eat_s": pytest.approx(3.0)}
