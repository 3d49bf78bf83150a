"""Breakdowns: the agents declared broken for a solve, which never move (the paper's §3.2)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from mmagents.foundation.errors import InvalidInput, JointNotFound
from mmagents.robot.robot import Robot

#: The name by which a breakdown names the mobile base.
BASE = "base"

#: The paper's three breakdown cases: none, joints 3 and 4 of the arm, the mobile base.
BREAKDOWN_PRESETS: dict[str, tuple[str | int, ...]] = {
    "none": (),
    "joints_3_4": (3, 4),
    BASE: (BASE,),
}


@dataclass(frozen=True)
class Breakdown:
    """Which agents are broken: their joints (by name) and whether the base is."""

    joints: frozenset[str] = frozenset()
    base: bool = False

    @classmethod
    def parse(cls, robot: Robot, broken: Breakdown | Iterable[str | int] | str | None) -> Breakdown:
        """Resolve joint names, 1-based joint indices, "base", or a preset name.

        A :class:`Breakdown` is taken as it is.

        Raises:
            JointNotFound: an item names no actuated joint of the robot.
            InvalidInput: "base" is given for a robot without a planar base.
        """
        if broken is None:
            return cls()
        if isinstance(broken, Breakdown):
            return broken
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
