"""A robot's world: boxes, spheres and cylinders, in the paper's units (mm, deg).

A scene is a list of fixed obstacles in the world frame. Written in TOML, one table array
per kind::

    [[box]]
    name = "table"               # optional; shown in errors and collision reports
    size = [500, 800, 40]        # mm, along its own x, y, z
    position = [450, 0, -100]    # its centre, mm
    rpy = [0, 0, 0]              # deg, optional (URDF's roll, pitch, yaw)
    [[sphere]]
    radius = 80
    position = [300, 300, 200]
    [[cylinder]]                 # its axis along its own z
    radius = 60
    length = 400
    position = [0, 700, 200]

:meth:`Scene.load` reads one; a bad one raises :class:`~mmagents.foundation.errors.InvalidInput`
naming the object and the field (``box 'table': size``). Inside, every length is in
metres and every angle in radians, as in the rest of the library's internals.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import read_bounded, read_toml
from mmagents.foundation.units import length_to_si, limit_of, m_to_mm, point_to_si, real

if TYPE_CHECKING:
    from numpy.typing import NDArray

#: The kinds of object a scene holds, and the size fields of each [mm].
KINDS: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
}
#: The largest scene file read [bytes], and the most objects a scene may hold (each is
#: checked against every robot body).
MAX_SCENE_BYTES = 1_000_000
MAX_OBSTACLES = 1_000
#: The largest SRDF file read [bytes].
MAX_SRDF_BYTES = 1_000_000
#: Fields every object may have besides its size.
COMMON = ("name", "position", "rpy")


@dataclass(frozen=True)
class Obstacle:
    """One fixed obstacle of a scene.

    Attributes:
        kind: "box", "sphere" or "cylinder".
        name: its name (given, or ``kind`` and its number: ``box 2``).
        dimensions: a box's size (x, y, z), a sphere's radius, a cylinder's radius and
            length [m].
        placement: its pose in the world (its centre; a cylinder's axis along its z).
        named: whether ``name`` was given (else it is the kind's count).
    """

    kind: str
    name: str
    dimensions: tuple[float, ...]
    placement: pin.SE3
    named: bool = True

    @property
    def label(self) -> str:
        """How errors and reports name it: ``box 'table'``, or ``box 2`` unnamed."""
        return f"{self.kind} {self.name!r}" if self.named else f"{self.kind} {self.name}"

    @property
    def position_mm(self) -> NDArray[np.float64]:
        """Its centre in the world [mm]."""
        return m_to_mm(self.placement.translation)

    def distances(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """How far each point (rows, world frame [m]) is from it [m]; negative inside.

        Exact outside; inside, minus the depth to its nearest face (a sphere's, a box's
        or a cylinder's side or cap).
        """
        local = (points - self.placement.translation) @ self.placement.rotation
        if self.kind == "sphere":
            return np.linalg.norm(local, axis=1) - self.dimensions[0]
        if self.kind == "box":
            excess = np.abs(local) - 0.5 * np.array(self.dimensions)
        else:
            radius, length = self.dimensions
            radial = np.linalg.norm(local[:, :2], axis=1) - radius
            excess = np.stack([radial, np.abs(local[:, 2]) - 0.5 * length], axis=1)
        outside = np.linalg.norm(np.maximum(excess, 0.0), axis=1)
        return outside + np.minimum(excess.max(axis=1), 0.0)


class Scene:
    """Fixed obstacles in the world frame (boxes, spheres, cylinders).

    Build one with :meth:`Scene.load` (a TOML file), :meth:`Scene.from_dict`, or
    ``Scene()`` and :meth:`add`.
    """

    def __init__(self, obstacles: Iterable[Obstacle] = ()) -> None:
        self.obstacles: list[Obstacle] = []
        if isinstance(obstacles, str | bytes | Mapping) or not isinstance(obstacles, Iterable):
            raise InvalidInput("scene", obstacles, "obstacles (Scene.load reads a file)")
        for obstacle in obstacles:
            if not isinstance(obstacle, Obstacle):
                raise InvalidInput("scene", obstacle, "an Obstacle (Scene.add makes one)")
            self._append(obstacle)

    @classmethod
    def load(cls, path: str | Path) -> Scene:
        """The scene a TOML file describes.

        Raises:
            InvalidInput: the file is missing or not TOML, or an object is bad (naming it
                and the field).
        """
        if not isinstance(path, str | os.PathLike) or isinstance(path, bytes):
            raise InvalidInput("scene file", path, "a path to a TOML file", field="scene")
        where = Path(path)
        # A regular file within its bound (a folder, /dev/zero, a pipe: never read), TOML.
        table = read_toml(where, "scene file", MAX_SCENE_BYTES, field="scene")
        try:
            return cls.from_dict(table)
        except InvalidInput as error:  # the object's error, and the file it is in
            raise InvalidInput(
                f"{where}: {error.what}", error.value, error.expected, field="scene"
            ) from None

    @classmethod
    def loads(cls, text: str) -> Scene:
        """The scene a TOML text describes (a scene file's contents).

        Raises:
            InvalidInput: over ``MAX_SCENE_BYTES``, not TOML, or an object is bad.
        """
        if not isinstance(text, str):
            raise InvalidInput("scene", text, "a scene file's text (TOML)", field="scene")
        if len(text) > MAX_SCENE_BYTES:
            raise InvalidInput(
                "scene", f"{len(text)} characters", f"at most {MAX_SCENE_BYTES}", field="scene"
            )
        try:
            table = tomllib.loads(text)
        except (tomllib.TOMLDecodeError, RecursionError) as exc:  # RecursionError: too deep
            raise InvalidInput("scene", text, f"TOML ({exc})", field="scene") from None
        return cls.from_dict(table)

    @classmethod
    def from_dict(cls, table: Mapping[str, Any]) -> Scene:
        """The scene of a parsed TOML table: ``{"box": [{...}, ...], "sphere": [...]}``.

        Raises:
            InvalidInput: not such a table, or an object is bad (naming it and the field).
        """
        if not isinstance(table, Mapping):
            raise InvalidInput(
                "scene",
                table,
                f"a table of {', '.join(KINDS)} lists (a parsed scene file)",
                field="scene",
            )
        unknown = sorted(str(key) for key in table if key not in KINDS)
        if unknown:
            raise InvalidInput("scene", unknown[0], f"tables of {', '.join(KINDS)}", field="scene")
        scene = cls()
        count = sum(len(v) for v in table.values() if isinstance(v, list))
        if count > MAX_OBSTACLES:
            raise InvalidInput(
                "scene", f"{count} objects", f"at most {MAX_OBSTACLES} objects", field="scene"
            )
        for kind in KINDS:
            entries = table.get(kind, [])
            if not isinstance(entries, list):
                raise InvalidInput(
                    "scene", kind, f"[[{kind}]] tables, each one {kind}", field="scene"
                )
            for entry in entries:
                if not isinstance(entry, Mapping) or not all(isinstance(k, str) for k in entry):
                    raise InvalidInput("scene", entry, f"a [[{kind}]] table", field="scene")
                scene.add(kind, **dict(entry))
        return scene

    def add(
        self,
        kind: str,
        position: Sequence[float] = (0.0, 0.0, 0.0),
        rpy: Sequence[float] = (0.0, 0.0, 0.0),
        name: str | None = None,
        **sizes: Any,
    ) -> Obstacle:
        """Add one obstacle; its sizes and position in [mm], its rpy in [deg].

        ``scene.add("box", size=[500, 800, 40], position=[450, 0, -100], name="table")``.

        Raises:
            InvalidInput: an unknown kind or field, a size that is not > 0, a value that is
                not finite; the message names the object and the field.
        """
        if not isinstance(kind, str) or kind not in KINDS:
            raise InvalidInput("scene object", kind, f"one of: {', '.join(KINDS)}", field="scene")
        named = name if name is not None else f"{self._count(kind) + 1}"
        label = f"{kind} {name!r}" if name is not None else f"{kind} {named}"
        if name is not None and (not isinstance(name, str) or not name.strip()):
            raise InvalidInput(f"{kind}: name", name, "a non-empty string", field="scene")
        fields = KINDS[kind]
        for field in sizes:
            if field not in fields:
                choices = ", ".join((*fields, *COMMON))
                raise InvalidInput(f"{label}: field", field, f"one of: {choices}", field="scene")
        missing = [field for field in fields if field not in sizes]
        if missing:
            raise InvalidInput(
                f"{label}: {missing[0]}", "(missing)", _what(kind, missing[0]), field="scene"
            )
        dimensions: list[float] = []
        for field in fields:
            count = 3 if (kind, field) == ("box", "size") else 1
            values = _numbers(label, field, sizes[field], count)
            if any(v <= 0.0 for v in values):
                raise InvalidInput(
                    f"{label}: {field}", sizes[field], _what(kind, field), field="scene"
                )
            dimensions.extend(length_to_si(v) for v in values)
        centre = _numbers(label, "position", position, 3)
        angles = _numbers(label, "rpy", rpy, 3)
        rotation = pin.rpy.rpyToMatrix(*(math.radians(a) for a in angles))
        placement = pin.SE3(rotation, np.array(point_to_si(centre)))
        return self._append(
            Obstacle(kind, named, tuple(dimensions), placement, named=name is not None)
        )

    def _count(self, kind: str) -> int:
        return sum(1 for obstacle in self.obstacles if obstacle.kind == kind)

    def _append(self, obstacle: Obstacle) -> Obstacle:
        if any(o.kind == obstacle.kind and o.name == obstacle.name for o in self.obstacles):
            raise InvalidInput(
                f"{obstacle.kind}: name", obstacle.name, "a name of its own", field="scene"
            )
        self.obstacles.append(obstacle)
        return obstacle

    def key(self) -> tuple[tuple[str, str, tuple[float, ...], bytes], ...]:
        """What the scene holds, as a value: equal keys, equal obstacles.

        A scene grows (:meth:`add`); what was built from it is rebuilt when this changes.
        """
        return tuple(
            (o.kind, o.name, o.dimensions, o.placement.homogeneous.tobytes())
            for o in self.obstacles
        )

    def to_si(self) -> list[dict[str, Any]]:
        """The obstacles as JSON-ready dicts in SI: sizes [m], each pose a 4x4 matrix.

        What a CFP carries to agents served elsewhere; :meth:`from_si` reads it back bit
        for bit.
        """
        return [
            {
                "kind": o.kind,
                "name": o.name,
                "dimensions_m": list(o.dimensions),
                "placement": o.placement.homogeneous.flatten().tolist(),
                "named": o.named,
            }
            for o in self.obstacles
        ]

    @classmethod
    def from_si(cls, items: Sequence[Mapping[str, Any]]) -> Scene:
        """The scene of :meth:`to_si`'s dicts.

        Raises:
            ValueError, TypeError, KeyError: not such dicts (an unknown kind, sizes not
                > 0, a pose that is not a rigid one, too many objects).
        """
        if len(items) > MAX_OBSTACLES:
            raise ValueError(f"{len(items)} obstacles; at most {MAX_OBSTACLES}")
        obstacles = []
        for item in items:
            kind, name = str(item["kind"]), str(item["name"])
            dimensions = tuple(float(v) for v in item["dimensions_m"])
            count = 3 if kind == "box" else len(KINDS.get(kind, ()))
            if (
                kind not in KINDS
                or len(dimensions) != count
                or not all(math.isfinite(v) and v > 0.0 for v in dimensions)
            ):
                raise ValueError(f"obstacle: {item!r:.80}")
            matrix = np.array([float(v) for v in item["placement"]]).reshape(4, 4)
            rotation = matrix[:3, :3]
            rigid = np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) and np.array_equal(
                matrix[3], [0.0, 0.0, 0.0, 1.0]
            )
            if not (np.isfinite(matrix).all() and rigid):
                raise ValueError(f"obstacle {name!r}: placement {matrix.tolist()!r:.80}")
            named = item.get("named", True)
            if not isinstance(named, bool):
                raise ValueError(f"obstacle {name!r}: named {named!r}")
            obstacles.append(Obstacle(kind, name, dimensions, pin.SE3(matrix), named))
        return cls(obstacles)

    def __len__(self) -> int:
        return len(self.obstacles)

    def __iter__(self) -> Any:
        return iter(self.obstacles)

    def __repr__(self) -> str:
        return f"Scene({', '.join(o.label for o in self.obstacles)})"


def _what(kind: str, field: str) -> str:
    """What a size field must be, in words."""
    if (kind, field) == ("box", "size"):
        return "three lengths > 0 [mm] (x, y, z)"
    return "a length > 0 [mm]"


def _numbers(label: str, field: str, value: Any, count: int) -> list[float]:
    """``value`` as ``count`` finite numbers within their unit's bound, or an error naming them.

    Python's numbers or NumPy's (scalars, arrays) are taken alike.
    """
    if isinstance(value, np.ndarray):
        value = value.tolist()
    items = [value] if count == 1 and not isinstance(value, (list, tuple)) else value
    unit = "[deg]" if field == "rpy" else "[mm]"
    expected = f"{count} finite number{'s' if count > 1 else ''} {unit}"
    if not isinstance(items, (list, tuple)) or len(items) != count:
        raise InvalidInput(f"{label}: {field}", value, expected, field="scene")
    numbers: list[float] = []
    for item in items:
        number = real(item)
        if number is None or not math.isfinite(number):
            raise InvalidInput(f"{label}: {field}", value, expected, field="scene")
        if abs(number) > limit_of(unit):
            raise InvalidInput(
                f"{label}: {field}",
                value,
                f"{expected.rsplit(' ', 1)[0]} within +-{limit_of(unit):g} {unit}",
                field="scene",
            )
        numbers.append(number)
    return numbers


#: The default least clearance to a scene [mm]: a solve's, the CLI's, the app's and a study's.
DEFAULT_MARGIN_MM = 10.0


class WorldSpec(NamedTuple):
    """What a :class:`~mmagents.scene.World` is built from, as a value.

    The one way to describe a World: :meth:`World.of
    <mmagents.scene.World.of>` builds it, once per robot and spec. A CFP
    carries it to agents served elsewhere, which build the same World from it.
    :meth:`of` makes one from an SRDF file's path (read then).

    Attributes:
        scene: the obstacles.
        margin: the least clearance from them [m].
        self_collision: whether the robot is checked against itself.
        srdf: the text of the SRDF whose disabled pairs are not checked (the text, not a
            path: the agents may be on another host), or None.
    """

    scene: Scene
    margin: float = length_to_si(DEFAULT_MARGIN_MM)
    self_collision: bool = True
    srdf: str | None = None

    @classmethod
    def of(
        cls,
        scene: Scene | None = None,
        margin: float = length_to_si(DEFAULT_MARGIN_MM),
        self_collision: bool = True,
        srdf: str | Path | None = None,
    ) -> WorldSpec:
        """The spec of these settings; ``srdf``: the SRDF file, read now.

        Raises:
            InvalidInput: ``srdf`` is not a readable file (of at most 1 MB).
        """
        text = None if srdf is None else _srdf_text(Path(srdf))
        return cls(scene or Scene(), margin, self_collision, text)

    def key(self) -> tuple[object, ...]:
        """The spec as a hashable value: equal keys, the same World."""
        return (self.scene.key(), self.margin, self.self_collision, self.srdf)


#: The SRDF files read and found good, by path and the file's identity and change time.
_SRDFS_READ: dict[tuple[str, int, int, int, int], str] = {}
#: How many of them are kept.
SRDFS_READ_KEPT = 8


def _srdf_text(path: Path) -> str:
    """An SRDF file's text, checked (:func:`srdf_root`); read again only once it changed.

    Raises:
        InvalidInput: not a readable file of at most :data:`MAX_SRDF_BYTES`, or no SRDF.
    """
    try:
        found = path.stat()
        key = (str(path), found.st_dev, found.st_ino, found.st_size, found.st_mtime_ns)
        text = _SRDFS_READ.get(key)
        if text is not None:
            return text
        text = read_bounded(path, MAX_SRDF_BYTES).decode("utf-8", errors="replace")
    except OSError as exc:
        why = exc.strerror or exc
        raise InvalidInput(
            "srdf", str(path), f"an SRDF file of at most {MAX_SRDF_BYTES} bytes ({why})"
        ) from None
    srdf_root(text, str(path))
    if len(_SRDFS_READ) >= SRDFS_READ_KEPT:
        _SRDFS_READ.clear()
    _SRDFS_READ[key] = text
    return text


#: How deeply an SRDF's elements may nest (one has 3 levels; Pinocchio's reader recurses,
#: and a file nested some ten thousand deep crashed the process).
MAX_SRDF_DEPTH = 32


def srdf_root(text: str, name: str) -> ElementTree.Element:
    """The ``<robot>`` element of an SRDF's text, checked before Pinocchio reads it.

    Args:
        text: the SRDF.
        name: what the error calls it (its path).

    Raises:
        InvalidInput: not XML, not a ``<robot>``, or nested more than
            :data:`MAX_SRDF_DEPTH` deep.
    """
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise InvalidInput("srdf", name, f"an SRDF file (XML: {error})") from None
    if root.tag != "robot":
        raise InvalidInput("srdf", name, "an SRDF file (a <robot> element)")
    level = [root]
    for _ in range(MAX_SRDF_DEPTH):
        level = [child for element in level for child in element]
        if not level:
            return root
    raise InvalidInput("srdf", name, f"an SRDF file nested at most {MAX_SRDF_DEPTH} elements deep")


def disabled_links(srdf: str) -> list[str]:
    """The links an SRDF's ``<disable_collisions link1= link2=>`` name, each once, in order.

    Raises:
        InvalidInput: not XML.
    """
    try:
        root = ElementTree.fromstring(srdf)
    except ElementTree.ParseError as error:
        raise InvalidInput("srdf", srdf[:80], f"an SRDF file (XML: {error})") from None
    names = [
        str(pair.get(end))
        for pair in root.iter("disable_collisions")
        for end in ("link1", "link2")
        if pair.get(end) is not None
    ]
    return list(dict.fromkeys(names))
