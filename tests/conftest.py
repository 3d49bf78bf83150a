"""Shared fixtures: each robot is loaded once per test session."""

from __future__ import annotations

import atexit
import importlib.util
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import numpy as np
import pinocchio as pin
import pytest

from mmagents.robot.joints import State
from mmagents.robot.robot import Robot
from mmagents.robots import example_robot_data

# The tests' own cache (workspace heights), away from the user's, shared with the CLI
# subprocesses they start, and removed when the session ends.
os.environ["MMAGENTS_CACHE_DIR"] = _CACHE = tempfile.mkdtemp(prefix="mmagents-test-cache-")
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)
# Dask's scratch space (the LocalClusters' workers' folders) likewise, rather than a
# dask-scratch-space folder left in the system's temporary folder.
os.environ["DASK_TEMPORARY_DIRECTORY"] = _DASK = tempfile.mkdtemp(prefix="mmagents-test-dask-")
atexit.register(shutil.rmtree, _DASK, ignore_errors=True)

#: Third-party URDFs this project did not write: (file under robots/, end-effector frame).
THIRD_PARTY = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "tiago": ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link"),
}


def need_spade() -> None:
    """Skip the module without SPADE; import it as mmagents does (leaving no folder)."""
    from mmagents.xmpp import load_spade

    try:
        load_spade()
    except ImportError:
        pytest.skip("SPADE is not installed (the spade extra)", allow_module_level=True)


def load_docs_module(name: str) -> ModuleType:
    """docs/NAME.py (conf, generate) as a module: the docs' scripts are no package."""
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location(f"docs_{name}", root / "docs" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def third_party_path(key: str) -> Path:
    return example_robot_data(THIRD_PARTY[key][0])


def third_party_robot(key: str, mobile_base: bool = False) -> Robot:
    """One of THIRD_PARTY's robots from example-robot-data, with its effector frame."""
    return Robot.from_urdf(
        third_party_path(key), ee_frame=THIRD_PARTY[key][1], mobile_base=mobile_base
    )


class QueryCount:
    """How many distance queries Worlds make (World._query counted, while patched in)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        from mmagents.scene.collisions import World

        self.queries = 0
        query = World._query

        def counted(world: World, index: int, *guesses: np.ndarray) -> tuple:
            self.queries += 1
            return query(world, index, *guesses)

        monkeypatch.setattr(World, "_query", counted)


@pytest.fixture(scope="session")
def robuter() -> Robot:
    return Robot.load("robuter_ulm")


#: The memory a bounded CLI run may take [bytes]: a read without bound fails its test.
MEMORY_LIMIT = 3 << 30


def run_cli(
    *args: str,
    timeout: float = 300,
    cwd: Path | None = None,
    env: dict[str, str] | None = None,
    bounded: bool = False,
    umask: int | None = None,
) -> subprocess.CompletedProcess[str]:
    """Run ``python -m mmagents ARGS`` as a real subprocess; its output as text.

    Args:
        env: its environment (default: this process's).
        bounded: limit its memory to :data:`MEMORY_LIMIT`.
        umask: its umask (default: this process's).
    """

    def setup() -> None:
        if bounded:
            resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        if umask is not None:
            os.umask(umask)

    return subprocess.run(
        [sys.executable, "-m", "mmagents", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
        cwd=cwd,
        env=env,
        preexec_fn=setup if bounded or umask is not None else None,
    )


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    """Debian's Chromium, driven by Playwright (its own browser download is not used)."""
    playwright = pytest.importorskip("playwright.sync_api")
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    assert chromium, "these tests need Chromium: make test installs Debian's chromium package"
    with playwright.sync_playwright() as p:
        launched = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        yield launched
        launched.close()


def fk_poses(robot: Robot, n: int, seed: int) -> list[pin.SE3]:
    """Effector poses at seeded random joint values within the limits (and bases within 2 m).

    Targets made by forward kinematics: each is reachable, and its answer known.
    """
    rng = np.random.default_rng(seed)
    data = robot.model.createData()
    poses = []
    for _ in range(n):
        joints = tuple(
            float(rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi))) for j in robot.joints
        )
        base = None
        if robot.base is not None:
            base = tuple(float(v) for v in rng.uniform((-2, -2, -math.pi), (2, 2, math.pi)))
        pin.framesForwardKinematics(robot.model, data, robot.q(State(base, joints)))
        poses.append(data.oMf[robot.ee_frame_id].copy())
    return poses
