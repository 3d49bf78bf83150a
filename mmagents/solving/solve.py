"""``solve``: the whole method of the paper in one call; :class:`Solver` for many problems."""

from __future__ import annotations

import functools
import math
import operator
import time
from collections.abc import Callable, Generator, Iterable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, cast

import numpy as np

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.footsteps import PAPER_FOOTSTEPS, Footsteps
from mmagents.agents.runtime import Attempt
from mmagents.agents.supervisor import Outcome, Reported, Supervisor
from mmagents.agents.team import TeamPlan
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.units import length_from_si, lengths_from_si, point_from_si, rads_to_deg
from mmagents.problem.metres import warn_if_metres
from mmagents.problem.solution import Solution, Status, Step, made_at_once
from mmagents.problem.spec import OPTION_NAMES, SolveSpec, checked_robot, positive
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.robot import Robot
from mmagents.robot.rotations import rpy_deg
from mmagents.robot.workspace import z_range
from mmagents.solving.attempts import Attempts, pose_result
from mmagents.solving.choose import RUNTIME_OPTION_NAMES, RUNTIMES, RuntimeOptions, make_runtime
from mmagents.solving.options import (
    DEFAULT_RESTARTS,
    check_progress,
    checked_broken,
    footsteps_of,
)
from mmagents.solving.restarts import clear_start
from mmagents.solving.trace import message_record

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from mmagents.agents.runtime import Runtime
    from mmagents.robot.joints import State
    from mmagents.scene.collisions import StartChecks, World

__all__ = [
    "DEFAULT_RESTARTS",
    "RUNTIMES",
    "Solver",
    "checked_world",
    "make_runtime",
    "solve",
    "solve_spec",
    "warn_if_metres",
]

#: The statuses of an attempt that ended short of epsilon, after which a restart may follow.
_RESTARTABLE = (Status.NO_IMPROVING_MOVE, Status.STALLED)


def solve(
    robot: Robot,
    target: ArrayLike,
    configuration: ArrayLike | None = None,
    base: ArrayLike | None = None,
    *,
    footsteps: Footsteps | Iterable[float] | str = PAPER_FOOTSTEPS,
    broken: Iterable[str | int] | str | None = None,
    progress: Callable[[int, float], None] | None = None,
    max_seconds: float | None = None,
    **options: Any,
) -> Solution:
    """Drive the robot's end-effector to ``target`` with the paper's agents.

    The problem (the target, the start and the problem's options) is one
    :class:`~mmagents.SolveSpec` (:meth:`SolveSpec.from_user_units`); the team (footsteps,
    breakdown) a :class:`Solver`, spawned for this one solve (keep one for many); where the
    agents run, a runtime (:class:`~mmagents.solving.choose.RuntimeOptions`).

    Args:
        robot: the robot, e.g. ``Robot.load("robuter_ulm")``.
        target: (x, y, z) [mm] in the world frame.
        configuration: initial joint values [deg] ([mm] for prismatic); default zero.
        base: initial base (x [mm], y [mm], theta [deg]); default the origin.
        footsteps: a :class:`Footsteps`, a (joint [deg], translation [mm], rotation [deg])
            triple, or a policy's name; default the paper's {1, 5, 1}.
        broken: agents that never move: joint names, 1-based joint indices, "base", or a
            preset name ("none", "joints_3_4", "base").
        progress: called after each accepted move with the iterations so far and f_Obj
            [mm] (the CLI draws a progress bar with it).
        max_seconds: a time budget [s]: no round begins past it (status ``time_limit``).
        **options: the problem's options, :class:`~mmagents.SolveOptions`'s fields, each
            documented there with its unit and default (``epsilon`` [mm],
            ``max_iterations``, ``restarts``, ``seed``, ``orientation``, ``epsilon_rot``
            [deg], ``pose_weight`` [mm/rad], ``free_axis``, ``scene``, ``margin`` [mm],
            ``self_collision``, ``srdf``); and the runtime's,
            :class:`~mmagents.solving.choose.RuntimeOptions`'s fields (``runtime``,
            ``record_trace``, ``round_timeout`` [s], ``xmpp``, ``remote_agents``, ``team``,
            ``password``, ``ca``, ``insecure``), ``runtime`` also a runtime object
            (:mod:`mmagents.runtimes`).

    Raises:
        MMAgentsError: on any bad input (the subclass names the value and valid choices).

    Warns:
        UnitsWarning: the target looks as if it were given in metres (see
            ``warn_if_metres``).
    """
    started = time.perf_counter()
    check_progress(progress)
    runtime = _runtime_of(options)
    steps = footsteps_of(footsteps)
    spec = SolveSpec.from_user_units(robot, target, configuration, base, **options)
    return solve_spec(
        robot,
        spec,
        footsteps=steps,
        broken=broken,
        progress=progress,
        runtime=runtime,
        started=started,
        max_seconds=max_seconds,
    )


