"""A tool free about its own z axis: the agents aiming that axis alone, beside full poses.

For each arm, N poses are made by forward kinematics of seeded random joint values within
the limits, then turned at random about the tool's own z axis: a drill's target, which any
turn about z reaches. The agents (exact footsteps, one Solver per robot) solve each twice
from the default start: with ``free_axis="z"`` (only the tool's z aimed) and as a full pose
(the turned orientation itself, as a solver without per-axis freedom must be given it).
Success is judged by this script's own forward kinematics: within 1 mm, and within 1 deg
between the tool's z and the target's (free) or of the whole orientation (full). Medians of
rounds and solve time, and their ratios, all from this one run.

    python benchmarks/bench_free_axis.py [--n 100] [--seed 3] [--only ur5,panda]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
import pinocchio as pin

from mmagents import Footsteps, Robot, Solver, SolveSpec
from mmagents.robots import example_robot_data

#: name -> (URDF below example-robot-data's robots/, effector frame)
ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0"),
}
EPSILON_MM, EPSILON_DEG = 1.0, 1.0


#: A target: its position [mm] and rotation (3x3).
Goal = tuple[np.ndarray, np.ndarray]


def goals(robot: Robot, count: int, rng: np.random.Generator) -> list[Goal]:
    """``count`` reachable (position [mm], rotation) targets, each turned about the tool's z."""
    data = robot.model.createData()
    made = []
    for _ in range(count):
        values = [rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi)) for j in robot.joints]
        state = robot.state(np.degrees(values))
        pin.framesForwardKinematics(robot.model, data, robot.q(state))
        placement = data.oMf[robot.ee_frame_id]
        spin = pin.exp3(np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)]))
        made.append((placement.translation * 1000.0, placement.rotation @ spin))
    return made


def errors(robot: Robot, state: object, goal: Goal) -> tuple[float, float, float]:
    """Position error [mm], z-axis angle [deg] and whole-orientation angle [deg], by FK here."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q(state))
    placement = data.oMf[robot.ee_frame_id]
    position, rotation = goal
    axis = float(np.clip(placement.rotation[:, 2] @ rotation[:, 2], -1.0, 1.0))
    whole = float(np.linalg.norm(pin.log3(rotation.T @ placement.rotation)))
    return (
        float(np.linalg.norm(placement.translation * 1000.0 - position)),
        math.degrees(math.acos(axis)),
        math.degrees(whole),
    )


def run(robot: Robot, targets: list[Goal], free: bool) -> dict[str, list]:
    """Solve each target, free about z or as a full pose; success by :func:`errors`."""
    found: dict[str, list] = {"ok": [], "rounds": [], "seconds": []}
    with Solver(robot, footsteps=Footsteps(policy="exact")) as solver:
        for position, rotation in targets:
            extra = {"free_axis": "z"} if free else {}
            started = time.perf_counter()
            spec = SolveSpec.from_user_units(robot, position, orientation=rotation, **extra)
            solution = solver.solve(spec)
            found["seconds"].append(time.perf_counter() - started)
            found["rounds"].append(solution.rounds)
            distance, axis, whole = errors(robot, solution.final, (position, rotation))
            angle = axis if free else whole
            found["ok"].append(distance < EPSILON_MM and angle < EPSILON_DEG)
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100, help="targets per robot")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--only", default=",".join(ROBOTS), help="robots, comma-separated")
    args = parser.parse_args()
    print(f"{args.n} FK-made targets a robot, turned about the tool's z; exact footsteps")
    print(f"  {'robot':8} {'aim':10} {'success':>8} {'rounds':>7} {'median ms':>9} {'ms ratio':>8}")
    for key in args.only.split(","):
        path, frame = ROBOTS[key]
        robot = Robot.load(example_robot_data(path), ee_frame=frame)
        targets = goals(robot, args.n, np.random.default_rng(args.seed))
        free, full = run(robot, targets, True), run(robot, targets, False)
        base = statistics.median(full["seconds"])
        for name, found in (("free z", free), ("full pose", full)):
            median = statistics.median(found["seconds"])
            print(
                f"  {key:8} {name:10} {100 * sum(found['ok']) / len(found['ok']):7.1f}% "
                f"{statistics.median(found['rounds']):7.0f} {1000 * median:9.2f} "
                f"{median / base:8.2f}"
            )


if __name__ == "__main__":
    main()
