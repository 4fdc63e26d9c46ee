"""trig.cos_sin and trig.sine against numpy's sin and cos."""

import numpy as np
import pytest

from lifefish_addon.core import trig

AGREEMENT = 5e-16
"""Largest difference allowed from np.cos / np.sin (absolute)."""


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("span_rad", [1e-9, 1.0, np.pi, 40.0, 1e5])
def test_cos_sin_agree_with_numpy_for_angles_of_every_size(seed, span_rad):
    angle = np.random.default_rng(seed).uniform(-span_rad, span_rad, 20_000)
    cos, sin = trig.cos_sin(angle)
    assert np.max(np.abs(cos - np.cos(angle))) <= AGREEMENT
    assert np.max(np.abs(sin - np.sin(angle))) <= AGREEMENT
    assert np.max(np.abs(trig.sine(angle) - np.sin(angle))) <= AGREEMENT


def test_quarter_and_half_turns_land_on_the_axes():
    angle = np.array([0.0, 0.5 * np.pi, np.pi, -0.5 * np.pi, -np.pi, 2.0 * np.pi, 7.0 * np.pi])
    cos, sin = trig.cos_sin(angle)
    np.testing.assert_allclose(cos, [1, 0, -1, 0, -1, 1, -1], atol=AGREEMENT)
    np.testing.assert_allclose(sin, [0, 1, 0, -1, 0, 0, 0], atol=4 * AGREEMENT)
    assert np.all(np.isfinite(cos)) and np.all(np.isfinite(sin))
    assert trig.cos_sin(np.array([0.0]))[0][0] == 1.0
    assert np.signbit(trig.sine(np.array([-0.0]))[0])


def test_small_angles_keep_their_relative_precision():
    angle = np.geomspace(1e-300, 1e-6, 50)
    np.testing.assert_allclose(trig.sine(angle), np.sin(angle), rtol=1e-15, atol=0)
    np.testing.assert_allclose(trig.cos_sin(-angle)[1], -np.sin(angle), rtol=1e-15, atol=0)


def test_shapes_are_kept_and_the_pair_lies_on_the_unit_circle():
    angle = np.linspace(-20.0, 20.0, 24).reshape(2, 3, 4)
    cos, sin = trig.cos_sin(angle)
    assert cos.shape == sin.shape == trig.sine(angle).shape == (2, 3, 4)
    np.testing.assert_allclose(cos * cos + sin * sin, 1.0, atol=1e-15)


def test_not_a_number_stays_not_a_number():
    cos, sin = trig.cos_sin(np.array([np.nan, 1.0]))
    assert np.isnan(cos[0]) and np.isnan(sin[0]) and np.isnan(trig.sine(np.array([np.nan]))[0])
    assert np.isfinite(cos[1]) and np.isfinite(sin[1])
