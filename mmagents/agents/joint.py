"""The Joint agent (the paper's §2.2.1): MoveUp or MoveDown one joint by its footstep."""

from __future__ import annotations

from mmagents.agents.control import Columns, ControlAgent, Offset
from mmagents.agents.policy import ExactStep, StepPolicy, parabola_vertex
from mmagents.agents.protocol import Proposal, new
from mmagents.agents.sweep import MIN_GAIN, bend, slid, slide_to, turn_to, turned
from mmagents.robot.joints import JointInfo, State
from mmagents.robot.kinematics import Kinematics

UP, DOWN = "MoveUp", "MoveDown"
Vector3 = tuple[float, float, float]


class JointAgent(ControlAgent):
    """Drives one actuated joint.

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
        self.exact = footstep.exact
        self._prismatic = joint.kind == "prismatic"
        self._column = joint.idx_v
        self._limits = (joint.lower, joint.upper)

    def shrink(self) -> bool:
        """Shrink the footstep after a miss; False when it cannot."""
        return self.footstep.shrink()

    def _try(self, state: State, f_obj: float, offset: Offset, columns: Columns) -> Proposal | None:
        """MoveUp then MoveDown by the footstep; the better if it lowers f_Obj in limits.

        On a tie between the two, MoveUp is kept.
        """
        joint, step = self.joint, self.footstep.step
        value = state.joints[self.index]
        velocity, bent = self._sweep(columns)
        best_move, best_value, best_distance = "", value, f_obj
        seen = {}
        for move, candidate in ((UP, value + step), (DOWN, value - step)):
            if not joint.lower <= candidate <= joint.upper:
                continue
            distance = seen[move] = _after(offset, velocity, bent, candidate - value)
            if distance < best_distance:
                best_move, best_value, best_distance = move, candidate, distance
        if self.footstep.interpolate and len(seen) == 2:
            vertex = parabola_vertex(step, f_obj, seen[UP], seen[DOWN], self.footstep.relaxation)
            candidate = value + vertex if vertex else value
            if vertex and joint.lower <= candidate <= joint.upper:
                distance = _after(offset, velocity, bent, candidate - value)
                if distance < best_distance:
                    best_move = UP if vertex > 0 else DOWN
                    best_value, best_distance = candidate, distance
        if not best_move:
            return None
        return Proposal(
            self.name, best_move, best_distance, state.with_joint(self.index, best_value)
        )

    def _nearest(
        self, state: State, f_obj: float, offset: Offset, columns: Columns
    ) -> Proposal | None:
        """The move to the point of the effector's sweep nearest the target (exact policy).

        When that point lies at or past a limit, only part of the way there (the policy's
        ``to_limit``); reached past by the policy's relaxation when that still lowers f_Obj;
        always within limits.
        """
        policy = self.footstep
        assert isinstance(policy, ExactStep)
        value = state.joints[self.index]
        lowest, highest = self._limits
        lower, upper = lowest - value, highest - value
        velocity, bent = self._sweep(columns)
        if bent is None:
            move_to = slide_to(offset, velocity, lower, upper)
        else:
            move_to = turn_to(offset, velocity, bent, lower, upper)
        if not move_to:
            return None
        partial = move_to
        if move_to == lower or move_to == upper:  # the minimum is at or past a limit
            partial = move_to * policy.to_limit
        # The longer move first, then the plain one, then (past the sweep's farthest point a
        # part of the way can be worse than staying) the whole way to the limit.
        enough = f_obj * (1.0 - MIN_GAIN)
        for move_by in dict.fromkeys((policy.relaxation * partial, partial, move_to)):
            candidate = min(max(value + move_by, lowest), highest)
            if candidate == value:
                return None
            distance = _after(offset, velocity, bent, candidate - value)
            if distance < enough:
                policy.step = abs(candidate - value)
                move = UP if candidate > value else DOWN
                moved = state.with_joint(self.index, candidate)
                return new(Proposal, (self.name, move, distance, moved))
        return None

    def _sweep(self, columns: Columns) -> tuple[Vector3, Vector3 | None]:
        """The joint's column: the effector's velocity per unit move, and for a turn its bend."""
        v0, v1, v2, a0, a1, a2 = columns[self._column]
        velocity = (v0, v1, v2)
        return velocity, None if self._prismatic else bend((a0, a1, a2), velocity)

    def reset(self) -> None:
        """Forget the last solve, footstep included."""
        super().reset()
        self.footstep.reset()

    def accepted(self, proposal: Proposal) -> None:
        """Tell the footstep policy which way the accepted move went."""
        self.footstep.accepted(1 if proposal.move == UP else -1)


def _after(offset: Offset, velocity: Vector3, bent: Vector3 | None, by: float) -> float:
    """f_Obj [m] after moving the joint by ``by`` [rad, or m when ``bent`` is None]."""
    return slid(offset, velocity, by) if bent is None else turned(offset, velocity, bent, by)
