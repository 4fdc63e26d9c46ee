"""The actuator layer: eqs. 5-16 in closed form, and the physical limits.

Each closed form is checked against a fine numerical integration of the
equation it solves, so a wrong coefficient, sign or limit shows.
"""

import math

import numpy as np
import pytest

from lifefish_addon.core import locomotion

TICK = 0.05


def body(speed=0.0, yaw=0.0, pitch=0.0, yaw_rate=0.0, pitch_rate=0.0, count=1):
    attitude = np.array([[yaw] * count, [pitch] * count], float)
    return locomotion.BodyState(
        position=np.zeros((3, count)), forward=locomotion.heading(attitude),
        attitude=attitude, turn_rate=np.array([[yaw_rate] * count, [pitch_rate] * count]),
        speed=np.full(count, float(speed)))


def segment(start, thrust=0.0, linear=1.25, quadratic=4.0, yaw_acc=0.0, pitch_acc=0.0,
            damping=15.0, max_rate=6.0, max_pitch=0.5):
    count = start.speed.size
    full = lambda value: np.full(count, float(value))
    return locomotion.segment(
        start, full(thrust), full(linear),
        locomotion.inverse_quadratic_drag(full(quadratic)),
        np.array([full(yaw_acc), full(pitch_acc)]), full(damping), full(max_rate),
        full(max_pitch))


def integrate_speed(v0, thrust, linear, quadratic, seconds, steps=200000):
    """Explicit midpoint integration of dv/dt = a - (b v + e v^2), and x."""
    dt = seconds / steps
    v, x = v0, 0.0
    for _ in range(steps):
        half = v + 0.5 * dt * (thrust - linear * v - quadratic * v * v)
        x += dt * half
        v += dt * (thrust - linear * half - quadratic * half * half)
    return v, x


def test_force_components_follow_eqs_5_to_7():
    theta, phi = 1.1, 2.0
    right, up, forward = locomotion.force_components(np.array([2.0]), np.array([theta]),
                                                     np.array([phi]))
    assert right[0] == pytest.approx(2.0 * math.sin(theta) * math.cos(phi))   # eq. 5
    assert up[0] == pytest.approx(2.0 * math.cos(theta))                     # eq. 6
    assert forward[0] == pytest.approx(2.0 * math.sin(theta) * math.sin(phi))  # eq. 7


def test_undeflected_force_pushes_straight_ahead():
    right, up, forward = locomotion.force_components(
        np.array([3.0]), np.array([math.pi / 2]), np.array([math.pi / 2]))
    assert forward[0] == pytest.approx(3.0)
    assert abs(right[0]) < 1e-12 and abs(up[0]) < 1e-12


def test_accelerations_follow_eqs_8_and_9():
    mass, radius = 0.004, 0.1
    forward_acc, yaw_acc, pitch_acc = locomotion.accelerations(
        np.array([0.3]), np.array([0.2]), np.array([0.5]), np.array([1 / mass]),
        np.array([1 / (mass * radius ** 2)]))
    assert forward_acc[0] == pytest.approx(0.5 / mass)                   # eq. 8
    # alpha = (-y, x, 0) / (m r^2) in the paper's left-handed frame: the
    # right-hand force x turns the nose right (negative yaw), y pitches up.
    assert yaw_acc[0] == pytest.approx(-0.3 / (mass * radius ** 2))      # eq. 9
    assert pitch_acc[0] == pytest.approx(0.2 / (mass * radius ** 2))     # eq. 9


def test_quadratic_drag_is_eq_12_per_unit_of_speed_and_mass():
    rate = locomotion.quadratic_drag_per_m(0.02, 1000.0, 0.0018, 0.0043)
    assert rate == pytest.approx(0.02 * 1000.0 * 0.0018 / (2 * 0.0043))


@pytest.mark.parametrize("v0, thrust", [(0.0, 2.0), (0.1, 2.0), (0.6, 0.5), (0.3, 0.0)])
def test_speed_and_distance_solve_the_drag_equation(v0, thrust):
    """Eqs. 10, 12, 13: dv/dt = a - v (1/tau0 + e v), exactly."""
    linear, quadratic = 1.25, 4.0
    motion = segment(body(speed=v0), thrust=thrust, linear=linear, quadratic=quadratic)
    for seconds in (0.01, TICK, 0.4):
        state = motion.at(seconds)
        expected_v, expected_x = integrate_speed(v0, thrust, linear, quadratic, seconds)
        assert state.speed[0] == pytest.approx(expected_v, rel=1e-7, abs=1e-12)
        assert state.position[0, 0] == pytest.approx(expected_x, rel=1e-7, abs=1e-12)


