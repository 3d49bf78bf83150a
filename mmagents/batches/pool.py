"""A pool of the compiled core's workers, solving many problems beside one Python thread."""

from __future__ import annotations

import math
import time
import weakref
from collections.abc import Callable, Generator, Sequence
from typing import TYPE_CHECKING, Any

from mmagents.foundation.errors import InvalidInput
from mmagents.problem.spec import SolveSpec, whole_number
from mmagents.runtimes.compiled import CORE_POLICIES, CompiledRuntime
from mmagents.solving.solve import AttemptAsked, Solver

if TYPE_CHECKING:
    from mmagents.problem.solution import Solution
    from mmagents.robot.joints import State
    from mmagents.scene.collisions import World


class CorePool:
    """The core's workers, solving many problems beside one Solver's Python.

    ``workers`` workers run the attempts, each with a Team (and a twin of each World met)
    of its own: ``workers - 1`` threads of the core, and the calling thread. That thread
    alone runs the solves' Python (:meth:`~mmagents.Solver.solving`: their checks,
    restarts and Solutions). It gives the workers the attempts of several solves under way,
    takes their outcomes back as they finish and, while none has, runs a waiting attempt
    itself. The core's threads never hold the GIL and no other thread runs Python, so no
    thread waits for another's Python. Each Solution is the one
    :meth:`~mmagents.Solver.solve` gives (:func:`~mmagents.solve_many` uses a pool for
    ``workers=``)::

        with Solver(robot, footsteps="exact") as solver, CorePool(solver, 2) as pool:
            solutions = pool.solve_all(specs)

    Raises:
        InvalidInput: the core does not run the solver's attempts (:meth:`runs`), or
            ``workers`` is not a whole number >= 1.
    """

    #: Solves under way for each worker: one computing, and more waiting, enough that a
    #: worker still finds one while the calling thread runs a long attempt (a UR5 pose
    #: attempt takes 79 us at the median and up to 24 ms) or its Python.
    IN_FLIGHT = 64

    def __init__(self, solver: Solver, workers: int) -> None:
        runtime = solver.runtime
        if not CorePool.runs(solver):
            raise InvalidInput(
                "footstep policy and runtime",
                f"{solver.footsteps.policy} on {type(runtime).__name__}",
                f"one of {', '.join(CORE_POLICIES)} on CompiledRuntime (the core's)",
            )
        assert isinstance(runtime, CompiledRuntime)
        self.workers = whole_number("workers", workers, 1)
        self._solver, self._runtime = solver, runtime
        self._pool = runtime.pool(self.workers)
        self._twins: weakref.WeakKeyDictionary[World, list[Any]] = weakref.WeakKeyDictionary()
        self._starts: dict[int, State] = {}  # each solve's attempt now running, by its place

    @staticmethod
    def runs(solver: Solver) -> bool:
        """Whether the core runs ``solver``'s attempts: compiled, a policy the core has."""
        runtime = solver.runtime
        return isinstance(runtime, CompiledRuntime) and runtime.runs_attempts

    def __enter__(self) -> CorePool:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """The workers stopped and joined (an attempt under way finished, the rest dropped)."""
        self._pool.close()

    def solve_all(
        self, specs: Sequence[SolveSpec], progress: Callable[[int, int], None] | None = None
    ) -> list[Solution]:
        """Each problem's Solution, in the problems' order.

        ``progress`` is called with (problems done, problems in all) as each one ends.
        Whatever a solve (or ``progress``) raises closes the pool: its attempts under way
        are dropped, and the pool solves no more.
        """
        try:
            return self._solved(specs, progress)
        except BaseException:
            self.close()
            raise

    def _solved(
        self, specs: Sequence[SolveSpec], progress: Callable[[int, int], None] | None
    ) -> list[Solution]:
        solutions: dict[int, Solution] = {}
        solving: dict[int, Generator[AttemptAsked, Any, Solution]] = {}
        upcoming = iter(range(len(specs)))

        def begin() -> None:
            index = next(upcoming, None)
            if index is not None:
                solving[index] = self._solver.solving(specs[index])
                self._submit(index, next(solving[index]))

        for _ in range(self.workers * self.IN_FLIGHT):
            begin()
        while self._pool.pending():
            index, result = self._pool.next()
            found = self._runtime.outcome_of(result, self._starts.pop(index))
            try:
                asked = solving[index].send(found)
            except StopIteration as solved:
                del solving[index]
                solutions[index] = solved.value
                if progress is not None:
                    progress(len(solutions), len(specs))
                begin()
            else:
                self._submit(index, asked)
        assert len(solutions) == len(specs), "a solve neither ended nor asked for an attempt"
        return [solutions[index] for index in range(len(specs))]

    def _submit(self, index: int, asked: AttemptAsked) -> None:
        """Solve ``index``'s attempt, for the first worker free."""
        attempt = asked.attempt
        q = self._solver.q_of(attempt.start)
        given = self._runtime.arguments(attempt, q, asked.heights, asked.active, asked.budget)
        worlds = [] if attempt.world is None else self._twins_of(attempt.world)
        seconds = math.inf if asked.deadline is None else asked.deadline - time.perf_counter()
        self._pool.submit(index, *given, worlds, attempt.clearance, seconds)
        self._starts[index] = attempt.start

    def _twins_of(self, world: World) -> list[Any]:
        """A compiled twin of ``world``'s checks for each worker (each measures on its own)."""
        twins = self._twins.get(world)
        if twins is None:
            twins = self._twins[world] = CompiledRuntime.twins(world, self.workers)
        return twins


__all__ = ["CorePool"]
