"""Random restarts: one sampler of a restart's start, for the agents and the DLS baseline."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

from mmagents.robot.joints import State

if TYPE_CHECKING:
    import numpy as np

    from mmagents.robot.robot import Robot
    from mmagents.scene.collisions import StartChecks


#: With a scene, how many random starts a restart draws to find a collision-free one.
RESTART_DRAWS = 100


def random_start(
    robot: Robot, start: State, movable: Iterable[int], rng: np.random.Generator
) -> State:
    """A restart's start: each movable joint uniform within its limits.

    Continuous joints within +-180 deg; the other joints, and the base, stay where ``start``
    has them.

    Args:
        robot: the robot (its joint limits).
        start: the solve's start.
        movable: indices of the joints that may move, in the state's joint values.
        rng: the restarts' random generator (seeded by the solve's seed).
    """
    joints = list(start.joints)
    for index in movable:
        joint = robot.joints[index]
        lower, upper = max(joint.lower, -math.pi), min(joint.upper, math.pi)
        joints[index] = float(rng.uniform(lower, upper)) if lower < upper else joint.lower
    return State(start.base, tuple(joints))


def clear_start(
    robot: Robot,
    start: State,
    movable: Iterable[int],
    rng: np.random.Generator,
    world: StartChecks | None,
) -> tuple[State | None, float | None]:
    """A restart's start (:func:`random_start`) and, with a world, its clearance [m].

    With a world, a start within its margin of the scene, or in self-contact, is drawn
    again, up to :data:`RESTART_DRAWS` times; (None, None) if none was clear.
    """
    joints = list(movable)
    for _ in range(RESTART_DRAWS if world is not None else 1):
        drawn = random_start(robot, start, joints, rng)
        if world is None:
            return drawn, None
        q = robot.q(drawn)
        if world.admits(q):
            return drawn, world.clearance(q)[0]
    return None, None
