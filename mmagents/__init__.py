"""mmagents: multi-agent kinematic control of mobile manipulators, for any URDF robot.

The method of Messous, Hentout and Bouzouia (ICINCO 2014): one Joint agent per joint, a
Mobile base agent and a Supervisory agent drive the end-effector to a target by virtual
moves of fixed footsteps, agreed over a contract-net protocol.

    >>> from mmagents import Robot, solve
    >>> robot = Robot.load("robuter_ulm")
    >>> solution = solve(robot, target=(-330, -630, 1080))   # [mm]

Many targets: :func:`solve_many` (optionally over processes) or a :class:`Solver`. The
problem as one value: :class:`SolveSpec`; the agents a robot gets: :class:`TeamPlan`; a
world of obstacles to keep clear of: :class:`Scene`.
"""

from mmagents.agents.breakdown import BREAKDOWN_PRESETS, Breakdown
from mmagents.agents.footsteps import PAPER_FOOTSTEPS, Footsteps
from mmagents.agents.team import TeamPlan
from mmagents.batches.many import solve_many
from mmagents.batches.pool import CorePool
from mmagents.foundation.errors import (
    AmbiguousFrame,
    FrameNotFound,
    InCollision,
    InvalidInput,
    JointNotFound,
    MMAgentsError,
    RobotNotFound,
    UnitsWarning,
    UrdfError,
)
from mmagents.problem import Orientation, PoseTarget, SolveOptions, SolveSpec
from mmagents.problem.paper import (
    PAPER_TABLE6_ITERATIONS,
    PAPER_TASKS,
    PaperTask,
    paper_task,
)
from mmagents.problem.solution import PoseResult, Solution, Status, Step
from mmagents.robot import Robot, State
from mmagents.scene import Scene
from mmagents.solving.solve import Solver, solve

__all__ = [
    "BREAKDOWN_PRESETS",
    "PAPER_FOOTSTEPS",
    "PAPER_TABLE6_ITERATIONS",
    "PAPER_TASKS",
    "AmbiguousFrame",
    "Breakdown",
    "CorePool",
    "Footsteps",
    "FrameNotFound",
    "InCollision",
    "InvalidInput",
    "JointNotFound",
    "MMAgentsError",
    "Orientation",
    "PaperTask",
    "PoseResult",
    "PoseTarget",
    "Robot",
    "RobotNotFound",
    "Scene",
    "Solution",
    "SolveOptions",
    "SolveSpec",
    "Solver",
    "State",
    "Status",
    "Step",
    "TeamPlan",
    "UnitsWarning",
    "UrdfError",
    "paper_task",
    "solve",
    "solve_many",
]
