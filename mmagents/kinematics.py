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

from mmagents.robot import Robot
from mmagents.state import State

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
        self._neutral = pin.neutral(robot.model)
        joints = robot.joints
        self._plain = [i for i, j in enumerate(joints) if j.kind != "continuous"]
        self._plain_q = np.array([joints[i].idx_q for i in self._plain], dtype=int)
        self._round = [i for i, j in enumerate(joints) if j.kind == "continuous"]
        self._round_q = np.array([joints[i].idx_q for i in self._round], dtype=int)
        self._base_q = robot.base.idx_q if robot.base is not None else None

    def q(self, state: State) -> NDArray[np.float64]:
        """A fresh configuration vector for ``state``, shape (nq,)."""
        q = self._neutral.copy()
        values = state.joints
        if self._plain:
            q[self._plain_q] = [values[i] for i in self._plain]
        if self._round:
            angles = np.array([values[i] for i in self._round])
            q[self._round_q] = np.cos(angles)
            q[self._round_q + 1] = np.sin(angles)
        if self._base_q is not None and state.base is not None:
            set_base(q, self._base_q, state.base)
        return q

    def effector(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """End-effector position [m] at configuration ``q``, shape (3,)."""
        pin.forwardKinematics(self._model, self._data, q)
        return pin.updateFramePlacement(self._model, self._data, self._frame).translation

    def distance(self, q: NDArray[np.float64], target: Sequence[float]) -> float:
        """f_Obj at ``q``: effector-to-target distance [m]."""
        model, data = self._model, self._data
        _forward_kinematics(model, data, q)
        return _dist(_frame_placement(model, data, self._frame).translation.tolist(), target)


def set_base(q: NDArray[np.float64], idx_q: int, base: tuple[float, float, float]) -> None:
    """Write a base (x [m], y [m], theta [rad]) into a planar joint's four coordinates of q."""
    x, y, theta = base
    q[idx_q] = x
    q[idx_q + 1] = y
    q[idx_q + 2] = math.cos(theta)
    q[idx_q + 3] = math.sin(theta)


def set_joint(q: NDArray[np.float64], idx_q: int, continuous: bool, value: float) -> None:
    """Write one joint value [rad or m] into q (cos and sin for a continuous joint)."""
    if continuous:
        q[idx_q] = math.cos(value)
        q[idx_q + 1] = math.sin(value)
    else:
        q[idx_q] = value
