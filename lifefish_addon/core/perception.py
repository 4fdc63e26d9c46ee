"""The input layer (4.1): what each fish sees of the tank walls and the food.

Vectorised over N fish and M food particles. Fish quantities are
component-major, (3, N) for vectors and (N,) for scalars; food positions are
(M, 3). Directions are world unit vectors; the field of view is a cone of
half-angle fov / 2 around the fish's forward axis.
"""

from __future__ import annotations

import numpy as np

NO_TARGET = -1
CENTRE_PULL = 0.5
"""Weight of the direction to the tank's middle in the wall-avoidance target."""


def wall_avoidance(position_m: np.ndarray, forward: np.ndarray,
                   reachable_low_m: np.ndarray, reachable_high_m: np.ndarray,
                   range_m: np.ndarray, cos_half_fov: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Which fish perceive a wall they approach, and where to turn.

    ``reachable_low_m`` and ``reachable_high_m`` (3, N) bound the space each
    fish's centre can take. A wall is perceived when the fish's heading meets
    it within ``range_m`` and the wall lies in its field of view. The wanted
    direction is the heading with its component into each perceived wall
    folded back: at the edge of perception the fish slides along the wall, at
    the wall itself it leaves at the mirror angle (an "outside turn", Table 2);
    a pull towards the middle of the tank is added so that corners have a way
    out.

    Returns (seen (N,) bool, wanted direction (3, N) unit vectors).
    """
    distance = np.where(forward > 0.0, reachable_high_m - position_m,
                        position_m - reachable_low_m)              # (3, N)
    approach = np.abs(forward)                                      # cos to the wall normal
    ahead = distance / np.maximum(approach, 1e-12)                  # along the heading
    limit = np.maximum(range_m, 1e-12)
    seen_axis = (ahead < limit) & (approach > np.maximum(cos_half_fov, 0.0))
    # Positions never pass the reachable bounds, so ahead >= 0 and the fold
    # runs from 1 at the edge of perception to 2 at the wall.
    fold = np.where(seen_axis, 2.0 - ahead / limit, 0.0)
    # In a corner, folding two components can leave almost nothing of the
    # heading: a pull towards the middle of the tank keeps a way out.
    to_middle = 0.5 * (reachable_low_m + reachable_high_m) - position_m
    to_middle /= np.maximum(_lengths(to_middle), 1e-12)
    wanted = forward * (1.0 - fold) + CENTRE_PULL * to_middle
    norm = _lengths(wanted)
    wanted = np.where(norm > 1e-9, wanted / np.maximum(norm, 1e-12), -forward)
    return seen_axis[0] | seen_axis[1] | seen_axis[2], wanted


def nearest_visible_food(position_m: np.ndarray, forward: np.ndarray,
                         food_m: np.ndarray, available: np.ndarray,
                         range_m: np.ndarray, cos_half_fov: np.ndarray
                         ) -> np.ndarray:
    """Index of the nearest food each fish sees, or NO_TARGET; shape (N,)."""
    if food_m.shape[0] == 0 or not available.any():
        return np.full(position_m.shape[1], NO_TARGET)
    offset = food_m.T[:, None, :] - position_m[:, :, None]         # (3, N, M)
    distance = np.sqrt(np.einsum("knm,knm->nm", offset, offset))
    cos_angle = np.einsum("knm,kn->nm", offset, forward) / np.maximum(distance, 1e-12)
    visible = (available[None, :] & (distance < range_m[:, None])
               & (cos_angle >= cos_half_fov[:, None]))
    masked = np.where(visible, distance, np.inf)
    nearest = np.argmin(masked, axis=1)
    return np.where(np.isfinite(masked[np.arange(len(nearest)), nearest]),
                    nearest, NO_TARGET)


def food_eaten(snout_m: np.ndarray, food_m: np.ndarray, available: np.ndarray,
               eat_distance_m: np.ndarray) -> np.ndarray:
    """For each food particle, the fish that eats it now, or NO_TARGET; (M,).

    ``snout_m`` is (3, N). A particle within a fish's eat distance of its
    snout is eaten by the nearest such fish.
    """
    if food_m.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    offset = food_m.T[:, None, :] - snout_m[:, :, None]             # (3, N, M)
    distance = np.sqrt(np.einsum("knm,knm->nm", offset, offset))
    close = available[None, :] & (distance < eat_distance_m[:, None])
    masked = np.where(close, distance, np.inf)
    eater = np.argmin(masked, axis=0)
    reached = np.isfinite(masked[eater, np.arange(food_m.shape[0])])
    return np.where(reached, eater, NO_TARGET)


def _lengths(vectors: np.ndarray) -> np.ndarray:
    """Euclidean lengths (N,) of component-major vectors (3, N)."""
    return np.sqrt(np.einsum("kn,kn->n", vectors, vectors))
