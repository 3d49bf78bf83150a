"""The problem a solve is given, as one frozen value: SI inside, checked on construction.

:class:`SolveSpec` holds the problem and nothing else: the target, the start, a pose
target's orientation half (:class:`PoseTarget`) or none, the world to keep clear of
(:class:`~mmagents.scene.WorldSpec`) or none, and when to stop. How the agents go about it
(their footsteps and breakdown) is the :class:`~mmagents.Solver`'s.

:class:`SolveOptions` is every option of a problem in the user's units (mm, deg), with its
default: the one place each is declared. :meth:`SolveSpec.from_user_units` makes a spec of
a target, a start and options; :func:`~mmagents.solve` takes the options as keywords, the
CLI and the app as their fields (:mod:`mmagents.adapters.inputs`), a study file as its
keys. An error names the field at fault as data (:attr:`~mmagents.MMAgentsError.field`):
``target``, ``configuration``, ``base``, ``epsilon``, ``max_iterations``, ``restarts``,
``seed``, and for a pose target ``orientation``, ``epsilon_rot``, ``pose_weight`` and
``free_axis``; with a scene ``scene``, ``margin``, ``self_collision`` and ``srdf``.
"""

from __future__ import annotations

import dataclasses
import numbers
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.units import (
    MAX_ANGLE_DEG,
    bounded,
    deg_to_rad,
    length_to_si,
    point_to_si,
)
from mmagents.problem.pose import Orientation, default_weight
from mmagents.robot.joints import State
from mmagents.robot.robot import Robot, finite_vector
from mmagents.robot.rotations import FREE_AXES, Aim
from mmagents.scene.scene import DEFAULT_MARGIN_MM, Scene, WorldSpec, disabled_links

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

#: Default stopping threshold on f_Obj [mm].
DEFAULT_EPSILON_MM = 1.0
#: Default stopping threshold on a pose target's orientation error [deg].
DEFAULT_EPSILON_ROT_DEG = 1.0
#: Default cap on accepted moves.
DEFAULT_MAX_ITERATIONS = 20_000


def whole_number(name: str, value: object, minimum: int = 0, expected: str = "") -> int:
    """``value`` as an int if it is a whole number >= ``minimum`` (not a bool).

    Raises:
        InvalidInput: naming the field ``name``.
    """
    if type(value) is int and value >= minimum:  # the common case, before the ABC's check
        return value
    if (
        isinstance(value, bool | np.bool_)
        or not isinstance(value, numbers.Integral)
        or int(value) < minimum
    ):
        raise InvalidInput(name, value, expected or f"a whole number >= {minimum}")
    return int(value)


def positive(name: str, value: object, unit: str) -> float:
    """``value`` as a float if it is a finite number > 0 (not a bool), within its unit's bound.

    Lengths and angles are bounded as every one given is
    (:func:`mmagents.foundation.units.bounded`).

    Raises:
        InvalidInput: naming the field ``name``, and the ``unit`` it is in.
    """
    return bounded(name, value, unit, minimum=0.0, strictly=True)


def non_negative(name: str, value: object, unit: str) -> float:
    """``value`` as a float if it is a finite number >= 0 (not a bool), within its unit's bound.

    Raises:
        InvalidInput: naming the field ``name``, and the ``unit`` it is in.
    """
    return bounded(name, value, unit, minimum=0.0)


def checked_robot(robot: object) -> Robot:
    """``robot`` if it is a :class:`~mmagents.Robot`.

    Raises:
        InvalidInput: naming ``robot`` (a name is loaded by ``Robot.load`` first).
    """
    if not isinstance(robot, Robot):
        raise InvalidInput("robot", robot, "a Robot (Robot.load loads one by name or path)")
    return robot


#: How many SRDF texts a thread remembers as checked against a robot.
SRDFS_KEPT = 8


