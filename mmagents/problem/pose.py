"""An orientation for a pose target, and how far a rotation is from it.

:class:`Orientation` is one small frozen value that a :class:`~mmagents.SolveSpec` holds:
the target's rotation matrix in the world frame, made from URDF's roll, pitch and yaw
[deg] (R = Rz(yaw) Ry(pitch) Rx(roll), as ``pinocchio.rpy.rpyToMatrix``), a unit
quaternion (w, x, y, z) or a 3x3 rotation matrix. The error of a rotation R is the
geodesic angle ``|log(R_target^T R)|`` [rad] (:func:`angle_between`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import pinocchio as pin

from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.units import MAX_ANGLE_DEG
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.rotations import Matrix9, angle_between, rpy_deg

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from mmagents.robot.joints import State
    from mmagents.robot.robot import Robot

#: How far from orthonormal (max |R^T R - I|) a given matrix may be: one printed to 7
#: digits still passes; anything further is not a rotation.
ROTATION_TOLERANCE = 1e-6
#: How far from orthonormal a matrix may be and be kept as given: a rotation to rounding (a
#: forward kinematics', a quaternion's); one further off is replaced by its nearest rotation.
ORTHONORMAL_TO_ROUNDING = 1e-14
#: A quaternion shorter than this has no direction to normalise.
MIN_QUATERNION_NORM = 1e-9

_FORMS = (
    "roll, pitch, yaw [deg] (3 numbers), a quaternion w, x, y, z (4 numbers) or a 3x3 "
    "rotation matrix"
)


@dataclass(frozen=True)
class Orientation:
    """A target orientation: a rotation of the world frame, checked on construction.

    Make one with :meth:`of` (any of the three forms), :meth:`from_rpy`,
    :meth:`from_quaternion` or :meth:`from_matrix`.

    Attributes:
        matrix: the rotation matrix, row by row; orthonormal with determinant +1.
    """

    matrix: Matrix9

    def __post_init__(self) -> None:
        object.__setattr__(self, "matrix", _checked_matrix(self.matrix))

    @classmethod
    def of(cls, value: Orientation | ArrayLike) -> Orientation:
        """An orientation from any of its forms: told apart by their shapes.

        Args:
            value: an Orientation; (roll, pitch, yaw) [deg]; a quaternion (w, x, y, z); a 3x3
                rotation matrix.

        Raises:
            InvalidInput: naming ``orientation`` and the valid forms.
        """
        if isinstance(value, Orientation):
            return value
        if (
            cls is Orientation
            and type(value) is np.ndarray
            and value.dtype == np.float64
            and value.shape in ((3, 3), (9,))
        ):  # the common case (a forward kinematics' rotation), checked without array passes
            values = value.reshape(-1).tolist()
            if all(map(math.isfinite, values)):
                return cls._of_rows(_rows_checked(values))
        array = _numbers(value)
        if array.shape == (3,):
            return cls.from_rpy(array)
        if array.shape == (4,):
            return cls.from_quaternion(array)
        if array.shape in ((3, 3), (9,)):
            if cls is not Orientation:  # a subclass's own construction runs
                return cls(array)  # type: ignore[arg-type]  # checked, as a tuple, on construction
            return cls._of_rows(_rotation_rows(array))
        raise InvalidInput("orientation", value, _FORMS)

    @classmethod
    def _of_rows(cls, matrix: Matrix9) -> Orientation:
        """One of a rotation's rows checked already (:func:`_rotation_rows`), not again."""
        made = object.__new__(cls)
        object.__setattr__(made, "matrix", matrix)
        return made

    @classmethod
    def from_rpy(cls, rpy_deg: ArrayLike) -> Orientation:
        """From roll, pitch, yaw [deg]: R = Rz(yaw) Ry(pitch) Rx(roll) (URDF's rpy)."""
        array = _numbers(rpy_deg, "roll, pitch, yaw [deg]")
        if array.shape != (3,):
            raise InvalidInput("orientation", rpy_deg, "roll, pitch, yaw [deg] (3 numbers)")
        if np.any(np.abs(array) > MAX_ANGLE_DEG):
            raise InvalidInput(
                "orientation",
                array.tolist(),
                f"roll, pitch, yaw within +-{MAX_ANGLE_DEG:g} [deg]",
            )
        rotation = pin.rpy.rpyToMatrix(*np.radians(array).tolist())
        return cls(tuple(rotation.reshape(-1).tolist()))

    @classmethod
    def from_quaternion(cls, wxyz: ArrayLike) -> Orientation:
        """From a quaternion (w, x, y, z), normalised (as Eigen's ``normalized()``)."""
        array = _numbers(wxyz, "a quaternion w, x, y, z (4 numbers)")
        # Scaled by its largest component first, so a huge one (1e308) cannot overflow.
        scale = float(np.abs(array).max()) if array.shape == (4,) else 0.0
        unit = array / scale if scale > 0.0 else array
        norm = scale * float(np.linalg.norm(unit))
        if array.shape != (4,) or norm < MIN_QUATERNION_NORM:
            raise InvalidInput(
                "orientation", array.tolist(), "a nonzero quaternion w, x, y, z (4 numbers)"
            )
        w, x, y, z = (unit / np.linalg.norm(unit)).tolist()
        rotation = pin.Quaternion(w, x, y, z).toRotationMatrix()
        return cls(tuple(rotation.reshape(-1).tolist()))

    @classmethod
    def from_matrix(cls, matrix: ArrayLike) -> Orientation:
        """From a 3x3 rotation matrix (orthonormal, determinant +1)."""
        array = _numbers(matrix, "a 3x3 rotation matrix")
        if array.shape != (3, 3):
            raise InvalidInput("orientation", array.tolist(), "a 3x3 rotation matrix")
        return cls(array)  # type: ignore[arg-type]  # checked, as a tuple, on construction

    @property
    def rotation(self) -> NDArray[np.float64]:
        """The rotation matrix, shape (3, 3) (a fresh array)."""
        return np.array(self.matrix).reshape(3, 3)

    @property
    def rpy_deg(self) -> tuple[float, float, float]:
        """Roll, pitch, yaw [deg], as ``pinocchio.rpy.matrixToRpy`` gives them."""
        return rpy_deg(self.rotation)

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """The unit quaternion (w, x, y, z), w >= 0."""
        q = pin.Quaternion(self.rotation)
        sign = -1.0 if q.w < 0 else 1.0
        return (sign * q.w, sign * q.x, sign * q.y, sign * q.z)

    def angle_to(self, rotation: ArrayLike) -> float:
        """The geodesic angle [rad] from this orientation to ``rotation`` (3x3), in [0, pi]."""
        return angle_between(self.matrix, np.asarray(rotation, dtype=float).reshape(-1).tolist())

    def label(self) -> dict[str, Any]:
        """The orientation as JSON writes it: roll, pitch, yaw [deg] and the quaternion."""
        return {"rpy_deg": list(self.rpy_deg), "quaternion_wxyz": list(self.quaternion)}


