"""``solve``: the whole method of the paper in one call."""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping

from numpy.typing import ArrayLike

from mmagents.agents.factory import spawn_agents
from mmagents.agents.supervisor import Supervisor
from mmagents.bus import Bus, LocalBus, ThreadedBus
from mmagents.errors import InvalidInput
from mmagents.faults import Fault, FaultyAgent
from mmagents.footsteps import PAPER_FOOTSTEPS, Breakdown, Footsteps
from mmagents.kinematics import Kinematics
from mmagents.robot import Robot, finite_vector
from mmagents.solution import Solution, Step
from mmagents.trace import message_record
from mmagents.units import MM_PER_M, m_to_mm, mm_to_m
from mmagents.workspace import z_range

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
        faults: for tests, agents to make fail (see :mod:`mmagents.faults`).

    Raises:
        MMAgentsError: on any bad input (the subclass names the value and valid choices).
    """
    started = time.perf_counter()
    target_m = tuple(float(v) for v in mm_to_m(finite_vector("target", target, size=3)))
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
    heights = z_range(robot)
    supervisor = Supervisor(Kinematics(robot), heights, names, team.controls, local, round_timeout)
    try:
        outcome = supervisor.run(start, target_m, epsilon / MM_PER_M, max_iterations)  # type: ignore[arg-type]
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
        trace=tuple(message_record(i, m) for i, m in enumerate(getattr(local, "trace", ()), 1)),
    )
