"""The agents on SPADE over XMPP: the same Solutions as in process, and real faults survived.

Every server these tests use is started here (the embedded pyjabber), every served agent is
a real ``mmagents agents serve`` process.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from tests.conftest import need_spade

need_spade()

from mmagents import PAPER_TASKS, Footsteps, Robot, Scene, Solution, paper_task, solve  # noqa: E402
from mmagents.agents.faults import Fault  # noqa: E402
from mmagents.runtimes.messages import BusRuntime  # noqa: E402
from mmagents.xmpp import peer as peers  # noqa: E402
from mmagents.xmpp import runtime  # noqa: E402
from mmagents.xmpp.server import EmbeddedServer  # noqa: E402
from mmagents.xmpp.tls import Trust  # noqa: E402
from tests.conftest import run_cli  # noqa: E402

POLICIES = {"{1,5,1}": Footsteps(1, 5, 1), "exact": Footsteps(policy="exact")}
JOINTS = [f"ulm_joint{i}" for i in range(1, 7)]


@pytest.fixture(scope="module")
def server() -> Iterator[EmbeddedServer]:
    with EmbeddedServer() as embedded:
        yield embedded


def _same(local: Solution, spade: Solution) -> None:
    assert (spade.status, spade.iterations, spade.rounds) == (
        local.status,
        local.iterations,
        local.rounds,
    )
    assert [(s.agent, s.move) for s in spade.steps] == [(s.agent, s.move) for s in local.steps]
    np.testing.assert_allclose(spade.final.joints, local.final.joints, rtol=0, atol=1e-9)
    np.testing.assert_allclose(spade.final.base, local.final.base, rtol=0, atol=1e-9)
    assert spade.f_obj_mm == pytest.approx(local.f_obj_mm, abs=1e-6)


def _on(server: EmbeddedServer, **options) -> dict:
    return {
        "runtime": "spade",
        "xmpp": server.address,
        "password": server.password,
        "ca": server.ca_file,  # its certificate checked, as every client does
        **options,
    }


@pytest.mark.parametrize("policy", sorted(POLICIES))
def test_agents_in_the_solvers_process(robuter: Robot, server: EmbeddedServer, policy) -> None:
    footsteps = POLICIES[policy]
    for task in PAPER_TASKS:
        args = (robuter, task.target, task.configuration, task.base)
        local = solve(*args, footsteps=footsteps)
        _same(local, solve(*args, footsteps=footsteps, **_on(server)))


def test_an_embedded_server_per_solve_and_the_figure_4_trace(robuter: Robot) -> None:
    task = paper_task(1)
    args = (robuter, task.target, task.configuration, task.base)
    local = solve(*args, max_iterations=3, record_trace=True)
    spade = solve(*args, max_iterations=3, record_trace=True, runtime="spade")
    _same(local, spade)
    sequence = [(r["performative"], r["sender"], r["receiver"], r["round"]) for r in spade.trace]
    assert sorted(sequence) == sorted(
        (r["performative"], r["sender"], r["receiver"], r["round"]) for r in local.trace
    )
    assert len({r["conversation_id"] for r in spade.trace}) == 1
    assert spade.trace[0]["conversation_id"] != "cnp-1"  # one id per solve, not a constant


def _serve(server: EmbeddedServer, agents: list[str], team: str) -> subprocess.Popen[str]:
    command = [sys.executable, "-m", "mmagents", "agents", "serve", "--xmpp", server.address]
    command += ["--ca", str(server.ca_file), "--team", team]
    command += [arg for name in agents for arg in ("--agent", name)]
    env = {**os.environ, "MMAGENTS_XMPP_PASSWORD": server.password}
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env)
    assert process.stdout is not None
    line = process.stdout.readline()  # "serving N agents on ...", once all are logged in
    assert line.startswith(f"serving {len(agents)} agents"), line
    return process


@pytest.fixture
def teams(server: EmbeddedServer) -> Iterator[dict[str, subprocess.Popen[str]]]:
    """RobuTER/ULM's seven agents served by three other processes ("c" serves joint 2 alone)."""
    team = f"team{uuid.uuid4().hex[:8]}"
    split = {
        "a": ["ulm_joint1", "ulm_joint3", "base"],
        "b": ["ulm_joint4", "ulm_joint5", "ulm_joint6"],
        "c": ["ulm_joint2"],
    }
    processes = {key: _serve(server, names, team) for key, names in split.items()}
    try:
        yield {"team": team, **processes}  # type: ignore[dict-item]
    finally:
        for process in processes.values():
            if process.poll() is None:
                os.kill(process.pid, signal.SIGCONT)
                process.kill()
            process.wait()


