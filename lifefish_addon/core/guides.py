"""Directing the fish: guides (a point the animator keys) and paths (a curve
to swim along), as plain arrays from the Blender layer.

A guided fish swims target-oriented (4.3): its kicks aim at the guide, or
at a point ahead of it on its path, with its own intermittent swimming. The
guide competes with what the fish would do anyway (swim on, chase food,
follow its school) by ``guide_weight`` times the guide's influence at that
moment; the walls still turn it away from the glass. Each fish aims at its
own point: the guide plus a fixed offset within ``guide_spread`` of the
arrival radius, or the path at its own lateral offset inside the tube, so
a group does not collapse onto one line. A fish aims where its guide will
be ``guide_lead_s`` from now, and swims harder the farther behind it is
(``guide_speed_gain``). Inside the arrival radius the fish is there and
swims freely until the guide moves away.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .parameters import ParameterError


@dataclass(frozen=True)
class Guide:
    """A keyed point: its world position (F, 3) m and influence (F,) 0-1 at
    times (F,) s from the shot's first frame (negative in a run-up)."""

    time_s: np.ndarray = field(repr=False)
    position_m: np.ndarray = field(repr=False)
    influence: np.ndarray = field(repr=False)
    name: str = "guide"

    def validate(self) -> None:
        time = np.asarray(self.time_s, float)
        if time.ndim != 1 or time.size < 1 or np.any(np.diff(time) <= 0):
            raise ParameterError(f"guide '{self.name}': needs increasing sample times")
        if np.shape(self.position_m) != (time.size, 3) or np.shape(self.influence) != time.shape:
            raise ParameterError(f"guide '{self.name}': one position and one influence "
                                 f"per sample time")
        if not (np.all(np.isfinite(self.position_m)) and np.all(np.isfinite(self.influence))):
            raise ParameterError(f"guide '{self.name}': positions and influence must be finite")
        influence = np.asarray(self.influence, float)
        if np.any(influence < 0) or np.any(influence > 1):
            raise ParameterError(f"guide '{self.name}': influence must be within 0 and 1")

    def at(self, time_s: float) -> tuple[np.ndarray, float]:
        """Position (3,) and influence at ``time_s``, linear between samples,
        held before the first and after the last."""
        time = np.asarray(self.time_s, float)
        position = np.asarray(self.position_m, float)
        return (np.array([np.interp(time_s, time, position[:, axis]) for axis in range(3)]),
                float(np.interp(time_s, time, np.asarray(self.influence, float))))

    def positions_at(self, time_s: np.ndarray) -> np.ndarray:
        """Positions (3, K) at times (K,) s, as :meth:`at`."""
        time = np.asarray(self.time_s, float)
        position = np.asarray(self.position_m, float)
        return np.array([np.interp(time_s, time, position[:, axis]) for axis in range(3)])


@dataclass(frozen=True)
class Path:
    """A polyline (P, 3) m to swim along in its direction, a tube of
    ``radius_m`` around it, open or closed (``cyclic``)."""

    points_m: np.ndarray = field(repr=False)
    radius_m: float = 0.1
    cyclic: bool = False
    name: str = "path"

    def validate(self) -> None:
        points = np.asarray(self.points_m, float)
        if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 2:
            raise ParameterError(f"path '{self.name}': needs at least 2 points of 3 values")
        if not np.all(np.isfinite(points)):
            raise ParameterError(f"path '{self.name}': points must be finite")
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise ParameterError(f"path '{self.name}': the tube radius must be positive")
        if np.any(np.linalg.norm(np.diff(points, axis=0), axis=1) <= 0):
            raise ParameterError(f"path '{self.name}': two points in a row coincide")

    def segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Segment starts (S, 3), vectors (S, 3) and the arc length at each start (S,)."""
        points = np.asarray(self.points_m, float)
        if self.cyclic:
            points = np.vstack((points, points[:1]))
        start, vector = points[:-1], np.diff(points, axis=0)
        length = np.linalg.norm(vector, axis=1)
        return start, vector, np.concatenate(([0.0], np.cumsum(length)[:-1]))


def target_on_path(path: Path, position_m: np.ndarray, lookahead_m: np.ndarray,
                   lateral: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For fish at ``position_m`` (3, K): the point ``lookahead_m`` (K,) ahead
    of the nearest point of the path, moved sideways by ``lateral`` (2, K)
    (metres along the tube's horizontal and upward normals), and whether the
    fish is past the end of an open path (K,)."""
    start, vector, arc = path.segments()
    length = np.linalg.norm(vector, axis=1)
    total = arc[-1] + length[-1]
    relative = position_m.T[:, None, :] - start[None, :, :]                   # (K, S, 3)
    along = np.clip(np.einsum("ksc,sc->ks", relative, vector) / (length * length), 0.0, 1.0)
    nearest = start[None] + along[..., None] * vector[None]
    gap = np.linalg.norm(position_m.T[:, None, :] - nearest, axis=2)
    best = np.argmin(gap, axis=1)
    rows = np.arange(best.size)
    reached = arc[best] + along[rows, best] * length[best]
    wanted = reached + lookahead_m
    finished = (not path.cyclic) & (wanted >= total)
    wanted = np.mod(wanted, total) if path.cyclic else np.minimum(wanted, total)
    segment = np.clip(np.searchsorted(arc, wanted, side="right") - 1, 0, len(arc) - 1)
    fraction = np.clip((wanted - arc[segment]) / length[segment], 0.0, 1.0)
    point = start[segment] + fraction[:, None] * vector[segment]               # (K, 3)
    tangent = vector[segment] / length[segment, None]
    side = np.cross(tangent, [0.0, 0.0, 1.0])
    side_length = np.linalg.norm(side, axis=1, keepdims=True)
    side = np.where(side_length > 1e-9, side / np.maximum(side_length, 1e-300), [1.0, 0.0, 0.0])
    up = np.cross(side, tangent)
    point = point + lateral[0][:, None] * side + lateral[1][:, None] * up
    return point.T, finished


def disk_offsets(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """(2, K) points spread evenly over the unit disk from uniform draws in [0, 1)."""
    radius, angle = np.sqrt(first), 2.0 * np.pi * second
    return np.array((radius * np.cos(angle), radius * np.sin(angle)))


def ball_offsets(first: np.ndarray, second: np.ndarray, third: np.ndarray) -> np.ndarray:
    """(3, K) points spread evenly over the unit ball from uniform draws."""
    z = 2.0 * second - 1.0
    around = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    angle = 2.0 * np.pi * third
    return np.cbrt(first) * np.array((around * np.cos(angle), around * np.sin(angle), z))
