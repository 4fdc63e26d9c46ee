"""The parts of the Bezier key fitter (core/keyfit.py) against references
written here from their docstrings: the keys' slopes and kinks, and the
extremes a periodic channel keeps. Short inputs, so each test is fast.
"""

import numpy as np
import pytest

from lifefish_addon.core.keyfit import _keep_extremes, _limited, _sample_slopes

SEEDS = (1, 2, 3)


def parabola_slope(x, y, at):
    """The slope at frame ``at`` of the parabola through three samples."""
    return np.polyfit(np.asarray(x, dtype=float) - at, y, 2)[1]


def fritsch_carlson(slope, secant):
    """0 unless of the secant's sign, at most 3 times the secant."""
    if slope * secant <= 0:
        return 0.0
    return float(np.sign(slope) * min(abs(slope), 3 * abs(secant)))


def reference_slopes(x, y, tol):
    """(left, right, kink) of one channel, sample by sample, from the
    docstrings of _sample_slopes and KINK_DOMINANCE."""
    count = len(y)
    secant = np.diff(y) / np.diff(x)
    if count == 2:
        return [secant[0]] * 2, [secant[0]] * 2, [False, False]
    left, right, kink = [0.0] * count, [0.0] * count, [False] * count
    change = {j: abs(secant[j] - secant[j - 1]) for j in range(1, count - 1)}
    for j in range(1, count - 1):
        before, after = secant[j - 1], secant[j]
        if before * after > 0:
            slope = parabola_slope(x[j - 1:j + 2], y[j - 1:j + 2], x[j])
            bound = 3 * min(abs(before), abs(after))
            left[j] = right[j] = float(np.sign(slope) * min(abs(slope), bound))
        neighbour = max(change.get(j - 1, 0.0), change.get(j + 1, 0.0))
        step = min(x[j] - x[j - 1], x[j + 1] - x[j])
        kink[j] = bool(change[j] * step > tol and change[j] > 3 * neighbour)
    one_sided_left = {}
    one_sided_right = {}
    for j in range(1, count):
        slope = (parabola_slope(x[j - 2:j + 1], y[j - 2:j + 1], x[j]) if j >= 2
                 else secant[j - 1])
        one_sided_left[j] = fritsch_carlson(slope, secant[j - 1])
    for j in range(count - 1):
        slope = (parabola_slope(x[j:j + 3], y[j:j + 3], x[j]) if j + 2 <= count - 1
                 else secant[j])
        one_sided_right[j] = fritsch_carlson(slope, secant[j])
    left[0] = right[0] = one_sided_right[0]
    left[-1] = right[-1] = one_sided_left[count - 1]
    for j in range(1, count - 1):
        if kink[j]:
            left[j], right[j] = one_sided_left[j], one_sided_right[j]
    return left, right, kink


def zigzag(rng, x):
    """A piecewise straight channel with corners at random samples, the
    second and the last but one among them."""
    count = len(x)
    corners = np.unique(np.r_[0, 1, rng.choice(np.arange(3, count - 3), 4, replace=False),
                              count - 2, count - 1])
    heights = rng.uniform(-1, 1, corners.size)
    return np.interp(x, x[corners], heights)


