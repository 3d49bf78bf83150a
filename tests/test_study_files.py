"""Study files and grids (issue 30, items 8 and 13): a grid has a cap, the CLI's workers
are at most the cores, a study file's bad values are caught before the study starts, and
task names cannot inject rows into tables.md.

Commands run in real subprocesses under a 3 GB address-space limit and a timeout, so an
unbounded grid fails the test rather than the machine.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from mmagents.foundation.errors import InvalidInput
from mmagents.scene.scene import Scene
from mmagents.study import StudyConfig, TaskSpec, load_config
from mmagents.study.grid import MAX_CELLS
from mmagents.study.report import cell, report
from mmagents.study.runner import CellResult
from tests.conftest import MEMORY_LIMIT, run_cli

ONE_TASK = '[[tasks]]\nname = "reach"\ntarget = [1000, 300, 800]\n'


def _limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``python -m mmagents ARGS`` in a subprocess, its memory and time bounded."""
    return run_cli(*args, timeout=timeout, bounded=True)


def one_error(done: subprocess.CompletedProcess[str]) -> str:
    """The one line a refused command prints (exit 2, no traceback), without ``error: ``."""
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr[-2000:]
    return lines[0].removeprefix("error: ")


def _study(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "study.toml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


# --- item 8: the grid's cap and the CLI's workers --------------------------------------------


def test_footsteps_seq_300_is_refused_naming_the_count_and_the_cap(tmp_path: Path) -> None:
    out = tmp_path / "out"
    values = [str(v) for v in range(1, 301)]
    done = run("study", "--footsteps", *values, "--out", str(out), timeout=60)
    assert one_error(done) == (
        f"invalid study size: '405000000 cells'; expected at most {MAX_CELLS} cells (it is "
        "300 joint x 300 translation x 300 rotation footsteps x 5 tasks x 3 cases)"
    )
    assert not out.exists()


def test_a_thousand_footsteps_in_a_study_file_are_refused(tmp_path: Path) -> None:
    steps = ", ".join(str(v) for v in range(1, 1001))
    path = _study(tmp_path, f"footsteps = [{steps}]\n")
    done = run("study", "--config", str(path), "--out", str(tmp_path / "out"), timeout=60)
    assert one_error(done) == (
        f"invalid study size in {path}: '15000000000 cells'; expected at most {MAX_CELLS} "
        "cells (it is 1000 joint x 1000 translation x 1000 rotation footsteps x 5 tasks x "
        "3 cases)"
    )


def test_the_cap_is_on_cells_exactly() -> None:
    task = (TaskSpec("a", (1000.0, 0.0, 800.0)),)
    hundred = tuple(float(v) for v in range(1, 101))
    at_cap = StudyConfig(
        joint=hundred, translation=hundred, rotation=hundred[:10], tasks=task, cases=("none",)
    )
    assert MAX_CELLS == 100_000 == len(at_cap.joint) * len(at_cap.translation) * 10
    with pytest.raises(InvalidInput) as caught:
        StudyConfig(
            joint=hundred, translation=hundred, rotation=hundred[:11], tasks=task, cases=("none",)
        )
    assert str(caught.value) == (
        "invalid study size: '110000 cells'; expected at most 100000 cells (it is 100 joint x "
        "100 translation x 11 rotation footsteps x 1 tasks x 1 cases)"
    )


def test_the_cli_study_takes_at_most_the_cores_as_workers(tmp_path: Path) -> None:
    cores = len(os.sched_getaffinity(0))
    out = tmp_path / "out"
    small = ["--footsteps", "10", "--tasks", "1", "--cases", "none", "--out", str(out)]
    for workers in (cores + 1, 1_000_000, 0):
        done = run("study", "--workers", str(workers), *small)
        assert one_error(done) == (
            f"invalid --workers: {workers}; expected a whole number from 1 to {cores} (the cores)"
        )
    assert not out.exists()


# --- item 13: a study file's values ---------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            'footsteps = [10]\ncases = ["none"]\n[[tasks]]\nname = "far"\ntarget = [1e300, 0, 0]\n',
            "invalid task far target: [1e+300, 0.0, 0.0]; expected coordinates within +-1e+09 mm",
        ),
        (
            'robot = "no_such_robot"\nfootsteps = [10]\ncases = ["none"]\n',
            "'no_such_robot' is not a bundled robot nor an existing URDF file; bundled robots "
            "are: robuter_ulm",
        ),
        (
            'footsteps = [10]\ncases = ["none"]\n[[tasks]]\nname = "bent"\n'
            "target = [1000, 0, 800]\nconfiguration = [0, 0]\n",
            None,
        ),
    ],
    ids=["target", "robot", "configuration"],
)
def test_a_bad_task_or_robot_is_caught_before_the_study_starts(
    tmp_path: Path, text: str, expected: str | None
) -> None:
    out = tmp_path / "out"
    done = run("study", "--config", str(_study(tmp_path, text)), "--out", str(out), timeout=60)
    line = one_error(done)
    if expected is not None:
        assert line == expected
    else:
        assert line.startswith("invalid task bent configuration: [0.0, 0.0]; expected 6 values")
    assert done.stdout == ""
    assert not out.exists()  # no folder, no header-only results.csv


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            'mobile_base = "no"\n',
            "invalid mobile_base in {path}: 'no'; expected true or false (a TOML boolean)",
        ),
        (
            "mobile_base = 1\n",
            "invalid mobile_base in {path}: 1; expected true or false (a TOML boolean)",
        ),
        (
            "robot = 5\n",
            "invalid robot in {path}: 5; expected a bundled robot's name or a URDF path (a text)",
        ),
        ("ee_frame = [1]\n", "invalid ee_frame in {path}: [1]; expected a frame's name (a text)"),
        (
            "[[tasks]]\ntarget = [1, 2, 3]\ntraget = [1, 2, 3]\n",
            "invalid tasks[0] key in {path}: 'traget'; expected one of: name, target, "
            "configuration, base",
        ),
        (
            ONE_TASK + ONE_TASK,
            "invalid task name in {path}: 'reach'; expected each task name once (it is given "
            "twice)",
        ),
        (
            '[[tasks]]\nname = 1\ntarget = [1, 2, 3]\n[[tasks]]\nname = "1"\ntarget = [1, 2, 3]\n',
            "invalid task name in {path}: '1'; expected each task name once (it is given twice)",
        ),
        (
            "[[tasks]]\nname = true\ntarget = [1, 2, 3]\n",
            "invalid tasks[0].name in {path}: True; expected a non-empty text or a whole number",
        ),
        (
            "footsteps = [1, 5, 1]\n",
            "invalid joint footstep set in {path}: 1.0; expected each joint footstep set once "
            "(it is given twice)",
        ),
        (
            'cases = ["none", "none"]\n',
            "invalid case in {path}: 'none'; expected each case once (it is given twice)",
        ),
        (
            "tasks = [1]\n",
            "invalid tasks[0] in {path}: 1; expected a table with target = [x, y, z] [mm]",
        ),
    ],
    ids=[
        "bool-text",
        "bool-int",
        "robot",
        "ee-frame",
        "task-key",
        "task-twice",
        "task-1-twice",
        "task-name-bool",
        "footstep-twice",
        "case-twice",
        "task-not-table",
    ],
)
def test_study_file_values_are_checked(tmp_path: Path, text: str, expected: str) -> None:
    path = _study(tmp_path, text)
    with pytest.raises(InvalidInput) as caught:
        load_config(path)
    assert str(caught.value) == expected.format(path=path)
    done = run("study", "--config", str(path), "--out", str(tmp_path / "out"), timeout=60)
    assert one_error(done) == expected.format(path=path)


