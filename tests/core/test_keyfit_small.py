"""The Bezier key fitter (core/keyfit.py) on short channels, fast.

Each test fits a few dozen samples, so that the mutation run, which gives a
function's tests a few seconds in all, reaches them. The judge of the curve
is ``bezier_reference`` (Blender's evaluation re-done in 32-bit floats), as
in test_keyfit.py.
"""

import math

import numpy as np
import pytest

from bezier_reference import evaluate
from lifefish_addon.core.keyfit import (
    FLOAT32_EPSILON, FLOAT32_MARGIN_ULPS, GREEDY_BLOCK_FRAMES, KeyFitError, count_keys,
    fit_channel, fit_channels)

ONE_DEGREE = math.radians(1.0)
SEEDS = (1, 2, 3)


def blender_values(keys, frames):
    return evaluate(keys.co, keys.handle_left, keys.handle_right, frames).astype(float)


def assert_fits(keys, frames, values, tolerance):
    """The curve Blender evaluates stays within ``tolerance`` of every sample,
    and between two neighbouring samples within ``tolerance`` of their range;
    the keys are samples, the ends among them; the fitter's own deviation is
    the curve's."""
    frames = np.asarray(frames, dtype=float)
    deviation = np.abs(blender_values(keys, frames) - values).max()
    assert deviation <= tolerance
    assert keys.max_deviation == pytest.approx(deviation, abs=1e-6)
    at = np.searchsorted(frames, keys.frame)
    np.testing.assert_array_equal(frames[at], keys.frame)
    np.testing.assert_array_equal(keys.value, values[at])
    assert keys.frame[0] == frames[0] and keys.frame[-1] == frames[-1]
    dense = np.linspace(frames[0], frames[-1], 16 * frames.size)
    sample = np.minimum(np.searchsorted(frames, dense, side="right") - 1, frames.size - 2)
    low = np.minimum(values[sample], values[sample + 1]) - tolerance
    high = np.maximum(values[sample], values[sample + 1]) + tolerance
    curve = blender_values(keys, dense)
    assert np.all((curve >= low) & (curve <= high))


def beat(rng, count, period_frames, amplitude=0.3):
    t = np.arange(count)
    return amplitude * np.sin(2 * np.pi * t / period_frames + rng.uniform(0, 2 * np.pi))


# --- the tolerance holds -------------------------------------------------------------

@pytest.mark.parametrize("seed", SEEDS)
def test_short_random_channels_fit_within_tolerance(seed):
    """Random walks, noise and beats of 60 samples, gaps in the frames or not,
    periodic or not: Blender's curve stays within the tolerance at and
    between the frames."""
    rng = np.random.default_rng(seed)
    frames = np.arange(60)
    gappy = np.cumsum(rng.integers(1, 4, 60)) - 20
    signals = [
        (frames, np.cumsum(rng.normal(0, 0.01, 60)), 0.003, False),
        (gappy, np.cumsum(rng.normal(0, 0.01, 60)), 0.003, False),
        (frames, rng.normal(0, 0.01, 60), 0.004, False),
        (frames, beat(rng, 60, rng.uniform(4, 9)), ONE_DEGREE, True),
        (gappy, beat(rng, 60, rng.uniform(8, 20)), ONE_DEGREE, True),
        (frames, beat(rng, 60, 7.0) + rng.normal(0, 0.02, 60), ONE_DEGREE, False),
    ]
    for x, values, tolerance, periodic in signals:
        keys = fit_channel(x, values, tolerance, periodic)
        assert_fits(keys, x, values, tolerance)


@pytest.mark.parametrize("seed", SEEDS)
def test_channels_fitted_together_keep_each_tolerance(seed):
    """Several channels of different tolerances in one call: each holds its own."""
    rng = np.random.default_rng(seed)
    frames = np.arange(50)
    values = np.column_stack([np.cumsum(rng.normal(0, 0.01, 50)), beat(rng, 50, 6.0),
                              np.cumsum(rng.normal(0, 0.05, 50))])
    tolerance = np.array([0.002, ONE_DEGREE, 0.02])
    fitted = fit_channels(frames, values, tolerance, [False, True, False])
    assert count_keys(fitted) == (150, sum(keys.key_count for keys in fitted))
    for keys, channel, channel_tolerance in zip(fitted, values.T, tolerance):
        assert_fits(keys, frames, channel, channel_tolerance)


# --- one sample, two samples --------------------------------------------------------

def test_one_sample_is_one_key_with_flat_handles_a_frame_either_side():
    keys = fit_channel([7], [0.5], 0.01)
    np.testing.assert_array_equal(keys.co, [[7.0, 0.5]])
    np.testing.assert_array_equal(keys.handle_left, [[6.0, 0.5]])
    np.testing.assert_array_equal(keys.handle_right, [[8.0, 0.5]])
    for flags in (keys.kink, keys.free):
        assert flags.dtype == bool and flags.shape == (1,) and not flags.any()
    assert keys.handle_types().tolist() == ["ALIGNED"]
    assert keys.max_deviation == 0.0
    assert count_keys([keys]) == (1, 1)


def test_two_samples_of_several_channels_take_their_own_secants():
    fitted = fit_channels([2, 5], [[0.0, 1.0], [3.0, -2.0]], 0.01)
    for keys, secant in zip(fitted, (1.0, -1.0)):
        assert keys.key_count == 2
        for handles, sign in ((keys.handle_left, -1), (keys.handle_right, 1)):
            rise = sign * (handles[:, 1] - keys.value)
            run = sign * (handles[:, 0] - keys.frame)
            np.testing.assert_allclose(rise / run, secant)
        assert not keys.kink.any()