def check_srdf_links(robot: Robot, world: WorldSpec, path: str) -> None:
    """Refuse an SRDF whose disabled pairs name a link the robot does not have.

    Args:
        robot: the robot.
        world: the world whose SRDF text is checked.
        path: the SRDF's file, as the error names it.

    Raises:
        InvalidInput: naming ``srdf``, the link, and the robot's links.
    """
    import pinocchio as pin

    checked: set[str | None] = robot.cached_per_thread("srdfs checked", set)
    if world.srdf in checked:  # the same text checked before: a solve after solve reads it
        return
    links = [str(f.name) for f in robot.model.frames if f.type == pin.FrameType.BODY]
    for name in disabled_links(world.srdf or ""):
        if name not in links:
            raise InvalidInput(
                "srdf",
                path,
                f"an SRDF of {robot.name}'s links ({name!r} is none of them; they are: "
                f"{', '.join(links[:40])}{', ...' if len(links) > 40 else ''})",
            )
    if len(checked) >= SRDFS_KEPT:
        checked.clear()
    checked.add(world.srdf)


def _srdf_path(srdf: object) -> str | None:
    """An SRDF path as text; None for none."""
    if srdf is None:
        return None
    if not isinstance(srdf, str | os.PathLike) or isinstance(srdf, bytes):
        raise InvalidInput("srdf", srdf, "an SRDF file's path (a str or a pathlib.Path), or None")
    return str(srdf)


@dataclass(frozen=True)
class PoseTarget:
    """The orientation half of a pose target (SI), checked on construction.

    Attributes:
        orientation: the effector's orientation in the world frame.
        epsilon_rot: stop once the orientation error is below this too [rad].
        weight: the pose cost's rho [m per rad]; None: the robot's own at the start
            (``default_weight``), set when the spec is solved.
        free_axis: an axis of the effector's own frame ("x", "y" or "z") the tool is free to
            turn about: only that axis is aimed (at the orientation's), the angle between the
            two being the orientation error; None aims the whole orientation.
    """

    orientation: Orientation
    epsilon_rot: float = deg_to_rad(DEFAULT_EPSILON_ROT_DEG)
    weight: float | None = None
    free_axis: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.orientation, Orientation):
            object.__setattr__(self, "orientation", Orientation.of(self.orientation))
        object.__setattr__(self, "epsilon_rot", positive("epsilon_rot", self.epsilon_rot, "[rad]"))
        if self.weight is not None:
            object.__setattr__(self, "weight", positive("pose_weight", self.weight, "[m/rad]"))
        if self.free_axis is not None and self.free_axis not in FREE_AXES:
            raise InvalidInput(
                "free_axis", self.free_axis, f"one of {', '.join(FREE_AXES)} (the effector's axes)"
            )

    def aim(self, weight: float) -> Aim:
        """The target as the agents take it, with the pose weight ``weight`` [m/rad]."""
        return Aim(self.orientation.matrix, weight, self.free_axis)


