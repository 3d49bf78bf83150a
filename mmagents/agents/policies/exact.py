"""Exact footsteps: each move goes straight to the minimum of f_Obj along the agent's axis.

Moving one joint sweeps the effector along a circle (a line for a prismatic joint or the
base's translation), whose point nearest the target has a closed form
(:mod:`mmagents.agents.sweep`). The agent computes it from the round's DKM pass, within its
limits, and proposes that move. When its accepted moves keep going the same way it is
crossing a valley in short strides, and it reaches past the minimum by ``relaxation``
(successive over-relaxation, :class:`~mmagents.agents.policies.streak.Streak`); if the
longer move does not lower f_Obj it proposes the exact one. When the minimum lies at or past
a joint limit it goes only ``to_limit`` of the way there, as an interior-point method steps
a fraction of the way to a bound: a joint parked on its limit early can hold the others in
a local minimum there (seen on Panda, reaching behind itself), and repeated moves still
close in on the limit if it is the answer. The base also drives along an arc
(:func:`arc`).
"""

from __future__ import annotations

import math
from math import cos, sin

from mmagents.agents.moves import ARC_LEFT, ARC_RIGHT, BACKWARD, DOWN, FORWARD, LEFT, RIGHT, UP
from mmagents.agents.policies.policy import BaseMove, BaseSweep, JointMove, JointSweep, StepPolicy
from mmagents.agents.policies.streak import Streak
from mmagents.agents.sweep import (
    MIN_GAIN,
    MIN_LEVER,
    moved_by,
    moved_to,
    slid,
    slide_to,
    turn_to,
    turned,
)

#: The over-relaxation's gain per accepted move in a row the same way and its cap. Chosen by
#: ``benchmarks/tune_exact.py`` (fewest rounds on held-out random targets), not on the
#: paper's tasks.
EXACT_RELAXATION_GAIN = 0.7
EXACT_MAX_RELAXATION = 1.7
#: How far towards a joint limit the policy goes when its minimum lies at or past the limit
#: (chosen the same way).
EXACT_TO_LIMIT = 0.5
#: How far from vertical a base's turning axis may be for arcs to be tried [rad-ish].
VERTICAL = 1e-9


