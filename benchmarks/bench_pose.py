"""Pose targets side by side: the agents' exact footsteps, DLS, TRAC-IK, roboplan and pink.

For each arm (UR5, Panda, Kinova, UR10), N poses are made by forward kinematics of seeded
random joint values within the limits (continuous joints within +-pi), so every pose is
reachable. The solvers try each from the robot's default start, one after the other on the
same poses in this one process, each made once a robot outside the timed region:

- the agents with exact footsteps and their default restarts (one Solver per robot), on the
  default runtime (the compiled core where it is built); and, on the first ``--python``
  poses alone (default 50), the same agents in Python (``runtime=DirectRuntime()``), the
  reference implementation, their ratios taken to the peers' medians on those same poses;
- DLS (``mmagents.solving.baseline.solve_ik``, 6-D error, the same restarts);
- TRAC-IK (C++, through ``pytracik``): Speed mode, its default 5 ms timeout and 1e-5
  tolerance, the joint limits set from the model, as its URDF reader loses Panda's;
- roboplan's SimpleIk (C++ on Pinocchio): the URDF's chain to the effector, tolerances
  1 mm and 1 deg, 8 restarts (as the agents'), its defaults otherwise (100 iterations a try,
  5 ms in all, joint limits kept by saturating its steps); no collision check of its answer
  (none of the others checks), though roboplan draws its restarts free of self-collision
  (the SRDF's pairs where example-robot-data ships one, adjacent links allowed);
- pink (differential IK, a QP a step by daqp): a FrameTask on the effector, a PostureTask
  toward the start (cost 1e-3), its ConfigurationLimit, steps of dt = 10 ms from the start
  until within 1 mm and 1 deg, at most 300 steps; no restarts.

The peers come with ``pip install 'mmagents[bench]'`` (``benchmarks/peers.py`` sets roboplan
and pink up). Every answer is checked by a forward kinematics of our own: success is within
1 mm and 1 deg. Then the mobile manipulators (TIAGo, PR2's right arm, TIAGo-Pro) with a
planar base, poses made with random bases within 2 m: TRAC-IK cannot move a base, so the
agents, DLS, pink (whose model is the robot's own, the base a Pinocchio planar joint it
integrates as the others) and roboplan (which reads a URDF alone: the base is written into
its copy, a planar joint from a floor link to the root, its chain from the floor). Medians
and 95th percentiles of solve time, the agents' median rounds, and the ratio of each row's
median to each peer's (TRAC-IK, roboplan, pink), all measured in this one run.

    python benchmarks/bench_pose.py [--n 300] [--seed 7] [--only ur5,panda] [--python 50]
"""

from __future__ import annotations

import argparse
import functools
import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from peers import (
    EPSILON_DEG,
    EPSILON_MM,
    RESTARTS,
    Answer,
    PinkIk,
    RoboplanIk,
    chain_links,
    quiet,
)
from peers import reached as reached_q

from mmagents import Robot, Solver, SolveSpec, State
from mmagents.robots import example_robot_data
from mmagents.runtimes import compiled
from mmagents.runtimes.direct import DirectRuntime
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
#: The SRDFs example-robot-data ships for them (roboplan's restarts avoid their pairs).
SRDFS = {
    "ur5": "ur_description/srdf/ur5.srdf",
    "panda": "panda_description/srdf/panda.srdf",
    "kinova": "kinova_description/srdf/kinova.srdf",
    "pr2+base": "pr2_description/srdf/pr2.srdf",
}
#: The peers whose medians divide every row's, in the table's order.
PEERS = ("TRAC-IK", "roboplan", "pink")


