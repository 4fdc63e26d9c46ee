"""Counter-based per-fish random streams."""

import numpy as np
import pytest

from lifefish_addon.core import random_streams


def test_uniform_values_lie_in_the_unit_interval_and_are_uniform():
    keys = random_streams.stream_keys(np.arange(200_000))
    values = random_streams.uniform(keys, 0, random_streams.MODULE_CHOICE)
    assert values.min() >= 0.0 and values.max() < 1.0
    histogram = np.histogram(values, bins=20, range=(0, 1))[0]
    expected = values.size / 20
    # Chi-square with 19 degrees of freedom: 43.8 is its 99.9 % quantile.
    assert np.sum((histogram - expected) ** 2 / expected) < 43.8


def test_channels_and_counters_are_independent():
    keys = random_streams.stream_keys(np.arange(50_000))
    draws = random_streams.uniform_channels(keys, np.arange(50_000) % 7, (0, 1, 2))
    correlation = np.corrcoef(draws.T)
    assert np.all(np.abs(correlation[np.triu_indices(3, 1)]) < 0.03)


def test_a_draw_depends_only_on_key_counter_and_channel():
    keys = random_streams.stream_keys(np.array([5, 9, 13]))
    together = random_streams.uniform_channels(keys, np.array([2, 3, 4]), (1, 4))
    alone = random_streams.uniform_channels(keys[1:2], np.array([3]), (4,))
    assert together[1, 1] == alone[0, 0]


def test_fish_seeds_extend_without_changing_earlier_fish():
    ten = random_streams.fish_seeds(7, 10)
    eleven = random_streams.fish_seeds(7, 11)
    np.testing.assert_array_equal(ten, eleven[:10])
    assert len(set(eleven.tolist())) == 11
    assert not np.array_equal(ten, random_streams.fish_seeds(8, 10))


def test_symmetric_range():
    values = random_streams.symmetric_from_uniform(np.array([0.0, 0.5, 0.75]), 2.0)
    np.testing.assert_allclose(values, [-2.0, 0.0, 1.0])


def test_no_fish_have_no_seeds_and_a_negative_count_is_refused_by_name():
    assert random_streams.fish_seeds(7, 0).shape == (0,)
    assert random_streams.fish_seeds(7, 0).dtype == np.uint64
    with pytest.raises(ValueError, match="fish count must not be negative, got -1"):
        random_streams.fish_seeds(7, -1)
