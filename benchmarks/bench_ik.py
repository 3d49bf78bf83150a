"""Agents against a classical IK baseline on random reachable targets.

For each robot, N targets are made by forward kinematics from seeded random configurations
within the joint limits (and, for a mobile robot, random base poses within 2 m of the
origin), so every target is reachable. From the same fixed start (the zero configuration)
and with the same epsilon (1 mm), five solvers try each target: the agents with the paper's
fixed footsteps {1, 5, 1}, the agents with adaptive, fuzzy and exact footsteps, and
Pinocchio damped least squares (``mmagents.solving.baseline.solve_ik``), one attempt each (no
restarts: ``bench_suite.py`` measures them). All in one run; medians and
95th percentiles, and the median of solve time over iterations (setup included); then the
agents' cost split into a fixed setup and a cost per round, and the throughput on all the
targets of one call per target against :func:`mmagents.solve_many` (agents spawned once),
in this process and over two. Every target is then solved again by the message-by-message
path (a thread per agent, every message recorded, a fault injector on every agent armed for
a round never reached), which must give the same Solution. The closing line per robot is
for the agents with the footstep policy ``--policy`` (default exact).

    python benchmarks/bench_ik.py [--n 1000] [--seed 0] [--epsilon 1.0] [--policy exact]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mmagents import Footsteps, Robot, Solution, SolveSpec, State, Status, solve, solve_many
from mmagents.agents.faults import Fault
from mmagents.robots import example_robot_data
from mmagents.runtimes.messages import BusRuntime
from mmagents.solving.baseline import solve_ik


@dataclass
class Runs:
    """Per-target outcomes of one solver."""

    success: list[bool]
    iterations: list[int]
    seconds: list[float]

    def per_iteration(self) -> float:
        """Median of solve time over iterations [s], setup included."""
        return statistics.median(
            t / i for t, i in zip(self.seconds, self.iterations, strict=True) if i
        )


def robots() -> dict[str, Robot]:
    return {
        "robuter_ulm": Robot.load("robuter_ulm"),
        "ur5": Robot.from_urdf(
            example_robot_data("ur_description/urdf/ur5_robot.urdf"), ee_frame="tool0"
        ),
        "panda": Robot.from_urdf(
            example_robot_data("panda_description/urdf/panda.urdf"), ee_frame="panda_hand_tcp"
        ),
    }


def targets(robot: Robot, n: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    made = []
    for _ in range(n):
        joints = tuple(float(rng.uniform(j.lower, j.upper)) for j in robot.joints)
        base = None
        if robot.base is not None:
            base = (
                float(rng.uniform(-2, 2)),
                float(rng.uniform(-2, 2)),
                float(rng.uniform(-math.pi, math.pi)),
            )
        made.append(robot.effector(State(base, joints)) * 1000)
    return made


Solver = Callable[[np.ndarray], tuple[Status, int, float]]


def agents(robot: Robot, footsteps: Footsteps, epsilon: float) -> Solver:
    def one(goal: np.ndarray) -> tuple[Status, int, float]:
        s = solve(robot, goal, footsteps=footsteps, epsilon=epsilon, restarts=0)
        return s.status, s.iterations, s.wall_time_s

    return one


def baseline(robot: Robot, epsilon: float) -> Solver:
    def one(goal: np.ndarray) -> tuple[Status, int, float]:
        r = solve_ik(robot, goal, epsilon=epsilon)
        return r.status, r.iterations, r.wall_time_s

    return one


def throughput(robot: Robot, goals: list[np.ndarray], footsteps: Footsteps, eps: float) -> str:
    """Targets solved per second: one solve() each, solve_many here, over 2 processes, 2 threads."""
    rates = []

    def specs() -> list[SolveSpec]:  # one template from the zero start, aimed at each goal
        template = SolveSpec.from_user_units(robot, goals[0], epsilon=eps)
        return [template.aimed_at(goal) for goal in goals]

    for run in (
        lambda: [solve(robot, goal, footsteps=footsteps, epsilon=eps) for goal in goals],
        lambda: solve_many(robot, specs(), footsteps=footsteps),
        lambda: solve_many(robot, specs(), footsteps=footsteps, processes=2),
        lambda: solve_many(robot, specs(), footsteps=footsteps, workers=2),
    ):
        started = time.perf_counter()
        run()
        rates.append(len(goals) / (time.perf_counter() - started))
    return (
        f"targets/s: solve() each {rates[0]:.0f}, solve_many {rates[1]:.0f}, "
        f"solve_many on 2 processes {rates[2]:.0f} (their start-up included), "
        f"on 2 threads {rates[3]:.0f}"
    )


def same_by_messages(
    robot: Robot, goals: list[np.ndarray], footsteps: Footsteps, eps: float
) -> str:
    """Solve every target lean and message by message; they must agree (else it raises)."""
    never = 10**9
    for number, goal in enumerate(goals, start=1):
        lean = solve(robot, goal, footsteps=footsteps, epsilon=eps)
        faults = {name: Fault("raise", round=never) for name in (*lean.agents, *lean.broken)}
        slow = solve(
            robot,
            goal,
            footsteps=footsteps,
            epsilon=eps,
            runtime=BusRuntime(record=True, timeout=30.0, faults=faults),
        )
        if not _same(lean, slow):
            raise AssertionError(f"target {number} {goal.tolist()}: the paths differ")
    n = len(goals)
    return f"message-by-message path (threads, trace, injectors): same Solution on {n}/{n} targets"


def _same(lean: Solution, slow: Solution) -> bool:
    def apart(a: State, b: State) -> float:
        values = [*a.joints, *(a.base or ())], [*b.joints, *(b.base or ())]
        return max((abs(x - y) for x, y in zip(*values, strict=True)), default=0.0)

    return (lean.status, lean.iterations, lean.rounds, lean.steps, lean.failed) == (
        slow.status,
        slow.iterations,
        slow.rounds,
        slow.steps,
        slow.failed,
    ) and apart(lean.final, slow.final) <= 1e-12


def percentile(values: Sequence[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else math.nan


def run(solver: Solver, goals: list[np.ndarray]) -> Runs:
    runs = Runs([], [], [])
    for goal in goals:
        status, iterations, seconds = solver(goal)
        runs.success.append(status is Status.REACHED)
        runs.iterations.append(iterations)
        runs.seconds.append(seconds)
    return runs


HEADER = (
    f"  {'solver':<16} {'success':>8} {'it med':>7} {'it p95':>7} "
    f"{'t med [ms]':>11} {'t p95 [ms]':>11} {'t/baseline':>11} {'t/it [us]':>10}"
)
POLICIES = ("adaptive", "fuzzy", "exact")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--epsilon", type=float, default=1.0, help="[mm]")
    parser.add_argument("--policy", choices=POLICIES, default="exact", help="for the closing lines")
    args = parser.parse_args()
    summary = []
    for name, robot in robots().items():
        goals = targets(robot, args.n, args.seed)
        print(f"\n{name}: {args.n} FK-made targets, epsilon {args.epsilon:g} mm, start at zero")
        print(HEADER)
        # The baseline first, so that each row can be printed (with its ratio) as it is done.
        solvers = {
            "baseline DLS": baseline(robot, args.epsilon),
            "agents {1,5,1}": agents(robot, Footsteps(1, 5, 1), args.epsilon),
            **{
                f"agents {policy}": agents(robot, Footsteps(policy=policy), args.epsilon)
                for policy in POLICIES
            },
        }
        results: dict[str, Runs] = {}
        for label, solver in solvers.items():
            r = results[label] = run(solver, goals)
            median_time = statistics.median(r.seconds)
            base_time = statistics.median(results["baseline DLS"].seconds)
            print(
                f"  {label:<16} {100 * np.mean(r.success):7.1f}% "
                f"{statistics.median(r.iterations):7.0f} {percentile(r.iterations, 95):7.0f} "
                f"{1000 * median_time:11.3f} {1000 * percentile(r.seconds, 95):11.3f} "
                f"{median_time / base_time:11.2f} {1e6 * r.per_iteration():10.1f}",
                flush=True,
            )
        chosen, classic = results[f"agents {args.policy}"], results["baseline DLS"]
        setup = statistics.median(
            solve(
                robot, goal, footsteps=Footsteps(policy=args.policy), max_iterations=0
            ).wall_time_s
            for goal in goals[:200]
        )
        rounds = statistics.median(
            (t - setup) / i for t, i in zip(chosen.seconds, chosen.iterations, strict=True) if i
        )
        print(
            f"  cost model, agents {args.policy}: setup (agents spawned, result built) "
            f"{1e3 * setup:.3f} ms + {1e6 * rounds:.1f} us per round; "
            f"DLS {1e6 * classic.per_iteration():.1f} us per iteration"
        )
        chosen_footsteps = Footsteps(policy=args.policy)
        for label, footsteps, some in (
            (args.policy, chosen_footsteps, goals),
            ("{1,5,1}", Footsteps(1, 5, 1), goals[:300]),  # 20-40 times longer a target
        ):
            rates = throughput(robot, some, footsteps, args.epsilon)
            print(f"  {label} on {len(some)} targets, {rates}", flush=True)
        print("  " + same_by_messages(robot, goals, chosen_footsteps, args.epsilon), flush=True)
        summary.append(
            f"{name}: success agent={100 * np.mean(chosen.success):.1f}% "
            f"baseline={100 * np.mean(classic.success):.1f}% "
            "median time ratio agent/baseline="
            f"{statistics.median(chosen.seconds) / statistics.median(classic.seconds):.2f}"
        )
    print(f"\nagent = agents with {args.policy} footsteps")
    print("\n".join(summary))


if __name__ == "__main__":
    main()
