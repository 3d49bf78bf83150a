"""A robot loaded from URDF: its Pinocchio model, actuated joints, base and end-effector."""

from __future__ import annotations

import functools
import math
import operator
import os
import threading
import weakref
from collections.abc import Callable, Hashable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar, cast

import numpy as np
import pinocchio as pin

from mmagents.foundation.errors import FrameNotFound, InvalidInput, RobotNotFound, UrdfError
from mmagents.foundation.units import (
    MAX_ANGLE_DEG,
    MAX_LENGTH_MM,
    MM_PER_M,
    base_to_si,
    check_bounds,
    joint_from_si,
    joint_to_si,
    m_to_mm,
    mm_to_m,
)
from mmagents.robot.frames import default_ee_frame
from mmagents.robot.joints import (
    BaseInfo,
    JointInfo,
    JointKind,
    PassiveJoint,
    State,
    joint_info,
    joint_kind,
)
from mmagents.robot.kinematics import StateMap, effector_position
from mmagents.robot.source import RobotSpec
from mmagents.robot.urdf import UrdfDescription, build_model, read_urdf
from mmagents.robots import bundled_names, bundled_path

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

#: How many built things a Robot's cache holds (:meth:`Robot.cached`).
CACHED = 4
T = TypeVar("T")


class Robot:
    """A robot description with the kinematic facts the agents need.

    Build one with :meth:`Robot.load` (a bundled name or a path) or :meth:`Robot.from_urdf`.
    """

    def __init__(
        self,
        name: str,
        model: pin.Model,
        urdf_path: Path,
        ee_frame: str | None = None,
        mimic_joints: Sequence[str] = (),
        base_added: bool = False,
        urdf_xml: str = "",
    ) -> None:
        self.name = name
        self.model = model
        self.urdf_path = urdf_path
        self.urdf_xml = urdf_xml
        self.base: BaseInfo | None = None
        joints: list[JointInfo] = []
        passive: list[PassiveJoint] = []
        self._neutral = pin.neutral(model)
        self._data = model.createData()
        pin.forwardKinematics(model, self._data, self._neutral)  # for the joints' axes
        for joint_id in range(1, model.njoints):
            joint_name = str(model.names[joint_id])
            kind = joint_kind(model.joints[joint_id])
            if joint_name in mimic_joints:
                passive.append(PassiveJoint(joint_name, "mimic"))
            elif kind == "planar" and self.base is None and model.parents[joint_id] == 0:
                joint = model.joints[joint_id]
                self.base = BaseInfo(
                    joint_name, joint_id, int(joint.idx_q), int(joint.idx_v), added=base_added
                )
            elif kind in ("revolute", "continuous", "prismatic"):
                joints.append(joint_info(model, self._data, joint_id, cast(JointKind, kind)))
            else:
                passive.append(PassiveJoint(joint_name, kind))
        self.joints: tuple[JointInfo, ...] = tuple(joints)
        self.passive_joints: tuple[PassiveJoint, ...] = tuple(passive)
        self.ee_frame = ee_frame if ee_frame is not None else default_ee_frame(model, name)
        if not model.existFrame(self.ee_frame):
            raise FrameNotFound(self.ee_frame, name, self.frame_names)
        self.ee_frame_id = int(model.getFrameId(self.ee_frame))
        self.state_map = StateMap(self.joints, self.base, self._neutral)
        support = set(model.supports[model.frames[self.ee_frame_id].parentJoint])
        self._chain = tuple(j for j in self.joints if j.joint_id in support)
        self._cache: dict[Hashable, object] = {}
        self._per_thread: weakref.WeakKeyDictionary[threading.Thread, dict[Hashable, object]]
        self._per_thread = weakref.WeakKeyDictionary()

    # --- construction -------------------------------------------------------------

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        mobile_base: bool = False,
        ee_frame: str | None = None,
        name: str | None = None,
    ) -> Robot:
        """Load a URDF file, validated first, into a Pinocchio model.

        Args:
            path: the URDF file.
            mobile_base: put a planar base (x, y, theta on the floor) under the robot's root.
            ee_frame: the end-effector frame; default the arm's tool-like frame
                (``mmagents.robot.frames.default_ee_frame``).
            name: a display name; default the URDF's robot name.

        Raises:
            UrdfError: the file is missing or malformed, or the robot already has a planar
                base and ``mobile_base`` asks for another.
            FrameNotFound: ``ee_frame`` is not a frame of the robot.
            AmbiguousFrame: no ``ee_frame`` is given and several are equally plausible.
            InvalidInput: an argument of the wrong type (naming it).
        """
        _check_arguments(path, mobile_base, ee_frame, name)
        return cls._build(read_urdf(path), mobile_base, ee_frame, name)

    @classmethod
    def _build(
        cls,
        description: UrdfDescription,
        mobile_base: bool,
        ee_frame: str | None,
        name: str | None,
    ) -> Robot:
        """The Robot of a checked URDF (see :meth:`from_urdf`)."""
        path = description.path
        model = build_model(description, mobile_base)  # urdfdom's C++ lines kept quiet
        robot = cls(
            name or description.name,
            model,
            Path(path),
            ee_frame=ee_frame,
            mimic_joints=description.mimic_joints,
            base_added=mobile_base,
            urdf_xml=description.xml,
        )
        planar = [j for j in range(2, model.njoints) if joint_kind(model.joints[j]) == "planar"]
        if mobile_base and planar:
            raise UrdfError(
                str(path),
                f"it already has a planar base joint {model.names[planar[0]]!r}; "
                "load it without mobile_base",
            )
        return robot

    @classmethod
    def load(
        cls, robot: str | Path, *, mobile_base: bool = False, ee_frame: str | None = None
    ) -> Robot:
        """Load a bundled robot by name (e.g. ``"robuter_ulm"``) or any URDF file by path.

        Raises:
            RobotNotFound: ``robot`` is neither a bundled name nor an existing file.
            InvalidInput: an argument of the wrong type (naming it).
        """
        _check_arguments(robot, mobile_base, ee_frame, None, "robot")
        bundled = bundled_path(str(robot))
        if bundled is not None:  # ours, known valid: no yourdfpy validation needed
            description = read_urdf(bundled, validate=False)
            return cls._build(description, mobile_base, ee_frame, str(robot))
        if not _is_file(robot):
            raise RobotNotFound(str(robot), bundled_names())
        return cls.from_urdf(robot, mobile_base=mobile_base, ee_frame=ee_frame)

    # --- what the robot is ----------------------------------------------------------

    @functools.cached_property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the actuated joints, in order."""
        return tuple(j.name for j in self.joints)

    @functools.cached_property
    def _joint_kinds(self) -> tuple[str, ...]:
        return tuple(j.kind for j in self.joints)

    @functools.cached_property
    def _paper_factors(self) -> tuple[float, ...]:
        """Each joint's factor from SI to paper units: ``joint_from_si`` is ``value * factor``.

        (``math.degrees(x)`` is ``x * (180 / pi)`` in CPython, to the bit.)
        """
        return tuple(
            MM_PER_M if kind == "prismatic" else 180.0 / math.pi for kind in self._joint_kinds
        )

    @functools.cached_property
    def joint_units(self) -> tuple[str, ...]:
        """Each actuated joint's paper unit, in order: "deg", or "mm" if prismatic."""
        return tuple(j.unit for j in self.joints)

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Names of every frame of the model."""
        return tuple(str(f.name) for f in self.model.frames)

    @property
    def chain_joints(self) -> tuple[JointInfo, ...]:
        """The actuated joints between the root and the end-effector frame."""
        return self._chain

    def cached(self, key: Hashable, build: Callable[[], T]) -> T:
        """What ``build`` makes of this robot, from a cache kept with it: made once per ``key``.

        For what is slow to build and the same for every solve (a scene's collision
        checks, :class:`~mmagents.scene.collisions.World`); the cache holds the last
        ``CACHED``.
        """
        cache = self._cache
        if key not in cache:
            cache[key] = build()
            if len(cache) > CACHED:
                del cache[next(iter(cache))]
        return cast(T, cache[key])

    def cached_per_thread(self, key: Hashable, build: Callable[[], T]) -> T:
        """What ``build`` makes of this robot for the calling thread, made once per thread.

        For what one thread uses at a time (a DKM evaluator's data buffer:
        ``mmagents.robot.kinematics.Kinematics.of_thread``). The cache is kept with the
        robot, so that it goes with it (a cache outside the robot whose values refer to it
        would keep it alive for ever), and a thread's part is forgotten when the thread ends.
        """
        thread = threading.current_thread()
        cache = self._per_thread.get(thread)
        if cache is None:
            cache = self._per_thread[thread] = {}
        if key not in cache:
            cache[key] = build()
        return cast(T, cache[key])

    # --- configurations -------------------------------------------------------------

    def neutral_state(self) -> State:
        """The default start: each joint at zero, or mid-limit where zero is outside its limits.

        The base (if any) is at the origin, heading +x. (A State is immutable: the same one
        is given each time.)
        """
        return self._neutral_state

    @functools.cached_property
    def _neutral_state(self) -> State:
        joints = tuple(
            0.0 if j.within_limits(0.0) else (j.lower + j.upper) / 2 for j in self.joints
        )
        return State(base=(0.0, 0.0, 0.0) if self.base else None, joints=joints)

    @property
    def mid_limit_joints(self) -> tuple[str, ...]:
        """The joints the default start puts mid-limit, as zero lies outside their limits."""
        return tuple(j.name for j in self.joints if not j.within_limits(0.0))

    def state(self, configuration: ArrayLike | None = None, base: ArrayLike | None = None) -> State:
        """A State from paper units: joints [deg] or [mm], base (x, y [mm], theta [deg]).

        ``configuration`` holds one value per actuated joint, or one per joint of the
        effector chain alone (:attr:`chain_joints`; the others then stay at their default,
        :meth:`neutral_state`). A joint value within 1e-9 [rad or m] of a limit (the
        round-off of a unit conversion) is snapped onto it.

        Raises:
            InvalidInput: a value is not finite or outside its joint's limits, the
                configuration has the wrong length, or a base is given to a robot without one.
        """
        neutral = self.neutral_state()
        if configuration is None and base is None:
            return neutral  # the same State each time (its q, weight and heights kept by it)
        joints = neutral.joints
        if configuration is not None:
            values = finite_vector("configuration", configuration)
            joints = self._joint_values(values, neutral.joints)
        base_si = neutral.base
        if base is not None:
            if self.base is None:
                raise InvalidInput("base", base, f"no base: {self.name} has no planar base joint")
            values = finite_vector("base", base)
            if values.shape != (3,):
                raise InvalidInput("base", values.tolist(), "3 values: x [mm], y [mm], theta [deg]")
            x, y, theta = base_to_si(values)
            base_si = (float(x), float(y), float(theta))
        return State(base=base_si, joints=joints)

    def _joint_values(
        self, values: NDArray[np.float64], default: tuple[float, ...]
    ) -> tuple[float, ...]:
        """Every joint's value [rad or m] from all of them, or the chain's alone, in paper units."""
        chain = self.chain_joints
        if values.shape == (len(self.joints),):
            given = dict(zip(self.joints, values.tolist(), strict=True))
        elif values.shape == (len(chain),):
            given = dict(zip(chain, values.tolist(), strict=True))
        else:
            listing = ", ".join(f"{j.name} [{j.unit}]" for j in self.joints)
            expected = f"{len(self.joints)} values, one per actuated joint ({listing})"
            if len(chain) != len(self.joints):
                chain_listing = ", ".join(j.name for j in chain)
                expected += (
                    f", or {len(chain)}, one per joint of the effector chain ({chain_listing})"
                )
            raise InvalidInput("configuration", values.tolist(), expected)
        return tuple(
            _within_limits(j, joint_to_si(j.kind, given[j]), given[j]) if j in given else value
            for j, value in zip(self.joints, default, strict=True)
        )

    def check_state(self, state: State, field: str = "start") -> None:
        """Refuse a State that is not this robot's.

        Its State has one value per actuated joint, each finite and within its limits, and a
        base exactly when the robot has one. :meth:`state` makes only such States; one made
        by hand in SI (a :class:`~mmagents.SolveSpec`'s start) is checked here before it is
        solved.

        Raises:
            InvalidInput: naming ``field``, and what is wrong.
        """
        if len(state.joints) != len(self.joints):
            raise InvalidInput(
                field, state, f"a State of {len(self.joints)} joint values ({self.name}'s joints)"
            )
        if (state.base is None) != (self.base is None):
            expected = "a base (x, y, theta)" if self.base is not None else "no base"
            raise InvalidInput(field, state, f"a State with {expected}, as {self.name} has")
        if state.base is not None and not all(math.isfinite(v) for v in state.base):
            raise InvalidInput(field, state, "a base of finite numbers [m, m, rad]")
        for joint, value in zip(self.joints, state.joints, strict=True):
            if not (math.isfinite(value) and joint.within_limits(value)):
                raise InvalidInput(
                    field,
                    state,
                    f"{joint.name} within its limits [{joint.lower:g}, {joint.upper:g}] "
                    f"[{'m' if joint.kind == 'prismatic' else 'rad'}]",
                )

    def state_from_q(self, q: ArrayLike) -> State:
        """The State of a Pinocchio configuration vector q, shape (nq,)."""
        return self.state_map.state(q)

    def configuration_deg(self, state: State) -> tuple[float, ...]:
        """The state's joint values in paper units: [deg], or [mm] for prismatic joints."""
        if len(state.joints) != len(self.joints):
            raise ValueError(f"{len(state.joints)} joint values for {len(self.joints)} joints")
        return tuple(map(operator.mul, state.joints, self._paper_factors))

    def base_paper(self, state: State) -> tuple[float, float, float] | None:
        """The state's base as (x [mm], y [mm], theta [deg]), or None without a base."""
        if state.base is None:
            return None
        x, y, theta = state.base  # as base_from_si converts it, without an array
        return (float(x) * MM_PER_M, float(y) * MM_PER_M, math.degrees(theta))

    def q(self, state: State) -> NDArray[np.float64]:
        """The Pinocchio configuration vector of a state, shape (nq,)."""
        return self.state_map.q(state)

    # --- the direct kinematic model ---------------------------------------------------

    def effector(self, state: State, data: pin.Data | None = None) -> NDArray[np.float64]:
        """World position of the end-effector frame [m], shape (3,).

        Args:
            state: where the robot is.
            data: a Pinocchio data buffer to compute in; default the robot's own for this
                thread.
        """
        if data is None:  # this thread's own: solves may run on several threads
            data = self.cached_per_thread("effector data", self.model.createData)
        return effector_position(self.model, data, self.ee_frame_id, self.q(state)).copy()

    def dkm(
        self, base: ArrayLike | None = None, configuration: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """The paper's ``Effector = DKM(Base, Configuration)``, in paper units.

        Args:
            base: (x [mm], y [mm], theta [deg]); default the origin.
            configuration: one value per actuated joint, [deg] (or [mm] if prismatic);
                default zero.

        Returns:
            The end-effector position (x, y, z) [mm].  # (3,)
        """
        return m_to_mm(self.effector(self.state(configuration, base)))

    def f_obj(
        self,
        target: ArrayLike,
        base: ArrayLike | None = None,
        configuration: ArrayLike | None = None,
    ) -> float:
        """The paper's objective (its equation 3): effector-to-target distance [mm].

        Args:
            target: (x, y, z) [mm].
            base: (x [mm], y [mm], theta [deg]); default the origin.
            configuration: joint values [deg] (or [mm]); default zero.
        """
        target_m = mm_to_m(finite_vector("target", target, size=3))
        distance_m = np.linalg.norm(self.effector(self.state(configuration, base)) - target_m)
        return float(m_to_mm(distance_m))

    @property
    def spec(self) -> RobotSpec:
        """Where this robot came from, as a value that loads it again in any process."""
        added = self.base is not None and self.base.added
        return RobotSpec(str(self.urdf_path), added, self.ee_frame, self.name)

    def __reduce__(self) -> tuple[object, tuple[RobotSpec]]:
        """Pickled as where it came from (:attr:`spec`): it is loaded again on the other side.

        So a Robot can go to worker processes (:func:`mmagents.solve_many`), which find the
        same URDF file on this machine.
        """
        if not self.urdf_xml:
            raise TypeError(f"{self!r} was not loaded from a URDF file: it cannot be pickled")
        return (RobotSpec.load, (self.spec,))

    def __repr__(self) -> str:
        base = f", base={self.base.name!r}" if self.base else ""
        return f"Robot({self.name!r}, joints={len(self.joints)}{base}, ee_frame={self.ee_frame!r})"


def _check_arguments(
    path: object, mobile_base: object, ee_frame: object, name: object, field: str = "path"
) -> None:
    """Refuse arguments of the wrong type before any is used, naming the argument.

    Raises:
        InvalidInput: ``path`` is not a str or a path (None, a number, bytes), or
            ``mobile_base``, ``ee_frame`` or ``name`` is not of its type.
    """
    if not isinstance(path, str | os.PathLike) or isinstance(path, bytes):
        expected = "a bundled robot's name or a URDF file's path"
        if field == "path":
            expected = "a URDF file's path (a str or a pathlib.Path; Robot.load takes names)"
        raise InvalidInput(field, path, expected)
    if not isinstance(mobile_base, bool):
        raise InvalidInput("mobile_base", mobile_base, "True or False")
    if ee_frame is not None and not isinstance(ee_frame, str):
        raise InvalidInput("ee_frame", ee_frame, "a frame's name (a str), or None")
    if name is not None and not isinstance(name, str):
        raise InvalidInput("name", name, "a display name (a str), or None")


def _is_file(path: str | Path) -> bool:
    """Whether ``path`` names a file; False for any path the system refuses (too long)."""
    try:
        return Path(path).is_file()
    except OSError:
        return False


#: How far past a joint limit a value may lie and be snapped onto it [rad or m].
LIMIT_TOLERANCE = 1e-9


def _within_limits(joint: JointInfo, value: float, given: float) -> float:
    if joint.lower - LIMIT_TOLERANCE <= value <= joint.upper + LIMIT_TOLERANCE:
        return min(max(value, joint.lower), joint.upper)
    lower, upper = (joint_from_si(joint.kind, v) for v in (joint.lower, joint.upper))
    raise InvalidInput(
        f"configuration value for {joint.name}",
        given,
        f"within its limits [{lower:g}, {upper:g}] {joint.unit}",
        field="configuration",
    )


#: Largest magnitude accepted for a target or base coordinate [mm]: 1,000 km.
MAX_COORDINATE_MM = MAX_LENGTH_MM


def finite_vector(what: str, values: ArrayLike, size: int | None = None) -> NDArray[np.float64]:
    """``values`` as a flat float vector, checked finite and, if ``size`` is given, of that length.

    Raises:
        InvalidInput: naming ``what``, for non-numbers, a wrong length, NaN or inf.
    """
    numbers = f"a sequence of {size} numbers" if size else "a sequence of numbers"
    if values is None or isinstance(values, str | bytes | int | float | dict):
        raise InvalidInput(what, values, numbers)
    items = values
    if isinstance(values, np.ndarray) and values.ndim == 1 and values.dtype.kind == "f":
        items = values.tolist()
    if (
        isinstance(items, tuple | list)
        and (size is None or len(items) == size)
        and all((type(v) is float or type(v) is int) and abs(v) <= MAX_ANGLE_DEG for v in items)
    ):  # the common case (finite, within every bound, as NaN compares False), without NumPy
        return np.array(items, dtype=float)
    try:
        vector = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInput(what, values, numbers) from None
    if size is not None and vector.shape != (size,):
        raise InvalidInput(what, vector.tolist(), f"{size} values")
    if not np.all(np.isfinite(vector)):
        raise InvalidInput(what, vector.tolist(), "finite numbers (no NaN or inf)")
    check_bounds(what, vector)  # a target's, a base's, a configuration's units
    return vector