class ExactStep(Streak, StepPolicy):
    """Footsteps sized by the agent's own DKM pass: each move to the minimum along its axis.

    Args:
        gain: relaxation added per accepted move in a row the same way; default
            :data:`EXACT_RELAXATION_GAIN`.
        cap: the largest relaxation; default :data:`EXACT_MAX_RELAXATION`.
        to_limit: the fraction of the way to a joint limit; default :data:`EXACT_TO_LIMIT`.

    Attributes:
        step: the size of the agent's last proposed move [rad or m] (0 before the first).
    """

    def __init__(
        self, gain: float | None = None, cap: float | None = None, to_limit: float | None = None
    ) -> None:
        super().__init__()
        self.step = 0.0
        self.gain = EXACT_RELAXATION_GAIN if gain is None else gain
        self.cap = EXACT_MAX_RELAXATION if cap is None else cap
        self.to_limit = EXACT_TO_LIMIT if to_limit is None else to_limit
        self.relaxation = min(self.cap, 1.0)

    def accepted(self, direction: int) -> None:
        """Count accepted moves in a row the same way."""
        self._count(direction)

    def reset(self) -> None:
        """No last move, and no streak."""
        super().reset()
        self.step = 0.0

    def joint_move(self, sweep: JointSweep, f_obj: float) -> JointMove | None:
        """The move to the point of the effector's sweep nearest the target.

        When that point lies at or past a limit, only ``to_limit`` of the way there; reached
        past by the relaxation when that still lowers f_Obj; always within limits. For a
        pose target, the least pose cost along the sweep, the same way.
        """
        value, lowest, highest, offset, velocity, bent, twist = sweep
        lower, upper = lowest - value, highest - value
        if twist is not None:
            move_to = moved_to(offset, velocity, bent, twist, lower, upper)
        elif bent is None:  # the position's own, inline: position solves stay as fast
            move_to = slide_to(offset, velocity, lower, upper)
        else:
            move_to = turn_to(offset, velocity, bent, lower, upper)
        if not move_to:
            return None
        partial = move_to
        if move_to == lower or move_to == upper:  # the minimum is at or past a limit
            partial = move_to * self.to_limit
        # The longer move first, then the plain one, then (past the sweep's farthest point a
        # part of the way can be worse than staying) the whole way to the limit.
        enough = f_obj * (1.0 - MIN_GAIN)
        for move_by in dict.fromkeys((self.relaxation * partial, partial, move_to)):
            candidate = min(max(value + move_by, lowest), highest)
            if candidate == value:
                return None
            by = candidate - value
            if twist is not None:
                distance = moved_by(offset, velocity, bent, by, twist)
            elif bent is None:
                distance = slid(offset, velocity, by)
            else:
                distance = turned(offset, velocity, bent, by)
            if distance < enough:
                self.step = abs(candidate - value)
                return (UP if candidate > value else DOWN), candidate, distance
        return None

    def base_move(self, rotation: StepPolicy, sweep: BaseSweep, f_obj: float) -> BaseMove | None:
        """The best exact move, driving, turning or along an arc, if it lowers f_Obj.

        Driving slides the effector along the heading, to the point of that line nearest the
        target; turning swings it about the base's vertical axis, to the nearest point of
        that circle; each reached past by its policy's relaxation when that still lowers
        f_Obj, else exactly. An arc (:func:`arc`) brings the effector right above or below
        the target in one move.
        """
        assert isinstance(rotation, ExactStep)  # the factory pairs one kind
        (x, y, theta), offset, heading, turning, bent, _, twist = sweep
        drive = slide_to(offset, heading, -math.inf, math.inf)
        turn = moved_to(offset, turning, bent, twist, -math.pi, math.pi)
        along_arc = arc(sweep)
        relaxed = (self.relaxation, rotation.relaxation)
        enough = f_obj * (1.0 - MIN_GAIN)
        for drive_by, turn_by in dict.fromkeys((relaxed, (1.0, 1.0))):
            best: BaseMove | None = None
            best_distance, best_size = enough, 0.0
            d, t = drive * drive_by, turn * turn_by
            if d:
                distance = moved_by(offset, heading, None, d, twist)
                if distance < best_distance:
                    moved = (x + d * cos(theta), y + d * sin(theta), theta)
                    best = (FORWARD if d > 0 else BACKWARD), moved, distance
                    best_distance, best_size = distance, abs(d)
            if t:
                distance = moved_by(offset, turning, bent, t, twist)
                if distance < best_distance:
                    best = (LEFT if t > 0 else RIGHT), (x, y, theta + t), distance
                    best_distance, best_size = distance, abs(t)
            if along_arc is not None and along_arc[0] < best_distance:
                distance, moved, angle = along_arc
                best = (ARC_LEFT if angle > 0 else ARC_RIGHT), moved, distance
                best_distance, best_size = distance, abs(angle)
            if best is not None:
                driving = best[0] in (FORWARD, BACKWARD)
                (self if driving else rotation).step = best_size
                return best
        return None


def arc(sweep: BaseSweep) -> tuple[float, tuple[float, float, float], float] | None:
    """The arc that puts the effector right above or below the target, if there is one.

    A differential drive turning about a point ``c`` of its lateral axis (the wheels' axle
    line) carries the effector along a circle about ``c``; the ``c`` equidistant from the
    effector and the target (seen from above) takes it onto the target's vertical. From the
    DKM pass: the turn's velocity ``ez x (p - o)`` gives the effector's lever ``p - o`` from
    the base origin, the drive's the heading.

    Returns:
        f_Obj after the arc [m], the base after it (x, y, theta), and the turn [rad]; None
        when the base's turning axis is not vertical, or the target lies dead sideways (no
        such ``c``). For a pose target the first is the pose cost after the arc, whose turn
        changes the orientation as a turn in place does.
    """
    (x, y, theta), offset, heading, turning, _, axis, twist = sweep
    h0, h1 = heading[0], heading[1]
    v0, v1 = turning[0], turning[1]
    a0, a1, a2 = axis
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
    if twist is not None:
        now, along, across = twist
        half = sin(0.5 * angle)
        turned_term = now + 2.0 * half * half * along - sn * across
        distance = math.sqrt(max(0.0, distance * distance + turned_term))
    ox, oy = cx - (c * cx - sn * cy), cy - (sn * cx + c * cy)  # the base origin after it
    return distance, (x + ox, y + oy, theta + angle), angle