def test_without_quadratic_drag_a_glide_is_exponential():
    motion = segment(body(speed=0.2), linear=1 / 0.8, quadratic=0.0)
    state = motion.at(0.8)
    assert state.speed[0] == pytest.approx(0.2 * math.exp(-1.0), rel=1e-9)
    assert state.position[0, 0] == pytest.approx(0.2 * 0.8 * (1 - math.exp(-1.0)), rel=1e-9)


def test_thrust_drives_towards_a_terminal_speed_and_never_past_it():
    linear, quadratic, thrust = 5.0, 16.0, 3.0
    terminal = (-linear + math.sqrt(linear ** 2 + 4 * thrust * quadratic)) / (2 * quadratic)
    motion = segment(body(speed=0.0), thrust=thrust, linear=linear, quadratic=quadratic)
    speeds = motion.at(np.linspace(0.0, 3.0, 301)).speed
    assert motion.terminal_speed[0] == pytest.approx(terminal)
    assert np.all(np.diff(speeds) >= -1e-15)
    assert speeds.max() <= terminal * (1 + 1e-12)
    assert speeds[-1] == pytest.approx(terminal, rel=1e-6)


def test_the_thrust_limit_makes_the_maximum_speed_the_terminal_speed():
    linear, quadratic, v_max = 5.0, 16.0, 0.48
    limit = locomotion.thrust_limit(np.array([v_max]), np.array([linear]), np.array([quadratic]))
    motion = segment(body(speed=0.1), thrust=limit[0], linear=linear, quadratic=quadratic)
    assert motion.terminal_speed[0] == pytest.approx(v_max)
    assert motion.at(5.0).speed[0] == pytest.approx(v_max, rel=1e-9)


def test_holding_thrust_keeps_the_speed_cruise():
    speed = 0.17
    thrust = locomotion.holding_thrust(np.array([speed]), np.array([1.25]), np.array([4.0]))
    motion = segment(body(speed=speed), thrust=thrust[0])
    np.testing.assert_allclose(motion.at(np.array([0.0, 0.02, TICK])).speed, speed,
                               rtol=1e-12)


def test_voluntary_slowdown_brakes_b_v_times_as_hard():
    """Eq. 15: the slowdown's drag rate is B_v times the natural one."""
    gain, v0 = 3.0, 0.3
    natural = segment(body(speed=v0), linear=1.25, quadratic=4.0)
    voluntary = segment(body(speed=v0), linear=gain * 1.25, quadratic=gain * 4.0)
    tiny = 1e-6
    lost_natural = v0 - natural.at(tiny).speed[0]
    lost_voluntary = v0 - voluntary.at(tiny).speed[0]
    assert lost_voluntary == pytest.approx(gain * lost_natural, rel=1e-5)


def test_a_turn_relaxes_towards_alpha_over_d():
    """Eqs. 11, 14: d(omega)/dt = alpha - D omega."""
    damping, alpha = 15.0, 30.0
    motion = segment(body(yaw_rate=0.5), yaw_acc=alpha, damping=damping, max_rate=100.0)
    for seconds in (0.01, TICK, 0.3):
        state = motion.at(seconds)
        terminal = alpha / damping
        expected_rate = terminal + (0.5 - terminal) * math.exp(-damping * seconds)
        expected_yaw = terminal * seconds + (0.5 - terminal) * (
            1 - math.exp(-damping * seconds)) / damping
        assert state.turn_rate[0, 0] == pytest.approx(expected_rate, rel=1e-12)
        assert state.yaw[0] == pytest.approx(expected_yaw, rel=1e-12)


def test_an_undriven_turn_dies_out_and_never_grows():
    motion = segment(body(yaw_rate=2.0, pitch_rate=-1.0), damping=15.0)
    rates = motion.at(np.linspace(0.0, 0.5, 51)).turn_rate
    assert np.all(np.diff(np.abs(rates[0])) < 0)
    assert np.all(np.diff(np.abs(rates[1])) < 0)
    np.testing.assert_allclose(rates[0], 2.0 * np.exp(-15.0 * np.linspace(0, 0.5, 51)))


def test_slowdown_stops_a_turn_b_omega_times_faster():
    """Eq. 16: in slowdown the rotational drag is B_omega times the natural."""
    b_omega = 3.0
    natural = segment(body(yaw_rate=2.0), damping=15.0).at(TICK).turn_rate[0, 0]
    slowdown = segment(body(yaw_rate=2.0), damping=15.0 * b_omega).at(TICK).turn_rate[0, 0]
    assert math.log(slowdown / 2.0) == pytest.approx(b_omega * math.log(natural / 2.0))


