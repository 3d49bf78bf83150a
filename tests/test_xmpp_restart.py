"""Served agents that stop and come back, and servers that go: on pyjabber and on Prosody.

A restarted ``agents serve`` takes its agents' accounts over (the older session dropped, as
XMPP's resource conflict rules allow) and the next solves hear it; ``agents serve`` exits 2
naming the server once its server has gone; ``agents server`` refuses a port in use before
it says anything; Prosody stops within 2 s of a SIGTERM. Every served agent and every
``agents server`` is a real subprocess.
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import need_spade

need_spade()

from mmagents import Robot, Solution, paper_task, solve  # noqa: E402
from mmagents.xmpp.prosody import ProsodyServer  # noqa: E402
from mmagents.xmpp.server import PASSWORD_VARIABLE, EmbeddedServer, RunServer, free_port  # noqa: E402
from tests.test_exits import alive, children, eventually, listening  # noqa: E402
from tests.test_spade import _same  # noqa: E402

HAS_PROSODY = shutil.which("prosody") is not None
KINDS = [
    "embedded",
    pytest.param(
        "prosody", marks=pytest.mark.skipif(not HAS_PROSODY, reason="Prosody not installed")
    ),
]
SPLIT = [
    ["ulm_joint1", "ulm_joint2", "ulm_joint3", "base"],
    ["ulm_joint4", "ulm_joint5", "ulm_joint6"],
]
TASK = paper_task(3)
#: How long a served process has to notice that its server or its session is gone [s].
NOTICE_S = 10.0


def _server(kind: str) -> RunServer:
    return ProsodyServer() if kind == "prosody" else EmbeddedServer()


@pytest.fixture(params=KINDS)
def server(request: pytest.FixtureRequest) -> Iterator[RunServer]:
    with _server(request.param) as started:
        yield started


def _serve(server: RunServer, agents: list[str], team: str) -> subprocess.Popen[str]:
    command = [sys.executable, "-m", "mmagents", "agents", "serve", "--xmpp", server.address]
    command += ["--team", team, "--ca", str(server.ca_file)]
    command += [arg for name in agents for arg in ("--agent", name)]
    env = {**os.environ, PASSWORD_VARIABLE: server.password}
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    assert process.stdout is not None
    line = process.stdout.readline()  # "serving N agents on ...", once all are logged in
    assert line.startswith(f"serving {len(agents)} agents"), line + _rest(process)
    return process


def _rest(process: subprocess.Popen[str]) -> str:
    return "" if process.poll() is None else process.stderr.read()  # type: ignore[union-attr]


def _stop(processes: list[subprocess.Popen[str]]) -> None:
    for process in processes:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGCONT)
            process.kill()
        process.wait(timeout=30)


def _remote(robot: Robot, server: RunServer, team: str) -> Solution:
    args = (robot, TASK.target, TASK.configuration, TASK.base)
    options = {"xmpp": server.address, "password": server.password, "ca": server.ca_file}
    return solve(
        *args, footsteps="exact", runtime="spade", remote_agents=True, team=team, **options
    )


def test_restarted_agents_are_heard_by_the_next_solves(robuter: Robot, server: RunServer) -> None:
    """SIGTERM to both serving processes, the same agents served again: the solves after it
    equal the in-process one (on dcfe413's pyjabber every agent failed in round 1: the
    messages to their accounts went to the logged-out sessions)."""
    team = f"team{uuid.uuid4().hex[:8]}"
    local = solve(robuter, TASK.target, TASK.configuration, TASK.base, footsteps="exact")
    assert (local.status.value, local.rounds) == ("reached", 20)
    served = [_serve(server, names, team) for names in SPLIT]
    try:
        first = _remote(robuter, server, team)
        _same(local, first)
        for _ in range(2):  # twice: a restarted agent's own logout must not deafen it either
            for process in served:
                process.send_signal(signal.SIGTERM)
                assert process.wait(timeout=30) == 128 + signal.SIGTERM
            served = [_serve(server, names, team) for names in SPLIT]
            again = _remote(robuter, server, team)
            assert not again.failed and not again.dropped, (again.failed, again.dropped)
            _same(local, again)
    finally:
        _stop(served)


def test_a_new_session_takes_the_account_over_from_a_frozen_one(
    robuter: Robot, server: RunServer
) -> None:
    """One process frozen (SIGSTOP), its agents served again by another: the solve hears
    the new ones only, and the old process, woken, says why it stops and exits 2."""
    team = f"team{uuid.uuid4().hex[:8]}"
    local = solve(robuter, TASK.target, TASK.configuration, TASK.base, footsteps="exact")
    served = [_serve(server, names, team) for names in SPLIT]
    try:
        old = served[1]
        os.kill(old.pid, signal.SIGSTOP)
        served.append(_serve(server, SPLIT[1], team))
        remote = _remote(robuter, server, team)
        assert not remote.failed and not remote.dropped, (remote.failed, remote.dropped)
        _same(local, remote)
        os.kill(old.pid, signal.SIGCONT)
        assert old.wait(timeout=NOTICE_S) == 2
        assert old.stderr is not None
        lines = old.stderr.read().strip().splitlines()
        assert len(lines) == 1, lines
        assert lines[0].startswith(f"error: cannot reach the XMPP server at {server.address}: ")
        assert f"{team}.ulm_joint" in lines[0]
        assert "logged in again elsewhere" in lines[0], lines[0]
        assert _remote(robuter, server, team).failed == ()  # the new process still serves
    finally:
        _stop(served)


def _cli(args: list[str], env: dict[str, str]) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "mmagents", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


@pytest.fixture
def platform_env(tmp_path: Path) -> dict[str, str]:
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    return {**os.environ, PASSWORD_VARIABLE: secrets.token_urlsafe(16), "TMPDIR": str(scratch)}


@pytest.mark.parametrize("kind", KINDS)
def test_serve_exits_2_naming_the_server_once_it_has_gone(
    kind: str, platform_env: dict[str, str], tmp_path: Path
) -> None:
    """`agents server` stopped under a running `agents serve`: serve says so and exits 2
    (it went on serving nothing on dcfe413, for minutes)."""
    port, ca = free_port(), tmp_path / "ca.pem"
    started = _cli(
        ["agents", "server", "--server", kind, "--port", str(port), "--ca-out", str(ca)],
        platform_env,
    )
    served = None
    try:
        assert eventually(lambda: listening(port) and ca.exists(), timeout=60), _rest(started)
        command = ["agents", "serve", "--xmpp", f"127.0.0.1:{port}", "--ca", str(ca)]
        served = _cli([*command, "--agent", "base", "--agent", "ulm_joint1"], platform_env)
        assert served.stdout is not None and served.stderr is not None
        assert served.stdout.readline().startswith("serving 2 agents"), _rest(served)
        started.send_signal(signal.SIGTERM)
        started.wait(timeout=30)
        gone = time.monotonic()
        assert served.wait(timeout=NOTICE_S) == 2
        took = time.monotonic() - gone
        lines = served.stderr.read().strip().splitlines()
        assert len(lines) == 1 and lines[0] in {
            f"error: cannot reach the XMPP server at 127.0.0.1:{port}: lost the connection of "
            f"robuter_ulm.{agent}@127.0.0.1 (the server stopped or is cut off); 'agents serve' "
            "stops"
            for agent in ("base", "ulm_joint1")
        }, lines
        assert took < NOTICE_S
    finally:
        for process in (served, started):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait()


@pytest.mark.parametrize("kind", KINDS)
def test_agents_server_on_a_port_in_use_says_why_and_exits_2(
    kind: str, platform_env: dict[str, str]
) -> None:
    """Before: "XMPP server on ..." then exit 1 (pyjabber), or running without its port
    (Prosody)."""
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        command = ["agents", "server", "--server", kind, "--port", str(port)]
        done = subprocess.run(
            [sys.executable, "-m", "mmagents", *command],
            capture_output=True,
            text=True,
            env=platform_env,
            timeout=60,
        )
    assert (done.returncode, done.stdout) == (2, "")
    assert done.stderr.splitlines() == [
        f"error: invalid --port: {port}; expected a free port: another program listens on "
        f"127.0.0.1:{port} (Address already in use)"
    ]
    assert os.listdir(platform_env["TMPDIR"]) == []  # no run folder left


@pytest.mark.skipif(not HAS_PROSODY, reason="Prosody not installed")
def test_agents_server_prosody_stops_within_2_s_of_sigterm(platform_env: dict[str, str]) -> None:
    """Its guardian lingered until its own SIGKILL, 8 s later (~9-10 s in all)."""
    port = free_port()
    started = _cli(["agents", "server", "--server", "prosody", "--port", str(port)], platform_env)
    try:
        assert eventually(lambda: listening(port), timeout=60), _rest(started)
        (guardian,) = children(started.pid)
        (prosody,) = children(guardian)
        begun = time.monotonic()
        started.send_signal(signal.SIGTERM)
        started.wait(timeout=30)
        took = time.monotonic() - begun
        assert took <= 2.0, f"{took:.2f} s"
        assert not alive(guardian) and not alive(prosody)
        assert not listening(port)
        assert os.listdir(platform_env["TMPDIR"]) == []
    finally:
        if started.poll() is None:
            started.kill()
            started.wait()
