"""The four motion modules of Table 1, numbered the same way everywhere."""

ACCELERATION = 0
"""Sudden linear acceleration or change of direction while accelerating."""
NATURAL_SLOWDOWN = 1
"""No intentional change: the water's drag slows the fish (eqs. 12-14)."""
CRUISE = 2
"""Constant forward speed; only rotational drag acts (3.3.3)."""
SLOWDOWN = 3
"""Sudden stop or intentional speed reduction (eqs. 15-16)."""

MODULE_COUNT = 4
MODULE_NAMES = ("acceleration", "natural slowdown", "cruise", "slowdown")

FREE_SWIMMING = 0
"""Swimming mode without a target in sensory memory (4.3)."""
TARGET_SWIMMING = 1
"""Swimming mode with a wall or food target in sensory memory (4.3)."""
SWIMMING_MODE_NAMES = ("free", "target")
