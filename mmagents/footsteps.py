"""Footsteps (the size of each agent's virtual moves) and breakdowns (agents that never move)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from mmagents.errors import InvalidInput, JointNotFound
from mmagents.robot import Robot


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
            with the factors from fuzzy rules (:class:`mmagents.agents.policy.FuzzyStep`).
            Exact: no footstep at all; each agent moves its coordinate straight to the
            minimum of f_Obj along it, which it computes from its own DKM
            (:class:`mmagents.agents.policy.ExactStep`); the step values are ignored.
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
        values.update({f"footstep of {k}": v for k, v in self.per_agent.items()})
        for what, value in values.items():
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidInput(f"{what} footstep", value, "a finite number > 0")
        if self.policy not in POLICIES:
            raise InvalidInput("footstep policy", self.policy, f"one of: {', '.join(POLICIES)}")
        if not 0 < self.minimum <= 1 <= self.maximum < math.inf:
            raise InvalidInput(
                "adaptive bounds", (self.minimum, self.maximum), "0 < minimum <= 1 <= maximum"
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


#: Footstep policies by name.
POLICIES = ("fixed", "adaptive", "fuzzy", "exact")

#: The paper's chosen combination (its §3.2.4).
PAPER_FOOTSTEPS = Footsteps(1.0, 5.0, 1.0)

BASE = "base"

#: The paper's three breakdown cases: none, joints 3 and 4 of the arm, the mobile base.
BREAKDOWN_PRESETS: dict[str, tuple[str | int, ...]] = {
    "none": (),
    "joints_3_4": (3, 4),
    "base": (BASE,),
}


@dataclass(frozen=True)
class Breakdown:
    """Which agents are broken: their joints (by name) and whether the base is."""

    joints: frozenset[str] = frozenset()
    base: bool = False

    @classmethod
    def parse(cls, robot: Robot, broken: Iterable[str | int] | str | None) -> Breakdown:
        """Resolve joint names, 1-based joint indices, "base", or a preset name.

        Raises:
            JointNotFound: an item names no actuated joint of the robot.
            InvalidInput: "base" is given for a robot without a planar base.
        """
        if broken is None:
            return cls()
        if isinstance(broken, str):
            items: tuple[str | int, ...] = BREAKDOWN_PRESETS.get(broken, (broken,))
        else:
            items = tuple(broken)
        names = robot.joint_names
        joints: set[str] = set()
        base = False
        for item in items:
            text = str(item).strip()
            if text == BASE:
                if robot.base is None:
                    raise InvalidInput(
                        "broken", text, f"joint names or indices: {robot.name} has no base"
                    )
                base = True
            elif text in names:
                joints.add(text)
            elif text.isdigit() and 1 <= int(text) <= len(names):
                joints.add(names[int(text) - 1])
            else:
                raise JointNotFound(text, robot.name, names)
        return cls(frozenset(joints), base)
