"""A direct-kinematic-model evaluator with its own Pinocchio data buffer.

Every agent owns one, so no two agents share mutable state. It maps a :class:`State` to
Pinocchio's configuration vector q once, then evaluates f_Obj for variations of q in place.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from mmagents.configuration import set_base, set_joint
from mmagents.robot import Robot
from mmagents.state import State

__all__ = ["Kinematics", "set_base", "set_joint"]

_forward_kinematics = pin.forwardKinematics
_frame_placement = pin.updateFramePlacement
_dist = math.dist


class Kinematics:
    """The DKM of one robot, for one agent."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self._model = robot.model
        self._data = robot.model.createData()
        self._frame = robot.ee_frame_id

    def q(self, state: State) -> NDArray[np.float64]:
        """A fresh configuration vector for ``state``, shape (nq,)."""
        return self.robot.q(state)

    def effector(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """End-effector position [m] at configuration ``q``, shape (3,)."""
        pin.forwardKinematics(self._model, self._data, q)
        return pin.updateFramePlacement(self._model, self._data, self._frame).translation

    def joint_frame(
        self, q: NDArray[np.float64], joint_id: int
    ) -> tuple[list[list[float]], list[float], list[float]]:
        """Joint ``joint_id``'s frame and the effector's position at ``q``.

        Returns:
            The frame's rotation matrix (rows) and origin [m], and the effector [m], all in
            the world frame.
        """
        model, data = self._model, self._data
        _forward_kinematics(model, data, q)
        placement = data.oMi[joint_id]
        effector = _frame_placement(model, data, self._frame).translation.tolist()
        return placement.rotation.tolist(), placement.translation.tolist(), effector

    def distance(self, q: NDArray[np.float64], target: Sequence[float]) -> float:
        """f_Obj at ``q``: effector-to-target distance [m]."""
        model, data = self._model, self._data
        _forward_kinematics(model, data, q)
        return _dist(_frame_placement(model, data, self._frame).translation.tolist(), target)