@pytest.mark.parametrize("policy", sorted(POLICIES))
def test_agents_served_by_other_processes(robuter: Robot, server, teams, policy) -> None:
    footsteps = POLICIES[policy]
    for task in PAPER_TASKS:
        args = (robuter, task.target, task.configuration, task.base)
        local = solve(*args, footsteps=footsteps)
        remote = solve(
            *args, footsteps=footsteps, **_on(server, remote_agents=True, team=teams["team"])
        )
        _same(local, remote)


def test_served_agents_get_the_orientation_with_the_cfp(robuter: Robot, server, teams) -> None:
    # A pose made by forward kinematics of a configuration of the arm and a base pose.
    start = robuter.state([20, 50, -30, 10, 40, 15], [300, -200, 25])
    position = robuter.effector(start) * 1000
    data = robuter.model.createData()
    pin.framesForwardKinematics(robuter.model, data, robuter.q(start))
    orientation = data.oMf[robuter.ee_frame_id].rotation.copy()
    args = {"orientation": orientation, "footsteps": "exact", "record_trace": True}
    local = solve(robuter, position, **args)
    remote = solve(robuter, position, **args, **_on(server, remote_agents=True, team=teams["team"]))
    _same(local, remote)
    assert remote.status == "reached" and remote.orientation_error_deg < 1.0
    assert remote.orientation_error_deg == pytest.approx(local.orientation_error_deg, abs=1e-9)
    cfp = next(r for r in remote.trace if r["performative"] == "CFP")
    assert "aim" in cfp["content"]


def test_served_agents_keep_to_the_scene_the_cfp_carries(robuter: Robot, server, teams) -> None:
    """A ball on the blind path: the served agents, in their own processes, build the same
    checks from the CFP and take the same path round it as agents in this process."""
    task = paper_task(1)
    args = (robuter, task.target, task.configuration, task.base)
    blind = solve(*args, footsteps="exact")
    middle = blind.trajectory[len(blind.trajectory) // 2]
    scene = Scene()
    scene.add("sphere", radius=60, position=list(robuter.effector(middle) * 1000), name="ball")
    options = {"footsteps": "exact", "scene": scene, "record_trace": True}
    local = solve(*args, **options)
    remote = solve(*args, **options, **_on(server, remote_agents=True, team=teams["team"]))
    assert [s.move for s in local.steps] != [s.move for s in blind.steps]  # the ball mattered
    _same(local, remote)
    assert remote.min_distance_mm == pytest.approx(local.min_distance_mm, abs=1e-9)
    assert remote.min_distance_mm >= 10.0
    cfp = next(r for r in remote.trace if r["performative"] == "CFP")
    assert cfp["content"]["world"]["scene"] == ["sphere 'ball'"]


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGSTOP])
def test_an_agents_process_killed_or_stopped_mid_solve(robuter: Robot, server, teams, how):
    """The round timeout marks joint 2 failed; the solve goes on as if it broke then."""
    task = paper_task(2)
    args = (robuter, task.target, task.configuration, task.base)

    def progress(iterations: int, f_obj_mm: float) -> None:
        if iterations == 40:
            os.kill(teams["c"].pid, how)

    remote = solve(
        *args,
        progress=progress,
        round_timeout=1.5,
        **_on(server, remote_agents=True, team=teams["team"]),
    )
    (failure,) = remote.failed
    assert failure.agent == "ulm_joint2" and failure.reason == "no answer within 1.5 s"
    assert failure.round > 40
    faults = {"ulm_joint2": Fault("raise", round=failure.round)}
    broken_then = solve(*args, runtime=BusRuntime(faults=faults))
    _same(broken_then, remote)


