"""The app stops working for nobody: a job whose client went away, or that nobody asks
about, is cancelled; SIGTERM/SIGINT stop it at once; its studies' folders go with them.

Every test runs `mmagents app` as a real process and talks HTTP to it.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

httpx = pytest.importorskip("httpx")
pytest.importorskip("starlette")  # the app extra; make test installs it

#: A solve of some 470,000 rounds (the base drives 4.7 m in steps of 0.01 mm): seconds on the
#: compiled core, minutes on the Python agents.
LONG_SOLVE = {"task": 2, "footsteps": "0.001 0.01 0.001", "max_iterations": 1_000_000}
#: A study of 405 cells (27 combinations, five tasks, three cases) of tiny footsteps: each
#: cell runs to its iteration limit, tens of seconds in all on the compiled core.
LONG_STUDY = {"footsteps": "0.01 0.02 0.05", "workers": 1}
#: A study of one cell.
ONE_CELL = {"tasks": [3], "cases": ["none"], "footsteps": "5", "workers": 1}


def cores() -> int:
    return len(os.sched_getaffinity(0))


class App:
    """`mmagents app --port 0 ARGS` as a subprocess (TMPDIR: ``tmp``), and a client."""

    def __init__(self, tmp: Path, *args: str) -> None:
        self.tmp = tmp
        self.process = subprocess.Popen(
            [sys.executable, "-m", "mmagents", "app", "--port", "0", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "TMPDIR": str(tmp)},
        )
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        assert line.startswith("mmagents app: http://127.0.0.1:"), line + self.stderr()
        self.url = line.split()[2]
        self.port = int(self.url.rsplit(":", 1)[1].strip("/"))
        self.client = httpx.Client(base_url=self.url, timeout=120)

    def stderr(self) -> str:
        assert self.process.stderr is not None
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        return self.process.stderr.read()

    def post(self, path: str, page: str, **fields: object) -> httpx.Response:
        return self.client.post(path, json=fields, headers={"X-Page": page})

    def progress(self, page: str) -> dict:
        return self.client.get("/api/progress", headers={"X-Page": page}).json()

    def solving(self, page: str) -> dict:
        """Wait until ``page``'s solve made a move; its progress."""
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            progress = self.progress(page)
            if progress.get("iterations", 0) > 0:
                return progress
            time.sleep(0.02)
        raise AssertionError(f"{page}'s solve never moved: {progress}")

    def study_folders(self) -> list[Path]:
        return sorted(self.tmp.glob("mmagents-app-*/study-*"))

    def close(self) -> None:
        self.client.close()
        if self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=30)


@pytest.fixture
def start(tmp_path: Path) -> Iterator[Callable[..., App]]:
    apps: list[App] = []

    def started(*args: str) -> App:
        apps.append(App(tmp_path, *args))
        return apps[-1]

    yield started
    for app in apps:
        app.close()


def eventually(check: Callable[[], bool], within_s: float) -> float:
    """How long ``check()`` took to hold [s]; fails past ``within_s``."""
    began = time.monotonic()
    while not check():
        assert time.monotonic() - began < within_s, f"not within {within_s} s"
        time.sleep(0.02)
    return time.monotonic() - began


def open_solve(app: App, page: str) -> socket.socket:
    """A long solve's POST on a raw connection of its own, left open (the response unread)."""
    body = json.dumps(LONG_SOLVE).encode()
    sock = socket.create_connection(("127.0.0.1", app.port))
    head = (
        "POST /api/solve HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
        f"X-Page: {page}\r\nContent-Length: {len(body)}\r\n\r\n"
    )
    sock.sendall(head.encode() + body)
    return sock


# --- a client that goes away, a job nobody asks about ------------------------------------


def test_a_solve_whose_client_disconnects_is_cancelled_at_once(start) -> None:
    app = start()
    connection = open_solve(app, "tab")
    app.solving("tab")
    connection.close()  # the tab closed, the script interrupted
    took = eventually(lambda: app.progress("tab") == {"kind": None}, within_s=2)
    assert took < 2
    # The page is free at once: no 409 while a solve runs on for nobody.
    again = app.post("/api/solve", "tab", task=3, footsteps="exact")
    assert again.status_code == 200 and again.json()["status"] == "reached"


def test_a_solve_whose_client_waits_is_not_cancelled_by_the_idle_time(start) -> None:
    # Nothing polls it: the open request is what says its client is there.
    app = start("--idle-cancel", "0.2")
    began = time.monotonic()
    answer = app.post("/api/solve", "api", **{**LONG_SOLVE, "max_iterations": 200_000})
    # It outlived the idle time (some 1 s here on the compiled core, 11 s on the Python agents).
    assert time.monotonic() - began > 0.2
    assert answer.status_code == 200
    assert answer.json()["status"] == "iteration_limit" and answer.json()["iterations"] == 200_000


