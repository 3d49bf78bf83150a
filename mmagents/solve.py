"""``solve``: the whole method of the paper in one call; :class:`Solver` for many targets."""

from __future__ import annotations

import math
import time
import warnings
from collections import Counter
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING

import numpy as np

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.bus import Bus, LocalBus, ThreadedBus
from mmagents.agents.factory import spawn_agents
from mmagents.agents.faults import Fault, FaultyAgent
from mmagents.agents.protocol import Message
from mmagents.agents.supervisor import CONVERSATION, Supervisor
from mmagents.errors import InvalidInput, UnitsWarning
from mmagents.footsteps import Footsteps
from mmagents.paper import PAPER_FOOTSTEPS
from mmagents.robot.joints import State
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.robot import Robot, finite_vector
from mmagents.robot.workspace import z_range
from mmagents.solution import AgentFailure, Solution, Status, Step
from mmagents.trace import message_record
from mmagents.units import MM_PER_M, point_from_si, point_to_si

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from mmagents.xmpp.platform import Platform

#: Default stopping threshold on f_Obj [mm].
DEFAULT_EPSILON_MM = 1.0
#: Default cap on accepted moves.
DEFAULT_MAX_ITERATIONS = 20_000
#: Restarts by footstep policy when none are asked for: the paper's fixed footsteps have
#: none; exact footsteps, whose solves are short, restart (see benchmarks/bench_suite.py).
DEFAULT_RESTARTS = {"exact": 8}
#: Where the agents run: objects in this process, or SPADE agents over XMPP.
RUNTIMES = ("local", "spade")


def solve(
    robot: Robot,
    target: ArrayLike,
    configuration: ArrayLike | None = None,
    base: ArrayLike | None = None,
    *,
    footsteps: Footsteps | Iterable[float] = PAPER_FOOTSTEPS,
    epsilon: float = DEFAULT_EPSILON_MM,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    broken: Iterable[str | int] | str | None = None,
    record_trace: bool = False,
    bus: Bus | None = None,
    round_timeout: float | None = None,
    faults: Mapping[str, Fault] | None = None,
    progress: Callable[[int, float], None] | None = None,
    restarts: int | None = None,
    seed: int = 0,
    runtime: str = "local",
    xmpp: str | None = None,
    remote_agents: bool = False,
    team: str | None = None,
    password: str | None = None,
) -> Solution:
    """Drive the robot's end-effector to ``target`` with the paper's agents.

    The agents are spawned for this one solve; :class:`Solver` keeps them for many.

    Args:
        robot: the robot, e.g. ``Robot.load("robuter_ulm")``.
        target: (x, y, z) [mm] in the world frame.
        configuration: initial joint values [deg] ([mm] for prismatic); default zero.
        base: initial base (x [mm], y [mm], theta [deg]); default the origin.
        footsteps: a :class:`Footsteps` or a (joint [deg], translation [mm], rotation [deg])
            triple; default the paper's {1, 5, 1}.
        epsilon: stop when f_Obj < epsilon [mm].
        max_iterations: stop after this many accepted moves, restarts' moves included.
        broken: agents that never move: joint names, 1-based joint indices, "base", or a
            preset name ("none", "joints_3_4", "base").
        record_trace: keep every message in ``Solution.trace``.
        bus: a message bus to use instead of a fresh one.
        round_timeout: how long the supervisor waits for a round's answers [s]; an agent
            silent for longer is marked failed. Setting it runs the agents on a
            :class:`ThreadedBus` (one thread each); None (the default) uses the synchronous
            :class:`LocalBus`, where an agent cannot hang.
        faults: for tests, agents to make fail (see :mod:`mmagents.agents.faults`).
        progress: called after each accepted move with the iterations so far and f_Obj
            [mm] (the CLI draws a progress bar with it).
        restarts: when a solve ends short of epsilon (no improving move, or stalled), start
            again from a random state within the joint limits (seeded by ``seed``; the base,
            broken and idle joints stay as given), up to this many times, and keep the best
            (as TRAC-IK does). Default :data:`DEFAULT_RESTARTS` for the policy: none for the
            paper's fixed footsteps. ``Solution.restarts`` says how many ran;
            ``Solution.initial`` is the best attempt's start; ``iterations`` and ``rounds``
            count every attempt's.
        seed: the restarts' random seed: equal seeds give equal Solutions.
        runtime: "local" (the agents are objects on a bus in this process) or "spade"
            (SPADE agents over XMPP: ``pip install 'mmagents[spade]'``; see
            :mod:`mmagents.xmpp`). With "spade":
        xmpp: the XMPP server, "HOST:PORT"; None starts an embedded one on 127.0.0.1 for
            this solve.
        remote_agents: start no Control agent here: call the ones served elsewhere
            (``mmagents agents serve``).
        team: the served team's name on the platform; default the robot's name.
        password: the accounts' password on ``xmpp``; default the environment variable
            ``MMAGENTS_XMPP_PASSWORD``.

    Raises:
        MMAgentsError: on any bad input (the subclass names the value and valid choices).

    Warns:
        UnitsWarning: the target looks as if it were given in metres (see
            :func:`warn_if_metres`).
    """
    started = time.perf_counter()
    target_m = _target_m(target)
    platform = None
    if runtime not in RUNTIMES:
        raise InvalidInput("runtime", runtime, f"one of: {', '.join(RUNTIMES)}")
    if runtime == "spade":
        from mmagents.xmpp.platform import SpadePlatform  # needs the spade extra

        platform = SpadePlatform(robot, xmpp, remote_agents, team, password)
    try:
        solver = Solver(
            robot,
            footsteps=footsteps,
            broken=broken,
            record_trace=record_trace,
            bus=bus,
            round_timeout=round_timeout,
            faults=faults,
            platform=platform,
        )
    except BaseException:
        if platform is not None:  # the embedded server, the agents' hosts: stop them
            platform.close()
        raise
    with solver:
        settings = (epsilon, max_iterations, progress, started, restarts, seed)
        return solver._solve(target_m, configuration, base, *settings)


