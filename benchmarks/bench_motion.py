"""Timed trajectories (mmagents.motion) checked from the outside: limits, kept states, scene.

For each robot (UR5, Panda, TIAGo + its base) N pose targets are made by forward kinematics
of seeded random joint values (bench_pose's), solved by the agents with exact footsteps,
and their paths timed by ``mmagents.motion.timed`` (shortcut on, the default limits: the
URDF's velocities, 2 rad/s^2, the base's 500 mm/s, 45 deg/s, 500 mm/s^2, 90 deg/s^2). An
independent check samples each trajectory every 1 ms and differentiates by finite
differences: the joints' velocities and accelerations against their limits (over by more
than 1 % is counted), the base's speed along its heading, turn rate and acceleration
against its limits, its speed sideways (a differential drive has none), and how far the
trajectory is from each kept state at its segment's end (each must be passed to 1e-6).
Then, with a scene (bench_scene's: a table under UR5 and Panda, TIAGo + its base in a room
with a table and a wall; 10 mm margin), position targets at configurations the scene
admits: the timed path, sampled every 0.5 deg of any joint and 5 mm of the base's travel,
against Pinocchio's own reading of the collision meshes (not our convex hulls) and coal
boxes of the scene: collisions, and the least distance to the scene against the margin.
Medians of the durations before and after smoothing, and of the timing's cost.

Then tracking (UR5, Panda, TIAGo + its base): a 1 m straight line and a circle of 0.3 m
radius, 100 targets each with the tool's orientation fixed, each target solved from the
last (``mmagents.motion.track``; its base must drive for TIAGo's line): the share within
1 mm and 1 deg by the agents' own FK, the flips, the median solve a target, beside the
same loop with pink (``bench`` extra) from the same state on the same targets; and a
target moving 5 mm a tick at 100 Hz round the circle, each tick's solve given a 10 ms
budget (``max_seconds``): the share of ticks solved within it, those it cut, and the
tracking error.

    python benchmarks/bench_motion.py [--n 300] [--scene-n 300] [--seed 7] [--only ur5,panda]
        [--no-tracking]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_scene
from bench_pose import load, poses

from mmagents import Robot, Solver, SolveSpec, State
from mmagents.motion import Trajectory, circle, line, timed, track
from mmagents.motion import tracking as tracking_module

#: The sampling of the independent check [s]; the tolerance of the limits (1 %).
STEP_S, OVER = 1e-3, 1.01
#: A kept state must be passed this closely [rad or m].
PASSED = 1e-6
ROBOTS = ("ur5", "panda", "tiago+base")
SCENE_ROBOTS = ("ur5", "panda", "tiago")


@dataclass
class Checks:
    """What the independent check found over one robot's trajectories."""

    velocity: list[float] = field(default_factory=list)  # worst |v| / limit, a trajectory
    acceleration: list[float] = field(default_factory=list)
    base: list[float] = field(default_factory=list)  # worst base ratio (speed, turn, accel)
    sideways: list[float] = field(default_factory=list)  # worst sideways speed [m/s]
    gap: list[float] = field(default_factory=list)  # worst distance from a kept state
    before: list[float] = field(default_factory=list)  # duration, the agents' own path [s]
    after: list[float] = field(default_factory=list)  # duration once smoothed [s]
    cost: list[float] = field(default_factory=list)  # timed()'s own time [s]