def test_a_study_nobody_asks_about_is_cancelled_after_the_idle_time(start) -> None:
    app = start("--idle-cancel", "1.5")
    started = app.post("/api/study", "closed-tab", **LONG_STUDY)
    assert started.status_code == 202
    study = started.json()["id"]
    time.sleep(2.5)  # nobody polls: the page was closed; then asking comes too late
    assert app.client.get(f"/api/studies/{study}").json()["done"] < 405
    state = lambda: app.client.get(f"/api/studies/{study}").json()["state"]  # noqa: E731
    eventually(lambda: state() != "running", within_s=10)  # at the cell it was on
    info = app.client.get(f"/api/studies/{study}").json()
    assert info["state"] == "cancelled", info
    assert info["error"] == "cancelled: nobody asked about it for 1.5 s"
    assert 0 < info["done"] < info["total"] == 405
    assert app.progress("closed-tab") == {"kind": None}


def test_a_study_its_page_polls_runs_past_the_idle_time(start) -> None:
    app = start("--idle-cancel", "2")
    study = app.post("/api/study", "open-tab", **LONG_STUDY).json()["id"]
    for _ in range(8):  # 4 s, two idle times, each bridged by polls
        time.sleep(0.5)
        assert app.client.get(f"/api/studies/{study}").json()["state"] == "running"
    for _ in range(6):  # the page's own progress poll counts too
        time.sleep(0.5)
        assert app.progress("open-tab")["kind"] == "study"
    assert app.client.get(f"/api/studies/{study}").json()["state"] == "running"
    assert app.post("/api/cancel", "open-tab").json() == {"cancelled": "study"}


