"""The robot's state as the agents see it: base situation and joint values, in SI."""

from __future__ import annotations

from typing import NamedTuple


class State(NamedTuple):
    """Where the robot is: immutable, so it can travel in messages.

    Attributes:
        base: the mobile base (x [m], y [m], theta [rad]) on the floor, or None for a robot
            without a planar base.
        joints: one value per actuated joint, in the robot's joint order: [rad] for revolute
            and continuous joints, [m] for prismatic ones.
    """

    base: tuple[float, float, float] | None
    joints: tuple[float, ...]

    def with_joint(self, index: int, value: float) -> State:
        """This state with joint ``index`` (0-based) set to ``value`` [rad or m]."""
        joints = self.joints
        return State(self.base, (*joints[:index], value, *joints[index + 1 :]))

    def with_base(self, base: tuple[float, float, float]) -> State:
        """This state with the base moved to ``base`` (x [m], y [m], theta [rad])."""
        return State(base, self.joints)
