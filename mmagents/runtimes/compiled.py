"""The compiled runtime: a whole attempt's rounds in C++ on Pinocchio, in one call.

The core (``mmagents.runtimes._core``, built from ``core/`` by ``pip install .`` where a
compiler is found) holds a twin of each Python agent for the exact and fixed footstep
policies: the Joint agents' and the Mobile base agent's decisions, their policies, the
closed forms of :mod:`mmagents.agents.sweep` and :mod:`mmagents.robot.rotations`, the
Supervisory agent's rounds, checks and stopping rules, and a scene's checks: the World's
motion check and clearance (:mod:`mmagents.scene.collisions`, :mod:`mmagents.scene.motions`)
over the World's own GeometryModel, through coal. Each twin does its Python original's
operations in the same order (no fused multiply-add, CPython's own ``hypot``), so an attempt
ends as the Python agents' does, move for move. The Python agents stay the reference, and
run what the core does not: the adaptive and fuzzy policies, a trace.

:class:`CompiledRuntime` is the in-process default (:func:`default_runtime`) when the core
is built and matches the installed Pinocchio; ``runtime="python"`` asks for the Python
agents instead, ``runtime="compiled"`` for the core (refused where it is not built).
"""

from __future__ import annotations

import importlib
import math
import time
import warnings
import weakref
from typing import TYPE_CHECKING, Any

from mmagents.agents.joint import JointAgent
from mmagents.agents.mobile_base import MobileBaseAgent
from mmagents.agents.moves import ARC_LEFT, ARC_RIGHT, BACKWARD, DOWN, FORWARD, LEFT, RIGHT, UP
from mmagents.agents.policies import ExactStep, FixedStep, StepPolicy
from mmagents.agents.protocol import Performative
from mmagents.agents.runtime import Record
from mmagents.agents.supervisor import Outcome, Reported
from mmagents.agents.team import spawn
from mmagents.problem.solution import AgentFailure, Status, Step, made_at_once
from mmagents.robot.joints import State
from mmagents.robot.rotations import FREE_AXES
from mmagents.runtimes.direct import DirectRuntime

if TYPE_CHECKING:
    from collections.abc import Callable

    from mmagents.agents.footsteps import Footsteps
    from mmagents.agents.runtime import Attempt
    from mmagents.agents.team import TeamPlan
    from mmagents.robot.robot import Robot
    from mmagents.scene.collisions import StartChecks, World

#: The footstep policies the core runs; the others stay on the Python agents.
CORE_POLICIES = ("exact", "fixed")
#: The moves as the core numbers them (core/src/policies.hpp's Move).
_MOVES = (UP, DOWN, FORWARD, BACKWARD, RIGHT, LEFT, ARC_LEFT, ARC_RIGHT)
#: The statuses as the core numbers them (core/src/supervisor.hpp's Status).
_STATUSES = (
    Status.REACHED,
    Status.NO_IMPROVING_MOVE,
    Status.ITERATION_LIMIT,
    Status.STALLED,
    Status.UNREACHABLE,
    Status.TIME_LIMIT,
)
_PERFORMATIVES = tuple(str(p) for p in Performative)


#: The core's interface this Python face calls (core/src/module.cpp's ``API``): a core built
#: from other sources is not run.
CORE_API = 9


def _load_core() -> tuple[Any, str | None]:
    """The core module and None, or None and why it cannot run."""
    import os

    import pinocchio  # loads the libraries the core was linked against

    if os.environ.get("MMAGENTS_NO_CORE", "") not in ("", "0"):
        return None, "MMAGENTS_NO_CORE is set"

    try:
        core = importlib.import_module("mmagents.runtimes._core")
    except ImportError as exc:
        return None, f"the compiled core is not built ({exc})"
    import coal

    api = getattr(core, "API", 1)
    if api != CORE_API:
        return None, (
            f"the compiled core is of another mmagents (its API {api}, this one's {CORE_API}):"
            " reinstall mmagents (pip install .) to rebuild it"
        )
    for name, built, installed in (
        ("Pinocchio", core.pinocchio_version, pinocchio.__version__),
        ("coal", core.coal_version, coal.__version__),
    ):
        if built != installed:
            return None, (
                f"the compiled core was built against {name} {built} but {name} {installed}"
                " is installed: reinstall mmagents (pip install .) to rebuild it"
            )
    return core, None