class Solver:
    """One robot's agents, spawned once, solving one target after another.

    :func:`solve` makes one per call. Keep one to pay for the agents' setup once over many
    targets (or use :func:`solve_many`); each :meth:`solve` starts from agents that have
    forgotten the last one, so it returns what :func:`solve` returns for the same input::

        with Solver(robot, footsteps=Footsteps(policy="exact")) as solver:
            solutions = [solver.solve(target) for target in targets]

    Its arguments are :func:`solve`'s of the same names, and hold for every solve; a
    ``bus`` given is reset (counts, trace) at each solve.

    Raises:
        MMAgentsError: on bad footsteps, breakdown or round timeout.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        footsteps: Footsteps | Iterable[float] = PAPER_FOOTSTEPS,
        broken: Iterable[str | int] | str | None = None,
        record_trace: bool = False,
        bus: Bus | None = None,
        round_timeout: float | None = None,
        faults: Mapping[str, Fault] | None = None,
        platform: Platform | None = None,
    ) -> None:
        steps = footsteps if isinstance(footsteps, Footsteps) else Footsteps.of(footsteps)
        breakdown = Breakdown.parse(robot, broken)
        if round_timeout is not None and not (
            isinstance(round_timeout, int | float)
            and math.isfinite(round_timeout)
            and round_timeout > 0
        ):
            raise InvalidInput("round_timeout", round_timeout, "a finite number > 0 [s], or None")
        self.robot = robot
        self._footsteps = steps
        self._round_timeout = round_timeout
        self._own_bus = bus is None
        self._platform = platform
        if platform is not None:
            if faults or bus is not None:
                raise InvalidInput(
                    "runtime", "spade", "no faults or bus of its own (faults are real)"
                )
            self._team = spawn_agents(robot, steps, LocalBus(), breakdown)  # names, not agents
            self._round_timeout = round_timeout or platform.round_timeout
            self._bus = platform.connect(self._team, record_trace)
        else:
            if bus is not None:
                self._bus = bus
            elif round_timeout is not None:
                self._bus = ThreadedBus(record=record_trace)
            else:
                self._bus = LocalBus(record=record_trace)
            self._team = spawn_agents(robot, steps, self._bus, breakdown)
        self._names = tuple(agent.name for agent in self._team.agents)
        self._controls = self._team.controls
        for agent in self._team.agents:
            if faults and agent.name in faults:
                FaultyAgent(agent, faults[agent.name], self._bus)
        self._kinematics = Kinematics(robot)
        self._z_range = z_range(robot)

    def __enter__(self) -> Solver:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the agents' threads (on a threaded bus) and let go of them."""
        if self._own_bus:
            self._bus.close()
        if self._platform is not None:
            self._platform.close()

    def solve(
        self,
        target: ArrayLike,
        configuration: ArrayLike | None = None,
        base: ArrayLike | None = None,
        *,
        epsilon: float = DEFAULT_EPSILON_MM,
        max_iterations: int = DEFAULT_MAX_ITERATIONS,
        progress: Callable[[int, float], None] | None = None,
        restarts: int | None = None,
        seed: int = 0,
    ) -> Solution:
        """Drive the effector to ``target``: :func:`solve`'s arguments of the same names."""
        started = time.perf_counter()
        return self._solve(
            _target_m(target),
            configuration,
            base,
            epsilon,
            max_iterations,
            progress,
            started,
            restarts,
            seed,
        )

    def _solve(
        self,
        target_m: tuple[float, float, float],
        configuration: ArrayLike | None,
        base: ArrayLike | None,
        epsilon: float,
        max_iterations: int,
        progress: Callable[[int, float], None] | None,
        started: float,
        restarts: int | None = None,
        seed: int = 0,
    ) -> Solution:
        if not (isinstance(epsilon, int | float) and math.isfinite(epsilon) and epsilon > 0):
            raise InvalidInput("epsilon", epsilon, "a finite number > 0 [mm]")
        if (
            isinstance(max_iterations, bool)
            or not isinstance(max_iterations, int)
            or max_iterations < 0
        ):
            raise InvalidInput("max_iterations", max_iterations, "a whole number >= 0")
        if restarts is None:
            restarts = DEFAULT_RESTARTS.get(self._footsteps.policy, 0)
        if isinstance(restarts, bool) or not isinstance(restarts, int) or restarts < 0:
            raise InvalidInput("restarts", restarts, "a whole number >= 0")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InvalidInput("seed", seed, "a whole number >= 0")
        robot, bus, team = self.robot, self._bus, self._team
        start = robot.state(configuration, base)
        start_z = float(robot.effector(start)[2])
        z_min, z_max = self._z_range
        heights = (min(z_min, start_z), max(z_max, start_z))
        warn_if_metres(target_m, heights)
        on_move = None
        done_before = [0]  # the earlier attempts' moves: progress counts every attempt's
        if progress is not None:
            report = progress

            def on_move(moves: int, f_obj: float) -> None:
                report(done_before[0] + moves, f_obj * MM_PER_M)

        rng: np.random.Generator | None = None  # made when a restart needs it
        trace: list[Message] = []
        counts: Counter[str] = Counter()
        dropped: list[dict[str, str]] = []
        failures: list[AgentFailure] = []
        active = self._names
        best, best_start, iterations, rounds, ran = None, start, 0, 0, 0
        attempt_start = start
        while True:
            bus.reset()
            team.reset()
            supervisor = Supervisor(
                self._kinematics,
                heights,
                active,
                self._controls,
                bus,
                self._round_timeout,
                footsteps=self._footsteps,
                conversation=getattr(bus, "conversation", CONVERSATION),
            )
            # The iteration limit holds for all the attempts together.
            outcome = supervisor.run(
                attempt_start,
                target_m,
                epsilon / MM_PER_M,
                max_iterations - iterations,
                on_move,
            )
            trace.extend(getattr(bus, "trace", ()))
            counts.update(getattr(bus, "counts", {}))
            dropped.extend(getattr(bus, "dropped", ()))
            failures.extend(outcome.failures)
            iterations, rounds = iterations + len(outcome.steps), rounds + outcome.rounds
            done_before[0] = iterations
            if best is None or outcome.f_obj < best.f_obj:
                best, best_start = outcome, attempt_start
            if (
                ran == restarts
                or iterations >= max_iterations
                or outcome.status not in (Status.NO_IMPROVING_MOVE, Status.STALLED)
            ):
                break
            ran += 1
            failed = {f.agent for f in failures}
            active = tuple(name for name in active if name not in failed)
            rng = rng or np.random.default_rng(seed)
            attempt_start = self._random_start(start, rng)
        effector = point_from_si(robot.effector(best.state).tolist())
        return Solution(
            status=best.status,
            f_obj_init_mm=best.f_obj_init * MM_PER_M,
            f_obj_mm=best.f_obj * MM_PER_M,
            iterations=iterations,
            moves=best.moves,
            effector_mm=effector,
            base=robot.base_paper(best.state),
            configuration=robot.configuration_deg(best.state),
            initial=best_start,
            final=best.state,
            trajectory=best.trajectory,
            steps=tuple(Step(agent, move, f * MM_PER_M) for agent, move, f in best.steps),
            message_counts={str(k): v for k, v in counts.items() if v},
            agents=self._names,
            broken=tuple(sorted(team.broken)),
            idle=team.idle,
            z_range_mm=(heights[0] * MM_PER_M, heights[1] * MM_PER_M),
            epsilon_mm=float(epsilon),
            failed=tuple(failures),
            rounds=rounds,
            wall_time_s=time.perf_counter() - started,
            joint_names=robot.joint_names,
            joint_units=tuple(j.unit for j in robot.joints),
            trace=tuple(message_record(i, m, robot.joints) for i, m in enumerate(trace, 1)),
            dropped=tuple(dropped),
            restarts=ran,
        )

    def _random_start(self, start: State, rng: np.random.Generator) -> State:
        """A restart's start: each agent's joint uniform within its limits.

        Continuous joints within +-180 deg; broken and idle joints, and the base, stay where
        ``start`` has them.
        """
        joints = list(start.joints)
        for index in self._controls.values():
            if index is None:
                continue
            joint = self.robot.joints[index]
            lower, upper = max(joint.lower, -math.pi), min(joint.upper, math.pi)
            joints[index] = float(rng.uniform(lower, upper)) if lower < upper else joint.lower
        return State(start.base, tuple(joints))


