"""Pose targets: the orientation's forms, the closed forms of the pose cost, solves to poses.

Every pose is made by forward kinematics of a random configuration, and every solve is
checked by a forward kinematics of its returned state on a Pinocchio data of the test's
own, never by the solver's report.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pinocchio as pin
import pytest

from mmagents import (
    Footsteps,
    InvalidInput,
    Orientation,
    Robot,
    SolveSpec,
    State,
    Status,
    solve,
    solve_many,
)
from mmagents.agents import schema
from mmagents.agents.policies.exact import arc
from mmagents.agents.policies.policy import BaseSweep
from mmagents.agents.protocol import CallForProposal
from mmagents.agents.sweep import bend, slid_pose, turn_to_pose, turned_pose
from mmagents.problem.pose import ORTHONORMAL_TO_ROUNDING, default_weight
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.rotations import Aim
from mmagents.solving.baseline import solve_ik
from tests.conftest import THIRD_PARTY, run_cli, third_party_path, third_party_robot

GRID = 10_000


_load = third_party_robot


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return _load("ur5")


@pytest.fixture(scope="module")
def panda() -> Robot:
    return _load("panda")


@pytest.fixture(scope="module")
def tiago() -> Robot:
    return _load("tiago", mobile_base=True)


def _random_state(robot: Robot, rng: np.random.Generator) -> State:
    joints = tuple(
        float(rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi))) for j in robot.joints
    )
    base = None
    if robot.base is not None:
        base = (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)), float(rng.uniform(-3, 3)))
    return State(base, joints)


def _placement(robot: Robot, state: State) -> pin.SE3:
    """The effector's placement by a forward kinematics of the test's own."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q(state))
    return data.oMf[robot.ee_frame_id].copy()


def _pose_cost(robot: Robot, state: State, target: np.ndarray, rotation, rho: float) -> float:
    placement = _placement(robot, state)
    error = placement.translation - target
    return math.sqrt(error @ error + rho**2 * (3 - np.trace(rotation.T @ placement.rotation)))


# --- the orientation's forms ----------------------------------------------------------------


def test_the_three_forms_give_the_same_rotation() -> None:
    rpy = (25.0, -40.0, 130.0)
    expected = pin.rpy.rpyToMatrix(*np.radians(rpy))
    by_rpy = Orientation.of(rpy)
    quaternion = pin.Quaternion(expected)
    by_quaternion = Orientation.of((quaternion.w, quaternion.x, quaternion.y, quaternion.z))
    by_matrix = Orientation.of(expected)
    for orientation in (by_rpy, by_quaternion, by_matrix):
        np.testing.assert_allclose(orientation.rotation, expected, atol=1e-12)
    np.testing.assert_allclose(by_matrix.rpy_deg, rpy, atol=1e-9)
    # A quaternion need not be of unit norm: it is normalised, as Eigen's normalized().
    doubled = Orientation.of([2 * v for v in by_rpy.quaternion])
    np.testing.assert_allclose(doubled.rotation, expected, atol=1e-12)


def test_the_geodesic_angle_is_pinocchios_log3() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        a, b = (pin.rpy.rpyToMatrix(*rng.uniform(-math.pi, math.pi, 3)) for _ in range(2))
        expected = np.linalg.norm(pin.log3(a.T @ b))
        assert Orientation.of(a).angle_to(b) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize(
    "bad, says",
    [
        ([float("nan"), 0, 0], "finite numbers"),
        ([0, 0, 0, 0], "nonzero quaternion"),
        ([[1, 0, 0], [0, 1, 0], [0, 0, 2]], "rotation matrix"),
        ([[1, 0, 0], [0, 1, 0], [0, 0, -1]], r"determinant \+1"),
        ([1, 2], "3 numbers"),
        ("up", "roll, pitch, yaw"),
    ],
)
def test_bad_orientations_name_the_field(bad, says: str) -> None:
    with pytest.raises(InvalidInput, match=says) as raised:
        Orientation.of(bad)
    assert raised.value.field == "orientation"
    assert "\n" not in str(raised.value)


# --- the closed forms -----------------------------------------------------------------------


