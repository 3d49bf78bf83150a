"""Footstep policies: how big an agent's next virtual move is.

The paper uses a fixed footstep per agent. Its future work asks for steps tuned on line;
:class:`AdaptiveStep` is that (and :class:`FuzzyStep` its fuzzy-rule variant): each agent
grows its own step after consecutive accepted moves in the same direction and halves it when
no move of its improves f_Obj, within bounds; and from the three f_Obj values it has just
computed (now, up, down) it also tries the bottom of the parabola through them. Only the
agent's own observations drive it; the supervisor computes nothing for the agents.
:class:`ExactStep` goes further: the agent sizes each move from its own DKM, straight to the
minimum of f_Obj along its axis.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

MAX_RELAXATION = 1.9
RELAXATION_GAIN = 0.3
#: :class:`ExactStep`'s over-relaxation: its gain per accepted move in a row the same way and
#: its cap. Chosen by ``benchmarks/tune_exact.py`` (fewest rounds on held-out random
#: targets), not on the paper's tasks.
EXACT_RELAXATION_GAIN = 0.7
EXACT_MAX_RELAXATION = 1.7
#: How far towards a joint limit :class:`ExactStep` goes when its minimum lies at or past
#: the limit (chosen the same way).
EXACT_TO_LIMIT = 0.5


def parabola_vertex(
    step: float, here: float, up: float, down: float, relaxation: float = 1.0
) -> float | None:
    """Offset of the minimum of the parabola through (-step, down), (0, here), (step, up).

    Scaled by ``relaxation`` and limited to four steps; None when the parabola does not open
    upwards.
    """
    curvature = up - 2.0 * here + down
    if curvature <= 0.0:
        return None
    offset = relaxation * step * (down - up) / (2.0 * curvature)
    return max(-4.0 * step, min(4.0 * step, offset))


class StepPolicy(Protocol):
    """What a Control agent asks of its footstep."""

    step: float
    #: Whether the agent moves straight to the minimum along its axis (:class:`ExactStep`).
    exact: bool

    @property
    def relaxation(self) -> float:
        """How far past the parabola's vertex the agent reaches (1 = to the vertex)."""
        ...

    @property
    def interpolate(self) -> bool:
        """Whether the agent also tries the vertex of its parabola.

        The parabola through its three f_Obj values (now, up, down) suggests a move of the
        size its own observations call for.
        """
        ...

    def shrink(self) -> bool:
        """Make the step smaller after trying it without improvement; False if it cannot."""
        ...

    def accepted(self, direction: int) -> None:
        """Learn that a move in ``direction`` (+1 or -1) was accepted."""
        ...

    def reset(self) -> None:
        """Forget everything learnt: back to the policy as it was made, for a new solve."""
        ...


class FixedStep:
    """The paper's policy: the same footstep every round."""

    interpolate = False
    relaxation = 1.0
    exact = False

    def __init__(self, step: float) -> None:
        self.step = step

    def shrink(self) -> bool:
        """A fixed step never shrinks."""
        return False

    def accepted(self, direction: int) -> None:
        """A fixed step ignores what happens."""

    def reset(self) -> None:
        """A fixed step has nothing to forget."""


class _Streak:
    """Counts an agent's accepted moves in a row the same way, and relaxes on that streak.

    Successive over-relaxation: when an agent keeps moving the same way it is crossing a
    long valley one short stride at a time, and reaching past the bottom of its own estimate
    of the minimum shortens the trip. ``relaxation`` is 1 at first, then grows by ``gain``
    per move of the streak, up to ``cap``; a move the other way resets it.
    """

    gain = RELAXATION_GAIN
    cap = MAX_RELAXATION

    def __init__(self) -> None:
        self._last_direction = 0
        self._streak = 0
        #: How far past its estimate of the minimum the agent reaches (1 = to it).
        self.relaxation = min(self.cap, 1.0)

    def reset(self) -> None:
        """Forget the streak."""
        self._last_direction = 0
        self._streak = 0
        self.relaxation = min(self.cap, 1.0)

    def _count(self, direction: int) -> bool:
        """Note an accepted move in ``direction``; True when it continues the streak."""
        same = direction == self._last_direction
        self._streak = self._streak + 1 if same else 0
        self._last_direction = direction
        self.relaxation = min(self.cap, 1.0 + self.gain * self._streak)
        return same


