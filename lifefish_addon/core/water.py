"""The water as the fish's centres can use it: its walls, and the glass that
holds what would pass it.

A fish's centre keeps half a body length off anything solid, so a body
touching the glass (or a rock) has its centre on the bound. Fish
quantities are component-major: positions (3, N). The walls a fish sees
this tick come as a walls object with K walls per fish: their
perpendicular distances ``distance_m`` (K, N), ``incidence(direction)``
(K, N), the cosines between a direction and each wall's outward normal
(pointing from the fish to the wall), and ``weighted_normal(weight)`` (3, N),
the normals summed with weights (K, N). For a box, the K = 3 walls are the
nearer face along each of its axes; water of any shape and obstacles add
two walls each, tangent planes of their surface (from a clearance grid).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tank import Aquarium, ClearanceGrid, Tank

BODY_MARGIN_BODY_LENGTHS = 0.5
"""A fish's centre keeps this many body lengths off the glass."""

HOLD_ITERATIONS = 2
"""Steps of the projection back onto a curved surface (a grid's wall)."""

PROBE_BODY_LENGTHS = 1.0
"""How far ahead of a fish a curved surface is sampled a second time. The
tangent plane at the nearest point misses glass that curves into the fish's
way (inside a bowl, along a rock); the tangent plane where the heading meets
the surface one body length ahead sees it."""


@dataclass
class BoxWalls:
    """K = 3 walls per fish, the nearer face of a box along each of its axes:
    face k has the outward normal sign[k] times the box's k-th axis."""

    distance_m: np.ndarray    # (3, N) perpendicular distance to each face
    sign: np.ndarray          # (3, N) +1 (the upper face) or -1 (the lower)
    rotation: np.ndarray | None = None
    """(3, 3) the box's axes in the world (columns); None: the world's."""

    def incidence(self, direction: np.ndarray) -> np.ndarray:
        if self.rotation is not None:
            direction = self.rotation.T @ direction
        return self.sign * direction

    def weighted_normal(self, weight: np.ndarray) -> np.ndarray:
        normal = self.sign * weight
        return normal if self.rotation is None else self.rotation @ normal

    def of(self, fish: np.ndarray) -> "BoxWalls":
        return BoxWalls(self.distance_m[:, fish], self.sign[:, fish], self.rotation)


@dataclass
class NormalWalls:
    """K walls per fish, each a plane given by its distance and outward unit
    normal: the tangent plane of a curved surface (water's edge, an
    obstacle), or a body."""

    distance_m: np.ndarray    # (K, N)
    normal: np.ndarray        # (3, K, N) unit, from the fish towards the wall

    def incidence(self, direction: np.ndarray) -> np.ndarray:
        return (self.normal[0] * direction[0] + self.normal[1] * direction[1]
                + self.normal[2] * direction[2])

    def weighted_normal(self, weight: np.ndarray) -> np.ndarray:
        total = self.normal[:, 0] * weight[0]
        for row in range(1, weight.shape[0]):
            total = total + self.normal[:, row] * weight[row]
        return total

    def of(self, fish: np.ndarray) -> "NormalWalls":
        return NormalWalls(self.distance_m[:, fish], self.normal[:, :, fish])


@dataclass
class CompositeWalls:
    """The walls of several sources, one after the other (K = the sum)."""

    parts: tuple

    @property
    def distance_m(self) -> np.ndarray:
        return np.concatenate([part.distance_m for part in self.parts])

    def incidence(self, direction: np.ndarray) -> np.ndarray:
        return np.concatenate([part.incidence(direction) for part in self.parts])

    def weighted_normal(self, weight: np.ndarray) -> np.ndarray:
        total, row = 0.0, 0
        for part in self.parts:
            rows = part.distance_m.shape[0]
            total = total + part.weighted_normal(weight[row:row + rows])
            row += rows
        return total

    def of(self, fish: np.ndarray) -> "CompositeWalls":
        return CompositeWalls(tuple(part.of(fish) for part in self.parts))


