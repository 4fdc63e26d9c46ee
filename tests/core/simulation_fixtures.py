"""The tank, fish and first-module distributions the simulation's set-up and
checks tests share, and their first-kick probe of the neighbours."""

import math

from lifefish_addon.core import analysis
from lifefish_addon.core.parameters import FishParameters
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import CONTROL_INTERVAL_S, simulate
from lifefish_addon.core.tank import Tank

TANK = Tank(center_m=(0.0, 0.0, 0.25), size_m=(1.2, 0.6, 0.5))
BIG_TANK = Tank(center_m=(0.0, 0.0, 0.0), size_m=(400.0, 400.0, 400.0))
FISH = FishParameters()
L = FISH.body_length_m
TICK = CONTROL_INTERVAL_S

STRAIGHT = FISH.replace(phi_deflection_rad=0.0, theta_deflection_rad=0.0,
                        target_phi_deflection_rad=0.0, target_theta_deflection_rad=0.0,
                        force_jitter=0.0, module_duration_jitter=(0.0,) * 4,
                        wall_perception_body_lengths=0.0)
"""A fish without random deflections, blind to the glass: it swims where it is
aimed and nothing else turns it."""
KICK_FIRST = (1.0, 0.0, 0.0, 0.0)
GLIDE_FIRST = (0.0, 1.0, 0.0, 0.0)
CRUISE_FIRST = (0.0, 0.0, 1.0, 0.0)
SLOWDOWN_FIRST = (0.0, 0.0, 0.0, 1.0)


def first_kick_yaw(fish, neighbour_position, neighbour_yaw=0.0, **options):
    """Yaw (rad) of a fish heading +x from the origin near the end of its first
    kick, with a neighbour that does not move at ``neighbour_position``,
    heading ``neighbour_yaw``; ``options`` go to ``simulate``."""
    fish = fish.replace(initial_distribution=KICK_FIRST,
                        module_duration_s=(0.5, 0.45, 0.6, 0.3))
    neighbour = fish.replace(force_n=0.0)
    run = simulate([fish, neighbour], fish_seeds(1, 2), BIG_TANK, 0.45, 20,
                   initial_position_m=[[0.0, 0.0, 0.0], neighbour_position],
                   initial_yaw_rad=[0.0, neighbour_yaw], initial_speed_m_s=[0.0, 0.0],
                   **options)
    forward = analysis.heading(run)[0, -1]
    return math.atan2(forward[1], forward[0])