@pytest.mark.parametrize("seed", SEEDS)
def test_slopes_and_kinks_follow_the_documented_rule(seed):
    """Random channels, zigzags and gaps in the frames: each sample's left
    and right slopes and kink flag are those the docstrings describe."""
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.integers(1, 4, 14)).astype(float)
    samples = np.array([rng.normal(0, 1, 14), np.cumsum(rng.normal(0, 1, 14)),
                        zigzag(rng, x), -zigzag(rng, x), np.sin(x / 3.0)])
    tol = np.array([0.05, 0.05, 1e-3, 1e-3, 0.05])
    left, right, kink = _sample_slopes(x, samples, tol)
    assert kink[2:4].any()                       # the zigzags have kinks
    for c in range(samples.shape[0]):
        expected_left, expected_right, expected_kink = reference_slopes(x, samples[c], tol[c])
        np.testing.assert_allclose(left[c], expected_left, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(right[c], expected_right, rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(kink[c], expected_kink)


@pytest.mark.parametrize("count", [2, 3, 4])
def test_slopes_of_very_short_channels(count):
    """Two samples take the secant; three or four the one-sided parabolas at
    the ends; each channel its own (two channels at once)."""
    rng = np.random.default_rng(count)
    x = np.cumsum(rng.integers(1, 4, count)).astype(float)
    samples = rng.normal(0, 1, (2, count))
    left, right, kink = _sample_slopes(x, samples, np.full(2, 0.01))
    for c in range(2):
        expected_left, expected_right, expected_kink = reference_slopes(x, samples[c], 0.01)
        np.testing.assert_allclose(left[c], expected_left, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(right[c], expected_right, rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(kink[c], expected_kink)


def test_end_slopes_are_limited_to_three_secants():
    """The parabola at an end points past three times its secant; the slope
    is limited to that, on either sign."""
    x = np.arange(3.0)
    samples = np.array([[0.0, 2.0, -8.0], [0.0, -2.0, 8.0]])
    left, right, _ = _sample_slopes(x, samples, np.full(2, 0.01))
    # The parabolas' slopes at frame 0 are +8 and -8; the secants +2 and -2.
    np.testing.assert_allclose(right[:, 0], [6.0, -6.0])
    np.testing.assert_allclose(left[:, 0], [6.0, -6.0])


@pytest.mark.parametrize("slope, secant, limited", [
    (8.0, 2.0, 6.0), (-8.0, -2.0, -6.0), (1.0, 2.0, 1.0), (-1.0, 2.0, 0.0),
    (0.5, -2.0, 0.0), (3.0, 0.0, 0.0), (0.0, 1.0, 0.0)])
def test_fritsch_carlson_limit(slope, secant, limited):
    assert _limited(np.array([slope]), np.array([secant]))[0] == limited


@pytest.mark.parametrize("x, tol, kink", [
    ([0, 1, 2, 3, 4, 5], 0.5, False),       # a change of 0.5 a frame over a frame: 0.5
    ([0, 1, 2, 3, 4, 5], 0.25, True),
    ([0, 1, 3, 5, 7, 9], 0.75, True),       # over two frames (the shorter side): 1.0
    ([0, 1, 3, 5, 7, 9], 1.0, False),
])
def test_a_kink_needs_a_change_larger_than_the_tolerance_per_frame(x, tol, kink):
    """The slope changes by 0.5 a frame at sample 3; times the shorter of the
    two steps beside it, that must exceed the tolerance."""
    x = np.array(x, dtype=float)
    secant = np.array([0.0, 0.0, 0.0, 0.5, 0.5])
    samples = np.r_[0.0, np.cumsum(secant * np.diff(x))][None, :]
    assert _sample_slopes(x, samples, np.array([tol]))[2][0, 3] == kink


@pytest.mark.parametrize("ratio, kink", [(3.0, False), (3.5, True)])
def test_a_kink_dominates_its_neighbours_more_than_three_times(ratio, kink):
    """Secants 0, 0.25, 0.25 + 0.25 * ratio, ...: the change of slope at
    sample 2 is ``ratio`` times the change at sample 1 (and at 3)."""
    x = np.arange(6.0)
    secant = np.array([0.0, 0.25, 0.25 + 0.25 * ratio, 0.5 + 0.25 * ratio, 0.75 + 0.25 * ratio])
    samples = np.r_[0.0, np.cumsum(secant)][None, :]
    assert _sample_slopes(x, samples, np.array([0.01]))[2][0, 2] == kink


# --- periodic extremes -------------------------------------------------------------

def reference_extremes(y, tol):
    """Frames of the extremes kept: where the samples turn (at the last of a
    run of equal ones) with swings to the turns (or ends) either side both
    larger than the tolerance."""
    turns = []
    last_direction = 0
    for j in range(len(y) - 1):
        direction = np.sign(y[j + 1] - y[j])
        if direction == 0:
            continue
        if last_direction != 0 and direction != last_direction:
            turns.append(j)
        last_direction = direction
    kept = []
    for n, j in enumerate(turns):
        before = y[turns[n - 1]] if n > 0 else y[0]
        after = y[turns[n + 1]] if n + 1 < len(turns) else y[-1]
        if abs(y[j] - before) > tol and abs(y[j] - after) > tol:
            kept.append(j)
    return kept


def kept_extremes(samples, tol, periodic):
    forced = np.zeros(samples.shape, dtype=bool)
    _keep_extremes(samples, np.asarray(tol, dtype=float), np.asarray(periodic), forced)
    return forced


@pytest.mark.parametrize("seed", SEEDS)
def test_periodic_channels_keep_their_documented_extremes(seed):
    """Beats with plateaus (runs of equal samples), flat starts, small
    ripples and one-sided swings, several channels at once; channels not
    marked periodic keep none."""
    rng = np.random.default_rng(seed)
    t = np.arange(40.0)
    beat = np.round(np.sin(t / rng.uniform(1.0, 2.0) + rng.uniform(0, 6)), 1)
    ripple = 0.3 * np.sin(t / 1.3) + rng.normal(0, 0.1, 40)
    flat_start = np.r_[0.0, 0.0, 0.0, np.round(rng.normal(0, 1, 37), 1)]
    samples = np.array([beat, ripple, flat_start, np.round(rng.normal(0, 1, 40), 1),
                        beat[::-1], np.r_[beat[:20], np.full(20, beat[19])]])
    tol = np.array([0.3, 0.2, 0.4, 0.5, 0.3, 0.3])
    periodic = np.array([True, True, True, True, False, True])
    forced = kept_extremes(samples, tol, periodic)
    for c in range(samples.shape[0]):
        expected = reference_extremes(samples[c], tol[c]) if periodic[c] else []
        assert np.flatnonzero(forced[c]).tolist() == expected, c
    assert forced.sum() > 20


@pytest.mark.parametrize("values, kept", [
    ([0.0, 1.0, 0.5], []),                  # the swing after the peak is only 0.5
    ([0.0, 1.0, 0.25], [1]),
    ([0.5, 1.0, 0.0], []),                  # the swing before is only 0.5
    ([0.25, 1.0, 0.0], [1]),
    ([0.0, 1.0, 0.0, 0.0], [1]),            # a single turn
    ([0.0, 1.0, 1.0, 0.75, 0.0], [2]),      # at the last of the run
    ([0.0, 1.0, 0.0, 0.25, 0.0, 1.0], [1]),
    ([0.0, 1.0, 0.0, 0.25, -1.0, 1.0], [1, 4]),
])
def test_an_extreme_is_kept_when_both_swings_exceed_the_tolerance(values, kept):
    """Tolerance 0.5: a swing of exactly 0.5 is not enough."""
    forced = kept_extremes(np.array([values]), [0.5], [True])
    assert np.flatnonzero(forced[0]).tolist() == kept
