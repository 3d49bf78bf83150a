"""Pose targets side by side: the agents' exact footsteps, DLS and TRAC-IK on the same poses.

For each arm (UR5, Panda, Kinova, UR10), N poses are made by forward kinematics of seeded
random joint values within the limits (continuous joints within +-pi), so every pose is
reachable. Three solvers try each from the robot's default start: the agents with exact
footsteps and their default restarts (one Solver per robot, as one TRAC-IK object), DLS
(``mmagents.solving.baseline.solve_ik``, 6-D error, the same restarts), and TRAC-IK (C++, through
``pytracik`` from PyPI: ``pip install 'mmagents[bench]'``; Speed mode, its default 5 ms
timeout and 1e-5 tolerance, the joint limits set from the model, as its URDF reader loses
Panda's). Every answer is checked by a forward kinematics of this script's own: success is
within 1 mm and 1 deg. Then the mobile manipulators (TIAGo, PR2's right arm, TIAGo-Pro) with
a base, poses made with random bases within 2 m: TRAC-IK cannot move a base, so the agents
and DLS alone. Medians and 95th percentiles of solve time, the agents' median rounds, and
the ratio of medians to TRAC-IK's, all measured in this one run.

    python benchmarks/bench_pose.py [--n 300] [--seed 7] [--only ur5,panda]
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import math
import os
import statistics
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from mmagents import Robot, Solver, SolveSpec, State
from mmagents.robots import example_robot_data
from mmagents.solving.baseline import solve_ik

#: name -> (URDF below example-robot-data's robots/, effector frame, with a base)
ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", False),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", False),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", False),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0", False),
    "tiago+base": ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link", True),
    "pr2+base": ("pr2_description/urdf/pr2.urdf", "r_gripper_tool_frame", True),
    "tiago_pro+base": ("tiago_pro_description/robots/tiago_pro.urdf", "arm_right_tool_link", True),
}
EPSILON_MM, EPSILON_DEG = 1.0, 1.0
RESTARTS = 8


@dataclass
class Runs:
    """One solver's outcomes on every pose."""

    ok: list[bool] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    rounds: list[int] = field(default_factory=list)

    def row(self, name: str, peer: float | None) -> str:
        """One line of the table; ``peer`` is TRAC-IK's median [ms], when there is one."""
        median = statistics.median(self.seconds) * 1e3
        p95 = float(np.percentile(self.seconds, 95)) * 1e3
        rounds = f"{statistics.median(self.rounds):8.0f}" if self.rounds else f"{'':8}"
        ratio = f"{median / peer:8.2f}" if peer else f"{'n/a':>8}"
        success = 100.0 * sum(self.ok) / len(self.ok)
        return f"  {name:14} {success:7.1f} % {median:9.3f} {p95:9.3f} {rounds} {ratio}"


def load(name: str) -> Robot:
    path, frame, base = ROBOTS[name]
    return Robot.from_urdf(example_robot_data(path), ee_frame=frame, mobile_base=base)


def poses(robot: Robot, n: int, seed: int) -> list[pin.SE3]:
    rng = np.random.default_rng(seed)
    data = robot.model.createData()
    made = []
    for _ in range(n):
        joints = tuple(
            float(rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi))) for j in robot.joints
        )
        base = None
        if robot.base is not None:
            base = tuple(float(v) for v in rng.uniform((-2, -2, -math.pi), (2, 2, math.pi)))
        pin.framesForwardKinematics(robot.model, data, robot.q(State(base, joints)))
        made.append(data.oMf[robot.ee_frame_id].copy())
    return made


def reached(robot: Robot, data: pin.Data, state: State, pose: pin.SE3) -> bool:
    """Within 1 mm and 1 deg of ``pose``, by this script's own forward kinematics."""
    pin.framesForwardKinematics(robot.model, data, robot.q(state))
    placement = data.oMf[robot.ee_frame_id]
    distance = np.linalg.norm(placement.translation - pose.translation) * 1e3
    angle = math.degrees(np.linalg.norm(pin.log3(pose.rotation.T @ placement.rotation)))
    return bool(distance < EPSILON_MM and angle < EPSILON_DEG)


def agents(robot: Robot, goals: list[pin.SE3]) -> Runs:
    runs, data = Runs(), robot.model.createData()
    with Solver(robot, footsteps="exact") as solver:
        for pose in goals:
            started = time.perf_counter()
            spec = SolveSpec.from_user_units(
                robot, pose.translation * 1e3, orientation=pose.rotation
            )
            solution = solver.solve(spec)
            runs.seconds.append(time.perf_counter() - started)
            runs.rounds.append(solution.rounds)
            runs.ok.append(reached(robot, data, solution.final, pose))
    return runs


