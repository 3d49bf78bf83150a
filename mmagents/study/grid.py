"""What a footstep study runs: the robot, the footstep grid, the tasks and breakdown cases."""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mmagents.agents.breakdown import BREAKDOWN_PRESETS
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import read_toml
from mmagents.foundation.units import MAX_ANGLE_DEG, MAX_LENGTH_MM
from mmagents.problem.paper import PAPER_CASES, PAPER_FOOTSTEP_SET, PAPER_TASKS
from mmagents.problem.pose import Orientation
from mmagents.problem.spec import DEFAULTS, OPTION_NAMES, SolveOptions, SolveSpec
from mmagents.robot.robot import Robot
from mmagents.robot.source import RobotSpec
from mmagents.scene.scene import Scene


@dataclass(frozen=True)
class TaskSpec:
    """A task: target [mm], initial configuration [deg or mm] and base ([mm], [deg])."""

    name: str
    target: tuple[float, float, float]
    configuration: tuple[float, ...] | None = None
    base: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Cell:
    """One solve of the study: a footstep combination on a task under a breakdown case."""

    joint: float
    translation: float
    rotation: float
    task: str
    case: str

    @property
    def combination(self) -> tuple[float, float, float]:
        """(joint [deg], translation [mm], rotation [deg])."""
        return (self.joint, self.translation, self.rotation)

    @property
    def key(self) -> tuple[float, float, float, str, str]:
        """What identifies the cell in a results file."""
        return (self.joint, self.translation, self.rotation, self.task, self.case)


#: The most cells a study may have (the paper's has 27 x 5 x 3 = 405): footsteps x tasks x
#: cases. Each cell is a solve; the grid is refused, naming its count, before any runs.
MAX_CELLS = 100_000
#: The most a study file may hold [bytes].
MAX_STUDY_BYTES = 1_000_000
#: The keys a ``[[tasks]]`` entry may hold.
TASK_KEYS = ("name", "target", "configuration", "base")
#: What a spreadsheet reads a cell starting with as a formula: no task name starts so.
FORMULA_STARTS = frozenset("=+-@")


def _paper_tasks() -> tuple[TaskSpec, ...]:
    return tuple(TaskSpec(str(t.number), t.target, t.configuration, t.base) for t in PAPER_TASKS)


