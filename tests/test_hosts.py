"""Agents on separate network hosts: network namespaces of the test's own, a link cut mid-solve.

Four network namespaces: ``srv`` holds a bridge (10.77.0.1), the XMPP server
(``mmagents agents server --host 10.77.0.1``) and the solver; ``a1`` and ``a2`` each hold one
end of a veth pair whose other end is on that bridge, and serve agents
(``mmagents agents serve``): a1 all but ulm_joint5, a2 ulm_joint5 alone. The test solves
Task 3, then takes a2's link down mid-solve: ulm_joint5 is marked failed after the round
timeout, and the Solution is the in-process one with that agent broken from that round.
Nothing is sent outside the namespaces (no address, route or link in the test's own
namespace); they are removed on exit, also on failure. Needs root (``ip netns``).
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import sys
import uuid
from collections.abc import Iterator

import pytest

from tests.conftest import need_spade

need_spade()
if os.geteuid() != 0 or shutil.which("ip") is None:
    pytest.skip("network namespaces need root and iproute2", allow_module_level=True)

from mmagents import Robot, paper_task, solve  # noqa: E402
from mmagents.agents.faults import Fault  # noqa: E402
from mmagents.runtimes.messages import BusRuntime  # noqa: E402
from mmagents.xmpp.server import PASSWORD_VARIABLE  # noqa: E402

SERVER_IP = "10.77.0.1"
PORT = 5222
TIMEOUT_S = 2.0
AGENTS = {"a1": ["ulm_joint1", "ulm_joint2", "ulm_joint3", "ulm_joint4", "ulm_joint6", "base"],
          "a2": ["ulm_joint5"]}  # fmt: skip

SOLVER = """
import json, subprocess, sys
from mmagents import Robot, paper_task, solve
address, password, team, link, cut_at, timeout, ca = sys.argv[1:]
robot, task = Robot.load("robuter_ulm"), paper_task(3)
done = []
def progress(iterations, f_obj_mm):
    if iterations == int(cut_at) and not done:
        subprocess.run(["ip", "link", "set", "dev", link, "down"], check=True)
        done.append(iterations)
solution = solve(robot, task.target, task.configuration, task.base, runtime="spade",
                 xmpp=address, password=password, ca=ca, remote_agents=True, team=team,
                 round_timeout=float(timeout), progress=progress)
