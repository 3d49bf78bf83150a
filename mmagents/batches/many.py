"""``solve_many``: many problems for one robot, the agents spawned once (per worker)."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from typing import NamedTuple

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.footsteps import PAPER_FOOTSTEPS, Footsteps
from mmagents.batches.executor import run_each, worker_solver
from mmagents.foundation.errors import InvalidInput
from mmagents.problem.solution import Solution
from mmagents.problem.spec import SolveSpec, checked_robot, whole_number
from mmagents.robot.robot import Robot
from mmagents.robot.source import RobotSpec
from mmagents.solving.options import checked_broken, footsteps_of
from mmagents.solving.solve import Solver, checked_world

#: Chunks of problems per worker: enough to keep every worker busy to the end.
CHUNKS_PER_PROCESS = 4


def solve_many(
    robot: Robot,
    specs: Iterable[SolveSpec],
    *,
    footsteps: Footsteps | Iterable[float] | str = PAPER_FOOTSTEPS,
    broken: Iterable[str | int] | str | None = None,
    processes: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Solution]:
    """Solve each problem with one team, its agents spawned once (per worker).

    Equal to ``[solve(...) for each problem]`` (wall times aside), for less: one
    :class:`~mmagents.Solver` per worker serves every problem. Many targets from one start
    are one template spec aimed at each (:meth:`SolveSpec.aimed_at`)::

        template = SolveSpec.from_user_units(robot, targets[0], scene=table)
        solutions = solve_many(robot, [template.aimed_at(t) for t in targets])

    Args:
        robot: the robot. Off this process it travels as its URDF file (see
            ``Robot.__reduce__``), which each worker loads once.
        specs: the problems (:meth:`SolveSpec.from_user_units` makes one).
        footsteps: as for :func:`~mmagents.solve`.
        broken: agents that never move, as for :func:`~mmagents.solve`.
        processes: local worker processes; 1 (the default) solves in this process, 0 uses
            one per CPU core.
        scheduler: a Dask distributed scheduler address (``tcp://host:8786``) to solve on
            instead of local processes (``pip install 'mmagents[dask]'``).
        progress: called with (problems done, problems in all) as solutions come in.

    Returns:
        One Solution per problem, in the problems' order.

    Raises:
        MMAgentsError: on any bad input, a start within its world's margin among them,
            before anything is solved.
    """
    robot = checked_robot(robot)
    if progress is not None and not callable(progress):
        raise InvalidInput("progress", progress, "None or a function of (done, total)")
    try:
        problems = list(specs)
    except TypeError:
        raise InvalidInput("specs", specs, "an iterable of SolveSpec") from None
    for spec in problems:
        if not isinstance(spec, SolveSpec):
            raise InvalidInput("specs", spec, "SolveSpecs (SolveSpec.from_user_units makes one)")
        robot.check_state(spec.start)
    whole_number("processes", processes, expected="a whole number >= 0 (0: one per CPU core)")
    workers = processes or os.cpu_count() or 1
    steps, breakdown = footsteps_of(footsteps), checked_broken(robot, broken)
    _check_starts(robot, problems)
    if scheduler is None and (workers == 1 or len(problems) <= 1):
        solutions = []
        with Solver(robot, footsteps=steps, broken=breakdown) as solver:
            for spec in problems:
                solutions.append(solver.solve(spec))
                if progress is not None:
                    progress(len(solutions), len(problems))
        return solutions
    if scheduler is None:
        workers = min(workers, len(problems))
    size = math.ceil(len(problems) / (workers * CHUNKS_PER_PROCESS))
    chunks = [
        _Chunk(robot.spec, steps, breakdown, problems[i : i + size])
        for i in range(0, len(problems), size)
    ]
    solved: list[list[Solution] | None] = [None] * len(chunks)
    done = 0
    for index, solutions in run_each(_solve_chunk, chunks, processes=workers, scheduler=scheduler):
        solved[index] = solutions
        done += len(solutions)
        if progress is not None:
            progress(done, len(problems))
    return [solution for chunk in solved for solution in chunk or ()]


def _check_starts(robot: Robot, specs: list[SolveSpec]) -> None:
    """Every start checked in its world here and now, before any worker starts.

    Raises:
        InCollision: for the first start within its world's margin.
    """
    seen = set()
    for spec in specs:
        if spec.world is None:
            continue
        key = (spec.world.key(), spec.start)
        if key not in seen:
            seen.add(key)
            checked_world(robot, spec)


class _Chunk(NamedTuple):
    """Some problems for a worker, with what its Solver needs."""

    robot: RobotSpec
    footsteps: Footsteps
    broken: Breakdown
    specs: list[SolveSpec]


def _solve_chunk(chunk: _Chunk) -> list[Solution]:
    solver = worker_solver(chunk.robot, chunk.footsteps, chunk.broken)
    return [solver.solve(spec) for spec in chunk.specs]