def sampled(motion: Trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions every 1 ms, and their velocities and accelerations by finite differences."""
    times = np.arange(0.0, motion.duration + STEP_S / 2, STEP_S)
    positions = np.array([motion.sample(t)[0] for t in times])
    velocities = np.diff(positions, axis=0) / STEP_S
    return positions, velocities, np.diff(velocities, axis=0) / STEP_S


def check(robot: Robot, motion: Trajectory, found: Checks) -> None:
    """One trajectory, checked from its samples alone (and the limits it was given)."""
    limits, offset = motion.limits, 3 if robot.base is not None else 0
    positions, velocities, accelerations = sampled(motion)
    joint_v = np.abs(velocities[:, offset:]) / np.asarray(limits.velocity)
    joint_a = np.abs(accelerations[:, offset:]) / np.asarray(limits.acceleration)
    found.velocity.append(float(joint_v.max(initial=0.0)))
    found.acceleration.append(float(joint_a.max(initial=0.0)))
    if offset:
        heading = 0.5 * (positions[:-1, 2] + positions[1:, 2])
        along = velocities[:, 0] * np.cos(heading) + velocities[:, 1] * np.sin(heading)
        across = -velocities[:, 0] * np.sin(heading) + velocities[:, 1] * np.cos(heading)
        ratios = [
            np.abs(along) / limits.base_velocity[0],
            np.abs(velocities[:, 2]) / limits.base_velocity[1],
            np.abs(np.diff(along)) / STEP_S / limits.base_acceleration[0],
        ]
        found.base.append(float(max(r.max(initial=0.0) for r in ratios)))
        found.sideways.append(float(np.abs(across).max(initial=0.0)))
    gap = 0.0
    for piece, kept in zip(motion.timed, motion.kept[1:], strict=True):
        expected = np.concatenate([kept.base or () if offset else (), kept.joints])
        gap = max(gap, float(np.abs(motion.sample(piece.end)[0] - expected).max()))
    found.gap.append(gap)


def ratio(found: Checks) -> list[float]:
    """Each trajectory's duration smoothed over the agents' own path's."""
    return [a / b for a, b in zip(found.after, found.before, strict=True) if b > 0]


def timed_rows(key: str, n: int, seed: int) -> None:
    robot = load(key)
    found = Checks()
    with Solver(robot, footsteps="exact") as solver:
        for pose in poses(robot, n, seed):
            spec = SolveSpec.from_user_units(
                robot, pose.translation * 1e3, orientation=pose.rotation
            )
            solution = solver.solve(spec)
            started = time.perf_counter()
            motion = timed(robot, solution)
            found.cost.append(time.perf_counter() - started)
            found.before.append(motion.unsmoothed_duration)
            found.after.append(motion.duration)
            check(robot, motion, found)
    over_v = sum(v > OVER for v in found.velocity)
    over_a = sum(a > OVER for a in found.acceleration)
    missed = sum(g > PASSED for g in found.gap)
    print(
        f"{key}: {n} pose solves timed; over a limit by > 1 %: velocity {over_v}, "
        f"acceleration {over_a} (worst {max(found.velocity):.4f}, {max(found.acceleration):.4f} "
        f"of the limit); kept states missed by > 1e-6: {missed} (worst {max(found.gap):.1e})"
    )
    if found.base:
        print(
            f"  base: over a limit by > 1 %: {sum(b > OVER for b in found.base)} (worst "
            f"{max(found.base):.4f} of it); sideways speed at most {max(found.sideways):.1e} m/s"
        )
    print(
        f"  median duration: the agents' path {statistics.median(found.before):.2f} s, "
        f"smoothed {statistics.median(found.after):.2f} s "
        f"(ratio {statistics.median(ratio(found)):.2f}); "
        f"timing's median cost {statistics.median(found.cost) * 1e3:.0f} ms",
        flush=True,
    )


def scene_rows(key: str, n: int, seed: int) -> None:
    case = bench_scene.case_of(key, n, seed)
    robot, independent = case.robot, case.check
    world = case.world
    margin_m = world.margin
    hits, below, least, before, after = 0, 0, math.inf, [], []
    with Solver(robot, footsteps="exact") as solver:
        for state in case.states:
            target = robot.effector(state) * 1e3
            spec = SolveSpec.from_user_units(robot, target, scene=case.scene, srdf=case.srdf)
            solution = solver.solve(spec)
            motion = timed(robot, solution, world=world)
            before.append(motion.unsmoothed_duration)
            after.append(motion.duration)
            qs = [robot.q(motion.kept[0])]
            qs += [robot.q(s) for s in motion.kept[1:]]
            hits += independent.path_hits(qs)
            distance = mesh_clearance(independent, robot, motion)
            least = min(least, distance)
            below += distance < margin_m - 1e-4  # 0.1 mm: beyond the checks' own bounds
    print(
        f"{key} in its scene ({', '.join(o.label for o in case.scene)}), {n} position solves "
        f"timed with the World: paths colliding {hits}, coming within the margin by > 0.1 mm "
        f"{below}; least distance to the scene {least * 1e3:.2f} mm (margin "
        f"{margin_m * 1e3:g} mm); median duration {statistics.median(before):.2f} s -> "
        f"{statistics.median(after):.2f} s smoothed",
        flush=True,
    )


def mesh_clearance(independent: bench_scene.Independent, robot: Robot, motion: Trajectory) -> float:
    """The least distance [m] between a robot mesh and the scene along the timed path.

    Sampled at every 0.5 deg of any joint (the independent check's own steps).
    """
    model, geometry = independent.model, independent.geometry
    data, geometry_data = independent.data, independent.geometry_data
    least = math.inf
    for piece in motion.timed:
        start = robot.q(_state_at(motion, piece.begin, robot))
        end = robot.q(_state_at(motion, piece.end, robot))
        delta = pin.difference(model, start, end)
        steps = max(1, math.ceil(float(np.max(np.abs(delta) / independent.steps))))
        for k in range(steps + 1):
            q = pin.integrate(model, start, delta * k / steps)
            pin.computeDistances(model, data, geometry, geometry_data, q)
            least = min(least, min(r.min_distance for r in geometry_data.distanceResults))
    return least


def _state_at(motion: Trajectory, t: float, robot: Robot) -> State:
    positions = motion.sample(t)[0]
    if robot.base is None:
        return State(None, tuple(positions.tolist()))
    return State(tuple(positions[:3].tolist()), tuple(positions[3:].tolist()))  # type: ignore[arg-type]


#: Each robot's tracking start (joint values [deg], chain order; the base at the origin), the
#: line's direction (1 m, centred on the start's effector) and the circle's plane normal.
TRACKS = {
    "ur5": ([0, -100, 100, -90, -90, 0], (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)),
    "panda": ([0, 0, 0, -120, 0, 120, 45, 0, 0], (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)),
    "tiago+base": ([150, 20, -60, -60, 120, 0, 0, 0], (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
}
#: The moving target: 100 Hz, 5 mm a tick, a 10 ms budget a tick.
TICK_S, TICK_MM, TICKS = 0.01, 5.0, 200


def tracking_start(robot: Robot, key: str) -> tuple[State, np.ndarray, np.ndarray]:
    """The start, its effector position [mm] and rotation (the tool's fixed orientation)."""
    degrees = TRACKS[key][0][: len(robot.joints)]
    start = robot.state(degrees, (0.0, 0.0, 0.0) if robot.base is not None else None)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q(start))
    placement = data.oMf[robot.ee_frame_id]
    return start, placement.translation * 1e3, placement.rotation.copy()


def pink_loop(robot: Robot, start: State, goals: list[pin.SE3]) -> tuple[float, float]:
    """Pink from target to target, each from the last answer: (within 1 mm/1 deg, median s)."""
    from peers import PinkIk

    solver = PinkIk(robot, robot.q(start))
    ok, seconds = 0, []
    for goal in goals:
        answer = solver.solve(goal)
        seconds.append(answer.seconds)
        ok += answer.found
        solver.q_start = answer.q
    return ok / len(goals), statistics.median(seconds)


def without_retries(robot: Robot, targets: list, start: State) -> int:
    """The flips of the same tracking with no retry of a target that flips."""
    saved = tracking_module.RETRIES
    tracking_module.RETRIES = 0
    try:
        return track(robot, targets, start=start, trajectory=False).flips
    finally:
        tracking_module.RETRIES = saved


def tracking_rows(key: str) -> None:
    robot = load(key)
    start, centre, rotation = tracking_start(robot, key)
    _, direction, normal = TRACKS[key]
    half = 500.0 * np.asarray(direction)  # [mm]
    shapes = {
        "line 1 m": line(centre - half, centre + half, 100),
        "circle r 0.3 m": circle(centre, 300.0, 100, normal=normal),
    }
    for name, points in shapes.items():
        # The first target reached from the start, untimed, as a robot gets to a path's start.
        first = track(robot, [(points[0], rotation)], start=start, trajectory=False)
        begin = first.states[-1]
        tracking = track(robot, [(p, rotation) for p in points], start=begin)
        unrepaired = without_retries(robot, [(p, rotation) for p in points], begin)
        goals = [pin.SE3(rotation, np.asarray(p) / 1e3) for p in points]
        pink_within, pink_median = pink_loop(robot, begin, goals)
        median = statistics.median(t.solve_time_s for t in tracking.targets)
        assert tracking.trajectory is not None
        base = ""
        if robot.base is not None:
            driven = tracking.trajectory.path_length[1]
            base = f", the base drove {driven:.2f} m"
        print(
            f"  {name}, 100 targets, tool orientation fixed: within 1 mm and 1 deg "
            f"{100 * tracking.within():.0f} %, flips {tracking.flips} ({unrepaired} without "
            f"the retries), median solve "
            f"{median * 1e3:.2f} ms; pink {100 * pink_within:.0f} %, {pink_median * 1e3:.2f} ms "
            f"(ratio {median / pink_median:.2f}); timed {tracking.trajectory.duration:.1f} s{base}",
            flush=True,
        )
    moving(robot, start, centre, rotation, shapes["circle r 0.3 m"])


def moving(
    robot: Robot, start: State, centre: np.ndarray, rotation: np.ndarray, circle_points: list
) -> None:
    """A target moving 5 mm a tick at 100 Hz round the circle; each tick's solve timed."""
    radius_points = np.asarray(circle_points)
    first = track(robot, [(radius_points[0], rotation)], start=start, trajectory=False)
    angle_step = TICK_MM / 300.0  # [rad] round the circle of radius 300 mm

    def at(tick: int) -> np.ndarray:
        u = (radius_points[0] - centre) / 300.0
        v = (radius_points[1] - centre) - np.dot(radius_points[1] - centre, u) * u
        v /= np.linalg.norm(v)
        a = tick * angle_step
        return centre + 300.0 * (math.cos(a) * u + math.sin(a) * v)

    def next_target(index: int, _state: State) -> object:
        return None if index == TICKS else (at(index + 1), rotation)

    tracking = track(
        robot,
        next_target,
        start=first.states[-1],
        period=TICK_S,
        trajectory=False,
        max_iterations=200,
        max_seconds=TICK_S,
    )
    within = sum(t.solve_time_s <= TICK_S for t in tracking.targets) / TICKS
    cut = sum(t.status == "time_limit" for t in tracking.targets)
    errors = [t.f_obj_mm for t in tracking.targets]
    angles = [t.orientation_error_deg or 0.0 for t in tracking.targets]
    print(
        f"  a target moving {TICK_MM:g} mm a tick at {1 / TICK_S:.0f} Hz, {TICKS} ticks, a "
        f"{TICK_S * 1e3:.0f} ms budget a tick: solved within it {100 * within:.1f} % "
        f"(cut by it {cut}); tracking error median {statistics.median(errors):.3f} mm, max "
        f"{max(errors):.3f} mm, {max(angles):.2f} deg; flips {tracking.flips}",
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300, help="pose solves per robot")
    parser.add_argument("--scene-n", type=int, default=300, help="solves in a scene per robot")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--only", default="", help="robots, comma-separated")
    parser.add_argument(
        "--no-tracking", dest="tracking", action="store_false", help="skip the tracking rows"
    )
    args = parser.parse_args()
    only = set(args.only.split(",")) if args.only else None
    print(
        f"timed trajectories checked every {STEP_S * 1e3:g} ms by finite differences; limits "
        f"over by more than {100 * (OVER - 1):g} % counted (seed {args.seed})"
    )
    for key in ROBOTS:
        if args.n and (only is None or key in only):
            timed_rows(key, args.n, args.seed)
    for key in SCENE_ROBOTS:
        if args.scene_n and (only is None or key in only):
            scene_rows(key, args.scene_n, args.seed)
    for key in TRACKS:
        if args.tracking and (only is None or key in only):
            print(f"{key}: tracking, each target from the last (exact footsteps, budget 500)")
            tracking_rows(key)


if __name__ == "__main__":
    main()
