"""Adaptive footsteps: each agent grows its step on a streak and halves it on a miss.

The paper's future work asks for steps tuned on line (its §4). Only the agent's own
observations drive it; the supervisor computes nothing for the agents. From the three f_Obj
values it has just computed (now, up, down) it also tries the bottom of the parabola
through them (:class:`~mmagents.agents.policies.stepped.SteppedPolicy`).
"""

from __future__ import annotations

from mmagents.agents.policies.stepped import SteppedPolicy
from mmagents.agents.policies.streak import Streak


class AdaptiveStep(Streak, SteppedPolicy):
    """A step that grows on a streak and shrinks on failure.

    Args:
        step: the first step [rad or m].
        minimum: the smallest step; below it the agent refuses.
        maximum: the largest step.
        grow: factor applied after an accepted move in the same direction as the last one.
        shrink_by: factor applied when no move at the current step improves f_Obj.
    """

    interpolate = True

    def __init__(
        self, step: float, minimum: float, maximum: float, grow: float = 2.0, shrink_by: float = 0.5
    ) -> None:
        super().__init__()
        self.step = self._first = step
        self.minimum = minimum
        self.maximum = maximum
        self.grow = grow
        self.shrink_by = shrink_by

    def reset(self) -> None:
        """Back to the first step, with no streak."""
        super().reset()
        self.step = self._first

    def shrink(self) -> bool:
        """Halve the step (by default), down to the minimum."""
        if self.step <= self.minimum:
            return False
        self.step = max(self.minimum, self.step * self.shrink_by)
        return True

    def accepted(self, direction: int) -> None:
        """Grow the step on a second accepted move in the same direction."""
        if self._count(direction):
            self.step = min(self.maximum, self.step * self.grow)