@dataclass
class Runs:
    """One solver's outcomes on every pose (or on the first of them)."""

    ok: list[bool] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    rounds: list[int] = field(default_factory=list)

    def row(self, name: str, results: dict[str, Runs]) -> str:
        """One line of the table, its ratios to the peers' medians on the same poses."""
        median = statistics.median(self.seconds)
        p95 = float(np.percentile(self.seconds, 95)) * 1e3
        rounds = f"{statistics.median(self.rounds):8.0f}" if self.rounds else f"{'':8}"
        ratios = ""
        for peer in PEERS:
            runs = results.get(peer)
            if runs is None:
                ratios += f" {'n/a':>9}"
            else:
                ratios += f" {median / statistics.median(runs.seconds[: len(self.seconds)]):9.2f}"
        success = 100.0 * sum(self.ok) / len(self.ok)
        return f"  {name:14} {success:7.1f} % {median * 1e3:9.3f} {p95:9.3f} {rounds}{ratios}"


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
    return reached_q(robot, data, robot.q(state), pose)


def agents(robot: Robot, goals: list[pin.SE3], python: int = 0) -> Runs:
    """The agents on the default runtime; or in Python on the first ``python`` poses."""
    runs, data = Runs(), robot.model.createData()
    runtime = DirectRuntime() if python else None
    with Solver(robot, footsteps="exact", runtime=runtime) as solver:
        for pose in goals[:python] if python else goals:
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


def roboplan(key: str, robot: Robot, goals: list[pin.SE3]) -> Runs:
    path = example_robot_data(ROBOTS[key][0])
    srdf = example_robot_data(SRDFS[key]) if key in SRDFS else None
    solver = RoboplanIk(robot, Path(path), robot.q(robot.neutral_state()), srdf=srdf)
    return peer_runs(robot, goals, solver.solve)


def pink(robot: Robot, goals: list[pin.SE3]) -> Runs:
    return peer_runs(robot, goals, PinkIk(robot, robot.q(robot.neutral_state())).solve)


def peer_runs(robot: Robot, goals: list[pin.SE3], solve: Callable[[pin.SE3], Answer]) -> Runs:
    """A peer's answers to every pose, timed around its own work, checked by our FK."""
    runs, data = Runs(), robot.model.createData()
    for pose in goals:
        answer = solve(pose)
        runs.seconds.append(answer.seconds)
        runs.ok.append(answer.found and reached_q(robot, data, answer.q, pose))
    return runs


def header() -> str:
    ratios = "".join(f" {'/' + peer:>9}" for peer in PEERS)
    return f"  {'solver':14} {'success':>9} {'median ms':>9} {'p95 ms':>9} {'rounds':>8}{ratios}"


def solvers_of(
    key: str, robot: Robot, python: int
) -> dict[str, Callable[[Robot, list[pin.SE3]], Runs]]:
    """What tries the poses of ``ROBOTS[key]``, in the order they run."""
    chosen: dict[str, Callable[[Robot, list[pin.SE3]], Runs]] = {"exact": agents, "DLS": dls}
    if robot.base is None:
        chosen["TRAC-IK"] = functools.partial(trac_ik, key)
    chosen["roboplan"] = functools.partial(roboplan, key)
    chosen["pink"] = pink
    if python:
        chosen["exact, Python"] = functools.partial(agents, python=python)
    return chosen


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300, help="poses per robot")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--only", default="", help="robots, comma-separated")
    parser.add_argument(
        "--python", type=int, default=50, help="poses for the Python agents (0: none)"
    )
    args = parser.parse_args()
    chosen = [k for k in ROBOTS if not args.only or k in args.only.split(",")]
    core = "the compiled core" if compiled.available() else "the Python agents (no core built)"
    python = f"; in Python on the first {min(args.python, args.n)}" if args.python else ""
    print(
        f"{args.n} FK-made poses per robot (seed {args.seed}); success within {EPSILON_MM:g} mm "
        f"and {EPSILON_DEG:g} deg by an independent FK; times per solve; the agents on {core}"
        f"{python}"
    )
    for key in chosen:
        robot = load(key)
        goals = poses(robot, args.n, args.seed)
        solvers = solvers_of(key, robot, args.python)
        results = {name: run(robot, goals) for name, run in solvers.items()}
        print(f"{key} ({len(robot.chain_joints)} joints{', and a base' if robot.base else ''})")
        print(header())
        for name, runs in results.items():
            print(runs.row(name, results), flush=True)


if __name__ == "__main__":
    main()
