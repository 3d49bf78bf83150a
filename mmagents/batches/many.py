"""``solve_many``: many problems for one robot, the agents spawned once (per worker)."""

from __future__ import annotations

import contextlib
import gc
import math
import os
import threading
from collections.abc import Callable, Iterable, Iterator
from typing import NamedTuple

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.footsteps import PAPER_FOOTSTEPS, Footsteps
from mmagents.batches.executor import run_each, worker_solver
from mmagents.batches.pool import CorePool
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
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Solution]:
    """Solve each problem with one team, its agents spawned once (per worker).

    Equal to ``[solve(...) for each problem]`` (wall times aside), for less: one
    :class:`~mmagents.Solver` per worker serves every problem. While it solves in this
    process, Python's cycle collector is paused (as ``timeit`` pauses it): its solves
    make no reference cycles, and a full collection would hold the Python thread the
    core's workers wait on (:class:`~mmagents.CorePool`). Many targets from one start are
    one template spec aimed at each (:meth:`SolveSpec.aimed_at`)::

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
        workers: threads of this process, each with a Solver of its own; 1 (the default)
            solves in the calling thread, 0 uses one per CPU core. No process starts: the
            calling thread and ``workers - 1`` threads of the compiled core
            (:class:`~mmagents.batches.pool.CorePool`) run the attempts without the
            GIL, and the calling thread alone the solves' Python (the Python agents'
            rounds hold the GIL, and gain nothing from threads). Not with ``processes``
            or ``scheduler``.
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
    threads = _threads(workers, processes, scheduler)
    workers = processes or os.cpu_count() or 1
    steps, breakdown = footsteps_of(footsteps), checked_broken(robot, broken)
    _check_starts(robot, problems)
    if threads > 1 and len(problems) > 1:
        with collector_paused():
            return _on_threads(robot, problems, steps, breakdown, threads, progress)
    if scheduler is None and (workers == 1 or len(problems) <= 1):
        solutions = []
        with collector_paused(), Solver(robot, footsteps=steps, broken=breakdown) as solver:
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


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cycle collector paused while a batch solves here, as ``timeit`` pauses it.

    A solve makes no reference cycles (``tests/test_batch.py`` checks it), so a collection
    in a batch frees nothing; yet a full one, tens of milliseconds on a large heap, holds
    the one Python thread that gives the core's workers their attempts
    (:class:`~mmagents.batches.pool.CorePool`), and they wait. The collector runs
    again after the batch (if it ran before it), whatever the batch raised.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _threads(workers: int, processes: int, scheduler: str | None) -> int:
    """How many threads ``workers`` asks for (0: one per core), checked against the rest.

    Raises:
        InvalidInput: not a whole number >= 0, or beside processes or a scheduler.
    """
    whole_number("workers", workers, expected="a whole number >= 0 (0: one per CPU core)")
    threads = workers or os.cpu_count() or 1
    if threads > 1 and (processes != 1 or scheduler is not None):
        raise InvalidInput("workers", workers, "1 with processes or a scheduler (one or the other)")
    return threads


def _on_threads(
    robot: Robot,
    problems: list[SolveSpec],
    footsteps: Footsteps,
    broken: Breakdown,
    threads: int,
    progress: Callable[[int, int], None] | None,
) -> list[Solution]:
    """The problems solved on ``threads`` threads.

    Where the core runs the attempts, this thread and ``threads - 1`` more run them, and
    this thread the solves' Python (a :class:`~mmagents.batches.pool.CorePool`);
    else ``threads`` Python threads, a Solver each, solve interleaved shares.
    """
    from concurrent.futures import ThreadPoolExecutor, as_completed

    threads = min(threads, len(problems))
    with Solver(robot, footsteps=footsteps, broken=broken) as solver:
        if CorePool.runs(solver):
            with CorePool(solver, threads) as cores:
                return cores.solve_all(problems, progress)
    solved: list[Solution | None] = [None] * len(problems)
    lock = threading.Lock()
    done = [0]

    def share(first: int) -> None:
        with Solver(robot, footsteps=footsteps, broken=broken) as solver:
            for index in range(first, len(problems), threads):
                solved[index] = solver.solve(problems[index])
                with lock:
                    done[0] += 1
                    if progress is not None:
                        progress(done[0], len(problems))

    with ThreadPoolExecutor(threads, thread_name_prefix="mmagents-solve") as pool:
        for future in as_completed([pool.submit(share, i) for i in range(threads)]):
            future.result()  # a share's error, raised here
    return [solution for solution in solved if solution is not None]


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
