"""The command line, through CliRunner and once as a real subprocess."""

from __future__ import annotations

import subprocess
import sys

import pytest
from typer.testing import CliRunner

from mmagents.cli.main import app
from mmagents.tasks import PAPER_TASKS

runner = CliRunner()


def test_inspect_robuter() -> None:
    result = runner.invoke(app, ["inspect", "robuter_ulm"])
    assert result.exit_code == 0, result.output
    assert "ulm_joint6" in result.output and "-170.0" in result.output
    assert "end-effector frame: ulm_tool" in result.output
    assert "(437.4547, 0.0000, 547.0403) mm" in result.output


def test_check_tasks_prints_five_small_residuals() -> None:
    result = runner.invoke(app, ["check-tasks"])
    assert result.exit_code == 0, result.output
    rows = [
        line.split()
        for line in result.output.splitlines()
        if line.split()[:1] in (["1"], ["2"], ["3"], ["4"], ["5"])
    ]
    assert [float(r[1]) for r in rows] == [t.f_obj_init for t in PAPER_TASKS]
    assert all(abs(float(r[3])) < 0.01 for r in rows)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["inspect", "robutter"], "bundled robots are: robuter_ulm"),
        (["inspect", "robuter_ulm", "--ee-frame", "hand"], "'hand' is not a frame of robuter_ulm"),
        (["inspect", "/nonexistent/robot.urdf"], "not a bundled robot nor an existing URDF file"),
    ],
)
def test_bad_input_is_one_line_exit_2(args: list[str], message: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert message in result.output
    assert "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_malformed_urdf_in_cli(tmp_path) -> None:
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="x"><link name="a"')
    result = runner.invoke(app, ["inspect", str(path)])
    assert result.exit_code == 2
    assert "not well-formed XML" in result.output


def test_console_script_as_subprocess() -> None:
    completed = subprocess.run(
        [sys.executable, "-m", "mmagents", "inspect", "robuter_ulm", "--ee-frame", "nope"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert completed.returncode == 2
    assert completed.stderr.startswith("error: 'nope' is not a frame of robuter_ulm")
    assert "Traceback" not in completed.stderr
