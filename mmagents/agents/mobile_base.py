"""The Mobile base agent (the paper's §2.2.2 and Table 1): four elementary base moves."""

from __future__ import annotations

import math
from math import cos, sin

from mmagents.agents.bus import Bus
from mmagents.agents.control import ControlAgent, Target, Vector
from mmagents.agents.policy import StepPolicy, parabola_vertex
from mmagents.agents.protocol import Proposal
from mmagents.agents.sweep import MIN_GAIN, slide_to, turn_to
from mmagents.robot.joints import State
from mmagents.robot.kinematics import Kinematics, set_base

#: The agent's name on the bus.
BASE_AGENT = "base"
FORWARD, BACKWARD, RIGHT, LEFT = "MoveForward", "MoveBackward", "TurnRight", "TurnLeft"


class MobileBaseAgent(ControlAgent):
    """Drives a differential-drive base: forward/backward along its heading, turn in place.

    Args:
        joint_id: the planar joint's index in the Pinocchio model.
        idx_q: where the planar joint's coordinates start in q.
        translation: Base translation footstep policy [m].
        rotation: Base rotation footstep policy [rad]; TurnLeft is counter-clockwise seen
            from above.
        kinematics: its own DKM evaluator.
        bus: where its messages go.
    """

    def __init__(
        self,
        joint_id: int,
        idx_q: int,
        translation: StepPolicy,
        rotation: StepPolicy,
        kinematics: Kinematics,
        bus: Bus,
    ) -> None:
        super().__init__(BASE_AGENT, kinematics, bus)
        self.joint_id = joint_id
        self.idx_q = idx_q
        self.translation = translation
        self.rotation = rotation

    @property
    def exact(self) -> bool:
        """Whether its footsteps are the exact policy."""
        return self.translation.exact

    def shrink(self) -> bool:
        """Shrink both footsteps after a miss; False when neither can."""
        shrunk_translation = self.translation.shrink()
        return self.rotation.shrink() or shrunk_translation

    def _try(self, state: State, q: Vector, f_obj: float, target: Target) -> Proposal | None:
        """MoveForward, MoveBackward, TurnRight, TurnLeft: the best improving one.

        On ties the earlier move in that order is kept.
        """
        assert state.base is not None  # a base agent is only spawned for a robot with a base
        x, y, theta = state.base
        step = self.translation.step
        turn = self.rotation.step
        step_x, step_y = step * math.cos(theta), step * math.sin(theta)
        candidates = (
            (FORWARD, (x + step_x, y + step_y, theta)),
            (BACKWARD, (x - step_x, y - step_y, theta)),
            (RIGHT, (x, y, theta - turn)),
            (LEFT, (x, y, theta + turn)),
        )
        best: tuple[str, tuple[float, float, float]] | None = None
        best_distance = f_obj
        seen = []
        for move, base in candidates:
            set_base(q, self.idx_q, base)
            distance = self._kinematics.distance(q, target)
            seen.append(distance)
            if distance < best_distance:
                best, best_distance = (move, base), distance
        for policy, up, down in (
            (self.translation, seen[0], seen[1]),
            (self.rotation, seen[3], seen[2]),
        ):
            if not policy.interpolate:
                continue
            offset = parabola_vertex(policy.step, f_obj, up, down, policy.relaxation)
            if not offset:
                continue
            if policy is self.translation:
                move = FORWARD if offset > 0 else BACKWARD
                base = (x + offset * math.cos(theta), y + offset * math.sin(theta), theta)
            else:
                move = LEFT if offset > 0 else RIGHT
                base = (x, y, theta + offset)
            set_base(q, self.idx_q, base)
            distance = self._kinematics.distance(q, target)
            if distance < best_distance:
                best, best_distance = (move, base), distance
        if best is None:
            set_base(q, self.idx_q, state.base)
            return None
        set_base(q, self.idx_q, state.base)
        return Proposal(self.name, best[0], best_distance, state.with_base(best[1]))

    def _nearest(self, state: State, q: Vector, f_obj: float, target: Target) -> Proposal | None:
        """The better exact move, driving or turning, if it lowers f_Obj (exact policy).

        Driving slides the effector along the heading, to the point of that line nearest the
        target; turning swings it about the base's vertical axis, to the nearest point of
        that circle. Each reached past by its policy's relaxation when that still lowers
        f_Obj, else exactly.
        """
        assert state.base is not None
        x, y, theta = state.base
        rows, origin, effector = self._kinematics.joint_frame(q, self.joint_id)
        heading = (rows[0][0], rows[1][0], rows[2][0])  # the base frame's x axis
        vertical = (rows[0][2], rows[1][2], rows[2][2])  # and its z axis, the turning axis
        drive = slide_to(heading, effector, target, -math.inf, math.inf)
        turn = turn_to(vertical, origin, effector, target, -math.pi, math.pi)
        relaxed = (self.translation.relaxation, self.rotation.relaxation)
        for drive_by, turn_by in dict.fromkeys((relaxed, (1.0, 1.0))):
            best: Proposal | None = None
            best_distance, best_size = f_obj * (1.0 - MIN_GAIN), 0.0
            d, t = drive * drive_by, turn * turn_by
            for move, size, base in (
                (
                    FORWARD if d > 0 else BACKWARD,
                    d,
                    (x + d * cos(theta), y + d * sin(theta), theta),
                ),
                (LEFT if t > 0 else RIGHT, t, (x, y, theta + t)),
            ):
                if not size:
                    continue
                set_base(q, self.idx_q, base)
                distance = self._kinematics.distance(q, target)
                if distance < best_distance:
                    best = Proposal(self.name, move, distance, state.with_base(base))
                    best_distance, best_size = distance, abs(size)
            if best is not None:
                driving = best.move in (FORWARD, BACKWARD)
                (self.translation if driving else self.rotation).step = best_size
                return best
        return None

    def accepted(self, proposal: Proposal) -> None:
        """Tell the translation or rotation policy which way the accepted move went."""
        if proposal.move in (FORWARD, BACKWARD):
            self.translation.accepted(1 if proposal.move == FORWARD else -1)
        else:
            self.rotation.accepted(1 if proposal.move == LEFT else -1)
