"""The fitter's curve (core/keyfit.py, ``_Curve``): how far a segment misses,
the greedy walk and the removal of keys, against references written here
from their docstrings. Short inputs, so each test is fast.
"""

import math

import numpy as np
import pytest

from lifefish_addon.core.keyfit import _Curve, _keys_of, _sample_slopes

SEEDS = (1, 2, 3)


def hermite(s, y0, y1, m0, m1):
    """The cubic Hermite polynomial of two keys' values and (scaled) slopes."""
    return ((2 * s**3 - 3 * s**2 + 1) * y0 + (s**3 - 2 * s**2 + s) * m0
            + (-2 * s**3 + 3 * s**2) * y1 + (s**3 - s**2) * m1)


def reference_excess(x, y, slope_left, slope_right, tol, start, end, between_frames=True):
    """A segment's largest |curve - sample| less the tolerance, and (densely
    sampled) how far the curve between two neighbouring samples lies beyond
    their range less the tolerance; -inf with no sample inside."""
    if end - start < 2:
        return -math.inf
    length = x[end] - x[start]
    m0, m1 = slope_right[start] * length, slope_left[end] * length

    def curve(frame):
        return hermite((frame - x[start]) / length, y[start], y[end], m0, m1)

    inside = np.arange(start + 1, end)
    result = np.abs(curve(x[inside]) - y[inside]).max() - tol
    if between_frames:
        for k in range(start, end):
            frame = np.linspace(x[k], x[k + 1], 4001)
            value = curve(frame)
            low, high = min(y[k], y[k + 1]), max(y[k], y[k + 1])
            result = max(result, np.maximum(value - high, low - value).max() - tol)
    return result


def random_curve(rng, count=12, channels=2):
    """A _Curve of random samples and slopes (gaps in the frames), with its
    inputs for the references."""
    x = np.cumsum(rng.integers(1, 4, count)).astype(float)
    samples = rng.normal(0, 1, (channels, count))
    slope_left, slope_right = rng.normal(0, 1.5, (2, channels, count))
    tol = rng.uniform(0.05, 0.3, channels)
    return _Curve(x, samples, slope_left, slope_right, tol), (x, samples, slope_left,
                                                               slope_right, tol)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("seed", SEEDS)
def test_excess_of_random_segments_matches_the_dense_reference(seed):
    """Random keys and slopes, so that segments swing between samples (once,
    twice or not at all), in either direction: the excess, with and without
    the swing between frames, is the reference's (and numpy does not warn of
    the cubics without real turns)."""
    rng = np.random.default_rng(seed)
    curve, (x, samples, slope_left, slope_right, tol) = random_curve(rng)
    count = x.size
    pairs = [(c, i, j) for c in range(2) for i in range(count) for j in range(i + 1, count)]
    c, start, end = np.array(pairs).T
    flat_start, flat_end = c * count + start, c * count + end
    with_swing = curve.excess(flat_start, flat_end)
    without_swing = curve.excess(flat_start, flat_end, between_frames=False)
    for n, (channel, i, j) in enumerate(pairs):
        args = (x, samples[channel], slope_left[channel], slope_right[channel], tol[channel], i, j)
        assert with_swing[n] == pytest.approx(reference_excess(*args), abs=1e-6)
        assert without_swing[n] == pytest.approx(
            reference_excess(*args, between_frames=False), abs=1e-9)
    assert np.sum(with_swing > without_swing + 1e-3) > 10    # the swings count


@pytest.mark.parametrize("slope", [1.0, -2.0, 1 / 12])
def test_a_segment_turning_twice_between_flat_samples(slope):
    """Samples 0, 0, 0 at frames 0, 1, 2 and slope m at both ends: the curve
    2m s (1 - s)(1 - 2s) passes the middle sample and turns at
    s = (3 -+ sqrt 3) / 6, sqrt(3)/9 |m| beyond the samples' range. (With
    m = 1/12 its slope's s^2 coefficient, 12 m, is exactly 1.)"""
    x = np.arange(3.0)
    flat = np.zeros((1, 3))
    slopes = np.full((1, 3), slope)
    curve = _Curve(x, flat, slopes, slopes, np.array([0.1]))
    swing = math.sqrt(3) / 9 * abs(slope)
    assert curve.excess(np.array([0]), np.array([2]))[0] == pytest.approx(swing - 0.1)
    assert curve.excess(np.array([0]), np.array([2]), between_frames=False)[0] == pytest.approx(
        -0.1)
    # The deviation is at the samples only: none here.
    assert curve.deviation(np.array([True, False, True]))[0] == pytest.approx(0.0, abs=1e-15)


