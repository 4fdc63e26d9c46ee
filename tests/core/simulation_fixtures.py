"""The tank, fish and first-module distributions the simulation's set-up and
checks tests share."""

from lifefish_addon.core.parameters import FishParameters
from lifefish_addon.core.simulation import CONTROL_INTERVAL_S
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
