"""``solve_many``: many targets for one robot, the agents spawned once (per process)."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING, Any

from mmagents.errors import InvalidInput
from mmagents.footsteps import Footsteps
from mmagents.paper import PAPER_FOOTSTEPS
from mmagents.robot.robot import Robot, finite_vector
from mmagents.solution import Solution
from mmagents.solve import DEFAULT_EPSILON_MM, DEFAULT_MAX_ITERATIONS, Solver

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

#: Chunks of targets per worker process: enough to keep every worker busy to the end.
CHUNKS_PER_PROCESS = 4


def solve_many(
    robot: Robot,
    targets: Iterable[ArrayLike],
    configuration: ArrayLike | None = None,
    base: ArrayLike | None = None,
    *,
    footsteps: Footsteps | Iterable[float] = PAPER_FOOTSTEPS,
    epsilon: float = DEFAULT_EPSILON_MM,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    broken: Iterable[str | int] | str | None = None,
    processes: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[Solution]:
    """Solve each target from the same start, with agents spawned once.

    Equal to ``[solve(robot, t, configuration, base, ...) for t in targets]`` (wall times
    aside), for less: one :class:`~mmagents.Solver` per process serves every target.

    Args:
        robot: the robot. With ``processes`` > 1 it travels to the workers as its URDF file
            (see :meth:`Robot.__reduce__`), which they load again.
        targets: the targets, each (x, y, z) [mm].
        configuration: the start's joint values [deg] ([mm] for prismatic), for every target.
        base: the start's base (x [mm], y [mm], theta [deg]), for every target.
        footsteps: as for :func:`~mmagents.solve`.
        epsilon: stop each solve when f_Obj < epsilon [mm].
        max_iterations: the cap on each solve's accepted moves.
        broken: agents that never move, as for :func:`~mmagents.solve`.
        processes: worker processes; 1 (the default) solves in this process, 0 uses one per
            CPU core.
        progress: called with (targets done, targets in all) as solutions come in.

    Returns:
        One Solution per target, in the targets' order.

    Raises:
        MMAgentsError: on any bad input, before anything is solved.
    """
    goals = [finite_vector("target", target, size=3).tolist() for target in targets]
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 0:
        raise InvalidInput("processes", processes, "a whole number >= 0 (0: one per CPU core)")
    workers = processes or os.cpu_count() or 1
    options: dict[str, Any] = {"footsteps": footsteps, "broken": broken}
    settings: dict[str, Any] = {"epsilon": epsilon, "max_iterations": max_iterations}
    with Solver(robot, **options) as solver:  # also checks the options, here and now
        robot.state(configuration, base)  # and the start
        if workers == 1 or len(goals) <= 1:
            solutions = []
            for goal in goals:
                solutions.append(solver.solve(goal, configuration, base, **settings))
                if progress is not None:
                    progress(len(solutions), len(goals))
            return solutions
    return _in_processes(
        robot, goals, (configuration, base), options, settings, min(workers, len(goals)), progress
    )


def _in_processes(
    robot: Robot,
    goals: list[list[float]],
    start: tuple[ArrayLike | None, ArrayLike | None],
    options: dict[str, Any],
    settings: dict[str, Any],
    workers: int,
    progress: Callable[[int, int], None] | None,
) -> list[Solution]:
    import multiprocessing  # here: a plain solve needs neither
    from concurrent.futures import ProcessPoolExecutor, as_completed

    size = math.ceil(len(goals) / (workers * CHUNKS_PER_PROCESS))
    chunks = [(first, goals[first : first + size]) for first in range(0, len(goals), size)]
    solutions: list[Solution | None] = [None] * len(goals)
    done = 0
    context = multiprocessing.get_context("spawn")  # no fork of this process's threads
    with ProcessPoolExecutor(
        workers, mp_context=context, initializer=_start_worker, initargs=(robot, options)
    ) as pool:
        futures = {
            pool.submit(_solve_chunk, chunk, start, settings): first for first, chunk in chunks
        }
        for future in as_completed(futures):
            first, solved = futures[future], future.result()
            solutions[first : first + len(solved)] = solved
            done += len(solved)
            if progress is not None:
                progress(done, len(goals))
    return [solution for solution in solutions if solution is not None]


#: The worker process's Solver, made once by :func:`_start_worker`.
_worker_solver: Solver | None = None


def _start_worker(robot: Robot, options: dict[str, Any]) -> None:
    global _worker_solver
    _worker_solver = Solver(robot, **options)


def _solve_chunk(
    goals: Sequence[list[float]],
    start: tuple[ArrayLike | None, ArrayLike | None],
    settings: dict[str, Any],
) -> list[Solution]:
    assert _worker_solver is not None
    return [_worker_solver.solve(goal, *start, **settings) for goal in goals]