def test_a_segment_starting_flat_turns_once():
    """Samples 0, 0, 0 at frames 0, 1, 2, slope 0 at the start and m at the
    end: the curve 2m s^2 (s - 1) misses the middle sample by |m|/4 and
    turns at s = 2/3, 8|m|/27 beyond the samples' range. (With m = 1/6 its
    slope's s^2 coefficient, 6 m, is exactly 1.)"""
    x = np.arange(3.0)
    for m in (1.0, -0.5, 1 / 6):
        slope = np.array([[0.0, 0.0, m]])
        curve = _Curve(x, np.zeros((1, 3)), slope, slope, np.array([0.01]))
        start, end = np.array([0]), np.array([2])
        assert curve.excess(start, end)[0] == pytest.approx(8 * abs(m) / 27 - 0.01)
        assert curve.excess(start, end, between_frames=False)[0] == pytest.approx(
            abs(m) / 4 - 0.01)


def test_a_swing_in_a_channels_last_interval_is_against_its_last_two_samples():
    """Falling from 1 to 0 over frames 0..3, flat at the start and rising at
    the end (scaled slope 1.5), the curve 3.5 s^3 - 4.5 s^2 + 1 passes the
    inner samples and dips below 0 between the last two: how far is
    measured from their range, not the range of the two before."""
    x = np.arange(4.0)
    s = x / 3
    samples = (3.5 * s**3 - 4.5 * s**2 + 1)[None, :]
    slope = np.array([[0.0, 0.0, 0.0, 0.5]])
    curve = _Curve(x, samples, slope, slope, np.array([0.01]))
    excess = curve.excess(np.array([0]), np.array([3]))[0]
    assert excess == pytest.approx(
        reference_excess(x, samples[0], slope[0], slope[0], 0.01, 0, 3), abs=1e-6)
    assert excess > 0.05


@pytest.mark.filterwarnings("error")
def test_a_parabolic_segment_turning_once_between_two_samples():
    """Slopes r and -r over frames 0..3 make the parabola 3r s (1 - s); with
    the inner samples on it, it peaks r/12 above them at frame 1.5 (and
    numpy does not warn of the cubic's zero leading coefficient)."""
    r = 1.2
    x = np.arange(4.0)
    samples = np.array([[0.0, 2 * r / 3, 2 * r / 3, 0.0]])
    slope = np.array([[r, 0.0, 0.0, -r]])
    curve = _Curve(x, samples, slope, slope, np.array([0.01]))
    assert curve.excess(np.array([0]), np.array([3]))[0] == pytest.approx(r / 12 - 0.01)


def test_deviation_is_each_channels_own():
    """Two channels of different tolerances: each one's deviation is its
    largest |curve - sample|."""
    x = np.arange(5.0)
    samples = np.array([[0.0, 0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0, 1.0]])
    slope_left, slope_right, _ = _sample_slopes(x, samples, np.array([0.01, 0.01]))
    curve = _Curve(x, samples, slope_left, slope_right, np.array([0.3, 0.01]))
    keys = np.zeros(10, dtype=bool)
    keys[[0, 4, 5, 9]] = True
    # The segment is 4 s^3 - 3 s^2 in s = frame / 4, -1/4 at frame 2.
    np.testing.assert_allclose(curve.deviation(keys), [0.25, 0.25])


def test_a_deviation_exactly_at_the_fit_tolerance_fits():
    """The curve 4 s^3 - 3 s^2 over five samples 0, 0, 0, 0, 1 (the fitter's
    slopes) misses the middle one by 1/4, and turns there: with a tolerance
    of exactly 1/4 the segment fits (its excess is <= 0), so the greedy walk
    takes it whole and the removal lets the middle key go."""
    x = np.arange(5.0)
    samples = np.array([[0.0, 0.0, 0.0, 0.0, 1.0]])
    curve = _Curve(x, samples, *_sample_slopes(x, samples, np.array([0.01]))[:2],
                   np.array([0.25]))
    assert curve.excess(np.array([0]), np.array([4]))[0] == 0.0
    ends = np.array([True, False, False, False, True])
    assert curve.fit_greedily(ends).tolist() == ends.tolist()
    keys = np.array([True, False, True, False, True])
    only_middle = np.array([False, False, True, False, False])
    curve.remove_unneeded(keys, removable=only_middle, first=only_middle)
    assert keys.tolist() == ends.tolist()


# --- the greedy walk --------------------------------------------------------------------

def reference_greedy(curve, anchors):
    """Walks between neighbouring anchors, one at a time: from each key the
    reach starts at the last segment's length (2 at first, never less),
    doubles while the segment fits (never past the next anchor), then
    bisects between the longest reach that fits and the shortest that
    misses."""
    keys = anchors.copy()
    anchor_index = np.flatnonzero(anchors)

    def fits(a, b):
        return curve.excess(np.array([a]), np.array([b]))[0] <= 0

    for current, stop in zip(anchor_index[:-1], anchor_index[1:]):
        last_length = 2
        while current < stop:
            low, high = current + 1, None
            probe = min(current + max(last_length, 2), stop)
            while fits(current, probe):
                low = probe
                if probe == stop:
                    break
                probe = min(2 * probe - current, stop)
            else:
                high = probe
            while high is not None and high - low > 1:
                probe = (low + high) // 2
                if fits(current, probe):
                    low = probe
                else:
                    high = probe
            keys[low] = True
            last_length = low - current
            current = low
    return keys


