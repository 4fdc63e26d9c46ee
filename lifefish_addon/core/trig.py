"""Sine and cosine of float64 arrays through the half-angle tangent.

numpy 1.26 computes float64 ``sin`` and ``cos`` one element at a time,
about ten times slower than its vectorised ``tan`` (SVML on AVX-512), and
the simulation takes them of every fish at every tick and output sample.
With t = tan(x / 2):

    cos x = (1 - t^2) / (1 + t^2),    sin x = 2 t / (1 + t^2),

exact identities, which in float64 agree with ``np.cos`` and ``np.sin`` to
within a few 1e-16 (absolute) for any angle, unwrapped yaws of many turns
included. At x = pi, where t is not finite in exact arithmetic, the
float64 tangent of the nearest double to pi / 2 is about 1.6e16, and the
formulas give -1 and about 1.2e-16, as numpy does.
"""

from __future__ import annotations

import numpy as np


def cos_sin(angle_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos, sin) of an array of angles (rad), any shape."""
    half_tangent = np.tan(0.5 * angle_rad)
    square = half_tangent * half_tangent
    inverse = 1.0 / (1.0 + square)
    return (1.0 - square) * inverse, (2.0 * inverse) * half_tangent


def sine(angle_rad: np.ndarray) -> np.ndarray:
    """sin of an array of angles (rad), any shape."""
    half_tangent = np.tan(0.5 * angle_rad)
    return (2.0 * half_tangent) / (1.0 + half_tangent * half_tangent)