def _sweeps(robot: Robot, seed: int, count: int):
    """Every joint's sweep terms at random states, towards random poses."""
    rng = np.random.default_rng(seed)
    kinematics = Kinematics(robot)
    for _ in range(count):
        state = _random_state(robot, rng)
        rotation = pin.rpy.rpyToMatrix(*rng.uniform(-math.pi, math.pi, 3))
        rho = float(rng.uniform(0.02, 0.3))
        target = rng.uniform(-0.6, 0.6, 3)
        snapshot = kinematics.snapshot(robot.q(state), Aim(tuple(rotation.reshape(-1)), rho))
        offset = tuple(np.array(snapshot.effector) - target)
        for index, joint in enumerate(robot.joints):
            if joint not in robot.chain_joints or joint.kind == "prismatic":
                continue  # a turn's closed forms; off the chain it moves nothing
            v0, v1, v2, a0, a1, a2 = snapshot.columns[joint.idx_v]
            twist = snapshot.alignment.about((a0, a1, a2))
            yield state, index, target, rotation, rho, offset, (v0, v1, v2), (a0, a1, a2), twist


def test_the_pose_cost_along_a_turn_is_forward_kinematics(ur5: Robot) -> None:
    for state, index, target, rotation, rho, offset, velocity, axis, twist in _sweeps(ur5, 2, 4):
        for angle in (-2.5, -0.4, 0.003, 1.2, 3.0):
            moved = state.with_joint(index, state.joints[index] + angle)
            expected = _pose_cost(ur5, moved, target, rotation, rho)
            bent = bend(axis, velocity)
            assert turned_pose(offset, velocity, bent, twist, angle) == pytest.approx(
                expected, abs=1e-12
            )


def test_the_closed_form_turn_is_the_brute_force_minimum(ur5: Robot, panda: Robot) -> None:
    rng = np.random.default_rng(3)
    checked = 0
    for robot in (ur5, panda):
        for _, _, _, _, _, offset, velocity, axis, twist in _sweeps(robot, 4, 6):
            bent = bend(axis, velocity)
            lower, upper = sorted(rng.uniform(-math.pi, math.pi, 2))
            lower, upper = min(lower, 0.0), max(upper, 0.0)
            for low, high in ((-math.pi, math.pi), (lower, upper)):
                best = turn_to_pose(offset, velocity, bent, twist, low, high)
                grid = np.linspace(low, high, GRID)
                costs = [turned_pose(offset, velocity, bent, twist, d) for d in grid]
                found = turned_pose(offset, velocity, bent, twist, best)
                assert low <= best <= high
                # Never worse than the grid's best, and no farther than a grid step from it.
                assert found <= min(costs) + 1e-9
                step = (high - low) / (GRID - 1)
                at = grid[int(np.argmin(costs))]
                assert min(abs(best - at), 2 * math.pi - abs(best - at)) <= step + 1e-9
                checked += 1
    assert checked == 2 * 6 * (6 + 7)  # both limits, six states, UR5's and Panda's arms


def test_a_slide_keeps_the_orientation_term() -> None:
    # Along a slide only the position moves: the cost's orientation part stays.
    offset, direction, now = (0.1, -0.2, 0.05), (0.0, 0.6, 0.8), 0.003
    for length in (-0.3, 0.0, 0.2):
        position = np.array(offset) + length * np.array(direction)
        assert slid_pose(offset, direction, now, length) == pytest.approx(
            math.sqrt(position @ position + now), abs=1e-15
        )