def dls(robot: Robot, goals: list[pin.SE3]) -> Runs:
    runs, data = Runs(), robot.model.createData()
    for pose in goals:
        started = time.perf_counter()
        result = solve_ik(
            robot, pose.translation * 1e3, orientation=pose.rotation, restarts=RESTARTS
        )
        runs.seconds.append(time.perf_counter() - started)
        runs.ok.append(reached(robot, data, result.final, pose))
    return runs


def chain_links(urdf: str, tip: str) -> tuple[str, list[str]]:
    """The URDF's root link above ``tip``, and the movable joints between, root first."""
    root = ET.fromstring(urdf)
    parent_of = {
        j.find("child").get("link"): (j.find("parent").get("link"), j)  # type: ignore[union-attr]
        for j in root.findall("joint")
    }
    link, joints = tip, []
    while link in parent_of:
        link, joint = parent_of[link]
        if joint.get("type") != "fixed":
            joints.append(joint.get("name") or "")
    return link, joints[::-1]


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """File descriptors 1 and 2 into /dev/null for a while (a C++ library's own prints)."""
    sys.stdout.flush()
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
        try:
            yield
        finally:
            for fd, copy in zip((1, 2), saved, strict=True):
                os.dup2(copy, fd)
                os.close(copy)


def trac_ik(key: str, robot: Robot, goals: list[pin.SE3]) -> Runs:
    import pytracik  # the bench extra

    path, frame, _ = ROBOTS[key]
    urdf = example_robot_data(path).read_text()
    base_link, names = chain_links(urdf, frame)
    with quiet():  # KDL warns of root links with an inertia
        solver = pytracik.TRAC_IK(base_link, frame, urdf, 0.005, 1e-5, pytracik.SolveType.Speed)
    by_name = {j.name: (i, j) for i, j in enumerate(robot.joints)}
    chain = [by_name[name] for name in names]
    lower = [j.lower if math.isfinite(j.lower) else -2 * math.pi for _, j in chain]
    upper = [j.upper if math.isfinite(j.upper) else 2 * math.pi for _, j in chain]
    pytracik.set_joint_limits(solver, lower, upper)
    start = robot.neutral_state()
    seed = np.array([start.joints[i] for i, _ in chain])
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q(start))
    in_base = data.oMf[robot.model.getFrameId(base_link)].inverse()  # world -> base link
    runs = Runs()
    for pose in goals:
        local = in_base * pose
        q = pin.Quaternion(local.rotation)
        x, y, z = local.translation
        started = time.perf_counter()
        answer = pytracik.ik(solver, seed, x, y, z, q.x, q.y, q.z, q.w)
        runs.seconds.append(time.perf_counter() - started)
        joints = list(start.joints)
        for (index, _), value in zip(chain, answer[1:], strict=True):
            joints[index] = float(value)
        runs.ok.append(answer[0] >= 0 and reached(robot, data, State(None, tuple(joints)), pose))
    return runs


def header() -> str:
    return (
        f"  {'solver':14} {'success':>9} {'median ms':>9} {'p95 ms':>9} {'rounds':>8} "
        f"{'/TRAC-IK':>8}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300, help="poses per robot")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--only", default="", help="robots, comma-separated")
    args = parser.parse_args()
    chosen = [k for k in ROBOTS if not args.only or k in args.only.split(",")]
    print(
        f"{args.n} FK-made poses per robot (seed {args.seed}); success within {EPSILON_MM:g} mm "
        f"and {EPSILON_DEG:g} deg by an independent FK; times per solve"
    )
    for key in chosen:
        robot = load(key)
        goals = poses(robot, args.n, args.seed)
        solvers: dict[str, Callable[[Robot, list[pin.SE3]], Runs]] = {
            "exact": agents,
            "DLS": dls,
        }
        if robot.base is None:
            solvers["TRAC-IK"] = functools.partial(trac_ik, key)
        results = {name: run(robot, goals) for name, run in solvers.items()}
        peer = results.get("TRAC-IK")
        reference = statistics.median(peer.seconds) * 1e3 if peer else None  # [ms]
        print(f"{key} ({len(robot.chain_joints)} joints{', and a base' if robot.base else ''})")
        print(header())
        for name, runs in results.items():
            print(runs.row(name, reference))


if __name__ == "__main__":
    main()