def _numbers(value: object, expected: str = _FORMS) -> NDArray[np.float64]:
    """``value`` as a finite float array, or an error naming ``orientation``."""
    if value is None or isinstance(value, str | bytes | int | float | dict):
        raise InvalidInput("orientation", value, expected)
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput("orientation", value, expected) from None
    if not np.isfinite(array).all():
        raise InvalidInput("orientation", array.tolist(), "finite numbers (no NaN or inf)")
    return array


def _checked_matrix(matrix: object) -> Matrix9:
    """A rotation matrix, row by row, or an error naming ``orientation``.

    One orthonormal to rounding (within :data:`ORTHONORMAL_TO_ROUNDING`) is kept as given;
    one off by up to :data:`ROTATION_TOLERANCE` is replaced by its nearest rotation (SVD).
    The checks are plain arithmetic on the nine numbers: a solve may make thousands.
    """
    return _rotation_rows(_numbers(matrix, "a 3x3 rotation matrix"))


def _rotation_rows(array: NDArray[np.float64]) -> Matrix9:
    """:func:`_checked_matrix` of finite numbers (:func:`_numbers` made them)."""
    if array.size != 9:
        raise InvalidInput("orientation", array.tolist(), "a 3x3 rotation matrix")
    return _rows_checked(array.reshape(-1).tolist())


def _rows_checked(values: list[float]) -> Matrix9:
    """:func:`_rotation_rows` of nine finite floats, row by row."""
    a, b, c, d, e, f, g, h, i = values
    off = max(  # |R^T R - I|, entry by entry: each column's norm and the columns' products
        abs(a * a + d * d + g * g - 1.0),
        abs(b * b + e * e + h * h - 1.0),
        abs(c * c + f * f + i * i - 1.0),
        abs(a * b + d * e + g * h),
        abs(a * c + d * f + g * i),
        abs(b * c + e * f + h * i),
    )
    determinant = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if off > ROTATION_TOLERANCE or determinant < 0:
        raise InvalidInput(
            "orientation",
            np.array(values).reshape(3, 3).round(6).tolist(),
            "a rotation matrix (orthonormal rows, determinant +1)",
        )
    if off <= ORTHONORMAL_TO_ROUNDING:
        return tuple(values)  # type: ignore[return-value]
    u, _, vt = np.linalg.svd(np.array(values).reshape(3, 3))  # the nearest rotation, to rounding
    return tuple((u @ vt).reshape(-1).tolist())


#: The pose weight's bounds [m/rad]: a wrist whose levers are all ~0 (the effector on every
#: axis) still weighs a degree against a millimetre or more; none weighs it past half a metre.
MIN_WEIGHT, MAX_WEIGHT = 0.02, 0.5
#: How many starts' weights a thread keeps for its robot (a Solver's spec after spec has one).
WEIGHTS_KEPT = 64
#: How many of the chain's last revolute joints make its wrist.
WRIST_JOINTS = 3


def default_weight(robot: Robot, state: State) -> float:
    """The robot's own pose weight rho [m/rad]: how far its effector moves per radian at the wrist.

    The longest lever (the effector's distance from the axis) of the last
    :data:`WRIST_JOINTS` revolute joints of the effector chain at ``state``, within
    [:data:`MIN_WEIGHT`, :data:`MAX_WEIGHT`]. Turning the wrist by one radian moves the
    effector by up to rho, so weighing a radian of orientation error as rho metres of
    position error asks as much of the wrist for either. (Measured on UR5, UR10 and Panda,
    it needs fewer rounds than the levers' mean or fixed weights; see the README.)
    """
    weights: dict[State, float] = robot.cached_per_thread("pose weights", dict)
    if state in weights:
        return cast(float, weights[state])
    snapshot = Kinematics.of_thread(robot).snapshot(robot.q(state))
    levers = [
        math.hypot(*snapshot.columns[joint.idx_v][:3])
        for joint in robot.chain_joints
        if joint.kind != "prismatic"
    ][-WRIST_JOINTS:]
    weight = min(max(max(levers, default=MIN_WEIGHT), MIN_WEIGHT), MAX_WEIGHT)
    if len(weights) >= WEIGHTS_KEPT:
        weights.clear()
    weights[state] = weight
    return weight


__all__ = [
    "MIN_QUATERNION_NORM",
    "ORTHONORMAL_TO_ROUNDING",
    "ROTATION_TOLERANCE",
    "Orientation",
    "default_weight",
]
