"""A classical position-IK baseline, for comparison with the agents only.

Damped least squares on the end-effector position with Pinocchio's frame Jacobian: the
planar base is one more joint (Pinocchio's planar joint moves x, y and heading together, so
unlike the paper's differential-drive base agent it may also slide sideways), joint limits
are respected by clamping after each step. Same start, target and epsilon as the agents.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from mmagents.agents.breakdown import Breakdown
from mmagents.problem.spec import positive, whole
from mmagents.restarts import random_start
from mmagents.robot.joints import State
from mmagents.robot.kinematics import effector_position
from mmagents.robot.robot import Robot, finite_vector
from mmagents.solution import Status
from mmagents.units import length_from_si, mm_to_m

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
    restarts: int = 0,
    seed: int = 0,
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
        restarts: when a run ends short of epsilon, run again from a seeded random state
            within the limits (the base and held joints as given), up to this many times,
            and keep the best — as the agents' restarts (:func:`mmagents.solve`), for a
            fair comparison. ``iterations`` counts every run's.
        seed: the restarts' random seed.

    Returns:
        The result: reached, iteration_limit, or no_improving_move when a step stops helping.
    """
    started = time.perf_counter()
    positive("epsilon", epsilon, "[mm]")
    goal = mm_to_m(finite_vector("target", target, size=3))
    start = robot.state(configuration, base)
    model, data, frame = robot.model, robot.model.createData(), robot.ee_frame_id
    active = _active_columns(robot, Breakdown.parse(robot, broken))
    clamp = [(j.idx_q, j.lower, j.upper) for j in robot.joints if j.kind != "continuous"]
    whole("restarts", restarts)
    whole("seed", seed)
    movable = [
        i for i, j in enumerate(robot.joints) if active[robot.model.joints[j.joint_id].idx_v]
    ]
    rng = np.random.default_rng(seed)
    attempt, total, best = start, 0, None
    for run in range(restarts + 1):
        if run:
            attempt = random_start(robot, start, movable, rng)
        status, distance_mm, iterations, f_init, q = _dls(
            model,
            data,
            frame,
            goal,
            robot.q(attempt),
            active,
            clamp,
            epsilon,
            max_iterations,
            damping,
        )
        total += iterations
        if best is None or distance_mm < best[1]:
            best = (status, distance_mm, f_init, q, attempt)
        if status is Status.REACHED:
            break
    assert best is not None
    status, final_distance, f_init, q, best_start = best
    return IKResult(
        status,
        length_from_si(f_init),
        final_distance,
        total,
        best_start,
        robot.state_from_q(q),
        time.perf_counter() - started,
    )


def _dls(
    model: pin.Model,
    data: pin.Data,
    frame: int,
    goal: np.ndarray,
    q: np.ndarray,
    active: np.ndarray,
    clamp: list[tuple[int, float, float]],
    epsilon: float,
    max_iterations: int,
    damping: float,
) -> tuple[Status, float, int, float, np.ndarray]:
    """One DLS run from ``q``: status, final distance [mm], iterations, first distance [m], q."""
    error = goal - effector_position(model, data, frame, q)
    f_init = float(np.linalg.norm(error))
    best = f_init
    status, iterations, stalls = Status.ITERATION_LIMIT, 0, 0
    while iterations < max_iterations:
        distance = float(np.linalg.norm(error))
        if length_from_si(distance) < epsilon:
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
    final_distance = length_from_si(float(np.linalg.norm(error)))
    if final_distance < epsilon:
        status = Status.REACHED
    return status, final_distance, iterations, f_init, q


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
