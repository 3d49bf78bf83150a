"""Commands that start a child stop it, and leave no folder, however they end.

Real commands in real subprocesses, stopped with real signals; afterwards the ports (from
/proc/net/tcp), the processes (from /proc) and the command's TMPDIR are checked.
"""

from __future__ import annotations

import os
import secrets
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import need_spade

need_spade()

from mmagents.xmpp.server import PASSWORD_VARIABLE, EmbeddedServer, free_port  # noqa: E402

LISTEN = "0A"


def listening(port: int) -> bool:
    """Whether anything listens on TCP ``port`` (IPv4 or IPv6), from /proc/net."""
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if int(fields[1].rsplit(":", 1)[1], 16) == port and fields[3] == LISTEN:
                return True
    return False


def alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, exited and not yet reaped, does not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def children(pid: int) -> list[int]:
    """The child processes of ``pid``, every thread's."""
    found: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        found.extend(int(p) for p in text)
    return found


def eventually(check, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return True
        time.sleep(0.05)
    return check()


@pytest.fixture
def tmpdir_env(tmp_path: Path) -> Iterator[tuple[dict[str, str], Path]]:
    """An environment whose TMPDIR is a fresh folder of this test's."""
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    environment = {
        **os.environ,
        "TMPDIR": str(scratch),
        PASSWORD_VARIABLE: secrets.token_urlsafe(16),
    }
    yield environment, scratch


def _start(args: list[str], environment: dict[str, str]) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "mmagents", *args],
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _server_child(parent: subprocess.Popen[str], port: int) -> int:
    """The embedded server's pid, once it listens on ``port``."""
    assert eventually(lambda: listening(port), timeout=60), parent.stderr
    (child,) = children(parent.pid)
    return child


def _clean(child: int, port: int, scratch: Path) -> None:
    assert eventually(lambda: not alive(child)), f"the server {child} outlived its command"
    assert eventually(lambda: not listening(port)), f"port {port} still listens"
    assert eventually(lambda: not list(scratch.iterdir())), list(scratch.iterdir())


@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_agents_server_stops_its_server_on_a_signal(tmpdir_env, number) -> None:
    environment, scratch = tmpdir_env
    port = free_port()
    command = _start(["agents", "server", "--port", str(port)], environment)
    child = _server_child(command, port)
    assert list(scratch.iterdir())  # the run folder, while it runs
    command.send_signal(number)
    command.wait(timeout=30)
    _clean(child, port, scratch)
    assert command.returncode in (0, 128 + number), command.stderr.read()


def test_agents_server_killed_its_server_follows(tmpdir_env) -> None:
    environment, scratch = tmpdir_env
    port = free_port()
    command = _start(["agents", "server", "--port", str(port)], environment)
    child = _server_child(command, port)
    command.kill()  # SIGKILL: no handler runs in the command
    command.wait(timeout=30)
    _clean(child, port, scratch)


@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGHUP])
def test_a_solve_on_spade_stopped_mid_solve(tmpdir_env, number) -> None:
    environment, scratch = tmpdir_env
    # {1, 1, 1} on Task 3 takes thousands of rounds over XMPP: it is mid-solve when stopped.
    args = ["solve-target", "--task", "3", "--footsteps", "1", "1", "1", "--runtime", "spade"]
    command = _start(args, environment)
    assert eventually(lambda: bool(children(command.pid)), timeout=60)
    (child,) = children(command.pid)
    port = 0
    for _ in range(600):  # the server's port, from its command line
        line = Path(f"/proc/{child}/cmdline").read_text().split("\0")
        if "--port" in line:
            port = int(line[line.index("--port") + 1])
            break
    assert eventually(lambda: listening(port), timeout=60)
    time.sleep(2.0)  # the agents log in and the rounds begin
    assert command.poll() is None
    command.send_signal(number)
    command.wait(timeout=30)
    assert command.returncode == 128 + number, command.stderr.read()
    _clean(child, port, scratch)


def test_the_embedded_server_keeps_its_temporary_folders_in_its_run_folder(tmpdir_env) -> None:
    environment, scratch = tmpdir_env
    port = free_port()
    command = _start(["agents", "server", "--port", str(port)], environment)
    _server_child(command, port)
    (run,) = scratch.iterdir()
    assert run.name.startswith("mmagents-xmpp-")
    inside = sorted(p.name for p in (run / "tmp").iterdir())
    assert inside and all(name.startswith("pyjabber_") for name in inside)
    command.terminate()
    command.wait(timeout=30)


def test_agents_server_needs_the_platform_password(tmp_path: Path) -> None:
    environment = {k: v for k, v in os.environ.items() if k != PASSWORD_VARIABLE}
    done = subprocess.run(
        [sys.executable, "-m", "mmagents", "agents", "server", "--port", str(free_port())],
        env=environment,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2
    assert done.stderr.startswith("error: invalid --password-file")


@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGHUP])
def test_served_agents_log_out_and_leave_nothing_on_a_signal(tmpdir_env, number) -> None:
    environment, scratch = tmpdir_env
    with EmbeddedServer(password=environment[PASSWORD_VARIABLE]) as server:
        serve = ["agents", "serve", "--xmpp", server.address, "--agent", "base"]
        command = _start([*serve, "--ca", str(server.ca_file)], environment)
        assert command.stdout is not None
        line = command.stdout.readline()
        assert line.startswith("serving 1 agents"), line + command.stderr.read()
        command.send_signal(number)
        command.wait(timeout=30)
        assert command.returncode == 128 + number, command.stderr.read()
    assert not list(scratch.iterdir()), list(scratch.iterdir())
