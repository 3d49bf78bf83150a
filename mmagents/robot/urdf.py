"""Reading and validating a URDF file before Pinocchio builds a model from it.

Pinocchio's parser (urdfdom) reports a malformed file as a bare "does not contain a valid
URDF model". Here the file is parsed strictly first, its structure checked, and yourdfpy
asked to validate it, so the error names the problem. (The robots bundled with mmagents are
known good: they skip yourdfpy, whose import alone, with trimesh and SciPy, takes half a
second.)

URDF files come from anywhere, so the parse is closed: no DTD is loaded and none may be
declared (so no entity is ever expanded or resolved), nothing is fetched from the network,
and files over 10 MB or 200,000 elements are refused. Only this one file is read; meshes,
read only for display, are vetted by :mod:`mmagents.viz.meshes`.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

from mmagents.errors import UrdfError

#: Largest URDF file accepted [bytes]; real robot descriptions are well under 1 MB.
MAX_URDF_BYTES = 10_000_000
#: Most XML elements accepted; a 60-joint humanoid has about 2,000.
MAX_ELEMENTS = 200_000

DOCTYPE_REFUSED = (
    "it has a DOCTYPE or an ENTITY declaration; URDF needs neither, and entities could expand "
    "without bound or read other files, so none is accepted"
)

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


@dataclass(frozen=True)
class UrdfDescription:
    """A checked URDF.

    Attributes:
        path: where it was read from.
        xml: its text, as parsed (no DOCTYPE, no entities).
        name: the robot's name from the URDF.
        mimic_joints: the joints that mimic another.
    """

    path: Path
    xml: str
    name: str
    mimic_joints: tuple[str, ...]


def read_urdf(path: str | Path, *, validate: bool = True) -> UrdfDescription:
    """Read, parse and check a URDF file.

    Args:
        path: the file.
        validate: also have yourdfpy validate it (False only for the bundled robots).

    Raises:
        UrdfError: the file is missing, too large, not well-formed XML or not a valid URDF.
    """
    path = Path(path)
    root = _parse_xml(path)
    _check_structure(root, path)
    xml = etree.tostring(root, encoding="unicode")
    if validate:
        _yourdfpy_validate(xml, path)
    mimic = tuple(
        str(joint.get("name")) for joint in root.findall("joint") if joint.find("mimic") is not None
    )
    return UrdfDescription(path=path, xml=xml, name=str(root.get("name", "")), mimic_joints=mimic)


def _parse_xml(path: Path) -> etree._Element:
    try:
        if not path.is_file():
            raise UrdfError(str(path), "no such file")
        size = path.stat().st_size
        if size > MAX_URDF_BYTES:
            raise UrdfError(
                str(path), f"file is {size} bytes, more than the {MAX_URDF_BYTES} allowed"
            )
        data = path.read_bytes()
    except OSError as exc:  # a name too long, no permission
        raise UrdfError(str(path), exc.strerror or str(exc)) from None
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise UrdfError(str(path), DOCTYPE_REFUSED)
    parser = etree.XMLParser(
        resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False
    )
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise UrdfError(str(path), f"not well-formed XML: {exc}") from None
    if root.getroottree().docinfo.doctype:
        raise UrdfError(str(path), DOCTYPE_REFUSED)
    if root.tag != "robot":
        raise UrdfError(str(path), f"root element is <{root.tag}>, expected <robot>")
    count = sum(1 for _ in root.iter())
    if count > MAX_ELEMENTS:
        raise UrdfError(
            str(path), f"it has {count} XML elements, more than the {MAX_ELEMENTS} allowed"
        )
    return root


def _check_structure(root: etree._Element, path: Path) -> None:
    def fail(problem: str) -> UrdfError:
        return UrdfError(str(path), problem)

    links = [link.get("name") for link in root.findall("link")]
    if not links:
        raise fail("no <link> element")
    if None in links:
        raise fail("a <link> has no name attribute")
    duplicates = sorted({n for n in links if links.count(n) > 1})
    if duplicates:
        raise fail(f"link names used twice: {', '.join(map(str, duplicates))}")
    children: dict[str, str] = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        kind = joint.get("type")
        if name is None:
            raise fail("a <joint> has no name attribute")
        if kind not in JOINT_TYPES:
            raise fail(
                f"joint {name!r} has type {kind!r}; valid types are: {', '.join(JOINT_TYPES)}"
            )
        ends = {}
        for end in ("parent", "child"):
            element = joint.find(end)
            link = element.get("link") if element is not None else None
            if link not in links:
                raise fail(f"joint {name!r} has {end} link {link!r}, which is not a <link>")
            ends[end] = link
        if ends["child"] in children:
            raise fail(f"link {ends['child']!r} is the child of two joints")
        children[str(ends["child"])] = str(ends["parent"])
        if kind in ("revolute", "prismatic"):
            _check_limit(joint, name, fail)
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        raise fail(f"expected one root link, found {len(roots)}: {', '.join(map(str, roots))}")


def _check_limit(joint: etree._Element, name: str, fail: Callable[[str], UrdfError]) -> None:
    limit = joint.find("limit")
    if limit is None or limit.get("lower") is None or limit.get("upper") is None:
        raise fail(f"{joint.get('type')} joint {name!r} has no <limit lower=... upper=...>")
    try:
        lower, upper = float(limit.get("lower", "")), float(limit.get("upper", ""))
    except ValueError:
        raise fail(f"joint {name!r} has a non-numeric limit") from None
    if not lower <= upper:
        raise fail(f"joint {name!r} has lower limit {lower} above upper limit {upper}")


def _yourdfpy_validate(xml: str, path: Path) -> None:
    import logging  # only here, with yourdfpy, whose import takes half a second

    import yourdfpy

    class _Collect(logging.Handler):
        def __init__(self) -> None:
            super().__init__(level=logging.WARNING)
            self.messages: list[str] = []

        def emit(self, record: logging.LogRecord) -> None:
            self.messages.append(record.getMessage())

    collect = _Collect()
    logger = logging.getLogger("yourdfpy")
    logger.addHandler(collect)
    try:
        urdf = yourdfpy.URDF.load(
            io.StringIO(xml),
            build_scene_graph=False,
            load_meshes=False,
            build_collision_scene_graph=False,
            load_collision_meshes=False,
        )
        valid = urdf.validate()
    except Exception as exc:  # yourdfpy raises bare exceptions of several kinds
        raise UrdfError(str(path), f"yourdfpy rejects it: {exc}") from None
    finally:
        logger.removeHandler(collect)
    if not valid:
        detail = collect.messages[0] if collect.messages else "validation failed"
        raise UrdfError(str(path), detail)