def _target_m(target: ArrayLike) -> tuple[float, float, float]:
    """A target (x, y, z) [mm] in metres, checked."""
    return point_to_si(finite_vector("target", target, size=3).tolist())


#: A target nearer the robot's base than this fraction of its height range looks like metres.
METRES_FRACTION = 0.01


def warn_if_metres(target: tuple[float, float, float], heights: tuple[float, float]) -> None:
    """Warn when a target [m] looks as if its coordinates had been given in metres, not mm.

    That is: each coordinate is within 1 % of the robot's height range, while the same
    numbers read as metres give a height the robot reaches.
    """
    span = heights[1] - heights[0]
    offset = max(abs(v) for v in target)
    meant_z = target[2] * MM_PER_M
    if span > 0 and offset < METRES_FRACTION * span and heights[0] <= meant_z <= heights[1]:
        given = ", ".join(f"{v * MM_PER_M:g}" for v in target)
        meant = ", ".join(f"{v * MM_PER_M * MM_PER_M:g}" for v in target)
        warnings.warn(
            f"the target ({given}) is in mm, within {offset * MM_PER_M:.3g} mm of the origin "
            f"for a robot {span * MM_PER_M:.0f} mm high: if it was in metres, give "
            f"({meant}) mm",
            UnitsWarning,
            stacklevel=3,
        )
