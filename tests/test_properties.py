"""Invariants of the agent solver over random robots, states, targets and breakdowns."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mmagents import Footsteps, Robot, State, Status, solve
from tests.conftest import THIRD_PARTY, third_party_path

ROBOTS = {
    "robuter_ulm": Robot.load("robuter_ulm"),
    "ur5+base": Robot.from_urdf(
        third_party_path("ur5"), mobile_base=True, ee_frame=THIRD_PARTY["ur5"][1]
    ),
    "panda": Robot.from_urdf(third_party_path("panda"), ee_frame=THIRD_PARTY["panda"][1]),
}


@st.composite
def problems(
    draw: st.DrawFn,
) -> tuple[Robot, State, tuple[float, ...], list[str], tuple[float, float, float]]:
    robot = ROBOTS[draw(st.sampled_from(sorted(ROBOTS)))]
    unit = st.floats(0.0, 1.0)

    def within(joint, fraction: float) -> float:
        return joint.lower + fraction * (joint.upper - joint.lower)

    start = tuple(within(j, draw(unit)) for j in robot.joints)
    goal = tuple(within(j, draw(unit)) for j in robot.joints)
    base = None
    if robot.base is not None:
        base = (draw(st.floats(-2, 2)), draw(st.floats(-2, 2)), draw(st.floats(-math.pi, math.pi)))
    target = tuple(float(v) for v in robot.effector(State(base, goal)) * 1000)
    choices = [*robot.joint_names, "base"] if robot.base else list(robot.joint_names)
    broken = draw(st.lists(st.sampled_from(choices), unique=True, max_size=3))
    steps = (draw(st.floats(0.5, 10)), draw(st.floats(1, 10)), draw(st.floats(0.5, 10)))
    footsteps = Footsteps(
        *steps, policy=draw(st.sampled_from(["fixed", "adaptive", "fuzzy", "exact"]))
    )
    return robot, State(robot.neutral_state().base, start), target, broken, footsteps


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_solver_invariants(problem) -> None:
    robot, start, target, broken, footsteps = problem
    configuration = robot.configuration_deg(start)
    solution = solve(
        robot, target, configuration, footsteps=footsteps, broken=broken, max_iterations=300
    )
    assert solution.status is not Status.UNREACHABLE  # an FK-made target is at a reachable height
    # No accepted move ever increases f_Obj. (The supervisor asks for a strict decrease in
    # metres; once in millimetres two values a rounding apart may print the same.)
    history = solution.f_obj_history_mm
    assert all(b <= a for a, b in pairwise(history))
    broken_indices = [robot.joint_names.index(n) for n in broken if n != "base"]
    for state in solution.trajectory:
        # No joint ever leaves its limits.
        for joint, value in zip(robot.joints, state.joints, strict=True):
            assert joint.lower <= value <= joint.upper
        # A broken joint, or a broken base, never moves.
        for index in broken_indices:
            assert state.joints[index] == solution.initial.joints[index]
        if "base" in broken:
            assert state.base == solution.initial.base
    # The reported final f_Obj is the independent FK distance of the final state.
    final = robot.effector(solution.final) * 1000
    assert math.dist(final.tolist(), target) == pytest.approx(solution.f_obj_mm, abs=1e-6)
    assert np.all(np.isfinite(final))