def test_the_turn_rate_never_exceeds_its_maximum():
    start = body(yaw_rate=1.0, count=4)
    motion = locomotion.segment(
        start, np.zeros(4), np.ones(4), np.ones(4),
        np.array([[1e4, -1e4, 3e3, 0.0], [0.0, 5e3, -3e3, 1e4]]), np.full(4, 15.0),
        np.full(4, 6.0), np.full(4, 1.4))
    # Within a tick and long after it (the pitch stays clear of its limit
    # for the first 0.2 s): never above the maximum, and driven up to it.
    rates = np.array([motion.at(t).turn_rate for t in np.linspace(0.0, 0.2, 41)])
    magnitude = np.sqrt(rates[:, 0] ** 2 + rates[:, 1] ** 2)            # (41, 4)
    assert magnitude.max() <= 6.0 + 1e-9
    assert np.all(magnitude[-1] > 0.9 * 6.0)


def test_the_pitch_holds_at_its_limit_and_its_rate_stops():
    motion = segment(body(speed=0.2), pitch_acc=500.0, damping=15.0, max_rate=6.0,
                     max_pitch=0.4)
    state = motion.at(np.linspace(0.0, 1.0, 101))
    assert state.pitch.max() == pytest.approx(0.4)
    assert np.all(np.abs(state.pitch) <= 0.4 + 1e-12)
    held = state.pitch >= 0.4 - 1e-12
    assert held.any() and np.all(state.turn_rate[1][held] == 0.0)
    # Still moving forward while held at the limit.
    assert np.all(state.speed > 0.0)


def test_position_moves_along_the_turn_chord():
    """A constant-rate turn: the chord bisects the start and end headings and
    the distance swum lies along it."""
    motion = segment(body(speed=0.2, yaw_rate=4.0), thrust=locomotion.holding_thrust(
        np.array([0.2]), np.array([1.25]), np.array([4.0]))[0], damping=1e-9, max_rate=10.0)
    state = motion.at(TICK)
    turned = state.yaw[0]
    assert turned == pytest.approx(4.0 * TICK, rel=1e-6)
    assert np.arctan2(state.position[1, 0], state.position[0, 0]) == pytest.approx(turned / 2)
    chord = 0.2 * TICK * math.sin(turned / 2) / (turned / 2)      # of an arc of s = v t
    assert np.hypot(state.position[0, 0], state.position[1, 0]) == pytest.approx(chord,
                                                                               rel=1e-5)


def test_a_pitching_turn_at_constant_rate_and_speed_follows_its_arc():
    """A turn in the vertical plane: the exact arc of radius v / omega, the
    pitch growing at omega from 0, at constant speed."""
    speed, rate, yaw = 0.3, 5.0, 0.7
    start = body(speed=speed, yaw=yaw, pitch_rate=rate)
    held = locomotion.holding_thrust(np.array([speed]), np.array([1.25]), np.array([4.0]))
    motion = segment(start, thrust=held[0], damping=15.0, pitch_acc=15.0 * rate,
                     max_rate=10.0, max_pitch=1.0)
    for t in (0.25 * TICK, 0.5 * TICK, TICK):
        state = motion.at(t)
        angle = rate * t                                      # 0.3 rad over a tick
        radius = speed / rate
        along, up = radius * math.sin(angle), radius * (1.0 - math.cos(angle))
        expected = [along * math.cos(yaw), along * math.sin(yaw), up]
        np.testing.assert_allclose(state.pitch, [angle], rtol=1e-12)
        np.testing.assert_allclose(state.speed, [speed], rtol=1e-12)
        # The chord's shortening may be a series: 5e-5 of the distance allows
        # its error at 0.3 rad, (17 / 360) (a / 2)^4 = 2.4e-5 for 1 - c^2 / 24.
        np.testing.assert_allclose(state.position[:, 0], expected, rtol=0,
                                   atol=5e-5 * speed * t)


