"""The pectoral fins on small hand-made inputs: how the spread follows the
module from the first sample on, and when and how strongly the fins scull."""

import math

import numpy as np
import pytest

from lifefish_addon.core import body_wave
from lifefish_addon.core.motion_modules import ACCELERATION, SLOWDOWN
from lifefish_addon.core.parameters import FishParameters, ParameterArrays

FOLD_RAD = 0.8
RESPONSE_S = 0.1
STILL = FishParameters().replace(pectoral_fold_rad=FOLD_RAD, pectoral_response_s=RESPONSE_S,
                                 pectoral_spread=(0.0, 0.4, 0.0, 1.0),
                                 pectoral_scull_amplitude_rad=0.0)
"""Fins that do not scull, pressed back in a kick and spread out to brake."""


def sweep_of(fish, time_s, speed_m_s, module):
    """(N, T, 2) for one fish per row of ``speed_m_s`` and ``module``."""
    speed_m_s = np.atleast_2d(np.asarray(speed_m_s, float))
    module = np.atleast_2d(np.asarray(module))
    return body_wave.pectoral_sweep(ParameterArrays([fish] * speed_m_s.shape[0]),
                                    np.asarray(time_s, float), speed_m_s, module)


def test_the_fins_start_at_their_first_modules_spread_and_then_follow_the_module():
    """Braking (spread 1) at the first sample, then kicking (spread 0): the
    spread decays as exp(-elapsed / response), sample by sample however far
    apart the samples are."""
    time_s = [0.0, 0.1, 0.3]
    sweep = sweep_of(STILL, time_s, [[1.0] * 3], [[SLOWDOWN, ACCELERATION, ACCELERATION]])[0]
    spread = [1.0, math.exp(-0.1 / RESPONSE_S), math.exp(-0.3 / RESPONSE_S)]
    np.testing.assert_allclose(sweep[:, 0], FOLD_RAD * (1.0 - np.array(spread)), atol=1e-12)
    np.testing.assert_allclose(sweep[:, 1], sweep[:, 0])


def test_a_kick_after_a_kick_keeps_the_fins_pressed_back_and_a_brake_opens_them():
    sweep = sweep_of(STILL, [0.0, 0.05], [[1.0, 1.0]] * 2,
                     [[ACCELERATION, SLOWDOWN], [SLOWDOWN, SLOWDOWN]])
    assert sweep[0, 0, 0] == pytest.approx(FOLD_RAD)           # pressed back at once
    assert 0.0 < sweep[0, 1, 0] < FOLD_RAD                     # opening, not yet open
    np.testing.assert_allclose(sweep[1], 0.0, atol=1e-12)      # open from the start


def test_a_single_sample_is_the_modules_own_pose():
    sweep = sweep_of(STILL, [2.5], [[1.0], [1.0]], [[ACCELERATION], [SLOWDOWN]])
    assert sweep.shape == (2, 1, 2)
    np.testing.assert_allclose(sweep[:, 0, 0], [FOLD_RAD, 0.0], atol=1e-12)


SCULL_AMPLITUDE_RAD = 0.3
SCULL_HZ = 1.5
TIME_S = np.arange(120) / 60.0              # two seconds: three beats, a quarter beat on a sample


def scull_amplitude(threshold_body_lengths_per_s, speeds_body_lengths_per_s):
    """(N,) the amplitude of each fish's left-right beat, each swimming at its
    steady speed (body lengths per second)."""
    fish = STILL.replace(pectoral_scull_amplitude_rad=SCULL_AMPLITUDE_RAD,
                         pectoral_scull_hz=SCULL_HZ,
                         pectoral_scull_speed_body_lengths_per_s=threshold_body_lengths_per_s)
    speed_m_s = np.outer(speeds_body_lengths_per_s, np.ones(TIME_S.size)) * fish.body_length_m
    sweep = sweep_of(fish, TIME_S, speed_m_s, np.full(speed_m_s.shape, ACCELERATION))
    assert np.all(np.isfinite(sweep))
    # The fins beat in antiphase about the same pose: half their difference is the beat.
    return np.max(np.abs(sweep[..., 0] - sweep[..., 1]), axis=1) / 2.0


def test_a_still_fish_sculls_fully_and_a_faster_one_less_until_the_threshold():
    amplitude = scull_amplitude(0.5, [0.0, 0.1, 0.25, 0.4, 0.5, 0.6, 2.0])
    assert amplitude[0] == pytest.approx(SCULL_AMPLITUDE_RAD)
    assert np.all(np.diff(amplitude[:5]) < 0.0)                # slower sculls more
    assert amplitude[3] > 0.0
    np.testing.assert_allclose(amplitude[4:], 0.0, atol=1e-12)  # at and above 0.5 L/s: none


@pytest.mark.parametrize("threshold", [0.25, 2.0])
def test_the_fins_scull_below_the_threshold_speed_not_above_it(threshold):
    amplitude = scull_amplitude(threshold, [0.5 * threshold, 1.2 * threshold, 3.0 * threshold])
    assert 0.0 < amplitude[0] < SCULL_AMPLITUDE_RAD
    np.testing.assert_allclose(amplitude[1:], 0.0, atol=1e-12)


def test_a_threshold_of_zero_never_sculls_not_even_at_rest():
    amplitude = scull_amplitude(0.0, [0.0, 0.3])
    np.testing.assert_allclose(amplitude, 0.0, atol=1e-12)