@dataclass(frozen=True)
class StudyConfig:
    """A footstep study. The defaults are the paper's: {1, 5, 10}^3 x 5 tasks x 3 cases."""

    robot: RobotSpec = field(default_factory=RobotSpec)
    joint: tuple[float, ...] = PAPER_FOOTSTEP_SET
    translation: tuple[float, ...] = PAPER_FOOTSTEP_SET
    rotation: tuple[float, ...] = PAPER_FOOTSTEP_SET
    tasks: tuple[TaskSpec, ...] = field(default_factory=_paper_tasks)
    cases: tuple[str, ...] = PAPER_CASES
    breakdowns: Mapping[str, tuple[str | int, ...]] = field(
        default_factory=lambda: dict(BREAKDOWN_PRESETS)
    )
    #: Every solve's problem but its task: when to stop, a pose's orientation, the scene to
    #: keep clear of... (:class:`~mmagents.SolveOptions`, with solve()'s defaults).
    options: SolveOptions = DEFAULTS
    #: The scene's file, when it came from one (an input no output may overwrite).
    scene_file: Path | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        for what in ("joint", "translation", "rotation"):
            values = getattr(self, what)
            unit, bound = ("mm", MAX_LENGTH_MM) if what == "translation" else ("deg", MAX_ANGLE_DEG)
            if not values or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and 0 < v <= bound
                for v in values
            ):
                raise InvalidInput(
                    f"{what} footstep set",
                    list(values),
                    f"one or more numbers > 0 and at most {bound:g} [{unit}]",
                )
            _once(f"{what} footstep set", values)
        if not self.cases:
            raise InvalidInput("cases", [], "at least one case", field="cases")
        _once("case", self.cases, "cases")
        _once("task name", [t.name for t in self.tasks], "tasks")
        unknown = [c for c in self.cases if c not in self.breakdowns]
        if unknown:
            raise InvalidInput(
                "case", unknown[0], f"one of: {', '.join(self.breakdowns)}", field="cases"
            )
        if not self.tasks:
            raise InvalidInput("tasks", [], "at least one task")
        sizes = (len(self.joint), len(self.translation), len(self.rotation))
        count = math.prod(sizes) * len(self.tasks) * len(self.cases)
        if count > MAX_CELLS:
            raise InvalidInput(
                "study size",
                f"{count} cells",
                f"at most {MAX_CELLS} cells (it is {sizes[0]} joint x {sizes[1]} translation x "
                f"{sizes[2]} rotation footsteps x {len(self.tasks)} tasks x "
                f"{len(self.cases)} cases)",
                field="footsteps",
            )
        if not isinstance(self.options, SolveOptions):
            raise InvalidInput("options", self.options, "a SolveOptions")

    def cells(self) -> list[Cell]:
        """Every cell, in a fixed order: combination, then task, then case."""
        grid = itertools.product(self.joint, self.translation, self.rotation)
        return [
            Cell(float(j), float(t), float(r), task.name, case)
            for (j, t, r) in grid
            for task in self.tasks
            for case in self.cases
        ]

    def with_options(self, **options: Any) -> StudyConfig:
        """This study with some of its solves' options changed (:class:`~mmagents.SolveOptions`'s).

        Raises:
            InvalidInput: an unknown option, or a bad value (naming it).
        """
        SolveOptions.of(options)
        return dataclasses.replace(self, options=dataclasses.replace(self.options, **options))

    def problem(self, robot: Robot, task: TaskSpec) -> SolveSpec:
        """The problem of ``task`` for ``robot``: its target and start, the study's options.

        Raises:
            MMAgentsError: a bad value of the task (naming it) or of the options.
        """
        base = task.base if robot.base is not None else None
        return SolveSpec.from_user_units(robot, task.target, task.configuration, base, self.options)

    def task(self, name: str) -> TaskSpec:
        """The task called ``name``."""
        for task in self.tasks:
            if task.name == name:
                return task
        raise InvalidInput("task", name, f"one of: {', '.join(t.name for t in self.tasks)}")


def _once(what: str, values: Sequence[object], field: str | None = None) -> None:
    """Refuse a value given twice (a cell run twice, a task name that names two tasks)."""
    seen: set[object] = set()
    for value in values:
        if value in seen:
            raise InvalidInput(what, value, f"each {what} once (it is given twice)", field)
        seen.add(value)


def _floats(value: Any, what: str) -> tuple[float, ...]:
    if isinstance(value, str | bytes) or any(isinstance(v, bool) for v in _items(value)):
        raise InvalidInput(what, value, "a list of numbers (true and false are not numbers)")
    try:
        return tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidInput(what, value, "a list of numbers") from None


def _items(value: Any) -> list[Any]:
    """``value``'s items if it is a list or tuple, else none."""
    return list(value) if isinstance(value, list | tuple) else []


def _task(entry: Mapping[str, Any], index: int) -> TaskSpec:
    if not isinstance(entry, Mapping) or "target" not in entry:
        raise InvalidInput(f"tasks[{index}]", entry, "a table with target = [x, y, z] [mm]")
    unknown = sorted(str(key) for key in entry if key not in TASK_KEYS)
    if unknown:
        raise InvalidInput(f"tasks[{index}] key", unknown[0], f"one of: {', '.join(TASK_KEYS)}")
    target = _floats(entry["target"], f"tasks[{index}].target")
    if len(target) != 3:
        raise InvalidInput(f"tasks[{index}].target", list(target), "3 numbers [mm]")
    configuration = (
        _floats(entry["configuration"], "configuration") if "configuration" in entry else None
    )
    base = _floats(entry["base"], "base") if "base" in entry else None
    if base is not None and len(base) != 3:
        raise InvalidInput(
            f"tasks[{index}].base", list(base), "3 numbers: x [mm], y [mm], theta [deg]"
        )
    name = entry.get("name", index + 1)
    if isinstance(name, bool) or not isinstance(name, str | int) or not str(name).strip():
        raise InvalidInput(f"tasks[{index}].name", name, "a non-empty text or a whole number")
    name = str(name)
    if name.lstrip()[:1] in FORMULA_STARTS:
        raise InvalidInput(
            f"tasks[{index}].name",
            name,
            "a name that does not start with =, +, - or @ (results.csv would hand it to a "
            "spreadsheet as a formula)",
        )
    return TaskSpec(name, (target[0], target[1], target[2]), configuration, base)


