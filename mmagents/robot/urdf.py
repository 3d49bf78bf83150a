"""Reading and validating a URDF file before Pinocchio builds a model from it.

Pinocchio's parser (urdfdom) reports a malformed file as a bare "does not contain a valid
URDF model". Here the file is parsed strictly first, its structure checked, and yourdfpy
asked to validate it, so the error names the problem. (The robots bundled with mmagents are
known good: they skip yourdfpy, whose import alone, with trimesh and SciPy, takes half a
second.)

URDF files come from anywhere, so the parse is closed: no DTD is loaded and none may be
declared (so no entity is ever expanded or resolved), nothing is fetched from the network,
and files over 10 MB or 200,000 elements are refused. Only this one file is read; meshes,
read only for display, are vetted by :mod:`mmagents.robot.meshes`.
"""

from __future__ import annotations

import io
import math
import os
import re
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin
from lxml import etree

from mmagents.foundation.errors import UrdfError, printable
from mmagents.foundation.files import read_bounded
from mmagents.foundation.units import MAX_ANGLE_DEG, MAX_LENGTH_MM, deg_to_rad, length_to_si

#: Largest URDF file accepted [bytes]; real robot descriptions are well under 1 MB.
MAX_URDF_BYTES = 10_000_000
#: Most XML elements accepted; a 60-joint humanoid has about 2,000.
MAX_ELEMENTS = 200_000
#: The most links and moving joints a URDF may have. Pinocchio's parser recurses along the
#: tree (a chain of some 5,000 links crashed the process), and the memory of the workspace
#: search grows faster than the joints (300 took 2.8 GB); TIAGo dual, the largest robot of
#: example-robot-data, has 130 links and about 100 moving joints.
MAX_LINKS = 1_000
MAX_MOVING_JOINTS = 200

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
        data = read_bounded(path, MAX_URDF_BYTES)  # a regular file: never /dev/zero
    except OSError as exc:  # missing, too large, a device, no permission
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
    links = len(root.findall("link"))
    if links > MAX_LINKS:
        raise UrdfError(str(path), f"it has {links} links, more than the {MAX_LINKS} allowed")
    moving = sum(1 for j in root.findall("joint") if j.get("type", "fixed") not in ("fixed",))
    if moving > MAX_MOVING_JOINTS:
        raise UrdfError(
            str(path),
            f"it has {moving} moving joints, more than the {MAX_MOVING_JOINTS} allowed",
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
    joints = [joint.get("name") for joint in root.findall("joint")]
    twice = sorted({str(n) for n in joints if n is not None and joints.count(n) > 1})
    if twice:
        raise fail(f"joint names used twice: {', '.join(map(repr, twice))}")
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
        mimic = joint.find("mimic")
        if mimic is not None:
            followed = mimic.get("joint")
            if followed not in joints or followed == name:
                raise fail(f"joint {name!r} mimics {followed!r}, which is not another <joint>")
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        found = f": {', '.join(map(str, roots))}" if roots else " (the joints make a loop)"
        raise fail(f"expected one root link, found {len(roots)}{found}")
    _check_numbers(root, fail)


#: The numeric attributes checked, by element: what each is, as errors say it.
NUMBERS = {
    ("origin", "xyz"): ("length", 3),
    ("origin", "rpy"): ("angle", 3),
    ("axis", "xyz"): ("axis", 3),
    ("box", "size"): ("size", 3),
    ("cylinder", "radius"): ("size", 1),
    ("cylinder", "length"): ("size", 1),
    ("sphere", "radius"): ("size", 1),
    ("mesh", "scale"): ("scale", 3),
}
#: The largest length [m] and angle [rad] a URDF may hold: the bounds of every input
#: (:data:`mmagents.foundation.units.MAX_LENGTH_MM`,
#: :data:`~mmagents.foundation.units.MAX_ANGLE_DEG`).
MAX_LENGTH_M = length_to_si(MAX_LENGTH_MM)
MAX_ANGLE_RAD = deg_to_rad(MAX_ANGLE_DEG)
#: A joint axis shorter than this has no direction.
MIN_AXIS_NORM = 1e-9


def _check_numbers(root: etree._Element, fail: Callable[[str], UrdfError]) -> None:
    """Every origin, axis and geometry size: finite numbers within the bounds; axes nonzero."""
    for element in root.iter("origin", "axis", "box", "cylinder", "sphere", "mesh"):
        for (tag, attribute), (kind, count) in NUMBERS.items():
            text = element.get(attribute) if element.tag == tag else None
            if text is None:
                continue
            where = f"<{tag} {attribute}={text!r}> in {_owner(element)}"
            try:
                values = [float(v) for v in text.split()]
            except ValueError:
                raise fail(f"{where}: not {count} numbers") from None
            if len(values) != count:
                raise fail(f"{where}: not {count} numbers")
            if not all(math.isfinite(v) for v in values):
                raise fail(f"{where}: not finite (no inf or nan)")
            bound = MAX_ANGLE_RAD if kind == "angle" else MAX_LENGTH_M
            if any(abs(v) > bound for v in values):
                unit = "rad" if kind == "angle" else "m"
                raise fail(f"{where}: beyond +-{bound:g} {unit}")
            moving = element.getparent() is not None and element.getparent().get("type") not in (
                "fixed",
                "floating",
            )
            if kind == "axis" and moving and math.hypot(*values) < MIN_AXIS_NORM:
                raise fail(f"{where}: a zero axis has no direction")
            if kind == "size" and any(v < 0 for v in values):
                raise fail(f"{where}: a negative size")


def _owner(element: etree._Element) -> str:
    """The joint or link an element belongs to, as errors name it: ``joint 'j'``."""
    node: etree._Element | None = element
    while node is not None and node.tag not in ("joint", "link"):
        node = node.getparent()
    if node is None:
        return "the robot"
    return f"{node.tag} {printable(str(node.get('name')))!r}"


def _check_limit(joint: etree._Element, name: str, fail: Callable[[str], UrdfError]) -> None:
    limit = joint.find("limit")
    if limit is None or limit.get("lower") is None or limit.get("upper") is None:
        raise fail(f"{joint.get('type')} joint {name!r} has no <limit lower=... upper=...>")
    try:
        lower, upper = float(limit.get("lower", "")), float(limit.get("upper", ""))
    except ValueError:
        raise fail(f"joint {name!r} has a non-numeric limit") from None
    if not (math.isfinite(lower) and math.isfinite(upper)):  # (real ones reach 1e16)
        raise fail(f"joint {name!r} has limits [{lower:g}, {upper:g}]; expected finite ones")
    if not lower <= upper:
        raise fail(f"joint {name!r} has lower limit {lower} above upper limit {upper}")
    if joint.get("type") == "prismatic" and max(-lower, upper) > MAX_LENGTH_M:
        raise fail(
            f"prismatic joint {name!r} has limits [{lower:g}, {upper:g}] m; expected limits "
            f"within +-{MAX_LENGTH_M:g} m"
        )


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


# --- Pinocchio's parse, its C++ messages kept off the terminal -----------------------------

#: One redirect of the process's stderr at a time (it is the process's, not a thread's).
_STDERR_LOCK = threading.Lock()
#: The lines urdfdom's console writes: "Error:   ..." and its "   at line N in FILE".
_NATIVE_LINE = re.compile(r"^(?:(?:Error|Warning|Info|Debug):\s{2,}|\s+at line \d+ in )")


@contextmanager
def native_stderr() -> Iterator[list[str]]:
    """Capture what C++ code writes to stderr (file descriptor 2) inside the block.

    Yields a list that holds, after the block, the messages urdfdom wrote (``Error: ...``
    lines, without their source locations). Anything else written to stderr meanwhile (by
    another thread) is written to stderr after the block, so nothing but the parser's own
    lines is lost. Redirects are serialised by a lock, so threads parsing at once each get
    the process's real stderr back.
    """
    messages: list[str] = []
    with _STDERR_LOCK:
        sys.stderr.flush()
        saved = os.dup(2)
        try:
            with tempfile.TemporaryFile() as capture:
                os.dup2(capture.fileno(), 2)
                try:
                    yield messages
                finally:
                    sys.stderr.flush()
                    os.dup2(saved, 2)
                capture.seek(0)
                text = capture.read(1_000_000).decode("utf-8", errors="replace")
        finally:
            os.close(saved)
    others = []
    for line in text.splitlines():
        if _NATIVE_LINE.match(line):
            if not line.startswith((" ", "\t")):
                messages.append(" ".join(line.split(None, 1)[1:]).strip())
        else:
            others.append(line)
    if others:
        sys.stderr.write("\n".join(others) + "\n")


def build_model(description: UrdfDescription, mobile_base: bool) -> pin.Model:
    """Pinocchio's model of a checked URDF, urdfdom's messages kept off stderr.

    Raises:
        UrdfError: Pinocchio cannot build it; the message is urdfdom's first, if it wrote
            one (in one line, after our own words).
    """
    with native_stderr() as messages:
        try:
            if mobile_base:
                return pin.buildModelFromXML(description.xml, pin.JointModelPlanar())
            return pin.buildModelFromXML(description.xml)
        except (ValueError, RuntimeError) as exc:
            error = exc
    reason = printable(messages[0]) if messages else " ".join(str(error).split())
    raise UrdfError(str(description.path), f"Pinocchio cannot build a model: {reason}")
