"""Fuzzy footsteps: the adaptive policy, its step factors from a small fuzzy rule base."""

from __future__ import annotations

from mmagents.agents.policies.adaptive import AdaptiveStep


def _ramp(value: float, zero: float, one: float) -> float:
    """Membership rising from 0 at ``zero`` to 1 at ``one`` (clipped)."""
    return min(1.0, max(0.0, (value - zero) / (one - zero)))


class FuzzyStep(AdaptiveStep):
    """Adaptive footsteps whose step factor comes from a small fuzzy rule base.

    The paper's suggestion for tuning footsteps (its §4). Two inputs, each agent's own:
    the streak (accepted moves in a row the same way) and the misses (tries in a row without
    improvement). Zero-order Sugeno rules, the factor the weighted mean of:

    - streak long and misses few: step x3;
    - streak short and misses few: step x1;
    - misses some: step x0.5;
    - misses many: step x0.2.
    """

    def __init__(self, step: float, minimum: float, maximum: float) -> None:
        super().__init__(step, minimum, maximum)
        self._misses = 0

    def reset(self) -> None:
        """Back to the first step, with no streak and no misses."""
        super().reset()
        self._misses = 0

    def factor(self, streak: int, misses: int) -> float:
        """The step factor the rules give for ``streak`` and ``misses``."""
        long_streak = _ramp(streak, 0.0, 3.0)
        few, many = 1.0 - _ramp(misses, 0.0, 2.0), _ramp(misses, 1.0, 3.0)
        some = max(0.0, 1.0 - abs(misses - 1.0))
        rules = (
            (min(long_streak, few), 3.0),
            (min(1.0 - long_streak, few), 1.0),
            (some, 0.5),
            (many, 0.2),
        )
        weight = sum(w for w, _ in rules)
        return sum(w * out for w, out in rules) / weight if weight else 1.0

    def shrink(self) -> bool:
        """Shrink by the rules' factor for one more miss, down to the minimum."""
        if self.step <= self.minimum:
            return False
        self._misses += 1
        self.step = max(self.minimum, self.step * min(0.9, self.factor(0, self._misses)))
        return True

    def accepted(self, direction: int) -> None:
        """Grow (or keep) the step by the rules' factor for the streak so far."""
        self._count(direction)
        self._misses = 0
        self.step = min(self.maximum, self.step * self.factor(self._streak, 0))
