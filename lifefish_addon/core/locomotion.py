"""The virtual actuator layer (4.4): the body between two control ticks.

The motion generation layer commands, for one tick, a forward thrust and an
angular acceleration (the force of eqs. 3-7 turned into accelerations by
eqs. 8-9), held until the next tick, and the drag of the running module
(eqs. 12-16). With them held, the rigid-body equations (10-16) have closed
forms, so the body is not stepped: each tick gives a :class:`Segment`, the
exact motion over the tick, evaluated at the tick's end and at any output
sample inside it.

Speed (eqs. 10, 13, 15): dv/dt = a - g (b v + e v^2), with a the thrust,
b = 1 / tau0 the linear drag rate, e = C_D rho S / (2 m) the quadratic drag
of eq. 12 per unit of speed, and g the module's drag gain (kick: the
kick drag gain; natural slowdown and cruise: 1; slowdown: B_v). This
Riccati equation has the solution used in :meth:`Segment.speed_at`. Cruise
holds its speed: its thrust balances the drag exactly (3.3.3).

Turning (eqs. 11, 14, 16): d(omega)/dt = alpha - D omega per axis (yaw,
pitch), D the rotational drag rate (times B_omega in slowdown), so omega
relaxes exponentially towards alpha / D, which the maximum angular speed
bounds.

Position: the distance swum is laid along the chord of the turn, the
direction halfway between the start and end headings, shortened as the chord
of an arc is (exact for an arc of constant turn rate and speed, to within
3e-5 of the distance for the 0.3 rad a fish turns at most in a tick).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import trig

SMALLEST_QUADRATIC_DRAG_PER_M = 1e-12
"""e below this counts as this: the Riccati solution then tends to the
linear one (exact for e = 0 to well within float precision)."""


def quadratic_drag_per_m(drag_coefficient: np.ndarray, density_kg_m3: np.ndarray,
                         area_m2: np.ndarray, mass_kg: np.ndarray) -> np.ndarray:
    """e = C_D rho S / (2 m), in 1/m: eq. 12's drag divided by m u, per unit speed.

    D = C_D rho u^2 S / 2 is a force; divided by m it is the deceleration
    e u^2, so eq. 13's rate D_v is e u.
    """
    return drag_coefficient * density_kg_m3 * area_m2 / (2.0 * mass_kg)


def force_components(force_n: np.ndarray, theta_rad: np.ndarray, phi_rad: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x right, y up, z forward) of a force of magnitude r, eqs. 5-7.

    The paper's local frame is left-handed: x to the right, y up, z forward.
    """
    cos_theta, sin_theta = trig.cos_sin(theta_rad)
    cos_phi, sin_phi = trig.cos_sin(phi_rad)
    right = force_n * sin_theta * cos_phi     # eq. 5
    up = force_n * cos_theta                  # eq. 6
    forward = force_n * sin_theta * sin_phi   # eq. 7
    return right, up, forward


