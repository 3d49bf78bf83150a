"""Adaptive footsteps and the classical IK baseline."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mmagents import PAPER_TASKS, Footsteps, InvalidInput, Robot, State, Status, paper_task, solve
from mmagents.agents.policies import AdaptiveStep, parabola_vertex
from mmagents.solving.baseline import solve_ik
from tests.conftest import THIRD_PARTY, third_party_path


@pytest.mark.parametrize("policy", ["adaptive", "fuzzy"])
@pytest.mark.parametrize("case", ["none", "joints_3_4"])
@pytest.mark.parametrize("task", PAPER_TASKS, ids=lambda t: f"task{t.number}")
def test_tuned_footsteps_reach_a_tenth_of_a_millimetre(
    robuter: Robot, task, case: str, policy: str
) -> None:
    tuned = solve(
        robuter,
        task.target,
        task.configuration,
        task.base,
        footsteps=Footsteps(policy=policy),
        epsilon=0.1,
        broken=case,
    )
    assert tuned.status is Status.REACHED and tuned.f_obj_mm < 0.1
    assert math.dist(tuned.effector_mm, task.target) < 0.1  # recomputed from the final state
    fixed = solve(
        robuter, task.target, task.configuration, task.base, footsteps=(1, 5, 1), broken=case
    )
    assert tuned.iterations * 2 < fixed.iterations  # far fewer moves, to a finer result
    for index in (2, 3) if case == "joints_3_4" else ():
        assert all(s.joints[index] == tuned.initial.joints[index] for s in tuned.trajectory)


def test_adaptive_step_grows_on_a_streak_and_shrinks_to_its_bound() -> None:
    policy = AdaptiveStep(1.0, minimum=0.25, maximum=4.0)
    policy.accepted(+1)
    assert policy.step == 1.0  # one move is no streak
    policy.accepted(+1)
    policy.accepted(+1)
    policy.accepted(+1)
    assert policy.step == 4.0  # doubled twice, then capped
    assert policy.relaxation == pytest.approx(1.9)  # 1 + 0.3 * 3, capped at 1.9
    policy.accepted(-1)
    assert policy.step == 4.0 and policy.relaxation == 1.0  # a turn resets the streak
    assert [policy.shrink() for _ in range(5)] == [True, True, True, True, False]
    assert policy.step == 0.25


def test_parabola_vertex_of_a_quadratic() -> None:
    # f(x) = (x - 0.3)^2 sampled at -1, 0, 1: the vertex is at +0.3.
    f = lambda x: (x - 0.3) ** 2  # noqa: E731
    assert parabola_vertex(1.0, f(0), f(1), f(-1)) == pytest.approx(0.3)
    assert parabola_vertex(1.0, f(0), f(1), f(-1), relaxation=1.5) == pytest.approx(0.45)
    assert parabola_vertex(1.0, 1.0, 0.5, 0.5) is None  # opens downwards
    assert parabola_vertex(0.1, f(0), f(0.1), f(-0.1)) == pytest.approx(0.3)  # four steps at most


def test_fixed_policy_is_the_papers(robuter: Robot) -> None:
    task = paper_task(1)
    default = solve(robuter, task.target, task.configuration, task.base)
    explicit = solve(
        robuter,
        task.target,
        task.configuration,
        task.base,
        footsteps=Footsteps(1, 5, 1, policy="fixed"),
    )
    assert default == explicit
    # Every accepted joint move is a whole 1 deg footstep.
    for before, after in zip(
        (default.initial, *default.trajectory), default.trajectory, strict=False
    ):
        moved = [abs(a - b) for a, b in zip(after.joints, before.joints, strict=True) if a != b]
        assert all(math.degrees(m) == pytest.approx(1.0) for m in moved)


def test_bad_policy() -> None:
    with pytest.raises(InvalidInput, match="one of: fixed, adaptive, fuzzy, exact"):
        Footsteps(policy="random")
    with pytest.raises(InvalidInput, match="adaptive bounds"):
        Footsteps(policy="adaptive", minimum=2.0)


def test_baseline_reaches_fk_targets_on_a_fixed_base_arm() -> None:
    robot = Robot.from_urdf(third_party_path("ur5"), ee_frame=THIRD_PARTY["ur5"][1])
    rng = np.random.default_rng(11)
    reached = 0
    for _ in range(40):
        goal = State(None, tuple(float(rng.uniform(j.lower, j.upper)) for j in robot.joints))
        target = robot.effector(goal) * 1000
        result = solve_ik(robot, target, configuration=[0, -90, 90, 0, 90, 0], epsilon=1.0)
        error = math.dist((robot.effector(result.final) * 1000).tolist(), target.tolist())
        assert error == pytest.approx(result.f_obj_mm, abs=1e-6)
        reached += result.status is Status.REACHED and error < 1.0
        for joint, value in zip(robot.joints, result.final.joints, strict=True):
            assert joint.lower <= value <= joint.upper
    # Local IK from one start can end against a joint limit; nearly every target is reached.
    assert reached >= 36


def test_baseline_respects_limits_and_breakdowns(robuter: Robot) -> None:
    task = paper_task(3)
    result = solve_ik(
        robuter, task.target, task.configuration, task.base, epsilon=0.1, broken="joints_3_4"
    )
    assert result.status is Status.REACHED
    assert result.final.joints[2:4] == result.initial.joints[2:4]
    for joint, value in zip(robuter.joints, result.final.joints, strict=True):
        assert joint.lower <= value <= joint.upper


def test_cli_adaptive_footsteps() -> None:
    from typer.testing import CliRunner

    from mmagents.cli.main import app, normalize_argv

    result = CliRunner().invoke(
        app,
        normalize_argv(
            ["solve-target", "--task", "2", "--footsteps", "adaptive", "--epsilon", "0.1", "--json"]
        ),
    )
    assert result.exit_code == 0, result.output
    assert '"status": "reached"' in result.output


def test_fuzzy_rules_by_hand() -> None:
    from mmagents.agents.policies import FuzzyStep

    policy = FuzzyStep(1.0, minimum=1e-3, maximum=100.0)
    # No streak, no miss: only "short and few" fires -> x1.
    assert policy.factor(0, 0) == pytest.approx(1.0)
    # Streak 3 (long = 1), no miss: only "long and few" fires -> x3.
    assert policy.factor(3, 0) == pytest.approx(3.0)
    # Streak 0, one miss: few = 0.5 ("short and few" 0.5 -> x1), some = 1 (x0.5), many = 0:
    # (0.5 * 1 + 1 * 0.5) / 1.5.
    assert policy.factor(0, 1) == pytest.approx(1.0 / 1.5)
    # Three misses: only "many" fires -> x0.2.
    assert policy.factor(0, 3) == pytest.approx(0.2)
    policy.accepted(+1)
    policy.accepted(+1)  # streak 1: long = 1/3 -> (1/3 * 3 + 2/3 * 1) / 1
    assert policy.step == pytest.approx(5.0 / 3.0)