_CORE, WHY_NOT = _load_core()
_warned = False


def available() -> bool:
    """Whether the compiled core is built, and built against the installed Pinocchio."""
    return _CORE is not None


def default_runtime() -> DirectRuntime:
    """The in-process runtime: compiled where the core runs, else the Python agents.

    A core built against another Pinocchio than the installed one is said once (a warning)
    and the Python agents run.
    """
    global _warned
    if _CORE is not None:
        return CompiledRuntime()
    if WHY_NOT is not None and "built against" in WHY_NOT and not _warned:
        _warned = True
        warnings.warn(f"{WHY_NOT}; the Python agents run meanwhile", RuntimeWarning, stacklevel=3)
    return DirectRuntime()


def _policy(policy: StepPolicy) -> tuple[int, float, float, float, float]:
    """A policy as the core takes it: (kind, step, gain, cap, to_limit)."""
    if isinstance(policy, ExactStep):
        return (1, 0.0, policy.gain, policy.cap, policy.to_limit)
    assert isinstance(policy, FixedStep)
    return (0, policy.step, 0.0, 1.0, 1.0)


_NO_POLICY = (0, 0.0, 0.0, 1.0, 1.0)


class CompiledRuntime(DirectRuntime):
    """The agents compiled: each attempt's rounds in one call of the core.

    It is a :class:`DirectRuntime` too: an attempt the core does not run (a policy other
    than ``CORE_POLICIES``) goes to the Python agents, round by round, without a word
    from the user. :meth:`run_attempt` says which.
    """

    def __init__(self) -> None:
        super().__init__()
        if _CORE is None:
            from mmagents.foundation.errors import InvalidInput

            raise InvalidInput("runtime", "compiled", f"'local' or 'python': {WHY_NOT}")
        self._core: Any = None
        self._plan: TeamPlan | None = None
        self._connected: tuple[Robot, TeamPlan, Footsteps] | None = None
        self._compiled_counts: dict[str, int] | None = None
        self._active: tuple[tuple[str, ...], list[int]] | None = None
        #: The last World met and its compiled twin (built once a World, kept while it is).
        self._world: tuple[World, Any] | None = None

    def connect(self, robot: Robot, plan: TeamPlan, footsteps: Footsteps) -> None:
        """The plan's compiled agents, for a core policy; the Python ones when first needed.

        The compiled team is made once per robot, plan, footsteps and thread (kept with the
        robot, ``Robot.cached_per_thread``): a Solver made for
        each solve (:func:`~mmagents.solve`) pays for it once.
        """
        self._connected = (robot, plan, footsteps)
        self._plan, self._core, self._team = plan, None, None
        self._active = None
        #: Each agent's place in the plan, as the core numbers them.
        self._place = {name: i for i, name in enumerate(plan.names)}
        if footsteps.policy in CORE_POLICIES:
            key = ("compiled team", plan, repr(footsteps))
            self._core = robot.cached_per_thread(
                key, lambda: _compiled_team(robot, plan, footsteps)
            )

    def begin(self, attempt: Attempt) -> None:
        """An attempt on the Python agents (one the core does not run): spawned the first time."""
        if self._team is None:
            assert self._connected is not None, "connect() the runtime first"
            super().connect(*self._connected)
        self._compiled_counts = None
        super().begin(attempt)

    def run_attempt(
        self,
        attempt: Attempt,
        q: Any,
        heights: tuple[float, float],
        active: tuple[str, ...],
        max_iterations: int,
        on_move: Callable[[int, float], None] | None = None,
        deadline: float | None = None,
    ) -> tuple[Outcome, float | None] | None:
        """The attempt's rounds in the core; None where the core does not run it.

        Args:
            attempt: the attempt (its spec, start and world).
            q: the start's configuration vector (nq,).
            heights: the reachable heights (z_min, z_max) [m].
            active: the active agents, in tie-break order.
            max_iterations: this attempt's budget of accepted moves.
            on_move: told the moves so far and f_Obj [m] after each accepted move.
            deadline: a :func:`time.perf_counter` time [s] no round begins at or past.

        Returns:
            the outcome and, with a world, the least clearance of its states [m] (the
            start's, ``attempt.clearance``, and each accepted move's end: what the Python
            Supervisor keeps as its ``clearance``), else None beside it; or None where the
            core does not run the attempt.
        """
        if self._core is None:
            return None
        world = None if attempt.world is None else self._checks(attempt.world)
        given = self.arguments(attempt, q, heights, active, max_iterations)
        seconds = math.inf if deadline is None else deadline - time.perf_counter()
        result = self._core.run(*given, on_move, world, attempt.clearance, seconds)
        return self.outcome_of(result, attempt.start)

    def arguments(
        self,
        attempt: Attempt,
        q: Any,
        heights: tuple[float, float],
        active: tuple[str, ...],
        max_iterations: int,
    ) -> tuple[Any, ...]:
        """The core's arguments for an attempt given as :meth:`run_attempt` is, to its agents.

        The Team's ``run`` and the Pool's ``submit`` take them alike, then their own.
        """
        spec, start, aim = attempt.spec, attempt.start, attempt.aim
        core_aim = None
        if aim is not None:
            free = -1 if aim.free is None else FREE_AXES.index(aim.free)
            core_aim = (aim.rotation, aim.weight, free)
        epsilon_rot = math.pi if spec.pose is None else spec.pose.epsilon_rot
        return (
            q,
            list(start.joints),
            start.base,
            spec.target,
            spec.epsilon,
            heights[0],
            heights[1],
            core_aim,
            epsilon_rot,
            max_iterations,
            self._places(active),
        )

    def outcome_of(self, result: tuple[Any, ...], start: State) -> tuple[Outcome, float | None]:
        """What the core found of an attempt from ``start``, as :meth:`run_attempt` gives it.

        The attempt's message counts are kept for :meth:`report`.
        """
        assert self._plan is not None
        names = self._plan.names
        status, f_init, f_obj, steps, start_mm, start_deg = result[:6]
        moves, states, failures, rounds, counts, least, effector, rpy = result[6:]
        self._compiled_counts = dict(zip(_PERFORMATIVES, counts, strict=True))
        fields = {
            "status": _STATUSES[status],
            "f_obj_init": f_init,
            "f_obj": f_obj,
            "state": states[-1] if states else start,
            "trajectory": states,  # the core makes the objects the Python supervisor would
            "steps": (),
            "moves": moves,
            "failures": tuple(_failure(names[a], *rest) for a, *rest in failures)
            if failures
            else (),
            "rounds": rounds,
            "errors": (),
            # and the Solution's steps, and the end's placement
            "reported": Reported(steps, start_mm, start_deg, effector, rpy),
        }
        outcome = made_at_once(Outcome, fields)  # set at once: Outcome(**fields)
        return outcome, least

    def _places(self, active: tuple[str, ...]) -> list[int]:
        """The active agents' places in the plan, as the core numbers them (the last kept)."""
        kept = self._active
        if kept is None or kept[0] is not active:
            kept = self._active = (active, [self._place[name] for name in active])
        return kept[1]

    def _checks(self, world: World) -> Any:
        """The compiled twin of ``world``'s checks, on its own GeometryModel.

        Made once per World and thread (a twin measures on its own data, so one thread uses
        it at a time), and kept with the robot beside the World, which it outlives not:
        a Solver made for each solve (:func:`~mmagents.solve`) pays for it once.
        """
        if self._world is None or self._world[0] is not world:
            assert _CORE is not None and self._connected is not None
            twins: weakref.WeakKeyDictionary[World, Any] = self._connected[0].cached_per_thread(
                "world twins", weakref.WeakKeyDictionary
            )
            twin = twins.get(world)
            if twin is None:
                twin = twins[world] = self.twins(world, 1)[0]
            self._world = (world, twin)
        return self._world[1]

    def start_checks(self, world: World) -> StartChecks:
        """``world``'s checks of a restart's start: on its compiled twin where the core runs.

        The twin answers as ``world`` does, in C++. It is the twin :meth:`run_attempt`
        measures on, so the attempt from that start finds its distances measured; on a
        :class:`~mmagents.CorePool`, whose workers have twins of their own, it does not.
        """
        if self._core is None:
            return world
        return _TwinStarts(world, self._checks(world))

    @property
    def runs_attempts(self) -> bool:
        """Whether the core runs this runtime's attempts (a policy of ``CORE_POLICIES``)."""
        return self._core is not None

    def pool(self, workers: int) -> Any:
        """The core's Pool of ``workers`` workers, a Team each, for this robot and plan.

        Each Team is of the connected robot, plan and footsteps
        (:class:`~mmagents.batches.pool.CorePool` drives the Pool).
        """
        assert _CORE is not None and self._connected is not None, "connect() the runtime first"
        return _CORE.Pool([_compiled_team(*self._connected) for _ in range(workers)])

    @staticmethod
    def twins(world: World, workers: int) -> list[Any]:
        """``workers`` compiled twins of ``world``'s checks, each measuring on its own data.

        One for a thread (:meth:`run_attempt`'s), one for each of a pool's workers.
        """
        assert _CORE is not None
        tables = world.tables()
        return [_CORE.World(world.model, world.geometry, tables) for _ in range(workers)]

    def report(self) -> Record:
        """The last attempt's counts: the core's, or the Python agents'."""
        if self._compiled_counts is not None:
            return Record((), self._compiled_counts, ())
        return super().report()


