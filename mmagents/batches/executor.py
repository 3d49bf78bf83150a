"""One executor for many independent jobs: this process, local processes, or a Dask cluster.

:func:`solve_many` and the footstep study hand it their jobs. A job's function runs in a
worker, where :func:`worker_solver` keeps one :class:`~mmagents.Solver` per robot, footsteps
and breakdown (and :func:`worker_robot` one robot per spec), so the agents are spawned once
per worker, not once per job.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

from mmagents.foundation.errors import InvalidInput

if TYPE_CHECKING:
    from mmagents.agents.breakdown import Breakdown
    from mmagents.agents.footsteps import Footsteps
    from mmagents.robot.robot import Robot
    from mmagents.robot.source import RobotSpec
    from mmagents.solving.solve import Solver

Job = TypeVar("Job")
Result = TypeVar("Result")

#: How long a Dask scheduler may take to answer [s].
SCHEDULER_TIMEOUT_S = 10

#: The local process pools running now, each stopped by :func:`stop_workers`.
_POOLS: set[Any] = set()
_POOLS_LOCK = threading.Lock()


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def stop_workers() -> None:
    """Terminate the worker processes of every local pool running now (the app stops).

    Their jobs' results are lost: :func:`run_each` raises for them. Takes no lock that a
    signal handler could deadlock on (a snapshot of the pools is one step under the GIL).
    """
    for pool in list(_POOLS):
        _terminate(pool)


def _terminate(pool: Any) -> None:
    """Kill ``pool``'s worker processes now, rather than wait for their running jobs."""
    # ProcessPoolExecutor has no public way before Python 3.14 (terminate_workers).
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.terminate()


def run_each(
    function: Callable[[Job], Result],
    jobs: Sequence[Job],
    *,
    processes: int = 1,
    scheduler: str | None = None,
    start_method: str | None = "spawn",
) -> Iterator[tuple[int, Result]]:
    """``function`` applied to each job; yields (the job's index, its result) as each ends.

    Args:
        function: a module-level function (it travels to the workers by name).
        jobs: the jobs, each picklable.
        processes: local worker processes; 1 runs here, in order.
        scheduler: a Dask distributed scheduler address (``tcp://host:8786``) instead of
            local processes; needs ``pip install 'mmagents[dask]'``.
        start_method: how local workers start ("spawn", "fork", "forkserver"; None: the
            platform's). "spawn", the default, forks no thread of the caller.

    Raises:
        InvalidInput: the scheduler cannot be reached, or Dask is not installed.
        MMAgentsError: a job's own error, as the job raised it (errors pickle intact).
    """
    if not jobs:
        return
    if scheduler is not None:
        yield from _on_dask(function, jobs, scheduler)
    elif processes == 1:
        for index, job in enumerate(jobs):
            yield index, function(job)
    else:
        yield from _on_processes(function, jobs, processes, start_method)


def _on_processes(
    function: Callable[[Job], Result],
    jobs: Sequence[Job],
    processes: int,
    start_method: str | None,
) -> Iterator[tuple[int, Result]]:
    import multiprocessing  # here: a solve in this process needs neither
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context(start_method)
    with ProcessPoolExecutor(min(processes, len(jobs)), mp_context=context) as pool:
        with _POOLS_LOCK:
            _POOLS.add(pool)
        futures = {pool.submit(function, job): index for index, job in enumerate(jobs)}
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        except BaseException:
            # A job failed, or the caller stopped (a cancelled study, Ctrl-C): the other
            # jobs' results are of no use, so the workers do not finish them.
            for future in futures:
                future.cancel()
            _terminate(pool)
            raise
        finally:
            with _POOLS_LOCK:
                _POOLS.discard(pool)


def _on_dask(
    function: Callable[[Job], Result], jobs: Sequence[Job], scheduler: str
) -> Iterator[tuple[int, Result]]:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise InvalidInput(
            "scheduler", scheduler, "Dask installed: pip install 'mmagents[dask]'"
        ) from None
    try:
        client = Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise InvalidInput("scheduler", scheduler, f"a reachable Dask scheduler ({exc})") from None
    with client:
        futures = client.map(function, list(jobs), pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        for future in dask_completed(futures):
            yield index[future.key], future.result()


#: How many robots and Solvers a worker keeps (the latest used): a study's grid of 27
#: combinations x 3 cases fits; a long-lived process (the app) does not grow without end.
KEPT_ROBOTS = 8
KEPT_SOLVERS = 128

#: This worker's robots and Solvers, made on first use.
_ROBOTS: OrderedDict[RobotSpec, Robot] = OrderedDict()
_SOLVERS: OrderedDict[tuple[RobotSpec, str, Breakdown], Solver] = OrderedDict()


def worker_robot(spec: RobotSpec) -> Robot:
    """This worker's robot for ``spec``, loaded once (while it is among the latest used)."""
    robot = _ROBOTS.get(spec)
    if robot is None:
        robot = _ROBOTS[spec] = spec.load()
        while len(_ROBOTS) > KEPT_ROBOTS:
            _ROBOTS.popitem(last=False)
    _ROBOTS.move_to_end(spec)
    return robot


def worker_solver(spec: RobotSpec, footsteps: Footsteps, broken: Breakdown) -> Solver:
    """This worker's Solver for the robot, footsteps and broken agents, spawned once."""
    from mmagents.solving.solve import Solver

    key = (spec, repr(footsteps), broken)
    solver = _SOLVERS.get(key)
    if solver is None:
        solver = _SOLVERS[key] = Solver(worker_robot(spec), footsteps=footsteps, broken=broken)
        while len(_SOLVERS) > KEPT_SOLVERS:
            _SOLVERS.popitem(last=False)[1].close()
    _SOLVERS.move_to_end(key)
    return solver
