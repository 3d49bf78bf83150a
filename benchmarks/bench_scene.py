"""The agents in a scene against the same solves without one, a blind DLS, and roboplan.

Three scenes, each with FK-made position targets whose configurations keep the margin
(10 mm) from the scene and from the robot itself (our check), exact footsteps:

- a table in front of UR5 and of Panda;
- a shelf of three boards in front of Panda;
- a room, a table and a wall, around TIAGo and RobuTER/ULM on their mobile bases.

Self-collision as each robot's users would check it: with the SRDF example-robot-data
ships for UR5 and Panda, without one for TIAGo and RobuTER/ULM. For each: the share
reached within 1 mm; the paths that come within the scene (distance < 0: a collision) by
an independent check, Pinocchio's own reading of the URDF's collision geometry (meshes,
not our convex hulls) and coal shapes of the scene made here, on every state of the path
and on the motions between them, every 0.5 deg of any joint and 5 mm of the base's
drive; the median time per solve, and its ratio to the same solves without the scene.
The DLS baseline (blind to the scene) on the same targets: how many of its straight
joint-space paths from the start to its answer touch the scene.

Then, for UR5 and Panda over their tables, poses: the effector's placement at the same
configurations, solved by the agents with the scene and by roboplan's SimpleIk (C++ on
Pinocchio, ``pip install 'mmagents[bench]'``; ``benchmarks/peers.py``) with its collision
checks on, one after the other on each pose, from the same start. roboplan is given the
URDF's collision meshes, the same SRDF, and the table as a box grown by the margin on each
side (its check has no margin of its own); tolerances 1 mm and 1 deg, 8 restarts, its
defaults otherwise (100 iterations a try, 5 ms in all). Reached: within 1 mm and 1 deg by
an independent FK; colliding: by the independent check, of the agents' whole path and of
roboplan's answer (an IK answer, no path); the median time and its ratio to roboplan's.

    python benchmarks/bench_scene.py [--n 100] [--seed 7] [--robots ur5,tiago,robuter]
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from peers import EPSILON_DEG, EPSILON_MM, RoboplanIk, reached

from mmagents import Robot, Scene, State, solve
from mmagents.robots import example_robot_data, example_robot_data_root
from mmagents.scene.collisions import World
from mmagents.scene.scene import WorldSpec
from mmagents.solving.baseline import solve_ik

#: name -> (URDF below example-robot-data's robots/, effector frame, with a base, scene)
ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", False, "low table"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", False, "table"),
    "panda-shelf": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", False, "shelf"),
    "tiago": ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link", True, "room"),
    "robuter": ("robuter_ulm", "ulm_tool", True, "room"),  # ours, its base in its URDF
}
#: The SRDFs example-robot-data ships for them (TIAGo's: none; its pairs in contact at
#: the default start are left out instead), as their users would pass with ``--srdf``.
SRDFS = {
    "ur5": "ur_description/srdf/ur5.srdf",
    "panda": "panda_description/srdf/panda.srdf",
    "panda-shelf": "panda_description/srdf/panda.srdf",
}
SCENES = {  # [mm]
    "table": [{"kind": "box", "name": "table", "size": [600, 1000, 40], "position": [650, 0, -40]}],
    "low table": [
        {"kind": "box", "name": "table", "size": [600, 1000, 40], "position": [650, 0, -140]}
    ],
    "shelf": [
        {"kind": "box", "name": f"board {i}", "size": [300, 800, 20], "position": [700, 0, z]}
        for i, z in enumerate((150, 450, 750), 1)
    ],
    "room": [
        # Within reach of the bases' +-500 mm: the blind solves of both robots touch it.
        {"kind": "box", "name": "table", "size": [800, 1200, 40], "position": [1100, 0, 600]},
        {"kind": "box", "name": "wall", "size": [4000, 100, 2500], "position": [0, -1100, 1250]},
    ],
}
#: The robots whose scene also gets pose targets, beside roboplan's SimpleIk.
POSES = ("ur5", "panda")


def scene_of(name: str) -> Scene:
    scene = Scene()
    for item in SCENES[name]:
        fields = dict(item)
        scene.add(fields.pop("kind"), **fields)
    return scene


def load(key: str) -> Robot:
    """The robot of ``ROBOTS[key]``: from example-robot-data, or bundled with mmagents."""
    source, frame, base, _ = ROBOTS[key]
    if "/" not in source:
        return Robot.load(source)
    return Robot.from_urdf(example_robot_data(source), ee_frame=frame, mobile_base=base)


class Independent:
    """Pinocchio's own reading of the collision meshes, and coal boxes of the scene."""

    def __init__(self, robot: Robot, scene: Scene) -> None:
        share = str(example_robot_data_root().parents[1])  # package:// meshes under it
        self.model = robot.model
        geometry = pin.buildGeomFromUrdf(
            robot.model, str(robot.urdf_path), pin.COLLISION, package_dirs=[share]
        )
        bodies = geometry.ngeoms
        for obstacle in scene:
            box = coal.Box(*obstacle.dimensions)
            geometry.addGeometryObject(
                pin.GeometryObject(obstacle.name, 0, 0, obstacle.placement, box)
            )
        for body in range(bodies):
            for other in range(bodies, geometry.ngeoms):
                geometry.addCollisionPair(pin.CollisionPair(body, other))
        self.steps = np.full(robot.model.nv, math.radians(0.5))  # 0.5 deg of a joint
        if robot.base is not None:  # 5 mm of the base's drive
            self.steps[robot.base.idx_v : robot.base.idx_v + 2] = 0.005
        self.geometry, self.data, self.geometry_data = (
            geometry,
            robot.model.createData(),
            geometry.createData(),
        )

    def hits(self, q: np.ndarray) -> bool:
        """Whether any body touches the scene at ``q``."""
        return bool(
            pin.computeCollisions(self.model, self.data, self.geometry, self.geometry_data, q, True)
        )

    def path_hits(self, qs: list[np.ndarray]) -> bool:
        """Whether any state of the path, or any motion between, touches the scene."""
        if self.hits(qs[0]):
            return True
        for a, b in itertools.pairwise(qs):
            delta = pin.difference(self.model, a, b)
            steps = max(1, math.ceil(np.max(np.abs(delta) / self.steps)))
            for k in range(1, steps + 1):
                if self.hits(pin.integrate(self.model, a, delta * k / steps)):
                    return True
        return False