ROGUE = """
import os, sys, time
from mmagents.xmpp import peer as peers
from mmagents.xmpp.tls import Trust
port, jid, to, conversation, ca = sys.argv[1:]
password = os.environ["ROGUE_PASSWORD"]
peer = peers.run(peers.start_peer(jid, password, int(port), lambda m: None, Trust.of(ca)))
meta = {"performative": "propose", "step": "", "ontology": "mmagents-contract-net-1",
        "language": "json", "conversation-id": conversation, "round": "6"}
body = '{"agent": "base", "move": "MoveForward", "f_obj_m": 0.0, "state": null}'
peers.loop().call_soon_threadsafe(peer.post, to, meta, body)
time.sleep(0.5)
peers.run(peer.stop())
"""


STRANGER = """
import sys
from mmagents.foundation.errors import PlatformUnreachable
from mmagents.xmpp import peer as peers
from mmagents.xmpp.tls import Trust
port, jid, password, ca = sys.argv[1:]
try:
    peer = peers.run(peers.start_peer(jid, password, int(port), lambda m: None, Trust.of(ca)))
except PlatformUnreachable as refused:
    print("refused:", refused)
else:
    print("registered")
    peers.run(peer.stop())
"""


def test_a_stranger_cannot_take_an_agents_account(robuter: Robot, server: EmbeddedServer) -> None:
    """Registration needs the platform's password: a stranger who registers an agent's JID
    first, with a password of its own, is refused; the agent then registers and serves."""
    team = f"team{uuid.uuid4().hex[:8]}"
    jid = runtime.agent_jid(team, "ulm_joint1", "127.0.0.1")
    command = [sys.executable, "-c", STRANGER, str(server.port), jid, "a-strangers-password"]
    command.append(str(server.ca_file))
    tried = subprocess.run(command, capture_output=True, text=True, timeout=120, check=True)
    assert tried.stdout.startswith("refused:"), tried.stdout + tried.stderr
    served = _serve(server, [*JOINTS, "base"], team)
    try:
        task = paper_task(3)
        args = (robuter, task.target, task.configuration, task.base)
        remote = solve(*args, footsteps="exact", **_on(server, remote_agents=True, team=team))
        _same(solve(*args, footsteps="exact"), remote)
        assert not remote.failed
    finally:
        served.terminate()
        served.wait(timeout=30)


GUESSER = """
import asyncio, sys, time
from mmagents.foundation.errors import PlatformUnreachable
from mmagents.xmpp import peer as peers
from mmagents.xmpp.tls import Trust
port, team, ca = sys.argv[1:]
trust = Trust.of(ca)

async def guess(n):
    jid = f"{team}.guess{n}@127.0.0.1"
    try:
        await peers.start_peer(jid, f"guess-{n}", int(port), lambda m: None, trust)
    except PlatformUnreachable:
        return "refused"
    return "registered"

async def main():
    started = time.monotonic()
    answers = await asyncio.gather(*(guess(n) for n in range(6)))
    print(sorted(set(answers)), round(time.monotonic() - started, 2))

peers.run(main())
"""


def test_password_guesses_are_answered_one_at_a_time_slowly(server: EmbeddedServer) -> None:
    """Six wrong registrations at once, over six connections: each refused, one at a time
    and each after REFUSAL_DELAY_S, so guessing the platform's password is slow."""
    from mmagents.xmpp._server import REFUSAL_DELAY_S

    team = f"team{uuid.uuid4().hex[:8]}"
    command = [sys.executable, "-c", GUESSER, str(server.port), team, str(server.ca_file)]
    tried = subprocess.run(command, capture_output=True, text=True, timeout=120, check=True)
    answers, elapsed = tried.stdout.rsplit(" ", 1)
    assert answers == "['refused']", tried.stdout + tried.stderr
    assert float(elapsed) >= 6 * REFUSAL_DELAY_S  # a lower bound: the refusals' own waits


