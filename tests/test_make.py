"""The Makefile's targets install what each needs: the demo the package, the tests every extra."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]


def planned(target: str, venv: Path) -> list[str]:
    """The commands ``make -n TARGET`` would run for a fresh venv at ``venv``."""
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    result = subprocess.run(
        ["make", "-n", target, f"VENV={venv}"], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return result.stdout.splitlines()


def installs(lines: list[str]) -> list[str]:
    return [line for line in lines if "pip install" in line and "--upgrade pip" not in line]


def test_make_demo_installs_the_package_without_extras(tmp_path) -> None:
    assert installs(planned("demo", tmp_path / "venv")) == [
        f"{tmp_path / 'venv'}/bin/python -m pip install --quiet -e ."
    ]


def test_make_test_installs_the_dev_extra(tmp_path) -> None:
    assert f"{tmp_path / 'venv'}/bin/python -m pip install --quiet -e '.[dev]'" in installs(
        planned("test", tmp_path / "venv")
    )
