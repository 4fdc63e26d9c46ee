"""The aquarium: an axis-aligned box tank and the food particles in it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .parameters import ParameterError


@dataclass(frozen=True)
class Tank:
    """An axis-aligned box in a Z-up world, in metres."""

    center_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size_m: tuple[float, float, float] = (1.2, 0.5, 0.5)

    def validate(self) -> None:
        """Raise :class:`ParameterError` for a tank with no inside."""
        center = np.asarray(self.center_m, dtype=float)
        size = np.asarray(self.size_m, dtype=float)
        if center.shape != (3,) or size.shape != (3,):
            raise ParameterError("tank: centre and size need 3 values each")
        if not (np.all(np.isfinite(center)) and np.all(np.isfinite(size))):
            raise ParameterError("tank: centre and size must be finite")
        if np.any(size <= 0):
            raise ParameterError(
                f"tank: size must be positive on every axis, got "
                f"{tuple(float(s) for s in size)} m (an empty tank)")

    @property
    def minimum_m(self) -> np.ndarray:
        """The lower corner (x, y, z)."""
        return np.asarray(self.center_m, float) - 0.5 * np.asarray(self.size_m, float)

    @property
    def maximum_m(self) -> np.ndarray:
        """The upper corner (x, y, z)."""
        return np.asarray(self.center_m, float) + 0.5 * np.asarray(self.size_m, float)

    def contains(self, points_m: np.ndarray, margin_m: float | np.ndarray = 0.0
                 ) -> np.ndarray:
        """Which points (..., 3) lie inside the tank shrunk by ``margin_m``."""
        points = np.asarray(points_m, dtype=float)
        margin = np.asarray(margin_m, dtype=float)[..., None]
        return np.all((points >= self.minimum_m + margin)
                      & (points <= self.maximum_m - margin), axis=-1)


def validate_food(positions_m: np.ndarray, tank: Tank) -> np.ndarray:
    """Food positions as an (M, 3) float array, all inside the tank."""
    food = np.asarray(positions_m, dtype=float).reshape(-1, 3) \
        if np.size(positions_m) else np.zeros((0, 3))
    if not np.all(np.isfinite(food)):
        raise ParameterError("food: positions must be finite")
    outside = np.flatnonzero(~tank.contains(food))
    if outside.size:
        raise ParameterError(
            f"food: particle {int(outside[0])} at "
            f"{tuple(round(float(v), 4) for v in food[outside[0]])} m "
            f"is outside the tank")
    return food