def test_a_rogue_clients_messages_are_dropped_and_recorded(
    robuter: Robot, server: EmbeddedServer, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A PROPOSE from a JID the supervisor did not call (an account of the platform, made
    with its password), and one from an agent's own account (another session, in another
    process) under another conversation: both dropped and recorded, the solve unchanged."""
    task = paper_task(3)
    args = (robuter, task.target, task.configuration, task.base)
    buses: list[runtime.XmppBus] = []
    original = runtime.XmppBus.__init__

    def capture(self: runtime.XmppBus, *a: object, **k: object) -> None:
        original(self, *a, **k)  # type: ignore[arg-type]
        buses.append(self)

    monkeypatch.setattr(runtime.XmppBus, "__init__", capture)
    sent = threading.Event()

    def progress(iterations: int, f_obj_mm: float) -> None:
        if iterations != 5 or sent.is_set():
            return
        bus = buses[0]
        supervisor = str(bus._peer.jid.bare)
        for jid, password, conversation in (
            ("rogue@127.0.0.1", server.password, bus.conversation),
            (bus._jids["base"], server.password, "someone-elses"),
        ):
            command = [sys.executable, "-c", ROGUE, str(server.port), jid, supervisor]
            env = {**os.environ, "ROGUE_PASSWORD": password}
            ca = str(server.ca_file)
            subprocess.run([*command, conversation, ca], check=True, timeout=60, env=env)
        time.sleep(0.5)  # they arrive while the solve waits
        sent.set()

    spade = solve(*args, footsteps=POLICIES["exact"], progress=progress, **_on(server))
    _same(solve(*args, footsteps=POLICIES["exact"]), spade)
    assert sent.is_set() and not spade.failed
    reasons = sorted(d["reason"] for d in spade.dropped)
    assert reasons == [
        f"conversation 'someone-elses', not {buses[0].conversation!r}",
        "not from an agent of this solve",
    ]
    assert {d["performative"] for d in spade.dropped} == {"propose"}


def test_an_unreachable_server_is_one_line_and_exit_2(tmp_path: Path) -> None:
    password = tmp_path / "password"  # a password: no password is refused before the server
    password.write_text("x\n")
    result = run_cli(
        "solve-target", "--task", "3", "--runtime", "spade", "--xmpp", "127.0.0.1:9",
        "--password-file", str(password),
    )  # fmt: skip
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "error: cannot reach the XMPP server at 127.0.0.1:9: Connection refused"
    ]
    served = run_cli("agents", "serve", "--xmpp", "127.0.0.1:9", "--password-file", str(password))
    assert served.returncode == 2 and "cannot reach the XMPP server" in served.stderr


def _listening(pid: int) -> set[tuple[str, int]]:
    """The (address, port) pairs process ``pid`` listens on, from /proc."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        target = os.readlink(fd)
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = set()
    for table, width in (("tcp", 8), ("tcp6", 32)):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            if state == "0A" and inode in inodes:  # 0A: LISTEN
                address, port = local.split(":")
                if width == 8:
                    octets = bytes.fromhex(address)[::-1]
                    found.add((".".join(str(b) for b in octets), int(port, 16)))
                else:
                    found.add((address, int(port, 16)))
    return found


def test_the_embedded_server_listens_on_127_0_0_1_only_with_a_fresh_password() -> None:
    with EmbeddedServer() as one, EmbeddedServer() as two:
        listening = _listening(one.process.pid)
        assert listening and {address for address, _ in listening} == {"127.0.0.1"}
        assert (("127.0.0.1", one.port)) in listening
        assert one.password != two.password and len(one.password) >= 24
        command_line = Path(f"/proc/{one.process.pid}/cmdline").read_bytes()
        assert one.password.encode() not in command_line