def test_heading_is_the_unit_forward_axis_of_yaw_and_pitch():
    attitude = np.array([[0.0, math.pi / 2, 1.0], [0.0, 0.0, -0.3]])
    forward = locomotion.heading(attitude)
    np.testing.assert_allclose(forward[:, 0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(forward[:, 1], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(forward[:, 2], [math.cos(-0.3) * math.cos(1.0),
                                               math.cos(-0.3) * math.sin(1.0),
                                               math.sin(-0.3)])
    np.testing.assert_allclose(np.linalg.norm(forward, axis=0), 1.0)


def _unit(*vector):
    vector = np.array(vector, float)
    return vector / np.linalg.norm(vector)


def test_turn_towards_turns_at_most_the_limit_in_the_plane_of_the_two_headings():
    forward = np.column_stack((_unit(1, 0, 0), _unit(0, 1, 0), _unit(1, 0, 0), _unit(0, 0, 1)))
    target = np.column_stack((_unit(0, 1, 0), _unit(0, 0, 1), _unit(1, 1, 1), _unit(1, 0, 0)))
    limit = np.array([0.3, 0.5, 0.2, 2.0])
    turned = locomotion.turn_towards(forward, target, limit)
    np.testing.assert_allclose(np.linalg.norm(turned, axis=0), 1.0)
    # 0.3 rad from +x round towards +y; 0.5 rad from +y up towards +z.
    np.testing.assert_allclose(turned[:, 0], [np.cos(0.3), np.sin(0.3), 0.0], atol=1e-12)
    np.testing.assert_allclose(turned[:, 1], [0.0, np.cos(0.5), np.sin(0.5)], atol=1e-12)
    # 0.2 rad along the great circle from +x towards (1, 1, 1): y and z grow alike.
    angle_to_target = np.arccos(1.0 / np.sqrt(3.0))
    assert np.arccos(turned[:, 2] @ forward[:, 2]) == pytest.approx(0.2)
    assert np.arccos(turned[:, 2] @ target[:, 2]) == pytest.approx(angle_to_target - 0.2)
    assert turned[1, 2] == pytest.approx(turned[2, 2])
    # Within the limit the heading is the target.
    np.testing.assert_allclose(turned[:, 3], target[:, 3])


def test_turn_towards_a_heading_it_already_has_keeps_it():
    # (1, 1, 1) / sqrt(3) dotted with itself rounds to just over 1.
    forward = np.column_stack((_unit(0.6, 0.8, 0.0), _unit(1, 1, 1)))
    turned = locomotion.turn_towards(forward, forward.copy(), np.array([0.1, 0.1]))
    np.testing.assert_allclose(turned, forward)


def test_a_turn_slower_than_one_radian_a_second_is_still_held_to_a_smaller_limit():
    limited = locomotion.limit_turn_rate(np.array([[0.6], [0.0]]), np.array([0.3]))
    np.testing.assert_allclose(limited, [[0.3], [0.0]])


def test_a_target_straight_behind_turns_the_heading_by_the_limit_to_its_left():
    yaw, pitch = 0.7, 0.3
    forward = np.column_stack((_unit(1, 0, 0), locomotion.heading(np.array([yaw, pitch])),
                               _unit(0, 0, 1), _unit(0, 0, -1), _unit(0, 1, 0),
                               _unit(1, 0, 0)))
    target = -forward
    target[:, 4] = _unit(1e-9, -1, 0)         # a nanoradian off straight behind
    # 150 degrees round to the right: behind, but on a side of its own.
    target[:, 5] = [math.cos(math.radians(150)), -math.sin(math.radians(150)), 0.0]
    limit = np.array([0.3, 0.2, 0.5, 0.4, 0.25, 0.1])
    turned = locomotion.turn_towards(forward, target, limit)
    np.testing.assert_allclose(np.linalg.norm(turned, axis=0), 1.0, rtol=1e-14)
    cross = np.linalg.norm(np.cross(forward.T, turned.T), axis=1)
    np.testing.assert_allclose(np.arctan2(cross, np.sum(forward * turned, axis=0)), limit,
                               rtol=1e-12)
    np.testing.assert_allclose(turned[:, 5], [math.cos(0.1), -math.sin(0.1), 0.0], atol=1e-15)
    # Level and to the left: +x turns towards +y, +y towards -x.
    np.testing.assert_allclose(turned[:, 0], [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-15)
    np.testing.assert_allclose(turned[:, 4], [-math.sin(0.25), math.cos(0.25), 0.0],
                               atol=1e-12)
    # The pitched fish turns about its own up axis: towards its level left.
    left = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    np.testing.assert_allclose(turned[:, 1], forward[:, 1] * math.cos(0.2)
                               + left * math.sin(0.2), atol=1e-15)
    # Straight up or down, the turn goes towards +x.
    np.testing.assert_allclose(turned[:, 2], [math.sin(0.5), 0.0, math.cos(0.5)], atol=1e-15)
    np.testing.assert_allclose(turned[:, 3], [math.sin(0.4), 0.0, -math.cos(0.4)], atol=1e-15)


def test_a_target_behind_whose_dot_product_rounds_below_minus_one_turns_to_a_unit_heading():
    forward = _unit(1, 1, 1)[:, None]
    target = -forward
    # Summed as turn_towards sums it, the cosine rounds to just below -1.
    assert (forward[0] * target[0] + forward[1] * target[1] + forward[2] * target[2])[0] < -1.0
    turned = locomotion.turn_towards(forward, target, np.array([0.3]))
    assert np.all(np.isfinite(turned))
    assert np.linalg.norm(turned[:, 0]) == pytest.approx(1.0, rel=1e-14)
    assert math.acos(float(turned[:, 0] @ forward[:, 0])) == pytest.approx(0.3, rel=1e-9)
