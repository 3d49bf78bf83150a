"""The paper's agents: Joint agents, the Mobile base agent and the Supervisory agent."""

from mmagents.agents.base import BaseAgent
from mmagents.agents.control import ControlAgent
from mmagents.agents.factory import Team, spawn_agents
from mmagents.agents.joint import JointAgent
from mmagents.agents.supervisor import Outcome, Supervisor

__all__ = [
    "BaseAgent",
    "ControlAgent",
    "JointAgent",
    "Outcome",
    "Supervisor",
    "Team",
    "spawn_agents",
]
