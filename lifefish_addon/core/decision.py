"""The motion generation layer (4.3): which module runs, for how long, and
where each kick aims.

Stage 1 (3.2) is a Markov chain over the four motion modules, with one
transition matrix for free and one for target-oriented swimming. Stage 2
(3.3) draws each activation's parameters: its duration (a mean and a jitter
per module, so kicks and glides are timed separately), the force jitter and
the deflection angles R(a_theta), R(a_phi) of eqs. 3-4.

A fish turns at its kicks (Calovi et al. 2018): when an acceleration module
starts, its aim is fixed, the direction the fish means to swim in: the
current heading levelled (free swimming; pitched towards the fish's
preferred depth band when it has one, :func:`depth_pitch`) or the direction
to the target, turned away from the walls in view
(:func:`perception.wall_turn`) and deflected by R(a_phi) and R(a_theta). During the kick the force is deflected
towards that aim (:func:`steering_angles`), which turns the nose through
eq. 9; in the glides nothing steers (Table 1).
"""

from __future__ import annotations

import numpy as np

from . import random_streams, trig

DRAW_BLOCK = 32
"""Decisions per fish whose random draws are made together."""

DECISION_CHANNELS = (random_streams.MODULE_CHOICE,
                     random_streams.THETA_DEFLECTION,
                     random_streams.PHI_DEFLECTION,
                     random_streams.FORCE_JITTER,
                     random_streams.DURATION_JITTER)
"""The draws of one decision, in the column order of :meth:`DecisionDraws.take`."""

HALF_PI = 0.5 * np.pi


def cumulative_rows(matrices: np.ndarray) -> np.ndarray:
    """Row-wise cumulative sums with the last column forced to exactly 1.

    ``matrices`` has shape (..., 4, 4) for transition matrices or (..., 4)
    for initial distributions.
    """
    cumulative = np.cumsum(np.asarray(matrices, dtype=float), axis=-1)
    cumulative[..., -1] = 1.0
    return cumulative


def select_next(cumulative_row: np.ndarray, uniform_draw: np.ndarray) -> np.ndarray:
    """The next module for each fish from its row's cumulative probabilities.

    ``cumulative_row`` is (K, 4), ``uniform_draw`` (K,) in [0, 1). Module j is
    chosen with probability p_j: the first j whose cumulative sum exceeds u.
    """
    return np.sum(uniform_draw[:, None] >= cumulative_row[:, :-1], axis=1)


class DecisionDraws:
    """Each fish's uniform draws for its decisions, made ahead in blocks.

    The values are those of :func:`random_streams.uniform_channels` for the
    fish's decision counter, so blocking changes nothing but speed, and a
    fish's draws never depend on the other fish. The counters' share of the
    hash (:func:`random_streams.counter_mixes`), the same for every fish, is
    computed once per counter.
    """

    def __init__(self, keys: np.ndarray):
        count = keys.shape[0]
        self._keys = keys
        self._table = np.zeros((count, DRAW_BLOCK, len(DECISION_CHANNELS)))
        self._base = np.full(count, -DRAW_BLOCK, dtype=np.int64)
        self._mixes = np.zeros((0, len(DECISION_CHANNELS)), dtype=np.uint64)

    def _mixes_up_to(self, end: int) -> np.ndarray:
        """The counter mixes of counters 0 to ``end`` - 1 (at least)."""
        known = self._mixes.shape[0]
        if end > known:
            more = random_streams.counter_mixes(np.arange(known, max(end, 2 * known)),
                                                DECISION_CHANNELS)
            self._mixes = np.concatenate((self._mixes, more))
        return self._mixes

    def take(self, deciding: np.ndarray, counter: np.ndarray) -> np.ndarray:
        """The (K, 5) draws of decision number ``counter`` of each deciding fish."""
        offset = counter - self._base[deciding]
        stale = offset >= DRAW_BLOCK
        if stale.any():
            refill = deciding[stale]
            base = counter[stale]
            mixes = self._mixes_up_to(int(base.max()) + DRAW_BLOCK)
            block = mixes[base[:, None] + np.arange(DRAW_BLOCK)]          # (R, block, 5)
            self._table[refill] = random_streams.uniform_from_mixes(
                self._keys[refill, None, None], block)
            self._base[refill] = base
            offset[stale] = 0
        return self._table[deciding, offset]


