"""Exact footsteps: each agent moves to the minimum of f_Obj along its own axis."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest

from mmagents import PAPER_TABLE6_ITERATIONS, PAPER_TASKS, Footsteps, Robot, State, Status, solve
from mmagents.agents.joint import JointAgent
from mmagents.agents.mobile_base import MobileBaseAgent
from mmagents.agents.policies import ExactStep
from mmagents.agents.sweep import bend, slid, slide_to, turn_to, turned
from mmagents.robot.kinematics import Kinematics
from tests.conftest import THIRD_PARTY, third_party_path

EXACT = Footsteps(policy="exact")


def _rodrigues(axis: np.ndarray, origin: np.ndarray, point: np.ndarray, angle: np.ndarray):
    """``point`` turned by each of ``angle`` about ``axis`` through ``origin``, shape (n, 3)."""
    lever = point - origin
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    return (
        origin
        + lever * c
        + np.cross(axis, lever) * s
        + np.outer(1 - c[:, 0], axis * (axis @ lever))
    )


def _circle(axis, origin, effector, target):
    """The (offset, velocity, bend) of a turn about ``axis`` through ``origin``."""
    axis, origin, effector, target = (
        np.asarray(v, dtype=float) for v in (axis, origin, effector, target)
    )
    velocity = np.cross(axis, effector - origin)
    return (effector - target).tolist(), velocity.tolist(), bend(axis.tolist(), velocity.tolist())


def test_turn_to_is_the_nearest_point_of_the_circle() -> None:
    rng = np.random.default_rng(3)
    for _ in range(300):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        origin, effector, target = rng.normal(size=(3, 3))
        lower, upper = -rng.uniform(0, 7), rng.uniform(0, 7)
        circle = _circle(axis, origin, effector, target)
        turn = turn_to(*circle, lower, upper)
        assert lower <= turn <= upper
        grid = np.linspace(lower, upper, 40_001)
        swept = np.linalg.norm(_rodrigues(axis, origin, effector, grid) - target, axis=1)
        reached = np.linalg.norm(_rodrigues(axis, origin, effector, np.array([turn]))[0] - target)
        assert reached <= swept.min() + 1e-12  # no sampled angle does better
        assert reached == pytest.approx(swept.min(), abs=1e-6)
        # The closed-form f_Obj after a turn is the distance of the rotated point.
        for angle in (turn, lower, upper, 0.3):
            rotated = _rodrigues(axis, origin, effector, np.array([angle]))[0]
            assert turned(*circle, angle) == pytest.approx(
                float(np.linalg.norm(rotated - target)), rel=0, abs=1e-13
            )


def test_turn_to_prefers_the_shorter_of_two_equal_turns() -> None:
    # Effector at +x, target at -y, axis +z: -90 deg, or +270 deg when the range allows it.
    circle = _circle((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0))
    assert turn_to(*circle, -math.inf, math.inf) == pytest.approx(-math.pi / 2)
    assert turn_to(*circle, -0.1, 6.0) == pytest.approx(1.5 * math.pi)  # only +270 deg fits
    assert turn_to(*circle, -0.1, 1.0) == pytest.approx(-0.1)  # neither: the nearer bound


def test_turn_to_refuses_on_the_axis() -> None:
    axis, origin = (0.0, 0.0, 1.0), (0.0, 0.0, 0.0)
    on_axis = _circle(axis, origin, (0.0, 0.0, 2.0), (1.0, 0.0, 0.0))  # the effector on it
    assert turn_to(*on_axis, -1, 1) == 0.0
    aimed = _circle(axis, origin, (1.0, 0.0, 0.0), (0.0, 0.0, 5.0))  # the target on it
    assert turn_to(*aimed, -1, 1) == 0.0


def test_slide_to_projects_and_clamps() -> None:
    direction, effector, target = (0.6, 0.8, 0.0), (0.0, 0.0, 0.0), (3.0, 4.0, 7.0)
    offset = [e - t for e, t in zip(effector, target, strict=True)]
    assert slide_to(offset, direction, -10, 10) == pytest.approx(5.0)
    assert slide_to(offset, direction, -10, 2) == pytest.approx(2.0)
    assert slide_to((3.0, 4.0, 0.0), direction, -1, 10) == pytest.approx(-1.0)
    assert slid(offset, direction, 5.0) == pytest.approx(7.0)


def _team_member(robot: Robot, name: str):
    kinematics = Kinematics(robot)
    if name == "base":
        assert robot.base is not None
        return MobileBaseAgent(robot.base, ExactStep(), ExactStep(), kinematics)
    index = robot.joint_names.index(name)
    return JointAgent(robot.joints[index], index, ExactStep(), kinematics)


def _within(rng: np.random.Generator, robot: Robot) -> tuple[float, ...]:
    """Seeded joint values within limits (continuous joints within +-180 deg)."""
    return tuple(
        float(rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi))) for j in robot.joints
    )


@pytest.mark.parametrize("key", ["ur5", "panda", "tiago"])  # TIAGo: a prismatic torso
def test_first_exact_move_is_the_minimum_along_the_joint(key: str) -> None:
    """Or half way to the limit, when the minimum along the joint lies on it."""
    robot = Robot.from_urdf(third_party_path(key), ee_frame=THIRD_PARTY[key][1])
    rng = np.random.default_rng(5)
    inside = on_limit = 0  # how many first moves of each kind were checked
    for _ in range(5):
        joints, goal = _within(rng, robot), _within(rng, robot)
        state, target = State(None, joints), tuple(robot.effector(State(None, goal)).tolist())
        snapshot = Kinematics(robot).snapshot(robot.q(state))
        f_obj = math.dist(robot.effector(state).tolist(), target)
        for index, joint in enumerate(robot.joints):
            if joint not in robot.chain_joints:
                continue
            proposal = _team_member(robot, joint.name).best_move(state, f_obj, target, snapshot)
            grid = np.linspace(joint.lower, joint.upper, 20_001)
            swept = [
                math.dist(robot.effector(state.with_joint(index, float(v))).tolist(), target)
                for v in grid
            ]
            at = int(np.argmin(swept))
            if swept[at] >= f_obj - 1e-9:  # already at the minimum along this joint
                continue
            assert proposal is not None
            assert proposal.state.joints[:index] == state.joints[:index]
            assert proposal.state.joints[index + 1 :] == state.joints[index + 1 :]
            moved = proposal.state.joints[index]
            if at in (0, len(grid) - 1):  # the minimum is on a limit: half way there...
                limit = joint.lower if at == 0 else joint.upper
                half = joints[index] + 0.5 * (limit - joints[index])
                at_half = robot.effector(state.with_joint(index, half)).tolist()
                if math.dist(at_half, target) < f_obj:
                    assert moved == pytest.approx(half)
                else:  # ... unless that is worse than staying (past the sweep's farthest point)
                    assert moved == pytest.approx(limit)
                assert proposal.f_obj < f_obj
                on_limit += 1
            else:
                inside += 1
                assert proposal.f_obj <= swept[at] + 1e-9  # no sampled value does better
                assert proposal.f_obj == pytest.approx(swept[at], abs=1e-6)
                # The same angle (UR5's joints turn +-360 deg: the nearer of two is taken).
                gap = math.remainder(moved - grid[at], 2 * math.pi)
                assert abs(gap) <= 2 * (grid[1] - grid[0])
    assert inside >= 10 and inside + on_limit >= 20  # the checks above did run


def test_first_exact_base_move_beats_driving_and_turning_with_an_arc(robuter: Robot) -> None:
    state = robuter.state([10, 40, -30, 20, 50, 0], [300, -200, 35])
    target = (-1.2, 0.7, 0.9)
    snapshot = Kinematics(robuter).snapshot(robuter.q(state))
    f_obj = math.dist(robuter.effector(state).tolist(), target)
    proposal = _team_member(robuter, "base").best_move(state, f_obj, target, snapshot)
    assert state.base is not None and proposal is not None
    x, y, theta = state.base
    drives = [
        State((x + s * math.cos(theta), y + s * math.sin(theta), theta), state.joints)
        for s in np.linspace(-5, 5, 20_001)
    ]
    turns = [State((x, y, theta + a), state.joints) for a in np.linspace(-math.pi, math.pi, 20_001)]
    best = min(math.dist(robuter.effector(s).tolist(), target) for s in drives + turns)
    assert proposal.f_obj < best - 0.1  # no drive or turn comes near
    assert proposal.move in ("ArcLeft", "ArcRight") and proposal.state.joints == state.joints
    moved = robuter.effector(proposal.state)
    # Its f_Obj is the DKM's at the proposed state, and the effector is right above or below
    # the target: an arc cannot change the effector's height.
    assert proposal.f_obj == pytest.approx(math.dist(moved.tolist(), target), abs=1e-12)
    assert proposal.f_obj == pytest.approx(abs(moved[2] - target[2]), abs=1e-12)
    assert moved[2] == pytest.approx(robuter.effector(state)[2], abs=1e-12)
    assert _sideways(state.base, proposal.state.base) == pytest.approx(0.0, abs=1e-12)


def _sideways(before, after) -> float:
    """The lateral part of a base's displacement, against its heading midway [m].

    A differential drive moves along arcs (a straight drive and a turn on the spot being
    the limits): its chord always points along the heading halfway through the turn.
    """
    (x0, y0, t0), (x1, y1, t1) = before, after
    middle = t0 + math.remainder(t1 - t0, 2 * math.pi) / 2
    return -math.sin(middle) * (x1 - x0) + math.cos(middle) * (y1 - y0)


@pytest.mark.parametrize("policy", ["fixed", "exact"])
@pytest.mark.parametrize("key", ["robuter_ulm", "tiago"])
def test_the_base_never_moves_sideways(key: str, policy: str) -> None:
    robot = (
        Robot.load(key)
        if key == "robuter_ulm"
        else Robot.from_urdf(third_party_path(key), ee_frame=THIRD_PARTY[key][1], mobile_base=True)
    )
    rng = np.random.default_rng(11)
    footsteps = Footsteps(1, 5, 1, policy=policy)
    checked = 0
    for _ in range(6):
        goal = State((*rng.uniform(-2, 2, 2).tolist(), 1.0), _within(rng, robot))
        target = robot.effector(goal) * 1000
        solution = solve(robot, target, footsteps=footsteps, max_iterations=300)
        states = (solution.initial, *solution.trajectory)
        for before, after in pairwise(states):
            if before.base != after.base:
                assert _sideways(before.base, after.base) == pytest.approx(0.0, abs=1e-9)
                checked += 1
    assert checked >= 10  # the base did move


@pytest.mark.parametrize("case", ["none", "joints_3_4"])
@pytest.mark.parametrize("task", PAPER_TASKS, ids=lambda t: f"task{t.number}")
def test_exact_footsteps_meet_the_ten_times_goal(robuter: Robot, task, case: str) -> None:
    solution = solve(
        robuter,
        task.target,
        task.configuration,
        task.base,
        footsteps=EXACT,
        epsilon=0.1,
        broken=case,
    )
    assert solution.status is Status.REACHED
    assert math.dist(solution.effector_mm, task.target) < 0.1
    paper = PAPER_TABLE6_ITERATIONS[((1, 5, 1), case)][task.number - 1]
    if task.number >= 2:  # the goal: 10x fewer than Table 6 {1, 5, 1} on tasks 2-5
        assert solution.iterations * 10 <= paper
    for index in (2, 3) if case == "joints_3_4" else ():
        assert all(s.joints[index] == solution.initial.joints[index] for s in solution.trajectory)


def test_relaxation_grows_on_a_streak_and_resets_on_a_turn() -> None:
    policy = ExactStep(gain=0.5, cap=1.8)
    assert policy.relaxation == 1.0
    policy.accepted(+1)
    assert policy.relaxation == 1.0  # one move is no streak
    policy.accepted(+1)
    assert policy.relaxation == 1.5
    policy.accepted(+1)
    assert policy.relaxation == 1.8  # 2.0, capped
    policy.accepted(-1)
    assert policy.relaxation == 1.0


def test_exact_is_deterministic_and_reported(robuter: Robot) -> None:
    task = PAPER_TASKS[2]
    one = solve(robuter, task.target, task.configuration, task.base, footsteps=EXACT, epsilon=0.1)
    two = solve(robuter, task.target, task.configuration, task.base, footsteps=EXACT, epsilon=0.1)
    assert one == two
    assert one.f_obj_history_mm[-1] == pytest.approx(one.f_obj_mm)


def test_cli_exact_footsteps() -> None:
    from mmagents.cli.main import run

    assert run(["solve-target", "--task", "3", "--footsteps", "exact", "--epsilon", "0.1"]) == 0
    assert run(["solve-target", "--task", "3", "--footsteps", "exact 1 5 1"]) == 2


def test_a_base_move_cut_short_keeps_its_heading_continuous(robuter: Robot) -> None:
    """An arc across theta = pi, cut at half: the heading goes on past pi, never wraps to -pi.

    Its position is the arc's own at half its length (a circle of radius 2 m, by hand).
    """
    agent = _team_member(robuter, "base")
    turn, radius = 0.4, 2.0
    start = robuter.neutral_state()._replace(base=(0.0, 0.0, 3.0))
    chord = 2 * radius * math.sin(turn / 2)
    heading = 3.0 + turn / 2  # the chord's direction
    moved = start._replace(base=(chord * math.cos(heading), chord * math.sin(heading), 3.0 + turn))
    cut = agent.cut(start, moved, 0.5)
    assert cut.base is not None
    assert cut.base[2] == pytest.approx(3.0 + turn / 2, abs=1e-12) and cut.base[2] > math.pi
    half = 2 * radius * math.sin(turn / 4)
    expected = (half * math.cos(3.0 + turn / 4), half * math.sin(3.0 + turn / 4))
    assert cut.base[:2] == pytest.approx(expected, abs=1e-12)
