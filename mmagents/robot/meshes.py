"""Visual geometry of a robot for display: meshes found, or a warning naming the file.

Mesh references are resolved the way ROS does, within bounds:

- ``package://PKG/path`` is looked for under the declared package directories and under a
  folder named PKG that contains the URDF file (the robot's own package);
- a relative path is taken from the URDF file's folder;
- ``file://`` and absolute paths are taken as they are.

Whatever the form, the file must lie inside the robot's own folder tree (the URDF's folder
and the one above it, where ``urdf/`` and ``meshes/`` usually sit side by side), inside its
own package folder, or inside a declared package directory, after symbolic links are
resolved; a URL (http, https, ftp, ...) is never fetched. A mesh that is missing, outside
those folders, larger than 200 MB, or that its loader (coal's, on assimp) cannot read (a
corrupt STL, a malformed COLLADA file) is left out of the display, and out of the collision
checks, with a :class:`MissingMeshWarning`, never a crash: :func:`readable` is the one
place a mesh file is first read.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from lxml import etree

from mmagents.foundation.errors import UrdfError
from mmagents.robot.robot import Robot

#: Largest mesh file read [bytes].
MAX_MESH_BYTES = 200_000_000
_URL = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*://")
#: The longest reason quoted from a mesh loader's error [characters].
MAX_REASON = 160


class MissingMeshWarning(UserWarning):
    """A visual mesh of the URDF could not be used; that visual is not shown."""


def allowed_roots(urdf_dir: Path, package_dirs: Sequence[Path] = ()) -> list[Path]:
    """The folders meshes may come from: the robot's tree and the declared package dirs."""
    here = urdf_dir.resolve()
    return [here, here.parent, *(Path(d).resolve() for d in package_dirs)]


def resolve_mesh(
    filename: str, urdf_dir: Path, package_dirs: Sequence[Path] = ()
) -> tuple[Path | None, str]:
    """The file a URDF mesh reference names, or None and the reason it is not used."""
    here = urdf_dir.resolve()
    roots = allowed_roots(urdf_dir, package_dirs)
    if filename.startswith("package://"):
        package, _, rest = filename.removeprefix("package://").partition("/")
        own = [p for p in (here, *here.parents) if p.name == package]
        bases = [d / package for d in roots[2:]] + own[:1]
        candidates = [base / rest for base in bases]
        roots = roots + bases
    elif filename.startswith("file://"):
        candidates = [Path(filename.removeprefix("file://"))]
    elif _URL.match(filename):
        return None, "it is a URL, and URLs are never fetched"
    else:
        path = Path(filename)
        candidates = [path if path.is_absolute() else here / path]
    for candidate in candidates:
        resolved = candidate.resolve()
        if not any(resolved.is_relative_to(root) for root in roots):
            return None, "it lies outside the robot's folders and the declared package directories"
        if resolved.is_file():
            if resolved.stat().st_size > MAX_MESH_BYTES:
                return None, f"it is larger than {MAX_MESH_BYTES} bytes"
            return resolved, ""
    return None, "not found"


def readable(loader: coal.MeshLoader, path: Path, scale: str | None) -> str:
    """Why ``loader`` cannot read the mesh file ``path`` at ``scale``; "" when it can.

    The loader's error (assimp's, as a multi-line ``ValueError`` naming its C++ source)
    becomes one line: its reason for this file.
    """
    try:
        factors = np.array([float(v) for v in (scale or "1 1 1").split()], dtype=float)
        if factors.shape != (3,):
            factors = np.ones(3)
    except ValueError:
        factors = np.ones(3)
    try:
        loader.load(str(path), factors)
    except (ValueError, RuntimeError, MemoryError) as error:
        return "it cannot be read: " + _loader_reason(str(error))
    return ""


def _loader_reason(message: str) -> str:
    """The line of a coal loader's error that says what is wrong, printable and short."""
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    reason = ""
    for index, line in enumerate(lines):
        if line.startswith("message: Could not load resource") and index + 1 < len(lines):
            reason = lines[index + 1]
            break
        if line.startswith("message:"):
            reason = line.removeprefix("message:").strip()
    reason = reason or (lines[-1] if lines else "the loader failed")
    reason = "".join(c if c.isprintable() else "?" for c in reason)
    return reason if len(reason) <= MAX_REASON else reason[: MAX_REASON - 3] + "..."


def visual_model(robot: Robot, package_dirs: Sequence[str | Path] = ()) -> pin.GeometryModel:
    """The robot's visual geometry, with every mesh reference vetted and made absolute.

    Warns:
        MissingMeshWarning: for each mesh that is not used, naming it and why.
    """
    return _geometry(robot, "visual", package_dirs)


def collision_model(robot: Robot, package_dirs: Sequence[str | Path] = ()) -> pin.GeometryModel:
    """The robot's collision geometry, every mesh vetted as for display.

    Warns:
        MissingMeshWarning: for each mesh that is not used, naming it and why (that body is
            then not checked).
    """
    return _geometry(robot, "collision", package_dirs)


def _geometry(robot: Robot, kind: str, package_dirs: Sequence[str | Path]) -> pin.GeometryModel:
    """The URDF's ``kind`` ("visual" or "collision") elements as a GeometryModel."""
    root = etree.fromstring(robot.urdf_xml.encode("utf-8"))
    dirs = [Path(d) for d in package_dirs]
    loader = coal.CachedMeshLoader()  # each mesh read once: here, then by Pinocchio
    for element in list(root.iter(kind)):
        mesh = element.find("geometry/mesh")
        if mesh is None:
            continue
        filename = mesh.get("filename", "")
        found, reason = resolve_mesh(filename, robot.urdf_path.parent, dirs)
        if found is not None:
            reason = readable(loader, found, mesh.get("scale"))
            found = None if reason else found
        if found is None:
            shown = "that visual is not shown" if kind == "visual" else "that body is not checked"
            warnings.warn(
                f"{robot.name}: mesh {filename!r} not used ({reason}); {shown}",
                MissingMeshWarning,
                stacklevel=3,
            )
            parent = element.getparent()
            if parent is not None:
                parent.remove(element)
        else:
            mesh.set("filename", str(found))
    other = "collision" if kind == "visual" else "visual"
    for element in list(root.iter(other)):  # never loaded here
        parent = element.getparent()
        if parent is not None:
            parent.remove(element)
    xml = etree.tostring(root, encoding="unicode")
    geometry_type = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    try:
        return pin.buildGeomFromUrdfString(robot.model, xml, geometry_type, mesh_loader=loader)
    except (ValueError, RuntimeError, MemoryError) as error:  # past the checks above
        problem = f"Pinocchio cannot build its {kind} geometry: {_loader_reason(str(error))}"
        raise UrdfError(str(robot.urdf_path), problem) from None
