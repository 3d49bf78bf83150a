"""The command line, through CliRunner and once as a real subprocess."""

from __future__ import annotations

import io
import json

import pytest
from typer.testing import CliRunner

from mmagents.cli.main import app, normalize_argv
from mmagents.problem.paper import PAPER_TASKS
from mmagents.robot.robot import Robot
from mmagents.robots import example_robot_data
from tests.conftest import run_cli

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


@pytest.mark.parametrize(
    ("command", "units"),
    [
        (
            "solve-target",
            [
                "X Y Z [mm]",
                "Q1 ... Qn [deg] ([mm] for prismatic joints)",
                "X [mm] Y [mm] THETA [deg]",
                "epsilon [mm]",
                "joint [deg], translation [mm], rotation [deg]",
            ],
        ),
        ("study", ["epsilon [mm]", "joint [deg], translation [mm], rotation [deg]"]),
        ("view", ["Q1 ... Qn [deg] ([mm] for prismatic joints)", "X [mm] Y [mm] THETA [deg]"]),
    ],
)
def test_help_shows_every_unit(command: str, units: list[str]) -> None:
    result = runner.invoke(app, [command, "--help"], terminal_width=200)
    assert result.exit_code == 0
    text = " ".join(result.output.split())
    for unit in units:
        assert unit in text


def test_help_states_the_exit_codes() -> None:
    for args in (["--help"], ["solve-target", "--help"]):
        text = " ".join(runner.invoke(app, args, terminal_width=200).output.split())
        assert (
            "2 bad input" in text
            and "3 target unreachable" in text
            and "1 an internal error" in text
        )


def test_version() -> None:
    from importlib.metadata import version

    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.output == f"mmagents {version('mmagents')}\n"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["solve-target", "--task", "3", "--html", "{tmp}/missing/out.html"],
            "invalid --html: '{tmp}/missing/out.html'; expected a file in an existing folder (there is no folder {tmp}/missing)",
        ),
        (
            ["solve-target", "--task", "3", "--trace", "{tmp}/missing/run.jsonl"],
            "invalid --trace: '{tmp}/missing/run.jsonl'; expected a file in an existing folder",
        ),
        (
            ["solve-target", "--task", "3", "--trace", "{tmp}"],
            "invalid --trace: '{tmp}'; expected a file name, not a folder",
        ),
        (
            ["study", "--tasks", "1", "--out", "{tmp}/a_file"],
            "invalid --out: '{tmp}/a_file'; expected a folder ({tmp}/a_file is a file)",
        ),
        (
            ["study", "--tasks", "1", "--out", "{tmp}/a_file/below"],
            "expected a folder ({tmp}/a_file is a file)",
        ),
        (["view", "robuter_ulm", "--html", "{tmp}/missing/v.html"], "invalid --html"),
    ],
)
def test_bad_output_path_is_refused_before_any_work(args, message, tmp_path) -> None:
    (tmp_path / "a_file").write_text("kept")
    result = runner.invoke(app, normalize_argv([a.format(tmp=tmp_path) for a in args]))
    assert result.exit_code == 2
    assert message.format(tmp=tmp_path) in result.output
    assert len(result.output.strip().splitlines()) == 1  # nothing solved, nothing printed
    assert (tmp_path / "a_file").read_text() == "kept"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_ambiguous_default_frame_asks_for_ee_frame() -> None:
    pr2 = example_robot_data("pr2_description/urdf/pr2.urdf")
    result = runner.invoke(app, ["inspect", str(pr2), "--mobile-base"])
    assert result.exit_code == 2
    assert result.output == (
        "error: pr2 has several plausible end-effector frames: l_gripper_tool_frame, "
        "r_gripper_tool_frame; name the one to drive with --ee-frame\n"
    )


def test_inspect_prints_the_default_start_and_its_dkm() -> None:
    panda = Robot.from_urdf(example_robot_data("panda_description/urdf/panda.urdf"))
    result = runner.invoke(app, ["inspect", str(panda.urdf_path)])
    assert result.exit_code == 0
    assert "zero configuration" not in result.output
    assert (
        "default start (each joint at zero; mid-limit where zero is outside the limits (panda_joint4))"
        in result.output
    )
    x, y, z = 1000 * panda.effector(panda.neutral_state())
    assert f"DKM at the default start: ({x:.4f}, {y:.4f}, {z:.4f}) mm" in result.output


def test_metres_warning_is_one_line_on_stderr() -> None:
    completed = run_cli(
        "solve-target",
        "--target",
        "-0.33",
        "-0.63",
        "1.08",
        "--json",
        "--max-iterations",
        "1",
    )
    assert completed.returncode == 3  # 1.08 mm high is below RobuTER/ULM's workspace
    assert completed.stderr.startswith("warning: the target (-0.33, -0.63, 1.08) is in mm")
    assert len(completed.stderr.splitlines()) == 1
    assert json.loads(completed.stdout)["status"] == "unreachable"  # stdout stays clean


def test_progress_appears_after_the_delay_on_a_terminal_only() -> None:
    from rich.console import Console

    from mmagents.cli.progress import SolveProgress, on_terminal

    terminal = io.StringIO()
    with SolveProgress(
        Console(file=terminal, force_terminal=True, width=100), delay_s=0.0
    ) as progress:
        progress(12, 3.25)
    assert "12 iterations, f_Obj 3.2500 mm" in terminal.getvalue()
    quiet = io.StringIO()
    with SolveProgress(Console(file=quiet, force_terminal=True), delay_s=3600.0) as progress:
        progress(12, 3.25)
    assert quiet.getvalue() == ""
    assert not on_terminal(io.StringIO())


def test_malformed_urdf_in_cli(tmp_path) -> None:
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="x"><link name="a"')
    result = runner.invoke(app, ["inspect", str(path)])
    assert result.exit_code == 2
    assert "not well-formed XML" in result.output


def test_console_script_as_subprocess() -> None:
    completed = run_cli("inspect", "robuter_ulm", "--ee-frame", "nope")
    assert completed.returncode == 2
    assert completed.stderr.startswith("error: 'nope' is not a frame of robuter_ulm")
    assert "Traceback" not in completed.stderr


def test_every_command_is_registered_by_the_module_named_for_it() -> None:
    """``COMMAND_MODULES`` lists each command once, with the module that defines it."""
    import typer.main

    from mmagents.cli import main

    group = typer.main.get_command(app)
    assert sorted(main.COMMAND_MODULES) == sorted(group.commands)  # type: ignore[attr-defined]
    for name, module in main.COMMAND_MODULES.items():
        command = group.commands[name]  # type: ignore[attr-defined]
        callback = command.callback
        if name == "agents":  # a group: its own commands' module
            callback = next(iter(command.commands.values())).callback
        assert callback.__module__ == f"mmagents.cli.{module}", name


def test_a_command_imports_its_own_module_alone() -> None:
    """A solve does not import the other commands' modules, the app's or the XMPP agents'."""
    code = (
        "import sys, contextlib, io\n"
        "from mmagents.cli.main import run\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    code = run(['solve-target', '--task', '3'])\n"
        "loaded = sorted(m for m in sys.modules if m.startswith(('mmagents.cli.', 'mmagents.xmpp',"
        " 'mmagents.web')))\n"
        "print(code, *loaded)\n"
    )
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    code_printed, *loaded = done.stdout.split()
    assert code_printed == "0"
    # solve-target's module, and those it imports itself (its --view and its progress line).
    assert loaded == [
        f"mmagents.cli.{m}" for m in ("app", "main", "progress", "solve_target", "view")
    ]
