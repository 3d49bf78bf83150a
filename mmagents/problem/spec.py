"""One solve as one frozen value, checked once, SI inside.

:class:`SolveSpec` holds what a solve is given: the target, the start, the footsteps, the
breakdown and when to stop. Each adapter (the Python call, the CLI, the app, a study or
:func:`~mmagents.solve_many`) builds one, through :meth:`SolveSpec.from_paper` where its
words are the paper's units (mm, deg), and never checks a field itself. An error names the
field at fault as data (:attr:`~mmagents.MMAgentsError.field`): ``target``,
``configuration``, ``base``, ``footsteps`` (or ``footsteps.joint`` and the like),
``broken``, ``epsilon``, ``max_iterations``, ``restarts``, ``seed``, and for a pose target
``orientation``, ``epsilon_rot`` and ``pose_weight``.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.footsteps import PAPER_FOOTSTEPS, Footsteps
from mmagents.agents.policies import POLICIES
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.units import bounded, length_to_si, point_to_si
from mmagents.problem.pose import Orientation, default_weight
from mmagents.robot.joints import State
from mmagents.robot.robot import finite_vector
from mmagents.robot.rotations import Aim
from mmagents.scene.scene import Scene, WorldSpec, disabled_links

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from mmagents.robot.robot import Robot

#: Default least clearance to a scene [mm].
DEFAULT_MARGIN_MM = 10.0
#: Default stopping threshold on f_Obj [mm].
DEFAULT_EPSILON_MM = 1.0
#: Default stopping threshold on a pose target's orientation error [deg].
DEFAULT_EPSILON_ROT_DEG = 1.0
#: Default cap on accepted moves.
DEFAULT_MAX_ITERATIONS = 20_000
#: Restarts by footstep policy when none are asked for: the paper's fixed footsteps have
#: none; exact footsteps, whose solves are short, restart (see benchmarks/bench_suite.py).
DEFAULT_RESTARTS = {"exact": 8}


def whole(name: str, value: object, minimum: int = 0, expected: str = "") -> int:
    """``value`` if it is a whole number >= ``minimum`` (not a bool).

    Raises:
        InvalidInput: naming the field ``name``.
    """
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


def footsteps_of(value: Footsteps | Iterable[float] | str) -> Footsteps:
    """Footsteps from a :class:`Footsteps`, a (J [deg], T [mm], R [deg]) triple or a policy.

    Raises:
        InvalidInput: naming ``footsteps`` and the valid forms, policies listed.
    """
    if isinstance(value, Footsteps):
        return _bounded_steps(value)
    if isinstance(value, str):
        if value in POLICIES:
            return Footsteps(policy=value)
        raise InvalidInput(
            "footsteps",
            value,
            f"a policy ({', '.join(POLICIES)}), a Footsteps or a (J [deg], T [mm], R [deg]) triple",
        )
    try:
        values = tuple(value)
    except TypeError:
        raise InvalidInput(
            "footsteps", value, "a Footsteps or a (J [deg], T [mm], R [deg]) triple"
        ) from None
    return _bounded_steps(Footsteps.of(values))


def _bounded_steps(steps: Footsteps) -> Footsteps:
    """``steps`` if each is within the bound of its unit (a length's, an angle's)."""
    sizes = [
        ("joint", steps.joint, "[deg]"),
        ("translation", steps.translation, "[mm]"),
        ("rotation", steps.rotation, "[deg]"),
        ("prismatic", steps.prismatic, "[mm]"),
        *((f"per_agent.{k}", v, "[deg]") for k, v in steps.per_agent.items()),
    ]
    for name, value, unit in sizes:
        if value is not None:
            what = f"footstep of {name[10:]}" if "." in name else f"{name} footstep"
            bounded(what, value, unit, minimum=0.0, strictly=True, field=f"footsteps.{name}")
    return steps


def checked_robot(robot: object) -> Robot:
    """``robot`` if it is a :class:`~mmagents.Robot`.

    Raises:
        InvalidInput: naming ``robot`` (a name is loaded by ``Robot.load`` first).
    """
    from mmagents.robot.robot import Robot

    if not isinstance(robot, Robot):
        raise InvalidInput("robot", robot, "a Robot (Robot.load loads one by name or path)")
    return robot


def checked_broken(robot: Robot, broken: object) -> Breakdown:
    """The :class:`Breakdown` of ``broken``: names, 1-based indices, "base" or a preset.

    Raises:
        InvalidInput: naming ``broken``: not None, a str, a Breakdown or a list of them.
        JointNotFound: an item names no actuated joint.
    """
    listed = isinstance(broken, list | tuple | set | frozenset) and all(
        isinstance(item, str | numbers.Integral) and not isinstance(item, bool) for item in broken
    )
    if not (broken is None or isinstance(broken, str | Breakdown) or listed):
        raise InvalidInput(
            "broken",
            broken,
            "joint names or 1-based indices (a list), 'base', a preset name, or None",
        )
    return Breakdown.parse(robot, cast("Iterable[str | int] | str | Breakdown | None", broken))


def check_progress(progress: object) -> None:
    """Refuse a ``progress`` that cannot be called.

    Raises:
        InvalidInput: naming ``progress``.
    """
    if progress is not None and not callable(progress):
        raise InvalidInput(
            "progress", progress, "a function of (iterations, f_Obj [mm]) to call, or None"
        )


def check_options(**options: object) -> None:
    """Refuse a runtime option of the wrong type, naming it.

    ``record_trace`` and ``remote_agents`` are True or False; ``xmpp``, ``team`` and
    ``password`` a str or None.

    Raises:
        InvalidInput: naming the option.
    """
    for name, value in options.items():
        if name in ("record_trace", "remote_agents", "insecure"):
            if not isinstance(value, bool):
                raise InvalidInput(name, value, "True or False")
        elif value is not None and not isinstance(value, str):
            expected = "HOST:PORT (a str), or None" if name == "xmpp" else "a str, or None"
            # A secret is named by its type, never shown (an error may be logged or printed).
            shown = f"(a {type(value).__name__})" if name == "password" else value
            raise InvalidInput(name, shown, expected)


def check_runtime(
    runtime: object,
    xmpp: object,
    remote_agents: object,
    team: object = None,
    password: object = None,
) -> None:
    """Refuse options that the runtime and the other options make it ignore.

    The "spade" runtime's ``xmpp`` and ``remote_agents`` given to the "local" one; a
    ``team`` without ``remote_agents`` (only served agents have one); a ``password``
    without ``xmpp`` (an embedded server makes its own).

    Raises:
        InvalidInput: naming ``xmpp``, ``remote_agents``, ``team`` or ``password``.
    """
    if team is not None and not remote_agents:
        raise InvalidInput(
            "team", team, "no team name unless the agents are served elsewhere (remote_agents)"
        )
    if password is not None and xmpp is None:
        raise InvalidInput(
            "password",
            "(given)",
            "no password without an XMPP server (xmpp=HOST:PORT); an embedded server makes its own",
        )
    if runtime != "local":
        return
    if xmpp is not None:
        raise InvalidInput(
            "xmpp", xmpp, "no XMPP server unless the runtime is 'spade' (local agents need none)"
        )
    if remote_agents:
        raise InvalidInput(
            "remote_agents",
            remote_agents,
            "False unless the runtime is 'spade' (with an XMPP server)",
        )


def check_srdf_links(robot: Robot, srdf: str | Path) -> None:
    """Refuse an SRDF whose disabled pairs name a link the robot does not have.

    Raises:
        InvalidInput: naming ``srdf``, the link, and the robot's links.
    """
    import pinocchio as pin

    text = WorldSpec.of(None, srdf=srdf).srdf or ""
    links = [str(f.name) for f in robot.model.frames if f.type == pin.FrameType.BODY]
    for name in disabled_links(text):
        if name not in links:
            raise InvalidInput(
                "srdf",
                str(srdf),
                f"an SRDF of {robot.name}'s links ({name!r} is none of them; they are: "
                f"{', '.join(links[:40])}{', ...' if len(links) > 40 else ''})",
            )


@dataclass(frozen=True)
class SolveSpec:
    """One solve: what to reach, from where, with which agents, and when to stop.

    Build it with :meth:`from_paper` from the paper's units, or directly in SI: it checks
    itself on construction.

    Attributes:
        target: (x, y, z) [m] in the world frame.
        start: the robot's start (SI: joints [rad] or [m], base (x [m], y [m], theta [rad])).
        footsteps: the agents' footsteps and policy.
        breakdown: the agents that never move.
        epsilon: stop when f_Obj < epsilon [m].
        max_iterations: stop after this many accepted moves, restarts' moves included.
        restarts: how many random restarts may follow an attempt that ends short of epsilon.
        seed: the restarts' random seed.
        orientation: for a pose target, the effector's orientation in the world frame; None
            for a position target (the paper's).
        epsilon_rot: with an orientation, stop once the orientation error is below this
            too [rad].
        weight: with an orientation, the pose cost's rho [m per rad]; None: the robot's
            own (:func:`~mmagents.problem.pose.pose_weight`).
        scene: obstacles the robot must keep clear of (:class:`~mmagents.Scene`); None
            checks no collisions at all (the paper's setting). An empty ``Scene()`` checks
            self-collision alone.
        margin: with a scene, the least clearance every robot body keeps [m].
        self_collision: with a scene, keep the robot clear of itself too.
        srdf: with a scene, an SRDF file whose disabled pairs are not checked for
            self-collision (else the pairs in contact at the default start are not).
    """

    target: tuple[float, float, float]
    start: State
    footsteps: Footsteps = PAPER_FOOTSTEPS
    breakdown: Breakdown = field(default_factory=Breakdown)
    epsilon: float = length_to_si(DEFAULT_EPSILON_MM)
    max_iterations: int = DEFAULT_MAX_ITERATIONS
    restarts: int = 0
    seed: int = 0
    orientation: Orientation | None = None
    epsilon_rot: float = math.radians(DEFAULT_EPSILON_ROT_DEG)
    weight: float | None = None
    scene: Scene | None = None
    margin: float = DEFAULT_MARGIN_MM / 1000.0
    self_collision: bool = True
    srdf: str | None = None

    def __post_init__(self) -> None:
        target = finite_vector("target", self.target, size=3).tolist()
        object.__setattr__(self, "target", (target[0], target[1], target[2]))
        if not isinstance(self.start, State):
            raise InvalidInput("start", self.start, "a State (Robot.state builds one)")
        if not isinstance(self.footsteps, Footsteps):
            raise InvalidInput("footsteps", self.footsteps, "a Footsteps")
        if not isinstance(self.breakdown, Breakdown):
            raise InvalidInput("broken", self.breakdown, "a Breakdown")
        object.__setattr__(self, "epsilon", positive("epsilon", self.epsilon, "[m]"))
        for name in ("max_iterations", "restarts", "seed"):  # NumPy's integers become int
            object.__setattr__(self, name, whole(name, getattr(self, name)))
        if self.orientation is not None and not isinstance(self.orientation, Orientation):
            object.__setattr__(self, "orientation", Orientation.of(self.orientation))
        object.__setattr__(self, "epsilon_rot", positive("epsilon_rot", self.epsilon_rot, "[rad]"))
        if self.weight is not None:
            object.__setattr__(self, "weight", positive("pose_weight", self.weight, "[m/rad]"))
        if self.scene is not None and not isinstance(self.scene, Scene):
            raise InvalidInput("scene", self.scene, "a Scene (Scene.load reads a TOML file)")
        object.__setattr__(self, "margin", non_negative("margin", self.margin, "[m]"))
        if not isinstance(self.self_collision, bool):
            raise InvalidInput("self_collision", self.self_collision, "True or False")
        if self.srdf is not None and not Path(self.srdf).is_file():
            raise InvalidInput("srdf", self.srdf, "an existing SRDF file")

    @property
    def aim(self) -> Aim | None:
        """The orientation half of the target as the agents take it; None for a position.

        Needs an explicit ``weight`` (:meth:`from_paper` sets the robot's own).
        """
        if self.orientation is None:
            return None
        if self.weight is None:
            raise InvalidInput("pose_weight", None, "a finite number > 0 [m/rad]")
        return Aim(self.orientation.matrix, self.weight)

    @classmethod
    def from_paper(
        cls,
        robot: Robot,
        target: ArrayLike,
        configuration: ArrayLike | None = None,
        base: ArrayLike | None = None,
        *,
        footsteps: Footsteps | Iterable[float] | str = PAPER_FOOTSTEPS,
        broken: Breakdown | Iterable[str | int] | str | None = None,
        epsilon: float = DEFAULT_EPSILON_MM,
        max_iterations: int = DEFAULT_MAX_ITERATIONS,
        restarts: int | None = None,
        seed: int = 0,
        orientation: Orientation | ArrayLike | None = None,
        epsilon_rot: float = DEFAULT_EPSILON_ROT_DEG,
        pose_weight: float | None = None,
        scene: Scene | None = None,
        margin: float = DEFAULT_MARGIN_MM,
        self_collision: bool = True,
        srdf: str | Path | None = None,
    ) -> SolveSpec:
        """A spec from the paper's units: :func:`mmagents.solve`'s arguments of these names.

        Args:
            robot: the robot the start and the breakdown are read for.
            target: (x, y, z) [mm] in the world frame.
            configuration: initial joint values [deg] ([mm] for prismatic); default zero.
            base: initial base (x [mm], y [mm], theta [deg]); default the origin.
            footsteps: a :class:`Footsteps`, a (joint [deg], translation [mm], rotation
                [deg]) triple, or a policy's name.
            broken: joint names, 1-based joint indices, "base", or a preset name.
            epsilon: stop when f_Obj < epsilon [mm].
            max_iterations: the cap on accepted moves.
            restarts: random restarts; None: the policy's default (:data:`DEFAULT_RESTARTS`).
            seed: the restarts' seed.
            orientation: a pose target's orientation: roll, pitch, yaw [deg] (URDF's rpy), a
                quaternion (w, x, y, z), a 3x3 rotation matrix or an :class:`Orientation`;
                None for a position target.
            epsilon_rot: with an orientation, stop when its error < epsilon_rot [deg] too.
            pose_weight: with an orientation, the pose cost's rho [mm per rad]; None: the
                robot's own at the start (:func:`~mmagents.problem.pose.pose_weight`).
            scene: obstacles to keep clear of; None checks no collisions.
            margin: with a scene, the least clearance [mm].
            self_collision: with a scene, keep the robot clear of itself too.
            srdf: with a scene, an SRDF file: its disabled pairs are not checked.

        Raises:
            MMAgentsError: on any bad value, naming its field.
        """
        robot = checked_robot(robot)
        steps = footsteps_of(footsteps)
        if srdf is not None:
            check_srdf_links(robot, _srdf_path(srdf) or "")
        if restarts is None:
            restarts = DEFAULT_RESTARTS.get(steps.policy, 0)
        start = robot.state(configuration, base)
        aimed = None if orientation is None else Orientation.of(orientation)
        weight = None
        if aimed is not None:
            if pose_weight is None:
                weight = default_weight(robot, start)
            else:
                weight = length_to_si(positive("pose_weight", pose_weight, "[mm/rad]"))
        return cls(
            target=_point_m(target),
            start=start,
            footsteps=steps,
            breakdown=checked_broken(robot, broken),
            epsilon=length_to_si(positive("epsilon", epsilon, "[mm]")),
            max_iterations=max_iterations,
            restarts=restarts,
            seed=seed,
            orientation=aimed,
            epsilon_rot=math.radians(positive("epsilon_rot", epsilon_rot, "[deg]")),
            weight=weight,
            scene=scene,
            margin=_margin_m(margin),
            self_collision=self_collision,
            srdf=_srdf_path(srdf),
        )


def _srdf_path(srdf: object) -> str | None:
    """An SRDF path as text; None for none."""
    if srdf is None:
        return None
    if not isinstance(srdf, str | os.PathLike) or isinstance(srdf, bytes):
        raise InvalidInput("srdf", srdf, "an SRDF file's path (a str or a pathlib.Path), or None")
    return str(srdf)


def _margin_m(margin: float) -> float:
    """A margin [mm] in metres, checked."""
    return length_to_si(non_negative("margin", margin, "[mm]"))


def _point_m(target: ArrayLike) -> tuple[float, float, float]:
    """A target (x, y, z) [mm] in metres, checked."""
    return point_to_si(finite_vector("target", target, size=3).tolist())


__all__ = [
    "DEFAULT_EPSILON_MM",
    "DEFAULT_EPSILON_ROT_DEG",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_RESTARTS",
    "SolveSpec",
]
