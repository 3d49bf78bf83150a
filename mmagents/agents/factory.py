"""The generic agent factory: a team of Control agents for any loaded robot."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.bus import Bus
from mmagents.agents.control import ControlAgent
from mmagents.agents.joint import JointAgent
from mmagents.agents.mobile_base import BASE_AGENT, MobileBaseAgent
from mmagents.agents.policy import POLICIES, StepPolicy
from mmagents.footsteps import Footsteps
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.robot import Robot
from mmagents.units import deg_to_rad, joint_to_si, mm_to_m


@dataclass(frozen=True)
class Team:
    """The Control agents of one solve.

    Attributes:
        agents: the active agents, in tie-break order: joints along the chain, then the base.
        broken: names of the agents declared broken; they are not spawned and never move.
        idle: actuated joints off the end-effector chain; no agent drives them, as no move of
            theirs can change f_Obj.
    """

    agents: tuple[ControlAgent, ...]
    broken: tuple[str, ...]
    idle: tuple[str, ...]

    @property
    def controls(self) -> dict[str, int | None]:
        """What each agent drives: its joint's index in the state, or None for the base."""
        return {a.name: a.index if isinstance(a, JointAgent) else None for a in self.agents}

    def reset(self) -> None:
        """Make every agent forget its last solve."""
        for agent in self.agents:
            agent.reset()


#: The largest step an adaptive angular footstep may take [rad].
MAX_ANGULAR_STEP = deg_to_rad(45.0)


def _policy(footsteps: Footsteps, step: float, angular: bool = False) -> StepPolicy:
    """The footstep policy of one agent, starting at ``step`` [rad or m]."""
    maximum = step * footsteps.maximum
    if angular:
        maximum = max(step, min(maximum, MAX_ANGULAR_STEP))
    return POLICIES[footsteps.policy].make(step, step * footsteps.minimum, maximum)


def spawn_agents(
    robot: Robot,
    footsteps: Footsteps,
    bus: Bus,
    breakdown: Breakdown | None = None,
    only: Collection[str] | None = None,
) -> Team:
    """One Joint agent per actuated joint on the effector chain, plus a base agent if any.

    Joints Pinocchio models as floating, spherical or planar (away from the root), and
    mimic joints, are never driven: :attr:`Robot.passive_joints` lists them. ``only``, if
    given, names the agents to spawn (an agent host serves some of a team).
    """
    breakdown = breakdown or Breakdown()
    chain = {j.name for j in robot.chain_joints}
    agents: list[ControlAgent] = []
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
            step = footsteps.per_agent.get(joint.name)
            if joint.kind == "prismatic":
                size = step or footsteps.prismatic or footsteps.joint
                policy = _policy(footsteps, joint_to_si(joint.kind, size))
            else:
                size = step or footsteps.joint
                policy = _policy(footsteps, joint_to_si(joint.kind, size), angular=True)
            agents.append(JointAgent(joint, index, policy, Kinematics(robot), bus))
    if robot.base is not None and (only is None or BASE_AGENT in only):
        if breakdown.base:
            broken.append(BASE_AGENT)
        else:
            translation = float(mm_to_m(footsteps.per_agent.get(BASE_AGENT, footsteps.translation)))
            rotation = deg_to_rad(footsteps.rotation)
            agents.append(
                MobileBaseAgent(
                    robot.base,
                    _policy(footsteps, translation),
                    _policy(footsteps, rotation, angular=True),
                    Kinematics(robot),
                    bus,
                )
            )
    return Team(tuple(agents), tuple(broken), tuple(idle))
