"""The robot's world: obstacles to keep clear of, and the checks that keep it so.

A scene of obstacles (:mod:`~mmagents.scene.scene`) and the collision checks that keep the
robot clear of it and of itself (:mod:`~mmagents.scene.collisions`).
"""

from mmagents.scene.collisions import World
from mmagents.scene.scene import Obstacle, Scene, WorldSpec

__all__ = ["Obstacle", "Scene", "World", "WorldSpec"]
