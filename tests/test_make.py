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


def _setup_script(monkeypatch: pytest.MonkeyPatch) -> dict[str, object]:
    """setup.py's names, run with setuptools.setup made a no-op (nothing is built)."""
    import runpy

    import setuptools

    monkeypatch.setattr(setuptools, "setup", lambda **_: None)
    return runpy.run_path(str(ROOT / "setup.py"))


def _configured(build: Path, prefixes: str) -> Path:
    build.mkdir(parents=True)
    (build / "CMakeFiles").mkdir()
    cache = build / "CMakeCache.txt"
    cache.write_text(
        "# This is the CMakeCache file.\n"
        "CMAKE_BUILD_TYPE:STRING=Release\n"
        f"CMAKE_PREFIX_PATH:UNINITIALIZED={prefixes}\n"
    )
    return cache


def test_a_build_configured_in_a_vanished_build_environment_is_configured_anew(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A second ``pip install .`` in one checkout: the build directory left in the tree
    was configured against the first install's build environment, which pip deleted; it is
    removed, and CMake configures afresh. One configured against the same prefixes stays."""
    forget = _setup_script(monkeypatch)["forget_other_configuration"]
    now = "/tmp/pip-build-env-new/cmeel.prefix;/tmp/pip-build-env-new/nanobind/cmake"
    gone = _configured(tmp_path / "old" / "core", now.replace("new", "gone"))
    forget(gone.parent, now)  # type: ignore[operator]
    assert not gone.parent.exists()
    kept = _configured(tmp_path / "same" / "core", now)
    forget(kept.parent, now)  # type: ignore[operator]
    assert kept.is_file()
    forget(tmp_path / "never" / "core", now)  # type: ignore[operator]  # none yet: nothing
    assert not (tmp_path / "never").exists()