def test_base_turns_and_arcs_by_forward_kinematics(tiago: Robot) -> None:
    rng = np.random.default_rng(5)
    kinematics = Kinematics(tiago)
    base = tiago.base
    assert base is not None
    for _ in range(10):
        state = _random_state(tiago, rng)
        rotation = pin.rpy.rpyToMatrix(*rng.uniform(-math.pi, math.pi, 3))
        rho, target = 0.1, rng.uniform(-1.0, 1.0, 3) + np.array([0, 0, 0.8])
        snapshot = kinematics.snapshot(tiago.q(state), Aim(tuple(rotation.reshape(-1)), rho))
        offset = tuple(np.array(snapshot.effector) - target)
        drive, turn = snapshot.columns[base.idx_v], snapshot.columns[base.idx_v + 2]
        axis, turning = tuple(turn[3:]), tuple(turn[:3])
        twist = snapshot.alignment.about(axis)
        x, y, theta = state.base
        for angle in (-1.0, 0.3):
            turned = State((x, y, theta + angle), state.joints)
            assert turned_pose(offset, turning, bend(axis, turning), twist, angle) == (
                pytest.approx(_pose_cost(tiago, turned, target, rotation, rho), abs=1e-12)
            )
        sweep = BaseSweep(
            state.base, offset, tuple(drive[:3]), turning, bend(axis, turning), axis, twist
        )
        along = arc(sweep)
        if along is not None:
            cost, moved, _ = along
            after = State(moved, state.joints)
            assert cost == pytest.approx(_pose_cost(tiago, after, target, rotation, rho), abs=1e-9)


# --- solves ---------------------------------------------------------------------------------


def _check_reached(robot: Robot, solution, target_mm: np.ndarray, rotation) -> None:
    """Reached, by the test's own forward kinematics of the returned state."""
    assert solution.status is Status.REACHED
    placement = _placement(robot, solution.final)
    assert np.linalg.norm(placement.translation * 1000 - target_mm) < 1.0
    angle = np.linalg.norm(pin.log3(rotation.T @ placement.rotation))
    assert math.degrees(angle) < 1.0
    assert solution.f_obj_mm == pytest.approx(
        np.linalg.norm(placement.translation * 1000 - target_mm), abs=1e-6
    )
    assert solution.orientation_error_deg == pytest.approx(math.degrees(angle), abs=1e-6)


@pytest.mark.parametrize("key", ["ur5", "panda"])
def test_exact_footsteps_reach_poses_made_by_forward_kinematics(key: str, request) -> None:
    robot = request.getfixturevalue(key)
    rng = np.random.default_rng(11)
    for _ in range(8):
        placement = _placement(robot, _random_state(robot, rng))
        target_mm = placement.translation * 1000
        solution = solve(robot, target_mm, orientation=placement.rotation, footsteps="exact")
        _check_reached(robot, solution, target_mm, placement.rotation)
        history = solution.orientation_history_deg
        assert len(history) == solution.iterations - _attempt_offset(solution) + 1
        assert history[-1] == solution.orientation_error_deg


def _attempt_offset(solution) -> int:
    """Moves of the attempts before the best one (iterations count them all)."""
    return solution.iterations - len(solution.steps)


def test_a_pose_with_the_mobile_base(tiago: Robot) -> None:
    rng = np.random.default_rng(13)
    for _ in range(3):
        placement = _placement(tiago, _random_state(tiago, rng))
        target_mm = placement.translation * 1000
        solution = solve(tiago, target_mm, orientation=placement.rotation, footsteps="exact")
        _check_reached(tiago, solution, target_mm, placement.rotation)


def test_fixed_footsteps_lower_the_pose_cost_every_move(ur5: Robot) -> None:
    rng = np.random.default_rng(17)
    placement = _placement(ur5, _random_state(ur5, rng))
    target = placement.translation
    weight = 100.0
    solution = solve(
        ur5,
        target * 1000,
        orientation=placement.rotation,
        footsteps=Footsteps(1, 5, 1),
        pose_weight=weight,
        max_iterations=400,
    )
    costs = [
        _pose_cost(ur5, state, target, placement.rotation, weight / 1000)
        for state in (solution.initial, *solution.trajectory)
    ]
    assert len(costs) == 401 or solution.status is not Status.ITERATION_LIMIT
    assert all(after < before for before, after in itertools.pairwise(costs))


def test_solve_many_takes_orientations(ur5: Robot) -> None:
    rng = np.random.default_rng(19)
    placements = [_placement(ur5, _random_state(ur5, rng)) for _ in range(3)]
    targets = [p.translation * 1000 for p in placements]
    rotations = [p.rotation for p in placements]
    specs = [
        SolveSpec.from_user_units(ur5, target, orientation=rotation)
        for target, rotation in zip(targets, rotations, strict=True)
    ]
    many = solve_many(ur5, specs, footsteps="exact")
    for solution, target, rotation in zip(many, targets, rotations, strict=True):
        one = solve(ur5, target, orientation=rotation, footsteps="exact")
        assert (solution.status, solution.iterations, solution.final) == (
            one.status,
            one.iterations,
            one.final,
        )
        _check_reached(ur5, solution, target, rotation)


