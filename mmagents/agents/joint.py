"""The Joint agent (the paper's §2.2.1): MoveUp or MoveDown one joint by its footstep."""

from __future__ import annotations

from mmagents.agents.control import ControlAgent, Target
from mmagents.agents.moves import DOWN, UP
from mmagents.agents.policies.policy import JointSweep, StepPolicy
from mmagents.agents.protocol import Proposal, unchecked
from mmagents.robot.joints import JointInfo, State
from mmagents.robot.kinematics import Kinematics, Snapshot

__all__ = ["DOWN", "UP", "JointAgent"]


class JointAgent(ControlAgent):
    """Drives one actuated joint; its footstep policy chooses each move.

    Args:
        joint: the joint it drives.
        index: the joint's place in the state's joint values (0-based).
        footstep: its Joint footstep policy, in [rad] ([m] for a prismatic joint).
        kinematics: its own DKM evaluator.
    """

    def __init__(
        self, joint: JointInfo, index: int, footstep: StepPolicy, kinematics: Kinematics
    ) -> None:
        super().__init__(joint.name, kinematics)
        self.joint = joint
        self.index = index
        self.footstep = footstep
        self._prismatic = joint.kind == "prismatic"
        self._column = joint.idx_v
        self._limits = (joint.lower, joint.upper)

    def best_move(
        self, state: State, f_obj: float, target: Target, snapshot: Snapshot
    ) -> Proposal | None:
        """The move the footstep policy finds on the joint's sweep, if it lowers ``f_obj``.

        The sweep: the effector's velocity per unit move of the joint (its Jacobian column)
        and, for a turn, its bend (:mod:`mmagents.agents.sweep`).
        """
        p = snapshot.effector
        offset = (p[0] - target[0], p[1] - target[1], p[2] - target[2])
        v0, v1, v2, a0, a1, a2 = snapshot.columns[self._column]
        velocity = (v0, v1, v2)
        # For a turn, axis x velocity (:func:`~mmagents.agents.sweep.bend`), written out.
        bent = (
            None if self._prismatic else (a1 * v2 - a2 * v1, a2 * v0 - a0 * v2, a0 * v1 - a1 * v0)
        )
        lower, upper = self._limits
        alignment = snapshot.alignment
        twist = None if alignment is None else alignment.about((a0, a1, a2))
        sweep = unchecked(
            JointSweep, (state.joints[self.index], lower, upper, offset, velocity, bent, twist)
        )
        move = self.footstep.joint_move(sweep, f_obj)
        if move is None:
            return None
        name, value, after = move  # after: f_Obj after the move
        return unchecked(Proposal, (self.name, name, after, state.with_joint(self.index, value)))

    def cut(self, state: State, moved: State, fraction: float) -> State:
        """The joint ``fraction`` of the way to its moved value (a straight line in it)."""
        start = state.joints[self.index]
        return state.with_joint(self.index, start + fraction * (moved.joints[self.index] - start))

    def reset(self) -> None:
        """Forget the last solve, footstep included."""
        super().reset()
        self.footstep.reset()

    def accepted(self, proposal: Proposal) -> None:
        """Tell the footstep policy which way the accepted move went."""
        self.footstep.accepted(1 if proposal.move == UP else -1)