def _runtime_of(options: dict[str, Any]) -> Runtime | RuntimeOptions:
    """The runtime options among ``options`` (taken out of it), or the runtime object given.

    Raises:
        InvalidInput: a keyword that is neither a problem's nor a runtime's option, or a
            runtime option beside a runtime object (which is made already).
    """
    given = options.pop("runtime", "local")
    where = {name: options.pop(name) for name in RUNTIME_OPTION_NAMES if name in options}
    unknown = sorted(name for name in options if name not in OPTION_NAMES)
    if unknown:
        valid = ", ".join((*RUNTIME_OPTION_NAMES, *OPTION_NAMES))
        raise InvalidInput("option", unknown[0], f"one of: {valid}")
    if isinstance(given, str):
        return RuntimeOptions(runtime=given, **where)
    if not _is_runtime(given):
        raise InvalidInput("runtime", given, "'local', 'spade' or a runtime object")
    defaults = RuntimeOptions()
    for name, value in where.items():
        if value != getattr(defaults, name):
            raise InvalidInput(name, value, "no runtime option beside a runtime object")
    return cast("Runtime", given)


def solve_spec(
    robot: Robot,
    spec: SolveSpec,
    *,
    footsteps: Footsteps | Iterable[float] | str = PAPER_FOOTSTEPS,
    broken: Breakdown | Iterable[str | int] | str | None = None,
    progress: Callable[[int, float], None] | None = None,
    runtime: Runtime | RuntimeOptions | None = None,
    started: float | None = None,
    max_seconds: float | None = None,
) -> Solution:
    """Solve the problem ``spec`` with a team spawned for it: what :func:`solve` runs.

    Args:
        robot: the robot.
        spec: the problem.
        footsteps: as for :func:`solve`.
        broken: as for :func:`solve`, or a :class:`Breakdown`.
        progress: as for :func:`solve`.
        runtime: where the agents run: a runtime object, or the options of one; None:
            rounds as direct calls in this process.
        started: when the solve began, as :func:`time.perf_counter` (default now).
        max_seconds: as for :meth:`Solver.solve`.

    Raises:
        MMAgentsError: on any bad input.
    """
    started = time.perf_counter() if started is None else started
    checked_robot(robot)
    steps = footsteps_of(footsteps)
    breakdown = checked_broken(robot, broken)
    if isinstance(runtime, RuntimeOptions):
        runtime = make_runtime(robot, runtime)
    elif runtime is not None and not _is_runtime(runtime):
        raise InvalidInput("runtime", runtime, "a runtime object, RuntimeOptions or None")
    with Solver(robot, footsteps=steps, broken=breakdown, runtime=runtime) as solver:
        return solver.solve(spec, progress, started, max_seconds)


_FIRST, _SECOND, _THIRD = map(operator.itemgetter, range(3))
#: How many starts' heights a Solver keeps.
_STARTS_KEPT = 64
#: A Step from its fields, unchecked (a solve's own values).
_STEP = functools.partial(tuple.__new__, Step)


def _reported(best: Outcome) -> Reported:
    """The attempt's steps in the user's units, and its start's distance and angle.

    As the runtime made them (the compiled core), or made here from the Outcome's SI steps
    and errors, by maps in C: a solve may have thousands.
    """
    if best.reported is not None:
        return best.reported
    if best.errors:  # a pose target: its f_Obj was the pose cost
        distances = lengths_from_si(map(_FIRST, best.errors))
        angles = cast("list[float | None]", rads_to_deg(map(_SECOND, best.errors)))
    else:
        distances = lengths_from_si([best.f_obj_init, *map(_THIRD, best.steps)])
        angles = [None] * len(distances)
    agents = map(_FIRST, best.steps)
    moves = map(_SECOND, best.steps)
    steps = tuple(map(_STEP, zip(agents, moves, distances[1:], angles[1:], strict=True)))
    return Reported(steps, distances[0], angles[0])


