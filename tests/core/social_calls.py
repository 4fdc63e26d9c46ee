"""social_turn called for a few hand-placed fish, every fish with the same
parameters (shared by the social tests)."""

import numpy as np

from lifefish_addon.core import social

L = 0.03
D0 = L                       # preferred distance
L_ATT = L_ALI = 6.7 * L      # attraction and alignment ranges


def turns(position, forward, kick=(0,), attraction=0.0, alignment=0.0, count=2, kind=None,
          other=1.0, cos_half_fov=-1.0, speed_gain=0.0):
    """social_turn for the fish ``kick`` among fish at ``position`` (rows),
    heading ``forward`` (rows); every fish has the same parameters."""
    position = np.asarray(position, float).T
    forward = np.asarray(forward, float).T
    n = position.shape[1]
    full = lambda value: np.full(n, float(value))
    grid = social.NeighbourGrid(position, 10 * L)
    return social.social_turn(
        grid, np.array(kick), forward, np.zeros(n, int) if kind is None else np.array(kind),
        full(other), full(cos_half_fov), full(10 * L), full(D0), full(L_ATT), full(L_ALI),
        full(attraction), full(alignment), np.full(n, count), full(speed_gain))
