"""The metric and signal functions of core/analysis.py on small inputs whose
answers follow from their definitions: Welch spectra, line fits, peak
prominences, bursts and tail beats, the group's milling index and
nearest-neighbour distances, and the module-sequence counts."""

import math
import warnings

import numpy as np
import pytest

from lifefish_addon.core import analysis
from lifefish_addon.core.analysis import AnalysisError
from lifefish_addon.core.parameters import FishParameters
from lifefish_addon.core.trajectory import Trajectory


def trajectory(position, yaw, *, pitch=None, fps=10.0, body_length_m=0.03,
               body_width_m=None, fin_angle=None, quaternion_scale=1.0):
    """A Trajectory of fish at ``position`` (N, T, 3) m heading ``yaw`` (N, T)
    rad, pitched nose-up by ``pitch`` (N, T) rad (level by default)."""
    position = np.asarray(position, dtype=float)
    yaw = np.asarray(yaw, dtype=float)
    pitch = np.zeros_like(yaw) if pitch is None else np.asarray(pitch, dtype=float)
    fish, samples = yaw.shape
    # yaw about world Z, then nose-up pitch about the body's -Y axis
    cy, sy, cp, sp = np.cos(yaw / 2), np.sin(yaw / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    quaternion = quaternion_scale * np.stack(
        (cy * cp, sy * sp, -cy * sp, sy * cp), axis=-1)
    zeros = np.zeros((fish, samples))
    return Trajectory(
        time=np.arange(samples) / fps, position=position, quaternion=quaternion,
        velocity=np.zeros((fish, samples, 3)), yaw_rate=zeros, pitch_rate=zeros,
        fin_phase=zeros, tail_amplitude=zeros,
        fin_angle=zeros if fin_angle is None else np.asarray(fin_angle, dtype=float),
        module=np.zeros((fish, samples), dtype=np.int64),
        swimming_mode=np.zeros((fish, samples), dtype=np.int64),
        body_length=np.broadcast_to(np.asarray(body_length_m, dtype=float), (fish,)).copy(),
        fish_seed=np.arange(fish, dtype=np.uint64), fps=fps, seed=0,
        control_interval_s=0.05, tank_center=np.zeros(3),
        tank_size=np.array([1.2, 0.5, 0.5]), decision_fish=np.zeros(0, np.int64),
        decision_time=np.zeros(0), decision_from=np.zeros(0, np.int64),
        decision_to=np.zeros(0, np.int64), decision_mode=np.zeros(0, np.int64),
        constraint_hits=np.zeros(fish, dtype=np.int64),
        body_width=np.zeros(0) if body_width_m is None
        else np.broadcast_to(np.asarray(body_width_m, dtype=float), (fish,)).copy())


# --- Welch -------------------------------------------------------------------

def reference_welch(signal, fs, length):
    """Welch's PSD by its definition, one segment at a time: 50 % overlapping
    segments, each with its np.polyfit line removed, times a periodic Hann
    window; the two-sided periodogram folded onto the positive frequencies."""
    window = np.hanning(length + 1)[:-1]
    n = np.arange(length)
    folded = []
    for start in range(0, signal.size - length + 1, length // 2):
        segment = signal[start:start + length]
        residual = segment - np.polyval(np.polyfit(n, segment, 1), n)
        two_sided = np.abs(np.fft.fft(residual * window)) ** 2 / (fs * np.sum(window ** 2))
        one_sided = two_sided[:length // 2 + 1].copy()
        mirrored = np.arange(1, (length + 1) // 2)         # every bin but 0 and Nyquist
        one_sided[mirrored] += two_sided[length - mirrored]
        folded.append(one_sided)
    return np.mean(folded, axis=0)


@pytest.mark.parametrize("count, length, fs", [
    (64, 16, 10.0), (61, 15, 0.5), (40, 4, 3.0), (33, 33, 24.0), (50, 10, 2.0)])
def test_welch_matches_the_definition_segment_by_segment(count, length, fs):
    """Segments overlap by half, lose their line, are Hann-windowed and folded
    onto positive frequencies: bins 0 and Nyquist (even length) only once.
    Segment lengths of 4 and of the whole signal, and fs below 1 Hz, are valid."""
    signal = np.random.default_rng(count).normal(size=count) + 0.05 * np.arange(count)
    freqs, psd = analysis.welch_psd(signal, fs, segment_length=length)
    np.testing.assert_allclose(freqs, np.arange(length // 2 + 1) * fs / length)
    np.testing.assert_allclose(psd, reference_welch(signal, fs, length),
                               rtol=1e-9, atol=1e-12 * psd.max())


def test_welch_of_a_straight_line_is_zero():
    """Each segment's least-squares line is removed, so a ramp has no power."""
    ramp = 3.0 + 0.7 * np.arange(64)
    _, psd = analysis.welch_psd(ramp, 10.0, segment_length=16)
    assert np.max(psd) < 1e-20


@pytest.mark.parametrize("sample_count, expected", [
    (64, 16), (63, 8), (1000, 128), (8, 8), (5, 5), (128, 32)])
def test_default_segment_is_the_largest_power_of_two_in_a_quarter(sample_count, expected):
    """The largest power of two <= T/4, at least 8, capped at T."""
    assert analysis.default_segment_length(sample_count) == expected


@pytest.mark.parametrize("signal, fs, message", [
    (np.float64(1.0), 10.0, "welch_psd: the signal must have a time axis"),
    (np.array([1.0, np.nan] * 8), 10.0, "welch_psd: the signal must be finite"),
    (np.zeros(16), -1.0, "welch_psd: fs must be positive, got -1.0")])
def test_welch_names_the_bad_argument(signal, fs, message):
    with pytest.raises(AnalysisError) as raised:
        analysis.welch_psd(signal, fs)
    assert str(raised.value) == message


# --- dtype: every measure is computed in double precision ---------------------

def stored_as_float32(values):
    """``values`` rounded to float32, and the same numbers as float64."""
    single = np.asarray(values, dtype=np.float32)
    return single, single.astype(np.float64)


@pytest.mark.parametrize("measure", [
    lambda x: analysis.welch_psd(x, 10.0, segment_length=16)[1],
    lambda x: analysis.sample_skewness(x),
    lambda x: analysis.linear_fit(np.arange(x.size, dtype=np.float32) + 1000, x),
    lambda x: analysis.linear_fit(x, np.arange(x.size, dtype=np.float32)),
    lambda x: analysis.loglog_fit(x, np.linspace(1.0, 2.0, x.size), 0.0, np.inf),
    lambda x: analysis.loglog_fit(np.arange(1, x.size + 1, dtype=np.float32),
                                  np.abs(x), 0.0, np.inf)],
    ids=["welch_psd", "sample_skewness", "linear_fit_y", "linear_fit_x",
         "loglog_fit_f", "loglog_fit_psd"])
def test_float32_samples_are_measured_in_double_precision(measure):
    """A signal stored as float32 gives what the same numbers give as float64."""
    rng = np.random.default_rng(11)
    single, double = stored_as_float32(1000.0 + rng.normal(size=64) ** 3)
    np.testing.assert_allclose(measure(single), measure(double), rtol=1e-13, atol=0)


# --- log-log and straight-line fits -----------------------------------------

@pytest.mark.parametrize("fmin", [0.0, 1.0])
def test_loglog_fit_takes_the_band_edges_but_not_zero_hz_or_empty_bins(fmin):
    """[fmin, fmax] is closed; f = 0 and psd = 0 have no logarithm and are
    left out; two points make a line."""
    freqs = np.array([0.0, 1.0, 2.0, 4.0])
    psd = np.array([5.0, 3.0, 0.0, 3.0 / 16.0])       # 3 f^-2 at 1 and 4 Hz
    slope, intercept = analysis.loglog_fit(freqs, psd, fmin, 4.0)
    assert slope == pytest.approx(-2.0, abs=1e-12)
    assert intercept == pytest.approx(math.log10(3.0), abs=1e-12)


def test_a_linear_fit_of_two_points_is_their_line():
    slope, intercept, r2 = analysis.linear_fit([1.0, 3.0], [2.0, 6.0])
    assert (slope, intercept, r2) == pytest.approx((2.0, 0.0, 1.0))


def test_linear_fit_r2_is_the_squared_correlation():
    """r^2 of a scattered line, and of a line with a tiny spread (syy < 1)."""
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    y = np.array([0.0, 1.5, 1.0, 3.5, 3.0])
    slope, intercept, r2 = analysis.linear_fit(x, y)
    assert slope == pytest.approx(np.polyfit(x, y, 1)[0])
    assert intercept == pytest.approx(np.polyfit(x, y, 1)[1])
    assert r2 == pytest.approx(np.corrcoef(x, y)[0, 1] ** 2)
    assert analysis.linear_fit(x, 0.01 * x + 2.0)[2] == pytest.approx(1.0)


def test_linear_fit_of_a_constant_has_no_r2_and_of_too_little_data_nothing():
    slope, intercept, r2 = analysis.linear_fit([0.0, 1.0, 2.0], [5.0, 5.0, 5.0])
    assert (slope, intercept) == (0.0, 5.0) and math.isnan(r2)
    assert all(math.isnan(v) for v in analysis.linear_fit([1.0], [2.0]))
    assert all(math.isnan(v) for v in analysis.linear_fit([1.0, 1.0], [2.0, 3.0]))


# --- skewness ------------------------------------------------------------------

def test_skewness_of_a_sample_with_unit_spread_is_defined():
    """Only a spread of 0 makes the skewness undefined: -1, 0, 2 has s = 1.53,
    -1, 0, 1 has s = 1 exactly and skewness 0."""
    assert analysis.sample_skewness([-1.0, 0.0, 1.0]) == 0.0
    # n / ((n-1)(n-2)) sum(z^3), z = (x - 1/3) / s, s^2 = 7/3
    deviation = np.array([-4.0, -1.0, 5.0]) / 3.0
    expected = 3 / 2 * np.sum((deviation / math.sqrt(7.0 / 3.0)) ** 3)
    assert analysis.sample_skewness([-1.0, 0.0, 2.0]) == pytest.approx(expected)


def test_skewness_names_values_that_are_not_finite():
    with pytest.raises(AnalysisError) as raised:
        analysis.sample_skewness([1.0, np.inf, 2.0])
    assert str(raised.value) == "skewness: values must be finite"


@pytest.mark.parametrize("freqs, band", [
    (np.linspace(0.0, 1.5, 16), (0.2, 1.5)),    # 2 bins above 0, up to the last
    (np.arange(0.0, 5.0, 0.01), (0.1, 2.0)),    # the whole band fits
    (np.array([0.0, 0.5]), (1.0, 0.5)),
    (np.array([0.0]), (0.1, 0.0))])             # no resolution: the band's own low end
def test_fit_band_starts_two_bins_up_and_stops_at_the_last_frequency(freqs, band):
    assert analysis.fit_band(freqs) == pytest.approx(band)


# --- peaks, bursts and tail beats ---------------------------------------------

@pytest.mark.parametrize("values, peaks, prominences", [
    ([0.0, 1.0, 1.0, 0.0], [1], [1.0]),               # a plateau peaks at its start
    ([0.0, 2.0, 1.0], [1], [1.0]),                    # base: the higher end
    ([0.0, 1.0, 2.0], [], []),                        # no local maximum
    ([0.0, 1.0, 0.5, 2.0, -5.0], [1, 3], [0.5, 2.0]),  # 1: to the trough before 2
    ([0.0, 1.0, 0.5, 1.0, 0.2], [1, 3], [0.8, 0.8])])  # an equal peak is not higher
def test_peak_prominences_of_small_signals(values, peaks, prominences):
    found, prominence = analysis.peak_prominences(values)
    np.testing.assert_array_equal(found, peaks)
    assert prominence.shape == (len(peaks),)
    np.testing.assert_allclose(prominence, prominences)


@pytest.mark.parametrize("reverse", [False, True])
def test_nearest_higher_sample_of_every_sample(reverse):
    """The nearest strictly higher sample before (after, reversed) each one, or -1."""
    values = np.array([3.0, 1.0, 2.0, 2.0, 5.0, 0.0, 2.0, 1.0, 4.0, 4.0, 4.5])
    every = np.arange(values.size)
    expected = []
    for index in every:
        side = range(index + 1, values.size) if reverse else range(index - 1, -1, -1)
        expected.append(next((j for j in side if values[j] > values[index]), -1))
    np.testing.assert_array_equal(
        analysis._nearest_higher(values, every, reverse=reverse), expected)


@pytest.mark.parametrize("size", [5, 8])
def test_range_minimum_of_every_range(size):
    """min(values[start:stop + 1]) for every range, the whole signal included."""
    values = np.random.default_rng(size).normal(size=size)
    start, stop = np.triu_indices(size)
    minimum = analysis._range_minimum(values)
    np.testing.assert_array_equal(
        minimum(start, stop), [values[a:b + 1].min() for a, b in zip(start, stop)])


def test_bursts_are_peaks_at_least_as_prominent_as_the_threshold_per_fish_second():
    """Five peaks exactly 0.5 L/s high in 10 samples at 2 fps (5 s), and a fish
    without peaks: 5 bursts / (2 fish x 5 s)."""
    height = analysis.BURST_PROMINENCE_BODY_LENGTHS_PER_S
    bursting = np.tile([0.0, height], 6)[:11]
    speed = np.stack([bursting, np.ones(11)])
    assert analysis.bursts_per_s(speed, 2.0) == pytest.approx(0.5)


def test_visible_tail_beats_reach_a_quarter_of_the_largest_angle():
    """Local maxima of |fin angle| (a plateau counts at its start) of at least
    VISIBLE_BEAT_FRACTION x theta_Fmax: 0.125 rad for fish 0, 0.25 for fish 1."""
    fin_angle = np.array([[0.0, 0.125, 0.0, -0.3, -0.3, 0.0, 0.1, 0.0],
                          [0.0, 0.25, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0]])
    traj = trajectory(np.zeros((2, 8, 3)), np.zeros((2, 8)), fin_angle=fin_angle)
    fish, sample = analysis.visible_tail_beats(traj, np.array([0.5, 1.0]))
    np.testing.assert_array_equal(fish, [0, 0, 1])
    np.testing.assert_array_equal(sample, [1, 3, 1])


# --- the group ---------------------------------------------------------------

def test_heading_is_a_unit_vector_even_from_a_drifted_quaternion():
    traj = trajectory(np.zeros((2, 3, 3)), [[0.3, 1.0, 2.0], [-1.0, 0.0, 3.0]],
                      pitch=np.full((2, 3), 0.4), quaternion_scale=1.001)
    np.testing.assert_allclose(np.linalg.norm(analysis.heading(traj), axis=-1), 1.0,
                               rtol=1e-12)


def test_a_pitched_mill_off_centre_at_several_depths_mills_fully_but_not_its_centre_fish():
    """Four fish circle (0.5, 0.25) at different depths, climbing at 0.4 rad:
    the milling index is taken in the horizontal plane about the group's
    centre, so each counts 1; a fifth fish at the centre counts 0 (no
    warning): 4/5."""
    centre = np.array([0.5, 0.25])
    offset = 0.25 * np.array([[1, 0], [0, 1], [-1, 0], [0, -1], [0, 0]])
    depth = np.array([0.25, -0.25, 0.5, -0.5, 0.0])
    position = np.column_stack((centre + offset, depth))[:, None, :]
    yaw = np.array([[0.5], [1.0], [-0.5], [0.0], [0.0]]) * math.pi
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mill = analysis.milling_index(trajectory(position[:4], yaw[:4],
                                                 pitch=np.full((4, 1), 0.4)))
        with_centre = analysis.milling_index(trajectory(position, yaw,
                                                        pitch=np.full((5, 1), 0.4)))
    assert mill == pytest.approx([1.0])
    assert with_centre == pytest.approx([0.8])


def brute_force_neighbours(traj):
    """Nearest-neighbour distance (L, inf beyond the search range) and overlap,
    every pair of every frame."""
    length = traj.body_length
    width = analysis.body_widths_m(traj)
    search_m = analysis.NEIGHBOUR_SEARCH_BODY_LENGTHS * length.max()
    offset = traj.position[:, None, :, :] - traj.position[None, :, :, :]
    distance = np.linalg.norm(offset, axis=-1)                    # (N, N, T)
    distance[np.arange(traj.fish_count), np.arange(traj.fish_count)] = np.inf
    nearest = distance.min(axis=1)
    nearest = np.where(nearest < search_m, nearest, np.inf) / length[:, None]
    touching = distance < 0.5 * (width[:, None] + width[None, :])[..., None]
    return nearest, touching.any(axis=1)


def spread_group(scale, axis):
    """Four fish along ``axis`` (in L = 3 cm x scale): two overlapping, one
    4.9 L from them, one 25 L from everyone (beyond the search); three frames,
    the group drifting and the lone fish coming within 8 L in the last."""
    length = 0.03 * scale
    along = np.array([[0.0, 0.0, 0.0], [0.1, 0.15, 0.1], [5.0, 5.0, 5.0],
                      [30.0, 30.0, 13.0]]) * length
    position = np.zeros((4, 3, 3))
    position[..., axis] = along
    position[..., 2] = 0.5 * length * np.arange(3)
    return trajectory(position, np.zeros((4, 3)), body_length_m=length,
                      body_width_m=0.2 * length)


@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize("scale", [1.0, 300.0])
def test_nearest_neighbours_and_overlaps_match_every_pair_at_any_body_size(scale, axis):
    """In body lengths the answer does not depend on the size of the fish
    (3 cm or 9 m), nor on the direction the group is spread in."""
    traj = spread_group(scale, axis)
    nearest, overlapping = analysis.neighbour_distances(traj)
    expected_nearest, expected_overlap = brute_force_neighbours(traj)
    np.testing.assert_allclose(nearest, expected_nearest, rtol=1e-9)
    np.testing.assert_array_equal(overlapping, expected_overlap)
    assert np.isinf(nearest[3, :2]).all() and overlapping[:2].all()


def test_neighbour_frames_searched_in_chunks_give_the_same_answer(monkeypatch):
    monkeypatch.setattr(analysis, "NEIGHBOUR_POINTS_PER_CHUNK", 8)   # 2 frames a chunk
    rng = np.random.default_rng(4)
    position = rng.uniform(-0.15, 0.15, size=(4, 5, 3))
    traj = trajectory(position, np.zeros((4, 5)), body_width_m=0.01)
    nearest, overlapping = analysis.neighbour_distances(traj)
    expected_nearest, expected_overlap = brute_force_neighbours(traj)
    np.testing.assert_allclose(nearest, expected_nearest, rtol=1e-9)
    np.testing.assert_array_equal(overlapping, expected_overlap)


def test_two_bodies_overlap_only_when_closer_than_their_half_widths():
    """Two 1 m fish 0.5 m wide: 0.5 m apart they touch without overlapping,
    0.25 m apart they overlap. The overlap is a mask for the distances."""
    position = np.zeros((2, 2, 3))
    position[1, :, 0] = [0.5, 0.25]
    traj = trajectory(position, np.zeros((2, 2)), body_length_m=1.0, body_width_m=0.5)
    nearest, overlapping = analysis.neighbour_distances(traj)
    np.testing.assert_allclose(nearest, [[0.5, 0.25], [0.5, 0.25]])
    np.testing.assert_array_equal(nearest[overlapping], [0.25, 0.25])


def test_a_lone_fish_has_no_neighbour_and_no_overlap():
    nearest, overlapping = analysis.neighbour_distances(
        trajectory(np.zeros((1, 3, 3)), np.zeros((1, 3))))
    assert np.isinf(nearest).all() and nearest[overlapping].size == 0


def test_float32_positions_give_the_float64_neighbours():
    results = []
    for position in stored_as_float32(spread_group(1.0, 0).position):
        traj = trajectory(np.zeros((4, 3, 3)), np.zeros((4, 3)), body_width_m=0.006)
        traj.position = position
        results.append(analysis.neighbour_distances(traj))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])


def test_body_widths_are_double_precision_metres():
    """Recorded widths as they are; without them the default width ratio of
    each length, both as float64 whatever the file stored."""
    traj = trajectory(np.zeros((2, 3, 3)), np.zeros((2, 3)))
    traj.body_length = np.array([0.03, 0.07], dtype=np.float32)
    ratio = FishParameters().body_width_body_lengths
    derived = analysis.body_widths_m(traj)
    assert derived.dtype == np.float64
    np.testing.assert_array_equal(derived, ratio * traj.body_length.astype(np.float64))
    traj.body_width = np.array([0.004, 0.01], dtype=np.float32)
    recorded = analysis.body_widths_m(traj)
    assert recorded.dtype == np.float64
    np.testing.assert_array_equal(recorded, traj.body_width)


# --- the module sequence and the direction -----------------------------------

def test_module_runs_include_the_cut_first_and_last_runs():
    runs = analysis.module_runs(np.array([[2, 2, 0, 0, 0], [1, 1, 1, 1, 1]]))
    np.testing.assert_array_equal(runs[0][0], [2, 0])
    np.testing.assert_array_equal(runs[0][1], [2, 3])
    np.testing.assert_array_equal(runs[1][0], [1])
    np.testing.assert_array_equal(runs[1][1], [5])


def test_no_fish_have_no_dwell_times():
    traj = trajectory(np.zeros((0, 5, 3)), np.zeros((0, 5)))
    dwell = analysis.dwell_times_s(traj)
    assert len(dwell) == 4 and all(times.shape == (0,) for times in dwell)


def test_transition_counts_read_a_decision_log_stored_as_floats():
    """Integer counts per (mode, before, chosen), first decisions (-1) skipped."""
    counts = analysis.transition_counts(np.array([-1.0, 0.0, 1.0, 1.0]),
                                        np.array([0.0, 1.0, 1.0, 3.0]),
                                        np.array([0.0, 0.0, 1.0, 1.0]))
    assert counts.dtype.kind == "i" and counts.sum() == 3
    assert counts[0, 0, 1] == counts[1, 1, 1] == counts[1, 1, 3] == 1


def test_transition_rows_without_decisions_are_nan_without_a_warning():
    counts = np.zeros((2, 4, 4), dtype=np.int64)
    counts[0, 2, 1] = 3
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        matrices = analysis.transition_matrices(counts)
    np.testing.assert_array_equal(matrices[0, 2], [0.0, 1.0, 0.0, 0.0])
    assert np.isnan(matrices[0, 0]).all() and np.isnan(matrices[1]).all()


def test_turn_reversals_count_only_turns_faster_than_the_threshold():
    """At exactly 0.3 rad/s a fish swims straight: + - + of 0.5, -0.5, 0.4."""
    rate = np.array([[0.3, -0.3, 0.5, -0.5, -0.3, 0.4], [0.5, 0.6, 0.0, 0.0, 0.0, 0.0]])
    reversals = analysis.turn_reversals(rate)
    assert reversals.dtype.kind == "i"
    np.testing.assert_array_equal(reversals, [2, 0])


def test_range_width_is_each_fish_s_5_to_95_percentile_width():
    values = np.stack([np.arange(101.0), 2.0 * np.arange(101.0)])
    np.testing.assert_allclose(analysis.range_width_m(values), [90.0, 180.0])