class _TwinStarts:
    """A World's checks of a start, on its compiled twin: the World's answers, in C++.

    (:class:`~mmagents.scene.collisions.StartChecks`.)
    """

    def __init__(self, world: World, twin: Any) -> None:
        self._world, self._twin = world, twin

    def admits(self, q: Any) -> bool:
        return bool(self._twin.admits(q))

    def clearance(self, q: Any) -> tuple[float, str]:
        distance, index = self._twin.clearance_of(q)
        return distance, "" if index < 0 else self._world.pair_name(index)


def _compiled_team(robot: Robot, plan: TeamPlan, footsteps: Footsteps) -> Any:
    """The plan's agents as the core's Team: each one's joint, limits and footstep policy.

    The policies are the Python factory's own (:func:`~mmagents.agents.team.spawn`), read.
    """
    agents: list[tuple[Any, ...]] = []
    for agent in spawn(robot, plan, footsteps).agents:
        if isinstance(agent, MobileBaseAgent):
            base = agent.base
            policies = (_policy(agent.translation), _policy(agent.rotation))
            place = (True, -1, base.idx_q, base.idx_v, False, False, 0.0, 0.0)
            agents.append((*place, *policies, agent.shortens))
            continue
        assert isinstance(agent, JointAgent)
        joint = agent.joint
        kind = joint.kind
        limits = (float(joint.lower), float(joint.upper))
        flags = (kind == "prismatic", kind == "continuous")
        policies = (_policy(agent.footstep), _NO_POLICY)
        place = (False, agent.index, joint.idx_q, joint.idx_v, *flags, *limits)
        agents.append((*place, *policies, agent.shortens))
    return _CORE.Team(
        robot.model, robot.ee_frame_id, agents, list(plan.names), list(_MOVES), State, Step
    )


def _failure(agent: str, round: int, reason: int, proposed: float, checked: float) -> AgentFailure:
    """An agent the core left out, in the words the Python supervisor uses."""
    if reason == 0:
        text = f"proposed f_Obj {proposed!r} but the DKM gives {checked!r}"
    elif reason == 1:
        text = f"proposed f_Obj is not a finite number: {proposed!r:.40}"
    else:
        text = "proposed a malformed base: not finite"
    return AgentFailure(agent, round, text)


__all__ = [
    "CORE_POLICIES",
    "WHY_NOT",
    "CompiledRuntime",
    "available",
    "default_runtime",
]
