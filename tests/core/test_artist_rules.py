"""The rules of the activity and sociality controls (core/artist.py, module
docstring), checked on the parameters apply() gives, with no simulation."""

import numpy as np
import pytest

from lifefish_addon.core import artist
from lifefish_addon.core.artist import ArtistControls
from lifefish_addon.core.motion_modules import CRUISE, SLOWDOWN
from lifefish_addon.core.parameters import FishParameters

SOCIAL = ("social_attraction_rad", "social_alignment_rad", "social_speed_gain")


def applied(parameters, **controls):
    """apply() worked out afresh. apply is cached per process, and a process
    forked after another test ran (mutation testing) inherits that cache."""
    artist.apply.cache_clear()
    return artist.apply(parameters, ArtistControls(**controls))


@pytest.mark.parametrize("gain, activity, expected_gain", [
    (3.0, 1.0, 6.0), (3.0, 0.0, 1.5),
    (8.0, 1.0, 10.0),   # B_v * f = 16, kept at most 10
    (1.5, 0.0, 1.0),    # B_v * f = 0.75, kept at least 1
])
def test_activity_rescales_rhythm_transitions_and_braking(gain, activity, expected_gain):
    """Activity a, f = 4^(a - 0.5): every mean duration divided by f; in both
    matrices each row's cruise column weighted by 1/f^2 and its slowdown
    column by f^2, the row scaled back to sum to 1; B_v times f within 1-10."""
    f = 4.0 ** (activity - 0.5)
    base = FishParameters().replace(slowdown_translational_gain=gain)
    result = applied(base, activity=activity)
    np.testing.assert_allclose(result.module_duration_s,
                               np.array(base.module_duration_s) / f, rtol=1e-12)
    assert result.slowdown_translational_gain == pytest.approx(expected_gain, rel=1e-12)
    weights = np.ones(4)
    weights[CRUISE], weights[SLOWDOWN] = 1.0 / f ** 2, f ** 2
    for name in ("free_transition", "target_transition"):
        before, after = np.array(getattr(base, name)), np.array(getattr(result, name))
        np.testing.assert_allclose(after.sum(axis=1), 1.0, rtol=1e-12, err_msg=name)
        assert np.array_equal(after == 0.0, before == 0.0), name
        for row_before, row_after in zip(before, after):
            kept = row_before > 0.0
            # One scale per row: the reweighted row, normalised.
            scale = row_after[kept] / (row_before[kept] * weights[kept])
            np.testing.assert_allclose(scale, scale[0], rtol=1e-12, err_msg=name)


@pytest.mark.parametrize("sociality, own_share, school_share", [
    (0.0, 0.0, 0.0), (0.25, 0.5, 0.0), (0.5, 1.0, 0.0), (0.75, 0.5, 0.5), (1.0, 0.0, 1.0),
])
def test_sociality_scales_the_social_strengths_then_moves_them_to_a_tight_school(
        sociality, own_share, school_share):
    """Below 0.5 the attraction, alignment and speed gain are the fish's own
    times 2s; above it they move from the fish's own to TIGHT_SCHOOL's by
    2s - 1. Nothing else changes."""
    own = {"social_attraction_rad": 0.02, "social_alignment_rad": 0.1,
           "social_speed_gain": 0.4}
    base = FishParameters().replace(**own)
    result = applied(base, sociality=sociality)
    for name in SOCIAL:
        expected = own_share * own[name] + school_share * artist.TIGHT_SCHOOL[name]
        assert getattr(result, name) == pytest.approx(expected, rel=1e-12, abs=1e-15), name
    assert result.replace(**own) == base


def test_activity_takes_transition_matrices_written_in_whole_numbers():
    """FishParameters keeps the numbers it was built with: rows of 0 and 1
    (a fixed kick, glide, cruise cycle) are ints, which activity still
    reweights (a one-hot row stays itself)."""
    cycle = ((0, 1, 0, 0), (0, 0, 1, 0), (1, 0, 0, 0), (1, 0, 0, 0))
    base = FishParameters(free_transition=cycle, target_transition=cycle,
                          initial_distribution=(1, 0, 0, 0))
    result = applied(base, activity=1.0)
    for name in ("free_transition", "target_transition"):
        np.testing.assert_array_equal(getattr(result, name), np.array(cycle, float))