@dataclass(frozen=True)
class SolveOptions:
    """Every option of a problem, in the user's units, with its default: the one declaration.

    :func:`~mmagents.solve` takes these as keywords, the CLI and the app as their fields
    (``orientation`` as ``rpy`` or ``quat``), a study file as its keys.

    Attributes:
        epsilon: stop when f_Obj < epsilon [mm].
        max_iterations: stop after this many accepted moves, restarts' moves included.
        restarts: random restarts after an attempt that ends short of epsilon (as TRAC-IK
            does: from a random state within the joint limits, the base, broken and idle
            joints as given; the best attempt is kept); None: the footstep policy's default
            (``DEFAULT_RESTARTS``: none for the paper's
            fixed footsteps).
        seed: the restarts' random seed: equal seeds give equal Solutions.
        orientation: make the target a pose: the effector's orientation, as roll, pitch,
            yaw [deg] (URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll)), a quaternion (w, x, y,
            z), a 3x3 rotation matrix or an :class:`~mmagents.Orientation`. The agents then
            lower the pose cost ``sqrt(d^2 + rho^2 (3 - tr(R_target^T R)))``, and the solve
            is reached when f_Obj < epsilon and the orientation error < ``epsilon_rot``.
        epsilon_rot: with an orientation, its threshold [deg].
        pose_weight: with an orientation, rho [mm per rad]; None: the robot's own
            (``default_weight``).
        free_axis: with an orientation, an axis of the effector's frame ("x", "y" or "z")
            the tool may turn about freely (a drill, a suction cup): only that axis is aimed
            at the orientation's, and the orientation error is the angle between the two.
        scene: obstacles (:class:`~mmagents.Scene`) the robot keeps clear of, checked by
            coal on the URDF's collision geometry: the agents propose, and the supervisor
            accepts, only moves whose motion keeps every body at least ``margin`` from the
            scene (and, with ``self_collision``, out of contact with the robot's other
            links; exact footsteps cut a move short where it would leave the margin). None
            checks no collisions (the paper's setting); ``Scene()`` checks self-collision
            alone. A start within the margin is refused (:class:`~mmagents.InCollision`).
        margin: with a scene, the least clearance [mm].
        self_collision: with a scene, keep the robot clear of itself too.
        srdf: with a scene, an SRDF file (example-robot-data ships them: Panda, Talos, ...)
            whose disabled pairs are not checked for self-collision; without one, the pairs
            in contact at the default start are not.
    """

    epsilon: float = DEFAULT_EPSILON_MM
    max_iterations: int = DEFAULT_MAX_ITERATIONS
    restarts: int | None = None
    seed: int = 0
    orientation: Orientation | ArrayLike | None = None
    epsilon_rot: float = DEFAULT_EPSILON_ROT_DEG
    pose_weight: float | None = None
    free_axis: str | None = None
    scene: Scene | None = None
    margin: float = DEFAULT_MARGIN_MM
    self_collision: bool = True
    srdf: str | os.PathLike[str] | None = None

    def __post_init__(self) -> None:
        """Check each option as far as it can be without a robot, naming the first bad one."""
        for name in OPTION_NAMES:
            value = getattr(self, name)
            kept = _kept_option(name, value)
            if kept is not value:
                object.__setattr__(self, name, kept)

    def over(self, keywords: Mapping[str, Any]) -> SolveOptions:
        """These options with ``keywords`` (options by name) over them.

        What ``dataclasses.replace(self, **keywords)`` makes, but only the options given
        are checked (in the fields' order, so the first bad one is named): these were
        checked when they were made.

        Raises:
            InvalidInput: naming ``option``: a keyword that is no option; else the bad
                option.
        """
        _known(keywords)
        if type(self) is not SolveOptions:  # a subclass's own construction runs
            return dataclasses.replace(self, **keywords)
        fields = dict(self.__dict__)
        names = keywords if len(keywords) < 2 else sorted(keywords, key=_OPTION_PLACE.__getitem__)
        for name in names:
            fields[name] = _kept_option(name, keywords[name])
        made = object.__new__(SolveOptions)
        made.__dict__.update(fields)
        return made

    @classmethod
    def of(cls, options: dict[str, Any]) -> SolveOptions:
        """Options from keywords, an unknown one refused naming the valid ones.

        Raises:
            InvalidInput: naming ``option``: a keyword that is no option; ``options``: no
                mapping.
        """
        return cls(**_known(options))


def _known(options: object) -> Mapping[str, Any]:
    """``options``, a mapping of option names; else an error naming the first unknown one."""
    if type(options) is dict and options.keys() <= _OPTION_SET:
        return options
    if not isinstance(options, Mapping):
        raise InvalidInput("options", options, "a mapping of option names to values")
    unknown = sorted(set(options) - set(OPTION_NAMES))
    if unknown:
        raise InvalidInput("option", unknown[0], f"one of: {', '.join(OPTION_NAMES)}")
    return options


