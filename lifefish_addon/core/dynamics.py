"""The virtual actuator layer (4.4): the four motion modules as rigid-body updates.

All functions are vectorised over fish: every argument is an (N,) array or
a scalar. The body frame here is right-handed (forward, left, up); the paper's
local frame of eqs. 5-7 is left-handed (x to the right, y up, z forward). The
mapping keeps the paper's meaning: the forward component z drives the speed,
the vertical component y pitches the nose towards the force and the lateral
component x turns the nose towards the force.
"""

from __future__ import annotations

import numpy as np

HALF_PI = 0.5 * np.pi


def force_components(force_n: np.ndarray, theta_rad: np.ndarray,
                     phi_rad: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x right, y up, z forward) of a force of magnitude r, eqs. 5-7."""
    sin_theta = np.sin(theta_rad)
    right = force_n * sin_theta * np.cos(phi_rad)     # eq. 5
    up = force_n * np.cos(theta_rad)                  # eq. 6
    forward = force_n * sin_theta * np.sin(phi_rad)   # eq. 7
    return right, up, forward


def acceleration_from_force(right_n: np.ndarray, up_n: np.ndarray,
                            forward_n: np.ndarray, mass_kg: np.ndarray,
                            rotation_radius_m: np.ndarray
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward, pitch and yaw accelerations of eqs. 8-9.

    Returns (m/s^2 along the body, rad/s^2 nose-up, rad/s^2 to the left).
    Eq. 9's alpha = (-y, x, 0) / (m r^2) in the paper's left-handed frame is a
    nose-up pitch of y and a turn to the right of x; turning left is positive
    about the up axis of the right-handed body frame, hence the minus sign.
    """
    forward_acceleration = forward_n / mass_kg                    # eq. 8
    inertia = mass_kg * rotation_radius_m ** 2                    # I = m r^2
    pitch_acceleration = up_n / inertia                           # eq. 9
    yaw_acceleration = -right_n / inertia                         # eq. 9
    return forward_acceleration, pitch_acceleration, yaw_acceleration


def drag_rate_per_speed(coefficient: np.ndarray, density_kg_m3: np.ndarray,
                        area_m2: np.ndarray, mass_kg: np.ndarray) -> np.ndarray:
    """C_D rho S / (2 m), in 1/m: the drag rate D of eq. 12 per unit of speed.

    D = C_D rho u^2 S / 2 is a force; dividing by m u gives the fraction of the
    velocity lost per second, C_D rho S u / (2 m), so that eq. 13 is quadratic
    drag m dv/dt = -D.
    """
    return coefficient * density_kg_m3 * area_m2 / (2.0 * mass_kg)


def drag_rate(rate_per_speed: np.ndarray, speed_m_s: np.ndarray,
              rate_at_rest_per_s: np.ndarray) -> np.ndarray:
    """The drag D of eq. 12 as a rate per second for the updates of eqs. 13-14.

    ``rate_per_speed`` is :func:`drag_rate_per_speed`; near zero speed the
    constant rate at rest applies.
    """
    return np.maximum(rate_per_speed * speed_m_s, rate_at_rest_per_s)


def kept_after_drag(rate_per_s: np.ndarray, time_step_s: float) -> np.ndarray:
    """The fraction 1 - D dt of a velocity that one step of drag keeps (eqs. 13-14).

    v(t + dt) = v(t) - v(t) D dt, with D dt capped at 1 so that drag stops the
    motion but never reverses it.
    """
    return 1.0 - np.minimum(rate_per_s * time_step_s, 1.0)
