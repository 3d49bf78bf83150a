"""Shared fixtures: each robot is loaded once per test session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from mmagents.robot import Robot


def erd_robots_dir() -> Path:
    """The robots/ folder of the example-robot-data pip package (a test dependency)."""
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    raise RuntimeError("example-robot-data is not installed: pip install -e '.[test]'")


#: Third-party URDFs this project did not write: (file under robots/, end-effector frame).
THIRD_PARTY = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "tiago": ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link"),
}


def third_party_path(key: str) -> Path:
    return erd_robots_dir() / THIRD_PARTY[key][0]


@pytest.fixture(scope="session")
def robuter() -> Robot:
    return Robot.load("robuter_ulm")