def _free_axis(value: object) -> None:
    if value is not None and value not in FREE_AXES:
        raise InvalidInput(
            "free_axis", value, f"one of {', '.join(FREE_AXES)} (the effector's axes)"
        )


def _scene(value: object) -> None:
    if value is not None and not isinstance(value, Scene):
        raise InvalidInput("scene", value, "a Scene (Scene.load reads a TOML file)")


def _self_collision(value: object) -> None:
    if not isinstance(value, bool):
        raise InvalidInput("self_collision", value, "True or False")


#: Each option's check, as far as it can be without a robot (the orientation's is its
#: construction, :func:`_kept_option`): raises :class:`InvalidInput` naming the option.
_OPTION_CHECKS: dict[str, Callable[[Any], object]] = {
    "epsilon": lambda value: positive("epsilon", value, "[mm]"),
    "max_iterations": lambda value: whole_number("max_iterations", value),
    "restarts": lambda value: value is None or whole_number("restarts", value),
    "seed": lambda value: whole_number("seed", value),
    "epsilon_rot": lambda value: positive("epsilon_rot", value, "[deg]"),
    "pose_weight": lambda value: value is None or positive("pose_weight", value, "[mm/rad]"),
    "free_axis": _free_axis,
    "scene": _scene,
    "margin": lambda value: non_negative("margin", value, "[mm]"),
    "self_collision": _self_collision,
    "srdf": _srdf_path,
}


def _kept_option(name: str, value: Any) -> Any:
    """Option ``name``'s ``value`` as :class:`SolveOptions` keeps it, once checked."""
    if name == "orientation":
        return None if value is None else Orientation.of(value)
    _OPTION_CHECKS[name](value)
    return value


#: The problem's options, as :class:`SolveOptions` declares them, in order.
OPTION_NAMES = tuple(f.name for f in dataclasses.fields(SolveOptions))
_OPTION_SET = frozenset(OPTION_NAMES)
_OPTION_PLACE = {name: i for i, name in enumerate(OPTION_NAMES)}
#: Each option's default, from :class:`SolveOptions`.
DEFAULTS = SolveOptions()

#: Where each field of a :class:`SolveSpec` (nested ones by their path) comes from: the
#: start's arguments, or an option of :class:`SolveOptions`.
SPEC_SOURCES = {
    "target": "target",
    "start": "configuration, base",
    "pose.orientation": "orientation",
    "pose.epsilon_rot": "epsilon_rot",
    "pose.weight": "pose_weight",
    "pose.free_axis": "free_axis",
    "world.scene": "scene",
    "world.margin": "margin",
    "world.self_collision": "self_collision",
    "world.srdf": "srdf",
    "epsilon": "epsilon",
    "max_iterations": "max_iterations",
    "restarts": "restarts",
    "seed": "seed",
}


