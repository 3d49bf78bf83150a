"""mmagents: multi-agent kinematic control of mobile manipulators, for any URDF robot.

The method of Messous, Hentout and Bouzouia (ICINCO 2014): one Joint agent per joint, a
Mobile base agent and a Supervisory agent drive the end-effector to a target by virtual
moves of fixed footsteps, agreed over a contract-net protocol.
"""

from mmagents.errors import (
    FrameNotFound,
    InvalidInput,
    JointNotFound,
    MMAgentsError,
    RobotNotFound,
    UrdfError,
)
from mmagents.robot import Robot
from mmagents.state import State
from mmagents.tasks import PAPER_TASKS, PaperTask, paper_task

__all__ = [
    "PAPER_TASKS",
    "FrameNotFound",
    "InvalidInput",
    "JointNotFound",
    "MMAgentsError",
    "PaperTask",
    "Robot",
    "RobotNotFound",
    "State",
    "UrdfError",
    "paper_task",
]
