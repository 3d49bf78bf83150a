"""A tool free to turn about an axis of its own frame (``free_axis``): only that axis is aimed.

Targets are made by forward kinematics and then turned about the tool's own axis, so a solve
that aims the whole orientation has the wrong target and one free about that axis has a
reachable one; success is judged by an independent FK (Pinocchio, NumPy), never by the
solver's own numbers.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from mmagents import InvalidInput, Robot, SolveSpec, solve
from mmagents.agents.schema import SI, from_dict, to_dict
from mmagents.robot.rotations import Aim, align
from tests.conftest import run_cli, third_party_path

AXES = {"x": 0, "y": 1, "z": 2}


def test_the_free_axis_alignment_is_the_axis_angle_and_its_closed_form_terms() -> None:
    """term, angle and about(axis) as the module's docstring derives them, against NumPy."""
    rng = np.random.default_rng(7)
    for trial in range(300):
        rotation, target = pin.exp3(rng.normal(size=3)), pin.exp3(rng.normal(size=3))
        name = "xyz"[trial % 3]
        k = AXES[name]
        weight = rng.uniform(0.05, 0.5)
        alignment = align(tuple(rotation.reshape(-1)), Aim(tuple(target.reshape(-1)), weight, name))
        u, v = rotation[:, k], target[:, k]
        assert alignment.angle == pytest.approx(
            math.atan2(np.linalg.norm(np.cross(u, v)), u @ v), abs=1e-12
        )
        assert alignment.term == pytest.approx(weight**2 * 2 * (1 - u @ v), abs=1e-12)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        turn = rng.uniform(-math.pi, math.pi)
        now, along, across = alignment.about(tuple(axis))
        turned = (pin.exp3(axis * turn) @ rotation)[:, k]
        predicted = now + (1 - math.cos(turn)) * along - math.sin(turn) * across
        assert predicted == pytest.approx(weight**2 * 2 * (1 - turned @ v), abs=1e-12)


def _fk(robot: Robot, state: object) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q(state))
    return data.oMf[robot.ee_frame_id]


@pytest.mark.parametrize(
    ("key", "frame", "axis"),
    [("ur5", "tool0", "z"), ("panda", "panda_hand_tcp", "z"), ("ur5", "tool0", "x")],
)
def test_targets_turned_about_the_free_axis_are_reached(key: str, frame: str, axis: str) -> None:
    robot = Robot.load(third_party_path(key), ee_frame=frame)
    rng = np.random.default_rng(11)
    k = AXES[axis]
    for _ in range(15):
        q = np.array([rng.uniform(j.lower, j.upper) for j in robot.joints])
        placement = _fk(robot, robot.state(np.degrees(q)))
        target = placement.translation * 1000
        spin = np.zeros(3)
        spin[k] = rng.uniform(-math.pi, math.pi)
        wanted = placement.rotation @ pin.exp3(spin)  # the same axis, turned about it
        solution = solve(robot, target, footsteps="exact", orientation=wanted, free_axis=axis)
        reached = _fk(robot, solution.final)
        angle = math.degrees(math.acos(min(1.0, reached.rotation[:, k] @ wanted[:, k])))
        assert solution.status.value == "reached"
        assert np.linalg.norm(reached.translation * 1000 - target) < 1.0
        assert angle < 1.0
        assert solution.pose is not None and solution.pose.free_axis == axis
        assert solution.pose.orientation_error_deg == pytest.approx(angle, abs=1e-6)


def test_a_free_axis_needs_a_pose_target_and_is_one_of_three() -> None:
    robot = Robot.load(third_party_path("ur5"), ee_frame="tool0")
    with pytest.raises(InvalidInput) as error:
        SolveSpec.from_user_units(robot, (400, 200, 300), free_axis="z")
    assert error.value.field == "free_axis"
    with pytest.raises(InvalidInput) as error:
        SolveSpec.from_user_units(robot, (400, 200, 300), orientation=(180, 0, 0), free_axis="w")
    assert error.value.field == "free_axis" and "x, y, z" in str(error.value)


def test_the_cli_takes_free_axis_and_says_so() -> None:
    urdf = str(third_party_path("ur5"))
    args = ("solve-target", "--robot", urdf, "--ee-frame", "tool0", "--target", "400 200 300")
    pose = ("--rpy", "180 0 40", "--footsteps", "exact")
    answer = run_cli(*args, *pose, "--free-axis", "z", "--json")
    assert answer.returncode == 0, answer.stderr
    summary = json.loads(answer.stdout)
    assert summary["free_axis"] == "z" and summary["status"] == "reached"
    plain = json.loads(run_cli(*args, *pose, "--json").stdout)
    assert "free_axis" not in plain  # a full pose's JSON is as it was
    text = run_cli(*args, *pose, "--free-axis", "z")
    assert "free about its z axis" in text.stdout
    bad = run_cli(*args, *pose, "--free-axis", "w")
    assert bad.returncode == 2 and bad.stderr.strip().splitlines() == [
        "error: invalid --free-axis: 'w'; expected one of x, y, z (the effector's axes)"
    ]
    alone = run_cli(*args, "--free-axis", "z")
    assert alone.returncode == 2 and "none without --rpy or --quat" in alone.stderr


def test_the_free_axis_travels_to_agents_on_other_hosts() -> None:
    """A CFP's aim keeps its free axis through the wire's dicts (and none when it has none)."""
    from mmagents.agents.footsteps import PAPER_FOOTSTEPS
    from mmagents.agents.protocol import CallForProposal, Performative

    rotation = tuple(np.eye(3).reshape(-1).tolist())
    for free in ("y", None):
        cfp = CallForProposal((0.1, 0.2, 0.3), PAPER_FOOTSTEPS, Aim(rotation, 0.2, free), None)  # type: ignore[arg-type]
        written = to_dict(cfp, SI)
        assert ("free_axis" in written["aim"]) == (free is not None)
        read = from_dict(Performative.CFP, written, None)
        assert isinstance(read, CallForProposal)
        assert read.aim == Aim(rotation, 0.2, free)  # type: ignore[arg-type]
