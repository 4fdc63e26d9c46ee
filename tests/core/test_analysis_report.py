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