def _is_runtime(runtime: object) -> bool:
    """Whether ``runtime`` is a runtime object (it connects and closes)."""
    return all(hasattr(runtime, m) for m in ("connect", "close"))


def _finite_mm(length: float | None) -> float | None:
    """A length [m] in [mm], or None for none or an infinite one (an empty scene's)."""
    return None if length is None or not math.isfinite(length) else length_from_si(length)


def _start_checks(runtime: Runtime, world: World | None) -> StartChecks | None:
    """How a restart checks the start it draws; None without a world.

    The runtime's way where it has one (the compiled twin's), else ``world`` itself.
    """
    if world is None:
        return None
    start_checks = getattr(runtime, "start_checks", None)
    return world if start_checks is None else cast("StartChecks", start_checks(world))


def checked_world(robot: Robot, spec: SolveSpec) -> tuple[World | None, float | None]:
    """The World of ``spec`` (built once per robot and world) and its start's clearance [m].

    The one place a solve's World is built and its start checked: every solve (a
    :class:`Solver`'s, :func:`~mmagents.solve_many`'s, a study's, solve-target's and the
    app's) comes here. The CLI's ``view`` and the app's scene pages, which draw a start in
    collision in red, build theirs unchecked (``SolveRequest.world``).

    Returns:
        (None, None) without a world.

    Raises:
        InCollision: the start is within the margin, or in self-contact.
    """
    if spec.world is None:
        return None, None
    from mmagents.scene.collisions import World

    world = World.of(robot, spec.world)
    return world, world.check_start(robot.q(spec.start))


class AttemptAsked(NamedTuple):
    """An attempt a solve needs run, as :meth:`mmagents.Solver.solving` yields it."""

    attempt: Attempt
    #: The reachable heights (z_min, z_max) [m].
    heights: tuple[float, float]
    #: The active agents, in tie-break order.
    active: tuple[str, ...]
    #: The attempt's budget of accepted moves.
    budget: int
    #: Told the moves so far and f_Obj [m] after each accepted move, or None.
    on_move: Callable[[int, float], None] | None
    #: A :func:`time.perf_counter` time [s] no round begins at or past, or None.
    deadline: float | None