def test_the_idle_time_is_checked_like_any_option() -> None:
    for bad in ("0", "-1", "nan"):
        result = subprocess.run(
            [sys.executable, "-m", "mmagents", "app", "--port", "0", "--idle-cancel", bad],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert result.returncode == 2, result.stderr
        assert result.stderr == (
            f"error: invalid --idle-cancel: {float(bad)!r}; expected a time > 0 [s] (inf: never)\n"
        )


# --- stopping with a job in flight ------------------------------------------------------


def children_of(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_with_a_solve_in_flight_exits_within_2_s(start, sig) -> None:
    app = start()
    answer: dict[str, httpx.Response] = {}

    def solve() -> None:
        answer["r"] = app.post("/api/solve", "tab", **LONG_SOLVE)

    worker = threading.Thread(target=solve)
    worker.start()
    app.solving("tab")
    began = time.monotonic()
    app.process.send_signal(sig)
    code = app.process.wait(timeout=60)
    took = time.monotonic() - began
    worker.join(timeout=10)
    assert took < 2, f"exited {took:.1f} s after {sig.name}"
    # SIGTERM exits as the CLI does on it (128 + 15); Ctrl-C is an ordinary stop.
    assert code == (143 if sig == signal.SIGTERM else 0), app.stderr()
    assert answer["r"].status_code == 409
    assert answer["r"].json() == {"error": "the solve was cancelled"}
    assert "Traceback" not in app.stderr()
    assert list(app.tmp.glob("mmagents-app-*")) == []  # its folder removed


def test_sigterm_with_a_study_on_worker_processes_exits_within_2_s(start) -> None:
    workers = min(2, cores())
    app = start()
    # Cells of tens of seconds each on the compiled core (steps of 0.001 mm, up to ten
    # million of them), on worker processes.
    slow = {"tasks": [3, 5], "cases": ["none"], "footsteps": "0.001", "workers": workers}
    study = app.post("/api/study", "tab", **slow, max_iterations=10_000_000).json()["id"]
    eventually(lambda: len(children_of(app.process.pid)) >= workers, within_s=30)
    time.sleep(2)  # the workers are well into their cells
    assert app.client.get(f"/api/studies/{study}").json()["done"] == 0
    spawned = children_of(app.process.pid)
    began = time.monotonic()
    app.process.send_signal(signal.SIGTERM)
    code = app.process.wait(timeout=60)
    took = time.monotonic() - began
    assert took < 2 and code == 143, (took, code)
    eventually(lambda: not any(alive(pid) for pid in spawned), within_s=2)  # no orphan
    assert list(app.tmp.glob("mmagents-app-*")) == []


# --- bounds and politeness --------------------------------------------------------------


def test_study_workers_are_capped_at_the_machines_cores(start) -> None:
    app = start()
    expected = f"a whole number from 1 to {cores()} (this machine's cores)"
    for workers in (1_000_000, cores() + 1, 0):
        refused = app.post("/api/study", "api", **{**ONE_CELL, "workers": workers})
        assert refused.status_code == 400
        assert refused.json() == {"error": f"invalid workers: {workers}; expected {expected}"}
        assert refused.headers["x-error-field"] == "workers"
    assert app.study_folders() == []  # nothing started
    taken = app.post("/api/study", "api", **{**ONE_CELL, "workers": cores()})
    assert taken.status_code == 202


def test_the_limits_are_what_the_app_enforces(start) -> None:
    app = start("--idle-cancel", "30")
    limits = app.client.get("/api/limits").json()
    assert limits == {
        "workers": cores(),
        "study_cells": 100_000,
        "body_bytes": 1 << 20,
        "idle_cancel_s": 30.0,
    }
    never = start("--idle-cancel", "inf").client.get("/api/limits").json()
    assert never["idle_cancel_s"] is None


def test_json_media_types_are_case_insensitive(start) -> None:
    app = start()
    robot = b'{"robot": "robuter_ulm"}'
    for content_type in (
        "APPLICATION/JSON",
        "Application/Json",
        "application/json; charset=utf-8",
        "Application/JSON ; Charset=UTF-8",
    ):
        answer = app.client.post(
            "/api/robot", content=robot, headers={"Content-Type": content_type}
        )
        assert answer.status_code == 200, (content_type, answer.text)
        assert answer.json()["name"] == "robuter_ulm"
    for content_type in ("text/json", "application/jsonx", ""):
        refused = app.client.post(
            "/api/robot", content=robot, headers={"Content-Type": content_type}
        )
        assert refused.status_code == 415
        assert refused.json() == {
            "error": "the request body must be JSON (Content-Type: application/json)"
        }


def wait_done(app: App, study: str) -> dict:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        info = app.client.get(f"/api/studies/{study}").json()
        if info["state"] != "running":
            return info
        time.sleep(0.05)
    raise AssertionError(f"study {study} still runs")


def test_a_study_the_app_forgets_has_its_folder_removed(start) -> None:
    app = start()
    long = app.post("/api/study", "long", **LONG_STUDY).json()["id"]
    (long_folder,) = app.study_folders()
    quick = []
    for _ in range(9):  # the app keeps 8: the long study is forgotten first, then quick[0]
        quick.append(app.post("/api/study", "quick", **ONE_CELL).json()["id"])
        assert wait_done(app, quick[-1])["state"] == "done"
    # The running study it forgot is cancelled (its page is free), then its folder goes.
    eventually(lambda: app.progress("long") == {"kind": None}, within_s=10)
    eventually(lambda: not long_folder.exists(), within_s=2)
    assert app.client.get(f"/api/studies/{long}").status_code == 404
    assert app.client.get(f"/api/studies/{quick[0]}").status_code == 404
    folders = app.study_folders()
    assert len(folders) == 8  # the kept studies' only
    assert all((folder / "results.csv").is_file() for folder in folders)
    assert app.client.get(f"/api/studies/{quick[-1]}/results.csv").status_code == 200


def test_the_tests_leave_no_dask_scratch_space(tmp_path) -> None:
    pytest.importorskip("distributed")
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "tests/test_study_run.py", "-k", "dask", "-q",
         "-p", "no:cacheprovider", f"--basetemp={tmp_path / 'base'}"],
        capture_output=True, text=True, timeout=300, env={**os.environ, "TMPDIR": str(scratch)},
        cwd=Path(__file__).parents[1],
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 passed" in result.stdout
    assert sorted(p.name for p in scratch.iterdir()) == []  # no dask-scratch-space


def test_robots_are_lent_to_as_many_solves_at_once_as_there_are_cores() -> None:
    """A third concurrent request on two slots waits, is lent a robot given back, and a
    wait that its job cancels ends at once."""
    from mmagents.adapters.inputs import SolveRequest
    from mmagents.web.jobs import Cancelled, Robots

    robots = Robots(at_once=2)
    request = SolveRequest(robot="robuter_ulm")
    lent: list[object] = []
    with robots.use(request) as first, robots.use(request) as second:
        assert first is not second
        cancel = threading.Event()
        waited: list[str] = []

        def third() -> None:
            try:
                with robots.use(request, cancel):
                    waited.append("lent")
            except Cancelled:
                waited.append("cancelled")

        thread = threading.Thread(target=third)
        thread.start()
        thread.join(0.5)
        assert thread.is_alive() and waited == []  # both slots are taken: it waits
        cancel.set()
        thread.join(5)
        assert waited == ["cancelled"]
        lent += [first, second]
    with robots.use(request) as again:
        assert any(again is robot for robot in lent)  # given back, lent again, not reloaded
