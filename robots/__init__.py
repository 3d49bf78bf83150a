"""Robot descriptions shipped with mmagents, by name."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

#: Bundled robot name -> URDF file in this package.
BUNDLED = {
    "robuter_ulm": "robuter_ulm.urdf",
}


def bundled_names() -> tuple[str, ...]:
    """Names of the bundled robots, sorted."""
    return tuple(sorted(BUNDLED))


def bundled_path(name: str) -> Path | None:
    """The URDF file of a bundled robot, or None when ``name`` is not bundled."""
    filename = BUNDLED.get(name)
    return Path(str(files(__name__).joinpath(filename))) if filename else None
