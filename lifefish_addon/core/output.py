"""The output layer (4.5): the pose of the CG fish and its caudal fin.

The pose is the body's yaw and pitch as a quaternion (roll held at zero:
the fish keeps its back up). The caudal fin follows eqs. 17-18,
theta_F = theta_Fmax A sin(alpha_F), with two additions the paper leaves
open:

- An amplitude envelope A per module (``tail_amplitude``): the tail beats
  fully in a kick, steadily in cruise, and the body is held straight in the
  glides (Videler & Weihs 1982). A rises and falls exponentially with time
  constants ``tail_rise_s`` and ``tail_fall_s``.
- The beat frequency is eq. 2's F = U / (k L) (or K_F U / 2 pi with K_F
  set), with U the speed the kick drives towards (its terminal speed) during
  a kick and the tick's mean speed otherwise, held over each tick. It never
  exceeds the fastest beat the frame rate can show,
  fps / :data:`MIN_FRAMES_PER_BEAT`: faster beats are shown at that
  frequency, never aliased.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import trig

MIN_FRAMES_PER_BEAT = 3.0
"""A tail beat spans at least this many frames: left, right and between.
Half the frame rate (2 frames a beat) is the Nyquist limit; at exactly that
rate the samples can all fall on the middle of the stroke, so the cap keeps
a margin below it."""


def beat_frequency_cap_hz(fps: float) -> float:
    """The fastest tail beat (Hz) the output shows at ``fps``."""
    return fps / MIN_FRAMES_PER_BEAT


@dataclass
class TailSegment:
    """The caudal fin of N fish over one tick: phase and amplitude envelope."""

    phase: np.ndarray          # alpha_F at the tick's start (rad)
    phase_rate: np.ndarray     # d alpha_F / dt (rad/s), held over the tick
    amplitude_end: np.ndarray  # the module's envelope value
    amplitude_excess: np.ndarray  # start value minus amplitude_end
    amplitude_rate: np.ndarray    # 1 / time constant (1/s)

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(phase (rad), envelope 0-1) at offsets ``t`` (s) into the tick."""
        return (self.phase + self.phase_rate * t,
                self.amplitude_end + self.amplitude_excess
                * np.exp(-self.amplitude_rate * t))


def tail_segment(phase: np.ndarray, amplitude: np.ndarray, beat_speed_m_s: np.ndarray,
                 phase_per_m: np.ndarray, target_amplitude: np.ndarray,
                 rise_s: np.ndarray, fall_s: np.ndarray, cap_hz: float) -> TailSegment:
    """The fin over a tick starting at ``phase`` and envelope ``amplitude``.

    ``phase_per_m`` is K_F (eq. 17): the phase rate is K_F U (eq. 17,
    integrated over the tick with U held), capped at 2 pi ``cap_hz``.
    """
    rate = np.minimum(phase_per_m * beat_speed_m_s, 2.0 * np.pi * cap_hz)  # eq. 17
    time_constant = np.where(target_amplitude > amplitude, rise_s, fall_s)
    return TailSegment(phase=phase, phase_rate=rate, amplitude_end=target_amplitude,
                       amplitude_excess=amplitude - target_amplitude,
                       amplitude_rate=1.0 / time_constant)


def fin_angle(max_angle_rad: np.ndarray, envelope: np.ndarray,
              phase: np.ndarray) -> np.ndarray:
    """theta_F = theta_Fmax A sin(alpha_F) (eq. 18 with the envelope A)."""
    return max_angle_rad * envelope * trig.sine(phase)                      # eq. 18


def yaw_pitch_quaternion(yaw_rad: np.ndarray, pitch_rad: np.ndarray) -> np.ndarray:
    """(4, ...) w, x, y, z of a yaw about world Z after a nose-up pitch, roll 0,
    components first.

    Yaw is never wrapped, so the quaternions are sign-continuous in time.
    """
    cos_half_yaw, sin_half_yaw = trig.cos_sin(0.5 * yaw_rad)
    cos_half_pitch, sin_half_pitch = trig.cos_sin(-0.5 * pitch_rad)   # nose-up = negative about +Y
    return np.array((cos_half_yaw * cos_half_pitch,
                     -sin_half_yaw * sin_half_pitch,
                     cos_half_yaw * sin_half_pitch,
                     sin_half_yaw * cos_half_pitch))