print(json.dumps({
    "status": solution.status.value, "iterations": solution.iterations,
    "rounds": solution.rounds, "steps": [[s.agent, s.move] for s in solution.steps],
    "joints": list(solution.final.joints), "base": list(solution.final.base),
    "f_obj_mm": solution.f_obj_mm,
    "failed": [[f.agent, f.round, f.reason] for f in solution.failed], "cut": done,
}))
"""


def ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=30)


class Hosts:
    """The namespaces and links, made and removed by the test."""

    def __init__(self) -> None:
        tag = uuid.uuid4().hex[:6]
        self.names = {key: f"mm{tag}{key}" for key in ("srv", "a1", "a2")}
        self.links: dict[str, str] = {}
        self.processes: list[subprocess.Popen[str]] = []
        srv = self.names["srv"]
        for name in self.names.values():
            ip("netns", "add", name)
            ip("-n", name, "link", "set", "lo", "up")
        ip("-n", srv, "link", "add", "br0", "type", "bridge")
        ip("-n", srv, "addr", "add", f"{SERVER_IP}/24", "dev", "br0")
        ip("-n", srv, "link", "set", "br0", "up")
        for number, key in enumerate(("a1", "a2"), start=2):
            near, far = f"v{key}s", f"v{key}"
            # Made inside srv, so that no interface ever appears in the test's namespace.
            ip("-n", srv, "link", "add", near, "type", "veth", "peer", "name", far)
            ip("-n", srv, "link", "set", far, "netns", self.names[key])
            ip("-n", srv, "link", "set", near, "master", "br0")
            ip("-n", srv, "link", "set", near, "up")
            ip("-n", self.names[key], "addr", "add", f"10.77.0.{number}/24", "dev", far)
            ip("-n", self.names[key], "link", "set", far, "up")
            self.links[key] = near

    def run(self, key: str, args: list[str], env: dict[str, str]) -> subprocess.Popen[str]:
        process = subprocess.Popen(
            ["ip", "netns", "exec", self.names[key], *args],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.processes.append(process)
        return process

    def close(self) -> None:
        for process in self.processes:
            if process.poll() is None:
                process.terminate()
                try:
                    process.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
        for name in self.names.values():
            subprocess.run(["ip", "netns", "del", name], capture_output=True, check=False)


@pytest.fixture
def hosts() -> Iterator[Hosts]:
    before = set(
        subprocess.run(["ip", "-o", "link"], capture_output=True, text=True).stdout.split("\n")
    )
    made = Hosts()
    try:
        yield made
    finally:
        made.close()
        listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
        assert not any(name in listed for name in made.names.values())
        after = set(
            subprocess.run(["ip", "-o", "link"], capture_output=True, text=True).stdout.split("\n")
        )
        assert {line.split(":")[1] for line in after if line} == {
            line.split(":")[1] for line in before if line
        }  # nothing left in, or added to, the test's own namespace


def test_a_solve_survives_the_loss_of_an_agent_hosts_link(robuter: Robot, hosts: Hosts) -> None:
    password, team = secrets.token_urlsafe(16), f"team{uuid.uuid4().hex[:8]}"
    env = {**os.environ, PASSWORD_VARIABLE: password}
    python = [sys.executable, "-m", "mmagents"]
    server = hosts.run(
        "srv", [*python, "agents", "server", "--host", SERVER_IP, "--port", str(PORT)], env
    )
    assert server.stdout is not None
    assert server.stdout.readline().startswith("XMPP server on"), server.stderr
    # "its CA certificate: PATH (clients: --ca PATH)": every client checks the server with it
    ca = server.stdout.readline().split(": ", 1)[1].split(" (")[0]
    address = f"{SERVER_IP}:{PORT}"
    for key, names in AGENTS.items():
        args = [*python, "agents", "serve", "--xmpp", address, "--team", team, "--ca", ca]
        served = hosts.run(key, args + [a for n in names for a in ("--agent", n)], env)
        assert served.stdout is not None
        line = served.stdout.readline()
        assert line.startswith(f"serving {len(names)} agents"), line + str(served.poll())
    solver = hosts.run(
        "srv",
        [sys.executable, "-c", SOLVER, address, password, team, hosts.links["a2"], "20",
         str(TIMEOUT_S), ca],
        env,
    )  # fmt: skip
    out, err = solver.communicate(timeout=600)
    assert solver.returncode == 0, err[-2000:]
    remote = json.loads(out.strip().splitlines()[-1])
    assert remote["cut"] == [20]
    ((agent, round_, reason),) = remote["failed"]
    assert agent == "ulm_joint5" and reason == f"no answer within {TIMEOUT_S:g} s"
    assert round_ > 20
    # In process, with ulm_joint5 broken from that round: the same Solution.
    task = paper_task(3)
    args = (robuter, task.target, task.configuration, task.base)
    faults = {"ulm_joint5": Fault("raise", round=round_)}
    local = solve(*args, runtime=BusRuntime(faults=faults))
    assert (remote["status"], remote["iterations"], remote["rounds"]) == (
        local.status.value,
        local.iterations,
        local.rounds,
    )
    assert remote["steps"] == [[s.agent, s.move] for s in local.steps]
    assert remote["joints"] == pytest.approx(list(local.final.joints), abs=1e-9)
    assert remote["base"] == pytest.approx(list(local.final.base), abs=1e-9)
    assert [f.agent for f in local.failed] == ["ulm_joint5"]