def test_a_position_target_is_as_before(ur5: Robot) -> None:
    solution = solve(ur5, (400, 200, 300), footsteps="exact")
    assert solution.pose is None and solution.orientation_error_deg is None
    summary = solution.summary()
    assert "orientation_error_deg" not in summary and "epsilon_rot_deg" not in summary
    assert all(step.orientation_error_deg is None for step in solution.steps)


def test_the_default_weight_is_the_wrists_longest_lever(ur5: Robot, panda: Robot) -> None:
    for robot in (ur5, panda):
        start = robot.neutral_state()
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, robot.q(start))
        effector = data.oMf[robot.ee_frame_id].translation
        levers = []
        for joint in robot.chain_joints[-3:]:
            placement = data.oMi[joint.joint_id]
            axis = placement.rotation @ np.array(joint.axis)
            r = effector - placement.translation
            levers.append(np.linalg.norm(r - (r @ axis) * axis))
        assert default_weight(robot, start) == pytest.approx(max(levers), abs=1e-12)
    # UR5 at zero: tool0 lies 94.65 mm (wrist 2 to wrist 3, URDF) from wrist 1's axis.
    assert default_weight(ur5, ur5.neutral_state()) == pytest.approx(0.09465, abs=1e-9)


# --- everywhere a target goes ---------------------------------------------------------------


def test_the_cfp_carries_the_aim_bit_for_bit() -> None:
    rotation = tuple(pin.rpy.rpyToMatrix(0.1, -0.7, 2.0).reshape(-1).tolist())
    cfp = CallForProposal((0.1, 0.2, 0.3), Footsteps(policy="exact"), Aim(rotation, 0.0946))
    wire = json.loads(json.dumps(schema.to_dict(cfp, schema.SI)))
    back = schema.from_dict(schema.Performative.CFP, wire, None)
    assert back == cfp
    written = schema.to_dict(cfp, schema.paper_units(()))
    np.testing.assert_allclose(written["aim"]["rpy_deg"], np.degrees([0.1, -0.7, 2.0]))
    assert written["aim"]["weight_mm_per_rad"] == pytest.approx(94.6)
    plain = CallForProposal((0.1, 0.2, 0.3), None)
    assert "aim" not in schema.to_dict(plain, schema.SI)


def test_the_trace_of_a_pose_solve(ur5: Robot) -> None:
    solution = solve(ur5, (400, 200, 300), orientation=(180, 0, 0), record_trace=True)
    cfp = next(record for record in solution.trace if record["performative"] == "CFP")
    np.testing.assert_allclose(np.abs(cfp["content"]["aim"]["rpy_deg"]), (180, 0, 0), atol=1e-9)


@pytest.mark.parametrize(
    "args, says",
    [
        (["--rpy", "180", "0"], "invalid --rpy"),
        (["--quat", "0", "0", "0", "0"], "invalid --quat"),
        (["--rpy", "nan", "0", "0"], "invalid --rpy"),
        (["--rpy", "0", "0", "0", "--quat", "1", "0", "0", "0"], "invalid --quat"),
        (["--rpy", "0", "0", "0", "--epsilon-rot", "0"], "invalid --epsilon-rot"),
    ],
)
def test_bad_orientations_on_the_command_line(args: list[str], says: str) -> None:
    robot = ["--robot", str(third_party_path("ur5")), "--ee-frame", "tool0"]
    done = run_cli("solve-target", *robot, "--target", "400", "200", "300", *args)
    assert done.returncode == 2
    assert done.stderr.startswith(f"error: {says}")
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


