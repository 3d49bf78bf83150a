"""Following a target: a sequence of targets (or one that moves), each solved from the last.

:func:`track` solves each target with the same agents (one :class:`~mmagents.Solver`),
from the state the previous one ended in, within a budget of accepted moves a target, the
base included and a scene kept clear of; no restarts (a restart draws a random start: a
jump). It returns each target's errors and solve time, the count of *flips* (consecutive
targets' states farther apart than the joints' velocity limits allow over the targets'
spacing in time), and one timed trajectory through every target's state
(:func:`~mmagents.motion.timed`; each target's own path shortened, never past a target).

Targets come as a sequence — (x, y, z) [mm], or ((x, y, z), orientation) with any of
:class:`~mmagents.Orientation`'s forms — or as a callable ``next_target(index, state)``
that returns the next one (None: done), for a target that moves. :func:`read_targets`
reads a CSV (header ``x,y,z`` [mm], optionally ``roll,pitch,yaw`` [deg]) or JSON file.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import read_input
from mmagents.motion.path import admitted, base_route, base_segment, length, segments, shortcut
from mmagents.motion.timing import Limits, Trajectory, timed
from mmagents.problem.pose import Orientation
from mmagents.problem.spec import SolveOptions, SolveSpec, positive

if TYPE_CHECKING:
    from pathlib import Path

    from numpy.typing import ArrayLike

    from mmagents.problem.solution import Solution
    from mmagents.robot.joints import State
    from mmagents.robot.robot import Robot
    from mmagents.scene.collisions import World
    from mmagents.solving.solve import Solver

#: A target: (x, y, z) [mm], or its position and an orientation.
Target = tuple[tuple[float, float, float], Orientation | None]
#: The most a targets file may hold [bytes], and the most targets.
MAX_TARGETS_BYTES, MAX_TARGETS = 10_000_000, 100_000
#: The default budget of accepted moves a target.
DEFAULT_BUDGET = 500
#: The default spacing in time of consecutive targets [s] (what a flip is judged against).
DEFAULT_PERIOD_S = 0.1


@dataclass(frozen=True)
class Tracked:
    """One target's outcome.

    Attributes:
        target_mm: its position (x, y, z) [mm].
        f_obj_mm: the effector's distance from it at the end [mm].
        orientation_error_deg: for a pose, the orientation error at the end [deg]; else None.
        status: how its solve ended.
        iterations: the moves accepted for it (a kept retry's, and its finish's).
        solve_time_s: how long its solve took [s].
        flipped: whether the state moved farther from the last target's than the limits
            allow over the targets' spacing (never for the first target, reached from the
            start).
    """

    target_mm: tuple[float, float, float]
    f_obj_mm: float
    orientation_error_deg: float | None
    status: str
    iterations: int
    solve_time_s: float
    flipped: bool

    def summary(self) -> dict[str, Any]:
        """As ``--json`` prints it."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Tracking:
    """What :func:`track` returns.

    Attributes:
        targets: each target's outcome, in order.
        states: the state each target's solve ended in.
        trajectory: the timed motion through them all (None when not asked for).
        start: where the robot began.
    """

    targets: tuple[Tracked, ...]
    states: tuple[State, ...]
    trajectory: Trajectory | None
    start: State

    @property
    def flips(self) -> int:
        """How many targets' states jumped farther than the limits allow (a new branch)."""
        return sum(t.flipped for t in self.targets)

    def within(self, epsilon_mm: float = 1.0, epsilon_deg: float = 1.0) -> float:
        """The fraction of the targets ended within ``epsilon_mm`` and ``epsilon_deg``."""
        if not self.targets:
            return 0.0
        ok = sum(
            t.f_obj_mm < epsilon_mm
            and (t.orientation_error_deg is None or t.orientation_error_deg < epsilon_deg)
            for t in self.targets
        )
        return ok / len(self.targets)

    def summary(self) -> dict[str, Any]:
        """The JSON-ready record: every target's figures, the flips, the trajectory's."""
        times = [t.solve_time_s for t in self.targets]
        return {
            "targets": [t.summary() for t in self.targets],
            "flips": self.flips,
            "within_1mm_1deg": self.within(),
            "median_solve_time_s": float(np.median(times)) if times else None,
            **({} if self.trajectory is None else {"trajectory": self.trajectory.summary()}),
        }


