"""The one State <-> q mapping and the one forward-kinematics routine (the paper's DKM).

:class:`StateMap` turns a :class:`~mmagents.robot.joints.State` into Pinocchio's
configuration vector q and back; :func:`effector_position` runs forward kinematics to the
end-effector frame. Everything else calls these. :class:`Kinematics` is one agent's DKM
evaluator, with its own Pinocchio data buffer, so no two agents share mutable state; its
:meth:`Kinematics.snapshot` is one DKM pass that also gives how the effector moves with each
joint (a :class:`Snapshot`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from mmagents.robot.joints import BaseInfo, JointInfo, State
from mmagents.robot.rotations import Aim, Alignment, align

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from mmagents.robot.robot import Robot

_forward_kinematics = pin.forwardKinematics
_frame_placement = pin.updateFramePlacement
_frame_jacobian = pin.computeFrameJacobian
_WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED
_dist = math.dist


class Snapshot(NamedTuple):
    """One DKM pass at a configuration: where the effector is and how each joint moves it.

    Read-only, so agents may share one: each still draws its own conclusions from it.

    Attributes:
        effector: the end-effector's world position (x, y, z) [m].
        columns: for each velocity coordinate of the model, the effector's velocity
            (linear [m per rad or m], then angular [rad per rad or m]) in world axes: the
            columns of its LOCAL_WORLD_ALIGNED frame Jacobian. For a revolute joint that is
            (a x r, a), a its axis and r the lever from the axis to the effector; for a
            prismatic joint (a, 0).
        alignment: for a pose target, the effector's rotation against the target's
            (:class:`~mmagents.robot.rotations.Alignment`); None for a position target.
    """

    effector: list[float]
    columns: list[list[float]]
    alignment: Alignment | None = None

    def cost(self, target: Sequence[float]) -> float:
        """f_Obj here: the distance to ``target`` [m], or with an alignment the pose cost."""
        distance = _dist(self.effector, target)
        if self.alignment is None:
            return distance
        return math.sqrt(distance * distance + self.alignment.term)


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


class StateMap:
    """Where each value of a :class:`~mmagents.robot.joints.State` sits in Pinocchio's q (nq,).

    Args:
        joints: the actuated joints, in the State's order.
        base: the planar base joint, or None.
        neutral: q for the joints the State does not hold (Pinocchio's neutral).
    """

    def __init__(
        self, joints: Sequence[JointInfo], base: BaseInfo | None, neutral: NDArray[np.float64]
    ) -> None:
        self.joints = tuple(joints)
        self.base = base
        self.neutral = neutral
        # Plain joints take one coordinate of q, continuous ones two (cos, sin).
        self._plain = [i for i, j in enumerate(self.joints) if j.kind != "continuous"]
        self._plain_q = np.array([self.joints[i].idx_q for i in self._plain], dtype=int)
        self._round = [i for i, j in enumerate(self.joints) if j.kind == "continuous"]
        self._round_q = np.array([self.joints[i].idx_q for i in self._round], dtype=int)

    def q(self, state: State) -> NDArray[np.float64]:
        """A fresh configuration vector for ``state``, shape (nq,)."""
        q = self.neutral.copy()
        values = state.joints
        if self._plain:
            q[self._plain_q] = [values[i] for i in self._plain]
        if self._round:
            angles = np.array([values[i] for i in self._round])
            q[self._round_q] = np.cos(angles)
            q[self._round_q + 1] = np.sin(angles)
        if self.base is not None and state.base is not None:
            set_base(q, self.base.idx_q, state.base)
        return q

    def state(self, q: ArrayLike) -> State:
        """The State of a configuration vector q, shape (nq,)."""
        q = np.asarray(q, dtype=float)
        joints = []
        for joint in self.joints:
            if joint.kind == "continuous":
                joints.append(math.atan2(q[joint.idx_q + 1], q[joint.idx_q]))
            else:
                joints.append(float(q[joint.idx_q]))
        base = None
        if self.base is not None:
            i = self.base.idx_q
            base = (float(q[i]), float(q[i + 1]), math.atan2(q[i + 3], q[i + 2]))
        return State(base, tuple(joints))


def effector_position(
    model: pin.Model, data: pin.Data, frame_id: int, q: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Forward kinematics: frame ``frame_id``'s world position [m] at q, shape (3,).

    The result is a view into ``data``: copy it to keep it past the next call.
    """
    _forward_kinematics(model, data, q)
    return _frame_placement(model, data, frame_id).translation


class Kinematics:
    """The DKM of one robot, for one agent.

    Its Pinocchio data buffer is made on first use: an agent that is always handed a
    shared :class:`Snapshot` never needs one.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self._model = robot.model
        self._frame = robot.ee_frame_id

    @classmethod
    def of_thread(cls, robot: Robot) -> Kinematics:
        """An evaluator for ``robot`` on this thread's data buffer, made once (~30 us).

        For a caller that uses it only while it runs, in one thread (the supervisor). The
        buffer is kept with the robot
        (:meth:`~mmagents.robot.robot.Robot.cached_per_thread`); it refers to nothing, so
        the robot is freed as soon as it is dropped, not at the next cycle collection.
        """
        kinematics = cls(robot)
        kinematics.__dict__["_data"] = robot.cached_per_thread("dkm data", robot.model.createData)
        return kinematics

    @functools.cached_property
    def _data(self) -> pin.Data:
        return self._model.createData()

    @functools.cached_property
    def _placement(self) -> pin.SE3:
        """The effector frame's placement in :attr:`_data`, kept up to date by Pinocchio."""
        return self._data.oMf[self._frame]

    def q(self, state: State) -> NDArray[np.float64]:
        """A fresh configuration vector for ``state``, shape (nq,)."""
        return self.robot.q(state)

    def effector(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """End-effector position [m] at configuration ``q``, shape (3,)."""
        return effector_position(self._model, self._data, self._frame, q)

    def snapshot(self, q: NDArray[np.float64], aim: Aim | None = None) -> Snapshot:
        """One DKM pass at ``q``: the effector's position and its Jacobian's columns.

        With an ``aim`` (a pose target's orientation), also the effector's alignment with it.
        """
        jacobian = _frame_jacobian(self._model, self._data, q, self._frame, _WORLD_ALIGNED)
        placement = self._placement
        if aim is None:
            return Snapshot(placement.translation.tolist(), jacobian.T.tolist())
        alignment = align(placement.rotation.reshape(-1).tolist(), aim)
        return Snapshot(placement.translation.tolist(), jacobian.T.tolist(), alignment)

    def placement(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The effector's position [m], shape (3,), and rotation, (3, 3), at ``q`` (fresh arrays).

        One DKM pass for both: the values of :meth:`effector` and :meth:`rotation`.
        """
        _forward_kinematics(self._model, self._data, q)
        placement = _frame_placement(self._model, self._data, self._frame)
        return placement.translation.copy(), np.array(placement.rotation)

    def rotation(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """The effector's rotation in the world at ``q``, shape (3, 3) (a fresh array)."""
        _forward_kinematics(self._model, self._data, q)
        return np.array(_frame_placement(self._model, self._data, self._frame).rotation)

    def distance(self, q: NDArray[np.float64], target: Sequence[float]) -> float:
        """f_Obj at ``q``: effector-to-target distance [m]."""
        return _dist(effector_position(self._model, self._data, self._frame, q).tolist(), target)