def test_a_pose_on_the_command_line(ur5: Robot) -> None:
    placement = _placement(ur5, _random_state(ur5, np.random.default_rng(23)))
    target_mm = placement.translation * 1000
    quaternion = pin.Quaternion(placement.rotation)
    robot = ["--robot", str(third_party_path("ur5")), "--ee-frame", "tool0"]
    numbers = [repr(float(v)) for v in target_mm]
    wxyz = [repr(float(v)) for v in (quaternion.w, quaternion.x, quaternion.y, quaternion.z)]
    done = run_cli(
        "solve-target",
        *robot,
        "--target",
        *numbers,
        "--quat",
        *wxyz,
        "--footsteps",
        "exact",
        "--json",
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["status"] == "reached"
    final = ur5.state_from_q(ur5.q(ur5.state([c["value"] for c in summary["configuration"]])))
    placement_after = _placement(ur5, final)
    angle = math.degrees(np.linalg.norm(pin.log3(placement.rotation.T @ placement_after.rotation)))
    assert angle == pytest.approx(summary["orientation_error_deg"], abs=1e-6) and angle < 1.0
    assert summary["epsilon_rot_deg"] == 1.0
    np.testing.assert_allclose(
        summary["effector_rpy_deg"], np.degrees(pin.rpy.matrixToRpy(placement_after.rotation))
    )


def test_the_dls_baseline_takes_poses(ur5: Robot) -> None:
    rng = np.random.default_rng(29)
    for _ in range(10):
        placement = _placement(ur5, _random_state(ur5, rng))
        result = solve_ik(
            ur5, placement.translation * 1000, orientation=placement.rotation, restarts=8
        )
        assert result.status is Status.REACHED
        after = _placement(ur5, result.final)
        assert np.linalg.norm(after.translation - placement.translation) * 1000 < 1.0
        angle = math.degrees(np.linalg.norm(pin.log3(placement.rotation.T @ after.rotation)))
        assert angle < 1.0 and result.orientation_error_deg == pytest.approx(angle, abs=1e-6)


def test_a_rotation_to_rounding_is_kept_and_one_nearly_so_made_one() -> None:
    """A forward kinematics' rotation is kept to the bit; one off by 1e-8 gets its nearest."""
    ur5 = Robot.from_urdf(third_party_path("ur5"), ee_frame=THIRD_PARTY["ur5"][1])
    data = ur5.model.createData()
    for seed in range(20):
        pin.seed(seed)
        pin.framesForwardKinematics(ur5.model, data, pin.randomConfiguration(ur5.model))
        rotation = data.oMf[ur5.ee_frame_id].rotation.copy()
        _kept_or_made_nearest(rotation)
    with pytest.raises(InvalidInput, match="orthonormal"):
        Orientation.of(rotation + 1e-5)


def _kept_or_made_nearest(rotation: np.ndarray) -> None:
    """``rotation`` kept to the bit; skewed by 1e-8, made its nearest rotation."""
    assert Orientation.of(rotation).matrix == tuple(rotation.reshape(-1).tolist())
    skewed = rotation + 1e-8 * np.arange(9.0).reshape(3, 3)
    made = Orientation.of(skewed).rotation
    # orthonormal to rounding as the module defines it (an SVD's product is a few ulps off)
    assert np.abs(made.T @ made - np.eye(3)).max() <= ORTHONORMAL_TO_ROUNDING
    u, _, vt = np.linalg.svd(skewed)  # the nearest rotation, computed here independently
    assert np.abs(made - u @ vt).max() < 1e-15
    assert np.abs(made - rotation).max() < 1e-7


def test_the_pose_weight_kept_per_start_is_the_one_computed() -> None:
    """default_weight's memo gives what a fresh computation gives, start by start."""
    ur5 = Robot.from_urdf(third_party_path("ur5"), ee_frame=THIRD_PARTY["ur5"][1])
    starts = [ur5.state([5.0 * i, -20.0, 30.0, 0.0, 2.0 * i, 0.0]) for i in range(70)]
    first = [default_weight(ur5, s) for s in starts]  # past the memo's size: it is cleared
    again = [default_weight(ur5, s) for s in reversed(starts)][::-1]
    fresh = []
    for s in starts:
        ur5._per_thread.clear()
        fresh.append(default_weight(ur5, s))
    assert first == again == fresh
    assert len(set(first)) > 1
