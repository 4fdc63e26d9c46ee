"""Counter-based random numbers: one independent stream per fish.

A value depends only on (the fish's seed, a counter, a channel), never on
how many other fish there are or in which order they were drawn, so the
simulation can draw for any subset of fish in one vectorised call and adding
an eleventh fish leaves the first ten unchanged. The generator is the
SplitMix64 finaliser applied to a combined key; integer arithmetic makes it
bit-identical on every platform and numpy version.
"""

from __future__ import annotations

import numpy as np

_MASK = 0xFFFFFFFFFFFFFFFF
_GOLDEN = 0x9E3779B97F4A7C15
_MIX_1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX_2 = np.uint64(0x94D049BB133111EB)
_CHANNEL_STRIDE = np.uint64(0xD1B54A32D192ED03)
_TO_UNIT = 2.0 ** -53

# Channels: what a draw is for. Each decision of a fish uses its decision
# counter with these channels; initial conditions use counter 0 of their own.
MODULE_CHOICE = 0
THETA_DEFLECTION = 1
PHI_DEFLECTION = 2
FORCE_JITTER = 3
DURATION_JITTER = 4
INITIAL_POSITION_X = 16
INITIAL_POSITION_Y = 17
INITIAL_POSITION_Z = 18
INITIAL_YAW = 19
GUIDE_OFFSET_1 = 20
GUIDE_OFFSET_2 = 21
GUIDE_OFFSET_3 = 22


def _splitmix64(values: np.ndarray) -> np.ndarray:
    """The SplitMix64 output function on a uint64 array (wrapping arithmetic).

    Arrays of at least one dimension wrap silently in numpy; scalars would warn.
    """
    z = np.atleast_1d(np.asarray(values, dtype=np.uint64)) + np.uint64(_GOLDEN)
    z = (z ^ (z >> np.uint64(30))) * _MIX_1
    z = (z ^ (z >> np.uint64(27))) * _MIX_2
    return z ^ (z >> np.uint64(31))


def _channel_offsets(channels) -> np.ndarray:
    return np.array([(channel * _GOLDEN) & _MASK for channel in channels],
                    dtype=np.uint64)


def stream_keys(fish_seed: np.ndarray) -> np.ndarray:
    """The (N,) stream keys of fish with the given seeds."""
    seeds = np.atleast_1d(np.asarray(fish_seed)).astype(np.uint64)
    return _splitmix64(_splitmix64(seeds))


def fish_seeds(seed: int, count: int) -> np.ndarray:
    """Per-fish seeds derived from one run seed: fish i's depends on i only."""
    if count < 0:
        raise ValueError(f"fish count must not be negative, got {count}")
    base = _splitmix64(np.array([int(seed) & _MASK], np.uint64))
    index = np.arange(count, dtype=np.uint64)
    return _splitmix64(base ^ (index * _CHANNEL_STRIDE))


def counter_mixes(counters: np.ndarray, channels: tuple[int, ...]) -> np.ndarray:
    """(len(counters), len(channels)) uint64: the part of a draw that depends
    on its counter and channel only, the same for every fish."""
    counter = np.atleast_1d(np.asarray(counters)).astype(np.uint64)
    return _splitmix64(counter[:, None] * _CHANNEL_STRIDE
                       + _channel_offsets(channels)[None, :])


def uniform_from_mixes(keys: np.ndarray, mixes: np.ndarray) -> np.ndarray:
    """Uniform floats in [0, 1) of stream keys (broadcast against ``mixes``)
    and :func:`counter_mixes`."""
    bits = _splitmix64(keys ^ mixes)
    return (bits >> np.uint64(11)).astype(np.float64) * _TO_UNIT


def uniform_channels(keys: np.ndarray, counters: np.ndarray,
                     channels: tuple[int, ...]) -> np.ndarray:
    """Uniform floats in [0, 1), shape (len(keys), len(channels)): key i's
    draw for counter i on each channel."""
    return uniform_from_mixes(np.atleast_1d(keys)[:, None], counter_mixes(counters, channels))


def uniform(keys: np.ndarray, counters: np.ndarray, channel: int) -> np.ndarray:
    """Uniform floats in [0, 1), one per key, for a counter and a channel."""
    keys = np.atleast_1d(keys)
    counters = np.broadcast_to(np.asarray(counters), keys.shape)
    return uniform_channels(keys, counters, (channel,))[:, 0]


def symmetric_from_uniform(draw: np.ndarray, half_range) -> np.ndarray:
    """R(a) of eqs. 3-4: a uniform draw in [0, 1) mapped onto [-a, a]."""
    return (2.0 * draw - 1.0) * half_range
