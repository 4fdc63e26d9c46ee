"""Motion generation: the Markov chain, the stage-2 draws, kick aims and steering."""

import math

import numpy as np
import pytest

from lifefish_addon.core import decision, random_streams


def test_cumulative_rows_end_at_exactly_one():
    rows = decision.cumulative_rows(np.array([[0.1, 0.2, 0.3, 0.39999999]]))
    assert rows[0, -1] == 1.0
    np.testing.assert_allclose(rows[0, :3], [0.1, 0.3, 0.6])


def test_select_next_picks_each_module_with_its_probability():
    probabilities = np.array([0.1, 0.2, 0.3, 0.4])
    cumulative = np.tile(decision.cumulative_rows(probabilities), (200000, 1))
    draws = np.random.default_rng(3).random(200000)
    counts = np.bincount(decision.select_next(cumulative, draws), minlength=4) / 200000
    np.testing.assert_allclose(counts, probabilities, atol=0.005)
    # A zero-probability module is never chosen.
    never = decision.cumulative_rows(np.array([[0.5, 0.0, 0.5, 0.0]]))
    chosen = decision.select_next(np.tile(never, (1000, 1)), draws[:1000])
    assert set(chosen) == {0, 2}


def test_module_ticks_draw_around_the_mean_and_last_at_least_one_tick():
    draws = np.array([0.0, 0.5, 0.9999999])
    ticks = decision.module_ticks(np.full(3, 6.0), np.full(3, 0.5), draws)
    assert list(ticks) == [3, 6, 9]                    # 6 (1 + R(0.5)), R in [-0.5, 0.5)
    assert decision.module_ticks(np.array([0.2]), np.array([0.0]), np.array([0.5]))[0] == 1


def test_draws_depend_on_the_fish_and_its_counter_only():
    keys = random_streams.stream_keys(np.array([7, 8, 9], dtype=np.uint64))
    draws = decision.DecisionDraws(keys)
    together = draws.take(np.array([0, 1, 2]), np.array([0, 0, 0]))
    alone = decision.DecisionDraws(keys[1:2]).take(np.array([0]), np.array([0]))
    np.testing.assert_array_equal(together[1], alone[0])
    expected = random_streams.uniform_channels(keys, np.zeros(3), decision.DECISION_CHANNELS)
    np.testing.assert_array_equal(together, expected)
    # Every counter of a block, and on into the next, draws its own values.
    for counter in range(1, decision.DRAW_BLOCK + 3):
        np.testing.assert_array_equal(
            draws.take(np.array([0, 2]), np.array([counter, counter])),
            random_streams.uniform_channels(keys[[0, 2]], np.full(2, counter),
                                            decision.DECISION_CHANNELS))
    # Far past one block the values are still those of the counter.
    later = draws.take(np.array([2]), np.array([70]))
    np.testing.assert_array_equal(
        later, random_streams.uniform_channels(keys[2:], np.array([70]),
                                               decision.DECISION_CHANNELS))


def test_wrap_angle_maps_into_minus_pi_to_pi():
    np.testing.assert_allclose(decision.wrap_angle(np.array([3.5, -3.5, 7.0, 0.1])),
                               [3.5 - 2 * math.pi, -3.5 + 2 * math.pi, 7.0 - 2 * math.pi, 0.1])


def test_a_kick_aims_at_its_direction_plus_the_wall_turn_and_the_draws():
    yaw, pitch = np.array([0.3]), np.array([0.1])
    none = np.zeros((3, 1))
    aim_yaw, aim_pitch = decision.kick_aim(yaw, pitch, none, np.array([0.2]),
                                           np.array([-0.05]), np.array([0.5]))
    assert aim_yaw[0] == pytest.approx(0.5) and aim_pitch[0] == pytest.approx(0.05)
    # A rotation about the vertical turns the yaw; about the left axis, the pitch
    # (positive about the left axis is nose down).
    vertical = np.array([[0.0], [0.0], [0.4]])
    assert decision.kick_aim(yaw, pitch, vertical, np.zeros(1), np.zeros(1),
                             np.array([0.5]))[0][0] == pytest.approx(0.7)
    left = 0.2 * np.array([[-math.sin(0.3)], [math.cos(0.3)], [0.0]])
    assert decision.kick_aim(yaw, pitch, left, np.zeros(1), np.zeros(1),
                             np.array([0.5]))[1][0] == pytest.approx(-0.1)


def test_a_kick_never_aims_beyond_the_pitch_limit():
    _, pitch = decision.kick_aim(np.zeros(2), np.array([0.3, -0.3]), np.zeros((3, 2)),
                                 np.zeros(2), np.array([0.5, -0.5]), np.full(2, 0.4))
    np.testing.assert_allclose(pitch, [0.4, -0.4])


def test_steering_deflects_the_force_towards_the_aim_eqs_3_4():
    aim = np.array([[0.3, -0.3, 2.5], [0.1, -0.1, 0.0]])
    attitude = np.zeros((2, 3))
    theta, phi = decision.steering_angles(aim, attitude, np.zeros((2, 3)),
                                          np.zeros(3), np.array([[2.0], [1.5]]))
    # phi = 90 deg + gain * yaw still to turn (eq. 4), at most 90 deg off.
    np.testing.assert_allclose(phi, [math.pi / 2 + 0.6, math.pi / 2 - 0.6, math.pi])
    # theta = 90 deg - posture gain * pitch still to gain (eq. 3 with the bias).
    np.testing.assert_allclose(theta, [math.pi / 2 - 0.15, math.pi / 2 + 0.15, math.pi / 2])


def test_steering_leads_the_turn_so_it_stops_on_the_aim():
    aim = np.array([[0.2], [0.0]])
    turning = np.array([[4.0], [0.0]])
    theta, phi = decision.steering_angles(aim, np.zeros((2, 1)), turning, np.array([0.07]),
                                          np.array([[2.0], [1.5]]))
    # 0.2 rad still to turn, 0.28 rad to come from the turn rate: steer back.
    assert phi[0] == pytest.approx(math.pi / 2 + 2.0 * (0.2 - 0.28))