def load_config(path: str | Path, **overrides: Any) -> StudyConfig:
    """Read a study from a TOML file; keyword ``overrides`` win over the file.

    Keys (all optional): ``robot``, ``mobile_base``, ``ee_frame``, ``footsteps`` (one set
    for all three) or ``joint`` / ``translation`` / ``rotation``, ``cases``, a
    ``[breakdowns]`` table (case name -> broken joints), ``[[tasks]]`` entries with
    ``name``, ``target``, ``configuration``, ``base``; and every solve's options, by
    :class:`~mmagents.SolveOptions`'s names and units: ``epsilon`` [mm],
    ``max_iterations``, ``restarts``, ``seed``, ``rpy`` [deg] or ``quat`` (the
    ``orientation`` of a pose target), ``epsilon_rot`` [deg], ``pose_weight`` [mm/rad],
    ``free_axis``, ``scene`` (a scene file, its path relative to the study file's folder,
    or its tables inline: ``[[scene.box]]``, ...; :meth:`~mmagents.Scene.from_dict`),
    ``margin`` [mm], ``self_collision`` and ``srdf`` (a path relative to the folder).
    Overrides are the study's fields, or the options by name.

    Raises:
        InvalidInput: the file cannot be read, or a value of it is bad (field ``config``,
            the key and the file named in the message); or an override is bad (its field).
    """
    try:
        config = _from_file(path)
    except InvalidInput as error:
        where = f"{error.what} in {path}" if error.what != "study file" else error.what
        raise InvalidInput(where, error.value, error.expected, field="config") from None
    given = {k: v for k, v in overrides.items() if v is not None}
    valid = (*(f.name for f in dataclasses.fields(StudyConfig)), *OPTION_NAMES)
    unknown = [k for k in given if k not in valid]
    if unknown:
        raise InvalidInput("option", unknown[0], f"one of: {', '.join(valid)}")
    options = {k: given.pop(k) for k in list(given) if k in OPTION_NAMES}
    config = config.with_options(**options) if options else config
    return dataclasses.replace(config, **given) if given else config


#: The keys a study file may hold.
STUDY_KEYS = (
    "robot",
    "mobile_base",
    "ee_frame",
    "footsteps",
    "joint",
    "translation",
    "rotation",
    "cases",
    "breakdowns",
    "tasks",
    *(name for name in OPTION_NAMES if name != "orientation"),
    "rpy",
    "quat",
)


