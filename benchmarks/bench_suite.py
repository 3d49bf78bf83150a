"""The robot suite: the agents and the DLS baseline on the arms and mobile manipulators people use.

For each robot (example-robot-data's, with the end-effector frame a user would pick, and
ours), N targets are made by forward kinematics from seeded random joint values within the
limits (and, with a base, random base poses within 2 m), so every target is reachable.
From the default start, with epsilon 1 mm, three solvers try each: the agents with the
paper's fixed {1, 5, 1} (no restarts, as the paper), the agents with exact footsteps and
their default restarts, and damped least squares with the same restarts. Success, median
and 95th-percentile iterations (every attempt counted) and median time; the closing line
per robot compares exact footsteps with DLS.

    python benchmarks/bench_suite.py [--n 200] [--seed 0] [--only ur5,panda]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable

import numpy as np

from mmagents import Footsteps, Robot, State, Status, solve
from mmagents.robots import example_robot_data
from mmagents.solving.baseline import solve_ik
from mmagents.solving.solve import DEFAULT_RESTARTS

#: name -> (URDF below example-robot-data's robots/, or a bundled name; frame; add a base)
SUITE = {
    "robuter_ulm": ("robuter_ulm", None, False),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", False),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0", False),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", False),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", False),
    "tiago+base": ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link", True),
    "tiago_pro+base": ("tiago_pro_description/robots/tiago_pro.urdf", "arm_right_tool_link", True),
    "pr2 arm+base": ("pr2_description/urdf/pr2.urdf", "r_gripper_tool_frame", True),
    "talos arm": ("talos_data/robots/talos_left_arm.urdf", "wrist_left_ft_tool_link", False),
    "talos full": ("talos_data/robots/talos_full_v2.urdf", "wrist_right_ft_tool_link", False),
    "baxter arm": ("baxter_description/urdf/baxter.urdf", "left_gripper", False),
    "solo12 leg": ("solo_description/robots/solo12.urdf", "FL_FOOT", False),
}
EXACT_RESTARTS = DEFAULT_RESTARTS["exact"]


def load(name: str) -> Robot:
    source, frame, base = SUITE[name]
    if "/" not in source:
        return Robot.load(source)
    return Robot.from_urdf(example_robot_data(source), mobile_base=base, ee_frame=frame)


def targets(robot: Robot, n: int, seed: int) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    made = []
    for _ in range(n):
        joints = tuple(
            float(rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi))) for j in robot.joints
        )
        base = None
        if robot.base is not None:
            base = (*rng.uniform(-2, 2, 2).tolist(), float(rng.uniform(-math.pi, math.pi)))
        made.append((robot.effector(State(base, joints)) * 1000).tolist())
    return made


Result = tuple[bool, int, float]


def fixed(robot: Robot) -> Callable[[list[float]], Result]:
    def one(goal: list[float]) -> Result:
        s = solve(robot, goal, footsteps=Footsteps(1, 5, 1), restarts=0)
        return s.status is Status.REACHED, s.iterations, s.wall_time_s

    return one


def exact(robot: Robot) -> Callable[[list[float]], Result]:
    def one(goal: list[float]) -> Result:
        s = solve(robot, goal, footsteps=Footsteps(policy="exact"))
        return s.status is Status.REACHED, s.iterations, s.wall_time_s

    return one


def dls(robot: Robot) -> Callable[[list[float]], Result]:
    def one(goal: list[float]) -> Result:
        r = solve_ik(robot, goal, restarts=EXACT_RESTARTS)
        return r.status is Status.REACHED, r.iterations, r.wall_time_s

    return one


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", default="", help="comma-separated robot names")
    args = parser.parse_args()
    names = [n for n in SUITE if not args.only or n in args.only.split(",")]
    print(f"{args.n} FK-made targets per robot, epsilon 1 mm, from the default start")
    print(
        f"{'robot':<15} {'solver':<22} {'success':>8} {'it med':>7} {'it p95':>7} "
        f"{'t med [ms]':>11}"
    )
    closing = []
    for name in names:
        robot = load(name)
        goals = targets(robot, args.n, args.seed)
        medians = {}
        successes = {}
        for label, make in (
            ("agents {1,5,1}", fixed),
            (f"agents exact, {EXACT_RESTARTS} restarts", exact),
            (f"DLS, {EXACT_RESTARTS} restarts", dls),
        ):
            solver = make(robot)
            started = time.perf_counter()
            results = [solver(goal) for goal in goals]
            success = 100 * np.mean([r[0] for r in results])
            iterations = [r[1] for r in results]
            seconds = [r[2] for r in results]
            medians[label.split(",")[0]] = statistics.median(seconds)
            successes[label.split(",")[0]] = success
            print(
                f"{name:<15} {label:<22} {success:7.1f}% {statistics.median(iterations):7.0f} "
                f"{np.percentile(iterations, 95):7.0f} {1000 * statistics.median(seconds):11.3f}"
                f"   ({time.perf_counter() - started:.0f} s)",
                flush=True,
            )
        closing.append(
            f"{name}: success agent={successes['agents exact']:.1f}% "
            f"baseline={successes['DLS']:.1f}% median time ratio agent/baseline="
            f"{medians['agents exact'] / medians['DLS']:.2f}"
        )
    print("\nagent = agents with exact footsteps and their default restarts; baseline = DLS")
    print("\n".join(closing))


if __name__ == "__main__":
    main()
