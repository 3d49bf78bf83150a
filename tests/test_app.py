"""The app's HTTP API against the CLI, on a real server: `mmagents app` as a subprocess."""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import re
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

httpx = pytest.importorskip("httpx")
pytest.importorskip("starlette")  # the app extra; make test installs it

from mmagents import Robot  # noqa: E402
from mmagents.adapters.inputs import SolveRequest, from_json  # noqa: E402
from mmagents.foundation.errors import InvalidInput  # noqa: E402
from tests.conftest import need_spade, run_cli, third_party_path  # noqa: E402


class AppServer:
    """`mmagents app --port 0` in a subprocess, and an HTTP client for it."""

    def __init__(self) -> None:
        self.process = subprocess.Popen(
            [sys.executable, "-m", "mmagents", "app", "--port", "0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        assert line.startswith("mmagents app: http://127.0.0.1:"), line + self.process.stderr.read()
        self.url = line.split()[2]
        self.port = int(self.url.rsplit(":", 1)[1].strip("/"))
        self.client = httpx.Client(base_url=self.url, timeout=120)

    def solve(self, page: str = "api", **fields: object) -> httpx.Response:
        return self.client.post("/api/solve", json=fields, headers={"X-Page": page})

    def close(self) -> None:
        self.client.close()
        self.process.terminate()
        self.process.wait(timeout=30)


@pytest.fixture(scope="module")
def server() -> Iterator[AppServer]:
    app = AppServer()
    yield app
    app.close()


def cli_json(*args: str) -> dict:
    result = run_cli("solve-target", *args, "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def without_time(summary: dict) -> dict:
    """A Solution's JSON without wall_time_s, the one field two equal solves differ in."""
    assert summary["wall_time_s"] >= 0
    return {k: v for k, v in summary.items() if k != "wall_time_s"}


@pytest.mark.parametrize("task", [1, 2, 3, 4, 5])
def test_api_solve_is_solve_target_json_on_the_paper_tasks(server, task) -> None:
    response = server.solve(task=task)
    assert response.status_code == 200
    assert response.headers["content-type"] == "application/json"
    assert without_time(response.json()) == without_time(cli_json("--task", str(task)))


def test_api_solve_takes_the_cli_fields_as_text_or_lists(server) -> None:
    expected = cli_json(
        "--task", "3", "--footsteps", "exact", "--broken", "4", "--epsilon", "0.5",
        "--config", "0", "60", "0", "0", "32", "0", "--restarts", "2", "--seed", "7",
    )  # fmt: skip
    as_text = server.solve(
        task=3, footsteps="exact", broken="4", epsilon=0.5, config="0 60 0 0 32 0",
        restarts=2, seed=7,
    )  # fmt: skip
    as_lists = server.solve(
        **{"task": 3, "footsteps": "exact", "broken": [4], "epsilon": 0.5,
           "config": [0, 60, 0, 0, 32, 0], "restarts": 2, "seed": 7},
    )  # fmt: skip
    assert without_time(as_text.json()) == without_time(expected)
    assert without_time(as_lists.json()) == without_time(expected)
    assert expected["broken"] == ["ulm_joint4"]


def test_api_solve_in_a_scene_file_and_boxes_typed_on_the_page(server, tmp_path) -> None:
    """``scene`` (a file) and ``scene_text`` (the page's boxes) together, as --scene."""
    ball = "[[sphere]]\nname = 'ball'\nradius = 80\nposition = [-300, -500, 900]\n"
    crate = "[[box]]\nname = 'crate'\nsize = [200, 200, 200]\nposition = [-200, 300, 700]\n"
    (tmp_path / "ball.toml").write_text(ball)
    (tmp_path / "both.toml").write_text(ball + crate)
    expected = cli_json(
        "--task", "3", "--footsteps", "exact", "--scene", str(tmp_path / "both.toml")
    )
    answer = server.solve(
        task=3, footsteps="exact", scene=str(tmp_path / "ball.toml"), scene_text=crate
    )
    assert without_time(answer.json()) == without_time(expected)
    assert expected["min_distance_mm"] >= 10.0
    info = server.client.get(f"/api/runs/{answer.headers['X-Run']}").json()
    assert info["scene"] and info["min_distance_mm"] == expected["min_distance_mm"]
    twice = server.solve(task=3, scene=str(tmp_path / "ball.toml"), scene_text=ball)
    assert twice.status_code == 400 and twice.headers["X-Error-Field"] == "scene"
    assert twice.json()["error"] == "invalid sphere: name: 'ball'; expected a name of its own"
    shown = server.client.get("/api/scene.html", params={"scene_text": crate, "margin": "-1"})
    assert shown.status_code == 400 and shown.headers["X-Error-Field"] == "margin"


def test_api_solve_on_a_third_party_robot_with_an_added_base(server) -> None:
    urdf = str(third_party_path("ur5"))
    args = ["--robot", urdf, "--mobile-base", "--target", "600", "300", "500"]
    expected = cli_json(*args, "--footsteps", "exact")
    response = server.solve(robot=urdf, mobile_base=True, target=[600, 300, 500], footsteps="exact")
    assert without_time(response.json()) == without_time(expected)
    assert expected["status"] == "reached" and expected["base"] is not None


def test_api_sample_is_a_reachable_pose_and_solves(server) -> None:
    urdf = str(third_party_path("ur5"))
    answers = [
        server.client.post("/api/sample", json={"robot": urdf, "seed": seed}).json()
        for seed in (0, 1, 0)
    ]
    assert answers[0] == answers[2] != answers[1]  # seeded
    robot = Robot.from_urdf(urdf)
    state = robot.state(answers[0]["configuration"])
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q(state))
    placement = data.oMf[robot.ee_frame_id]
    np.testing.assert_allclose(answers[0]["target_mm"], placement.translation * 1000, atol=1e-9)
    rotation = pin.rpy.rpyToMatrix(*np.radians(answers[0]["rpy_deg"]))
    np.testing.assert_allclose(rotation, placement.rotation, atol=1e-9)
    target, rpy = answers[0]["target_mm"], answers[0]["rpy_deg"]
    response = server.solve(robot=urdf, target=target, rpy=rpy, footsteps="exact")
    numbers = [repr(float(v)) for v in (*target, *rpy)]
    expected = cli_json(
        "--robot", urdf, "--target", *numbers[:3], "--rpy", *numbers[3:], "--footsteps", "exact"
    )  # fmt: skip
    assert without_time(response.json()) == without_time(expected)
    assert expected["status"] == "reached" and expected["orientation_error_deg"] < 1.0


@pytest.mark.parametrize(
    ("fields", "args", "field"),
    [
        ({"target": "1 2"}, ["--target", "1", "2"], "target"),
        ({"task": 9}, ["--task", "9"], "task"),
        ({"task": 3, "footsteps": "greedy"}, ["--task", "3", "--footsteps", "greedy"], "footsteps"),
        (
            {"task": 3, "footsteps": "1 0 1"},
            ["--task", "3", "--footsteps", "1", "0", "1"],
            "footsteps",
        ),
        ({"task": 3, "epsilon": -1}, ["--task", "3", "--epsilon", "-1"], "epsilon"),
        ({"task": 3, "config": "0 0"}, ["--task", "3", "--config", "0", "0"], "config"),
        ({"task": 3, "broken": "wheel"}, ["--task", "3", "--broken", "wheel"], "broken"),
        ({"task": 3, "ee_frame": "nope"}, ["--task", "3", "--ee-frame", "nope"], "ee_frame"),
        ({"robot": "nope", "task": 3}, ["--robot", "nope", "--task", "3"], "robot"),
        ({"robot": "/dev/zero", "task": 3}, ["--robot", "/dev/zero", "--task", "3"], "robot"),
        ({"task": 3, "seed": "-1"}, ["--task", "3", "--seed", "-1"], "seed"),
        ({"task": 3, "rpy": "1 2"}, ["--task", "3", "--rpy", "1", "2"], "rpy"),
        ({"task": 3, "quat": "0 0 0 0"}, ["--task", "3", "--quat", "0", "0", "0", "0"], "quat"),
        (
            {"task": 3, "rpy": "0 0 0", "epsilon_rot": 0},
            ["--task", "3", "--rpy", "0", "0", "0", "--epsilon-rot", "0"],
            "epsilon_rot",
        ),
    ],
)
def test_api_errors_are_the_cli_lines_in_their_own_words(server, fields, args, field) -> None:
    """The same complaint: the CLI names its option (--config), the API its field (config)."""
    cli = run_cli("solve-target", *args, "--json")
    assert cli.returncode == 2 and cli.stdout == ""
    (line,) = cli.stderr.splitlines()
    response = server.solve(**fields)
    assert response.status_code == 400 and set(response.json()) == {"error"}
    error = response.json()["error"]
    assert response.headers["x-error-field"] == field and "--" not in error
    named = {"config": "configuration"}.get(field, field)
    in_cli_words = error.replace(f"invalid {named}:", f"invalid --{field.replace('_', '-')}:")
    assert line == f"error: {in_cli_words}"


@pytest.mark.parametrize(
    ("fields", "field", "error"),
    [
        ({"task": "abc"}, "task", "invalid task: 'abc'; expected a whole number"),
        ({"task": 3, "epsilon": "abc"}, "epsilon", "invalid epsilon: 'abc'; expected a number"),
        ({"task": 3, "max_iterations": 1.5}, "max_iterations", "invalid max_iterations: 1.5;"),
        ({"task": [3]}, "task", "invalid task: [3]; expected a whole number"),
    ],
)
def test_api_numbers_are_read_as_numbers_or_their_text(server, fields, field, error) -> None:
    response = server.solve(**fields)
    assert response.status_code == 400 and response.headers["x-error-field"] == field
    assert response.json()["error"].startswith(error)


def test_api_refuses_what_the_cli_has_no_option_for(server) -> None:
    response = server.solve(task=3, html="/tmp/x.html")
    assert response.status_code == 400
    error = response.json()["error"]
    assert error.startswith("invalid field: 'html'; expected one of: robot, mobile_base,")
    # Numbers may come as the text the CLI reads ("3", "0.5"), as JSON numbers, not as others.
    assert without_time(server.solve(task="3", epsilon="0.5").json()) == without_time(
        server.solve(task=3, epsilon=0.5).json()
    )
    assert server.solve(mobile_base="yes").json()["error"].endswith("expected true or false")
    not_json = server.client.post("/api/solve", content="task=3")
    assert not_json.status_code == 415
    assert set(not_json.json()) == {"error"}


def test_untrusted_urdf_paths_get_the_hardened_reading(server, tmp_path) -> None:
    entity = tmp_path / "entity.urdf"
    entity.write_text(
        '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
        '<robot name="r"><link name="a"><visual><geometry><box size="&x;"/></geometry>'
        "</visual></link></robot>"
    )
    huge = tmp_path / "huge.urdf"
    huge.write_bytes(b'<robot name="r">' + b" " * 10_000_001 + b"</robot>")
    for path in (entity, huge):
        cli = run_cli("solve-target", "--robot", str(path), "--target", "1", "2", "3")
        response = server.solve(robot=str(path), target=[1, 2, 3])
        assert response.status_code == 400
        assert response.json() == {"error": cli.stderr.strip().removeprefix("error: ")}
        assert "root:" not in response.text
    assert "DOCTYPE or an ENTITY" in server.solve(robot=str(entity), target=[1, 2, 3]).text
    scene = server.client.get("/api/scene.html", params={"robot": str(entity)})
    assert scene.status_code == 400 and "DOCTYPE" in scene.json()["error"]


def _listening(port: int) -> set[tuple[str, str]]:
    found = set()
    for table in ("tcp", "tcp6"):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            local, status = line.split()[1], line.split()[3]
            address, hex_port = local.rsplit(":", 1)
            if status == "0A" and int(hex_port, 16) == port:
                found.add((table, address))
    return found


def test_the_app_listens_on_127_0_0_1_only(server) -> None:
    assert _listening(server.port) == {("tcp", "0100007F")}
    # Another host name (DNS rebinding) and another site's page are refused.
    rebound = server.client.get("/api/robots", headers={"Host": f"evil.example:{server.port}"})
    assert rebound.status_code == 400
    foreign = server.client.post(
        "/api/solve", json={"task": 3}, headers={"Origin": "http://evil.example"}
    )
    assert foreign.status_code == 403 and "evil.example" in foreign.json()["error"]


def test_a_taken_port_is_one_line_exit_2(server) -> None:
    result = run_cli("app", "--port", str(server.port), timeout=60)
    assert result.returncode == 2
    assert result.stderr.strip() == (
        f"error: invalid --port: {server.port}; expected a free TCP port ({server.port} is in use)"
    )


def test_downloads_of_a_run(server) -> None:
    response = server.solve(task=3, footsteps="exact", trace=True)
    summary = response.json()
    run = response.headers["x-run"]
    details = server.client.get(f"/api/runs/{run}").json()
    assert details["f_obj_history_mm"][0] == summary["f_obj_init_mm"]
    assert details["f_obj_history_mm"][-1] == summary["f_obj_mm"]
    assert len(details["f_obj_history_mm"]) == summary["iterations"] + 1
    solution = server.client.get(f"/api/runs/{run}/solution.json")
    assert solution.headers["content-disposition"] == 'attachment; filename="solution.json"'
    assert solution.json() == summary
    trace = server.client.get(f"/api/runs/{run}/trace.jsonl").text.splitlines()
    assert len(trace) == sum(summary["message_counts"].values())
    assert {json.loads(line)["performative"] for line in trace} >= {"INFORM", "ACCEPT_PROPOSAL"}
    page = server.client.get(f"/api/runs/{run}/animation.html").text
    assert f"f_Obj {summary['f_obj_init_mm']:.3f} mm \u2192 {summary['f_obj_mm']:.3f} mm" in page
    assert "<script" in page
    figure = server.client.get(f"/api/runs/{run}/figure4.png")
    assert figure.headers["content-type"] == "image/png"
    assert figure.content[:8] == b"\x89PNG\r\n\x1a\n"
    # A run made without the trace gets it on demand: the same solve, run again.
    no_trace = server.solve(task=3, footsteps="exact").headers["x-run"]
    again = server.client.get(f"/api/runs/{no_trace}/trace.jsonl").text.splitlines()
    assert [json.loads(line) for line in again] == [json.loads(line) for line in trace]
    assert server.client.get("/api/runs/0000/solution.json").status_code == 404


def test_a_run_timed_plots_positions_and_velocities_and_downloads_its_trajectory(
    server, tmp_path
) -> None:
    """The page's motion: what solve-target --trajectory writes for the same solve."""
    response = server.solve(task=2, footsteps="exact")
    run = response.headers["x-run"]
    motion = server.client.get(f"/api/runs/{run}/motion").json()
    assert motion["joint_names"][:3] == ["base_x", "base_y", "base_theta"]
    times = motion["times_s"]
    assert times[0] == 0.0 and times[-1] == pytest.approx(motion["duration_s"])
    assert all(b > a for a, b in itertools.pairwise(times)) and len(times) <= 200
    limits = motion["velocity_limits"]
    assert limits[:3] == [None, None, None]
    for row in motion["velocities"]:
        for value, limit in zip(row[3:], limits[3:], strict=True):
            assert abs(value) <= limit * (1 + 1e-9)
    download = server.client.get(f"/api/runs/{run}/trajectory.json")
    assert download.headers["content-disposition"] == 'attachment; filename="trajectory.json"'
    written = tmp_path / "t.json"
    done = run_cli(
        "solve-target", "--task", "2", "--footsteps", "exact", "--trajectory", str(written)
    )
    assert done.returncode == 0, done.stderr
    page, cli = download.json(), json.loads(written.read_text())
    assert page["duration_s"] == pytest.approx(cli["duration_s"], rel=1e-12)
    assert page["points"][-1]["positions"] == pytest.approx(cli["points"][-1]["positions"])
    assert page["joint_names"] == motion["joint_names"]


def test_a_page_runs_one_job_at_a_time_and_can_cancel_it(server) -> None:
    # The base drives 4.7 m in steps of 0.01 mm: some 470,000 rounds, over half a minute.
    long_solve = {"task": 2, "footsteps": "0.001 0.01 0.001", "max_iterations": 1_000_000}
    first: dict[str, httpx.Response] = {}
    worker = threading.Thread(target=lambda: first.update(r=server.solve("tab-1", **long_solve)))
    worker.start()
    deadline = time.monotonic() + 60
    progress: dict = {}
    while time.monotonic() < deadline:
        progress = server.client.get("/api/progress", headers={"X-Page": "tab-1"}).json()
        if progress.get("iterations", 0) > 0:
            break
        time.sleep(0.02)
    assert progress["kind"] == "solve" and progress["iterations"] > 0
    # The event loop still answers (the solve runs in a thread); the same page is refused a
    # second job, another page is not.
    second = server.solve("tab-1", task=3)
    assert second.status_code == 409
    assert second.json() == {
        "error": "a solve is already running on this page; wait for it or cancel it first"
    }
    other = server.solve("tab-2", task=3, footsteps="exact")
    assert other.status_code == 200 and other.json()["status"] == "reached"
    cancel = server.client.post("/api/cancel", json={}, headers={"X-Page": "tab-1"})
    assert cancel.json() == {"cancelled": "solve"}
    worker.join(timeout=60)
    assert first["r"].status_code == 409
    assert first["r"].json() == {"error": "the solve was cancelled"}
    assert server.client.get("/api/progress", headers={"X-Page": "tab-1"}).json() == {"kind": None}
    assert server.solve("tab-1", task=3, footsteps="exact").status_code == 200


def test_a_study_matches_the_cli_study(server, tmp_path) -> None:
    fields = {"tasks": [1, 4], "cases": ["none", "joints_3_4"], "footsteps": "1 5", "workers": 1}
    started = server.client.post("/api/study", json=fields, headers={"X-Page": "study"})
    assert started.status_code == 202
    study, total = started.json()["id"], started.json()["total"]
    assert total == 2**3 * 2 * 2
    deadline = time.monotonic() + 300
    while (info := server.client.get(f"/api/studies/{study}").json())["state"] == "running":
        assert time.monotonic() < deadline
        time.sleep(0.2)
    assert info["state"] == "done", info
    assert info["done"] == total and info["figures"] == ["figure7.png", "figure8.png"]
    assert info["tables_html"].count("<table>") == 4
    out = tmp_path / "cli"
    cli = run_cli(
        "study", "--out", str(out), "--tasks", "1", "4", "--cases", "none", "joints_3_4",
        "--footsteps", "1", "5", "--workers", "1",
    )  # fmt: skip
    assert cli.returncode == 0, cli.stderr
    tables = server.client.get(f"/api/studies/{study}/tables.md").text
    assert tables == (out / "tables.md").read_text()
    rows = list(
        csv.DictReader(server.client.get(f"/api/studies/{study}/results.csv").text.splitlines())
    )
    cli_rows = list(csv.DictReader((out / "results.csv").read_text().splitlines()))
    assert [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows] == [
        {k: v for k, v in r.items() if k != "wall_time_s"} for r in cli_rows
    ]
    figure = server.client.get(f"/api/studies/{study}/figure7.png")
    assert figure.content[:8] == b"\x89PNG\r\n\x1a\n"
    refused = server.client.get(f"/api/studies/{study}/..%2F..%2Fetc%2Fpasswd")
    assert refused.status_code == 404


def test_a_bad_study_is_refused_before_it_starts(server) -> None:
    response = server.client.post("/api/study", json={"cases": ["wheels"]})
    assert response.status_code == 400
    cli = run_cli("study", "--cases", "wheels", "--out", "/tmp/mmagents-unused-study")
    assert response.json() == {"error": cli.stderr.strip().removeprefix("error: ")}
    assert not Path("/tmp/mmagents-unused-study/results.csv").exists()


def test_solve_request_from_json_names_the_field() -> None:
    assert from_json(SolveRequest, {"max-iterations": 5}).options.max_iterations == 5
    assert from_json(SolveRequest, {"target": [1, 2.5, -3]}).target == (1.0, 2.5, -3.0)
    assert from_json(SolveRequest, {"target": "1, 2.5 -3"}).target == (1.0, 2.5, -3.0)
    with pytest.raises(InvalidInput, match=r"invalid target: \[1, True, 3\]") as caught:
        from_json(SolveRequest, {"target": [1, True, 3]})
    assert caught.value.field == "target"


def test_a_study_can_be_cancelled_and_keeps_its_finished_cells(server) -> None:
    page = {"X-Page": "study-cancel"}
    started = server.client.post("/api/study", json={"workers": 1}, headers=page).json()
    assert started["total"] == 27 * 5 * 3  # the paper's grid: {1, 5, 10}^3, 5 tasks, 3 cases
    busy = server.solve("study-cancel", task=3)
    assert busy.status_code == 409
    assert busy.json() == {
        "error": "a study is already running on this page; wait for it or cancel it first"
    }
    deadline = time.monotonic() + 120
    while server.client.get(f"/api/studies/{started['id']}").json()["done"] < 2:
        assert time.monotonic() < deadline
        time.sleep(0.05)
    assert server.client.post("/api/cancel", json={}, headers=page).json() == {"cancelled": "study"}
    while (info := server.client.get(f"/api/studies/{started['id']}").json())["state"] == "running":
        assert time.monotonic() < deadline
        time.sleep(0.05)
    assert info["state"] == "cancelled" and 2 <= info["done"] < info["total"]
    rows = server.client.get(f"/api/studies/{started['id']}/results.csv").text.splitlines()
    assert len(rows) == 1 + info["done"]  # the header and every finished cell
    assert server.solve("study-cancel", task=3, footsteps="exact").status_code == 200


def test_a_solve_on_spade_answers_as_the_cli_and_cancels(server) -> None:
    need_spade()
    fields = {"task": 3, "footsteps": "exact", "runtime": "spade"}
    expected = cli_json("--task", "3", "--footsteps", "exact", "--runtime", "spade")
    assert without_time(server.solve("spade", **fields).json()) == without_time(expected)
    # Task 2 with {1, 1, 1} takes some 3,500 rounds over XMPP: cancelled after a few.
    first: dict[str, httpx.Response] = {}
    long_solve = {"task": 2, "footsteps": "1 1 1", "runtime": "spade"}
    worker = threading.Thread(target=lambda: first.update(r=server.solve("spade", **long_solve)))
    worker.start()
    deadline = time.monotonic() + 120
    while (
        server.client.get("/api/progress", headers={"X-Page": "spade"}).json().get("iterations", 0)
        < 5
    ):
        assert time.monotonic() < deadline
        time.sleep(0.05)
    server.client.post("/api/cancel", json={}, headers={"X-Page": "spade"})
    worker.join(timeout=60)
    assert first["r"].json() == {"error": "the solve was cancelled"}
    again = server.solve("spade", **fields)
    assert again.status_code == 200, again.text  # the platform was stopped cleanly


def test_a_target_in_metres_is_warned_about_on_the_page(server) -> None:
    cli = run_cli("solve-target", "--target", "-0.33", "-0.63", "1.08", "--json")
    (warning,) = cli.stderr.splitlines()
    response = server.solve(target=[-0.33, -0.63, 1.08])
    assert without_time(response.json()) == without_time(json.loads(cli.stdout))
    details = server.client.get(f"/api/runs/{response.headers['x-run']}").json()
    assert details["warnings"] == [warning.removeprefix("warning: ")]
    fine = server.solve(task=3, footsteps="exact").headers["x-run"]
    assert server.client.get(f"/api/runs/{fine}").json()["warnings"] == []


def test_a_urdf_from_anywhere_shows_only_meshes_of_its_own_folders(server, tmp_path) -> None:
    pytest.importorskip("umsgpack")
    from tests.test_viz import commands

    stl = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n"
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "secret.stl").write_text(stl)
    (tmp_path / "arm" / "meshes").mkdir(parents=True)
    (tmp_path / "arm" / "meshes" / "own.stl").write_text(stl)
    (tmp_path / "arm" / "urdf").mkdir()
    urdf = tmp_path / "arm" / "urdf" / "arm.urdf"
    visual = '<visual><geometry><mesh filename="{}"/></geometry></visual>'
    urdf.write_text(
        f'<robot name="arm"><link name="a">{visual.format(tmp_path / "elsewhere" / "secret.stl")}'
        f'</link><link name="b">{visual.format("../meshes/own.stl")}</link>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    scene = server.client.get("/api/scene.html", params={"robot": str(urdf)})
    assert scene.status_code == 200
    objects = {c["path"] for c in commands(scene.text) if c["type"] == "set_object"}
    assert "/meshcat/arm/visuals/b_0" in objects  # its own mesh
    assert not any("visuals/a_" in path for path in objects)  # the one outside: left out


def test_open_shows_the_page_in_the_users_browser(tmp_path) -> None:
    opened = tmp_path / "opened.txt"
    script = f"import sys; open({str(opened)!r}, 'w').write(sys.argv[1])"
    env = {**os.environ, "BROWSER": f'{sys.executable} -c "{script}" %s'}
    process = subprocess.Popen(
        [sys.executable, "-m", "mmagents", "app", "--port", "0", "--open"],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert process.stdout is not None
        url = process.stdout.readline().split()[2]
        deadline = time.monotonic() + 30
        while not opened.exists() or not opened.read_text():
            assert time.monotonic() < deadline
            time.sleep(0.05)
        assert opened.read_text() == url
        assert httpx.get(url).status_code == 200
    finally:
        process.terminate()
        process.wait(timeout=30)


JSON_VALUE = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=12),
    st.lists(
        st.one_of(st.integers(-3000, 3000), st.floats(-3000, 3000), st.text(max_size=4)), max_size=7
    ),
)
#: Mostly the options' own names (some misspelt), with values of every JSON type, and the
#: kinds of text the options take.
KEYS = st.sampled_from(
    ["robot", "mobile_base", "ee_frame", "task", "target", "config", "base", "footsteps",
     "epsilon", "broken", "restarts", "seed", "trace", "max-iterations", "rpy", "pose_weight",
     "free_axis", "obstacles"]
)  # fmt: skip
TEXTS = st.sampled_from(["robuter_ulm", "exact", "adaptive 2 4 3", "1 5 1", "0 60 0 0 32 0", "3"])
FIELDS = st.dictionaries(
    st.one_of(KEYS, KEYS, KEYS, st.text(max_size=8)),
    st.one_of(JSON_VALUE, TEXTS),
    max_size=2,
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fields=FIELDS, task=st.integers(1, 5))
def test_the_app_answers_any_json_with_a_solution_or_one_error(server, fields, task) -> None:
    # A paper task, with up to two fields of any name and JSON type on top of it.
    fields = {"task": task, **fields, "max_iterations": 40}  # each solve short
    response = server.client.post("/api/solve", json=fields)
    event(f"HTTP {response.status_code}")
    assert response.status_code in (200, 400), response.text
    body = response.json()
    if response.status_code == 400:
        assert set(body) == {"error"} and body["error"] and "\n" not in body["error"]
    else:
        assert body["iterations"] <= 40 and math.isfinite(body["f_obj_mm"])


def test_without_the_app_extra_the_command_says_what_to_install() -> None:
    # As on a plain install: uvicorn cannot be imported.
    code = (
        "import sys; sys.modules['uvicorn'] = None; from mmagents.cli.main import run; "
        "sys.exit(run(['app', '--port', '0']))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr == (
        "error: the app needs uvicorn, which is not installed: pip install 'mmagents[app]'\n"
    )


def test_a_body_over_the_limit_is_refused_before_it_is_read(server) -> None:
    json_type = {"Content-Type": "application/json"}
    big = b'{"task": 3, "seed": "' + b"1" * (2 << 20) + b'"}'
    response = server.client.post("/api/solve", content=big, headers=json_type)
    assert response.status_code == 413
    assert response.json() == {"error": "the request body is over 1048576 bytes"}

    def chunks() -> Iterator[bytes]:  # sent without a length: refused as it grows
        yield b'{"task": 3, "seed": "'
        for _ in range(40):
            yield b"1" * 65536
        yield b'"}'

    response = server.client.post("/api/solve", content=chunks(), headers=json_type)
    assert response.status_code == 413 and "over 1048576 bytes" in response.json()["error"]


def test_json_nested_too_deep_is_one_error(server) -> None:
    json_type = {"Content-Type": "application/json"}
    deep = "[" * 100_000 + "]" * 100_000
    response = server.client.post("/api/solve", content=deep, headers=json_type)
    assert response.status_code == 400
    assert response.json() == {"error": "the request body is nested more than 16 deep"}
    target: object = [1, 2, 3]
    for _ in range(20):
        target = [target]
    response = server.solve(task=3, target=target)
    assert response.status_code == 400 and "nested more than 16 deep" in response.json()["error"]


def test_a_name_the_system_refuses_is_one_error(server, tmp_path) -> None:
    for name in ("a" * 300, str(tmp_path / ("b" * 300 + ".urdf")), "x/" * 3000):
        response = server.solve(robot=name, task=3)
        assert response.status_code == 400 and response.headers["x-error-field"] == "robot"
        assert "is not a bundled robot nor an existing URDF file" in response.json()["error"]
        cli = run_cli("solve-target", "--robot", name, "--task", "3")
        assert cli.returncode == 2 and len(cli.stderr.splitlines()) == 1
        assert "Traceback" not in cli.stderr and cli.stderr.startswith("error: ")


def test_figure4_of_a_first_solve_in_a_new_scene_replays_it(server) -> None:
    """The replay behind Figure 4 is the same solve, even when the run built the scene's
    checks and the replay reuses them (it was 400: "the solve ran differently")."""
    box = "[[box]]\nsize = [150, 150, 150]\nposition = [900, 901.25, 300]\n"  # a World of its own
    answer = server.solve(task=3, scene_text=box)
    assert answer.status_code == 200, answer.text
    figure = server.client.get(f"/api/runs/{answer.headers['x-run']}/figure4.png")
    assert figure.status_code == 200, figure.text
    assert figure.content[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("seed", [-1, 2**63, 1e300])
def test_a_sample_seed_out_of_range_is_400(server, seed) -> None:
    answer = server.client.post("/api/sample", json={"seed": seed})
    assert answer.status_code == 400
    assert answer.json()["error"].startswith(f"invalid seed: {seed!r}"[:20])


def test_a_pose_weight_without_a_pose_is_400_as_in_the_cli(server) -> None:
    for weight in (100, "nan", -1):
        answer = server.solve(task=3, pose_weight=weight)
        assert answer.status_code == 400
        assert "expected none without rpy or quat (a pose target)" in answer.json()["error"]
    with_pose = server.solve(task=3, rpy="0 0 0", pose_weight=100, max_iterations=1)
    assert with_pose.status_code == 200, with_pose.text
    free = server.solve(task=3, free_axis="z")
    cli = run_cli("solve-target", "--task", "3", "--free-axis", "z")
    assert free.status_code == 400 and free.headers["X-Error-Field"] == "free_axis"
    assert (
        cli.stderr
        == "error: "
        + free.json()["error"]
        .replace("invalid free_axis:", "invalid --free-axis:")
        .replace("without rpy or quat", "without --rpy or --quat")
        + "\n"
    )


def _crate_on_the_blind_path() -> dict:
    """A box (as the page sends it) where task 3's blind exact solve passes midway."""
    from mmagents import paper_task, solve

    robot, task = Robot.load("robuter_ulm"), paper_task(3)
    blind = solve(robot, task.target, task.configuration, task.base, footsteps="exact")
    centre = robot.effector(blind.trajectory[len(blind.trajectory) // 2]) * 1000
    return {
        "name": "crate",
        "size": [150, 150, 150],
        "position": [round(float(v), 1) for v in centre],
        "rpy": [0, 0, 30],
    }


def test_api_solve_takes_obstacles_and_footsteps_as_json_as_the_cli_its_text(
    server, tmp_path
) -> None:
    """The page's boxes as a scene's tables and its footsteps as an object: the same
    Solution as solve-target's --scene file and --footsteps text."""
    crate = _crate_on_the_blind_path()
    scene = tmp_path / "crate.toml"
    scene.write_text(
        "[[box]]\nname = 'crate'\n"
        + "".join(f"{key} = {crate[key]}\n" for key in ("size", "position", "rpy"))
    )
    blind = cli_json("--task", "3", "--footsteps", "exact")
    for footsteps, words in [
        ({"policy": "exact"}, ["exact"]),
        ({"policy": "adaptive", "joint": 2, "translation": 4, "rotation": 3}, ["adaptive", "2", "4", "3"]),
        ({"policy": "fixed", "joint": 1, "translation": 5, "rotation": 1}, ["1", "5", "1"]),
    ]:  # fmt: skip
        expected = cli_json("--task", "3", "--footsteps", *words, "--scene", str(scene))
        answer = server.solve(task=3, footsteps=footsteps, obstacles={"box": [crate]})
        assert answer.status_code == 200, answer.text
        assert without_time(answer.json()) == without_time(expected)
        assert expected["min_distance_mm"] >= 10.0
        info = server.client.get(f"/api/runs/{answer.headers['X-Run']}").json()
        assert info["scene"] and info["min_distance_mm"] == expected["min_distance_mm"]
        if words == ["exact"]:  # the box is in the way: the solve goes round it
            assert expected["effector_mm"] != blind["effector_mm"]
            assert expected["message_counts"] != blind["message_counts"]
    # A bad box is named as in the scene file; the boxes and scene_text (TOML) are one scene.
    bad = server.solve(task=3, obstacles={"box": [{**crate, "size": [150, -1, 150]}]})
    assert bad.status_code == 400 and bad.headers["X-Error-Field"] == "scene"
    assert bad.json()["error"] == (
        "invalid box 'crate': size: [150, -1, 150]; expected three lengths > 0 [mm] (x, y, z)"
    )
    twice = server.solve(task=3, obstacles={"box": [crate]}, scene_text=scene.read_text())
    assert twice.status_code == 400 and twice.headers["X-Error-Field"] == "scene"
    assert twice.json()["error"] == "invalid box: name: 'crate'; expected a name of its own"


def _without_uuids(drawn: list[dict]) -> str:
    """Meshcat commands as text, without the uuids each drawing makes anew."""
    uuid = r'"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}"'
    return re.sub(uuid, '""', json.dumps(drawn, default=repr))


def test_scene_html_takes_the_pages_boxes_as_json_text(server) -> None:
    """GET /api/scene.html's ``obstacles``: the boxes as POST /api/solve takes them."""
    pytest.importorskip("umsgpack")
    from tests.test_viz import commands

    crate = {"name": "crate", "size": [200, 200, 200], "position": [-200, 300, 700]}
    shown = server.client.get(
        "/api/scene.html", params={"obstacles": json.dumps({"box": [crate]}), "margin": "20"}
    )
    assert shown.status_code == 200, shown.text
    toml = "[[box]]\nname = 'crate'\nsize = [200, 200, 200]\nposition = [-200, 300, 700]\n"
    same = server.client.get("/api/scene.html", params={"scene_text": toml, "margin": "20"})
    drawn = commands(shown.text)
    assert _without_uuids(drawn) == _without_uuids(commands(same.text))
    assert "/meshcat/mmagents/scene/1" in {c["path"] for c in drawn if c["type"] == "set_object"}
    for text, error in [
        ("{box", "invalid obstacles: '{box'; expected JSON nested at most 16 deep"),
        ("[" * 20 + "]" * 20, "expected JSON nested at most 16 deep"),
        ('{"box": 3}', "invalid scene: 'box'; expected [[box]] tables, each one box"),
    ]:
        refused = server.client.get("/api/scene.html", params={"obstacles": text})
        assert refused.status_code == 400 and error in refused.json()["error"]
    assert refused.headers["X-Error-Field"] == "scene"
