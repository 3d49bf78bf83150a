"""The robot model: hardened URDF reading, joints and state, the DKM, the workspace heights.

- :mod:`~mmagents.robot.urdf`: reading an untrusted URDF;
- :mod:`~mmagents.robot.joints`: :class:`JointInfo`, :class:`BaseInfo`,
  :class:`PassiveJoint` and the :class:`State`;
- :mod:`~mmagents.robot.robot`: :class:`Robot`, a URDF as a Pinocchio model;
- :mod:`~mmagents.robot.frames`: the default end-effector frame;
- :mod:`~mmagents.robot.kinematics`: the one State <-> q mapping and forward kinematics;
- :mod:`~mmagents.robot.workspace`: the reachable heights.
"""

from mmagents.robot.joints import BaseInfo, JointInfo, PassiveJoint, State
from mmagents.robot.robot import Robot

__all__ = ["BaseInfo", "JointInfo", "PassiveJoint", "Robot", "State"]
