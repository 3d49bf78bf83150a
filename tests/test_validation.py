"""Every input checked as it is given: bounded lengths and angles, URDF values, argument types.

Issue 30, items 11, 12, 15 and 16: each bad value is one line naming it and what is valid
(exit 2 in the CLI, 400 in the app, the project's own error in Python), never a numpy
warning, a C++ parser's lines or a bare TypeError.
"""

from __future__ import annotations

import json

import pytest

from mmagents import Scene
from mmagents.errors import InvalidInput
from mmagents.problem.pose import Orientation
from tests.conftest import run_cli

ROOM = '[[box]]\nname = "table"\nsize = [100, 100, 100]\nposition = [2000, 2000, 0]\n'


def _one_error_line(completed, message: str) -> None:
    """Exit 2, stderr exactly one line holding ``message``, no warning, no traceback."""
    assert completed.returncode == 2, completed.stderr
    lines = completed.stderr.strip().splitlines()
    assert lines == [lines[0]] and lines[0].startswith("error: "), completed.stderr
    assert message in lines[0], lines[0]
    assert "warning" not in completed.stderr and "Traceback" not in completed.stderr


# --- item 11: every length and angle bounded the same way --------------------------------


def test_a_huge_quaternion_is_normalised_without_overflow() -> None:
    turned = Orientation.from_quaternion([1e308, 1e308, 0, 0])
    assert turned.quaternion == pytest.approx((2**-0.5, 2**-0.5, 0.0, 0.0), abs=1e-12)
    assert turned.rpy_deg[0] == pytest.approx(90.0, abs=1e-9)


def test_a_huge_quaternion_on_the_command_line_is_its_direction() -> None:
    completed = run_cli(
        "solve-target", "--task", "1", "--quat", "1e308", "1e308", "0", "0",
        "--max-iterations", "1", "--json",
    )  # fmt: skip
    assert completed.returncode == 0, completed.stderr
    assert completed.stderr == ""  # no "overflow encountered"
    summary = json.loads(completed.stdout)
    assert summary["target_orientation"]["quaternion_wxyz"] == pytest.approx(
        [2**-0.5, 2**-0.5, 0.0, 0.0], abs=1e-12
    )  # on dcfe413, the identity: [1, 0, 0, 0]
    assert summary["orientation_error_init_deg"] == pytest.approx(90.0, abs=1e-6)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--base", "0", "0", "1e300"],
            "invalid --base: [0.0, 0.0, 1e+300]; expected x and y within +-1e+09 mm, "
            "theta within +-1e+06 deg",
        ),
        (
            ["--rpy", "1e300", "0", "0"],
            "invalid --rpy: [1e+300, 0.0, 0.0]; expected roll, pitch, yaw within +-1e+06 [deg]",
        ),
        (
            ["--epsilon", "1e300"],
            "invalid --epsilon: 1e+300; expected a finite number > 0 and <= 1e+09 [mm]",
        ),
        (
            ["--footsteps", "1", "1e308", "1"],
            "invalid translation footstep: 1e+308; expected a finite number > 0 and <= 1e+09 [mm]",
        ),
        (
            ["--config", "1e300", "0", "0", "0", "0", "0"],
            "expected joint values within +-1e+06 (deg, or mm if prismatic)",
        ),
        (
            ["--rpy", "0", "0", "0", "--pose-weight", "1e300"],
            "invalid --pose-weight: 1e+300; expected a finite number > 0 and <= 1e+09 [mm/rad]",
        ),
    ],
    ids=["base-angle", "rpy", "epsilon", "footstep", "config", "pose-weight"],
)
def test_lengths_and_angles_past_their_bounds_are_refused(args, message) -> None:
    _one_error_line(run_cli("solve-target", "--task", "1", *args, "--max-iterations", "1"), message)


def test_a_huge_margin_is_refused_and_a_large_one_measured(tmp_path) -> None:
    room = tmp_path / "room.toml"
    room.write_text(ROOM)
    huge = run_cli("solve-target", "--task", "1", "--scene", str(room), "--margin", "1e308")
    _one_error_line(
        huge, "invalid --margin: 1e+308; expected a finite number >= 0 and <= 1e+09 [mm]"
    )
    large = run_cli("solve-target", "--task", "1", "--scene", str(room), "--margin", "1e9")
    # The distance is measured, not lost against the margin ("0.0 mm apart").
    _one_error_line(large, "the start is in collision: base_link with box 'table' (2160.")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("size = [1e308, 1e308, 1e308]", "box 'table': size: [1e+308, 1e+308, 1e+308]; "),
        ("position = [1e300, 0, 0]", "box 'table': position: [1e+300, 0, 0]; "),
        ("rpy = [0, 0, 1e300]", "box 'table': rpy: [0, 0, 1e+300]; "),
    ],
    ids=["size", "position", "rpy"],
)
def test_a_scene_past_the_bounds_is_refused(tmp_path, line, message) -> None:
    room = tmp_path / "room.toml"
    field = line.split(" ")[0]
    kept = [row for row in ROOM.splitlines() if not row.startswith(field)]
    room.write_text("\n".join([*kept, line]) + "\n")
    completed = run_cli("solve-target", "--task", "1", "--scene", str(room))
    _one_error_line(completed, message)
    unit = "[deg]" if field == "rpy" else "[mm]"
    assert completed.stderr.rstrip().endswith(
        f"within +-{'1e+06' if field == 'rpy' else '1e+09'} {unit}"
    )


def test_scene_bounds_in_python() -> None:
    with pytest.raises(
        InvalidInput,
        match=r"sphere 1: radius: 2000000000.0; expected 1 finite number within \+-1e\+09 \[mm\]",
    ):
        Scene().add("sphere", radius=2e9)
    edge = Scene().add("box", size=[1e9, 1e9, 1e9], position=[-1e9, 0, 0])
    assert edge.dimensions == (1e6, 1e6, 1e6)