@dataclass(frozen=True)
class SolveSpec:
    """One problem: what to reach, from where, clear of what, and when to stop.

    Build it with :meth:`from_user_units` from the user's units, or directly in SI: it
    checks itself on construction.

    Attributes:
        target: (x, y, z) [m] in the world frame.
        start: the robot's start (SI: joints [rad] or [m], base (x [m], y [m], theta [rad])).
        pose: a pose target's orientation half; None for a position target (the paper's).
        world: the obstacles to keep clear of, the margin [m], self-collision and the SRDF;
            None checks no collisions at all (the paper's setting).
        epsilon: stop when f_Obj < epsilon [m].
        max_iterations: stop after this many accepted moves, restarts' moves included.
        restarts: how many random restarts may follow an attempt that ends short of
            epsilon; None: the Solver's footstep policy's default.
        seed: the restarts' random seed.
    """

    target: tuple[float, float, float]
    start: State
    pose: PoseTarget | None = None
    world: WorldSpec | None = None
    epsilon: float = length_to_si(DEFAULT_EPSILON_MM)
    max_iterations: int = DEFAULT_MAX_ITERATIONS
    restarts: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if not _plain_point(self.target):
            target = finite_vector("target", self.target, size=3).tolist()
            object.__setattr__(self, "target", (target[0], target[1], target[2]))
        if not isinstance(self.start, State):
            raise InvalidInput("start", self.start, "a State (Robot.state builds one)")
        if self.pose is not None and not isinstance(self.pose, PoseTarget):
            raise InvalidInput("pose", self.pose, "a PoseTarget, or None")
        if self.world is not None and not isinstance(self.world, WorldSpec):
            raise InvalidInput("world", self.world, "a WorldSpec (WorldSpec.of makes one), or None")
        if self.world is not None:
            if not isinstance(self.world.scene, Scene):
                raise InvalidInput("scene", self.world.scene, "a Scene (Scene.load reads a file)")
            margin = non_negative("margin", self.world.margin, "[m]")
            if not isinstance(self.world.self_collision, bool):
                raise InvalidInput("self_collision", self.world.self_collision, "True or False")
            if self.world.srdf is not None and not isinstance(self.world.srdf, str):
                raise InvalidInput(
                    "srdf", self.world.srdf, "an SRDF's text (WorldSpec.of reads a file), or None"
                )
            object.__setattr__(self, "world", self.world._replace(margin=margin))
        object.__setattr__(self, "epsilon", positive("epsilon", self.epsilon, "[m]"))
        for name in ("max_iterations", "seed"):  # NumPy's integers become int
            object.__setattr__(self, name, whole_number(name, getattr(self, name)))
        if self.restarts is not None:
            object.__setattr__(self, "restarts", whole_number("restarts", self.restarts))

    @property
    def orientation(self) -> Orientation | None:
        """The pose target's orientation; None for a position target."""
        return None if self.pose is None else self.pose.orientation

    @property
    def aim(self) -> Aim | None:
        """The orientation half of the target as the agents take it; None for a position.

        Needs the pose's weight set (:meth:`weighed` sets the robot's own).
        """
        if self.pose is None:
            return None
        if self.pose.weight is None:
            raise InvalidInput("pose_weight", None, "a finite number > 0 [m/rad]")
        return self.pose.aim(self.pose.weight)

    def weighed(self, robot: Robot) -> SolveSpec:
        """This spec, a pose target's weight set to the robot's own if it has none."""
        if self.pose is None or self.pose.weight is not None:
            return self
        pose = dataclasses.replace(self.pose, weight=default_weight(robot, self.start))
        return dataclasses.replace(self, pose=pose)

    def aimed_at(
        self, target: ArrayLike, orientation: Orientation | ArrayLike | None = None
    ) -> SolveSpec:
        """This problem with another target (x, y, z) [mm] and, for a pose, orientation.

        The template of :func:`~mmagents.solve_many` and of a study: the start, the world
        and the stopping rules stay. An orientation is given to a pose spec only (its
        threshold, weight and free axis stay).

        Raises:
            InvalidInput: a bad target; an orientation for a position spec.
        """
        if orientation is not None and self.pose is None:
            raise InvalidInput(
                "orientation", orientation, "none for a position spec (make a pose spec)"
            )
        pose = self.pose
        if pose is not None and orientation is not None:
            pose = dataclasses.replace(pose, orientation=Orientation.of(orientation))
        return dataclasses.replace(self, target=_point_m(target), pose=pose)

    @classmethod
    def from_user_units(
        cls,
        robot: Robot,
        target: ArrayLike,
        configuration: ArrayLike | None = None,
        base: ArrayLike | None = None,
        options: SolveOptions | None = None,
        **keywords: Any,
    ) -> SolveSpec:
        """A spec from the user's units (mm, deg), as :func:`mmagents.solve` takes them.

        Args:
            robot: the robot the start, the pose weight and the SRDF are read for.
            target: (x, y, z) [mm] in the world frame.
            configuration: initial joint values [deg] ([mm] for prismatic); default zero.
            base: initial base (x [mm], y [mm], theta [deg]); default the origin.
            options: the problem's options; default :class:`SolveOptions`'s.
            **keywords: options by name, over ``options``: :class:`SolveOptions`'s fields.

        Raises:
            MMAgentsError: on any bad value, naming its field.
        """
        robot = checked_robot(robot)
        given = options if options is not None else DEFAULTS
        if not isinstance(given, SolveOptions):
            raise InvalidInput("options", given, "a SolveOptions, or None")
        if keywords:  # over the options given, or the defaults
            given = given.over(keywords)
        world = world_spec(robot, given)
        start = robot.state(configuration, base)
        return cls(
            target=_point_m(target),
            start=start,
            pose=_pose(robot, start, given),
            world=world,
            epsilon=length_to_si(float(given.epsilon)),  # each option checked as it was given
            max_iterations=given.max_iterations,
            restarts=given.restarts,
            seed=given.seed,
        )