def module_ticks(mean_ticks: np.ndarray, jitter: np.ndarray,
                 draw: np.ndarray) -> np.ndarray:
    """Each activation lasts mean * (1 + R(jitter)) (3.3), in whole ticks of
    the nervous system (the mean given in ticks), at least one."""
    drawn = mean_ticks * (1.0 + random_streams.symmetric_from_uniform(draw, jitter))
    return np.maximum(np.rint(drawn).astype(np.int64), 1)


def wrap_angle(angle_rad: np.ndarray) -> np.ndarray:
    """Angles mapped into [-pi, pi)."""
    return (angle_rad + np.pi) % (2.0 * np.pi) - np.pi


def kick_aim(yaw_rad: np.ndarray, pitch_rad: np.ndarray, wall_rotation: np.ndarray,
             yaw_deflection_rad: np.ndarray, pitch_deflection_rad: np.ndarray,
             max_pitch_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(yaw, pitch) a kick aims at, from the direction (yaw, pitch) the fish
    means to swim in.

    The wall rotation vector (3, K) adds its turn about the vertical to the
    yaw and its turn about the fish's left axis (cos yaw_l, sin yaw_l) with
    yaw_l = yaw + 90 degrees, nose down, to the pitch; then the stage-2
    deflections R(a_phi), R(a_theta) are added (eqs. 3-4) and the pitch is
    kept within its limit (4.1).
    """
    yaw = yaw_rad + wall_rotation[2] + yaw_deflection_rad
    cos_yaw, sin_yaw = trig.cos_sin(yaw_rad)
    about_left = wall_rotation[1] * cos_yaw - wall_rotation[0] * sin_yaw
    pitch = pitch_rad - about_left + pitch_deflection_rad
    return yaw, np.minimum(np.maximum(pitch, -max_pitch_rad), max_pitch_rad)


def depth_pitch(height_m: np.ndarray, band_low_m: np.ndarray, band_high_m: np.ndarray,
                approach_m: np.ndarray) -> np.ndarray:
    """The pitch (rad) a kick aims at to regain its depth band.

    Below the band (``height_m`` < ``band_low_m``) the aim rises, above it
    falls, at atan(height still to go / ``approach_m``); inside the band,
    and where the band is NaN (no preference), it is 0: level, as the paper's
    posture bias (4.3) commands. The caller's pitch limit still applies.
    """
    to_go = np.where(height_m < band_low_m, band_low_m - height_m,
                     np.where(height_m > band_high_m, band_high_m - height_m, 0.0))
    return np.arctan2(to_go, approach_m)


def steering_angles(aim: np.ndarray, attitude: np.ndarray, turn_rate: np.ndarray,
                    lead_s: np.ndarray, gain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The force's deflection angles (theta, phi) of eqs. 3-4 during a kick.

    ``aim``, ``attitude`` and ``turn_rate`` are (2, N): yaw, pitch. The aim's
    yaw is taken on the turn nearest the heading it was set from, so the yaw
    still to turn is a plain difference. phi = 90 deg + the yaw still to
    turn, less what the current turn rate will turn in ``lead_s``, times
    the steering gain; theta = 90 deg - the posture-control bias (4.3), the
    posture gain times the pitch still to gain, with the same lead. ``gain``
    (2, N) holds the two gains. Each deflection is at most 90 degrees: the
    nose turns towards the force, at full torque when the aim is far off.
    """
    error = aim - attitude - lead_s * turn_rate
    error *= gain
    deflection = np.minimum(np.maximum(error, -HALF_PI), HALF_PI)
    return HALF_PI - deflection[1], HALF_PI + deflection[0]               # eqs. 3-4
