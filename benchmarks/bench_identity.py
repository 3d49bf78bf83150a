"""The compiled core against the Python agents on many targets: the same Solution, counted.

For each robot (RobuTER/ULM, UR5, Panda, TIAGo + its base) N targets are made by forward
kinematics of seeded random joint values within the limits (continuous joints within
+-pi; a base within 2 m), so every target is reachable. Each is solved twice from the
robot's default start, by the Python agents (``runtime="python"``, the reference) and by the
compiled core, each with a Solver of its own, for a position target, for the pose, and for
the pose in a scene (bench_scene's scene for the robot, a 10 mm margin; the targets made at
states the scene admits, a base within 0.5 m), with exact footsteps (default restarts) and
the paper's fixed {1, 5, 1} (at most ``--budget`` moves). The Solutions are compared:

- ``identical``: equal as values (every field but the wall time), bit for bit;
- ``within 1e-9``: the same statuses, rounds, iterations, moves per agent, restarts and
  message counts, and every f_Obj [mm], orientation error [deg] and joint value within 1e-9;
- ``differ``: anything else, each shown with the first step where the runs part and the
  f_Obj of the two moves there (a near-tie decided by the last bit shows two f_Obj equal
  to ~1e-16).

Also the time of each runtime over all the solves, and their ratio.

    python benchmarks/bench_identity.py [--n 1000] [--seed 7] [--only ur5,panda]
        [--kinds position,pose,scene] [--policies exact,fixed]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pinocchio as pin

from mmagents import Footsteps, Robot, Solution, Solver, SolveSpec, State
from mmagents.runtimes import compiled
from mmagents.runtimes.direct import DirectRuntime

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_pose import load
from bench_scene import SCENES

from mmagents import Scene
from mmagents.scene.collisions import World
from mmagents.scene.scene import WorldSpec

ROBOTS = ("robuter_ulm", "ur5", "panda", "tiago+base")
#: The scene each robot's "scene" targets are posed in (bench_scene's), and its margin [mm].
SCENE_OF = {"robuter_ulm": "room", "ur5": "low table", "panda": "table", "tiago+base": "room"}
MARGIN_MM = 10.0
KINDS = ("position", "pose", "scene")
POLICIES = {"exact": Footsteps(policy="exact"), "fixed": Footsteps(1.0, 5.0, 1.0)}
TOLERANCE = 1e-9


def robot_of(name: str) -> Robot:
    return Robot.load(name) if name == "robuter_ulm" else load(name)


def poses(robot: Robot, n: int, seed: int, world: World | None = None) -> list[pin.SE3]:
    """Effector poses at seeded random states (with a world: states it admits, bases near)."""
    rng = np.random.default_rng(seed)
    data = robot.model.createData()
    reach = 2.0 if world is None else 0.5  # [m]: a base stays in its room
    made = []
    while len(made) < n:
        joints = tuple(
            float(rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi))) for j in robot.joints
        )
        base = None
        if robot.base is not None:
            bounds = ((-reach, -reach, -math.pi), (reach, reach, math.pi))
            base = tuple(float(v) for v in rng.uniform(*bounds))
        q = robot.q(State(base, joints))
        if world is not None and not world.admits(q):
            continue
        pin.framesForwardKinematics(robot.model, data, q)
        made.append(data.oMf[robot.ee_frame_id].copy())
    return made


def scene_of(name: str) -> Scene:
    scene = Scene()
    for item in SCENES[SCENE_OF[name]]:
        fields = dict(item)
        scene.add(fields.pop("kind"), **fields)
    return scene


def _close(a: object, b: object) -> bool:
    """Equal, floats within TOLERANCE, through tuples, lists and dicts."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or abs(a - b) <= TOLERANCE
    if isinstance(a, tuple | list) and isinstance(b, tuple | list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    return a == b


def verdict(expected: Solution, got: Solution) -> str:
    if got == expected:
        return "identical"
    fields = ("f_obj_mm", "configuration", "base", "steps", "moves", "rounds", "status")
    if all(_close(getattr(expected, f), getattr(got, f)) for f in fields):
        return "within 1e-9"
    return "differ"


def parting(expected: Solution, got: Solution) -> str:
    """Where two solves part: the first step that differs, and both f_Obj there [mm]."""
    for i, (a, b) in enumerate(zip(expected.steps, got.steps, strict=False)):
        if (a.agent, a.move) != (b.agent, b.move) or not _close(a.f_obj_mm, b.f_obj_mm):
            return (
                f"step {i + 1}: python {a.agent} {a.move} {a.f_obj_mm!r} / "
                f"compiled {b.agent} {b.move} {b.f_obj_mm!r}"
            )
    return f"after {min(len(expected.steps), len(got.steps))} equal steps (status, restarts)"


def compare(
    robot: Robot, goals: list[pin.SE3], kind: str, policy: str, budget: int, scene: Scene | None
) -> None:
    footsteps = POLICIES[policy]
    counts: Counter[str] = Counter()
    seconds = {"python": 0.0, "compiled": 0.0}
    shown = 0
    with (
        Solver(robot, footsteps=footsteps, runtime=DirectRuntime()) as python,
        Solver(robot, footsteps=footsteps, runtime=compiled.CompiledRuntime()) as core,
    ):
        for goal in goals:
            options: dict[str, object] = {}
            if kind != "position":
                options["orientation"] = goal.rotation
            if kind == "scene":
                options.update(scene=scene, margin=MARGIN_MM)
            if policy == "fixed":
                options["max_iterations"] = budget
            spec = SolveSpec.from_user_units(robot, (goal.translation * 1000).tolist(), **options)
            started = time.perf_counter()
            expected = python.solve(spec)
            seconds["python"] += time.perf_counter() - started
            started = time.perf_counter()
            got = core.solve(spec)
            seconds["compiled"] += time.perf_counter() - started
            found = verdict(expected, got)
            counts[found] += 1
            if found == "differ" and shown < 3:
                shown += 1
                print(f"    differs at {spec.target}: {parting(expected, got)}")
    ratio = seconds["python"] / seconds["compiled"]
    print(
        f"  {kind:<8} {policy:<5} identical {counts['identical']:>5}  within 1e-9 "
        f"{counts['within 1e-9']:>4}  differ {counts['differ']:>4}  of {len(goals)};  "
        f"time python {seconds['python']:7.2f} s, compiled {seconds['compiled']:6.2f} s "
        f"({ratio:.1f}x)",
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--budget", type=int, default=2000, help="fixed footsteps' moves")
    parser.add_argument("--only", default=",".join(ROBOTS))
    parser.add_argument("--kinds", default=",".join(KINDS), help="position, pose, scene")
    parser.add_argument("--policies", default=",".join(POLICIES), help="exact, fixed")
    args = parser.parse_args()
    if not compiled.available():
        raise SystemExit(f"the compiled core does not run here: {compiled.WHY_NOT}")
    for name in args.only.split(","):
        robot = robot_of(name)
        scene = scene_of(name)
        world = World.of(robot, WorldSpec.of(scene, MARGIN_MM / 1000.0, False, None))
        free, clear = poses(robot, args.n, args.seed), poses(robot, args.n, args.seed, world)
        print(f"{name}: {args.n} FK-made targets, seed {args.seed}", flush=True)
        for kind in args.kinds.split(","):
            for policy in args.policies.split(","):
                goals = clear if kind == "scene" else free
                compare(robot, goals, kind, policy, args.budget, scene)


if __name__ == "__main__":
    main()
