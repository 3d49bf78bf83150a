"""Policies that try moves of a footstep: the paper's MoveUp/MoveDown and base moves.

A Joint agent tries its joint up and down by the footstep; the Mobile base agent tries
forward, backward, right and left (the paper's Table 1). The better that lowers f_Obj is
proposed; on a tie the earlier move in that order is kept. A policy that interpolates
also tries the bottom of the parabola through the three f_Obj values it has just computed
(now, one way, the other way); one that can ``shrink`` tries again with smaller steps when
no move improves, down to its smallest. Each f_Obj comes from the round's DKM pass in closed
form (:mod:`mmagents.agents.sweep`).
"""

from __future__ import annotations

import math
from abc import abstractmethod

from mmagents.agents.moves import BACKWARD, DOWN, FORWARD, LEFT, RIGHT, UP
from mmagents.agents.policies.policy import BaseMove, BaseSweep, JointMove, JointSweep, StepPolicy
from mmagents.agents.sweep import moved_by, slid, turned


def parabola_vertex(
    step: float, here: float, up: float, down: float, relaxation: float = 1.0
) -> float | None:
    """Offset of the minimum of the parabola through (-step, down), (0, here), (step, up).

    Scaled by ``relaxation`` and limited to four steps; None when the parabola does not open
    upwards.
    """
    curvature = up - 2.0 * here + down
    if curvature <= 0.0:
        return None
    offset = relaxation * step * (down - up) / (2.0 * curvature)
    return max(-4.0 * step, min(4.0 * step, offset))


class SteppedPolicy(StepPolicy):
    """A footstep that the agent tries both ways (and, interpolating, in between)."""

    #: Whether the agent also tries the vertex of its parabola.
    interpolate: bool = False
    #: How far past the parabola's vertex the agent reaches (1 = to the vertex).
    relaxation: float = 1.0

    @abstractmethod
    def shrink(self) -> bool:
        """Make the step smaller after trying it without improvement; False if it cannot."""

    def joint_move(self, sweep: JointSweep, f_obj: float) -> JointMove | None:
        """MoveUp then MoveDown by the footstep, the better if it lowers f_Obj in limits.

        When neither does, the step shrinks (if it can) and both are tried again.
        """
        while True:
            move = self._joint_try(sweep, f_obj)
            if move is not None or not self.shrink():
                return move

    def _joint_try(self, sweep: JointSweep, f_obj: float) -> JointMove | None:
        value, lower, upper, offset, velocity, bent, twist = sweep
        step = self.step
        best_move, best_value, best_distance = "", value, f_obj
        up = down = None
        for move, candidate in ((UP, value + step), (DOWN, value - step)):
            if not lower <= candidate <= upper:
                continue
            by = candidate - value
            if twist is not None:
                distance = moved_by(offset, velocity, bent, by, twist)
            elif bent is None:  # the position's own, inline: the paper's path stays as fast
                distance = slid(offset, velocity, by)
            else:
                distance = turned(offset, velocity, bent, by)
            if move is UP:
                up = distance
            else:
                down = distance
            if distance < best_distance:
                best_move, best_value, best_distance = move, candidate, distance
        if self.interpolate and up is not None and down is not None:
            vertex = parabola_vertex(step, f_obj, up, down, self.relaxation)
            candidate = value + vertex if vertex else value
            if vertex and lower <= candidate <= upper:
                distance = moved_by(offset, velocity, bent, candidate - value, twist)
                if distance < best_distance:
                    best_move = UP if vertex > 0 else DOWN
                    best_value, best_distance = candidate, distance
        return (best_move, best_value, best_distance) if best_move else None

    def base_move(self, rotation: StepPolicy, sweep: BaseSweep, f_obj: float) -> BaseMove | None:
        """MoveForward, MoveBackward, TurnRight, TurnLeft: the best improving one.

        When none improves, both steps shrink (if either can) and all are tried again.
        """
        assert isinstance(rotation, SteppedPolicy)  # the factory pairs one kind
        while True:
            move = self._base_try(rotation, sweep, f_obj)
            if move is not None:
                return move
            shrunk_translation = self.shrink()
            if not (rotation.shrink() or shrunk_translation):
                return None

    def _base_try(self, rotation: SteppedPolicy, sweep: BaseSweep, f_obj: float) -> BaseMove | None:
        (x, y, theta), offset, heading, turning, bent, _, twist = sweep
        step, turn = self.step, rotation.step
        step_x, step_y = step * math.cos(theta), step * math.sin(theta)
        candidates = (
            (
                FORWARD,
                (x + step_x, y + step_y, theta),
                moved_by(offset, heading, None, step, twist),
            ),
            (
                BACKWARD,
                (x - step_x, y - step_y, theta),
                moved_by(offset, heading, None, -step, twist),
            ),
            (RIGHT, (x, y, theta - turn), moved_by(offset, turning, bent, -turn, twist)),
            (LEFT, (x, y, theta + turn), moved_by(offset, turning, bent, turn, twist)),
        )
        best: BaseMove | None = None
        best_distance = f_obj
        for move, base, distance in candidates:
            if distance < best_distance:
                best, best_distance = (move, base, distance), distance
        seen = [distance for _, _, distance in candidates]
        for policy, up, down in ((self, seen[0], seen[1]), (rotation, seen[3], seen[2])):
            if not policy.interpolate:
                continue
            vertex = parabola_vertex(policy.step, f_obj, up, down, policy.relaxation)
            if not vertex:
                continue
            if policy is self:
                move = FORWARD if vertex > 0 else BACKWARD
                base = (x + vertex * math.cos(theta), y + vertex * math.sin(theta), theta)
                distance = moved_by(offset, heading, None, vertex, twist)
            else:
                move = LEFT if vertex > 0 else RIGHT
                base = (x, y, theta + vertex)
                distance = moved_by(offset, turning, bent, vertex, twist)
            if distance < best_distance:
                best, best_distance = (move, base, distance), distance
        return best
