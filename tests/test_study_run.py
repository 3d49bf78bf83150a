"""Running a study: process pool, Dask, resume, atomic files, TOML, CLI, figures."""

from __future__ import annotations

import dataclasses
import struct

import pytest
from typer.testing import CliRunner

from mmagents import InvalidInput, Robot, paper_task, solve
from mmagents.cli.main import app, normalize_argv
from mmagents.study import StudyConfig, load_config, read_results, run_study, write_results
from mmagents.study.figures import histogram
from mmagents.study.grid import TaskSpec
from tests.conftest import run_cli, third_party_path

SMALL = dict(
    joint=(5.0, 10.0),
    translation=(5.0, 10.0),
    rotation=(10.0,),
    tasks=(TaskSpec("1", paper_task(1).target, paper_task(1).configuration, paper_task(1).base),),
    cases=("none", "joints_3_4"),
)


def _without_time(results):
    return [dataclasses.replace(r, wall_time_s=0.0) for r in results]


@pytest.fixture(scope="module")
def small_serial(tmp_path_factory):
    path = tmp_path_factory.mktemp("serial") / "results.csv"
    return run_study(StudyConfig(**SMALL), path, workers=1), path


def test_cells_match_direct_solves(small_serial) -> None:
    results, path = small_serial
    assert len(results) == 2 * 2 * 1 * 1 * 2
    robot_results = {r.key: r for r in results}
    from mmagents import Robot

    robot = Robot.load("robuter_ulm")
    task = paper_task(1)
    direct = solve(
        robot,
        task.target,
        task.configuration,
        task.base,
        footsteps=(5, 10, 10),
        broken="joints_3_4",
    )
    row = robot_results[(5.0, 10.0, 10.0, "1", "joints_3_4")]
    assert row.f_obj_mm == direct.f_obj_mm and row.iterations == direct.iterations
    assert row.status == direct.status.value
    assert _without_time(read_results(path)) == _without_time(results)  # floats round-trip exactly


def test_process_pool_equals_serial(small_serial, tmp_path) -> None:
    pooled = run_study(StudyConfig(**SMALL), tmp_path / "results.csv", workers=2)
    assert _without_time(pooled) == _without_time(small_serial[0])


def test_dask_local_cluster_equals_process_pool(small_serial, tmp_path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        on_dask = run_study(
            StudyConfig(**SMALL), tmp_path / "results.csv", scheduler=cluster.scheduler_address
        )
    assert _without_time(on_dask) == _without_time(small_serial[0])


def test_resume_skips_finished_cells(small_serial, tmp_path) -> None:
    results, _ = small_serial
    path = tmp_path / "results.csv"
    write_results(path, results[:3])
    seen = []
    resumed = run_study(
        StudyConfig(**SMALL),
        path,
        workers=1,
        resume=True,
        progress=lambda d, n: seen.append((d, n)),
    )
    assert seen[0] == (3, 8) and seen[-1] == (8, 8) and len(seen) == 1 + 5
    assert resumed[:3] == results[:3]  # the finished rows are kept as they were, wall time too
    assert _without_time(resumed) == _without_time(results)


def test_interrupted_write_keeps_the_old_file(small_serial, tmp_path) -> None:
    results, _ = small_serial
    path = tmp_path / "results.csv"
    write_results(path, results)
    before = path.read_bytes()

    def rows():
        yield results[0]
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_results(path, rows())
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["results.csv"]


def test_bad_results_file(tmp_path) -> None:
    path = tmp_path / "results.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(InvalidInput, match="a CSV with columns joint, translation"):
        read_results(path)


def test_toml_study_for_another_robot(tmp_path) -> None:
    study_file = tmp_path / "ur5.toml"
    study_file.write_text(
        f'robot = "{third_party_path("ur5")}"\nmobile_base = true\nee_frame = "tool0"\n'
        'footsteps = [2, 10]\ncases = ["none", "wrist"]\nepsilon = 2.0\n'
        '[breakdowns]\nwrist = ["wrist_1_joint"]\n'
        '[[tasks]]\nname = "reach"\ntarget = [400, 300, 500]\nconfiguration = [0, -90, 90, 0, 0, 0]\nbase = [0, 0, 0]\n'
    )
    config = load_config(study_file)
    assert config.joint == config.translation == config.rotation == (2.0, 10.0)
    results = run_study(config, tmp_path / "results.csv", workers=1)
    assert len(results) == 8 * 2
    assert {r.task for r in results} == {"reach"} and {r.case for r in results} == {"none", "wrist"}
    assert all(r.f_obj_mm < r.f_obj_init_mm for r in results)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("footstep = [1]\n", "study file key"),
        ("footsteps = [0, 1]\n", "joint footstep set"),
        ('cases = ["nope"]\n', "one of: none, joints_3_4, base"),
        ("[[tasks]]\nname = 'x'\n", "target"),
        ("footsteps = [1,\n", "valid TOML"),
    ],
)
def test_bad_toml(tmp_path, text: str, match: str) -> None:
    path = tmp_path / "study.toml"
    path.write_text(text)
    with pytest.raises(InvalidInput, match=match):
        load_config(path)


def test_figure_is_a_png_of_the_expected_size(small_serial, tmp_path) -> None:
    path = tmp_path / "figure7.png"
    histogram(small_serial[0], "none", path, "Figure 7")
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", header[16:24])
    assert (width, height) == (1650, 660)