@dataclass
class Runs:
    """One solver's outcomes on every target."""

    ok: list[bool] = field(default_factory=list)
    hits: list[bool] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)

    def row(self, name: str, reference: float) -> str:
        """One line of a table, its median's ratio to ``reference`` [s]."""
        median = statistics.median(self.seconds)
        return (
            f"  {name:<26}{100 * sum(self.ok) / len(self.ok):>8.1f}%{sum(self.hits):>11d}"
            f"{median * 1e3:>11.2f}{median / reference:>11.2f}"
        )


@dataclass(frozen=True)
class Case:
    """One robot in its scene, with the configurations its targets are made of."""

    key: str
    robot: Robot
    scene: Scene
    srdf: str | None
    world: World
    check: Independent
    states: list[State]


def admitted(robot: Robot, world: World, n: int, seed: int) -> list[State]:
    """Random configurations (and bases) that keep the margin, for FK-made targets."""
    rng = np.random.default_rng(seed)
    found = []
    joints = robot.chain_joints
    while len(found) < n:
        values = [rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi)) for j in joints]
        base = None
        if robot.base is not None:
            base = (rng.uniform(-500, 500), rng.uniform(-500, 500), rng.uniform(-180, 180))
        state = robot.state(np.degrees(values) if joints else None, base)
        if world.admits(robot.q(state)):
            found.append(state)
    return found


def case_of(key: str, n: int, seed: int) -> Case:
    robot = load(key)
    scene = scene_of(ROBOTS[key][3])
    srdf = str(example_robot_data(SRDFS[key])) if key in SRDFS else None
    world = World.of(robot, WorldSpec.of(scene, srdf=srdf))
    return Case(
        key, robot, scene, srdf, world, Independent(robot, scene), admitted(robot, world, n, seed)
    )


