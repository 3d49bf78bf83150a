"""Footsteps: the size of each agent's virtual moves, and the policy that sizes them."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from mmagents.agents.policies import POLICIES
from mmagents.foundation.errors import InvalidInput


@dataclass(frozen=True)
class Footsteps:
    """The paper's {Joint, Base translation, Base rotation} footstep combination.

    Attributes:
        joint: Joint footstep [deg] for revolute and continuous joints.
        translation: Base translation footstep [mm].
        rotation: Base rotation footstep [deg].
        prismatic: footstep of prismatic joints [mm]; default the same number as ``joint``.
        per_agent: overrides by agent name (a joint's name, or "base" for the translation),
            in that agent's unit ([deg] or [mm]).
        policy: "fixed" (the paper's), "adaptive", "fuzzy" or "exact". Adaptive: each agent starts
            from these steps, doubles its step after two accepted moves in a row in the same
            direction and halves it when no move improves, between ``minimum`` and
            ``maximum`` times the starting step (angles capped at 45 deg). Fuzzy: the same,
            with the factors from fuzzy rules (``FuzzyStep``).
            Exact: no footstep at all; each agent moves its coordinate straight to the
            minimum of f_Obj along it, which it computes from its own DKM
            (``ExactStep``); the step values are ignored.
        minimum: the adaptive policy's smallest step, as a fraction of the starting step.
        maximum: the adaptive policy's largest step, as a multiple of the starting step.
    """

    joint: float = 1.0
    translation: float = 5.0
    rotation: float = 1.0
    prismatic: float | None = None
    per_agent: Mapping[str, float] = field(default_factory=dict)
    policy: str = "fixed"
    minimum: float = 1e-5
    maximum: float = 100.0

    def __post_init__(self) -> None:
        values = {"joint": self.joint, "translation": self.translation, "rotation": self.rotation}
        if self.prismatic is not None:
            values["prismatic"] = self.prismatic
        values.update({f"per_agent.{k}": v for k, v in self.per_agent.items()})
        for name, value in values.items():
            if not (
                isinstance(value, int | float)
                and not isinstance(value, bool)
                and math.isfinite(value)
                and value > 0
            ):
                what = f"footstep of {name[10:]}" if "." in name else f"{name} footstep"
                raise InvalidInput(what, value, "a finite number > 0", field=f"footsteps.{name}")
        if self.policy not in POLICIES:
            raise InvalidInput(
                "footstep policy",
                self.policy,
                f"one of: {', '.join(POLICIES)}",
                field="footsteps.policy",
            )
        if not 0 < self.minimum <= 1 <= self.maximum < math.inf:
            raise InvalidInput(
                "adaptive bounds",
                (self.minimum, self.maximum),
                "0 < minimum <= 1 <= maximum",
                field="footsteps.minimum",
            )

    @classmethod
    def adaptive(
        cls, joint: float = 1.0, translation: float = 5.0, rotation: float = 1.0
    ) -> Footsteps:
        """Adaptive footsteps starting from the paper's {1, 5, 1} (or the given steps)."""
        return cls(joint, translation, rotation, policy="adaptive")

    @classmethod
    def of(cls, combination: Iterable[float]) -> Footsteps:
        """From a (joint [deg], translation [mm], rotation [deg]) triple, e.g. (1, 5, 1)."""
        values = tuple(combination)
        if len(values) != 3:
            raise InvalidInput(
                "footsteps", values, "3 values: joint [deg], translation [mm], rotation [deg]"
            )
        return cls(*values)

    def label(self) -> str:
        """The paper's notation, e.g. "{1, 5, 1}"."""
        return (
            "{" + ", ".join(f"{v:g}" for v in (self.joint, self.translation, self.rotation)) + "}"
        )


#: The paper's chosen combination (its §3.2.4).
PAPER_FOOTSTEPS = Footsteps(1.0, 5.0, 1.0)
