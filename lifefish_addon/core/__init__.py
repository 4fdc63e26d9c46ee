"""The LifeFish simulation core: numpy only, no bpy.

Implements the two-stage stochastic fish of Nakadai, Satoi and Hoshino,
"Life-like Animation System Based on Intermittency and Diversity of Motion",
sections 2 to 4.
"""
