"""Equation-level tests of the motion modules (eqs. 3-16) and the fin (17-18)."""

import math

import numpy as np
import pytest

from lifefish_addon.core import dynamics
from lifefish_addon.core.motion_modules import (ACCELERATION, CRUISE,
                                                NATURAL_SLOWDOWN, SLOWDOWN)
from lifefish_addon.core.parameters import FishParameters
from lifefish_addon.core.simulation import simulate
from lifefish_addon.core.tank import Tank

BIG_TANK = Tank(center_m=(0.0, 0.0, 0.0), size_m=(400.0, 400.0, 400.0))


def only_module(module: int, **changes) -> FishParameters:
    """A fish that always runs one module and never sees a wall."""
    row = tuple(1.0 if column == module else 0.0 for column in range(4))
    settings = dict(
        free_transition=(row,) * 4, target_transition=(row,) * 4,
        initial_distribution=row, wall_perception_body_lengths=0.0,
        theta_deflection_rad=0.0, phi_deflection_rad=0.0, force_jitter=0.0,
        max_speed_body_lengths_per_s=1000.0)
    settings.update(changes)
    return FishParameters().replace(**settings)


def run(parameters, seconds=2.0, speed=0.0, fps=120.0, yaw=0.0):
    return simulate([parameters], [1], BIG_TANK, seconds, fps,
                    initial_position_m=[[0.0, 0.0, 0.0]], initial_yaw_rad=[yaw],
                    initial_speed_m_s=[speed], time_step_s=1.0 / fps)


def test_straight_force_points_forward():
    # theta = phi = 90 degrees: eqs. 5-7 give (0, 0, r).
    right, up, forward = dynamics.force_components(
        np.array([2.0]), np.array([math.pi / 2]), np.array([math.pi / 2]))
    assert right[0] == pytest.approx(0.0, abs=1e-15)
    assert up[0] == pytest.approx(0.0, abs=1e-15)
    assert forward[0] == pytest.approx(2.0)


def test_force_components_follow_eqs_5_to_7():
    r, theta, phi = 3.0, 1.1, 0.7
    right, up, forward = dynamics.force_components(
        np.array([r]), np.array([theta]), np.array([phi]))
    assert right[0] == pytest.approx(r * math.sin(theta) * math.cos(phi))
    assert up[0] == pytest.approx(r * math.cos(theta))
    assert forward[0] == pytest.approx(r * math.sin(theta) * math.sin(phi))
    assert math.sqrt(right[0] ** 2 + up[0] ** 2 + forward[0] ** 2) == pytest.approx(r)


def test_accelerations_follow_eqs_8_and_9():
    mass, radius = 0.5, 0.2
    forward_acc, pitch_acc, yaw_acc = dynamics.acceleration_from_force(
        np.array([0.3]), np.array([0.4]), np.array([1.2]), mass, radius)
    inertia = mass * radius ** 2
    assert forward_acc[0] == pytest.approx(1.2 / mass)          # a = z / m
    assert pitch_acc[0] == pytest.approx(0.4 / inertia)         # -(-y) / (m r^2)
    # The lateral x of eq. 9 turns the nose to the right: negative about up.
    assert yaw_acc[0] == pytest.approx(-0.3 / inertia)


def test_drag_rate_is_quadratic_drag_and_constant_at_rest():
    per_speed = dynamics.drag_rate_per_speed(0.1, 1000.0, 0.001, 0.01)
    rate = dynamics.drag_rate(per_speed, np.array([0.0, 0.2, 0.4]), 0.5)
    # At rest the constant applies; above it D = C_D rho S u / 2m, linear in u
    # so that the force D m u is quadratic in u (eq. 12).
    assert rate[0] == pytest.approx(0.5)
    assert rate[1] == pytest.approx(0.1 * 1000 * 0.001 * 0.2 / 0.02)
    assert rate[2] == pytest.approx(2 * rate[1])


def test_drag_never_reverses_motion():
    # D dt <= 1 (eqs. 13-14): a huge rate stops the fish, never reverses it.
    assert 0.3 * dynamics.kept_after_drag(np.array([1e6]), 0.01)[0] == 0.0


