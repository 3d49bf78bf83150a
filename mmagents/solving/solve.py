"""``solve``: the whole method of the paper in one call; :class:`Solver` for many targets."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.footsteps import PAPER_FOOTSTEPS, Footsteps
from mmagents.agents.supervisor import Supervisor
from mmagents.agents.team import TeamPlan
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.units import length_from_si, point_from_si
from mmagents.problem.metres import warn_if_metres
from mmagents.problem.pose import Orientation
from mmagents.problem.solution import Solution, Status, Step
from mmagents.problem.spec import (
    DEFAULT_EPSILON_MM,
    DEFAULT_EPSILON_ROT_DEG,
    DEFAULT_MARGIN_MM,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_RESTARTS,
    SolveSpec,
    check_options,
    check_progress,
    check_runtime,
    checked_broken,
    checked_robot,
    footsteps_of,
)
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.robot import Robot
from mmagents.robot.workspace import z_range
from mmagents.runtimes.direct import DirectRuntime
from mmagents.solving.attempts import Attempts, pose_result
from mmagents.solving.choose import RUNTIMES, make_runtime
from mmagents.solving.restarts import clear_start
from mmagents.solving.trace import message_record

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from mmagents.agents.runtime import Runtime
    from mmagents.scene.collisions import World
    from mmagents.scene.scene import Scene

__all__ = [
    "DEFAULT_EPSILON_MM",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_RESTARTS",
    "RUNTIMES",
    "Solver",
    "make_runtime",
    "solve",
    "warn_if_metres",
]

#: Statuses after which a restart may follow.
_SHORT = (Status.NO_IMPROVING_MOVE, Status.STALLED)


def solve(
    robot: Robot,
    target: ArrayLike,
    configuration: ArrayLike | None = None,
    base: ArrayLike | None = None,
    *,
    footsteps: Footsteps | Iterable[float] | str = PAPER_FOOTSTEPS,
    epsilon: float = DEFAULT_EPSILON_MM,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    broken: Iterable[str | int] | str | None = None,
    record_trace: bool = False,
    round_timeout: float | None = None,
    progress: Callable[[int, float], None] | None = None,
    restarts: int | None = None,
    seed: int = 0,
    runtime: str | Runtime = "local",
    xmpp: str | None = None,
    remote_agents: bool = False,
    team: str | None = None,
    password: str | None = None,
    ca: str | Path | None = None,
    insecure: bool = False,
    orientation: Orientation | ArrayLike | None = None,
    epsilon_rot: float = DEFAULT_EPSILON_ROT_DEG,
    pose_weight: float | None = None,
    scene: Scene | None = None,
    margin: float = DEFAULT_MARGIN_MM,
    self_collision: bool = True,
    srdf: str | Path | None = None,
) -> Solution:
    """Drive the robot's end-effector to ``target`` with the paper's agents.

    The agents are spawned for this one solve; :class:`Solver` keeps them for many. The
    arguments make a :class:`~mmagents.problem.SolveSpec` (:meth:`SolveSpec.from_paper`)
    and a runtime (:func:`make_runtime`).

    Args:
        robot: the robot, e.g. ``Robot.load("robuter_ulm")``.
        target: (x, y, z) [mm] in the world frame.
        configuration: initial joint values [deg] ([mm] for prismatic); default zero.
        base: initial base (x [mm], y [mm], theta [deg]); default the origin.
        footsteps: a :class:`Footsteps`, a (joint [deg], translation [mm], rotation [deg])
            triple, or a policy's name; default the paper's {1, 5, 1}.
        epsilon: stop when f_Obj < epsilon [mm].
        max_iterations: stop after this many accepted moves, restarts' moves included.
        broken: agents that never move: joint names, 1-based joint indices, "base", or a
            preset name ("none", "joints_3_4", "base").
        record_trace: keep every message in ``Solution.trace``.
        round_timeout: how long the supervisor waits for a round's answers [s]; an agent
            silent for longer is marked failed. Setting it runs the agents on a
            :class:`~mmagents.agents.bus.ThreadedBus` (one thread each); None (the default)
            runs them in this thread, where an agent cannot hang.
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
        runtime: "local" (the agents are objects in this process), "spade" (SPADE agents
            over XMPP: ``pip install 'mmagents[spade]'``; see :mod:`mmagents.xmpp`), or a
            runtime object (:mod:`mmagents.runtimes`). With "spade":
        xmpp: the XMPP server, "HOST:PORT"; None starts an embedded one on 127.0.0.1 for
            this solve.
        remote_agents: start no Control agent here: call the ones served elsewhere
            (``mmagents agents serve``).
        team: the served team's name on the platform; default the robot's name.
        password: the accounts' password on ``xmpp``; default the environment variable
            ``MMAGENTS_XMPP_PASSWORD``.
        ca: with ``xmpp``, a CA file (PEM) the server's certificate is checked against,
            besides the system's trust store (``mmagents agents server`` writes one); the
            password goes only to a server whose certificate is trusted and names its host.
        insecure: with ``xmpp``, accept any certificate (warned).
        orientation: make the target a pose: the effector's orientation, as roll, pitch,
            yaw [deg] (URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll)), a quaternion (w, x, y,
            z), a 3x3 rotation matrix or an :class:`~mmagents.Orientation`. The agents then
            lower the pose cost ``sqrt(d^2 + rho^2 (3 - tr(R_target^T R)))`` and the solve is
            reached when f_Obj < epsilon and the orientation error < ``epsilon_rot``.
        epsilon_rot: with an orientation, its threshold [deg].
        pose_weight: with an orientation, rho [mm per rad]; default the robot's own
            (:func:`~mmagents.problem.pose.default_weight`).
        scene: obstacles (:class:`~mmagents.Scene`) the robot keeps clear of, checked by
            coal on the URDF's collision geometry: the agents propose, and the supervisor
            accepts, only moves whose motion keeps every body at least ``margin`` from the
            scene (and, with ``self_collision``, out of contact with the robot's other
            links; exact footsteps cut a move short where it would leave the margin).
            None (the default) checks no collisions; ``Scene()`` checks self-collision
            alone. A start within the margin is refused
            (:class:`~mmagents.scene.collisions.InCollision`).
        margin: with a scene, the least clearance [mm].
        self_collision: with a scene, keep the robot clear of itself too.
        srdf: with a scene, an SRDF file (example-robot-data ships them: Panda, Talos, ...)
            whose disabled pairs are not checked for self-collision; without one, the pairs
            in contact at the default start are not.

    Raises:
        MMAgentsError: on any bad input (the subclass names the value and valid choices).

    Warns:
        UnitsWarning: the target looks as if it were given in metres (see
            :func:`warn_if_metres`).
    """
    started = time.perf_counter()
    check_progress(progress)
    check_options(record_trace=record_trace, remote_agents=remote_agents)
    check_options(xmpp=xmpp, team=team, password=password)
    check_runtime(runtime, xmpp, remote_agents, team, password)
    spec = SolveSpec.from_paper(
        robot,
        target,
        configuration,
        base,
        footsteps=footsteps,
        broken=broken,
        epsilon=epsilon,
        max_iterations=max_iterations,
        restarts=restarts,
        seed=seed,
        orientation=orientation,
        epsilon_rot=epsilon_rot,
        pose_weight=pose_weight,
        scene=scene,
        margin=margin,
        self_collision=self_collision,
        srdf=srdf,
    )
    if isinstance(runtime, str):
        runtime = make_runtime(
            robot,
            runtime,
            record_trace,
            round_timeout,
            xmpp,
            remote_agents,
            team,
            password,
            ca,
            insecure,
        )
    with Solver(robot, footsteps=spec.footsteps, broken=spec.breakdown, runtime=runtime) as solver:
        return solver.run(spec, progress, started)


def _finite_mm(length: float | None) -> float | None:
    """A length [m] in [mm], or None for none or an infinite one (an empty scene's)."""
    return None if length is None or not math.isfinite(length) else length_from_si(length)


class Solver:
    """One robot's agents, spawned once, solving one target after another.

    :func:`solve` makes one per call. Keep one to pay for the agents' setup once over many
    targets (or use :func:`solve_many`); each :meth:`solve` starts from agents that have
    forgotten the last one, so it returns what :func:`solve` returns for the same input::

        with Solver(robot, footsteps=Footsteps(policy="exact")) as solver:
            solutions = [solver.solve(target) for target in targets]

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
        self.robot = checked_robot(robot)
        if runtime is not None and not all(hasattr(runtime, m) for m in ("connect", "close")):
            raise InvalidInput("runtime", runtime, "'local', 'spade' or a runtime object")
        self.runtime: Runtime = runtime or DirectRuntime()
        try:
            self.footsteps = footsteps_of(footsteps)
            self.breakdown = checked_broken(robot, broken)
            self.plan = TeamPlan.of(robot, self.breakdown)
            self.runtime.connect(robot, self.plan, self.footsteps)
        except BaseException:
            self.runtime.close()  # the embedded server, the agents' hosts: stop them
            raise
        self._kinematics = Kinematics.of_thread(robot)
        self._z_range = z_range(robot)

    def __enter__(self) -> Solver:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the runtime (its threads, server or hosts) and let go of the agents."""
        self.runtime.close()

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
        orientation: Orientation | ArrayLike | None = None,
        epsilon_rot: float = DEFAULT_EPSILON_ROT_DEG,
        pose_weight: float | None = None,
        scene: Scene | None = None,
        margin: float = DEFAULT_MARGIN_MM,
        self_collision: bool = True,
        srdf: str | Path | None = None,
    ) -> Solution:
        """Drive the effector to ``target``: :func:`solve`'s arguments of the same names."""
        started = time.perf_counter()
        spec = SolveSpec.from_paper(
            self.robot,
            target,
            configuration,
            base,
            footsteps=self.footsteps,
            broken=self.breakdown,
            epsilon=epsilon,
            max_iterations=max_iterations,
            restarts=restarts,
            seed=seed,
            orientation=orientation,
            epsilon_rot=epsilon_rot,
            pose_weight=pose_weight,
            scene=scene,
            margin=margin,
            self_collision=self_collision,
            srdf=srdf,
        )
        return self.run(spec, progress, started)

    def run(
        self,
        spec: SolveSpec,
        progress: Callable[[int, float], None] | None = None,
        started: float | None = None,
    ) -> Solution:
        """Solve ``spec``, whose footsteps and breakdown must be this Solver's.

        Args:
            spec: the problem.
            progress: called after each accepted move with the iterations so far (every
                attempt's) and f_Obj [mm].
            started: when the solve began, as :func:`time.perf_counter` (default now).

        Raises:
            InvalidInput: the spec's team is not this Solver's.
        """
        started = time.perf_counter() if started is None else started
        check_progress(progress)
        if not isinstance(spec, SolveSpec):
            raise InvalidInput("spec", spec, "a SolveSpec")
        if spec.footsteps != self.footsteps or spec.breakdown != self.breakdown:
            raise InvalidInput(
                "spec", spec.footsteps.label(), "the footsteps and breakdown of this Solver"
            )
        robot, runtime, start = self.robot, self.runtime, spec.start
        heights = self._heights(spec)
        attempts = Attempts(progress)
        active, attempt_start = self.plan.names, start
        rng: np.random.Generator | None = None  # made when a restart needs it
        aim, world = spec.aim, self._world(spec)
        clearance = None if world is None else world.check_start(robot.q(start))
        while True:
            runtime.begin(world)
            supervisor = Supervisor(
                self._kinematics,
                heights,
                active,
                self.plan.controls,
                runtime,
                aim,
                spec.epsilon_rot,
                world,
            )
            supervisor.clearance = clearance
            # The iteration limit holds for all the attempts together.
            outcome = supervisor.run(
                attempt_start,
                spec.target,
                spec.epsilon,
                spec.max_iterations - attempts.iterations,
                attempts.on_move,
            )
            attempts.add(outcome, attempt_start, runtime, supervisor.clearance)
            if (
                attempts.restarts == spec.restarts
                or attempts.iterations >= spec.max_iterations
                or outcome.status not in _SHORT
            ):
                break
            failed = {f.agent for f in attempts.failures}
            active = tuple(name for name in active if name not in failed)
            rng = rng or np.random.default_rng(spec.seed)
            movable = [m.joint for m in self.plan.members if m.joint is not None]
            drawn, clearance = clear_start(robot, start, movable, rng, world)
            if drawn is None:
                break  # no collision-free start drawn: no more restarts
            attempt_start = drawn
            attempts.restarts += 1
        return self._solution(spec, attempts, heights, started)

    def _heights(self, spec: SolveSpec) -> tuple[float, float]:
        """The reachable heights [m], the start's included; warns of a target in metres."""
        start_z = float(self.robot.effector(spec.start)[2])
        heights = (min(self._z_range[0], start_z), max(self._z_range[1], start_z))
        warn_if_metres(spec.target, heights)
        return heights

    def _world(self, spec: SolveSpec) -> World | None:
        """The checks of ``spec``'s scene, built once per robot and settings."""
        if spec.scene is None:
            return None
        from mmagents.scene.collisions import World

        return World.of(self.robot, spec.scene, spec.margin, spec.self_collision, spec.srdf)

    def _solution(
        self,
        spec: SolveSpec,
        attempts: Attempts,
        heights: tuple[float, float],
        started: float,
    ) -> Solution:
        robot, best = self.robot, attempts.best
        assert best is not None
        distances = [best.f_obj_init, *(f for _, _, f in best.steps)]
        angles: list[float | None] = [None] * len(distances)
        if best.errors:  # a pose target: its f_Obj was the pose cost
            distances = [position for position, _ in best.errors]
            angles = [math.degrees(angle) for _, angle in best.errors]
        return Solution(
            status=best.status,
            f_obj_init_mm=length_from_si(distances[0]),
            f_obj_mm=length_from_si(distances[-1]),
            iterations=attempts.iterations,
            moves=best.moves,
            effector_mm=point_from_si(robot.effector(best.state).tolist()),
            base=robot.base_paper(best.state),
            configuration=robot.configuration_deg(best.state),
            initial=attempts.best_start or spec.start,
            final=best.state,
            trajectory=best.trajectory,
            steps=tuple(
                Step(agent, move, length_from_si(f), angle)
                for (agent, move, _), f, angle in zip(
                    best.steps, distances[1:], angles[1:], strict=True
                )
            ),
            message_counts={k: v for k, v in attempts.counts.items() if v},
            agents=self.plan.names,
            broken=tuple(sorted(self.plan.broken)),
            idle=self.plan.idle,
            z_range_mm=(length_from_si(heights[0]), length_from_si(heights[1])),
            epsilon_mm=length_from_si(spec.epsilon),
            failed=tuple(attempts.failures),
            rounds=attempts.rounds,
            wall_time_s=time.perf_counter() - started,
            joint_names=robot.joint_names,
            joint_units=tuple(j.unit for j in robot.joints),
            trace=tuple(
                message_record(i, m, robot.joints) for i, m in enumerate(attempts.trace, 1)
            ),
            dropped=tuple(attempts.dropped),
            restarts=attempts.restarts,
            pose=None if spec.orientation is None else pose_result(robot, spec, best, angles),
            min_distance_mm=_finite_mm(attempts.best_clearance),
        )