def track(
    robot: Robot,
    targets: Iterable[Any] | Callable[[int, State], Any],
    *,
    start: State | None = None,
    footsteps: Any = "exact",
    options: SolveOptions | None = None,
    max_iterations: int = DEFAULT_BUDGET,
    max_seconds: float | None = None,
    period: float = DEFAULT_PERIOD_S,
    trajectory: bool = True,
    limits: Limits | None = None,
    tolerance: tuple[float, float] = (1.0, 1.0),
    on_target: Callable[[int, Tracked], None] | None = None,
) -> Tracking:
    """Follow ``targets``: each solved from the state the last one ended in.

    Args:
        robot: the robot.
        targets: a sequence of targets, or ``next_target(index, state)`` returning each
            (None ends the tracking); a target is (x, y, z) [mm] or ((x, y, z), orientation).
        start: where the robot begins; default its default start.
        footsteps: the agents' footsteps (default exact).
        options: the problem's options (:class:`~mmagents.SolveOptions`: epsilon, the pose
            thresholds, a scene and its margin...); ``max_iterations`` and ``restarts`` are
            this function's own.
        max_iterations: the budget of accepted moves a target.
        max_seconds: a time budget a target [s], its retries included: no round begins
            past it (the target's status is then ``time_limit``); None: moves alone.
        period: the targets' spacing in time [s]: a flip is a joint (or the base) that moved
            between two targets' states by more than its velocity limit allows over it.
        trajectory: time the motion through every target (:func:`~mmagents.motion.timed`).
        limits: the limits the trajectory and the flips keep to (:meth:`Limits.of`).
        tolerance: how near a target [mm, deg] a state may end to be kept rather than one
            that flips: a target whose solve moves an agent too fast is solved again with
            that agent held (three times at most, ``RETRIES``).
        on_target: told each target's index and outcome once solved (progress).

    Raises:
        InvalidInput: a bad target (naming its index), option or budget.
    """
    from mmagents.solving.solve import checked_world

    period = positive("period", period, "[s]")
    if max_seconds is not None:
        max_seconds = positive("max_seconds", max_seconds, "[s]")
    limits = limits or Limits.of(robot)
    base = options or SolveOptions()
    state = start or robot.neutral_state()
    robot.check_state(state)
    next_target = targets if callable(targets) else _from(targets)
    records: list[Tracked] = []
    states: list[State] = []
    paths: list[list[State]] = []
    world: World | None = None
    with _Solvers(robot, footsteps, _tolerance(tolerance)) as solvers:
        index = 0
        while True:
            given = next_target(index, state)
            if given is None:
                break
            if index == MAX_TARGETS:
                raise InvalidInput("targets", index + 1, f"at most {MAX_TARGETS} targets")
            position, orientation = target_of(given, index)
            spec = _spec(robot, state, position, orientation, base, max_iterations)
            if index == 0:
                world, _ = checked_world(robot, spec)
                solvers.world = world
            started = time.perf_counter()
            # A flip is between consecutive targets: the first is reached from the start.
            done = solvers.solve(
                spec, limits, period if index > 0 else None, Budget(started, max_seconds)
            )
            record = _record(position, done, time.perf_counter() - started)
            records.append(record)
            states.append(done.solution.final)
            paths.append(done.path)
            if on_target is not None:
                on_target(index, record)
            state = done.solution.final
            index += 1
    first = start or robot.neutral_state()
    motion = _through(robot, first, paths, world, limits) if trajectory and states else None
    return Tracking(tuple(records), tuple(states), motion, first)


