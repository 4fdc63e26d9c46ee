"""The spine's bend and the bank into a turn on hand-made yaw rates: both
follow the yaw rate by their gains and stop at their caps, whichever way
the fish turns."""

import numpy as np

from lifefish_addon.core import body_wave
from lifefish_addon.core.parameters import FishParameters, ParameterArrays

BEND_GAIN_S, MAX_BEND_RAD = 0.5, 1.0
BANK_GAIN_S, MAX_BANK_RAD = 0.2, 0.3
TURNING = FishParameters().replace(turn_bend_s=BEND_GAIN_S, max_turn_bend_rad=MAX_BEND_RAD,
                                   bank_gain_s=BANK_GAIN_S, max_bank_rad=MAX_BANK_RAD)
# Hard right, gentle right, straight, gentle left, hard left (rad/s).
YAW_RATE = np.array([[-10.0, -0.1, 0.0, 0.1, 10.0]])
JOINTS = np.array([[0.0, 0.5, 1.0]])


def pose_without_wave(yaw_rate=YAW_RATE):
    """The pose of one fish whose tail does not beat (no body wave)."""
    still = np.zeros_like(yaw_rate)
    return body_wave.body_pose(ParameterArrays([TURNING]), JOINTS, still, still, yaw_rate)


def test_the_spine_curls_into_the_turn_by_its_gain_up_to_the_cap():
    pose = pose_without_wave()
    bend_rad = np.array([-MAX_BEND_RAD, -0.05, 0.0, 0.05, MAX_BEND_RAD])
    # Constant curvature: the midline's slope is bend * x, so its lateral
    # displacement is bend x^2 / 2 (left positive: a left turn curls left).
    x = JOINTS[0]
    np.testing.assert_allclose(pose.lateral[0], 0.5 * bend_rad[:, None] * x * x, atol=1e-12)
    # Each segment turns by minus the midline's rise across it over its length.
    rise = 0.5 * bend_rad[:, None] * np.diff(x * x)
    np.testing.assert_allclose(pose.segment_angle[0], -np.arctan2(rise, np.diff(x)),
                               atol=1e-12)


def test_the_body_rolls_its_left_side_down_in_a_left_turn_up_to_the_cap():
    pose = pose_without_wave()
    assert pose.bank.shape == YAW_RATE.shape
    np.testing.assert_allclose(pose.bank[0], [MAX_BANK_RAD, 0.02, 0.0, -0.02, -MAX_BANK_RAD],
                               atol=1e-12)
