"""The input layer (4.1): what each fish perceives of the glass and the food.

Vectorised over N fish, K walls and M food particles. Fish quantities are
component-major, (3, N) for vectors and (N,) for scalars; walls come from
:mod:`water` (distances (K, N), and cosines and sums over their outward
normals); food positions are (M, 3). The field of view is a cone of half-angle fov / 2
around the fish's forward axis; a wall is in view when the direction to its
nearest point (its outward normal) is.

Walls are perceived by their perpendicular distance d and the angle of
incidence theta_w between the heading and the normal, as in the
burst-and-coast model of Calovi et al. 2018: the wall's weight is
f_w(d) = exp(-(d / l_w)^2), and a kick turns away from it by
gamma_w f_w(d) sin(theta_w) (1 + 0.7 cos 2 theta_w).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NO_FOOD = -1

WALL_ANGULAR_SHAPE = 0.7
"""The 0.7 of O_w(theta_w) = sin(theta_w) (1 + 0.7 cos 2 theta_w), Calovi et al. 2018."""
HEAD_ON_INCIDENCE_RAD = np.radians(30.0)
"""Below this angle of incidence the wall turns a kick as strongly as at it
(a departure from Calovi et al., whose repulsion vanishes head-on)."""
HEAD_ON_SINE = float(np.sin(HEAD_ON_INCIDENCE_RAD))


@dataclass
class WallView:
    """The walls as one fish sees them this tick (each array over N fish)."""

    seen: np.ndarray
    """(N,) bool: a wall the fish is heading towards, closer than the
    perception range and in view."""
    glass_ahead: np.ndarray
    """(N,) bool: at this speed and heading the fish reaches the glass within
    the look-ahead time."""
    must_brake: np.ndarray
    """(N,) bool: at this speed the fish could not turn away in the room left."""


def any_wall(flags: np.ndarray) -> np.ndarray:
    """(N,) whether any of the K walls (rows of ``flags``) qualifies."""
    result = flags[0]
    for row in flags[1:]:
        result = result | row
    return result


def see_walls(walls, forward: np.ndarray, speed_m_s: np.ndarray, range_m: np.ndarray,
              cos_half_fov: np.ndarray, turning_radius_s: np.ndarray,
              lookahead_s: np.ndarray, reaction_s: float) -> WallView:
    """Perceive the walls at the start of a tick.

    Only a wall the fish heads into, cos theta_w > 0 (theta_w the angle of
    incidence between the heading and the wall's outward normal), is seen
    or makes it brake; glass it swims exactly along (cos theta_w = 0) or
    away from is neither, however near.

    A wall is seen, a stimulus (4.1), when the fish heads into it, its
    normal is in view and its heading meets the glass within ``range_m``: a
    wall at perpendicular distance d is met d / cos theta_w ahead, so glass
    the fish glances along, heading into it at a shallow angle, is no
    stimulus until very near; it still turns the fish's kicks
    (:func:`wall_turn`) and can make it brake. The glass is ahead when the
    fish closes in on a wall fast enough to reach it within ``lookahead_s``.
    A fish must brake when, for a wall it heads into, the room it needs to
    turn parallel to the glass at its turning radius R = v / omega_max
    (``turning_radius_s`` is 1 / omega_max), R (1 - sin theta_w), plus the
    distance it covers before it can react (``reaction_s``), exceeds the
    distance left.
    """
    distance = walls.distance_m
    cos_incidence = walls.incidence(forward)
    heading_in = cos_incidence > 0.0
    approaching = cos_incidence * heading_in
    seen = any_wall(heading_in & (cos_incidence >= cos_half_fov)
                    & (distance < range_m * approaching))
    glass_ahead = any_wall(distance < speed_m_s * lookahead_s * approaching)
    turning_room = (speed_m_s * turning_radius_s) * (
        1.0 - np.sqrt(1.0 - approaching * approaching))
    must_brake = any_wall(heading_in & (distance < turning_room + speed_m_s * reaction_s))
    return WallView(seen=seen, glass_ahead=glass_ahead, must_brake=must_brake)


def wall_turn(direction: np.ndarray, walls, interaction_m: np.ndarray,
              cos_half_fov: np.ndarray, repulsion_rad: np.ndarray,
              turn_sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rotation vector (3, N) that turns ``direction`` away from the
    walls, and the largest wall weight f_w in view (N,), 0 to 1.

    The walls in view act as one: their normals weighted by f_w(d) sum to
    the wall vector W (a corner is one wall across its diagonal). Its
    horizontal part turns the heading about the vertical, as in Calovi et
    al.'s tank seen from above: by gamma_w min(|W_h|, 1) O_w(theta_h),
    theta_h the horizontal angle between the heading and W_h, with
    O_w = sin(theta) (1 + 0.7 cos 2 theta). Its vertical part (floor and
    surface) pitches the heading away, by the same law in the vertical plane
    of the heading. So a fish meeting upright glass with its nose a little
    up turns aside rather than up into the pitch limit. Head-on, where
    sin(theta) and so the turn vanish, sin(theta) is taken as at least
    sin(:data:`HEAD_ON_INCIDENCE_RAD`), and a turn about the vertical with
    no side to it goes the way of ``turn_sign`` (N,): a fish heading into
    the glass or a corner still turns away from it. Only glass the heading
    points towards turns it (cos theta_h > 0, and cos theta_v > 0 for the
    floor and the surface): glass exactly alongside (cos 0) or behind does
    not.
    """
    # An interaction range of 0 (a fish without personal space) weighs nothing.
    scaled = walls.distance_m / np.maximum(interaction_m, 1e-12)
    weight = np.exp(-scaled * scaled) * (walls.incidence(direction) >= cos_half_fov)
    wall = walls.weighted_normal(weight)                                 # W (3, N)
    across = np.sqrt(direction[0] * direction[0] + direction[1] * direction[1])
    inverse_across = 1.0 / np.maximum(across, 1e-300)
    ahead_x, ahead_y = direction[0] * inverse_across, direction[1] * inverse_across
    # About the vertical: W_h against the horizontal heading.
    size = np.sqrt(wall[0] * wall[0] + wall[1] * wall[1])
    inverse_size = 1.0 / np.maximum(size, 1e-300)
    cos_h = (wall[0] * ahead_x + wall[1] * ahead_y) * inverse_size
    side = (wall[0] * ahead_y - wall[1] * ahead_x) * inverse_size         # sin, signed
    sine = np.maximum(np.abs(side), HEAD_ON_SINE)
    side_sign = np.where(np.abs(side) < 1e-9, turn_sign, np.sign(side))
    yaw = (side_sign * repulsion_rad * np.minimum(size, 1.0) * sine
           * (1.0 + WALL_ANGULAR_SHAPE * (2.0 * cos_h * cos_h - 1.0)) * (cos_h > 0.0))
    # In the vertical plane of the heading: the floor and the surface.
    upward = np.abs(wall[2])
    cos_v = direction[2] * np.sign(wall[2])
    sine_v = np.maximum(np.sqrt(np.maximum(1.0 - cos_v * cos_v, 0.0)), HEAD_ON_SINE)
    nose_down = (np.sign(wall[2]) * repulsion_rad * np.minimum(upward, 1.0) * sine_v
                 * (1.0 + WALL_ANGULAR_SHAPE * (2.0 * cos_v * cos_v - 1.0)) * (cos_v > 0.0))
    # The rotation vector: yaw about z, nose-down about the fish's left axis.
    rotation = np.array((-ahead_y * nose_down, ahead_x * nose_down, yaw))
    closeness = weight[0]
    for row in weight[1:]:
        closeness = np.maximum(closeness, row)
    return rotation, closeness


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products of component-major vectors (3, ...), summed in the
    same order for every fish, so a fish's result never depends on how many
    others there are (numpy's einsum may reorder the sum with the size)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def nearest_visible_food(position_m: np.ndarray, forward: np.ndarray,
                         food_m: np.ndarray, available: np.ndarray,
                         range_m: np.ndarray, cos_half_fov: np.ndarray
                         ) -> np.ndarray:
    """Index of the nearest food each fish sees, or NO_FOOD; shape (N,)."""
    if food_m.shape[0] == 0 or not available.any():
        return np.full(position_m.shape[1], NO_FOOD)
    offset = food_m.T[:, None, :] - position_m[:, :, None]         # (3, N, M)
    distance = np.sqrt(dot(offset, offset))
    cos_angle = dot(offset, forward[:, :, None]) / np.maximum(distance, 1e-12)
    visible = (available[None, :] & (distance < range_m[:, None])
               & (cos_angle >= cos_half_fov[:, None]))
    masked = np.where(visible, distance, np.inf)
    nearest = np.argmin(masked, axis=1)
    return np.where(np.isfinite(masked[np.arange(len(nearest)), nearest]),
                    nearest, NO_FOOD)


def food_eaten(snout_start_m: np.ndarray, snout_end_m: np.ndarray,
               food_m: np.ndarray, available: np.ndarray,
               eat_distance_m: np.ndarray) -> np.ndarray:
    """For each food particle, the fish that eats it during a tick, or NO_FOOD; (M,).

    A fish eats a particle its snout passes within its eat distance of,
    anywhere on the straight path from ``snout_start_m`` to ``snout_end_m``
    (3, N); of several such fish the one passing closest eats it.
    """
    if food_m.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    path = snout_end_m - snout_start_m                                  # (3, N)
    offset = food_m.T[:, None, :] - snout_start_m[:, :, None]          # (3, N, M)
    path_squared = np.maximum(dot(path, path), 1e-30)
    along = np.clip(dot(offset, path[:, :, None]) / path_squared[:, None],
                    0.0, 1.0)
    miss = offset - along[None] * path[:, :, None]
    distance = np.sqrt(dot(miss, miss))
    close = available[None, :] & (distance < eat_distance_m[:, None])
    masked = np.where(close, distance, np.inf)
    eater = np.argmin(masked, axis=0)
    reached = np.isfinite(masked[eater, np.arange(food_m.shape[0])])
    return np.where(reached, eater, NO_FOOD)
