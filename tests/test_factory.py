"""The generic agent factory: one Joint agent per chain joint, a base agent, steps in SI."""

from __future__ import annotations

import math

import pytest

from mmagents import Footsteps, Robot
from mmagents.agents.breakdown import Breakdown
from mmagents.agents.bus import LocalBus
from mmagents.agents.factory import spawn_agents
from mmagents.agents.joint import JointAgent
from mmagents.agents.mobile_base import MobileBaseAgent
from tests.conftest import third_party_path


def test_team_of_robuter(robuter: Robot) -> None:
    team = spawn_agents(robuter, Footsteps(2, 7, 3), LocalBus())
    assert [a.name for a in team.agents] == [*robuter.joint_names, "base"]
    joints = [a for a in team.agents if isinstance(a, JointAgent)]
    assert all(a.footstep.step == pytest.approx(math.radians(2), rel=1e-15) for a in joints)
    (base,) = [a for a in team.agents if isinstance(a, MobileBaseAgent)]
    assert base.translation.step == pytest.approx(0.007, rel=1e-15)  # 7 mm in m
    assert base.rotation.step == pytest.approx(math.radians(3), rel=1e-15)
    assert team.controls == {**{n: i for i, n in enumerate(robuter.joint_names)}, "base": None}


def test_broken_and_idle_agents(robuter: Robot) -> None:
    broken = Breakdown.parse(robuter, "joints_3_4")
    team = spawn_agents(robuter, Footsteps(), LocalBus(), broken)
    assert sorted(team.broken) == ["ulm_joint3", "ulm_joint4"]
    assert "ulm_joint3" not in [a.name for a in team.agents]
    panda = Robot.from_urdf(third_party_path("panda"))
    assert spawn_agents(panda, Footsteps(), LocalBus()).idle == ("panda_finger_joint1",)


def test_prismatic_footstep_is_in_mm() -> None:
    tiago = Robot.from_urdf(third_party_path("tiago"), ee_frame="arm_tool_link")
    team = spawn_agents(tiago, Footsteps(joint=4), LocalBus())
    (torso,) = [a for a in team.agents if a.name == "torso_lift_joint"]
    assert isinstance(torso, JointAgent) and torso.footstep.step == pytest.approx(0.004, rel=1e-15)
