"""Timed trajectories (mmagents.motion): within the limits, through every kept state, exported.

Every check here is independent of the timing's own arithmetic: the trajectory is sampled
every millisecond and differentiated by finite differences; a straight segment's duration
is compared with the closed-form time-optimal rest-to-rest profile; the shortcut's
segments are sampled and each sample checked by the World's distances.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pinocchio as pin
import pytest

from mmagents import InvalidInput, Robot, Scene, State, solve
from mmagents.motion import Limits, circle, line, read_targets, shortcut, timed, track
from mmagents.motion.path import base_segment, segments
from mmagents.motion.timing import optimal_duration, write_trajectory
from mmagents.motion.tracking import too_fast
from mmagents.scene.collisions import World
from mmagents.scene.motions import DIP_M
from mmagents.scene.scene import WorldSpec
from tests.conftest import THIRD_PARTY, fk_poses, run_cli, third_party_path

#: The sampling of the independent check [s], and the tolerance of its limits (1 %).
STEP_S, OVER = 1e-3, 1.01


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return Robot.from_urdf(third_party_path("ur5"), ee_frame=THIRD_PARTY["ur5"][1])


def _fk_targets(robot: Robot, n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Poses made by forward kinematics (position [mm], rotation)."""
    return [(p.translation * 1e3, p.rotation.copy()) for p in fk_poses(robot, n, seed)]


