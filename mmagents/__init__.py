"""mmagents: multi-agent kinematic control of mobile manipulators, for any URDF robot.

The method of Messous, Hentout and Bouzouia (ICINCO 2014): one Joint agent per joint, a
Mobile base agent and a Supervisory agent drive the end-effector to a target by virtual
moves of fixed footsteps, agreed over a contract-net protocol.

    >>> from mmagents import Robot, solve
    >>> robot = Robot.load("robuter_ulm")
    >>> solution = solve(robot, target=(-330, -630, 1080))   # [mm]
"""

from mmagents.agents.supervisor import Status
from mmagents.errors import (
    FrameNotFound,
    InvalidInput,
    JointNotFound,
    MMAgentsError,
    RobotNotFound,
    UrdfError,
)
from mmagents.footsteps import BREAKDOWN_PRESETS, PAPER_FOOTSTEPS, Breakdown, Footsteps
from mmagents.robot import Robot
from mmagents.solution import Solution, Step
from mmagents.solve import solve
from mmagents.state import State
from mmagents.tasks import PAPER_TABLE6_ITERATIONS, PAPER_TASKS, PaperTask, paper_task

__all__ = [
    "BREAKDOWN_PRESETS",
    "PAPER_FOOTSTEPS",
    "PAPER_TABLE6_ITERATIONS",
    "PAPER_TASKS",
    "Breakdown",
    "Footsteps",
    "FrameNotFound",
    "InvalidInput",
    "JointNotFound",
    "MMAgentsError",
    "PaperTask",
    "Robot",
    "RobotNotFound",
    "Solution",
    "State",
    "Status",
    "Step",
    "UrdfError",
    "paper_task",
    "solve",
]
