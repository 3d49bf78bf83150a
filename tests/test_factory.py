"""The generic agent factory: one Joint agent per chain joint, a base agent, steps in SI."""

from __future__ import annotations

import math

import pytest

from mmagents import Footsteps, Robot
from mmagents.agents.breakdown import Breakdown
from mmagents.agents.joint import JointAgent
from mmagents.agents.mobile_base import MobileBaseAgent
from mmagents.agents.team import TeamPlan, spawn
from tests.conftest import third_party_path


def test_team_of_robuter(robuter: Robot) -> None:
    plan = TeamPlan.of(robuter)
    team = spawn(robuter, plan, Footsteps(2, 7, 3))
    assert [a.name for a in team.agents] == [*robuter.joint_names, "base"] == list(plan.names)
    joints = [a for a in team.agents if isinstance(a, JointAgent)]
    assert all(a.footstep.step == pytest.approx(math.radians(2), rel=1e-15) for a in joints)
    (base,) = [a for a in team.agents if isinstance(a, MobileBaseAgent)]
    assert base.translation.step == pytest.approx(0.007, rel=1e-15)  # 7 mm in m
    assert base.rotation.step == pytest.approx(math.radians(3), rel=1e-15)
    assert plan.controls == {**{n: i for i, n in enumerate(robuter.joint_names)}, "base": None}


def test_broken_and_idle_agents(robuter: Robot) -> None:
    broken = Breakdown.parse(robuter, "joints_3_4")
    plan = TeamPlan.of(robuter, broken)
    assert sorted(plan.broken) == ["ulm_joint3", "ulm_joint4"]
    assert "ulm_joint3" not in [a.name for a in spawn(robuter, plan, Footsteps()).agents]
    panda = Robot.from_urdf(third_party_path("panda"))
    assert TeamPlan.of(panda).idle == ("panda_finger_joint1",)


def test_prismatic_footstep_is_in_mm() -> None:
    tiago = Robot.from_urdf(third_party_path("tiago"), ee_frame="arm_tool_link")
    team = spawn(tiago, TeamPlan.of(tiago), Footsteps(joint=4))
    (torso,) = [a for a in team.agents if a.name == "torso_lift_joint"]
    assert isinstance(torso, JointAgent) and torso.footstep.step == pytest.approx(0.004, rel=1e-15)


def test_a_plan_is_data_made_without_spawning(robuter: Robot) -> None:
    plan = TeamPlan.of(robuter, Breakdown.parse(robuter, "base"), only=None)
    assert plan.names == robuter.joint_names and plan.broken == ("base",)
    assert TeamPlan.of(robuter, only={"ulm_joint2"}).names == ("ulm_joint2",)
    assert plan == TeamPlan.of(robuter, Breakdown(base=True))  # a value: equal plans compare equal
