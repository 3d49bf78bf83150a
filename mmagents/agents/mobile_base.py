"""The Mobile base agent (the paper's §2.2.2 and Table 1): four elementary base moves."""

from __future__ import annotations

import math
from math import cos, sin

from mmagents.agents.control import Columns, ControlAgent, Offset
from mmagents.agents.policy import StepPolicy, parabola_vertex
from mmagents.agents.protocol import Proposal
from mmagents.agents.sweep import MIN_GAIN, MIN_LEVER, bend, slid, slide_to, turn_to, turned
from mmagents.robot.joints import BaseInfo, State
from mmagents.robot.kinematics import Kinematics

#: The agent's name on the bus.
BASE_AGENT = "base"
FORWARD, BACKWARD, RIGHT, LEFT = "MoveForward", "MoveBackward", "TurnRight", "TurnLeft"
#: Exact footsteps' third move: both wheels at once, along an arc (never sideways).
ARC_LEFT, ARC_RIGHT = "ArcLeft", "ArcRight"
#: How far from vertical a base's turning axis may be for arcs to be tried [rad-ish].
VERTICAL = 1e-9


class MobileBaseAgent(ControlAgent):
    """Drives a differential-drive base: forward/backward along its heading, turn in place.

    Args:
        base: the planar joint it drives.
        translation: Base translation footstep policy [m].
        rotation: Base rotation footstep policy [rad]; TurnLeft is counter-clockwise seen
            from above.
        kinematics: its own DKM evaluator.
    """

    def __init__(
        self,
        base: BaseInfo,
        translation: StepPolicy,
        rotation: StepPolicy,
        kinematics: Kinematics,
    ) -> None:
        super().__init__(BASE_AGENT, kinematics)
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
        """The best exact move, driving, turning or along an arc, if it lowers f_Obj.

        Driving slides the effector along the heading, to the point of that line nearest the
        target; turning swings it about the base's vertical axis, to the nearest point of
        that circle; each reached past by its policy's relaxation when that still lowers
        f_Obj, else exactly. An arc (:meth:`_arc`) turns the base about a point of its own
        lateral axis, as a differential drive does with its wheels at different speeds, and
        brings the effector right above or below the target in one move.
        """
        assert state.base is not None
        x, y, theta = state.base
        heading, turning, bent = self._sweeps(columns)
        drive = slide_to(offset, heading, -math.inf, math.inf)
        turn = turn_to(offset, turning, bent, -math.pi, math.pi)
        arc = self._arc(state, offset, columns)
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
            if arc is not None and arc[0] < best_distance:
                distance, moved, angle = arc
                move = ARC_LEFT if angle > 0 else ARC_RIGHT
                best = Proposal(self.name, move, distance, state.with_base(moved))
                best_distance, best_size = distance, abs(angle)
            if best is not None:
                driving = best.move in (FORWARD, BACKWARD)
                (self.translation if driving else self.rotation).step = best_size
                return best
        return None

    def _arc(
        self, state: State, offset: Offset, columns: Columns
    ) -> tuple[float, tuple[float, float, float], float] | None:
        """The arc that puts the effector right above or below the target, if there is one.

        A differential drive turning about a point ``c`` of its lateral axis (the wheels'
        axle line) carries the effector along a circle about ``c``; the ``c`` equidistant
        from the effector and the target (seen from above) takes it onto the target's
        vertical. From the snapshot: the turn column ``ez x (p - o)`` gives the effector's
        lever ``p - o`` from the base origin, the drive column the heading.

        Returns:
            f_Obj after the arc [m], the base after it (x, y, theta), and the turn [rad];
            None when the base's turning axis is not vertical, or the target lies dead
            sideways (no such ``c``).
        """
        assert state.base is not None
        x, y, theta = state.base
        h0, h1 = columns[self._drive][0], columns[self._drive][1]
        v0, v1, _, a0, a1, a2 = columns[self._turn]
        if abs(a0) > VERTICAL or abs(a1) > VERTICAL or abs(a2 - 1.0) > VERTICAL:
            return None
        if abs(h0 - cos(theta)) > VERTICAL or abs(h1 - sin(theta)) > VERTICAL:
            return None  # a planar joint placed askew: its coordinates are not the world's
        lateral = (-h1, h0)
        ax, ay = v1, -v0  # the effector's lever from the base origin, seen from above
        ex, ey, ez = offset
        bx, by = ax - ex, ay - ey  # the target's
        across = ex * lateral[0] + ey * lateral[1]
        if abs(across) < MIN_LEVER:
            return None
        s = (ax * ax + ay * ay - bx * bx - by * by) / (2.0 * across)
        cx, cy = s * lateral[0], s * lateral[1]  # the centre, from the base origin
        ux, uy, wx, wy = ax - cx, ay - cy, bx - cx, by - cy
        angle = math.atan2(ux * wy - uy * wx, ux * wx + uy * wy)
        if not angle:
            return None
        c, sn = cos(angle), sin(angle)
        px, py = cx + c * ux - sn * uy, cy + sn * ux + c * uy  # the effector after the arc
        distance = math.hypot(px - bx, py - by, ez)
        ox, oy = cx - (c * cx - sn * cy), cy - (sn * cx + c * cy)  # the base origin after it
        return distance, (x + ox, y + oy, theta + angle), angle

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
            self.rotation.accepted(1 if proposal.move in (LEFT, ARC_LEFT) else -1)