def _pose(robot: Robot, start: State, options: SolveOptions) -> PoseTarget | None:
    """The options' pose target, its weight the robot's own unless given; None without one."""
    if options.orientation is None:
        for name in ("pose_weight", "free_axis"):
            if getattr(options, name) is not None:
                raise InvalidInput(
                    name, getattr(options, name), "none without an orientation (a pose target)"
                )
        return None
    orientation = Orientation.of(options.orientation)
    if options.pose_weight is None:
        weight = default_weight(robot, start)
    else:
        weight = length_to_si(float(options.pose_weight))
    return PoseTarget(
        orientation,
        deg_to_rad(float(options.epsilon_rot)),
        weight,
        options.free_axis,
    )


def world_spec(robot: Robot, options: SolveOptions) -> WorldSpec | None:
    """The options' world (its SRDF read and checked against the robot); None without a scene.

    The options checked themselves (:class:`SolveOptions`); the SRDF is read, and its links
    checked against the robot, with or without a scene.
    """
    if options.scene is None and options.srdf is None:
        return None  # nothing to build or read (the options checked their margin)
    margin = length_to_si(non_negative("margin", options.margin, "[mm]"))  # as a float
    srdf = _srdf_path(options.srdf)
    world = WorldSpec.of(options.scene, margin, options.self_collision, srdf)
    if srdf is not None:
        check_srdf_links(robot, world, srdf)
    return None if options.scene is None else world


def _plain_point(point: object) -> bool:
    """Whether ``point`` is 3 floats within every bound already (as :func:`_point_m` makes).

    What :func:`~mmagents.robot.robot.finite_vector` would give back unchanged: the common
    case, checked without NumPy (NaN compares False).
    """
    return type(point) is tuple and len(point) == 3 and _plain_floats(point)


def _plain_floats(values: tuple[Any, ...] | list[Any]) -> bool:
    """Whether ``values`` are floats, each within every bound (NaN compares False)."""
    return all(type(v) is float and abs(v) <= MAX_ANGLE_DEG for v in values)


def _point_m(target: ArrayLike) -> tuple[float, float, float]:
    """A target (x, y, z) [mm] in metres, checked."""
    if type(target) is np.ndarray and target.dtype == np.float64 and target.shape == (3,):
        point = target.tolist()  # the common case, as finite_vector's
        if _plain_floats(point):
            return point_to_si(point)
    return point_to_si(finite_vector("target", target, size=3).tolist())


__all__ = [
    "DEFAULTS",
    "DEFAULT_EPSILON_MM",
    "DEFAULT_EPSILON_ROT_DEG",
    "DEFAULT_MARGIN_MM",
    "DEFAULT_MAX_ITERATIONS",
    "OPTION_NAMES",
    "SPEC_SOURCES",
    "PoseTarget",
    "SolveOptions",
    "SolveSpec",
    "world_spec",
]