def _through(
    robot: Robot,
    first: State,
    paths: list[list[State]],
    world: World | None,
    limits: Limits,
) -> Trajectory:
    """One timed motion through every target's path, each shortened, never past a target.

    Its unsmoothed figures are the joined paths' own (each move timed in closed form).
    """
    kept, raw = [first], [first]
    for path in paths:
        kept += shortcut(robot, path, world, limits.duration)[1:]
        raw += path[1:]
    motion = timed(robot, kept, smooth=False, world=world, limits=limits)
    moves = segments(raw)
    return dataclasses.replace(
        motion,
        unsmoothed_duration=sum(limits.duration(s) for s in moves),
        unsmoothed_length=length(moves),
    )


def _tolerance(tolerance: tuple[float, float]) -> tuple[float, float]:
    try:
        millimetres, degrees = tolerance
    except (TypeError, ValueError):
        raise InvalidInput("tolerance", tolerance, "(mm, deg): two positive numbers") from None
    return positive("tolerance", millimetres, "[mm]"), positive("tolerance", degrees, "[deg]")


def _record(position: tuple[float, float, float], done: Done, elapsed: float) -> Tracked:
    solution = done.solution
    return Tracked(
        position,
        solution.f_obj_mm,
        solution.orientation_error_deg,
        solution.status.value,
        done.iterations,
        elapsed,
        done.flipped,
    )


def _from(targets: Iterable[Any]) -> Callable[[int, State], Any]:
    found: Iterator[Any] = iter(targets)

    def next_target(_index: int, _state: State) -> Any:
        return next(found, None)

    return next_target


def _path(solution: Solution) -> list[State]:
    return [solution.initial, *solution.trajectory]