def position_rows(case: Case) -> None:
    """The agents with the scene and without, and DLS blind, on position targets."""
    robot, check = case.robot, case.check
    aware, blind, dls = Runs(), Runs(), Runs()
    start_q = robot.q(robot.neutral_state())
    for goal in (robot.effector(state) * 1000 for state in case.states):
        for runs, options in ((aware, {"scene": case.scene, "srdf": case.srdf}), (blind, {})):
            started = time.perf_counter()
            solution = solve(robot, goal, footsteps="exact", **options)
            runs.seconds.append(time.perf_counter() - started)
            runs.ok.append(solution.status.value == "reached" and solution.f_obj_mm < EPSILON_MM)
            runs.hits.append(
                check.path_hits([robot.q(s) for s in solution.trajectory] or [start_q])
            )
        started = time.perf_counter()
        result = solve_ik(robot, goal, restarts=8)
        dls.seconds.append(time.perf_counter() - started)
        dls.ok.append(result.f_obj_mm < EPSILON_MM)
        dls.hits.append(check.path_hits([robot.q(result.initial), robot.q(result.final)]))
    plain = statistics.median(blind.seconds)
    print(f"  {'solver':<26}{'reached':>9}{'colliding':>11}{'median ms':>11}{'/ no scene':>11}")
    for name, runs in (("agents, scene", aware), ("agents, no scene", blind), ("DLS, blind", dls)):
        print(runs.row(name, plain), flush=True)


def pose_rows(case: Case) -> None:
    """The agents with the scene, and roboplan's SimpleIk with its collision checks, on poses."""
    robot, check = case.robot, case.check
    data = robot.model.createData()
    start_q = robot.q(robot.neutral_state())
    srdf = Path(case.srdf) if case.srdf else None
    urdf = example_robot_data(ROBOTS[case.key][0])
    peer = RoboplanIk(
        robot,
        urdf,
        start_q,
        srdf=srdf,
        obstacles=case.scene,
        margin=case.world.margin,
        check_collisions=True,
    )
    aware, roboplan = Runs(), Runs()
    for state in case.states:
        pin.framesForwardKinematics(robot.model, data, robot.q(state))
        pose = data.oMf[robot.ee_frame_id].copy()
        started = time.perf_counter()
        solution = solve(
            robot,
            pose.translation * 1e3,
            orientation=pose.rotation,
            footsteps="exact",
            scene=case.scene,
            srdf=case.srdf,
        )
        aware.seconds.append(time.perf_counter() - started)
        aware.ok.append(reached(robot, data, robot.q(solution.final), pose))
        aware.hits.append(check.path_hits([robot.q(s) for s in solution.trajectory] or [start_q]))
        answer = peer.solve(pose)
        roboplan.seconds.append(answer.seconds)
        roboplan.ok.append(answer.found and reached(robot, data, answer.q, pose))
        roboplan.hits.append(check.hits(answer.q))
    print(
        f"  poses of the same configurations, reached: within {EPSILON_MM:g} mm and "
        f"{EPSILON_DEG:g} deg by an independent FK;\n  colliding: the agents' paths, "
        "roboplan's answers (it makes no path)"
    )
    print(f"  {'solver':<26}{'reached':>9}{'colliding':>11}{'median ms':>11}{'/ roboplan':>11}")
    reference = statistics.median(roboplan.seconds)
    for name, runs in (("agents, scene, pose", aware), ("roboplan, collisions on", roboplan)):
        print(runs.row(name, reference), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--robots", default=",".join(ROBOTS))
    args = parser.parse_args()
    print(f"{args.n} FK-made targets a robot (seed {args.seed}), exact footsteps, margin 10 mm;")
    print("collisions by an independent check of every path (meshes, not hulls)")
    for key in args.robots.split(","):
        case = case_of(key, args.n, args.seed)
        pairs = len(case.world.geometry.collisionPairs)
        source = f"SRDF {Path(SRDFS[key]).name}" if key in SRDFS else "no SRDF"
        print(
            f"{key} ({ROBOTS[key][3]}: {', '.join(o.label for o in case.scene)}; "
            f"{case.world.bodies} bodies, {pairs} pairs checked, {source})"
        )
        position_rows(case)
        if key in POSES:
            pose_rows(case)


if __name__ == "__main__":
    main()
