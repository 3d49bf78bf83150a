"""The lean path and the message-by-message path are one method: the same Solution.

Lean: rounds as direct calls on the agents (DirectRuntime), no trace, one shared DKM pass.
Message by message: every agent on a thread of its own (ThreadedBus), every message
recorded, every agent behind a fault injector (armed for a round never reached).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mmagents import PAPER_TASKS, Footsteps, Robot, Solution, State, solve
from mmagents.agents.faults import Fault
from mmagents.agents.policies import POLICIES
from mmagents.runtimes.messages import BusRuntime
from tests.conftest import THIRD_PARTY, third_party_path

NEVER = 10**9


def _both(robot: Robot, target, configuration=None, base=None, **options) -> tuple[Solution, ...]:
    lean = solve(robot, target, configuration, base, **options)
    agents = (*lean.agents, *lean.broken)
    slow = solve(
        robot,
        target,
        configuration,
        base,
        runtime=BusRuntime(
            record=True,
            timeout=30.0,
            faults={name: Fault("raise", round=NEVER) for name in agents},
        ),
        **options,
    )
    return lean, slow


def _assert_same(lean: Solution, slow: Solution) -> None:
    assert (slow.status, slow.iterations, slow.rounds) == (
        lean.status,
        lean.iterations,
        lean.rounds,
    )
    assert slow.steps == lean.steps and not lean.failed and not slow.failed
    for mine, theirs in (
        (lean.final, slow.final),
        *zip(lean.trajectory, slow.trajectory, strict=True),
    ):
        np.testing.assert_allclose(mine.joints, theirs.joints, rtol=0, atol=1e-12)
        if mine.base is not None:
            np.testing.assert_allclose(mine.base, theirs.base, rtol=0, atol=1e-12)
    assert slow.trace and not lean.trace
    assert slow.message_counts == lean.message_counts
    assert sum(r["performative"] == "PROPOSE" for r in slow.trace) >= slow.iterations


@pytest.mark.parametrize("policy", sorted(POLICIES))
@pytest.mark.parametrize("task", PAPER_TASKS, ids=lambda t: f"task{t.number}")
def test_paper_tasks_take_the_same_path(robuter: Robot, task, policy: str) -> None:
    footsteps = Footsteps(1, 5, 1, policy=policy)
    lean, slow = _both(
        robuter, task.target, task.configuration, task.base, footsteps=footsteps, max_iterations=600
    )
    _assert_same(lean, slow)


@pytest.mark.parametrize("key", ["robuter_ulm", "ur5", "panda"])
def test_benchmark_targets_take_the_same_path(key: str) -> None:
    """Targets made as benchmarks/bench_ik.py makes them (it checks all of its own)."""
    robot = (
        Robot.load(key)
        if key == "robuter_ulm"
        else Robot.from_urdf(third_party_path(key), ee_frame=THIRD_PARTY[key][1])
    )
    rng = np.random.default_rng(0)
    for _ in range(8):
        joints = tuple(float(rng.uniform(j.lower, j.upper)) for j in robot.joints)
        base = None
        if robot.base is not None:
            base = (*rng.uniform(-2, 2, 2).tolist(), float(rng.uniform(-math.pi, math.pi)))
        target = robot.effector(State(base, joints)) * 1000
        _assert_same(*_both(robot, target, footsteps=Footsteps(policy="exact")))
