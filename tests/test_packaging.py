"""The package list in pyproject.toml names every package of the tree (a plain install has them)."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).parents[1]


def test_every_package_is_declared() -> None:
    declared = set(
        tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for init in (ROOT / "mmagents").rglob("__init__.py")
    }
    assert found <= declared, sorted(found - declared)
    assert {"mmagents.cli", "mmagents.robots", "mmagents.web.static"} <= declared