def accelerations(right_n: np.ndarray, up_n: np.ndarray, forward_n: np.ndarray,
                  inverse_mass_per_kg: np.ndarray, inverse_inertia: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward, yaw and pitch accelerations of eqs. 8-9, given 1 / m and
    1 / I = 1 / (m r^2).

    Returns (m/s^2 along the body, rad/s^2 to the left, rad/s^2 nose-up).
    Eq. 9's alpha = (-y, x, 0) / (m r^2) in the paper's left-handed frame is
    a nose-up pitch of y and a turn to the right of x; turning left is
    positive about the up axis of the right-handed world, hence the minus.
    """
    return (forward_n * inverse_mass_per_kg,                      # eq. 8
            -right_n * inverse_inertia,                           # eq. 9
            up_n * inverse_inertia)                               # eq. 9


def limit_turn_rate(turn_rate: np.ndarray, max_rate: np.ndarray) -> np.ndarray:
    """(yaw, pitch) angular velocities (2, N) scaled down to at most
    ``max_rate`` (4.1)."""
    rate = np.sqrt(turn_rate[0] * turn_rate[0] + turn_rate[1] * turn_rate[1])
    return turn_rate * np.minimum(1.0, max_rate / np.maximum(rate, 1e-300))


SIDELESS_LENGTH = 1e-6
"""A target whose part across the heading is shorter than this, within about
a microradian of straight behind (or ahead), has lost its side to rounding:
:func:`turn_towards` turns to a fixed side instead."""


def turn_towards(forward: np.ndarray, target: np.ndarray, max_angle_rad: np.ndarray
                 ) -> np.ndarray:
    """Unit headings (3, K) turned from ``forward`` towards ``target`` (both
    unit, (3, K)) by at most ``max_angle_rad`` (K,), in their common plane.

    A target straight behind (its part across the heading shorter than
    :data:`SIDELESS_LENGTH`) shares no plane with the heading: the heading
    then turns to its left about its own up axis (a level fish stays level),
    or, pointing straight up or down, towards world +x. (So does a target
    straight ahead, when the limit is smaller than a microradian.)
    """
    cos_angle = np.clip(forward[0] * target[0] + forward[1] * target[1]
                        + forward[2] * target[2], -1.0, 1.0)
    angle = np.arccos(cos_angle)
    side = target - cos_angle * forward
    length = np.sqrt(side[0] * side[0] + side[1] * side[1] + side[2] * side[2])
    side = side / np.maximum(length, 1e-300)
    sideless = length < SIDELESS_LENGTH
    if sideless.any():
        across = np.hypot(forward[0], forward[1])
        inverse_across = 1.0 / np.maximum(across, 1e-300)
        left = np.array((-forward[1] * inverse_across, forward[0] * inverse_across,
                         np.zeros_like(across)))
        left[0, across == 0.0] = 1.0                  # straight up or down
        side = np.where(sideless, left, side)
    turn = np.minimum(angle, max_angle_rad)
    turned = forward * np.cos(turn) + side * np.sin(turn)
    return np.where(angle <= max_angle_rad, target, turned)


@dataclass
class BodyState:
    """The body of N fish at one instant (fields (N,), vectors (3, N)), or at
    S instants each (fields (S, N), vectors (3, S, N))."""

    position: np.ndarray    # (3, ...) m
    forward: np.ndarray     # (3, ...) unit heading vectors
    attitude: np.ndarray    # (2, ...) yaw (about world Z, never wrapped), pitch (nose up), rad
    turn_rate: np.ndarray   # (2, ...) yaw rate, pitch rate, rad/s
    speed: np.ndarray       # m/s along the heading

    @property
    def yaw(self) -> np.ndarray:
        return self.attitude[0]

    @property
    def pitch(self) -> np.ndarray:
        return self.attitude[1]


def heading(attitude: np.ndarray) -> np.ndarray:
    """World unit vectors (3, ...) of an upright fish's forward axis, from its
    attitude (2, ...): yaw, pitch."""
    cos, sin = trig.cos_sin(attitude)
    return np.array((cos[1] * cos[0], cos[1] * sin[0], sin[1]))


@dataclass
class Segment:
    """The closed-form motion of N fish over one tick, from its start state.

    Fields are (N,) (vectors (3, N), attitude and turn rates (2, N)), or
    carry an axis of S output samples before the fish axis ((S, N), (3, S, N):
    the segments of several ticks gathered); :meth:`at` evaluates them at
    offsets ``t`` (s) into the tick, a scalar or (S, 1).
    """

    position: np.ndarray           # (3, N) m at the tick's start
    forward: np.ndarray            # (3, N) heading at the tick's start
    attitude: np.ndarray           # (2, N) yaw, pitch at the tick's start (rad)
    terminal_speed: np.ndarray     # v* (m/s): the speed the thrust drives to
    lower_root: np.ndarray         # v- < 0 of the Riccati equation (m/s)
    speed_ratio: np.ndarray        # w0 = (v0 - v*) / (v0 - v-)
    speed_rate: np.ndarray         # K = sqrt(B^2 + 4 a E) (1/s)
    log_start: np.ndarray          # log1p(-w0)
    inverse_drag: np.ndarray       # 1 / E (m)
    turn_rate_end: np.ndarray      # (2, N) omega_inf = alpha / D (rad/s)
    turn_rate_excess: np.ndarray   # (2, N) omega0 - omega_inf (rad/s)
    turn_damping: np.ndarray       # D (1/s)
    max_pitch: np.ndarray          # rad

    def at(self, t) -> BodyState:
        """The body at offsets ``t`` (s) into the tick."""
        w = self.speed_ratio * np.exp(-self.speed_rate * t)
        speed = (self.terminal_speed - w * self.lower_root) / (1.0 - w)   # eqs. 10, 13
        distance = (self.terminal_speed * t
                    + (np.log1p(-w) - self.log_start) * self.inverse_drag)
        decay_less_one = np.expm1(-self.turn_damping * t)                   # eqs. 11, 14
        decay = decay_less_one + 1.0
        attitude = (self.attitude + self.turn_rate_end * t
                    - self.turn_rate_excess * (decay_less_one / self.turn_damping))
        turn_rate = self.turn_rate_end + self.turn_rate_excess * decay
        free_pitch = attitude[1]
        pitch = np.minimum(np.maximum(free_pitch, -self.max_pitch), self.max_pitch)
        turn_rate[1] *= pitch == free_pitch       # at the pitch limit the pitch holds
        attitude[1] = pitch
        forward = heading(attitude)
        # The chord of the turn lies halfway between the start and end headings;
        # an arc of turn angle a and length s has a chord of s sin(a/2)/(a/2),
        # about s (1 - c^2 / 24) with c = |end - start heading| (= 2 sin(a/2)).
        chord = self.forward + forward
        change = forward - self.forward
        chord *= distance * (1.0 - (change[0] * change[0] + change[1] * change[1]
                                    + change[2] * change[2]) / 24.0) / np.sqrt(
            chord[0] * chord[0] + chord[1] * chord[1] + chord[2] * chord[2])
        return BodyState(position=self.position + chord, forward=forward,
                         attitude=attitude, turn_rate=turn_rate, speed=speed)


def segment(body: BodyState, thrust_m_s2: np.ndarray, linear_drag_per_s: np.ndarray,
            inverse_quadratic_drag_m: np.ndarray, angular_acceleration: np.ndarray,
            turn_damping_per_s: np.ndarray, max_turn_rate: np.ndarray,
            max_pitch: np.ndarray) -> Segment:
    """The motion over a tick with the commanded accelerations held.

    ``linear_drag_per_s`` (B = g b) must be positive, ``inverse_quadratic_drag_m``
    is 1 / E (E = g e, see :func:`inverse_quadratic_drag`), ``thrust_m_s2``
    at least 0 and ``angular_acceleration`` (2, N) yaw, pitch. The angular
    velocity relaxes towards alpha / D, bounded by ``max_turn_rate`` so that
    the rate never exceeds it.
    """
    rate = np.sqrt(linear_drag_per_s * linear_drag_per_s
                   + 4.0 * thrust_m_s2 / inverse_quadratic_drag_m)
    sum_rate = linear_drag_per_s + rate
    terminal = 2.0 * thrust_m_s2 / sum_rate
    lower = -0.5 * sum_rate * inverse_quadratic_drag_m
    ratio = (body.speed - terminal) / (body.speed - lower)
    turn_end = limit_turn_rate(angular_acceleration / turn_damping_per_s, max_turn_rate)
    return Segment(
        position=body.position, forward=body.forward, attitude=body.attitude,
        terminal_speed=terminal, lower_root=lower, speed_ratio=ratio,
        speed_rate=rate, log_start=np.log1p(-ratio),
        inverse_drag=inverse_quadratic_drag_m, turn_rate_end=turn_end,
        turn_rate_excess=body.turn_rate - turn_end, turn_damping=turn_damping_per_s,
        max_pitch=max_pitch)


def inverse_quadratic_drag(quadratic_drag_per_m: np.ndarray) -> np.ndarray:
    """1 / E in metres, with E taken as at least
    :data:`SMALLEST_QUADRATIC_DRAG_PER_M`."""
    return 1.0 / np.maximum(quadratic_drag_per_m, SMALLEST_QUADRATIC_DRAG_PER_M)


def thrust_limit(max_speed_m_s: np.ndarray, linear_drag_per_s: np.ndarray,
                 quadratic_drag_per_m: np.ndarray) -> np.ndarray:
    """The thrust whose terminal speed is the maximum speed (4.1):
    a = B v_max + E v_max^2. A thrust no larger never passes the limit."""
    return max_speed_m_s * (linear_drag_per_s + quadratic_drag_per_m * max_speed_m_s)


def holding_thrust(speed_m_s: np.ndarray, linear_drag_per_s: np.ndarray,
                   quadratic_drag_per_m: np.ndarray) -> np.ndarray:
    """The thrust that balances the drag at ``speed_m_s``: cruise (3.3.3)."""
    return speed_m_s * (linear_drag_per_s + quadratic_drag_per_m * speed_m_s)
