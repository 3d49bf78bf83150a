"""``solve_many``: many targets for one robot, the agents spawned once (per worker)."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.footsteps import PAPER_FOOTSTEPS, Footsteps
from mmagents.batches.executor import run_each, worker_solver
from mmagents.foundation.errors import InvalidInput
from mmagents.problem.pose import Orientation
from mmagents.problem.solution import Solution
from mmagents.problem.spec import (
    DEFAULT_EPSILON_MM,
    DEFAULT_EPSILON_ROT_DEG,
    DEFAULT_MARGIN_MM,
    DEFAULT_MAX_ITERATIONS,
    SolveSpec,
    checked_broken,
    checked_robot,
    footsteps_of,
    whole,
)
from mmagents.robot.robot import Robot, finite_vector
from mmagents.robot.source import RobotSpec
from mmagents.scene.collisions import World
from mmagents.scene.scene import Scene
from mmagents.solving.solve import Solver

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

#: Chunks of targets per worker: enough to keep every worker busy to the end.
CHUNKS_PER_PROCESS = 4


def solve_many(
    robot: Robot,
    targets: Iterable[ArrayLike],
    configuration: ArrayLike | None = None,
    base: ArrayLike | None = None,
    *,
    footsteps: Footsteps | Iterable[float] | str = PAPER_FOOTSTEPS,
    epsilon: float = DEFAULT_EPSILON_MM,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    broken: Iterable[str | int] | str | None = None,
    processes: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    orientations: Iterable[Orientation | ArrayLike | None] | None = None,
    epsilon_rot: float = DEFAULT_EPSILON_ROT_DEG,
    pose_weight: float | None = None,
    scene: Scene | None = None,
    margin: float = DEFAULT_MARGIN_MM,
    self_collision: bool = True,
    srdf: str | Path | None = None,
) -> list[Solution]:
    """Solve each target from the same start, with agents spawned once.

    Equal to ``[solve(robot, t, configuration, base, ...) for t in targets]`` (wall times
    aside), for less: one :class:`~mmagents.Solver` per worker serves every target.

    Args:
        robot: the robot. Off this process it travels as its URDF file (see
            :meth:`Robot.__reduce__`), which each worker loads once.
        targets: the targets, each (x, y, z) [mm].
        configuration: the start's joint values [deg] ([mm] for prismatic), for every target.
        base: the start's base (x [mm], y [mm], theta [deg]), for every target.
        footsteps: as for :func:`~mmagents.solve`.
        epsilon: stop each solve when f_Obj < epsilon [mm].
        max_iterations: the cap on each solve's accepted moves.
        broken: agents that never move, as for :func:`~mmagents.solve`.
        processes: local worker processes; 1 (the default) solves in this process, 0 uses
            one per CPU core.
        scheduler: a Dask distributed scheduler address (``tcp://host:8786``) to solve on
            instead of local processes (``pip install 'mmagents[dask]'``).
        progress: called with (targets done, targets in all) as solutions come in.
        orientations: for pose targets, one orientation per target (any form
            :func:`~mmagents.solve` takes, or None for a position there).
        epsilon_rot: with orientations, their threshold [deg].
        pose_weight: with orientations, rho [mm per rad]; default the robot's own.
        scene: obstacles every solve keeps clear of, as for :func:`~mmagents.solve` (each
            worker builds the checks once).
        margin: with a scene, the least clearance [mm].
        self_collision: with a scene, check the robot against itself too.
        srdf: with a scene, an SRDF file whose disabled pairs are not checked.

    Returns:
        One Solution per target, in the targets' order.

    Raises:
        MMAgentsError: on any bad input, before anything is solved.
    """
    robot = checked_robot(robot)
    if progress is not None and not callable(progress):
        raise InvalidInput("progress", progress, "None or a function of (done, total)")
    try:
        listed = list(targets)
    except TypeError:
        raise InvalidInput("targets", targets, "an iterable of (x, y, z) [mm]") from None
    points = [finite_vector("target", target, size=3).tolist() for target in listed]
    aims = [None] * len(points) if orientations is None else list(orientations)
    if len(aims) != len(points):
        raise InvalidInput("orientations", len(aims), f"one per target ({len(points)})")
    goals = [
        _Goal(point, None if aim is None else Orientation.of(aim))
        for point, aim in zip(points, aims, strict=True)
    ]
    whole("processes", processes, expected="a whole number >= 0 (0: one per CPU core)")
    workers = processes or os.cpu_count() or 1
    steps, breakdown = footsteps_of(footsteps), checked_broken(robot, broken)
    settings: dict[str, Any] = {
        "epsilon": epsilon,
        "max_iterations": max_iterations,
        "epsilon_rot": epsilon_rot,
        "pose_weight": pose_weight,
        "scene": scene,
        "margin": margin,
        "self_collision": self_collision,
        "srdf": None if srdf is None else str(srdf),
    }
    start = (configuration, base)
    with Solver(robot, footsteps=steps, broken=breakdown) as solver:
        _check_first(robot, configuration, base, settings)
        if scheduler is None and (workers == 1 or len(goals) <= 1):
            solutions = []
            for goal in goals:
                solutions.append(_solve_goal(solver, goal, start, settings))
                if progress is not None:
                    progress(len(solutions), len(goals))
            return solutions
    if scheduler is None:
        workers = min(workers, len(goals))
    size = math.ceil(len(goals) / (workers * CHUNKS_PER_PROCESS))
    chunks = [
        _Chunk(robot.spec, steps, breakdown, goals[i : i + size], start, settings)
        for i in range(0, len(goals), size)
    ]
    solved: list[list[Solution] | None] = [None] * len(chunks)
    done = 0
    for index, solutions in run_each(_solve_chunk, chunks, processes=workers, scheduler=scheduler):
        solved[index] = solutions
        done += len(solutions)
        if progress is not None:
            progress(done, len(goals))
    return [solution for chunk in solved for solution in chunk or ()]


def _check_first(
    robot: Robot, configuration: ArrayLike | None, base: ArrayLike | None, settings: dict[str, Any]
) -> None:
    """Every value checked here and now, before any worker starts: the start in its scene too.

    Raises:
        MMAgentsError: the first bad value; InCollision for a start within the margin.
    """
    spec = SolveSpec.from_paper(
        robot, (0.0, 0.0, 0.0), configuration, base, orientation=(0, 0, 0), **settings
    )
    if spec.scene is not None:
        world = World.of(robot, spec.scene, spec.margin, spec.self_collision, spec.srdf)
        world.check_start(robot.q(spec.start))


class _Goal(NamedTuple):
    """One target: its point [mm] and, for a pose, its orientation."""

    point: list[float]
    orientation: Orientation | None


def _solve_goal(
    solver: Solver, goal: _Goal, start: tuple[Any, Any], settings: dict[str, Any]
) -> Solution:
    return solver.solve(goal.point, *start, orientation=goal.orientation, **settings)


class _Chunk(NamedTuple):
    """Some targets for a worker, with what its Solver needs."""

    robot: RobotSpec
    footsteps: Footsteps
    breakdown: Breakdown
    goals: list[_Goal]
    start: tuple[Any, Any]
    settings: dict[str, Any]


def _solve_chunk(chunk: _Chunk) -> list[Solution]:
    solver = worker_solver(chunk.robot, chunk.footsteps, chunk.breakdown)
    return [_solve_goal(solver, goal, chunk.start, chunk.settings) for goal in chunk.goals]
