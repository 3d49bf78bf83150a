"""A classical IK baseline, for comparison with the agents only.

Damped least squares on the end-effector position (or, for a pose target, its position and
orientation: the 6-D error ``(p_target - p, log3(R_target R^T))`` in world axes, with the
LOCAL_WORLD_ALIGNED frame Jacobian's six rows) with Pinocchio's frame Jacobian: the
planar base is one more joint (Pinocchio's planar joint moves x, y and heading together, so
unlike the paper's differential-drive base agent it may also slide sideways), joint limits
are respected by clamping after each step. Same start, target and epsilon as the agents.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from mmagents.agents.breakdown import Breakdown
from mmagents.foundation.units import (
    deg_to_rad,
    length_from_si,
    length_to_si,
    mm_to_m,
    rad_to_deg,
)
from mmagents.problem.pose import Orientation
from mmagents.problem.solution import Status
from mmagents.problem.spec import DEFAULT_EPSILON_ROT_DEG, positive, whole_number
from mmagents.robot.joints import State
from mmagents.robot.robot import Robot, finite_vector
from mmagents.solving.restarts import random_start

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

#: Largest effector correction asked of one step [m]: keeps far targets in the linear range.
MAX_CORRECTION = 0.2
#: Largest orientation correction asked of one step [rad], for the same reason.
MAX_TURN = 0.5
#: A run that has not lowered its error for this many steps has stopped helping.
STALL_STEPS = 20


@dataclass(frozen=True)
class IKResult:
    """What :func:`solve_ik` returns (distances [mm]; for a pose, the orientation error [deg])."""

    status: Status
    f_obj_init_mm: float
    f_obj_mm: float
    iterations: int
    initial: State
    final: State
    wall_time_s: float = field(compare=False)
    orientation_error_deg: float | None = None


__all__ = ["IKResult", "solve_ik"]


def solve_ik(
    robot: Robot,
    target: ArrayLike,
    configuration: ArrayLike | None = None,
    base: ArrayLike | None = None,
    *,
    epsilon: float = 1.0,
    max_iterations: int = 1000,
    damping: float = 1e-4,
    broken: Iterable[str | int] | str | None = None,
    restarts: int = 0,
    seed: int = 0,
    orientation: Orientation | ArrayLike | None = None,
    epsilon_rot: float = DEFAULT_EPSILON_ROT_DEG,
) -> IKResult:
    """Damped-least-squares closed-loop IK on the effector position, or its pose.

    Args:
        robot: the robot.
        target: (x, y, z) [mm].
        configuration: start joints [deg] ([mm] for prismatic); default zero.
        base: start base (x [mm], y [mm], theta [deg]); default the origin.
        epsilon: stop when the distance < epsilon [mm].
        max_iterations: cap on iterations.
        damping: lambda^2 of the damped pseudo-inverse [m^2].
        broken: joints (and "base") held still, as for :func:`mmagents.solve`.
        restarts: when a run ends short of epsilon, run again from a seeded random state
            within the limits (the base and held joints as given), up to this many times,
            and keep the best — as the agents' restarts (:func:`mmagents.solve`), for a
            fair comparison. ``iterations`` counts every run's.
        seed: the restarts' random seed.
        orientation: for a pose target, the effector's orientation (any form
            :func:`mmagents.solve` takes).
        epsilon_rot: with an orientation, stop when its error < epsilon_rot [deg] too.

    Returns:
        The result: reached, iteration_limit, or no_improving_move when a step stops helping.
    """
    started = time.perf_counter()
    positive("epsilon", epsilon, "[mm]")
    goal = mm_to_m(finite_vector("target", target, size=3))
    aim = None if orientation is None else Orientation.of(orientation).rotation
    limits = _Limits(
        epsilon,
        deg_to_rad(positive("epsilon_rot", epsilon_rot, "[deg]")),
        max_iterations,
        damping,
    )
    start = robot.state(configuration, base)
    model, data, frame = robot.model, robot.model.createData(), robot.ee_frame_id
    active = _active_columns(robot, Breakdown.parse(robot, broken))
    clamp = [(j.idx_q, j.lower, j.upper) for j in robot.joints if j.kind != "continuous"]
    whole_number("restarts", restarts)
    whole_number("seed", seed)
    movable = [
        i for i, j in enumerate(robot.joints) if active[robot.model.joints[j.joint_id].idx_v]
    ]
    rng = np.random.default_rng(seed)
    attempt, total, best = start, 0, None
    for run in range(restarts + 1):
        if run:
            attempt = random_start(robot, start, movable, rng)
        run_ = _Run(model, data, frame, goal, aim, active, clamp, limits)
        status, q = run_.solve(robot.q(attempt))
        total += run_.iterations
        if best is None or run_.score < best[0].score:
            best = (run_, status, q, attempt)
        if status is Status.REACHED:
            break
    assert best is not None
    run_, status, q, best_start = best
    return IKResult(
        status,
        length_from_si(run_.first),
        length_from_si(run_.distance),
        total,
        best_start,
        robot.state_from_q(q),
        time.perf_counter() - started,
        None if aim is None else rad_to_deg(run_.angle),
    )


class _Limits(NamedTuple):
    """When a run stops: epsilon [mm], epsilon_rot [rad], the iterations; the damping [m^2]."""

    epsilon_mm: float
    epsilon_rot: float
    max_iterations: int
    damping: float


class _Run:
    """One DLS run towards a point ``goal`` [m] and, with ``aim`` (3x3), an orientation."""

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        frame: int,
        goal: np.ndarray,
        aim: np.ndarray | None,
        active: np.ndarray,
        clamp: list[tuple[int, float, float]],
        limits: _Limits,
    ) -> None:
        self.model, self.data, self.frame = model, data, frame
        self.goal, self.aim, self.active, self.clamp, self.limits = goal, aim, active, clamp, limits
        self.rows = 3 if aim is None else 6
        self.iterations = 0
        self.first = self.distance = self.angle = 0.0

    @property
    def score(self) -> float:
        """How far the run is from the target [m], lower is better.

        Its distance; for a pose, plus its angle weighed as epsilon [m] per epsilon_rot.
        """
        if self.aim is None:
            return self.distance
        epsilon = length_to_si(self.limits.epsilon_mm)
        return self.distance + self.angle * epsilon / self.limits.epsilon_rot

    def error(self, q: np.ndarray) -> np.ndarray:
        """The effector's error at q: (p_target - p), then log3(R_target R^T) for a pose."""
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, self.frame)
        position = self.goal - placement.translation
        self.distance = float(np.linalg.norm(position))
        if self.aim is None:
            return position
        turn = pin.log3(self.aim @ placement.rotation.T)
        self.angle = float(np.linalg.norm(turn))
        return np.concatenate([position, turn])

    def solve(self, q: np.ndarray) -> tuple[Status, np.ndarray]:
        """Run from ``q``; the status and the final q."""
        model, limits = self.model, self.limits
        error = self.error(q)
        self.first = self.distance
        best, stalls = self.score, 0
        while self.iterations < limits.max_iterations:
            if self.met():
                return Status.REACHED, q
            jacobian = pin.computeFrameJacobian(
                model, self.data, q, self.frame, pin.LOCAL_WORLD_ALIGNED
            )[: self.rows]
            jacobian[:, ~self.active] = 0.0
            correction = _capped(error[:3], MAX_CORRECTION)
            if self.aim is not None:
                correction = np.concatenate([correction, _capped(error[3:], MAX_TURN)])
            normal = jacobian @ jacobian.T + limits.damping * np.eye(self.rows)
            q = pin.integrate(model, q, jacobian.T @ np.linalg.solve(normal, correction))
            for idx_q, lower, upper in self.clamp:
                q[idx_q] = min(max(q[idx_q], lower), upper)
            self.iterations += 1
            error = self.error(q)
            now = self.score
            stalls = stalls + 1 if now > best - 1e-9 else 0
            best = min(best, now)
            if stalls >= STALL_STEPS:
                return (Status.REACHED if self.met() else Status.NO_IMPROVING_MOVE), q
        return (Status.REACHED if self.met() else Status.ITERATION_LIMIT), q

    def met(self) -> bool:
        """Whether the last error is within epsilon (and epsilon_rot for a pose)."""
        return length_from_si(self.distance) < self.limits.epsilon_mm and (
            self.aim is None or self.angle < self.limits.epsilon_rot
        )


def _capped(vector: np.ndarray, largest: float) -> np.ndarray:
    norm = float(np.linalg.norm(vector))
    return vector if norm <= largest else vector * (largest / norm)


def _active_columns(robot: Robot, breakdown: Breakdown) -> np.ndarray:
    """Which velocity columns may move: the effector chain's joints and the base."""
    active = np.zeros(robot.model.nv, dtype=bool)
    for joint in robot.chain_joints:
        if joint.name not in breakdown.joints:
            idx_v = robot.model.joints[joint.joint_id].idx_v
            active[idx_v] = True
    if robot.base is not None and not breakdown.base:
        idx_v = robot.model.joints[robot.base.joint_id].idx_v
        active[idx_v : idx_v + 3] = True
    return active