def test_a_study_file_nested_5000_deep_or_not_utf8_is_one_line(tmp_path: Path) -> None:
    path = _study(tmp_path, "footsteps = " + "[" * 5000 + "]" * 5000 + "\n")
    done = run("study", "--config", str(path), "--out", str(tmp_path / "out"))
    assert one_error(done) == (
        f"invalid study file: '{path}'; expected TOML nested less deep (arrays or tables "
        "within hundreds of others)"
    )
    path = _study(tmp_path, b'robot = "caf\xe9"\n')
    done = run("study", "--config", str(path), "--out", str(tmp_path / "out"))
    assert (
        one_error(done)
        == f"invalid study file: '{path}'; expected UTF-8 text (its byte at offset 12 is not)"
    )


def test_a_scene_file_nested_5000_deep_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "scene.toml"
    path.write_text("box = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(InvalidInput, match="TOML nested less deep"):
        Scene.load(path)
    with pytest.raises(InvalidInput, match="TOML"):
        Scene.loads(path.read_text())


def _results(task: str) -> list[CellResult]:
    rows = []
    for joint, f_obj in ((1.0, 0.5), (5.0, 0.7), (10.0, 2.0)):
        for case in ("none", "joints_3_4"):
            rows.append(CellResult(joint, 1.0, 1.0, task, case, "reached", 100.0, f_obj, 10, 0.1))
    return rows


def test_task_names_are_escaped_in_tables_md() -> None:
    name = "a|b\n| forged | row |\x1b[2J"
    text, _ = report(_results(name))
    tables = [block for block in text.split("\n\n") if block.startswith("|")]
    assert len(tables) == 4
    for table in tables:
        header = table.splitlines()[0]
        assert "| Task a\\|b\\\\n\\| forged \\| row \\|\\\\x1b\\[2J |" in header
        columns = {line.count("|") - line.count("\\|") for line in table.splitlines()}
        assert len(columns) == 1  # every row has as many cells as the header
    assert "\n| forged" not in text and "\x1b" not in text
    assert cell("plain") == "plain" and cell("back\\slash") == "back\\\\slash"


def test_a_study_with_a_hostile_task_name_writes_one_header_row(tmp_path: Path) -> None:
    out = tmp_path / "out"
    path = _study(
        tmp_path,
        'footsteps = [10]\ncases = ["none", "joints_3_4"]\n[[tasks]]\n'
        'name = "x | y\\n| z"\ntarget = [1000, 300, 800]\nbase = [0, 0, 0]\n'
        "configuration = [0, 60, 0, 0, 32, 0]\n",
    )
    done = run("study", "--config", str(path), "--out", str(out), "--workers", "1", timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    table3 = (out / "tables.md").read_text().split("\n\n")[1].splitlines()
    assert table3[0].startswith("| Footsteps |  | Task x \\| y\\\\n\\| z | Sub-total |")
    assert len(table3) == 3  # the header, the rule, and the one row of one footstep value
    assert {line.count("|") - line.count("\\|") for line in table3} == {8}


def test_the_app_refuses_a_grid_over_the_cap_as_the_cli_does(tmp_path: Path) -> None:
    """A real ``POST /api/study`` of 300 footstep values: 400 and the CLI's line, at once (the
    app runs under the same memory limit, so a grid built without a cap fails the test)."""
    httpx = pytest.importorskip("httpx")
    pytest.importorskip("starlette")
    app = subprocess.Popen(
        [sys.executable, "-m", "mmagents", "app", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_limited,
    )
    try:
        assert app.stdout is not None
        url = app.stdout.readline().split()[2]
        with httpx.Client(base_url=url, timeout=60) as client:
            response = client.post(
                "/api/study", json={"footsteps": list(range(1, 301))}, headers={"X-Page": "cap"}
            )
    finally:
        app.terminate()
        app.wait(timeout=30)
    assert response.status_code == 400
    values = [str(v) for v in range(1, 301)]
    cli = run("study", "--footsteps", *values, "--out", str(tmp_path / "out"), timeout=60)
    assert response.json() == {"error": one_error(cli)}
    assert "405000000 cells" in response.json()["error"]


def test_task_names_render_as_their_own_text_in_any_markdown() -> None:
    """tables.md read by a renderer that passes HTML through (CommonMark's default)."""
    markdown_it = pytest.importorskip("markdown_it")
    name = "<script>alert(1)</script> <img src=x onerror=alert(2)> *a* `b` [c](javascript:d) &amp;"
    text, _ = report(_results(name))
    html = markdown_it.MarkdownIt("commonmark").enable("table").render(text)
    assert "<script" not in html and "<img" not in html and "<em>" not in html
    assert "<code>" not in html and "<a " not in html
    assert "Task &lt;script&gt;alert(1)&lt;/script&gt; &lt;img src=x onerror=alert(2)&gt;" in html
    assert "*a* `b` [c](javascript:d) &amp;amp;" in html


@pytest.mark.parametrize("name", ["=HYPERLINK(1)", "+1", "-1+2", "@SUM(A1)", " =1"])
def test_a_task_name_a_spreadsheet_would_run_is_refused(tmp_path: Path, name: str) -> None:
    toml_name = name.replace('"', '\\"')
    path = _study(
        tmp_path,
        f'footsteps = [10]\n[[tasks]]\nname = "{toml_name}"\ntarget = [1000, 300, 800]\n'
        "base = [0, 0, 0]\nconfiguration = [0, 60, 0, 0, 32, 0]\n",
    )
    with pytest.raises(InvalidInput) as refused:
        load_config(path)
    assert str(refused.value).startswith(f"invalid tasks[0].name in {path}: {name!r}; expected")
    assert "formula" in str(refused.value)


def test_a_task_name_with_mathtext_draws(tmp_path: Path) -> None:
    """'$' in a name starts no mathtext in the figures (an unclosed one could not be drawn)."""
    from mmagents.study.figures import histogram

    png = tmp_path / "h.png"
    histogram(_results("$\\frac{x$"), "none", png, "case none")
    assert png.stat().st_size > 1000


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "footsteps = [1e300]\n",
            "invalid joint footstep set in {path}: [1e+300]; expected one "
            "or more numbers > 0 and at most 1e+06 [deg]",
        ),
        (
            "footsteps = [true]\n",
            "invalid footsteps in {path}: [True]; expected a list of "
            "numbers (true and false are not numbers)",
        ),
        ("cases = []\n", "invalid cases in {path}: []; expected at least one case"),
    ],
    ids=["huge-footstep", "boolean-footstep", "no-case"],
)
def test_a_bad_grid_is_refused_before_results_csv_is_touched(tmp_path: Path, text, message) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("kept\n")
    path = _study(tmp_path, text + ONE_TASK)
    done = run("study", "--config", str(path), "--out", str(out), "--workers", "1")
    assert one_error(done) == message.format(path=path)
    assert (out / "results.csv").read_text() == "kept\n"


def test_a_huge_footstep_on_the_command_line_is_refused_before_the_study(tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = run(
        "study", "--footsteps", "1e300", "--tasks", "3", "--cases", "none", "--out", str(out)
    )
    assert one_error(done) == (
        "invalid --joint footstep set: [1e+300]; expected one or more numbers > 0 and at most "
        "1e+06 [deg]"
    )
    assert not (out / "results.csv").exists()


def test_a_study_does_not_overwrite_its_own_scene_file(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    scene = out / "results.csv"  # the scene file, where the study would write its results
    scene.write_text("[[box]]\nsize = [100, 100, 100]\nposition = [3000, 3000, 0]\n")
    before = scene.read_text()
    path = _study(
        tmp_path, 'footsteps = [10]\ncases = ["none"]\nscene = "out/results.csv"\n' + ONE_TASK
    )
    done = run("study", "--config", str(path), "--out", str(out), "--workers", "1")
    line = one_error(done)
    assert line.startswith(f"invalid --out's results.csv: '{scene}'; expected "), line
    assert "the study's scene" in line
    assert scene.read_text() == before
