"""The Joint agent (the paper's §2.2.1): MoveUp or MoveDown one joint by its footstep."""

from __future__ import annotations

from mmagents.agents.bus import Bus
from mmagents.agents.control import ControlAgent, Target, Vector
from mmagents.agents.policy import ExactStep, StepPolicy, parabola_vertex
from mmagents.agents.protocol import Proposal
from mmagents.agents.sweep import MIN_GAIN, rotate, slide_to, turn_to
from mmagents.robot.joints import JointInfo, State
from mmagents.robot.kinematics import Kinematics, set_joint

UP, DOWN = "MoveUp", "MoveDown"


class JointAgent(ControlAgent):
    """Drives one actuated joint.

    Args:
        joint: the joint it drives.
        index: the joint's place in the state's joint values (0-based).
        footstep: its Joint footstep policy, in [rad] ([m] for a prismatic joint).
        kinematics: its own DKM evaluator.
        bus: where its messages go.
    """

    def __init__(
        self, joint: JointInfo, index: int, footstep: StepPolicy, kinematics: Kinematics, bus: Bus
    ) -> None:
        super().__init__(joint.name, kinematics, bus)
        self.joint = joint
        self.index = index
        self.footstep = footstep
        self._continuous = joint.kind == "continuous"

    @property
    def exact(self) -> bool:
        """Whether its footstep is the exact policy."""
        return self.footstep.exact

    def shrink(self) -> bool:
        """Shrink the footstep after a miss; False when it cannot."""
        return self.footstep.shrink()

    def _try(self, state: State, q: Vector, f_obj: float, target: Target) -> Proposal | None:
        """MoveUp then MoveDown by the footstep; the better if it lowers f_Obj in limits.

        On a tie between the two, MoveUp is kept.
        """
        joint, step = self.joint, self.footstep.step
        value = state.joints[self.index]
        best_move, best_value, best_distance = "", value, f_obj
        seen = {}
        for move, candidate in ((UP, value + step), (DOWN, value - step)):
            if not joint.lower <= candidate <= joint.upper:
                continue
            set_joint(q, joint.idx_q, self._continuous, candidate)
            distance = seen[move] = self._kinematics.distance(q, target)
            if distance < best_distance:
                best_move, best_value, best_distance = move, candidate, distance
        if self.footstep.interpolate and len(seen) == 2:
            offset = parabola_vertex(step, f_obj, seen[UP], seen[DOWN], self.footstep.relaxation)
            candidate = value + offset if offset else value
            if offset and joint.lower <= candidate <= joint.upper:
                set_joint(q, joint.idx_q, self._continuous, candidate)
                distance = self._kinematics.distance(q, target)
                if distance < best_distance:
                    best_move = UP if offset > 0 else DOWN
                    best_value, best_distance = candidate, distance
        set_joint(q, joint.idx_q, self._continuous, best_value)
        if not best_move:
            return None
        return Proposal(
            self.name, best_move, best_distance, state.with_joint(self.index, best_value)
        )

    def _nearest(self, state: State, q: Vector, f_obj: float, target: Target) -> Proposal | None:
        """The move to the point of the effector's sweep nearest the target (exact policy).

        When that point lies at or past a limit, only part of the way there (the policy's
        ``to_limit``); reached past by the policy's relaxation when that still lowers f_Obj;
        always within limits.
        """
        joint, policy = self.joint, self.footstep
        assert isinstance(policy, ExactStep)
        value = state.joints[self.index]
        rows, origin, effector = self._kinematics.joint_frame(q, joint.joint_id)
        axis = rotate(rows, joint.axis)
        lower, upper = joint.lower - value, joint.upper - value
        if joint.kind == "prismatic":
            offset = slide_to(axis, effector, target, lower, upper)
        else:
            offset = turn_to(axis, origin, effector, target, lower, upper)
        partial = offset
        if offset == lower or offset == upper:  # the minimum is at or past a limit
            partial = offset * policy.to_limit
        # The longer move first, then the plain one, then (past the sweep's farthest point a
        # part of the way can be worse than staying) the whole way to the limit.
        for move_by in dict.fromkeys((policy.relaxation * partial, partial, offset)):
            candidate = min(max(value + move_by, joint.lower), joint.upper)
            if candidate == value:
                return None
            set_joint(q, joint.idx_q, self._continuous, candidate)
            distance = self._kinematics.distance(q, target)
            if distance < f_obj * (1.0 - MIN_GAIN):
                policy.step = abs(candidate - value)
                move = UP if candidate > value else DOWN
                return Proposal(self.name, move, distance, state.with_joint(self.index, candidate))
        return None

    def accepted(self, proposal: Proposal) -> None:
        """Tell the footstep policy which way the accepted move went."""
        self.footstep.accepted(1 if proposal.move == UP else -1)
