"""The generic agent factory: what a team is (a plan, as data) and spawning it for any robot.

:class:`TeamPlan` says what the factory would make (each agent's name, what it drives, the
tie-break order, who is broken or idle) without spawning anything: ``inspect``, ``agents
serve``, the Solver and the SPADE hosts read it. :func:`spawn` makes the agents of a plan.
"""

from __future__ import annotations

import functools
from collections.abc import Collection
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.control import ControlAgent
from mmagents.agents.footsteps import Footsteps
from mmagents.agents.joint import JointAgent
from mmagents.agents.mobile_base import BASE_AGENT, MobileBaseAgent
from mmagents.agents.policies import POLICIES, StepPolicy
from mmagents.foundation.units import deg_to_rad, joint_to_si, mm_to_m
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.robot import Robot

if TYPE_CHECKING:
    from mmagents.scene.collisions import World


@dataclass(frozen=True)
class Member:
    """One Control agent of a plan.

    Attributes:
        name: its name on the bus or platform: its joint's name, or "base".
        joint: the index of the joint it drives in the state's joint values; None for the
            Mobile base agent.
    """

    name: str
    joint: int | None


@dataclass(frozen=True)
class TeamPlan:
    """The Control agents a robot's team has, before any is spawned.

    Attributes:
        members: the active agents, in tie-break order: joints along the chain, then the base.
        broken: names of the agents declared broken; they are not spawned and never move.
        idle: actuated joints off the end-effector chain; no agent drives them, as no move of
            theirs can change f_Obj.
    """

    members: tuple[Member, ...]
    broken: tuple[str, ...] = ()
    idle: tuple[str, ...] = ()

    @classmethod
    def of(
        cls, robot: Robot, breakdown: Breakdown | None = None, only: Collection[str] | None = None
    ) -> TeamPlan:
        """One Joint agent per actuated joint on the effector chain, plus a base agent if any.

        Joints Pinocchio models as floating, spherical or planar (away from the root), and
        mimic joints, are never driven: ``Robot.passive_joints`` lists them. ``only``, if
        given, names the agents to plan (an agent host serves some of a team).
        """
        breakdown = breakdown or Breakdown()
        chain = {j.name for j in robot.chain_joints}
        members: list[Member] = []
        broken: list[str] = []
        idle: list[str] = []
        for index, joint in enumerate(robot.joints):
            if joint.name not in chain:
                idle.append(joint.name)
            elif only is not None and joint.name not in only:
                continue
            elif joint.name in breakdown.joints:
                broken.append(joint.name)
            else:
                members.append(Member(joint.name, index))
        if robot.base is not None and (only is None or BASE_AGENT in only):
            if breakdown.base:
                broken.append(BASE_AGENT)
            else:
                members.append(Member(BASE_AGENT, None))
        return cls(tuple(members), tuple(broken), tuple(idle))

    @functools.cached_property
    def names(self) -> tuple[str, ...]:
        """The active agents' names, in tie-break order (made once: every solve asks)."""
        return tuple(member.name for member in self.members)

    @property
    def controls(self) -> dict[str, int | None]:
        """What each agent drives: its joint's index in the state, or None for the base."""
        return {member.name: member.joint for member in self.members}


@dataclass(frozen=True)
class Team:
    """The spawned Control agents of a plan, in its order."""

    plan: TeamPlan
    agents: tuple[ControlAgent, ...]

    def reset(self, world: World | None = None) -> None:
        """Make every agent forget its last solve; ``world``: the scene it keeps clear of."""
        for agent in self.agents:
            agent.reset()
            agent.world = world


#: The largest step an adaptive angular footstep may take [rad].
MAX_ANGULAR_STEP = deg_to_rad(45.0)


def _policy(footsteps: Footsteps, step: float, angular: bool = False) -> StepPolicy:
    """The footstep policy of one agent, starting at ``step`` [rad or m]."""
    maximum = step * footsteps.maximum
    if angular:
        maximum = max(step, min(maximum, MAX_ANGULAR_STEP))
    return POLICIES[footsteps.policy].make(step, step * footsteps.minimum, maximum)


def spawn(robot: Robot, plan: TeamPlan, footsteps: Footsteps) -> Team:
    """The plan's agents, each with its own DKM and its footstep policy; on no bus yet."""
    agents: list[ControlAgent] = []
    for member in plan.members:
        if member.joint is None:
            assert robot.base is not None  # a plan has a base agent only for a robot with one
            translation = float(mm_to_m(footsteps.per_agent.get(BASE_AGENT, footsteps.translation)))
            rotation = deg_to_rad(footsteps.rotation)
            agents.append(
                MobileBaseAgent(
                    robot.base,
                    _policy(footsteps, translation),
                    _policy(footsteps, rotation, angular=True),
                    Kinematics(robot),
                )
            )
            continue
        joint = robot.joints[member.joint]
        step = footsteps.per_agent.get(joint.name)
        if joint.kind == "prismatic":
            size = step or footsteps.prismatic or footsteps.joint
            policy = _policy(footsteps, joint_to_si(joint.kind, size))
        else:
            size = step or footsteps.joint
            policy = _policy(footsteps, joint_to_si(joint.kind, size), angular=True)
        agents.append(JointAgent(joint, member.joint, policy, Kinematics(robot)))
    for agent in agents:  # exact footsteps cut a move short of the scene; fixed ones do not
        agent.shortens = not POLICIES[footsteps.policy].takes_footsteps
    return Team(plan, tuple(agents))
