"""Joints and state: what mmagents knows of each joint of a Pinocchio model, and the State.

A :class:`State` is where the robot is (base situation and joint values, in SI); the
joint records say, for each joint of the model, its kind, place in q and limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
import pinocchio as pin

JointKind = Literal["revolute", "continuous", "prismatic"]


@dataclass(frozen=True)
class JointInfo:
    """An actuated one-dof joint.

    Attributes:
        name: the joint's URDF name.
        kind: revolute, continuous or prismatic.
        joint_id: the joint's index in the Pinocchio model.
        idx_q: where its coordinate starts in the configuration vector q.
        idx_v: its column in velocity space (of a Jacobian).
        lower: lower limit [rad] or [m]; -inf for a continuous joint.
        upper: upper limit [rad] or [m]; +inf for a continuous joint.
        axis: unit vector in the joint's own frame: its rotation axis, or for a prismatic
            joint the direction it slides.
    """

    name: str
    kind: JointKind
    joint_id: int
    idx_q: int
    idx_v: int
    lower: float
    upper: float
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)

    @property
    def unit(self) -> str:
        """The joint's unit at the edges: deg, or mm for a prismatic joint."""
        return "mm" if self.kind == "prismatic" else "deg"

    def within_limits(self, value: float) -> bool:
        """Whether ``value`` [rad or m] lies within the joint's limits."""
        return self.lower <= value <= self.upper


@dataclass(frozen=True)
class BaseInfo:
    """The planar joint that carries a mobile base.

    Attributes:
        name: the joint's name in the model ("root_joint" when mmagents added it).
        joint_id: the joint's index in the Pinocchio model.
        idx_q: where (x, y, cos theta, sin theta) start in q.
        idx_v: where its velocity columns start: driving along its heading, sliding
            sideways (never used: a differential drive cannot), turning.
        added: True when mmagents put this base under a fixed-base robot.
    """

    name: str
    joint_id: int
    idx_q: int
    idx_v: int
    added: bool


class State(NamedTuple):
    """Where the robot is: immutable, so it can travel in messages.

    Attributes:
        base: the mobile base (x [m], y [m], theta [rad]) on the floor, or None for a robot
            without a planar base.
        joints: one value per actuated joint, in the robot's joint order: [rad] for revolute
            and continuous joints, [m] for prismatic ones.
    """

    base: tuple[float, float, float] | None
    joints: tuple[float, ...]

    def with_joint(self, index: int, value: float) -> State:
        """This state with joint ``index`` (0-based) set to ``value`` [rad or m]."""
        joints = self.joints
        # Concatenation: faster here than unpacking into a new tuple.
        return _unchecked(State, (self.base, joints[:index] + (value,) + joints[index + 1 :]))  # noqa: RUF005

    def with_base(self, base: tuple[float, float, float]) -> State:
        """This state with the base moved to ``base`` (x [m], y [m], theta [rad])."""
        return State(base, self.joints)


#: Makes a State from (base, joints), unchecked: ``tuple.__new__`` skips the generated
#: ``__new__`` (its keywords, defaults and count of fields), 105 ns against 225 ns by calling
#: the class (timeit, CPython 3.11); agents make one per proposal, thousands a second. As
#: ``mmagents.agents.protocol.unchecked``, which this layer cannot import.
_unchecked = tuple.__new__


@dataclass(frozen=True)
class PassiveJoint:
    """A joint of the model that no agent drives; it stays at its neutral value.

    Attributes:
        name: the joint's name.
        reason: why it is not driven (its type, or "mimic").
    """

    name: str
    reason: str


def joint_kind(joint: pin.JointModel) -> str:
    """Classify a Pinocchio joint model: revolute, continuous, prismatic, planar or other."""
    short = joint.shortname()
    if short == "JointModelPlanar":
        return "planar"
    if short.startswith(("JointModelRUB", "JointModelRevoluteUnbounded")):
        return "continuous"
    if short.startswith(("JointModelRevolute", "JointModelR")) and joint.nq == 1:
        return "revolute"
    if short.startswith(("JointModelPrismatic", "JointModelP")) and joint.nq == 1:
        return "prismatic"
    return short.removeprefix("JointModel").lower()


def joint_info(model: pin.Model, data: pin.Data, joint_id: int, kind: JointKind) -> JointInfo:
    """Build the JointInfo of joint ``joint_id`` of ``model``.

    ``data`` holds a forward-kinematics pass of ``model`` (any configuration): the joint's
    axis is read from its motion subspace there.
    """
    joint = model.joints[joint_id]
    if kind == "continuous":
        lower, upper = -math.inf, math.inf
    else:
        lower = float(model.lowerPositionLimit[joint.idx_q])
        upper = float(model.upperPositionLimit[joint.idx_q])
    return JointInfo(
        name=str(model.names[joint_id]),
        kind=kind,
        joint_id=joint_id,
        idx_q=int(joint.idx_q),
        idx_v=int(joint.idx_v),
        lower=lower,
        upper=upper,
        axis=_axis(data, joint_id, kind),
    )


def _axis(data: pin.Data, joint_id: int, kind: JointKind) -> tuple[float, float, float]:
    """The joint's axis in its own frame, read from its motion subspace."""
    motion = np.ravel(data.joints[joint_id].S)
    vector = motion[:3] if kind == "prismatic" else motion[3:]
    x, y, z = (vector / np.linalg.norm(vector)).tolist()
    return x, y, z
