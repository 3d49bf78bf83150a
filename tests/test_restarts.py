"""Restarts: a solve that ends short of epsilon starts again from a seeded random state."""

from __future__ import annotations

import pytest

from mmagents import Footsteps, InvalidInput, Robot, Status, paper_task, solve
from mmagents.solving.baseline import solve_ik
from tests.conftest import run_cli

TASK = paper_task(3)  # {1, 5, 1} stops 2.09 mm short: a restart has something to do


def _solve(robot: Robot, **options):
    return solve(robot, TASK.target, TASK.configuration, TASK.base, **options)


def test_restarts_are_deterministic_per_seed_and_reported(robuter: Robot) -> None:
    once = _solve(robuter)
    assert once.status is Status.NO_IMPROVING_MOVE and once.restarts == 0  # none by default
    one, two = (_solve(robuter, restarts=3, seed=7) for _ in range(2))
    assert one == two and one.restarts >= 1
    assert one.f_obj_mm <= once.f_obj_mm  # the best attempt is kept
    other = _solve(robuter, restarts=3, seed=8)
    assert other.initial != one.initial or one.restarts == 0
    # Every attempt's moves are counted; the steps are the best attempt's.
    assert one.iterations >= len(one.steps) and one.rounds >= one.iterations
    if one.initial != once.initial:  # a restart won: its start is random, its base the same
        assert one.initial.base == once.initial.base
        assert one.f_obj_history_mm[0] == pytest.approx(one.f_obj_init_mm)


def test_broken_joints_never_move_across_restarts(robuter: Robot) -> None:
    solution = _solve(robuter, restarts=4, seed=1, broken=["ulm_joint2", "base"])
    start = robuter.state(TASK.configuration, TASK.base)
    assert solution.initial.joints[1] == start.joints[1]
    assert solution.initial.base == start.base
    for state in (solution.initial, *solution.trajectory):
        assert state.joints[1] == start.joints[1] and state.base == start.base


def test_exact_footsteps_restart_by_default_and_stop_when_reached(robuter: Robot) -> None:
    reached = _solve(robuter, footsteps=Footsteps(policy="exact"))
    assert reached.status is Status.REACHED and reached.restarts == 0  # nothing to restart


def test_the_baseline_restarts_alike(robuter: Robot) -> None:
    one = solve_ik(robuter, TASK.target, TASK.configuration, TASK.base, restarts=2, seed=3)
    two = solve_ik(robuter, TASK.target, TASK.configuration, TASK.base, restarts=2, seed=3)
    assert one == two
    with pytest.raises(InvalidInput, match="restarts"):
        solve_ik(robuter, TASK.target, restarts=-1)


def test_bad_restarts_and_seeds(robuter: Robot) -> None:
    for bad in (-1, 1.5, True):
        with pytest.raises(InvalidInput, match="restarts"):
            _solve(robuter, restarts=bad)
    with pytest.raises(InvalidInput, match="seed"):
        _solve(robuter, restarts=1, seed=-2)


def test_cli_restarts() -> None:
    result = run_cli("solve-target", "--task", "3", "--restarts", "2", "--seed", "5", "--json")
    assert result.returncode == 0, result.stderr
    assert '"restarts": ' in result.stdout


def test_the_iteration_limit_holds_for_all_attempts_together(robuter: Robot) -> None:
    # Found by test_fuzz: each restart was given the whole limit again (57 moves for 29).
    call = dict(
        target=(0.0, 0.0, 132.0),
        configuration=[0.0] * 6,
        base=(0.0, 666.0, 79.0),
        footsteps=Footsteps(policy="exact"),
        epsilon=100.0,
        broken="base",
    )
    unlimited = solve(robuter, **call)
    assert unlimited.restarts >= 1 and unlimited.iterations > 29  # restarts ran, and moved
    seen: list[int] = []
    limited = solve(robuter, **call, max_iterations=29, progress=lambda i, f: seen.append(i))
    assert limited.iterations <= 29
    assert seen == sorted(seen) and seen[-1] == limited.iterations  # counted over attempts
    for limit in (0, 1, 5, 12):
        assert solve(robuter, **call, max_iterations=limit).iterations <= limit
