"""The output layer: the caudal fin of eqs. 17-18 with its envelope and cap,
and the pose quaternion."""

import math

import numpy as np
import pytest

from lifefish_addon.core import output, rotations


def tail(phase=0.0, amplitude=0.0, speed=0.3, per_m=100.0, target=1.0, rise=0.03,
         fall=0.05, cap=1000.0):
    one = lambda value: np.array([float(value)])
    return output.tail_segment(one(phase), one(amplitude), one(speed), one(per_m),
                               one(target), one(rise), one(fall), cap)


def test_the_phase_advances_by_k_f_times_speed_eq_17():
    phase, _ = tail(phase=0.5, speed=0.3, per_m=100.0).at(0.05)
    assert phase[0] == pytest.approx(0.5 + 100.0 * 0.3 * 0.05)


def test_the_beat_never_exceeds_the_cap():
    cap = output.beat_frequency_cap_hz(24.0)
    assert cap == pytest.approx(8.0)
    segment = tail(speed=10.0, per_m=100.0, cap=cap)
    assert segment.phase_rate[0] == pytest.approx(2 * math.pi * cap)


def test_the_envelope_rises_and_falls_with_its_time_constants():
    rising = tail(amplitude=0.0, target=1.0, rise=0.03)
    assert rising.at(0.03)[1][0] == pytest.approx(1 - math.exp(-1))
    falling = tail(amplitude=1.0, target=0.04, fall=0.05)
    assert falling.at(0.05)[1][0] == pytest.approx(0.04 + 0.96 * math.exp(-1))
    assert falling.at(0.15)[1][0] < 0.1


def test_fin_angle_is_eq_18_times_the_envelope():
    angle = output.fin_angle(np.array([0.4]), np.array([0.5]), np.array([1.2]))
    assert angle[0] == pytest.approx(0.4 * 0.5 * math.sin(1.2))


def test_pose_quaternion_turns_the_body_x_axis_to_the_heading():
    yaw, pitch = np.array([0.7, -2.0]), np.array([0.3, -0.4])
    q = np.moveaxis(output.yaw_pitch_quaternion(yaw, pitch), 0, -1)
    forward = rotations.quaternion_to_matrix(q)[..., :, 0]
    expected = np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw),
                         np.sin(pitch)], axis=-1)
    np.testing.assert_allclose(forward, expected, atol=1e-12)
    # The body's left axis stays horizontal: no roll.
    left = rotations.quaternion_to_matrix(q)[..., :, 1]
    np.testing.assert_allclose(left[:, 2], 0.0, atol=1e-12)
