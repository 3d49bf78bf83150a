"""``solve``: the whole method of the paper in one call."""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Iterable, Mapping

from numpy.typing import ArrayLike

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.bus import Bus, LocalBus, ThreadedBus
from mmagents.agents.factory import spawn_agents
from mmagents.agents.faults import Fault, FaultyAgent
from mmagents.agents.supervisor import Supervisor
from mmagents.errors import InvalidInput, UnitsWarning
from mmagents.footsteps import Footsteps
from mmagents.paper import PAPER_FOOTSTEPS
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.robot import Robot, finite_vector
from mmagents.robot.workspace import z_range
from mmagents.solution import Solution, Step
from mmagents.trace import message_record
from mmagents.units import MM_PER_M, m_to_mm, mm_to_m

#: Default stopping threshold on f_Obj [mm].
DEFAULT_EPSILON_MM = 1.0
#: Default cap on accepted moves.
DEFAULT_MAX_ITERATIONS = 20_000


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
) -> Solution:
    """Drive the robot's end-effector to ``target`` with the paper's agents.

    Args:
        robot: the robot, e.g. ``Robot.load("robuter_ulm")``.
        target: (x, y, z) [mm] in the world frame.
        configuration: initial joint values [deg] ([mm] for prismatic); default zero.
        base: initial base (x [mm], y [mm], theta [deg]); default the origin.
        footsteps: a :class:`Footsteps` or a (joint [deg], translation [mm], rotation [deg])
            triple; default the paper's {1, 5, 1}.
        epsilon: stop when f_Obj < epsilon [mm].
        max_iterations: stop after this many accepted moves.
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

    Raises:
        MMAgentsError: on any bad input (the subclass names the value and valid choices).

    Warns:
        UnitsWarning: the target looks as if it were given in metres (see
            :func:`warn_if_metres`).
    """
    started = time.perf_counter()
    x, y, z = (float(v) for v in mm_to_m(finite_vector("target", target, size=3)))
    target_m = (x, y, z)
    steps_ = footsteps if isinstance(footsteps, Footsteps) else Footsteps.of(footsteps)
    if not (isinstance(epsilon, int | float) and math.isfinite(epsilon) and epsilon > 0):
        raise InvalidInput("epsilon", epsilon, "a finite number > 0 [mm]")
    if (
        isinstance(max_iterations, bool)
        or not isinstance(max_iterations, int)
        or max_iterations < 0
    ):
        raise InvalidInput("max_iterations", max_iterations, "a whole number >= 0")
    breakdown = Breakdown.parse(robot, broken)
    start = robot.state(configuration, base)
    if round_timeout is not None and not (math.isfinite(round_timeout) and round_timeout > 0):
        raise InvalidInput("round_timeout", round_timeout, "a finite number > 0 [s], or None")
    if bus is not None:
        local = bus
    elif round_timeout is not None:
        local = ThreadedBus(record=record_trace)
    else:
        local = LocalBus(record=record_trace)
    team = spawn_agents(robot, steps_, local, breakdown)
    names = tuple(agent.name for agent in team.agents)
    for agent in team.agents:
        if faults and agent.name in faults:
            FaultyAgent(agent, faults[agent.name], local)
    start_z = float(robot.effector(start)[2])
    z_min, z_max = z_range(robot)
    heights = (min(z_min, start_z), max(z_max, start_z))
    warn_if_metres(target_m, heights)
    supervisor = Supervisor(Kinematics(robot), heights, names, team.controls, local, round_timeout)
    on_move = None
    if progress is not None:
        report = progress

        def on_move(iterations: int, f_obj: float) -> None:
            report(iterations, f_obj * MM_PER_M)

    try:
        outcome = supervisor.run(start, target_m, epsilon / MM_PER_M, max_iterations, on_move)
    finally:
        if isinstance(local, ThreadedBus) and bus is None:
            local.close()
    effector = m_to_mm(robot.effector(outcome.state))
    return Solution(
        status=outcome.status,
        f_obj_init_mm=outcome.f_obj_init * MM_PER_M,
        f_obj_mm=outcome.f_obj * MM_PER_M,
        iterations=len(outcome.steps),
        moves=outcome.moves,
        effector_mm=(float(effector[0]), float(effector[1]), float(effector[2])),
        base=robot.base_paper(outcome.state),
        configuration=robot.configuration_deg(outcome.state),
        initial=start,
        final=outcome.state,
        trajectory=outcome.trajectory,
        steps=tuple(Step(agent, move, f * MM_PER_M) for agent, move, f in outcome.steps),
        message_counts={str(k): v for k, v in getattr(local, "counts", {}).items() if v},
        agents=names,
        broken=tuple(sorted(team.broken)),
        idle=team.idle,
        z_range_mm=(heights[0] * MM_PER_M, heights[1] * MM_PER_M),
        epsilon_mm=float(epsilon),
        failed=outcome.failures,
        rounds=outcome.rounds,
        wall_time_s=time.perf_counter() - started,
        joint_names=robot.joint_names,
        joint_units=tuple(j.unit for j in robot.joints),
        trace=tuple(
            message_record(i, m, robot.joints) for i, m in enumerate(getattr(local, "trace", ()), 1)
        ),
    )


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