def test_passwords_stay_out_of_the_log(server: EmbeddedServer, caplog) -> None:
    caplog.set_level("DEBUG")
    trust = Trust.of(server.ca_file)
    peer = peers.run(
        peers.start_peer("logged@127.0.0.1", server.password, server.port, lambda m: None, trust)
    )
    peers.run(peer.stop())
    text = "\n".join(record.getMessage() for record in caplog.records)
    assert "logged@127.0.0.1" in text  # the log was captured...
    assert server.password not in text  # ...without the password


def test_eight_solves_at_once_against_one_served_team(robuter: Robot) -> None:
    """One conversation each: every Solution equals its in-process twin, none crosses.

    On a server of its own (the module's has served many sessions by now), the team served
    by two other processes.
    """
    from concurrent.futures import ThreadPoolExecutor

    jobs = [(task, policy) for task in PAPER_TASKS[:4] for policy in sorted(POLICIES)]
    assert len(jobs) == 8
    with EmbeddedServer() as own:
        team = f"team{uuid.uuid4().hex[:8]}"
        served = [
            _serve(own, ["ulm_joint1", "ulm_joint2", "ulm_joint3", "base"], team),
            _serve(own, ["ulm_joint4", "ulm_joint5", "ulm_joint6"], team),
        ]

        def remote(job):
            task, policy = job
            mine = Robot.load("robuter_ulm")  # a Robot's DKM buffer is its own: one a thread
            args = (mine, task.target, task.configuration, task.base)
            options = _on(own, remote_agents=True, team=team)
            return solve(*args, footsteps=POLICIES[policy], round_timeout=30, **options)

        try:
            with ThreadPoolExecutor(max_workers=8) as pool:
                solutions = list(pool.map(remote, jobs))
        finally:
            for process in served:
                process.kill()
                process.wait()
    for (task, policy), solution in zip(jobs, solutions, strict=True):
        args = (robuter, task.target, task.configuration, task.base)
        _same(solve(*args, footsteps=POLICIES[policy]), solution)
        assert not solution.failed and not solution.dropped


def test_a_logged_out_peer_leaves_nothing_behind(server: EmbeddedServer) -> None:
    """SPADE keeps a stopped agent in its container, slixmpp its client in a ping timer and
    a filter task: after stop(), nothing of the peer is left (it was ~1.8 MB a solve)."""
    import asyncio
    import gc
    import weakref

    trust = Trust.of(server.ca_file)
    peer = peers.run(peers.start_peer("gone@127.0.0.1", server.password, server.port, print, trust))
    client = peer.client
    left, gone = weakref.ref(peer), weakref.ref(client)
    peers.run(peer.stop())

    async def tasks(of: object) -> list[asyncio.Task]:
        return [t for t in asyncio.all_tasks() if not t.done() and peers._serves(t, of)]

    assert peers.run(tasks(client)) == []
    del peer, client
    gc.collect()
    assert left() is None and gone() is None


def test_a_processs_solves_share_one_supervisor_session(
    robuter: Robot, server: EmbeddedServer, teams, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One login for many solves: the same supervisor account and session for each (a
    session a solve left an account and the served agents' records of it behind, and
    pyjabber sent the answers to a JID's second session to its first)."""
    sessions: list[object] = []
    original = runtime.XmppBus.__init__

    def capture(self: runtime.XmppBus, *a: object, **k: object) -> None:
        original(self, *a, **k)  # type: ignore[arg-type]
        sessions.append(self._peer)

    monkeypatch.setattr(runtime.XmppBus, "__init__", capture)
    for task in PAPER_TASKS[:3]:
        args = (robuter, task.target, task.configuration, task.base)
        remote = solve(
            *args, footsteps="exact", **_on(server, remote_agents=True, team=teams["team"])
        )
        _same(solve(*args, footsteps="exact"), remote)
    assert len(sessions) == 3 and len({id(s) for s in sessions}) == 1
