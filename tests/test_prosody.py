"""Debian's Prosody as the platform: the same Solutions, registration closed, clean exits.

``mmagents agents server --server prosody`` runs in a real subprocess; the agents are served
by two other ``mmagents agents serve`` processes. make test installs Prosody.
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import need_spade

need_spade()
if shutil.which("prosody") is None:
    pytest.skip("Prosody is not installed (make test installs it)", allow_module_level=True)

from mmagents import PAPER_TASKS, Footsteps, Robot, solve  # noqa: E402
from mmagents.xmpp import runtime  # noqa: E402
from mmagents.xmpp.server import PASSWORD_VARIABLE, free_port  # noqa: E402
from tests.test_exits import _clean, children, eventually, listening  # noqa: E402
from tests.test_spade import STRANGER, _same  # noqa: E402

POLICIES = {"{1,5,1}": Footsteps(1, 5, 1), "exact": Footsteps(policy="exact")}


class Platform:
    """`agents server --server prosody` and two `agents serve` processes for one team."""

    def __init__(self, scratch: Path) -> None:
        self.password = secrets.token_urlsafe(16)
        self.port = free_port()
        self.team = f"team{uuid.uuid4().hex[:8]}"
        self.address = f"127.0.0.1:{self.port}"
        self.env = {**os.environ, PASSWORD_VARIABLE: self.password, "TMPDIR": str(scratch)}
        self.scratch = scratch
        self.ca = scratch.parent / f"ca-{self.port}.pem"
        command = ["agents", "server", "--server", "prosody", "--port", str(self.port)]
        command += ["--robot", "robuter_ulm", "--team", self.team, "--ca-out", str(self.ca)]
        self.server = self._start(command)
        assert eventually(lambda: listening(self.port), timeout=60), self._errors(self.server)
        assert self.server.stdout is not None  # the CA is written once it listens
        assert self.server.stdout.readline().startswith("XMPP server on"), self._errors(self.server)
        assert self.server.stdout.readline().startswith(f"its CA certificate: {self.ca}")
        (self.guardian,) = children(self.server.pid)
        self.served: list[subprocess.Popen[str]] = []

    def _start(self, args: list[str]) -> subprocess.Popen[str]:
        return subprocess.Popen(
            [sys.executable, "-m", "mmagents", *args],
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    @staticmethod
    def _errors(process: subprocess.Popen[str]) -> str:
        return "" if process.poll() is None else process.stderr.read()  # type: ignore[union-attr]

    def serve(self, agents: list[str]) -> None:
        command = ["agents", "serve", "--xmpp", self.address, "--team", self.team]
        command += ["--ca", str(self.ca)]
        command += [arg for name in agents for arg in ("--agent", name)]
        process = self._start(command)
        assert process.stdout is not None
        line = process.stdout.readline()
        assert line.startswith(f"serving {len(agents)} agents"), line + self._errors(process)
        self.served.append(process)

    def on(self) -> dict:
        return {
            "runtime": "spade",
            "xmpp": self.address,
            "password": self.password,
            "ca": self.ca,
            "remote_agents": True,
            "team": self.team,
        }

    def close(self) -> None:
        for process in (*self.served, self.server):
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
                process.wait(timeout=30)


@pytest.fixture(scope="module")
def platform(tmp_path_factory) -> Iterator[Platform]:
    scratch = tmp_path_factory.mktemp("prosody") / "tmp"
    scratch.mkdir()
    served = Platform(scratch)
    try:
        served.serve(["ulm_joint1", "ulm_joint2", "ulm_joint3", "base"])
        served.serve(["ulm_joint4", "ulm_joint5", "ulm_joint6"])
        yield served
    finally:
        served.close()


@pytest.mark.parametrize("policy", sorted(POLICIES))
def test_the_paper_tasks_on_prosody_with_agents_in_two_processes(
    robuter: Robot, platform: Platform, policy: str
) -> None:
    footsteps = POLICIES[policy]
    for task in PAPER_TASKS:
        args = (robuter, task.target, task.configuration, task.base)
        local = solve(*args, footsteps=footsteps)
        remote = solve(*args, footsteps=footsteps, **platform.on())
        _same(local, remote)
        assert not remote.failed and not remote.dropped


def test_a_stranger_cannot_register_on_prosody(platform: Platform) -> None:
    for local_part in (f"{platform.team}.ulm_joint1", "newcomer"):
        jid = f"{local_part}@127.0.0.1"
        command = [sys.executable, "-c", STRANGER, str(platform.port), jid, "not-the-password"]
        command.append(str(platform.ca))
        tried = subprocess.run(command, capture_output=True, text=True, timeout=120, check=True)
        assert tried.stdout.startswith("refused:"), tried.stdout + tried.stderr


def test_the_teams_accounts_were_made_up_front(platform: Platform) -> None:
    # Logging in without registering: the account is there, with the platform's password.
    jid = runtime.agent_jid(platform.team, "ulm_joint1", "127.0.0.1")
    script = (
        "import sys, asyncio\n"
        "from mmagents.xmpp import load_spade\n"
        "load_spade()  # as mmagents imports SPADE: no folder left\n"
        "from spade.agent import Agent\n"
        "a = Agent(sys.argv[1], sys.argv[2], port=int(sys.argv[3]))\n"
        "asyncio.run(a.start(auto_register=False)); print('logged in')\n"
        "asyncio.run(a.stop())\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, jid, platform.password, str(platform.port)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert "logged in" in done.stdout, done.stderr[-400:]


def test_prosody_goes_with_its_command_and_leaves_nothing(tmp_path: Path) -> None:
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    for stop in ("SIGTERM", "SIGKILL"):
        own = Platform(scratch)
        prosody = children(own.guardian)
        assert prosody and all(eventually(lambda p=p: Path(f"/proc/{p}").exists()) for p in prosody)
        if stop == "SIGTERM":
            own.server.send_signal(signal.SIGTERM)
        else:
            own.server.kill()
        own.server.wait(timeout=30)
        for process in (own.guardian, *prosody):
            _clean(process, own.port, scratch)
