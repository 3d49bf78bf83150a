"""The Mobile base agent (the paper's §2.2.2 and Table 1): four elementary base moves."""

from __future__ import annotations

import math
from math import cos, sin

from mmagents.agents.bus import Bus
from mmagents.agents.control import Columns, ControlAgent, Offset
from mmagents.agents.policy import StepPolicy, parabola_vertex
from mmagents.agents.protocol import Proposal
from mmagents.agents.sweep import MIN_GAIN, bend, slid, slide_to, turn_to, turned
from mmagents.robot.joints import BaseInfo, State
from mmagents.robot.kinematics import Kinematics

#: The agent's name on the bus.
BASE_AGENT = "base"
FORWARD, BACKWARD, RIGHT, LEFT = "MoveForward", "MoveBackward", "TurnRight", "TurnLeft"


class MobileBaseAgent(ControlAgent):
    """Drives a differential-drive base: forward/backward along its heading, turn in place.

    Args:
        base: the planar joint it drives.
        translation: Base translation footstep policy [m].
        rotation: Base rotation footstep policy [rad]; TurnLeft is counter-clockwise seen
            from above.
        kinematics: its own DKM evaluator.
        bus: where its messages go.
    """

    def __init__(
        self,
        base: BaseInfo,
        translation: StepPolicy,
        rotation: StepPolicy,
        kinematics: Kinematics,
        bus: Bus,
    ) -> None:
        super().__init__(BASE_AGENT, kinematics, bus)
        self.base = base
        self._drive, self._turn = base.idx_v, base.idx_v + 2  # (drive, slide, turn) columns
        self.translation = translation
        self.rotation = rotation
        self.exact = translation.exact

    def shrink(self) -> bool:
        """Shrink both footsteps after a miss; False when neither can."""
        shrunk_translation = self.translation.shrink()
        return self.rotation.shrink() or shrunk_translation

    def _sweeps(
        self, columns: Columns
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]:
        """How the effector moves: per metre driven, and per radian turned with its bend."""
        drive = columns[self._drive]
        t0, t1, t2, a0, a1, a2 = columns[self._turn]
        turn = (t0, t1, t2)
        return (drive[0], drive[1], drive[2]), turn, bend((a0, a1, a2), turn)

    def _try(self, state: State, f_obj: float, offset: Offset, columns: Columns) -> Proposal | None:
        """MoveForward, MoveBackward, TurnRight, TurnLeft: the best improving one.

        On ties the earlier move in that order is kept.
        """
        assert state.base is not None  # a base agent is only spawned for a robot with a base
        x, y, theta = state.base
        step = self.translation.step
        turn = self.rotation.step
        heading, turning, bent = self._sweeps(columns)
        step_x, step_y = step * math.cos(theta), step * math.sin(theta)
        candidates = (
            (FORWARD, (x + step_x, y + step_y, theta), slid(offset, heading, step)),
            (BACKWARD, (x - step_x, y - step_y, theta), slid(offset, heading, -step)),
            (RIGHT, (x, y, theta - turn), turned(offset, turning, bent, -turn)),
            (LEFT, (x, y, theta + turn), turned(offset, turning, bent, turn)),
        )
        best: tuple[str, tuple[float, float, float]] | None = None
        best_distance = f_obj
        for move, base, distance in candidates:
            if distance < best_distance:
                best, best_distance = (move, base), distance
        seen = [distance for _, _, distance in candidates]
        for policy, up, down in (
            (self.translation, seen[0], seen[1]),
            (self.rotation, seen[3], seen[2]),
        ):
            if not policy.interpolate:
                continue
            vertex = parabola_vertex(policy.step, f_obj, up, down, policy.relaxation)
            if not vertex:
                continue
            if policy is self.translation:
                move = FORWARD if vertex > 0 else BACKWARD
                base = (x + vertex * math.cos(theta), y + vertex * math.sin(theta), theta)
                distance = slid(offset, heading, vertex)
            else:
                move = LEFT if vertex > 0 else RIGHT
                base = (x, y, theta + vertex)
                distance = turned(offset, turning, bent, vertex)
            if distance < best_distance:
                best, best_distance = (move, base), distance
        if best is None:
            return None
        return Proposal(self.name, best[0], best_distance, state.with_base(best[1]))

    def _nearest(
        self, state: State, f_obj: float, offset: Offset, columns: Columns
    ) -> Proposal | None:
        """The better exact move, driving or turning, if it lowers f_Obj (exact policy).

        Driving slides the effector along the heading, to the point of that line nearest the
        target; turning swings it about the base's vertical axis, to the nearest point of
        that circle. Each reached past by its policy's relaxation when that still lowers
        f_Obj, else exactly.
        """
        assert state.base is not None
        x, y, theta = state.base
        heading, turning, bent = self._sweeps(columns)
        drive = slide_to(offset, heading, -math.inf, math.inf)
        turn = turn_to(offset, turning, bent, -math.pi, math.pi)
        relaxed = (self.translation.relaxation, self.rotation.relaxation)
        enough = f_obj * (1.0 - MIN_GAIN)
        for drive_by, turn_by in dict.fromkeys((relaxed, (1.0, 1.0))):
            best: Proposal | None = None
            best_distance, best_size = enough, 0.0
            d, t = drive * drive_by, turn * turn_by
            if d:
                distance = slid(offset, heading, d)
                if distance < best_distance:
                    moved = (x + d * cos(theta), y + d * sin(theta), theta)
                    move = FORWARD if d > 0 else BACKWARD
                    best = Proposal(self.name, move, distance, state.with_base(moved))
                    best_distance, best_size = distance, abs(d)
            if t:
                distance = turned(offset, turning, bent, t)
                if distance < best_distance:
                    move = LEFT if t > 0 else RIGHT
                    best = Proposal(self.name, move, distance, state.with_base((x, y, theta + t)))
                    best_distance, best_size = distance, abs(t)
            if best is not None:
                driving = best.move in (FORWARD, BACKWARD)
                (self.translation if driving else self.rotation).step = best_size
                return best
        return None

    def reset(self) -> None:
        """Forget the last solve, both footsteps included."""
        super().reset()
        self.translation.reset()
        self.rotation.reset()

    def accepted(self, proposal: Proposal) -> None:
        """Tell the translation or rotation policy which way the accepted move went."""
        if proposal.move in (FORWARD, BACKWARD):
            self.translation.accepted(1 if proposal.move == FORWARD else -1)
        else:
            self.rotation.accepted(1 if proposal.move == LEFT else -1)