# --- the float32 margin ----------------------------------------------------------------

def test_a_tolerance_of_twice_the_float32_margin_is_accepted():
    """A constant channel of 1.0 has a margin of FLOAT32_MARGIN_ULPS epsilons;
    a tolerance of twice that leaves half of it to fit, which is allowed,
    and anything finer is refused (all these numbers are powers of two)."""
    margin = FLOAT32_MARGIN_ULPS * FLOAT32_EPSILON
    keys = fit_channel([0, 1, 2], [1.0, 1.0, 1.0], 2 * margin)
    assert keys.key_count == 2
    with pytest.raises(KeyFitError, match="channel 0: tolerance .* is too fine"):
        fit_channel([0, 1, 2], [1.0, 1.0, 1.0], 1.99 * margin)


def test_late_frames_of_a_fast_channel_need_a_coarser_tolerance():
    """At frame 100,000 a float32 frame is off by up to 0.004 frames: a
    channel moving 0.01 a frame cannot hold 0.3e-3 there, while the same
    values at frames 0 to 10 can."""
    frames = np.arange(99990, 100001)
    values = 0.01 * (frames - 99990.0)
    with pytest.raises(KeyFitError, match="too fine .* at frames up to 100000"):
        fit_channel(frames, values, 0.3e-3)
    keys = fit_channel(frames - 99990, values, 0.3e-3)
    assert keys.key_count == 2


def test_a_long_gap_between_frames_is_a_slow_slope():
    """Across 1,000 frames a rise of 1,000 is a slope of 1 a frame, whose
    margin is far inside 0.1."""
    keys = fit_channel([0, 1000, 2000], [0.0, 1000.0, 2000.0], 0.1)
    assert keys.key_count == 2
    assert_fits(keys, [0, 1000, 2000], np.array([0.0, 1000.0, 2000.0]), 0.1)


# --- input -------------------------------------------------------------------------------

@pytest.mark.parametrize("frames, values, tolerance, periodic, message", [
    ([1, 2.5, 3], [0, 1, 2], 0.1, False, r"^frames: must be whole numbers \(integer frames\)$"),
    ([1, 2, 2], [0, 1, 2], 0.1, False, r"^frames: must be strictly increasing$"),
    (np.array([5, 3], dtype=np.uint8), [0, 1], 0.1, False,
     r"^frames: must be strictly increasing$"),
    ([1, 2, 3], np.zeros((3, 0)), 0.1, False, r"^values: no channel to fit$"),
    ([1, 2], [0, 1, 2], 0.1, False, r"for 2 frames, got shape \(3,\)$"),
    ([1, 2, 3], [[0, 0], [1, np.inf], [2, 2]], 0.1, False,
     r"^values: channel 1 has a value that is not finite$"),
    ([1, 2], np.zeros((2, 2)), 0.1, [[True], [True, False]],
     r"^periodic: expected a bool or one per channel"),
])
def test_bad_input_is_named_exactly(frames, values, tolerance, periodic, message):
    with pytest.raises(KeyFitError, match=message):
        fit_channels(frames, values, tolerance, periodic)


def test_unsigned_samples_are_values_not_wrapped_differences():
    """A falling channel given as unsigned integers falls (its differences
    are taken in floats)."""
    values = np.array([9, 6, 3, 0], dtype=np.uint8)
    keys = fit_channels([0, 1, 2, 3], values[:, None], 0.01)[0]
    assert keys.key_count == 2
    np.testing.assert_allclose(keys.handle_right[0], [1.0, 6.0], rtol=1e-6)


def test_channels_are_not_periodic_by_default():
    """A beat fitted by default keeps no more keys than one marked not periodic."""
    rng = np.random.default_rng(5)
    frames = np.arange(40)
    values = beat(rng, 40, 6.3) + 0.3 * beat(rng, 40, 2.9)
    default = fit_channels(frames, values, 0.05)[0]
    plain = fit_channels(frames, values, 0.05, False)[0]
    periodic = fit_channels(frames, values, 0.05, True)[0]
    np.testing.assert_array_equal(default.frame, plain.frame)
    assert periodic.key_count != plain.key_count


# --- cuts ------------------------------------------------------------------------------

def test_a_cut_stays_a_key_where_its_segments_merged_miss():
    """Each GREEDY_BLOCK_FRAMES-th sample is a cut the walks start from; on
    this sine the segment merged across it (the same slopes at its two
    neighbouring keys, handles at thirds) misses, so the cut stays a key."""
    frames = np.arange(GREEDY_BLOCK_FRAMES + 70)
    values = 0.3 * np.sin(2 * np.pi * frames / 60.0)
    keys = fit_channel(frames, values, 0.001)
    assert_fits(keys, frames, values, 0.001)
    cut = np.flatnonzero(keys.frame == GREEDY_BLOCK_FRAMES)
    assert cut.size == 1
    before, after = cut[0] - 1, cut[0] + 1
    slope_before = ((keys.handle_right[before, 1] - keys.value[before])
                    / (keys.handle_right[before, 0] - keys.frame[before]))
    slope_after = ((keys.value[after] - keys.handle_left[after, 1])
                   / (keys.frame[after] - keys.handle_left[after, 0]))
    merged = keys.frame[after] - keys.frame[before]
    co = keys.co[[before, after]]
    handle_right = co[0] + merged / 3 * np.array([1.0, slope_before])
    handle_left = co[1] - merged / 3 * np.array([1.0, slope_after])
    inside = frames[(frames > co[0, 0]) & (frames < co[1, 0])]
    curve = evaluate(co, [handle_left] * 2, [handle_right] * 2, inside)
    assert np.abs(curve - values[inside]).max() > 0.001
