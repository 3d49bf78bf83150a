"""Where a robot comes from, as a value: the one way a robot is loaded in any process."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from mmagents.robots import bundled_path

if TYPE_CHECKING:
    from mmagents.robot.robot import Robot


@dataclass(frozen=True)
class RobotSpec:
    """A robot to load: a bundled name or a URDF path, an added base, an effector frame.

    Attributes:
        robot: a bundled robot's name (``"robuter_ulm"``) or a URDF file's path (read as
            any untrusted URDF).
        mobile_base: put a planar base under a fixed-base robot.
        ee_frame: the end-effector frame; None picks the arm's tool-like frame.
        name: a display name for a URDF path (default the URDF's robot name).
    """

    robot: str = "robuter_ulm"
    mobile_base: bool = False
    ee_frame: str | None = None
    name: str | None = None

    def load(self) -> Robot:
        """Load the robot.

        Raises:
            MMAgentsError: the loader's errors (no such robot, a bad URDF, a bad frame).
        """
        from mmagents.robot.robot import Robot

        if self.name is None:
            return Robot.load(self.robot, mobile_base=self.mobile_base, ee_frame=self.ee_frame)
        if bundled_path(self.name) == Path(self.robot):
            return Robot.load(self.name, mobile_base=self.mobile_base, ee_frame=self.ee_frame)
        return Robot.from_urdf(
            self.robot, mobile_base=self.mobile_base, ee_frame=self.ee_frame, name=self.name
        )