def noisy_curve(rng, count, channels):
    """A _Curve of smooth-ish random channels with the fitter's own slopes."""
    x = np.arange(float(count))
    t = x / count
    samples = np.array([np.sin(2 * np.pi * rng.uniform(1, 4) * t + rng.uniform(0, 6))
                        + rng.normal(0, 0.02, count) for _ in range(channels)])
    tol = rng.uniform(0.01, 0.05, channels)
    slope_left, slope_right, _ = _sample_slopes(x, samples, tol)
    return _Curve(x, samples, slope_left, slope_right, tol)


@pytest.mark.parametrize("seed", SEEDS)
def test_greedy_walks_match_the_one_at_a_time_reference(seed):
    """All walks at once (several channels, anchors at random frames and
    neighbouring ones) place the keys the sequential walk does; each
    segment fits, and each key not an anchor is as far on as a segment
    fits: one frame more misses."""
    rng = np.random.default_rng(seed)
    count, channels = 90, 3
    curve = noisy_curve(rng, count, channels)
    anchors = np.zeros(count * channels, dtype=bool)
    anchors[::count] = anchors[count - 1::count] = True
    anchors[rng.choice(anchors.size, 12, replace=False)] = True
    anchors[[count + 40, count + 41]] = True
    keys = curve.fit_greedily(anchors)
    np.testing.assert_array_equal(keys, reference_greedy(curve, anchors))
    index = np.flatnonzero(keys)
    assert np.all(curve.excess(index[:-1], index[1:]) <= 0)
    grown = ~anchors[index[1:]]
    assert np.all(curve.excess(index[:-1][grown], index[1:][grown] + 1) > 0)
    assert keys.sum() > anchors.sum() + 10


# --- removing keys -------------------------------------------------------------------------

def reference_remove(curve, keys, removable, first):
    """Rounds, as documented: test the untested removable keys (at first
    those of ``first``) against their current neighbours, all at once; of
    each run of neighbouring keys that could go, every other one goes (the
    first of the run, the third, ...); their neighbours are tested again."""
    keys = keys.copy()
    untested = first & removable
    while True:
        index = np.flatnonzero(keys)
        candidates = [p for p in range(1, index.size - 1) if untested[index[p]]]
        if not candidates:
            return keys
        untested[index[candidates]] = False
        can_go = [p for p in candidates
                  if curve.excess(np.array([index[p - 1]]), np.array([index[p + 1]]))[0] <= 0]
        if not can_go:
            return keys
        going, rank = [], 0
        for n, p in enumerate(can_go):
            rank = rank + 1 if n > 0 and p == can_go[n - 1] + 1 else 0
            if rank % 2 == 0:
                going.append(p)
        for p in going:
            keys[index[p]] = False
            for neighbour in (index[p - 1], index[p + 1]):
                untested[neighbour] = removable[neighbour]


@pytest.mark.parametrize("seed", SEEDS)
def test_removal_matches_the_documented_rounds(seed):
    """From every sample a key, with random removable keys and a random first
    round: the keys left are those of the reference's rounds, and every
    segment still fits."""
    rng = np.random.default_rng(seed)
    count, channels = 60, 2
    curve = noisy_curve(rng, count, channels)
    ends = np.zeros(count * channels, dtype=bool)
    ends[::count] = ends[count - 1::count] = True
    removable = ~ends & (rng.uniform(size=ends.size) < 0.8)
    first = rng.uniform(size=ends.size) < 0.3
    keys = np.ones(ends.size, dtype=bool)
    expected = reference_remove(curve, keys, removable, first)
    curve.remove_unneeded(keys, removable, first)
    np.testing.assert_array_equal(keys, expected)
    assert keys.sum() < ends.size - 20
    assert np.all(keys[~removable])
    index = np.flatnonzero(keys)
    assert np.all(curve.excess(index[:-1], index[1:]) <= 0)


# --- the keys written ---------------------------------------------------------------------

@pytest.mark.parametrize("frames, free", [
    ([0, 192, 195], [False, False, False]),     # handles 64 and 1 frames long: aligned
    ([0, 195, 198], [False, True, False]),      # 65 and 1: free
    ([0, 3, 198], [False, True, False]),        # 1 and 65: free
    ([0, 3, 195], [False, False, False]),
])
def test_handles_are_free_where_one_is_over_64_times_the_other(frames, free):
    x = np.array(frames, dtype=float)
    samples = np.array([[0.0, 1.0, 3.0]])
    slope = np.array([[0.5, 0.25, 0.5]])
    keys = _keys_of(x, samples, slope, slope, np.ones((1, 3), dtype=bool), [0.0])[0]
    assert keys.free.tolist() == free
    assert not keys.kink.any()
