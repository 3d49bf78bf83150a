"""The paper's policy: the same footstep every round."""

from __future__ import annotations

from mmagents.agents.policies.stepped import SteppedPolicy


class FixedStep(SteppedPolicy):
    """A fixed footstep [rad or m]: MoveUp/MoveDown (or the base's four moves) by it."""

    def __init__(self, step: float) -> None:
        self.step = step

    def shrink(self) -> bool:
        """A fixed step never shrinks."""
        return False

    def accepted(self, direction: int) -> None:
        """A fixed step ignores what happens."""

    def reset(self) -> None:
        """A fixed step has nothing to forget."""
