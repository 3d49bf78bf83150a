"""A solve or a study as text fields: read once for the CLI and the app.

``mmagents solve-target`` and the app's ``POST /api/solve`` take the same fields and reach
:func:`mmagents.solve` through :class:`SolveRequest`, so equal fields give equal Solutions
and equal errors. List values are text (``"0 60 0 0 32 0"``, commas allowed);
:func:`from_json` also takes JSON lists of numbers. Errors name the field at fault as data
(:attr:`~mmagents.MMAgentsError.field`: ``target``, ``configuration``, ``footsteps``...);
the CLI says its option, the app its form field.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

from mmagents.agents.footsteps import Footsteps
from mmagents.agents.policies import POLICIES
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.units import length_to_si
from mmagents.problem.paper import paper_task
from mmagents.problem.pose import Orientation
from mmagents.problem.spec import (
    DEFAULT_EPSILON_ROT_DEG,
    DEFAULT_MARGIN_MM,
    check_srdf_links,
    non_negative,
)
from mmagents.robot.robot import Robot
from mmagents.robot.source import RobotSpec
from mmagents.scene.collisions import World
from mmagents.scene.scene import Scene
from mmagents.solving.solve import DEFAULT_EPSILON_MM, DEFAULT_MAX_ITERATIONS, solve

if TYPE_CHECKING:
    from mmagents.problem.solution import Solution
    from mmagents.study import StudyConfig


def parse_numbers(field: str, text: str | None, count: int | None, unit: str) -> list[float] | None:
    """Parse a list field's comma- or space-separated values; None when it was not given.

    Raises:
        InvalidInput: naming ``field``: a value is not a number, or there are not ``count``.
    """
    if text is None:
        return None
    parts = [p for p in text.replace(",", " ").split() if p]
    expected = f"{count} numbers {unit}" if count else f"numbers {unit}"
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InvalidInput(field, text, expected) from None
    if not values or (count is not None and len(values) != count):
        raise InvalidInput(field, text, expected)
    return values


def parse_names(text: str | None) -> list[str]:
    """Split a comma- or space-separated list of names; empty when not given."""
    return [p for p in (text or "").replace(",", " ").split() if p]


def parse_footsteps(text: str | None) -> Footsteps:
    """``J T R``, or a policy name (:data:`POLICIES`), followed by ``J T R`` if it takes steps."""
    if text is None:
        return Footsteps()
    words = text.replace(",", " ").split()
    if words and words[0] in POLICIES:
        kind = POLICIES[words[0]]
        rest = " ".join(words[1:]) or None
        if not kind.takes_footsteps:
            if rest is not None:
                raise InvalidInput("footsteps", text, f"{kind.name!r} alone: {kind.summary}")
            return Footsteps(policy=kind.name)
        numbers = parse_numbers("footsteps", rest, 3, f"{kind.name} [J T R]")
        joint, translation, rotation = numbers or (1.0, 5.0, 1.0)
        return Footsteps(joint, translation, rotation, policy=kind.name)
    names = ", ".join(POLICIES)
    numbers = parse_numbers("footsteps", text, 3, f"J [deg] T [mm] R [deg], or a policy: {names}")
    return Footsteps.of(numbers or ())


@dataclass(frozen=True)
class SolveRequest:
    """``mmagents solve-target``'s options that describe a solve (the output options aside).

    Attributes:
        robot: a bundled robot name or a URDF path (read as any untrusted URDF).
        mobile_base: put a planar base under a fixed-base robot.
        ee_frame: the end-effector frame; None picks the arm's tool-like frame.
        task: a paper task, 1-5: its target, configuration and base, unless given.
        target: "X Y Z" [mm].
        config: joint values [deg] ([mm] for prismatic joints), all or the chain's.
        base: "X Y THETA" ([mm], [mm], [deg]).
        footsteps: "J T R", or a policy name, optionally followed by "J T R".
        epsilon: the stopping threshold [mm].
        max_iterations: the cap on accepted moves.
        broken: broken agents: joint names, 1-based indices, ``base``, or a preset.
        restarts: random restarts when a solve ends short of epsilon; None: the policy's
            default.
        seed: the restarts' seed.
        rpy: for a pose target, "ROLL PITCH YAW" [deg] (URDF's rpy).
        quat: for a pose target, "W X Y Z" (a quaternion; instead of ``rpy``).
        epsilon_rot: with an orientation, its stopping threshold [deg].
        pose_weight: with an orientation, the pose cost's weight [mm/rad]; None: the
            robot's own.
        scene: a scene file (TOML, see :mod:`mmagents.scene.scene`) to keep clear of.
        scene_text: more obstacles, as a scene file's text (the app's boxes).
        margin: with a scene, the least clearance [mm].
        self_collision: with a scene, keep the robot clear of itself too.
        srdf: with a scene, an SRDF file whose disabled pairs are not checked.
        trace: keep every message (``Solution.trace``).
        runtime, xmpp, remote_agents, team, round_timeout: where the agents run (see
            :func:`mmagents.solve`).
    """

    robot: str = "robuter_ulm"
    mobile_base: bool = False
    ee_frame: str | None = None
    task: int | None = None
    target: str | None = None
    config: str | None = None
    base: str | None = None
    footsteps: str | None = None
    epsilon: float = DEFAULT_EPSILON_MM
    max_iterations: int = DEFAULT_MAX_ITERATIONS
    broken: str | None = None
    restarts: int | None = None
    seed: int = 0
    rpy: str | None = None
    quat: str | None = None
    epsilon_rot: float = DEFAULT_EPSILON_ROT_DEG
    pose_weight: float | None = None
    scene: str | None = None
    scene_text: str | None = None
    margin: float = DEFAULT_MARGIN_MM
    self_collision: bool = True
    srdf: str | None = None
    trace: bool = False
    runtime: str = "local"
    xmpp: str | None = None
    remote_agents: bool = False
    team: str | None = None
    round_timeout: float | None = None

    @property
    def robot_spec(self) -> RobotSpec:
        """The robot this request names (bundled, or a URDF read as untrusted)."""
        return RobotSpec(self.robot, self.mobile_base, self.ee_frame)

    def load_robot(self) -> Robot:
        """Load the robot this request names."""
        return self.robot_spec.load()

    def arguments(self, robot: Robot) -> dict[str, Any]:
        """:func:`mmagents.solve`'s arguments for ``robot``, the target's among them.

        Raises:
            InvalidInput: a list value that does not parse, or no target nor task.
        """
        paper = paper_task(self.task) if self.task is not None else None
        target = parse_numbers("target", self.target, 3, "[mm]") or (
            list(paper.target) if paper else None
        )
        if target is None:
            raise InvalidInput("target", None, "X Y Z [mm], or a paper task 1..5")
        configuration = parse_numbers("configuration", self.config, None, "[deg]") or (
            list(paper.configuration) if paper else None
        )
        base = parse_numbers("base", self.base, 3, "X [mm] Y [mm] THETA [deg]") or (
            list(paper.base) if paper and robot.base else None
        )
        orientation = self.orientation()
        if orientation is None and self.pose_weight is not None:
            raise InvalidInput(
                "pose_weight", self.pose_weight, "none without rpy or quat (a pose target)"
            )
        return {
            "target": target,
            "orientation": orientation,
            "epsilon_rot": self.epsilon_rot,
            "pose_weight": self.pose_weight,
            "configuration": configuration,
            "base": base,
            "footsteps": parse_footsteps(self.footsteps),
            "epsilon": self.epsilon,
            "max_iterations": self.max_iterations,
            "broken": parse_names(self.broken),
            "record_trace": self.trace,
            "round_timeout": self.round_timeout,
            "restarts": self.restarts,
            "seed": self.seed,
            "runtime": self.runtime,
            "xmpp": self.xmpp,
            "remote_agents": self.remote_agents,
            "team": self.team,
            "scene": self.scene_of(),
            "margin": self.margin,
            "self_collision": self.self_collision,
            "srdf": self.srdf,
        }

    def scene_of(self) -> Scene | None:
        """The obstacles of ``scene`` (a file) and ``scene_text``; None for neither.

        Raises:
            InvalidInput: a bad file or text (naming the object and field), or an obstacle
                named twice.
        """
        if self.scene is None and self.scene_text is None:
            return None
        found = Scene.load(self.scene) if self.scene is not None else Scene()
        if self.scene_text is not None:
            found = Scene([*found, *Scene.loads(self.scene_text)])
        return found

    def world(self, robot: Robot, scene: Scene | None = None) -> World | None:
        """The checks of the request's scene for ``robot`` (built once); None without one.

        Args:
            robot: the robot the checks are for.
            scene: the request's scene, if already read (:meth:`scene_of`).

        Raises:
            InvalidInput: a bad scene, margin or SRDF (naming it).
        """
        scene = scene if scene is not None else self.scene_of()
        if scene is None:
            return None
        margin = length_to_si(non_negative("margin", self.margin, "[mm]"))
        if self.srdf is not None:
            check_srdf_links(robot, self.srdf)
        return World.of(robot, scene, margin, self.self_collision, self.srdf)

    def orientation(self) -> Orientation | None:
        """The pose target's orientation from ``rpy`` or ``quat``; None for a position.

        Raises:
            InvalidInput: naming ``rpy`` or ``quat``: both given, or not an orientation.
        """
        if self.rpy is not None and self.quat is not None:
            raise InvalidInput("quat", self.quat, "no --quat with --rpy (one orientation)")
        for field, text, count, make in (
            ("rpy", self.rpy, 3, Orientation.from_rpy),
            ("quat", self.quat, 4, Orientation.from_quaternion),
        ):
            unit = "ROLL PITCH YAW [deg]" if field == "rpy" else "W X Y Z"
            numbers = parse_numbers(field, text, count, unit)
            if numbers is not None:
                try:
                    return make(numbers)
                except InvalidInput as error:
                    raise InvalidInput(field, error.value, error.expected) from None
        return None

    def run(
        self,
        robot: Robot | None = None,
        *,
        progress: Callable[[int, float], None] | None = None,
        password: str | None = None,
    ) -> Solution:
        """Solve: what ``mmagents solve-target`` runs for these options."""
        robot = robot or self.load_robot()
        arguments = self.arguments(robot)
        return solve(robot, **arguments, progress=progress, password=password)


def _json_value(name: str, kind: str, value: Any) -> Any:
    """Check one JSON field against its type; list fields become text."""
    if value is None:
        if "None" not in kind:
            raise InvalidInput(name, value, f"a value ({kind})")
        return None
    if kind.startswith("bool"):
        if not isinstance(value, bool):
            raise InvalidInput(name, value, "true or false")
        return value
    if kind.startswith(("int", "float")):
        return read_number(name, value, int if kind.startswith("int") else float)
    if isinstance(value, str):
        # As the shell splits it and the CLI joins it: "0 60 0" reads as --config 0 60 0.
        return ",".join(value.replace(",", " ").split()) if name in LIST_FIELDS else value
    if name in LIST_FIELDS and isinstance(value, list):
        if name in NAME_LISTS:
            if all(isinstance(v, str | int) and not isinstance(v, bool) for v in value):
                return ",".join(str(v) for v in value)
        elif all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        ):
            return ",".join(repr(v) for v in value)
    expected = "text or a list of numbers" if name in LIST_FIELDS else "text"
    raise InvalidInput(name, value, expected)


def read_number(field: str, value: Any, kind: type[int] | type[float]) -> int | float:
    """A number field's value, a number or its text (``"0.5"`` is 0.5).

    Raises:
        InvalidInput: naming ``field``: the value is not a number of that kind.
    """
    if isinstance(value, str):
        try:
            return kind(value)
        except ValueError:
            pass
    elif isinstance(value, int) and not isinstance(value, bool):
        return kind(value)
    elif isinstance(value, float) and kind is float:
        return value
    raise InvalidInput(field, value, "a whole number" if kind is int else "a number")


def read_flag(field: str, text: str | None, default: bool) -> bool:
    """A flag given as text, as a URL's query gives it: ``true`` or ``false``.

    Args:
        field: the field, as errors name it.
        text: the text given; None or empty when the flag was not given.
        default: the flag's value when it was not given.

    Raises:
        InvalidInput: naming ``field``: any other text (``maybe``, ``yes``).
    """
    if text is None or text == "":
        return default
    if text in ("true", "false"):
        return text == "true"
    raise InvalidInput(field, text, "true or false")


#: Fields that hold several values; of them, those that hold names (or numbers as names).
LIST_FIELDS = ("target", "rpy", "quat", "config", "base", "footsteps", "broken", "tasks", "cases")
NAME_LISTS = ("broken", "tasks", "cases")


@dataclass(frozen=True)
class StudyRequest:
    """``mmagents study``'s options that describe a study (without a TOML file).

    Attributes:
        robot, mobile_base, ee_frame: the robot, as for :class:`SolveRequest`.
        footsteps: the footstep set for all three footsteps, e.g. "1 5 10" (the paper's).
        tasks: paper task numbers, e.g. "1 3"; default all five.
        cases: breakdown cases, e.g. "none joints_3_4"; default the paper's three.
        epsilon: the stopping threshold [mm]; default 1.
        max_iterations: the cap per solve; default 20,000.
    """

    robot: str | None = None
    mobile_base: bool = False
    ee_frame: str | None = None
    footsteps: str | None = None
    tasks: str | None = None
    cases: str | None = None
    epsilon: float | None = None
    max_iterations: int | None = None

    def config(self, base: StudyConfig | None = None) -> StudyConfig:
        """The study: ``base`` (default the paper's) with these options applied.

        Raises:
            InvalidInput: a value that does not parse, or a task that is not a paper task
                (other tasks come from a TOML study file).
        """
        from mmagents.study import RobotSpec, StudyConfig
        from mmagents.study.grid import TaskSpec

        overrides: dict[str, object] = {
            "epsilon": self.epsilon,
            "max_iterations": self.max_iterations,
        }
        steps = parse_numbers("footsteps", self.footsteps, None, "[deg, mm, deg]")
        if steps:
            overrides.update(joint=tuple(steps), translation=tuple(steps), rotation=tuple(steps))
        if self.cases:
            overrides["cases"] = tuple(parse_names(self.cases))
        from_file = base is not None
        base = base or StudyConfig()
        if self.robot is not None or self.mobile_base or self.ee_frame is not None:
            overrides["robot"] = RobotSpec(
                self.robot or base.robot.robot, self.mobile_base, self.ee_frame
            )
        if self.tasks:
            names = parse_names(self.tasks)
            if from_file:
                overrides["tasks"] = tuple(base.task(n) for n in names)
            else:
                numbers = []
                for name in names:
                    if not name.isdigit():
                        raise InvalidInput(
                            "tasks",
                            name,
                            "paper task numbers 1-5 (other tasks come from a study file)",
                        )
                    numbers.append(paper_task(int(name)))
                overrides["tasks"] = tuple(
                    TaskSpec(str(t.number), t.target, t.configuration, t.base) for t in numbers
                )
        fields = {k: v for k, v in overrides.items() if v is not None}
        return StudyConfig(**{**base.__dict__, **fields})


Request = TypeVar("Request", SolveRequest, StudyRequest)


def from_json(kind: type[Request], fields: Any) -> Request:
    """A request from JSON fields named as the options: ``max_iterations`` or ``max-iterations``.

    List fields are text as typed on the command line, or JSON lists: of numbers (target,
    config, base, footsteps) or of names and numbers (broken, tasks, cases).

    Raises:
        InvalidInput: not an object, an unknown field, or a value of the wrong type.
    """
    if not isinstance(fields, Mapping):
        raise InvalidInput("request", fields, "a JSON object of the command's options")
    types = {f.name: str(f.type) for f in dataclasses.fields(kind)}
    values: dict[str, Any] = {}
    for key, value in fields.items():
        name = str(key).replace("-", "_")
        if name not in types:
            raise InvalidInput("field", key, f"one of: {', '.join(types)}")
        values[name] = _json_value(name, types[name], value)
    return kind(**values)


__all__ = [
    "LIST_FIELDS",
    "SolveRequest",
    "StudyRequest",
    "from_json",
    "parse_footsteps",
    "parse_names",
    "parse_numbers",
    "read_flag",
    "read_number",
]