def test_cli_study(tmp_path) -> None:
    out = tmp_path / "out"
    args = [
        "study",
        "--out",
        str(out),
        "--footsteps",
        "5",
        "10",
        "--tasks",
        "1",
        "--cases",
        "none",
        "joints_3_4",
        "--workers",
        "1",
    ]
    result = CliRunner().invoke(app, normalize_argv(args))
    assert result.exit_code == 0, result.output
    assert "**Table 6: Final selection" in result.output and "Selected combination" in result.output
    assert sorted(p.name for p in out.iterdir()) == [
        "figure7.png",
        "figure8.png",
        "results.csv",
        "tables.md",
    ]
    assert len(read_results(out / "results.csv")) == 16


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--tasks", "9"], "one of 1, 2, 3, 4, 5"),
        (["--cases", "broken_arm"], "one of: none, joints_3_4, base"),
        (["--footsteps", "0", "1"], "footstep set"),
        (["--workers", "0"], "--workers"),
        (["--robot", "nope"], "bundled robots are"),
    ],
)
def test_cli_study_bad_input(tmp_path, args, match: str) -> None:
    result = CliRunner().invoke(app, normalize_argv(["study", "--out", str(tmp_path), *args]))
    assert result.exit_code == 2, result.output
    assert match in result.output and "Traceback" not in result.output


@pytest.mark.parametrize(
    ("text", "error"),
    [
        ("epsilon = -1", "error: invalid epsilon in {file}: -1; expected a finite number > 0 [mm]"),
        ("max_iterations = -3", "error: invalid max_iterations in {file}: -3; expected a whole"),
        ('epsilon = "abc"', "error: invalid epsilon in {file}: 'abc'; expected a finite number"),
        ("tasks = 3", "error: invalid tasks in {file}: 3; expected [[tasks]] tables"),
        ("breakdowns = 3", "error: invalid breakdowns in {file}: 3; expected a table"),
    ],
)
def test_a_bad_study_file_is_one_error_before_any_work(tmp_path, text: str, error: str) -> None:
    study = tmp_path / "study.toml"
    study.write_text(text + "\n")
    out = tmp_path / "out"
    result = run_cli("study", "--config", str(study), "--out", str(out), "--workers", "2")
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith(error.format(file=study)), result.stderr
    assert len(result.stderr.splitlines()) == 1 and "Traceback" not in result.stderr
    assert not (out / "results.csv").exists()


def _ball_on_the_blind_path(footsteps) -> list[float]:
    """Where the effector passes midway along task 1's blind solve [mm]."""
    task = paper_task(1)
    robot = Robot.load("robuter_ulm")
    blind = solve(robot, task.target, task.configuration, task.base, footsteps=footsteps)
    return (robot.effector(blind.trajectory[len(blind.trajectory) // 2]) * 1000).tolist()


@pytest.mark.parametrize("inline", [False, True])
def test_a_study_in_a_scene_keeps_every_solve_clear(tmp_path, inline: bool) -> None:
    """The study's TOML names a scene (a file beside it, or inline tables) and a margin."""
    x, y, z = _ball_on_the_blind_path((10, 10, 10))
    ball = f'radius = 60\nposition = [{x!r}, {y!r}, {z!r}]\nname = "ball"\n'
    if inline:
        scene = f"[[scene.sphere]]\n{ball}"
    else:
        (tmp_path / "room.toml").write_text(f"[[sphere]]\n{ball}")
        scene = 'scene = "room.toml"\n'
    task = paper_task(1)
    study_file = tmp_path / "study.toml"
    study_file.write_text(
        f'footsteps = [10]\ncases = ["none"]\nmargin = 15\n{scene if not inline else ""}'
        f'[[tasks]]\nname = "1"\ntarget = {list(task.target)}\n'
        f"configuration = {list(task.configuration)}\nbase = {list(task.base)}\n"
        f"{scene if inline else ''}"
    )
    config = load_config(study_file)
    obstacles = config.options.scene
    assert obstacles is not None and [o.label for o in obstacles] == ["sphere 'ball'"]
    assert config.options.margin == 15
    (result,) = run_study(config, tmp_path / "results.csv", workers=1)
    direct = solve(
        Robot.load("robuter_ulm"),
        task.target,
        task.configuration,
        task.base,
        footsteps=(10, 10, 10),
        scene=obstacles,
        margin=15,
    )
    assert result.min_distance_mm == pytest.approx(direct.min_distance_mm, abs=1e-9)
    assert result.min_distance_mm >= 15.0 and result.iterations == direct.iterations
    (read,) = read_results(tmp_path / "results.csv")
    assert read.min_distance_mm == result.min_distance_mm


def test_a_study_task_starting_in_the_scene_is_refused_naming_it(tmp_path) -> None:
    task = paper_task(2)
    robot = Robot.load("robuter_ulm")
    x, y, z = (robot.effector(robot.state(task.configuration, task.base)) * 1000).tolist()
    study = tmp_path / "study.toml"
    study.write_text(
        f'footsteps = [10]\ncases = ["none"]\n[[scene.sphere]]\nradius = 50\n'
        f"position = [{x!r}, {y!r}, {z!r}]\n"
        f'[[tasks]]\nname = "two"\ntarget = {list(task.target)}\n'
        f"configuration = {list(task.configuration)}\nbase = {list(task.base)}\n"
    )
    out = tmp_path / "out"
    result = run_cli("study", "--config", str(study), "--out", str(out), "--workers", "1")
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith("error: task two: the start is in collision: "), result.stderr
    assert "with sphere 1 (" in result.stderr
    assert len(result.stderr.splitlines()) == 1 and not (out / "results.csv").exists()
