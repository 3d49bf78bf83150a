"""A classical position-IK baseline, for comparison with the agents only.

Damped least squares on the end-effector position with Pinocchio's frame Jacobian: the
planar base is one more joint (Pinocchio's planar joint moves x, y and heading together, so
unlike the paper's differential-drive base agent it may also slide sideways), joint limits
are respected by clamping after each step. Same start, target and epsilon as the agents.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from mmagents.agents.breakdown import Breakdown
from mmagents.errors import InvalidInput
from mmagents.robot.joints import State
from mmagents.robot.kinematics import effector_position
from mmagents.robot.robot import Robot, finite_vector
from mmagents.solution import Status
from mmagents.units import MM_PER_M, mm_to_m

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

#: Largest effector correction asked of one step [m]: keeps far targets in the linear range.
MAX_CORRECTION = 0.2


@dataclass(frozen=True)
class IKResult:
    """What :func:`solve_ik` returns (distances [mm])."""

    status: Status
    f_obj_init_mm: float
    f_obj_mm: float
    iterations: int
    initial: State
    final: State
    wall_time_s: float = field(compare=False)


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
) -> IKResult:
    """Damped-least-squares closed-loop IK on the effector position.

    Args:
        robot: the robot.
        target: (x, y, z) [mm].
        configuration: start joints [deg] ([mm] for prismatic); default zero.
        base: start base (x [mm], y [mm], theta [deg]); default the origin.
        epsilon: stop when the distance < epsilon [mm].
        max_iterations: cap on iterations.
        damping: lambda^2 of the damped pseudo-inverse [m^2].
        broken: joints (and "base") held still, as for :func:`mmagents.solve`.

    Returns:
        The result: reached, iteration_limit, or no_improving_move when a step stops helping.
    """
    started = time.perf_counter()
    if not (math.isfinite(epsilon) and epsilon > 0):
        raise InvalidInput("epsilon", epsilon, "a finite number > 0 [mm]")
    goal = mm_to_m(finite_vector("target", target, size=3))
    start = robot.state(configuration, base)
    model, data, frame = robot.model, robot.model.createData(), robot.ee_frame_id
    active = _active_columns(robot, Breakdown.parse(robot, broken))
    clamp = [(j.idx_q, j.lower, j.upper) for j in robot.joints if j.kind != "continuous"]
    q = robot.q(start)
    error = goal - effector_position(model, data, frame, q)
    f_init = float(np.linalg.norm(error))
    best = f_init
    status, iterations, stalls = Status.ITERATION_LIMIT, 0, 0
    while iterations < max_iterations:
        distance = float(np.linalg.norm(error))
        if distance * MM_PER_M < epsilon:
            status = Status.REACHED
            break
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        jacobian[:, ~active] = 0.0
        correction = error if distance <= MAX_CORRECTION else error * (MAX_CORRECTION / distance)
        dq = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + damping * np.eye(3), correction)
        q = pin.integrate(model, q, dq)
        for idx_q, lower, upper in clamp:
            q[idx_q] = min(max(q[idx_q], lower), upper)
        iterations += 1
        error = goal - effector_position(model, data, frame, q)
        now = float(np.linalg.norm(error))
        stalls = stalls + 1 if now > best - 1e-9 else 0
        best = min(best, now)
        if stalls >= 20:
            status = Status.NO_IMPROVING_MOVE
            break
    final_distance = float(np.linalg.norm(error)) * MM_PER_M
    if final_distance < epsilon:
        status = Status.REACHED
    return IKResult(
        status,
        f_init * MM_PER_M,
        final_distance,
        iterations,
        start,
        robot.state_from_q(q),
        time.perf_counter() - started,
    )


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