class Solver:
    """One robot's agents, spawned once, solving one problem after another.

    :func:`solve` makes one per call. Keep one to pay for the agents' setup once over many
    problems (or use :func:`solve_many`); each :meth:`solve` starts from agents that have
    forgotten the last one, so it returns what :func:`solve` returns for the same input::

        with Solver(robot, footsteps=Footsteps(policy="exact")) as solver:
            solutions = [solver.solve(SolveSpec.from_user_units(robot, t)) for t in targets]

    Args:
        robot: the robot.
        footsteps: as for :func:`solve`.
        broken: as for :func:`solve`, or a :class:`Breakdown`.
        runtime: where the agents live (:mod:`mmagents.runtimes`); default rounds as
            direct calls in this process. The Solver connects it and closes it.

    Raises:
        MMAgentsError: on bad footsteps or breakdown.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        footsteps: Footsteps | Iterable[float] | str = PAPER_FOOTSTEPS,
        broken: Breakdown | Iterable[str | int] | str | None = None,
        runtime: Runtime | None = None,
    ) -> None:
        from mmagents.runtimes.compiled import default_runtime

        self.robot = checked_robot(robot)
        if runtime is not None and not _is_runtime(runtime):
            raise InvalidInput("runtime", runtime, "a runtime object (mmagents.runtimes), or None")
        self.runtime: Runtime = runtime or default_runtime()
        try:
            self.footsteps = footsteps_of(footsteps)
            self.broken = checked_broken(robot, broken)
            self.plan = TeamPlan.of(robot, self.broken)
            self.runtime.connect(robot, self.plan, self.footsteps)
        except BaseException:
            self.runtime.close()  # the embedded server, the agents' hosts: stop them
            raise
        self._kinematics = Kinematics.of_thread(robot)
        self._z_range = z_range(robot)
        #: The reachable heights from each start met (a Solver's specs share theirs).
        self._heights_from: dict[State, tuple[float, float]] = {}
        self._start_q: tuple[State, Any] | None = None
        self._broken = tuple(sorted(self.plan.broken))

    def __enter__(self) -> Solver:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the runtime (its threads, server or hosts) and let go of the agents."""
        self.runtime.close()

    def solve(
        self,
        spec: SolveSpec,
        progress: Callable[[int, float], None] | None = None,
        started: float | None = None,
        max_seconds: float | None = None,
    ) -> Solution:
        """Solve ``spec`` with this Solver's agents.

        Args:
            spec: the problem (:meth:`SolveSpec.from_user_units` makes one).
            progress: called after each accepted move with the iterations so far (every
                attempt's) and f_Obj [mm].
            started: when the solve began, as :func:`time.perf_counter` (default now).
            max_seconds: a time budget [s] from ``started``: no round begins past it (the
                Solution is then ``time_limit``'s, the best attempt's so far). A budget is
                the machine's: a Solution within one is not reproducible move for move.

        Raises:
            InvalidInput: ``spec`` is not a SolveSpec.
            InCollision: the start is within the world's margin.
        """
        solving = self.solving(spec, progress, started, max_seconds)
        asked = next(solving)
        while True:
            found = self._attempt(*asked)  # what it raises (a StopIteration too) goes up
            try:
                asked = solving.send(found)
            except StopIteration as solved:
                return cast("Solution", solved.value)

    def solving(
        self,
        spec: SolveSpec,
        progress: Callable[[int, float], None] | None = None,
        started: float | None = None,
        max_seconds: float | None = None,
    ) -> Generator[AttemptAsked, tuple[Outcome, float | None], Solution]:
        """:meth:`solve`, step by step: the attempts yielded, their outcomes sent back.

        It yields each attempt it needs run, is sent that attempt's outcome and least
        clearance [m] (or None), and returns the Solution.

        :meth:`solve` runs each attempt here and now; a pool of the
        compiled core's workers (:class:`~mmagents.batches.pool.CorePool`) runs the
        attempts of many solves at once, taken in turn from their generators.

        Raises:
            as :meth:`solve`, from the first ``next()``.
        """
        started = time.perf_counter() if started is None else started
        check_progress(progress)
        deadline = None
        if max_seconds is not None:
            deadline = started + positive("max_seconds", max_seconds, "[s]")
        if not isinstance(spec, SolveSpec):
            raise InvalidInput("spec", spec, "a SolveSpec (SolveSpec.from_user_units makes one)")
        heights = self._heights(spec)  # the start checked first
        spec = spec.weighed(self.robot)
        restarts = spec.restarts
        if restarts is None:
            restarts = DEFAULT_RESTARTS.get(self.footsteps.policy, 0)
        robot, runtime, start = self.robot, self.runtime, spec.start
        attempts = Attempts(progress)
        active = self.plan.names
        rng: np.random.Generator | None = None  # made when a restart needs it
        world, clearance = checked_world(robot, spec)
        checks: StartChecks | None = None  # found at the first restart
        attempt = Attempt(spec, start, world, clearance)
        while True:
            # The iteration limit holds for all the attempts together.
            budget = spec.max_iterations - attempts.iterations
            outcome, clear = yield AttemptAsked(
                attempt, heights, active, budget, attempts.on_move, deadline
            )
            attempts.add(outcome, attempt.start, runtime, clear)
            if (
                attempts.restarts == restarts
                or attempts.iterations >= spec.max_iterations
                or outcome.status not in _RESTARTABLE
                or (deadline is not None and time.perf_counter() >= deadline)
            ):
                break
            failed = {f.agent for f in attempts.failures}
            active = tuple(name for name in active if name not in failed)
            rng = rng or np.random.default_rng(spec.seed)
            movable = [m.joint for m in self.plan.members if m.joint is not None]
            checks = checks or _start_checks(runtime, world)
            drawn, clearance = clear_start(robot, start, movable, rng, checks)
            if drawn is None:
                break  # no collision-free start drawn: no more restarts
            attempt = attempt._replace(start=drawn, clearance=clearance)
            attempts.restarts += 1
        return self._solution(spec, attempts, heights, started)

    def _attempt(
        self,
        attempt: Attempt,
        heights: tuple[float, float],
        active: tuple[str, ...],
        budget: int,
        on_move: Callable[[int, float], None] | None,
        deadline: float | None = None,
    ) -> tuple[Outcome, float | None]:
        """One attempt's outcome and, with a world, its least clearance [m].

        In the compiled core where the runtime has one that runs it
        (:meth:`~mmagents.runtimes.compiled.CompiledRuntime.run_attempt`, which gives both,
        or None), else by a Supervisory agent over the runtime's agents. The problem goes
        whole, once an attempt: the supervisor's run begins the runtime with it.
        """
        run_attempt = getattr(self.runtime, "run_attempt", None)
        if run_attempt is not None:
            q = self.q_of(attempt.start)
            compiled = run_attempt(attempt, q, heights, active, budget, on_move, deadline)
            if compiled is not None:
                return cast("tuple[Outcome, float | None]", compiled)
        controls = self.plan.controls
        supervisor = Supervisor(self._kinematics, heights, active, controls, self.runtime)
        run = supervisor.run(attempt, budget, on_move, deadline)
        return run, supervisor.clearance

    def q_of(self, start: State) -> Any:
        """The configuration vector of ``start``; the last one's again for the same object.

        (Kept by identity, not equality: ``-0.0 == 0.0``, and an equal start's q may differ
        in a zero's sign. The robot's default start is one object.) Read, never written.
        """
        kept = self._start_q
        if kept is None or kept[0] is not start:
            kept = self._start_q = (start, self.robot.q(start))
        return kept[1]

    def _heights(self, spec: SolveSpec) -> tuple[float, float]:
        """The reachable heights [m], the start's included; warns of a target in metres.

        The start is checked to be the robot's first (a spec made in SI may be another
        robot's), once per start: the heights are kept for the next spec from it.
        """
        heights = self._heights_from.get(spec.start)
        if heights is None:
            self.robot.check_state(spec.start)
            start_z = float(self.robot.effector(spec.start)[2])
            heights = (min(self._z_range[0], start_z), max(self._z_range[1], start_z))
            if len(self._heights_from) >= _STARTS_KEPT:
                self._heights_from.clear()
            self._heights_from[spec.start] = heights
        warn_if_metres(spec.target, heights)
        return heights

    def _end(
        self,
        state: State,
        effector: Sequence[float] | None,
        rpy: tuple[float, float, float] | None,
    ) -> tuple[Sequence[float], tuple[float, float, float]]:
        """The effector's position [m] and roll, pitch, yaw [deg] at ``state``.

        As the runtime found them (the core: the same Pinocchio calls at the same q), else
        found here.
        """
        if effector is not None and rpy is not None:
            return effector, rpy
        end, rotation = self._kinematics.placement(self.robot.q(state))
        return end.tolist(), rpy_deg(rotation)

    def _solution(
        self,
        spec: SolveSpec,
        attempts: Attempts,
        heights: tuple[float, float],
        started: float,
    ) -> Solution:
        robot, best = self.robot, attempts.best
        assert best is not None
        steps, first_mm, first_deg, made_at, made_rpy = _reported(best)
        last_mm, last_deg = first_mm, first_deg
        if steps:
            last_mm, last_deg = steps[-1].f_obj_mm, steps[-1].orientation_error_deg
        effector, rpy = self._end(best.state, made_at, made_rpy)
        pose = None
        if spec.orientation is not None:
            pose = pose_result(spec, first_deg, last_deg, rpy)
        fields = {
            "status": best.status,
            "f_obj_init_mm": first_mm,
            "f_obj_mm": last_mm,
            "iterations": attempts.iterations,
            "moves": best.moves,
            "effector_mm": point_from_si(effector),
            "base": robot.base_paper(best.state),
            "configuration": robot.configuration_deg(best.state),
            "initial": attempts.best_start or spec.start,
            "final": best.state,
            "trajectory": best.trajectory,
            "steps": steps,
            "message_counts": {k: v for k, v in attempts.counts.items() if v},
            "agents": self.plan.names,
            "broken": self._broken,
            "idle": self.plan.idle,
            "z_range_mm": (length_from_si(heights[0]), length_from_si(heights[1])),
            "epsilon_mm": length_from_si(spec.epsilon),
            "failed": tuple(attempts.failures),
            "rounds": attempts.rounds,
            "wall_time_s": time.perf_counter() - started,
            "joint_names": robot.joint_names,
            "joint_units": robot.joint_units,
            "trace": tuple(
                message_record(i, m, robot.joints) for i, m in enumerate(attempts.trace, 1)
            )
            if attempts.trace
            else (),
            "dropped": tuple(attempts.dropped),
            "restarts": attempts.restarts,
            "pose": pose,
            "min_distance_mm": _finite_mm(attempts.best_clearance),
        }
        return made_at_once(Solution, fields)  # set at once: Solution(**fields)
