"""``mmagents solve-target`` and ``trace-diagram`` through CliRunner, and once as a subprocess."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from mmagents import Robot, paper_task, solve
from mmagents.cli.main import app, normalize_argv
from tests.conftest import run_cli, third_party_path

runner = CliRunner()


def invoke(*args: str):
    return runner.invoke(app, normalize_argv(list(args)))


def test_normalize_argv_keeps_negative_numbers() -> None:
    argv = ["solve-target", "--target", "-330", "-630", "1080", "--json", "--config", "0", "-5"]
    assert normalize_argv(argv) == [
        "solve-target",
        "--target",
        "-330,-630,1080",
        "--json",
        "--config",
        "0,-5",
    ]


def test_task_json_matches_api(robuter: Robot) -> None:
    result = invoke("solve-target", "--task", "1", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    task = paper_task(1)
    expected = solve(robuter, task.target, task.configuration, task.base)
    assert summary["status"] == expected.status.value
    assert summary["f_obj_mm"] == expected.f_obj_mm
    assert summary["iterations"] == expected.iterations
    assert summary["moves"] == dict(expected.moves)
    assert [c["value"] for c in summary["configuration"]] == list(expected.configuration)
    assert [c["joint"] for c in summary["configuration"]] == list(robuter.joint_names)
    assert {c["unit"] for c in summary["configuration"]} == {"deg"}
    x, y, theta = expected.base
    assert summary["base"] == {"x_mm": x, "y_mm": y, "theta_deg": theta}
    for key in ("f_obj_init_mm", "effector_mm", "wall_time_s"):
        assert key in summary


def test_explicit_options_human_summary() -> None:
    result = invoke(
        "solve-target",
        "--robot",
        "robuter_ulm",
        "--target",
        "-330",
        "-630",
        "1080",
        "--config",
        "0",
        "0",
        "0",
        "0",
        "0",
        "0",
        "--base",
        "0",
        "0",
        "0",
        "--footsteps",
        "1",
        "5",
        "1",
        "--epsilon",
        "2",
        "--broken",
        "3",
        "4",
    )
    assert result.exit_code == 0, result.output
    assert result.output.startswith("robuter_ulm: ")
    assert "f_Obj 1126.9129 -> " in result.output
    assert "broken (never moved): ulm_joint3, ulm_joint4" in result.output


def test_trace_file_and_diagram(tmp_path) -> None:
    trace = tmp_path / "trace.jsonl"
    result = invoke("solve-target", "--task", "2", "--max-iterations", "2", "--trace", str(trace))
    assert result.exit_code == 0, result.output
    lines = trace.read_text().splitlines()
    assert json.loads(lines[0])["performative"] == "INFORM"
    png = tmp_path / "figure4.png"
    diagram = invoke("trace-diagram", str(trace), "--rounds", "1", "--png", str(png))
    assert diagram.exit_code == 0
    assert diagram.output.startswith("sequenceDiagram")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unreachable_exits_3() -> None:
    result = invoke("solve-target", "--target", "0", "0", "5000", "--json")
    assert result.exit_code == 3
    assert json.loads(result.output)["status"] == "unreachable"


def test_fixed_base_robot_with_added_base() -> None:
    path = str(third_party_path("ur5"))
    result = invoke(
        "solve-target",
        "--robot",
        path,
        "--mobile-base",
        "--target",
        "300",
        "200",
        "400",
        "--ee-frame",
        "tool0",
        "--json",
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert "base" in summary["agents"] and len(summary["configuration"]) == 6


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--robot", "robutter", "--task", "1"], "bundled robots are: robuter_ulm"),
        (
            ["--robot", "/no/such.urdf", "--task", "1"],
            "not a bundled robot nor an existing URDF file",
        ),
        (
            ["--task", "1", "--ee-frame", "hand"],
            "'hand' is not a frame of robuter_ulm; frames are:",
        ),
        (["--task", "1", "--broken", "elbow"], "'elbow' is not an actuated joint of robuter_ulm"),
        (["--task", "1", "--broken", "9"], "joints are: 1=ulm_joint1"),
        (["--task", "1", "--config", "0", "0", "0"], "expected 6 values, one per actuated joint"),
        (["--target", "0", "nan", "1000"], "finite numbers"),
        (["--target", "0", "0", "inf"], "finite numbers"),
        (["--task", "1", "--config", "0", "inf", "0", "0", "0", "0"], "finite numbers"),
        (["--target", "0", "0"], "invalid --target"),
        (["--target", "a", "b", "c"], "invalid --target"),
        (["--task", "1", "--footsteps", "0", "5", "1"], "joint footstep"),
        (["--task", "1", "--footsteps", "1", "-5", "1"], "translation footstep"),
        (
            ["--task", "1", "--epsilon", "0"],
            "invalid --epsilon: 0.0; expected a finite number > 0 [mm]",
        ),
        (["--task", "1", "--epsilon", "-1"], "invalid --epsilon: -1.0"),
        (["--task", "9"], "one of 1, 2, 3, 4, 5"),
        (["--config", "0", "0", "0", "0", "0", "0"], "--target"),
    ],
)
def test_bad_input_one_line_exit_2(args: list[str], message: str) -> None:
    result = invoke("solve-target", *args)
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_malformed_urdf(tmp_path) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link name='a'/><link name='b'/></robot>")
    result = invoke("solve-target", "--robot", str(path), "--target", "0", "0", "0")
    assert result.exit_code == 2
    assert "expected one root link, found 2" in result.output


def test_trace_diagram_bad_file(tmp_path) -> None:
    path = tmp_path / "nope.jsonl"
    path.write_text("not json\n")
    result = invoke("trace-diagram", str(path))
    assert result.exit_code == 2 and "a JSON-lines trace" in result.output


def test_solve_target_subprocess() -> None:
    completed = run_cli("solve-target", "--task", "4", "--json")
    assert completed.returncode == 0, completed.stderr
    summary = json.loads(completed.stdout)
    assert summary["status"] in ("reached", "no_improving_move")
    assert math.isclose(summary["f_obj_init_mm"], paper_task(4).f_obj_init, abs_tol=0.01)