def _from_file(path: str | Path) -> StudyConfig:
    # A regular file within its bound (never /dev/zero), UTF-8, TOML not nested too deep.
    data = read_toml(path, "study file", MAX_STUDY_BYTES)
    unknown = sorted(set(data) - set(STUDY_KEYS))
    if unknown:
        raise InvalidInput("study file key", unknown[0], f"one of: {', '.join(sorted(STUDY_KEYS))}")
    fields: dict[str, Any] = {"robot": _robot(data)}
    common = _floats(data["footsteps"], "footsteps") if "footsteps" in data else None
    for what in ("joint", "translation", "rotation"):
        if what in data:
            fields[what] = _floats(data[what], what)
        elif common is not None:
            fields[what] = common
    if "tasks" in data:
        if not isinstance(data["tasks"], list):
            raise InvalidInput("tasks", data["tasks"], "[[tasks]] tables")
        fields["tasks"] = tuple(_task(entry, i) for i, entry in enumerate(data["tasks"]))
    breakdowns = dict(BREAKDOWN_PRESETS)
    given = data.get("breakdowns", {})
    if not isinstance(given, Mapping) or not all(isinstance(v, list) for v in given.values()):
        raise InvalidInput("breakdowns", given, "a table: case name = [joint names or indices]")
    breakdowns.update({str(k): tuple(v) for k, v in given.items()})
    fields["breakdowns"] = breakdowns
    if "cases" in data:
        if not isinstance(data["cases"], list):
            raise InvalidInput("cases", data["cases"], "a list of case names")
        fields["cases"] = tuple(str(c) for c in data["cases"])
    options = {k: data[k] for k in OPTION_NAMES if k in data}  # checked by SolveOptions
    folder = Path(path).parent
    if "scene" in data:
        options["scene"] = _scene(data["scene"], folder)
        if isinstance(data["scene"], str):
            fields["scene_file"] = folder / data["scene"]
    if isinstance(options.get("srdf"), str):
        options["srdf"] = str(folder / options["srdf"])
    options.update(_orientation(data))
    return StudyConfig(**fields, options=SolveOptions(**options))


def _orientation(data: Mapping[str, Any]) -> dict[str, Any]:
    """A study file's ``rpy`` [deg] or ``quat``, as the ``orientation`` option; none without."""
    given = [key for key in ("rpy", "quat") if key in data]
    if len(given) > 1:
        raise InvalidInput("quat", data["quat"], "no quat with rpy (one orientation)")
    if not given:
        return {}
    key = given[0]
    values = _floats(data[key], key)
    make = Orientation.from_rpy if key == "rpy" else Orientation.from_quaternion
    try:
        return {"orientation": make(list(values))}
    except InvalidInput as error:
        raise InvalidInput(key, error.value, error.expected) from None


def _robot(data: Mapping[str, Any]) -> RobotSpec:
    """The study file's robot: ``robot`` and ``ee_frame`` texts, ``mobile_base`` a boolean."""
    robot, mobile_base, ee_frame = (
        data.get("robot", "robuter_ulm"),
        data.get("mobile_base", False),
        data.get("ee_frame"),
    )
    if not isinstance(robot, str) or not robot:
        raise InvalidInput("robot", robot, "a bundled robot's name or a URDF path (a text)")
    if not isinstance(mobile_base, bool):
        raise InvalidInput("mobile_base", mobile_base, "true or false (a TOML boolean)")
    if ee_frame is not None and not isinstance(ee_frame, str):
        raise InvalidInput("ee_frame", ee_frame, "a frame's name (a text)")
    return RobotSpec(robot, mobile_base, ee_frame)


def _scene(value: Any, folder: Path) -> Scene:
    """A study's ``scene``: a scene file's path (from the study's folder), or its tables."""
    if isinstance(value, str):
        return Scene.load(folder / value)
    if isinstance(value, Mapping):
        return Scene.from_dict(value)
    raise InvalidInput("scene", value, "a scene file's path, or [[scene.box]] ... tables")


def check_tasks(config: StudyConfig, robot: Robot, cases: Sequence[str] | None = None) -> None:
    """Fail early, in the calling process, on a task or case the robot cannot take.

    Each task is checked as its solves will check it (its target, configuration and base),
    and its start against the scene; each case's breakdown against the robot's joints.

    Raises:
        MMAgentsError: naming the task (``task reach: target``) or the case.
    """
    from mmagents.agents.breakdown import Breakdown
    from mmagents.scene.collisions import InCollision
    from mmagents.solving.solve import checked_world

    for task in config.tasks:
        try:
            spec = config.problem(robot, task)
        except InvalidInput as error:
            raise InvalidInput(
                f"task {task.name} {error.what}", error.value, error.expected, field="tasks"
            ) from None
        try:
            checked_world(robot, spec)
        except InCollision as error:
            where = f"task {task.name}: "
            raise InCollision(error.pair, error.distance_mm, error.margin_mm, where) from None
    for case in cases or config.cases:
        Breakdown.parse(robot, config.breakdowns[case])
