"""The Joint agent (the paper's §2.2.1): MoveUp or MoveDown one joint by its footstep."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from mmagents.agents.control import ControlAgent
from mmagents.bus import Bus
from mmagents.joints import JointInfo
from mmagents.kinematics import Kinematics, set_joint
from mmagents.protocol import Proposal
from mmagents.state import State


class JointAgent(ControlAgent):
    """Drives one actuated joint.

    Args:
        joint: the joint it drives.
        index: the joint's place in the state's joint values (0-based).
        footstep: the Joint footstep [rad], or [m] for a prismatic joint.
        kinematics: its own DKM evaluator.
        bus: where its messages go.
    """

    def __init__(
        self, joint: JointInfo, index: int, footstep: float, kinematics: Kinematics, bus: Bus
    ) -> None:
        super().__init__(joint.name, kinematics, bus)
        self.joint = joint
        self.index = index
        self.footstep = footstep
        self._continuous = joint.kind == "continuous"

    def best_move(
        self, state: State, q: NDArray[np.float64], f_obj: float, target: tuple[float, float, float]
    ) -> Proposal | None:
        """Try MoveUp then MoveDown; keep the better if it lowers f_Obj and stays in limits.

        On a tie between the two, MoveUp is kept.
        """
        joint = self.joint
        value = state.joints[self.index]
        q = q.copy()
        best_move, best_value, best_distance = "", value, f_obj
        for move, candidate in (
            ("MoveUp", value + self.footstep),
            ("MoveDown", value - self.footstep),
        ):
            if not joint.lower <= candidate <= joint.upper:
                continue
            set_joint(q, joint.idx_q, self._continuous, candidate)
            distance = self._kinematics.distance(q, target)
            if distance < best_distance:
                best_move, best_value, best_distance = move, candidate, distance
        if not best_move:
            return None
        set_joint(q, joint.idx_q, self._continuous, best_value)
        q.flags.writeable = False
        return Proposal(
            self.name, best_move, best_distance, state.with_joint(self.index, best_value), q
        )