def test_acceleration_module_integrates_eq_10():
    fish = only_module(ACCELERATION, force_n=0.002, mass_kg=0.004)
    trajectory = run(fish, seconds=1.0)
    assert np.all(trajectory.module == ACCELERATION)
    # Straight force: a = F / m, v(t) = a t (eq. 10), no rotation.
    expected = 0.002 / 0.004 * trajectory.time
    np.testing.assert_allclose(trajectory.speed[0], expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(trajectory.quaternion[0], trajectory.quaternion[0, :1]
                               .repeat(trajectory.sample_count, 0), atol=1e-12)


def test_lateral_deflection_turns_the_fish_left_and_right():
    straight = simulate([only_module(ACCELERATION)], [3], BIG_TANK, 1.0, 24,
                        initial_position_m=[[0, 0, 0]], initial_yaw_rad=[0.0])
    assert np.allclose(straight.position[0, :, 1], 0.0)   # R(a) = 0: straight
    deflected = only_module(ACCELERATION, phi_deflection_rad=1.2)
    trajectory = simulate([deflected] * 20, list(range(20)), BIG_TANK, 2.0, 24,
                          initial_position_m=np.zeros((20, 3)),
                          initial_yaw_rad=np.zeros(20))
    sideways = trajectory.position[:, -1, 1]
    # R(a_phi) is symmetric: some bursts turn left, some right.
    assert (sideways > 0.01).any() and (sideways < -0.01).any()


def test_natural_slowdown_follows_eq_13():
    fish = only_module(NATURAL_SLOWDOWN)
    trajectory = run(fish, seconds=2.0, speed=0.3)
    dt = trajectory.time_step_s
    speed = 0.3
    expected = [speed]
    for _ in range(trajectory.sample_count - 1):
        rate = max(fish.drag_coefficient * fish.water_density_kg_m3
                   * fish.reference_area_m2 * speed / (2 * fish.mass_kg),
                   fish.drag_rate_at_rest_per_s)
        speed = speed - speed * rate * dt                        # eq. 13
        expected.append(speed)
    np.testing.assert_allclose(trajectory.speed[0], expected, rtol=1e-9)
    assert trajectory.speed[0, -1] < 0.5 * 0.3


def test_cruise_keeps_speed():
    trajectory = run(only_module(CRUISE), seconds=3.0, speed=0.2)
    np.testing.assert_allclose(trajectory.speed[0], 0.2, rtol=1e-12)


def test_voluntary_slowdown_is_magnified_by_b_v():
    natural = run(only_module(NATURAL_SLOWDOWN), seconds=0.5, speed=0.3)
    voluntary = run(only_module(SLOWDOWN, slowdown_translational_gain=4.0),
                    seconds=0.5, speed=0.3)
    # One step: v (1 - B_v D dt) versus v (1 - D dt) (eqs. 13 and 15).
    lost_natural = 0.3 - natural.speed[0, 1]
    lost_voluntary = 0.3 - voluntary.speed[0, 1]
    assert lost_voluntary == pytest.approx(4.0 * lost_natural, rel=1e-9)
    assert voluntary.speed[0, -1] < natural.speed[0, -1]


def test_fin_follows_eqs_17_18_and_beats_at_u_over_kl():
    fish = only_module(CRUISE, stride_coefficient=0.7, body_length_m=0.05,
                       fin_max_angle_rad=0.4)
    speed = 0.15
    trajectory = run(fish, seconds=10.0, speed=speed, fps=240.0)
    k_f = 2 * math.pi / (0.7 * 0.05)
    np.testing.assert_allclose(trajectory.fin_phase[0], k_f * speed * trajectory.time,
                               rtol=1e-9)                                  # eq. 17
    np.testing.assert_allclose(trajectory.fin_angle[0],
                               0.4 * np.sin(trajectory.fin_phase[0]))     # eq. 18
    rising = np.flatnonzero((trajectory.fin_angle[0, :-1] < 0)
                            & (trajectory.fin_angle[0, 1:] >= 0))
    beats_per_second = (rising.size - 1) / (trajectory.time[rising[-1]]
                                            - trajectory.time[rising[0]])
    assert beats_per_second == pytest.approx(speed / (0.7 * 0.05), rel=0.01)  # eq. 2


def test_custom_fin_coefficient_overrides_eq_2():
    fish = only_module(CRUISE, fin_phase_coefficient_rad_per_m=10.0)
    trajectory = run(fish, seconds=1.0, speed=0.1)
    np.testing.assert_allclose(trajectory.fin_phase[0], 10.0 * 0.1 * trajectory.time,
                               rtol=1e-9)


def test_posture_bias_levels_the_fish():
    # Pitched nose-up and accelerating straight: the bias on theta (4.3)
    # brings the pitch back towards zero.
    fish = only_module(ACCELERATION, posture_gain=3.0, force_n=0.0007)
    trajectory = simulate([fish], [1], BIG_TANK, 3.0, 24,
                          initial_position_m=[[0, 0, 0]], initial_yaw_rad=[0.0],
                          initial_pitch_rad=[0.4], initial_speed_m_s=[0.05])
    vertical = trajectory.velocity[0, :, 2] / np.maximum(trajectory.speed[0], 1e-12)
    pitch = np.arcsin(np.clip(vertical, -1, 1))
    assert pitch[0] == pytest.approx(0.4, abs=0.01)
    assert abs(pitch[-1]) < 0.1
