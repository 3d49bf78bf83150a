"""Motions a robot can execute: a Solution's path shortened, timed within the robot's limits.

:func:`timed` turns a Solution into a :class:`Trajectory` (positions, velocities and
accelerations at each time, as ROS's ``trajectory_msgs/JointTrajectory`` hands them to a
controller): its staircase of single-joint moves first shortened into straight joint
segments where they keep the limits and the scene's margin (:func:`shortcut`), each
segment then timed by toppra within the joints' velocity limits (the URDF's), the given
acceleration limits, and the base's own; the base drives, turns and follows its arcs,
never sliding sideways. :func:`track` follows a sequence of targets (or one that moves),
each solved from the last, into one timed motion.
"""

from mmagents.motion.path import BaseSegment, JointSegment, admitted, segments, shortcut
from mmagents.motion.timing import (
    BASE_NAMES,
    DEFAULT_MAX_ACCELERATION,
    Limits,
    Trajectory,
    optimal_duration,
    timed,
    write_trajectory,
)
from mmagents.motion.tracking import (
    Tracked,
    Tracking,
    circle,
    line,
    read_targets,
    too_fast,
    track,
)

__all__ = [
    "BASE_NAMES",
    "DEFAULT_MAX_ACCELERATION",
    "BaseSegment",
    "JointSegment",
    "Limits",
    "Tracked",
    "Tracking",
    "Trajectory",
    "admitted",
    "circle",
    "line",
    "optimal_duration",
    "read_targets",
    "segments",
    "shortcut",
    "timed",
    "too_fast",
    "track",
    "write_trajectory",
]
