"""Cost of one solver iteration against the bare Pinocchio FK calls it needs.

On RobuTER/ULM Task 2 ({1, 5, 1}, no breakdown) an iteration asks 6 Joint agents for two
virtual moves each and the base agent for four: 16 forward-kinematics calls. This script
times, side by side in one run and over several repeats:

- the solver's wall time per iteration (agents, 22 messages a round, the FK calls), on the
  compiled core (the default) and on the Python agents (``runtime="python"``);
- 16 bare ``pin.forwardKinematics`` + ``pin.updateFramePlacement`` calls;
- 16 f_Obj evaluations as a DKM call each would make them (FK, the effector's position,
  its distance to the target), as the agents did before they shared one DKM pass a round;
- the agents' decisions alone: each of the 7 agents' ``best_move`` on one shared snapshot,
  without messages or checks: the floor of the agents' share of an iteration;

and prints the medians, the ratio Python / compiled and the ratio of a compiled iteration
to its 16 bare FK calls through Pinocchio's Python API (the goal: at most 0.5).

    python benchmarks/bench_solver.py [--repeats 9]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
import pinocchio as pin

from mmagents import Footsteps, Robot, State, paper_task, solve
from mmagents.agents.team import TeamPlan, spawn
from mmagents.robot.kinematics import Kinematics

FK_PER_ITERATION = 16


def solver_iteration_us(robot: Robot, runtime: str = "compiled") -> tuple[float, int]:
    """A solve's wall time per iteration [us] (setup included), and its iterations."""
    task = paper_task(2)
    solution = solve(robot, task.target, task.configuration, task.base, runtime=runtime)
    return solution.wall_time_s / solution.iterations * 1e6, solution.iterations


def _configurations(robot: Robot) -> list[np.ndarray]:
    """64 seeded random configuration vectors within the joint limits."""
    rng, kinematics = np.random.default_rng(0), Kinematics(robot)
    states = [
        State(
            (float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)), float(rng.uniform(-3, 3))),
            tuple(float(rng.uniform(j.lower, j.upper)) for j in robot.joints),
        )
        for _ in range(64)
    ]
    return [kinematics.q(state) for state in states]


def bare_fk_us(robot: Robot, iterations: int) -> float:
    model, data, frame = robot.model, robot.model.createData(), robot.ee_frame_id
    qs = _configurations(robot)
    started = time.perf_counter()
    for i in range(iterations):
        for k in range(FK_PER_ITERATION):
            pin.forwardKinematics(model, data, qs[(i + k) % 64])
            pin.updateFramePlacement(model, data, frame)
    return (time.perf_counter() - started) / iterations * 1e6


def f_obj_evaluations_us(robot: Robot, iterations: int) -> float:
    kinematics, target = Kinematics(robot), (-4.26, 0.0, 0.665)
    qs = _configurations(robot)
    started = time.perf_counter()
    for i in range(iterations):
        for k in range(FK_PER_ITERATION):
            kinematics.distance(qs[(i + k) % 64], target)
    return (time.perf_counter() - started) / iterations * 1e6


def decisions_us(robot: Robot, iterations: int) -> float:
    """The 7 agents' best_move on a snapshot of a round's state, per iteration [us]."""
    task = paper_task(2)
    state = robot.state(task.configuration, task.base)
    target = tuple(float(v) / 1000 for v in task.target)
    snapshot = Kinematics(robot).snapshot(robot.q(state))
    f_obj = math.dist(snapshot.effector, target)
    agents = spawn(robot, TeamPlan.of(robot), Footsteps(1, 5, 1)).agents
    started = time.perf_counter()
    for _ in range(iterations):
        for agent in agents:
            agent.best_move(state, f_obj, target, snapshot)
    return (time.perf_counter() - started) / iterations * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    robot = Robot.load("robuter_ulm")
    solver_iteration_us(robot)  # warm-up: builds the cached workspace heights
    solver, python, fk, f_obj, decisions = [], [], [], [], []
    iterations = 0
    for _ in range(args.repeats):
        cost, iterations = solver_iteration_us(robot)
        solver.append(cost)
        python.append(solver_iteration_us(robot, "python")[0])
        fk.append(bare_fk_us(robot, iterations))
        f_obj.append(f_obj_evaluations_us(robot, iterations))
        decisions.append(decisions_us(robot, iterations))
    ratios = [s / f for s, f in zip(solver, fk, strict=True)]
    print(f"RobuTER/ULM Task 2, {{1, 5, 1}}: {iterations} iterations; medians of {args.repeats}")
    print(f"solver cost per iteration, compiled: {statistics.median(solver):8.2f} us")
    print(f"solver cost per iteration, Python:   {statistics.median(python):8.2f} us")
    print(f"{FK_PER_ITERATION} bare FK calls:                    {statistics.median(fk):8.2f} us")
    print(
        f"{FK_PER_ITERATION} f_Obj evaluations (FK + distance): {statistics.median(f_obj):8.2f} us"
    )
    print(f"the 7 Python agents' decisions alone: {statistics.median(decisions):8.2f} us")
    rest = statistics.median(python) - statistics.median(decisions)
    print(f"Python: one DKM pass, messages, checks: {rest:8.2f} us")
    speedup = [p / s for p, s in zip(python, solver, strict=True)]
    print(f"Python/compiled iteration ratio: {statistics.median(speedup):.2f}")
    print(f"iteration/fk ratio (compiled): {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
