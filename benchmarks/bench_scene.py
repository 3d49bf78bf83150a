"""The agents in a scene against the same solves without one, and a DLS blind to it.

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

from mmagents import Robot, Scene, solve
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
EPSILON_MM = 1.0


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


def targets(robot: Robot, world: World, n: int, seed: int) -> list[np.ndarray]:
    """FK-made targets of configurations (and bases) that keep the margin."""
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
            found.append(robot.effector(state) * 1000)
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--robots", default=",".join(ROBOTS))
    args = parser.parse_args()
    print(f"{args.n} FK-made targets a robot (seed {args.seed}), exact footsteps, margin 10 mm;")
    print("collisions by an independent check of every path (meshes, not hulls)")
    header = f"  {'solver':<22}{'reached':>9}{'colliding':>11}{'median ms':>11}{'/ no scene':>11}"
    for key in args.robots.split(","):
        scene_name = ROBOTS[key][3]
        robot = load(key)
        scene = scene_of(scene_name)
        srdf = str(example_robot_data(SRDFS[key])) if key in SRDFS else None
        world, check = World.of(robot, WorldSpec.of(scene, srdf=srdf)), Independent(robot, scene)
        goals = targets(robot, world, args.n, args.seed)
        aware, blind, dls = Runs(), Runs(), Runs()
        start_q = robot.q(robot.neutral_state())
        for goal in goals:
            for runs, options in ((aware, {"scene": scene, "srdf": srdf}), (blind, {})):
                started = time.perf_counter()
                solution = solve(robot, goal, footsteps="exact", **options)
                runs.seconds.append(time.perf_counter() - started)
                runs.ok.append(
                    solution.status.value == "reached" and solution.f_obj_mm < EPSILON_MM
                )
                runs.hits.append(
                    check.path_hits([robot.q(s) for s in solution.trajectory] or [start_q])
                )
            started = time.perf_counter()
            result = solve_ik(robot, goal, restarts=8)
            dls.seconds.append(time.perf_counter() - started)
            dls.ok.append(result.f_obj_mm < EPSILON_MM)
            dls.hits.append(check.path_hits([robot.q(result.initial), robot.q(result.final)]))
        plain = statistics.median(blind.seconds)
        pairs = len(world.geometry.collisionPairs)
        source = f"SRDF {Path(SRDFS[key]).name}" if key in SRDFS else "no SRDF"
        print(
            f"{key} ({scene_name}: {', '.join(o.label for o in scene)}; {world.bodies} bodies, "
            f"{pairs} pairs checked, {source})"
        )
        print(header)
        for name, runs in (
            ("agents, scene", aware),
            ("agents, no scene", blind),
            ("DLS, blind", dls),
        ):
            median = statistics.median(runs.seconds)
            print(
                f"  {name:<22}{100 * sum(runs.ok) / len(runs.ok):>8.1f}%{sum(runs.hits):>11d}"
                f"{median * 1e3:>11.2f}{median / plain:>11.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