def _finite_differences(motion, coordinates: slice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    times = np.arange(0.0, motion.duration + STEP_S / 2, STEP_S)
    positions = np.array([motion.sample(t)[0] for t in times])
    velocities = np.diff(positions, axis=0) / STEP_S
    accelerations = np.diff(velocities, axis=0) / STEP_S
    return positions, velocities[:, coordinates], accelerations[:, coordinates]


def test_a_timed_pose_solve_keeps_every_limit_and_passes_every_kept_state(ur5: Robot) -> None:
    for position, rotation in _fk_targets(ur5, 6, seed=3):
        solution = solve(ur5, position, footsteps="exact", orientation=rotation)
        limits = Limits.of(ur5, velocity_scale=0.5, max_acceleration=1.5)
        for smooth in (True, False):
            motion = timed(ur5, solution, limits=limits, smooth=smooth)
            _, velocities, accelerations = _finite_differences(motion, slice(None))
            stated = 0.5 * np.asarray(ur5.model.velocityLimit[:6])  # UR5's URDF's, halved
            assert (np.abs(velocities) / stated).max(initial=0) <= OVER
            assert (np.abs(velocities) / np.array(limits.velocity)).max(initial=0) <= OVER
            assert np.abs(accelerations).max(initial=0) <= OVER * 1.5
            for piece, kept in zip(motion.timed, motion.kept[1:], strict=True):
                np.testing.assert_allclose(motion.sample(piece.end)[0], kept.joints, atol=1e-9)
            assert motion.kept[-1] == solution.final and motion.kept[0] == solution.initial
            end = motion.sample(motion.duration)
            np.testing.assert_allclose(end[0], solution.final.joints, atol=1e-12)
            assert np.abs(end[1]).max() < 1e-9  # at rest at the end
        smoothed = timed(ur5, solution, limits=limits)
        staircase = timed(ur5, solution, limits=limits, smooth=False)
        assert smoothed.duration <= staircase.duration + 1e-9
        # the staircase in closed form against toppra's timing of it: within 0.2 %, above
        assert smoothed.unsmoothed_duration == pytest.approx(staircase.duration, rel=2e-3)
        assert staircase.duration >= smoothed.unsmoothed_duration * (1 - 1e-9)


def test_a_straight_segment_takes_the_time_optimal_rest_to_rest_time(ur5: Robot) -> None:
    """toppra's timing of one segment against the closed-form bang-bang (or trapezoid) one."""
    limits = Limits.of(ur5, max_acceleration=2.0)
    start = ur5.neutral_state()
    for change in ([0.4, -0.2, 0.1, 0.0, 0.0, 0.3], [3.0, 2.5, 0.0, 0.0, 0.0, 0.0]):
        end = State(None, tuple(a + b for a, b in zip(start.joints, change, strict=True)))
        motion = timed(ur5, [start, end], limits=limits)
        delta = np.abs(change)
        length = float(np.linalg.norm(delta))
        unit = delta / length
        moving = unit > 0
        speed = float((np.array(limits.velocity)[moving] / unit[moving]).min())
        push = float((2.0 / unit[moving]).min())
        if length < speed * speed / push:  # never at full speed: accelerate, then brake
            optimal = 2.0 * math.sqrt(length / push)
        else:
            optimal = length / speed + speed / push
        assert motion.duration == pytest.approx(optimal, rel=2e-3)
        assert optimal_duration(motion.timed[0].segment, limits) == pytest.approx(optimal)
        assert motion.duration >= optimal * (1 - 1e-9)


def test_a_tiny_segment_is_timed_in_closed_form_within_its_limits(ur5: Robot) -> None:
    """A move of 5e-7 rad, at a millionth of the URDF's speed: a trapezoid, not toppra's."""
    limits = Limits.of(ur5, velocity_scale=1e-6)
    start = ur5.neutral_state()
    end = start._replace(joints=(start.joints[0] + 5e-7, *start.joints[1:]))
    motion = timed(ur5, [start, end], limits=limits)
    speed, push = limits.velocity[0], limits.acceleration[0]
    assert 5e-7 > speed * speed / push  # it does reach full speed: the cruise is timed
    assert motion.duration == pytest.approx(5e-7 / speed + speed / push, rel=1e-12)
    _, velocities, _ = _finite_differences(motion, slice(0, 1))
    assert np.abs(velocities).max() <= OVER * speed
    assert motion.sample(motion.duration)[0][0] == pytest.approx(end.joints[0], abs=1e-15)


def test_a_mobile_base_drives_turns_and_arcs_never_sideways(robuter: Robot) -> None:
    """RobuTER/ULM's base in its limits; its velocity always along its heading."""
    solution = solve(robuter, (-330, -630, 1080), footsteps="exact")
    moves = {s.move for s in solution.steps if s.agent == "base"}
    assert moves, "the base moved"
    limits = Limits.of(robuter, base_velocity=(300.0, 30.0), base_acceleration=(400.0, 60.0))
    motion = timed(robuter, solution, limits=limits)
    positions, velocities, _ = _finite_differences(motion, slice(None))
    heading = 0.5 * (positions[:-1, 2] + positions[1:, 2])
    along = velocities[:, 0] * np.cos(heading) + velocities[:, 1] * np.sin(heading)
    sideways = -velocities[:, 0] * np.sin(heading) + velocities[:, 1] * np.cos(heading)
    assert np.abs(sideways).max() < 1e-6  # [m/s]
    assert np.abs(along).max() <= OVER * 0.300
    assert np.abs(velocities[:, 2]).max() <= OVER * math.radians(30.0)
    assert np.abs(np.diff(along)).max() / STEP_S <= OVER * 0.400
    assert (np.abs(velocities[:, 3:]) / np.array(limits.velocity)).max() <= OVER
    assert motion.joint_names[:3] == ("base_x", "base_y", "base_theta")
    final = motion.sample(motion.duration)[0]
    assert solution.final.base is not None
    np.testing.assert_allclose(final[:3], solution.final.base, atol=1e-6)
    np.testing.assert_allclose(final[3:], solution.final.joints, atol=1e-12)


def test_a_base_that_would_slide_sideways_is_refused() -> None:
    with pytest.raises(InvalidInput, match="sideways"):
        base_segment((0.0, 0.0, 0.0), (0.0, 0.1, 0.0), ())
    drive = base_segment((1.0, 2.0, 0.5), (1.0 + math.cos(0.5), 2.0 + math.sin(0.5), 0.5), ())
    assert drive.length == pytest.approx(1.0) and drive.turn == 0.0
    radius, turn = 0.8, 1.2  # an arc to the left about (0, radius)
    arc = base_segment(
        (0.0, 0.0, 0.0), (radius * math.sin(turn), radius * (1 - math.cos(turn)), turn), ()
    )
    assert arc.length == pytest.approx(radius * turn, rel=1e-12)


def test_the_base_s_moves_are_merged_into_a_turn_a_drive_and_a_turn(robuter: Robot) -> None:
    """A staircase of joint moves, drives and turns becomes at most five kept states."""
    rng = np.random.default_rng(11)
    state = robuter.neutral_state()
    assert state.base is not None
    states = [state]
    for _ in range(60):
        x, y, theta = state.base
        kind = rng.integers(3)
        if kind == 0:  # one joint moves, within its limits
            joints = list(state.joints)
            k = int(rng.integers(len(joints)))
            joint = robuter.joints[k]
            joints[k] = float(np.clip(joints[k] + rng.normal(0, 0.1), joint.lower, joint.upper))
            state = state._replace(joints=tuple(joints))
        elif kind == 1:  # a drive along the heading [m]
            d = float(rng.normal(0, 0.05))
            state = state._replace(base=(x + d * math.cos(theta), y + d * math.sin(theta), theta))
        else:  # a turn in place [rad]
            state = state._replace(base=(x, y, theta + float(rng.normal(0, 0.1))))
        states.append(state)
    kept = shortcut(robuter, states)
    assert kept[0] == states[0] and kept[-1] == states[-1]
    assert len(kept) <= 5 and len(segments(kept)) == len(kept) - 1
    motion = timed(robuter, states)
    assert len(motion.timed) == len(kept) - 1
    positions, velocities, _ = _finite_differences(motion, slice(None))
    heading = 0.5 * (positions[:-1, 2] + positions[1:, 2])
    sideways = -velocities[:, 0] * np.sin(heading) + velocities[:, 1] * np.cos(heading)
    assert np.abs(sideways).max() < 1e-6  # [m/s]
    np.testing.assert_allclose(positions[-1], [*states[-1].base, *states[-1].joints], atol=1e-9)
    assert motion.duration < motion.unsmoothed_duration


def test_shortcuts_keep_the_scene_margin(ur5: Robot) -> None:
    """Each shortcut segment, sampled every 0.1 deg of its largest joint move, keeps the margin.

    To within what the World's motion check promises of any motion it admits, the agents'
    own included: a body may dip into the margin by at most ``DIP_M`` (0.5 mm) between
    two of its measurements.
    """
    scene = Scene()
    scene.add("box", size=[600, 600, 40], position=[500, 0, -120], name="table")
    world = World.of(ur5, WorldSpec.of(scene))
    merged = 0
    for position, _ in _fk_targets(ur5, 12, seed=5):
        if position[2] < -60:
            continue
        solution = solve(ur5, position, footsteps="exact", scene=scene)
        states = [solution.initial, *solution.trajectory]
        kept = shortcut(ur5, states, world)
        merged += len(states) - len(kept)
        assert kept[0] == states[0] and kept[-1] == states[-1]
        for before, after in itertools.pairwise(kept):
            change = np.subtract(after.joints, before.joints)
            samples = max(2, int(np.abs(change).max() / math.radians(0.1)) + 2)
            for fraction in np.linspace(0.0, 1.0, samples):
                joints = tuple(np.add(before.joints, fraction * change).tolist())
                distance, pair, limit = world.worst(ur5.q(State(None, joints)))
                assert distance >= limit - DIP_M - 1e-9, pair  # the motion check's own bound
        motion = timed(ur5, solution, world=world)
        assert len(motion.timed) == len(kept) - 1
    assert merged > 0


@pytest.mark.parametrize("crate", [(-400, -1000), (-400, -600), (-200, -600), (200, -1000)])
def test_a_base_s_shortcuts_keep_the_scene_margin(robuter: Robot, crate: tuple[int, int]) -> None:
    """RobuTER's base drives by a crate its solve passed at the margin: each kept motion,
    sampled every 0.1 deg of a joint and 1 mm of the base's travel (Pinocchio's own
    interpolation: the planar joint's arcs), keeps the margin to the motion check's bound.
    """
    scene = Scene()
    scene.add("box", size=[200, 200, 600], position=[*crate, 300], name="crate")
    solution = solve(robuter, (-330, -630, 1080), footsteps="exact", scene=scene)
    assert solution.min_distance_mm is not None and solution.min_distance_mm < 10.5
    world = World.of(robuter, WorldSpec.of(scene))
    motion = timed(robuter, solution, world=world)
    assert motion.duration <= motion.unsmoothed_duration * (1 + 1e-9)
    model = robuter.model
    for before, after in itertools.pairwise(motion.kept):
        q0, q1 = robuter.q(before), robuter.q(after)
        turned = np.abs(np.subtract(after.joints, before.joints)).max(initial=0.0)
        travel = 0.0 if before.base == after.base else math.dist(before.base[:2], after.base[:2])
        spin = 0.0 if before.base == after.base else abs(after.base[2] - before.base[2])
        samples = 2 + int(max(turned / math.radians(0.1), travel / 1e-3, spin / math.radians(0.1)))
        for fraction in np.linspace(0.0, 1.0, samples):
            distance, pair, limit = world.worst(pin.interpolate(model, q0, q1, fraction))
            assert distance >= limit - DIP_M - 1e-9, pair


def test_limits_refuse_bad_values_naming_them(ur5: Robot) -> None:
    for keywords, field in (
        ({"velocity_scale": 0.0}, "velocity_scale"),
        ({"velocity_scale": 1.5}, "velocity_scale"),
        ({"max_acceleration": -1.0}, "max_acceleration"),
        ({"max_acceleration": {"no_such_joint": 1.0}}, "max_acceleration"),
        ({"base_velocity": (math.nan, 10.0)}, "base_velocity"),
    ):
        with pytest.raises(InvalidInput) as raised:
            Limits.of(ur5, **keywords)
        assert raised.value.field == field
    limits = Limits.of(ur5, max_acceleration={"elbow_joint": 0.5})
    assert limits.acceleration[ur5.joint_names.index("elbow_joint")] == 0.5
    assert limits.velocity == pytest.approx(tuple(ur5.model.velocityLimit[:6]))


def test_a_written_trajectory_says_its_units_and_reads_back(ur5: Robot, tmp_path) -> None:
    solution = solve(ur5, (400, 100, 300), footsteps="exact")
    motion = timed(ur5, solution)
    write_trajectory(motion, tmp_path / "motion.json", period=0.05)
    written = json.loads((tmp_path / "motion.json").read_text())
    assert written["joint_names"] == list(ur5.joint_names)
    assert "rad" in written["units"] and "time_from_start in s" in written["units"]
    times = [p["time_from_start"] for p in written["points"]]
    assert times[0] == 0.0 and times[-1] == pytest.approx(motion.duration)
    assert all(b > a for a, b in itertools.pairwise(times))
    np.testing.assert_allclose(
        written["points"][-1]["positions"], solution.final.joints, atol=1e-12
    )
    write_trajectory(motion, tmp_path / "motion.csv", period=0.05)
    rows = (tmp_path / "motion.csv").read_text().splitlines()
    assert rows[0].split(",")[:2] == ["time_from_start", "shoulder_pan_joint_position"]
    assert len(rows) == len(written["points"]) + 1


def test_solve_target_writes_a_trajectory_and_refuses_its_options_alone(tmp_path) -> None:
    out = tmp_path / "t.json"
    done = run_cli(
        "solve-target", "--task", "2", "--footsteps", "exact", "--trajectory", str(out), "--json"
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    written = json.loads(out.read_text())
    assert summary["trajectory"]["duration_s"] == pytest.approx(written["duration_s"])
    assert written["joint_names"][:3] == ["base_x", "base_y", "base_theta"]
    alone = run_cli("solve-target", "--task", "2", "--velocity-scale", "0.5")
    assert alone.returncode == 2 and "--velocity-scale" in alone.stderr
    assert "Traceback" not in alone.stderr and len(alone.stderr.strip().splitlines()) == 1
    bad = run_cli("solve-target", "--task", "2", "--trajectory", str(out), "--velocity-scale", "2")
    assert (
        bad.returncode == 2 and "--velocity-scale: 2.0; expected a fraction in (0, 1]" in bad.stderr
    )
    assert json.loads(out.read_text()) == written  # nothing written over


def _pose_at(robot: Robot, degrees: list[float]) -> tuple[np.ndarray, np.ndarray]:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q(robot.state(degrees)))
    placement = data.oMf[robot.ee_frame_id]
    return placement.translation * 1e3, placement.rotation.copy()


def test_tracking_a_line_reaches_each_target_without_flips(ur5: Robot) -> None:
    """20 targets 5 mm apart with the tool's orientation fixed; each checked by our own FK."""
    start = ur5.state([0, -90, 90, -90, -90, 0])
    position, rotation = _pose_at(ur5, [0, -90, 90, -90, -90, 0])
    points = line(position, position + np.array([0.0, 100.0, -50.0]), 20)
    tracking = track(ur5, [(p, rotation) for p in points], start=start, period=0.05)
    assert len(tracking.targets) == 20 and tracking.flips == 0
    assert tracking.within(1.0, 1.0) == 1.0
    data = ur5.model.createData()
    for point, state, record in zip(points, tracking.states, tracking.targets, strict=True):
        pin.framesForwardKinematics(ur5.model, data, ur5.q(state))
        placement = data.oMf[ur5.ee_frame_id]
        assert np.linalg.norm(placement.translation * 1e3 - point) < 1.0
        angle = np.linalg.norm(pin.log3(rotation.T @ placement.rotation))
        assert math.degrees(angle) < 1.0
        assert record.f_obj_mm == pytest.approx(np.linalg.norm(placement.translation * 1e3 - point))
    motion = tracking.trajectory
    assert motion is not None
    ends = {0.0} | {piece.end for piece in motion.timed}
    passed = [motion.sample(t)[0] for t in sorted(ends)]
    for state in tracking.states:  # the motion comes to rest at every target's state
        assert min(np.abs(p - np.asarray(state.joints)).max() for p in passed) < 1e-9
    summary = tracking.summary()
    assert summary["flips"] == 0 and len(summary["targets"]) == 20
    # the agents' own paths, joined, timed move by move: longer than the shortened motion
    assert motion.unsmoothed_duration > motion.duration
    assert summary["trajectory"]["unsmoothed_duration_s"] == motion.unsmoothed_duration


def test_a_flip_is_repaired_by_holding_what_moved_too_fast(monkeypatch) -> None:
    """TIAGo round a vertical circle: its torso (0.07 m/s) would flip; held, it does not.

    Each pair of consecutive targets' states is checked against the URDF's velocity limits
    and the base's here, and each state's pose by our own forward kinematics.
    """
    from mmagents.motion import tracking as tracking_module
    from mmagents.robots import example_robot_data

    tiago = Robot.from_urdf(
        example_robot_data("tiago_description/robots/tiago_no_hand.urdf"),
        ee_frame="arm_tool_link",
        mobile_base=True,
    )
    start = tiago.state([150, 20, -60, -60, 120, 0, 0, 0], (0.0, 0.0, 0.0))
    data = tiago.model.createData()
    pin.framesForwardKinematics(tiago.model, data, tiago.q(start))
    centre, rotation = (
        data.oMf[tiago.ee_frame_id].translation * 1e3,
        data.oMf[tiago.ee_frame_id].rotation.copy(),
    )
    points = [(p, rotation) for p in circle(centre, 300.0, 100, normal=(0.0, 1.0, 0.0))[:40]]
    begin = track(tiago, points[:1], start=start, trajectory=False).states[-1]
    monkeypatch.setattr(tracking_module, "RETRIES", 0)
    unrepaired = track(tiago, points, start=begin, trajectory=False)
    monkeypatch.undo()
    repaired = track(tiago, points, start=begin, trajectory=False)
    assert unrepaired.flips > 0 and repaired.flips == 0 and repaired.within() == 1.0
    stated = np.asarray(tiago.model.velocityLimit)[[j.idx_v for j in tiago.joints]]
    for before, after in itertools.pairwise(repaired.states):
        assert (np.abs(np.subtract(after.joints, before.joints)) <= stated * 0.1).all()
        assert math.dist(after.base[:2], before.base[:2]) <= 0.5 * 0.1  # 500 mm/s over 0.1 s
        assert abs(after.base[2] - before.base[2]) <= math.radians(45.0) * 0.1
    for (point, _), state in zip(points, repaired.states, strict=True):
        pin.framesForwardKinematics(tiago.model, data, tiago.q(state))
        placement = data.oMf[tiago.ee_frame_id]
        assert np.linalg.norm(placement.translation * 1e3 - point) < 1.0
        assert math.degrees(np.linalg.norm(pin.log3(rotation.T @ placement.rotation))) < 1.0


def test_a_moving_target_is_asked_for_with_the_last_state(ur5: Robot) -> None:
    start = ur5.state([0, -90, 90, -90, -90, 0])
    position, _ = _pose_at(ur5, [0, -90, 90, -90, -90, 0])
    seen: list[State] = []

    def next_target(index: int, state: State) -> tuple[float, ...] | None:
        seen.append(state)
        return None if index == 10 else tuple(position + np.array([0.0, 5.0 * index, 0.0]))

    tracking = track(ur5, next_target, start=start, trajectory=False)
    assert len(tracking.targets) == 10 and tracking.trajectory is None
    assert seen[0] == start and seen[1:] == list(tracking.states)


def test_a_jump_between_consecutive_targets_is_a_flip(ur5: Robot) -> None:
    start = ur5.state([0, -90, 90, -90, -90, 0])
    near, _ = _pose_at(ur5, [0, -90, 90, -90, -90, 0])
    far, _ = _pose_at(ur5, [150, -60, 60, -90, -90, 0])
    tracking = track(ur5, [near, far, far], start=start, period=0.01, trajectory=False)
    assert [t.flipped for t in tracking.targets] == [False, True, False]


def test_too_fast_names_the_joints_and_the_base_past_their_limits(robuter: Robot) -> None:
    limits = Limits.of(robuter, base_velocity=(100.0, 10.0))  # 0.1 m/s, 10 deg/s
    before = robuter.neutral_state()
    assert before.base is not None
    joints = list(before.joints)
    joints[1] += 1.01 * limits.velocity[1] * 0.5  # over its limit over 0.5 s
    joints[2] += 0.99 * limits.velocity[2] * 0.5  # within it
    x, y, theta = before.base
    after = State((x + 0.049, y, theta + math.radians(4.9)), tuple(joints))
    assert too_fast(robuter, before, after, limits, 0.5) == {robuter.joints[1].name}
    drove = after._replace(base=(x + 0.051, y, theta))
    assert too_fast(robuter, before, drove, limits, 0.5) == {robuter.joints[1].name, "base"}
    with pytest.raises(InvalidInput, match="tolerance"):
        track(robuter, [(0.0, 0.0, 1000.0)], tolerance=(1.0, -1.0))


def test_targets_files_are_read_and_bad_ones_refused_naming_the_line(tmp_path) -> None:
    path = tmp_path / "p.csv"
    path.write_text("x,y,z,roll,pitch,yaw\n400,100,300,180,0,0\n\n410,100,300,180,0,90\n")
    read = read_targets(path)
    assert [t[0] for t in read] == [(400.0, 100.0, 300.0), (410.0, 100.0, 300.0)]
    assert read[1][1] is not None and read[1][1].rpy_deg == pytest.approx((180.0, 0.0, 90.0))
    path.write_text("x,y,z\n400,100,300\n1,2\n")
    with pytest.raises(InvalidInput, match="line 3") as raised:
        read_targets(path)
    assert raised.value.field == "path line 3"
    path.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(InvalidInput, match="header row x,y,z"):
        read_targets(path)
    document = tmp_path / "p.json"
    document.write_text(
        json.dumps([{"position_mm": [1, 2, 3]}, {"position_mm": [4, 5, 6], "rpy_deg": [0, 0, 45]}])
    )
    assert [t[0] for t in read_targets(document)] == [(1.0, 2.0, 3.0), (4.0, 5.0, 6.0)]
    document.write_text(json.dumps([{"position_mm": [1, 2]}]))
    with pytest.raises(InvalidInput, match=r"targets\[0\]"):
        read_targets(document)


def test_the_track_command_prints_each_target_and_the_flips(tmp_path) -> None:
    path = tmp_path / "p.csv"
    path.write_text("x,y,z\n-330,-630,1080\n-330,-600,1080\n-330,-570,1080\n")
    out = tmp_path / "t.csv"
    done = run_cli("track", "--path", str(path), "--json", "--trajectory", str(out))
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert [t["target_mm"] for t in summary["targets"]][1] == [-330.0, -600.0, 1080.0]
    assert all(t["f_obj_mm"] < 1.0 for t in summary["targets"]) and summary["flips"] == 0
    assert out.read_text().startswith("time_from_start,base_x_position")
    bad = run_cli("track", "--path", str(tmp_path / "none.csv"))
    assert bad.returncode == 2 and "--path" in bad.stderr and "Traceback" not in bad.stderr
    bad = run_cli("track", "--path", str(path), "--max-seconds", "0")
    assert bad.returncode == 2 and "--max-seconds: 0.0" in bad.stderr, bad.stderr
    assert "Traceback" not in bad.stderr


def test_a_time_budget_a_target_stops_its_rounds(ur5: Robot) -> None:
    """A budget spent before a round begins: no target moves, each says time_limit."""
    start = ur5.state([0, -90, 90, -90, -90, 0])
    position, rotation = _pose_at(ur5, [0, -90, 90, -90, -90, 0])
    points = line(position + np.array([0.0, 10.0, 0.0]), position + np.array([0.0, 50.0, 0.0]), 5)
    cut = track(ur5, [(p, rotation) for p in points], start=start, max_seconds=1e-12)
    assert [t.status for t in cut.targets] == ["time_limit"] * 5
    assert all(t.iterations == 0 for t in cut.targets) and set(cut.states) == {start}
    whole = track(ur5, [(p, rotation) for p in points], start=start, max_seconds=60.0)
    assert [t.status for t in whole.targets] == ["reached"] * 5


def test_the_html_animation_plays_a_timed_motion_at_real_time(tmp_path) -> None:
    """--html with --trajectory: a frame every 1/30 s of the motion (at most 300)."""
    pytest.importorskip("meshcat")
    out, page = tmp_path / "t.json", tmp_path / "v.html"
    done = run_cli(
        "solve-target",
        "--task",
        "3",
        "--footsteps",
        "exact",
        "--trajectory",
        str(out),
        "--html",
        str(page),
    )
    assert done.returncode == 0, done.stderr
    duration = json.loads(out.read_text())["duration_s"]
    frames = min(300, max(2, math.ceil(duration * 30) + 1))
    assert f"html: {frames} animation frames" in done.stdout
    assert "at real time" in page.read_text()
