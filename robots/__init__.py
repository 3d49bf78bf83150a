"""Robot descriptions shipped with mmagents, by name."""

from __future__ import annotations

import sys
from pathlib import Path

#: Bundled robot name -> URDF file in this package.
BUNDLED = {
    "robuter_ulm": "robuter_ulm.urdf",
}


__all__ = [
    "bundled_names",
    "bundled_path",
    "example_robot_data",
    "example_robot_data_root",
    "example_robot_data_urdfs",
]


def bundled_names() -> tuple[str, ...]:
    """Names of the bundled robots, sorted."""
    return tuple(sorted(BUNDLED))


def bundled_path(name: str) -> Path | None:
    """The URDF file of a bundled robot, or None when ``name`` is not bundled."""
    filename = BUNDLED.get(name)
    return Path(__file__).with_name(filename) if filename else None


def example_robot_data_root() -> Path | None:
    """The ``robots/`` folder of the ``example-robot-data`` pip package, or None."""
    for entry in sys.path:
        root = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if root.is_dir():
            return root
    return None


def example_robot_data(relative: str) -> Path:
    """A URDF of the ``example-robot-data`` pip package (UR, Panda, TIAGo, ...).

    Args:
        relative: the path below its ``robots/`` folder, e.g.
            ``"ur_description/urdf/ur5_robot.urdf"``.

    Raises:
        FileNotFoundError: the package is not installed, or has no such file.
    """
    root = example_robot_data_root()
    if root is None:
        raise FileNotFoundError(
            "example-robot-data is not installed: pip install example-robot-data"
        )
    path = root / relative
    if not path.is_file():
        raise FileNotFoundError(f"example-robot-data has no {relative} (under {root})")
    return path


def example_robot_data_urdfs() -> tuple[str, ...]:
    """Every URDF of ``example-robot-data`` (paths below its ``robots/``); none without it."""
    root = example_robot_data_root()
    if root is None:
        return ()
    return tuple(sorted(str(p.relative_to(root)) for p in root.rglob("*.urdf")))
