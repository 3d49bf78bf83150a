"""A solve or a study as the CLI's options or the app's fields: read once for both.

``mmagents solve-target`` and the app's ``POST /api/solve`` take the same fields and reach
the agents through :class:`SolveRequest`, which makes the problem (a
:class:`~mmagents.SolveSpec`) of them, so equal fields give equal Solutions and equal
errors. The CLI parses its text (``"0 60 0 0 32 0"``, commas allowed) with
:func:`parse_numbers`; the app's JSON numbers and lists are read as they are
(:func:`from_json`). Errors name the field at fault as data
(:attr:`~mmagents.MMAgentsError.field`: ``target``, ``configuration``, ``footsteps``...);
the CLI says its option, the app its form field.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar, cast

from mmagents.agents.footsteps import PAPER_FOOTSTEPS, Footsteps
from mmagents.agents.policies import POLICIES
from mmagents.foundation.errors import InvalidInput
from mmagents.problem.paper import paper_task
from mmagents.problem.pose import Orientation
from mmagents.problem.spec import DEFAULTS, SolveOptions, SolveSpec, world_spec
from mmagents.robot.robot import Robot
from mmagents.robot.source import RobotSpec
from mmagents.scene.collisions import World
from mmagents.scene.scene import Scene
from mmagents.solving.choose import RuntimeOptions
from mmagents.solving.solve import solve_spec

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
    """A solve as ``mmagents solve-target``'s options or the app's fields give it.

    The problem's own options are one :class:`~mmagents.SolveOptions` (the CLI's options and
    the app's fields of those names); the rest is the robot, the start, the orientation and
    the scene as given, the team and the runtime. :meth:`problem` makes the
    :class:`~mmagents.SolveSpec`.

    Attributes:
        robot: a bundled robot name or a URDF path (read as any untrusted URDF).
        mobile_base: put a planar base under a fixed-base robot.
        ee_frame: the end-effector frame; None picks the arm's tool-like frame.
        task: a paper task, 1-5: its target, configuration and base, unless given.
        target: (x, y, z) [mm].
        configuration: joint values [deg] ([mm] for prismatic joints), all or the chain's.
        base: (x [mm], y [mm], theta [deg]).
        rpy: for a pose target, (roll, pitch, yaw) [deg] (URDF's rpy).
        quat: for a pose target, (w, x, y, z) (a quaternion; instead of ``rpy``).
        scene: a scene file (TOML, see :mod:`mmagents.scene.scene`) to keep clear of.
        obstacles: more obstacles (the app's boxes).
        options: the problem's other options; its ``orientation`` and ``scene`` are the
            fields above.
        footsteps: the team's footsteps and policy.
        broken: broken agents: joint names, 1-based indices, ``base``, or a preset.
        trace: keep every message (``Solution.trace``).
        runtime, xmpp, remote_agents, team, round_timeout: where the agents run (see
            :class:`~mmagents.solving.choose.RuntimeOptions`).
    """

    robot: str = "robuter_ulm"
    mobile_base: bool = False
    ee_frame: str | None = None
    task: int | None = None
    target: tuple[float, ...] | None = None
    configuration: tuple[float, ...] | None = None
    base: tuple[float, ...] | None = None
    rpy: tuple[float, ...] | None = None
    quat: tuple[float, ...] | None = None
    scene: str | None = None
    obstacles: Scene | None = None
    options: SolveOptions = DEFAULTS
    footsteps: Footsteps = PAPER_FOOTSTEPS
    broken: tuple[str | int, ...] = ()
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

    def start(self, robot: Robot) -> tuple[list[float] | None, list[float] | None]:
        """The start's configuration [deg] and base ([mm], [deg]): as given, else the task's."""
        paper = paper_task(self.task) if self.task is not None else None
        configuration = _listed(self.configuration) or (
            list(paper.configuration) if paper else None
        )
        base = _listed(self.base) or (list(paper.base) if paper and robot.base else None)
        return configuration, base

    def target_mm(self) -> list[float]:
        """The target [mm]: as given, else the task's.

        Raises:
            InvalidInput: no target nor task.
        """
        paper = paper_task(self.task) if self.task is not None else None
        target = _listed(self.target) or (list(paper.target) if paper else None)
        if target is None:
            raise InvalidInput("target", None, "X Y Z [mm], or a paper task 1..5")
        return target

    def problem(self, robot: Robot) -> SolveSpec:
        """The problem this request describes, for ``robot``.

        Raises:
            MMAgentsError: a bad value (naming its field), or no target nor task.
        """
        target = self.target_mm()
        configuration, base = self.start(robot)
        options = self.solve_options()
        pose_options = {"pose_weight": options.pose_weight, "free_axis": options.free_axis}
        _check_pose_options(options.orientation is not None, pose_options)
        return SolveSpec.from_user_units(robot, target, configuration, base, options)

    def solve_options(self) -> SolveOptions:
        """:attr:`options` with the orientation and the scene of this request's fields."""
        return dataclasses.replace(
            self.options, orientation=self.orientation(), scene=self.scene_of()
        )

    def scene_of(self) -> Scene | None:
        """The obstacles of ``scene`` (a file) and ``obstacles``; None for neither.

        Raises:
            InvalidInput: a bad file (naming the object and field), or an obstacle named twice.
        """
        if self.scene is None and self.obstacles is None:
            return None
        found = Scene.load(self.scene) if self.scene is not None else Scene()
        if self.obstacles is not None:
            found = Scene([*found, *self.obstacles])
        return found

    def world(self, robot: Robot) -> World | None:
        """The checks of the request's scene for ``robot`` (built once); None without one.

        The start is not checked: a page shows a start in collision, in red.

        Raises:
            InvalidInput: a bad scene, margin or SRDF (naming it).
        """
        spec = world_spec(robot, self.solve_options())
        return None if spec is None else World.of(robot, spec)

    def orientation(self) -> Orientation | None:
        """The pose target's orientation from ``rpy`` or ``quat``; None for a position.

        Raises:
            InvalidInput: naming ``rpy`` or ``quat``: both given, or not an orientation.
        """
        if self.rpy is not None and self.quat is not None:
            raise InvalidInput("quat", _text(self.quat), "no --quat with --rpy (one orientation)")
        for field, values, make in (
            ("rpy", self.rpy, Orientation.from_rpy),
            ("quat", self.quat, Orientation.from_quaternion),
        ):
            if values is not None:
                try:
                    return make(list(values))
                except InvalidInput as error:
                    raise InvalidInput(field, error.value, error.expected) from None
        return None

    def run(
        self,
        robot: Robot | None = None,
        *,
        progress: Callable[[int, float], None] | None = None,
        password: str | None = None,
        ca: str | None = None,
        insecure: bool = False,
    ) -> Solution:
        """Solve: what ``mmagents solve-target`` runs for these options."""
        robot = robot or self.load_robot()
        runtime = RuntimeOptions(
            runtime=self.runtime,
            record_trace=self.trace,
            round_timeout=self.round_timeout,
            xmpp=self.xmpp,
            remote_agents=self.remote_agents,
            team=self.team,
            password=password,
            ca=ca,
            insecure=insecure,
        )
        spec = self.problem(robot)
        return solve_spec(
            robot,
            spec,
            footsteps=self.footsteps,
            broken=self.broken,
            progress=progress,
            runtime=runtime,
        )


def _check_pose_options(pose: bool, options: Mapping[str, Any]) -> None:
    """Refuse a pose target's options given without one.

    ``options`` holds those given: ``pose_weight`` and ``free_axis``, and ``epsilon_rot``
    where the fields say whether it was given (the app's), as the CLI refuses them all.

    Raises:
        InvalidInput: naming the option, as the CLI does (before its value is checked).
    """
    for name in ("epsilon_rot", "pose_weight", "free_axis"):
        if not pose and options.get(name) is not None:
            raise InvalidInput(name, options[name], "none without rpy or quat (a pose target)")


def _listed(values: tuple[float, ...] | None) -> list[float] | None:
    return None if values is None else list(values)


def _text(values: tuple[float, ...]) -> str:
    """A list field's values as the CLI joins what was typed (``1,0,0,0``)."""
    return ",".join(f"{v:g}" for v in values)


def numbers_of(field: str, value: Any, count: int | None, unit: str) -> tuple[float, ...] | None:
    """A list field's numbers, from text (``"0 60 0"``, commas allowed) or a JSON list.

    Raises:
        InvalidInput: naming ``field``: not numbers, or not ``count`` of them.
    """
    if value is None:
        return None
    if isinstance(value, str):
        parsed = parse_numbers(field, value, count, unit)
        return None if parsed is None else tuple(parsed)
    expected = f"{count} numbers {unit}" if count else f"numbers {unit}"
    if not isinstance(value, list) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value
    ):
        raise InvalidInput(field, value, f"text or a list of numbers ({expected})")
    if not value or (count is not None and len(value) != count):
        raise InvalidInput(field, ",".join(repr(v) for v in value), expected)  # as the CLI's
    return tuple(float(v) for v in value)


def names_of(field: str, value: Any) -> tuple[str | int, ...]:
    """A names field's items, from text (commas or spaces) or a JSON list of names and numbers.

    Numbers stay numbers (1-based indices); numbers in text stay text, as the CLI reads them.

    Raises:
        InvalidInput: naming ``field``: neither.
    """
    if value is None:
        return ()
    if isinstance(value, str):
        return tuple(parse_names(value))
    if isinstance(value, list) and all(
        isinstance(v, str | int) and not isinstance(v, bool) for v in value
    ):
        return tuple(str(v) for v in value)
    raise InvalidInput(field, value, "text or a list of names and numbers")


def footsteps_from_json(value: Any) -> Footsteps:
    """Footsteps from JSON: a policy, ``J T R`` text, [J, T, R] or an object of both.

    The text is read as the CLI's (:func:`parse_footsteps`); the list is (joint [deg],
    translation [mm], rotation [deg]); the object is ``{"policy": ..., "joint": ...,
    "translation": ..., "rotation": ...}``, each key optional.

    Raises:
        InvalidInput: naming ``footsteps`` (or ``footsteps.KEY``) and the forms.
    """
    if value is None:
        return PAPER_FOOTSTEPS
    if isinstance(value, str):
        return parse_footsteps(value)
    if isinstance(value, list):
        steps = numbers_of("footsteps", value, 3, "J [deg] T [mm] R [deg]") or ()
        return Footsteps.of(steps)
    if isinstance(value, Mapping):
        keys = ("policy", "joint", "translation", "rotation")
        unknown = sorted(str(k) for k in value if k not in keys)
        if unknown:
            raise InvalidInput("footsteps key", unknown[0], f"one of: {', '.join(keys)}")
        policy = value.get("policy", "fixed")
        if policy not in POLICIES:
            raise InvalidInput("footsteps.policy", policy, f"one of: {', '.join(POLICIES)}")
        sizes = {k: read_number(f"footsteps.{k}", value[k], float) for k in keys[1:] if k in value}
        if sizes and not POLICIES[policy].takes_footsteps:
            kind = POLICIES[policy]
            raise InvalidInput("footsteps", dict(value), f"{kind.name!r} alone: {kind.summary}")
        return Footsteps(**sizes, policy=policy)  # type: ignore[arg-type]
    raise InvalidInput(
        "footsteps", value, "a policy, J T R text, [J, T, R] or an object of policy and steps"
    )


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
    if kind.startswith("str") and name not in LIST_FIELDS and not isinstance(value, str):
        raise InvalidInput(name, value, "text")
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

        overrides: dict[str, object] = {}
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
        options = {"epsilon": self.epsilon, "max_iterations": self.max_iterations}
        config = StudyConfig(**{**base.__dict__, **fields})
        return config.with_options(**{k: v for k, v in options.items() if v is not None})


Request = TypeVar("Request", SolveRequest, StudyRequest)


def from_json(kind: type[Request], fields: Any) -> Request:
    """A request from JSON fields named as the options: ``max_iterations`` or ``max-iterations``.

    For a :class:`SolveRequest`, numbers are read as JSON numbers (or their text) and list
    fields as JSON lists or text as typed on the command line (:func:`solve_request_of`).

    Raises:
        InvalidInput: not an object, an unknown field, or a value of the wrong type.
    """
    if not isinstance(fields, Mapping):
        raise InvalidInput("request", fields, "a JSON object of the command's options")
    named = {str(key).replace("-", "_"): value for key, value in fields.items()}
    if kind is SolveRequest:
        return cast("Request", solve_request_of(named, {str(k): k for k in fields}))
    types = {f.name: str(f.type) for f in dataclasses.fields(kind)}
    values: dict[str, Any] = {}
    for key, value in fields.items():
        name = str(key).replace("-", "_")
        if name not in types:
            raise InvalidInput("field", key, f"one of: {', '.join(types)}")
        values[name] = _json_value(name, types[name], value)
    return kind(**values)


#: The app's fields of a solve that are not the problem's options, by kind.
SOLVE_FIELDS = {
    "robot": "str",
    "mobile_base": "bool",
    "ee_frame": "str | None",
    "task": "int | None",
    "target": "numbers",
    "configuration": "numbers",
    "base": "numbers",
    "rpy": "numbers",
    "quat": "numbers",
    "scene": "str | None",
    "scene_text": "scene text",
    "obstacles": "scene tables",
    "footsteps": "footsteps",
    "broken": "names",
    "trace": "bool",
    "runtime": "str",
    "xmpp": "str | None",
    "remote_agents": "bool",
    "team": "str | None",
    "round_timeout": "float | None",
}
#: How many numbers a list field holds, and their unit (None: any number of them).
_COUNTS = {
    "target": (3, "[mm]"),
    "configuration": (None, "[deg]"),
    "base": (3, "X [mm] Y [mm] THETA [deg]"),
    "rpy": (3, "ROLL PITCH YAW [deg]"),
    "quat": (4, "W X Y Z"),
}


def solve_request_of(
    fields: Mapping[str, Any], keys: Mapping[str, Any] | None = None
) -> SolveRequest:
    """A :class:`SolveRequest` from the app's fields (names with ``_``).

    The problem's options are :class:`~mmagents.SolveOptions`'s fields (but ``orientation``
    and ``scene``, given as ``rpy``/``quat`` and ``scene``/``obstacles``), each read by its
    type; ``config`` is ``configuration``'s short name.

    Raises:
        InvalidInput: an unknown field, or a value of the wrong type.
    """
    options: dict[str, Any] = {}
    values: dict[str, Any] = {}
    obstacles: list[Scene] = []
    option_types = {
        f.name: str(f.type) for f in dataclasses.fields(SolveOptions) if f.name not in SHAPED
    }
    for given, value in fields.items():
        name = "configuration" if given == "config" else given
        if name == "configuration" and {"config", "configuration"} <= set(fields):
            raise InvalidInput(name, "config", "one of config or configuration, not both")
        if name in option_types:
            options[name] = _json_value(name, option_types[name], value)
        elif name not in SOLVE_FIELDS:
            shown = (keys or {}).get(given, given)
            valid = ", ".join((*SOLVE_FIELDS, *option_types))
            raise InvalidInput("field", shown, f"one of: {valid}")
        elif SOLVE_FIELDS[name] == "numbers":
            count, unit = _COUNTS[name]
            if isinstance(value, str):  # as the shell splits it and the CLI joins it
                value = ",".join(value.replace(",", " ").split())
            values[name] = numbers_of(name, value, count, unit)
        elif name == "footsteps":
            values[name] = footsteps_from_json(value)
        elif name == "broken":
            values[name] = names_of(name, value)
        elif name == "scene_text":
            if value is not None:
                obstacles.append(Scene.loads(_json_value(name, "str", value)))
        elif name == "obstacles":
            if value is not None:
                if not isinstance(value, Mapping):
                    raise InvalidInput(name, value, "a scene's tables: {box: [...], ...}")
                obstacles.append(Scene.from_dict(value))
        else:
            values[name] = _json_value(name, SOLVE_FIELDS[name], value)
    if obstacles:
        values["obstacles"] = Scene([body for scene in obstacles for body in scene])
    _check_pose_options(values.get("rpy") is not None or values.get("quat") is not None, options)
    return SolveRequest(**values, options=SolveOptions(**options))


#: SolveOptions' fields a request gives by other fields: ``rpy``/``quat``, ``scene``.
SHAPED = ("orientation", "scene")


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