class AdaptiveStep(_Streak):
    """A step that grows on a streak and shrinks on failure.

    Args:
        step: the first step [rad or m].
        minimum: the smallest step; below it the agent refuses.
        maximum: the largest step.
        grow: factor applied after an accepted move in the same direction as the last one.
        shrink_by: factor applied when no move at the current step improves f_Obj.
    """

    interpolate = True
    exact = False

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


class ExactStep(_Streak):
    """Footsteps sized by the agent's own DKM: each move goes to the minimum along its axis.

    Moving one joint sweeps the effector along a circle (a line for a prismatic joint or the
    base's translation), whose point nearest the target has a closed form
    (:mod:`mmagents.agents.sweep`). The agent computes it from one DKM evaluation, within
    its limits, and proposes that move. When its accepted moves keep going the same way it
    is crossing a valley in short strides, and it reaches past the minimum by
    ``relaxation`` (successive over-relaxation, as :class:`AdaptiveStep` does with its
    parabola); if the longer move does not lower f_Obj it proposes the exact one. When the
    minimum lies at or past a joint limit it goes only ``to_limit`` of the way there, as an
    interior-point method steps a fraction of the way to a bound: a joint parked on its
    limit early can hold the others in a local minimum there (seen on Panda, reaching
    behind itself), and repeated moves still close in on the limit if it is the answer.

    Args:
        gain: relaxation added per accepted move in a row the same way; default
            :data:`EXACT_RELAXATION_GAIN`.
        cap: the largest relaxation; default :data:`EXACT_MAX_RELAXATION`.
        to_limit: the fraction of the way to a joint limit; default :data:`EXACT_TO_LIMIT`.

    Attributes:
        step: the size of the agent's last proposed move [rad or m] (0 before the first).
    """

    interpolate = False
    exact = True

    def __init__(
        self, gain: float | None = None, cap: float | None = None, to_limit: float | None = None
    ) -> None:
        super().__init__()
        self.step = 0.0
        self.gain = EXACT_RELAXATION_GAIN if gain is None else gain
        self.cap = EXACT_MAX_RELAXATION if cap is None else cap
        self.to_limit = EXACT_TO_LIMIT if to_limit is None else to_limit
        self.relaxation = min(self.cap, 1.0)

    def shrink(self) -> bool:
        """An exact step has nothing to shrink: at the minimum, no move of its helps."""
        return False

    def accepted(self, direction: int) -> None:
        """Count accepted moves in a row the same way."""
        self._count(direction)

    def reset(self) -> None:
        """No last move, and no streak."""
        super().reset()
        self.step = 0.0


@dataclass(frozen=True)
class PolicyKind:
    """One footstep policy of the registry.

    Attributes:
        name: how users name it (``Footsteps(policy=...)``, ``--footsteps NAME``).
        make: builds one agent's policy from its starting step, smallest and largest step
            [rad or m].
        sized: whether footsteps (J T R) size it; the exact policy sizes every move itself.
        summary: one line for help texts.
    """

    name: str
    make: Callable[[float, float, float], StepPolicy]
    sized: bool
    summary: str


#: Every footstep policy, by name: the one place a new policy is added.
POLICIES: dict[str, PolicyKind] = {
    kind.name: kind
    for kind in (
        PolicyKind(
            "fixed", lambda step, _lo, _hi: FixedStep(step), True, "the paper's fixed steps"
        ),
        PolicyKind(
            "adaptive",
            lambda step, lo, hi: AdaptiveStep(step, lo, hi),
            True,
            "steps grow on a streak and halve on a miss",
        ),
        PolicyKind(
            "fuzzy",
            lambda step, lo, hi: FuzzyStep(step, lo, hi),
            True,
            "adaptive, with the factors from fuzzy rules",
        ),
        PolicyKind(
            "exact",
            lambda _step, _lo, _hi: ExactStep(),
            False,
            "each agent moves to the minimum of f_Obj along its own axis",
        ),
    )
}
