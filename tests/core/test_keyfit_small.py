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
    FLOAT32_EPSILON, FLOAT32_MARGIN_ULPS, KeyFitError, count_keys, fit_channel, fit_channels)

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