def target_of(given: Any, index: int) -> Target:
    """A target's position [mm] and orientation, checked; errors name ``targets[index]``."""
    field = f"targets[{index}]"
    orientation = None
    if isinstance(given, tuple | list) and len(given) == 2 and not _is_number(given[0]):
        given, rotation = given
        try:
            orientation = None if rotation is None else Orientation.of(rotation)
        except InvalidInput as error:
            raise InvalidInput(field, rotation, error.expected) from None
    try:
        values = np.asarray(given, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInput(field, given, "x, y, z [mm] (and an orientation)") from None
    if values.shape != (3,) or not np.isfinite(values).all():
        raise InvalidInput(field, given, "x, y, z [mm]: 3 finite numbers")
    x, y, z = values.tolist()
    return (x, y, z), orientation


def _is_number(value: object) -> bool:
    return isinstance(value, int | float | np.floating | np.integer)


def _spec(
    robot: Robot,
    state: State,
    position: tuple[float, float, float],
    orientation: Orientation | None,
    options: SolveOptions,
    budget: int,
) -> SolveSpec:
    chosen = dataclasses.replace(
        options, orientation=orientation, max_iterations=budget, restarts=0
    )
    spec = SolveSpec.from_user_units(robot, position, options=chosen)
    return dataclasses.replace(spec, start=state)


#: How many times a target is solved again with the agents that moved too fast held, and
#: each retry's budget, as a multiple of the target's.
RETRIES, RETRY_BUDGET = 3, 4
#: A held agent moves this fraction of what its limit allows: rounding keeps it within.
INSIDE = 1.0 - 1e-9


class Done(NamedTuple):
    """A target's outcome as the tracking keeps it."""

    solution: Solution  # the last solve kept (a retry's finish, or the retry, or the first)
    flipped: bool
    path: list[State]  # from the last target's state to this one's
    iterations: int  # the moves accepted along ``path``


@dataclass(frozen=True)
class Budget:
    """A target's time budget: from ``started`` (:func:`time.perf_counter` [s]) on."""

    started: float
    seconds: float | None

    def spent(self) -> bool:
        """Whether the time is up."""
        return self.seconds is not None and time.perf_counter() >= self.started + self.seconds

    def solve(self, solver: Solver, spec: SolveSpec) -> Solution:
        """``solver`` on ``spec`` within the budget."""
        return solver.solve(spec, started=self.started, max_seconds=self.seconds)


class _Solvers:
    """The tracking's Solvers: all the agents, and teams with some held, made when needed.

    A held agent is declared broken: it keeps the value the retry starts it at.
    """

    def __init__(
        self,
        robot: Robot,
        footsteps: Any,
        tolerance: tuple[float, float],
        world: World | None = None,
    ) -> None:
        from mmagents.solving.solve import Solver

        self.robot, self.footsteps, self.tolerance = robot, footsteps, tolerance
        self.world = world
        self.made: dict[frozenset[str], Solver] = {frozenset(): Solver(robot, footsteps=footsteps)}

    def __enter__(self) -> _Solvers:
        return self

    def __exit__(self, *_exc: object) -> None:
        for solver in self.made.values():
            solver.close()

    def _within(self, solution: Solution) -> bool:
        millimetres, degrees = self.tolerance
        angle = solution.orientation_error_deg
        return solution.f_obj_mm < millimetres and (angle is None or angle < degrees)

    def solve(self, spec: SolveSpec, limits: Limits, period: float | None, budget: Budget) -> Done:
        """The target's Solution, whether it flipped, its path from the last state, its moves.

        A Solution that moves joints farther than their velocity limits allow over
        ``period`` is solved again with those joints *held*: each moved from the last state
        as far toward where the Solution took it as its limit allows, and declared broken
        (the base, if it went too far, moved toward where it went as far as its limits
        allow, and held); again with those the retry moved too fast (at most
        :data:`RETRIES` times, each with :data:`RETRY_BUDGET` times the target's budget).
        The first retry without a flip that reaches the target, or ends within
        ``tolerance`` of it, is kept, else the first Solution (a flip). No ``period``: no
        check (the first target). Every solve keeps to ``budget``'s time.
        """
        before = spec.start
        solution = budget.solve(self.made[frozenset()], spec)
        first = Done(solution, False, _path(solution), solution.iterations)
        if period is None:
            return first
        fast = too_fast(self.robot, before, solution.final, limits, period)
        if fast:
            retried = self._retried(spec, solution, fast, limits, period, budget)
            return retried or first._replace(flipped=True)
        return first

    def _retried(
        self,
        spec: SolveSpec,
        solution: Solution,
        fast: frozenset[str],
        limits: Limits,
        period: float,
        budget: Budget,
    ) -> Done | None:
        """A retry of ``spec`` without a flip, within the tolerance; or None.

        After a retry that ends short without a new flip, the whole team finishes from
        where it ended (a held agent may have stopped it at a local minimum).
        """
        from mmagents.solving.solve import Solver

        before, names = spec.start, self.robot.joint_names
        wanted: dict[str, float] = {}  # each held joint: where a solve took it
        base: tuple[float, float, float] | None = None  # and the base's, once held
        latest = solution
        moves = RETRY_BUDGET * spec.max_iterations
        for _ in range(RETRIES):
            if budget.spent():
                return None
            wanted.update((n, latest.final.joints[names.index(n)]) for n in fast if n != "base")
            if "base" in fast and base is None:
                base = latest.final.base
            held = frozenset(wanted) | ({"base"} if base is not None else set())
            if held >= set(self.made[frozenset()].plan.names):  # nothing left to move
                return None
            passed = self._held_start(before, wanted, base, limits, period)
            solver = self.made.get(held)
            if solver is None:
                solver = self.made[held] = Solver(self.robot, footsteps=self.footsteps, broken=held)
            latest = budget.solve(
                solver, dataclasses.replace(spec, start=passed[-1], max_iterations=moves)
            )
            route = [before, *passed[:-1], *_path(latest)]
            made = latest.iterations
            fast = too_fast(self.robot, before, latest.final, limits, period)
            if fast:
                continue  # hold those too
            if not self._reached(latest):
                finish = dataclasses.replace(spec, start=latest.final, max_iterations=moves)
                finished = budget.solve(self.made[frozenset()], finish)
                if not too_fast(self.robot, before, finished.final, limits, period):
                    latest, route = finished, [*route, *finished.trajectory]
                    made += finished.iterations
            return Done(latest, False, route, made) if self._reached(latest) else None
        return None

    def _reached(self, solution: Solution) -> bool:
        from mmagents.problem.solution import Status

        return solution.status is Status.REACHED or self._within(solution)

    def _held_start(
        self,
        before: State,
        wanted: dict[str, float],
        base: tuple[float, float, float] | None,
        limits: Limits,
        period: float,
    ) -> list[State]:
        """The states from ``before`` to a retry's start (``before`` excluded, the start last).

        Each held joint moved toward its wanted value as far as its limit allows over
        ``period``, then, if the base is held, the base toward ``base`` as far as its
        limits allow, along the route a shortcut takes (a turn, a drive, a turn). With a
        world, a piece it does not admit leaves the start where that piece began.
        """
        joints = list(before.joints)
        for k, joint in enumerate(self.robot.joints):
            if joint.name in wanted:
                step = limits.velocity[k] * period * INSIDE
                joints[k] += min(max(wanted[joint.name] - joints[k], -step), step)
        candidates = [before._replace(joints=tuple(joints))]
        if base is not None and before.base is not None:
            bases = _base_toward(before.base, base, limits, period)
            candidates += [candidates[0]._replace(base=b) for b in bases]
        passed: list[State] = []
        here = before
        for state in candidates:
            if state == here:
                continue
            if state.base == here.base:  # the held joints' straight segment, several at once
                if not admitted(self.robot, here, state, self.world):
                    break
            elif self.world is not None:
                q_here, q_state = self.robot.q(here), self.robot.q(state)
                if not (self.world.admits(q_state) and self.world.admits_motion(q_here, q_state)):
                    break
            passed.append(state)
            here = state
        return passed or [before]


def _base_toward(
    start: tuple[float, float, float],
    end: tuple[float, float, float],
    limits: Limits,
    period: float,
) -> list[tuple[float, float, float]]:
    """The base's states along its route from ``start`` toward ``end``, as far as allowed.

    Allowed: a drive of at most its linear limit times ``period`` from ``start`` and a
    net turn of at most its angular limit times it (what :func:`too_fast` measures).
    """
    reach, swing = (v * period * INSIDE for v in limits.base_velocity)
    x0, y0, theta0 = start
    passed: list[tuple[float, float, float]] = []
    here = start
    for piece in base_route(start, end):
        segment = base_segment(here, piece, ())
        fraction = 1.0
        if segment.length:
            fraction = min(
                fraction,
                max(reach - math.hypot(here[0] - x0, here[1] - y0), 0.0) / abs(segment.length),
            )
        if segment.turn:
            room = (
                swing - abs(here[2] - theta0)
                if (here[2] - theta0) * segment.turn >= 0
                else swing + abs(here[2] - theta0)
            )
            fraction = min(fraction, max(room, 0.0) / abs(segment.turn))
        if fraction <= 0.0:
            break
        heading = here[2] + fraction * segment.turn
        reached = (
            piece if fraction == 1.0 else (*segment.at(fraction * segment.length, heading), heading)
        )
        passed.append(reached)
        here = reached
        if fraction < 1.0:
            break
    return passed


def too_fast(
    robot: Robot, before: State, after: State, limits: Limits, period: float
) -> frozenset[str]:
    """The joints (by name) and ``base`` that moved more than their limits allow over ``period``."""
    found = {
        joint.name
        for joint, value, previous, velocity in zip(
            robot.joints, after.joints, before.joints, limits.velocity, strict=True
        )
        if abs(value - previous) > velocity * period
    }
    if before.base is not None and after.base is not None:
        drive = math.hypot(after.base[0] - before.base[0], after.base[1] - before.base[1])
        turn = abs(after.base[2] - before.base[2])
        if drive > limits.base_velocity[0] * period or turn > limits.base_velocity[1] * period:
            found.add("base")
    return frozenset(found)


def read_targets(path: str | Path) -> list[Target]:
    """Targets from a file: CSV, or JSON for a path ending in ``.json``.

    A CSV has a header row ``x,y,z`` [mm], optionally ``roll,pitch,yaw`` [deg]; a JSON
    file a list of ``{"position_mm": [x, y, z], "rpy_deg": [r, p, y]}``, the orientation
    optional.

    Raises:
        InvalidInput: naming ``--path`` (or the row), and what a file holds.
    """
    text = read_input(path, "--path", MAX_TARGETS_BYTES, field="path")
    if str(path).lower().endswith(".json"):
        return _json_targets(text, str(path))
    return _csv_targets(text, str(path))


def _csv_targets(text: str, name: str) -> list[Target]:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise InvalidInput("path", name, "a CSV with a header row x,y,z (and roll,pitch,yaw)")
    header = [h.strip() for h in rows[0]]
    if header not in (["x", "y", "z"], ["x", "y", "z", "roll", "pitch", "yaw"]):
        raise InvalidInput(
            "path", ",".join(header)[:80], "a header row x,y,z [mm] or x,y,z,roll,pitch,yaw [deg]"
        )
    found: list[Target] = []
    for number, row in enumerate(rows[1:], 2):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise InvalidInput(f"path line {number}", ",".join(row)[:80], f"{len(header)} numbers")
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            raise InvalidInput(f"path line {number}", ",".join(row)[:80], "numbers") from None
        given: Any = values[:3] if len(values) == 3 else (values[:3], values[3:])
        found.append(target_of(given, len(found)))
        if len(found) > MAX_TARGETS:
            raise InvalidInput("path", name, f"at most {MAX_TARGETS} targets")
    return found


def _json_targets(text: str, name: str) -> list[Target]:
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise InvalidInput("path", name, f"JSON ({error.msg} at line {error.lineno})") from None
    if not isinstance(document, list) or len(document) > MAX_TARGETS:
        raise InvalidInput("path", name, f"a JSON list of at most {MAX_TARGETS} targets")
    found: list[Target] = []
    for index, item in enumerate(document):
        if not isinstance(item, dict) or "position_mm" not in item:
            raise InvalidInput(f"targets[{index}]", item, 'an object with "position_mm"')
        rpy = item.get("rpy_deg")
        found.append(target_of((item["position_mm"], rpy), index))
    return found


def line(start: ArrayLike, end: ArrayLike, n: int) -> list[tuple[float, float, float]]:
    """``n`` evenly spaced points from ``start`` to ``end`` [mm], both included."""
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    return [tuple(a + (b - a) * k / (n - 1)) for k in range(n)]


def circle(
    centre: ArrayLike, radius: float, n: int, normal: Sequence[float] = (1.0, 0.0, 0.0)
) -> list[tuple[float, float, float]]:
    """``n`` points round a circle [mm] about ``centre`` in the plane normal to ``normal``."""
    axis = np.asarray(normal, dtype=float)
    axis = axis / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    c = np.asarray(centre, dtype=float)
    return [
        tuple(c + radius * (math.cos(a) * u + math.sin(a) * v))
        for a in np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    ]


__all__ = [
    "DEFAULT_BUDGET",
    "DEFAULT_PERIOD_S",
    "Tracked",
    "Tracking",
    "circle",
    "line",
    "read_targets",
    "target_of",
    "track",
]
