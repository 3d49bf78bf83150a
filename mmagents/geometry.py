"""Visual geometry of a robot for display: meshes found, or a warning naming the missing file.

Mesh references are resolved the way ROS does, within bounds: ``package://PKG/path`` looks
for a folder named PKG among the declared package directories and the folders above the
URDF file; a relative path is taken from the URDF file's folder; ``file://`` and absolute
paths are used as they are. A mesh that cannot be found is dropped from the display with a
:class:`MissingMeshWarning`, never a crash.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import pinocchio as pin
from lxml import etree

from mmagents.robot import Robot


class MissingMeshWarning(UserWarning):
    """A visual mesh of the URDF could not be found; that visual is not shown."""


def resolve_mesh(filename: str, urdf_dir: Path, package_dirs: Sequence[Path] = ()) -> Path | None:
    """The file a URDF mesh reference names, or None when it does not exist."""
    if filename.startswith("package://"):
        package, _, rest = filename.removeprefix("package://").partition("/")
        roots = [*package_dirs, *urdf_dir.resolve().parents, urdf_dir.resolve()]
        for root in roots:
            for candidate in (root / package / rest, root / rest if root.name == package else None):
                if candidate is not None and candidate.is_file():
                    return candidate
        return None
    path = Path(filename.removeprefix("file://"))
    path = path if path.is_absolute() else urdf_dir / path
    return path if path.is_file() else None


def visual_model(robot: Robot, package_dirs: Sequence[str | Path] = ()) -> pin.GeometryModel:
    """The robot's visual geometry, with every mesh reference made absolute.

    Warns:
        MissingMeshWarning: for each mesh file that is not found (that visual is left out).
    """
    root = etree.fromstring(robot.urdf_xml.encode("utf-8"))
    urdf_dir = robot.urdf_path.parent
    dirs = [Path(d) for d in package_dirs]
    for visual in root.iter("visual"):
        mesh = visual.find("geometry/mesh")
        if mesh is None:
            continue
        filename = mesh.get("filename", "")
        found = resolve_mesh(filename, urdf_dir, dirs)
        if found is None:
            warnings.warn(
                f"{robot.name}: mesh {filename!r} not found; that visual is not shown",
                MissingMeshWarning,
                stacklevel=2,
            )
            parent = visual.getparent()
            if parent is not None:
                parent.remove(visual)
        else:
            mesh.set("filename", str(found))
    xml = etree.tostring(root, encoding="unicode")
    return pin.buildGeomFromUrdfString(robot.model, xml, pin.GeometryType.VISUAL)