class BoxWater:
    """The reachable inside of a box tank (any orientation) for N fish."""

    def __init__(self, tank: Tank, body_length_m: np.ndarray):
        margin = BODY_MARGIN_BODY_LENGTHS * np.asarray(body_length_m, float)
        self.center = np.asarray(tank.center_m, float)[:, None]
        self.low = np.asarray(tank.minimum_m, float)[:, None] + margin     # (3, N), own axes
        self.high = np.asarray(tank.maximum_m, float)[:, None] - margin
        self.rotation = np.asarray(tank.rotation, float) if tank.rotated else None

    def _local(self, points: np.ndarray) -> np.ndarray:
        """Points (3, ...) in the box's own axes (about its centre)."""
        if self.rotation is None:
            return points
        shape = points.shape
        flat = points.reshape(3, -1) - self.center[:, :1]
        return (self.rotation.T @ flat + self.center[:, :1]).reshape(shape)

    def _world(self, points: np.ndarray) -> np.ndarray:
        if self.rotation is None:
            return points
        shape = points.shape
        flat = points.reshape(3, -1) - self.center[:, :1]
        return (self.rotation @ flat + self.center[:, :1]).reshape(shape)

    def room_m(self) -> np.ndarray:
        """(N,) the shortest extent of each fish's reachable box."""
        return np.min(self.high - self.low, axis=0)

    def height_range_m(self) -> tuple[np.ndarray, np.ndarray]:
        """(N,) the lowest and highest world height of each fish's reachable
        box (over its corners, for a tilted box)."""
        corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
        local = self.low[:, None, :] + corners.T[:, :, None] * (self.high - self.low)[:, None, :]
        height = self._world(local)[2]                                     # (8, N)
        return height.min(axis=0), height.max(axis=0)

    def walls(self, position_m: np.ndarray, forward: np.ndarray) -> BoxWalls:
        """The nearer face along each of the box's axes, per fish (3, N);
        flat faces need no look along ``forward``."""
        local = self._local(position_m)
        to_low = local - self.low
        to_high = self.high - local
        toward_high = to_high < to_low
        return BoxWalls(distance_m=np.maximum(np.where(toward_high, to_high, to_low), 0.0),
                        sign=np.where(toward_high, 1.0, -1.0), rotation=self.rotation)

    def hold(self, position_m: np.ndarray, forward: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The last-resort constraint (the glass stops what passes it).

        Positions beyond the bounds go back onto them, and the velocity into
        the glass is removed: the speed keeps only the share along the glass.
        Returns (position (3, N), the unit direction along the glass (3, N)
        (the heading itself for fish that did not touch, or that head
        straight into the glass), speed factor (N,) 0-1, touched (N,) bool).
        """
        local = self._local(position_m)
        held = np.minimum(np.maximum(local, self.low), self.high)
        touched = np.any(held != local, axis=0)
        if not touched.any():
            return position_m, forward, np.ones(touched.shape), touched
        heading = forward if self.rotation is None else self.rotation.T @ forward
        into = (((local < self.low) & (heading < 0.0))
                | ((local > self.high) & (heading > 0.0)))
        along = np.where(into, 0.0, heading)
        along_glass, kept = _unit_and_length(along, heading, touched)
        if self.rotation is not None:
            along_glass = self.rotation @ along_glass
        return self._world(held), along_glass, kept, touched

    def clamp(self, position_m: np.ndarray) -> np.ndarray:
        """Positions (3, N) or (3, S, N) clipped into the reachable box."""
        samples = (1,) * (position_m.ndim - 2)
        low = self.low.reshape((3,) + samples + self.low.shape[1:])
        high = self.high.reshape((3,) + samples + self.high.shape[1:])
        return self._world(np.minimum(np.maximum(self._local(position_m), low), high))

    def contains(self, position_m: np.ndarray) -> np.ndarray:
        """(N,) whether each position (3, N) lies in its reachable box."""
        local = self._local(position_m)
        return np.all((local >= self.low) & (local <= self.high), axis=0)


class GridWater:
    """The reachable part of a clearance grid for N fish: clearance of at
    least half a body length."""

    def __init__(self, grid: ClearanceGrid, body_length_m: np.ndarray):
        self.grid = grid
        self.margin = BODY_MARGIN_BODY_LENGTHS * np.asarray(body_length_m, float)
        self.probe_m = PROBE_BODY_LENGTHS * np.asarray(body_length_m, float)

    def walls(self, position_m: np.ndarray, forward: np.ndarray) -> NormalWalls:
        """K = 2 walls per fish: the tangent plane at the surface's nearest
        point, and the tangent plane of the surface one probe ahead along
        ``forward`` (3, N) (:data:`PROBE_BODY_LENGTHS`), at its distance from
        the fish. On flat glass the two are the same plane."""
        probe = position_m + forward * self.probe_m
        clearance, gradient = self.grid.sample(np.concatenate((position_m, probe), axis=1))
        length = np.sqrt(np.sum(gradient * gradient, axis=0))
        normal = (-gradient / np.maximum(length, 1e-300)).reshape(3, 2, -1)
        clearance = clearance.reshape(2, -1) - self.margin
        # The probe's plane n . (x - probe) = clearance there, seen from the fish.
        clearance[1] += self.probe_m * (normal[0, 1] * forward[0] + normal[1, 1] * forward[1]
                                        + normal[2, 1] * forward[2])
        return NormalWalls(distance_m=np.maximum(clearance, 0.0), normal=normal)

    def hold(self, position_m: np.ndarray, forward: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`BoxWater.hold`, for the grid's surface: a point with too
        little clearance moves up the clearance gradient onto the bound."""
        clearance, gradient = self.grid.sample(position_m)
        touched = clearance < self.margin
        if not touched.any():
            return position_m, forward, np.ones(touched.shape), touched
        held = self._project(position_m, clearance, gradient, touched)
        inward = gradient / np.maximum(np.sqrt(np.sum(gradient * gradient, axis=0)), 1e-300)
        into = np.sum(forward * inward, axis=0)
        along = forward - np.minimum(into, 0.0) * inward
        along_glass, kept = _unit_and_length(along, forward, touched)
        return held, along_glass, kept, touched

    def _project(self, position_m, clearance, gradient, touched):
        held = position_m.copy()
        for _ in range(HOLD_ITERATIONS):
            squared = np.maximum(np.sum(gradient * gradient, axis=0), 1e-300)
            step = np.where(touched, np.maximum(self.margin - clearance, 0.0) / squared, 0.0)
            held = held + gradient * step
            clearance, gradient = self.grid.sample(held)
            touched = clearance < self.margin
            if not touched.any():
                break
        return held

    def clamp(self, position_m: np.ndarray) -> np.ndarray:
        """Positions (3, N) or (3, S, N) moved onto the reachable water."""
        clearance, gradient = self.grid.sample(position_m)
        touched = clearance < self.margin
        if not touched.any():
            return position_m
        return self._project(position_m, clearance, gradient, touched)

    def contains(self, position_m: np.ndarray) -> np.ndarray:
        return self.grid.sample(position_m)[0] >= self.margin - 1e-9


class Water:
    """The aquarium's water for N fish: the box (or the water grid) and the
    obstacles, each a source of walls, each holding what would pass it."""

    def __init__(self, aquarium: Aquarium, body_length_m: np.ndarray):
        self.box = BoxWater(aquarium.tank, body_length_m)
        self.parts = [GridWater(aquarium.water, body_length_m)
                      if aquarium.water is not None else self.box]
        if aquarium.obstacles is not None:
            self.parts.append(GridWater(aquarium.obstacles, body_length_m))
        self.single = len(self.parts) == 1

    def room_m(self) -> np.ndarray:
        """(N,) the shortest extent of the water's bounding box each fish can use."""
        return self.box.room_m()

    def height_range_m(self) -> tuple[np.ndarray, np.ndarray]:
        """(N,) the lowest and highest world height each fish's centre can
        reach in the water's bounding box."""
        return self.box.height_range_m()

    def walls(self, position_m: np.ndarray, forward: np.ndarray):
        if self.single:
            return self.parts[0].walls(position_m, forward)
        return CompositeWalls(tuple(part.walls(position_m, forward) for part in self.parts))

    def hold(self, position_m: np.ndarray, forward: np.ndarray):
        kept = np.ones(position_m.shape[1])
        touched = np.zeros(position_m.shape[1], dtype=bool)
        for part in self.parts:
            position_m, forward, part_kept, part_touched = part.hold(position_m, forward)
            kept = kept * part_kept
            touched |= part_touched
        return position_m, forward, kept, touched

    def clamp(self, position_m: np.ndarray) -> np.ndarray:
        for part in self.parts:
            position_m = part.clamp(position_m)
        return position_m

    def contains(self, position_m: np.ndarray) -> np.ndarray:
        inside = self.parts[0].contains(position_m)
        for part in self.parts[1:]:
            inside = inside & part.contains(position_m)
        return inside


def _unit_and_length(along: np.ndarray, heading: np.ndarray, touched: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The unit direction along the glass (the heading where it did not touch
    or has no part along the glass) and the share of the heading it keeps."""
    length = np.sqrt(along[0] * along[0] + along[1] * along[1] + along[2] * along[2])
    turns = length > 1e-6
    unit = np.where(turns & touched, along / np.where(turns, length, 1.0), heading)
    kept = np.where(touched, np.where(turns, length, 0.0), 1.0)
    return unit, kept
