"""The agents in process against the agents on SPADE over XMPP, on the paper's Task 3.

Three runtimes, side by side in one run, each on Task 3 with exact footsteps and {1, 5, 1}:

- in process: the agents are objects on the synchronous LocalBus;
- SPADE, agents in the solver's process: SPADE agents, the supervisor over XMPP (SPADE
  delivers between agents of one process without the server);
- SPADE, agents in two other processes (``mmagents agents serve``): every message crosses
  the embedded XMPP server.

The SPADE runtimes run on each server in turn, the embedded one (pyjabber) and Debian's
Prosody (``--servers embedded`` skips it), each started once, not timed. For each: the
solve's wall time, the setup (a solve of 0 iterations: the agents' and the supervisor's
logins) and the cost per round, ``(solve - setup) / rounds``; medians of ``--repeats``.
Then the CPU time each process (the solver, the server with its children, each agents'
process) spends a round with the agents in two processes: their sum over the machine's
cores is the least a round can take however the messages are sent.

    python benchmarks/bench_spade.py [--repeats 3] [--servers embedded,prosody]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import uuid
from pathlib import Path

from mmagents import Footsteps, Robot, paper_task, solve
from mmagents.xmpp.prosody import ProsodyServer
from mmagents.xmpp.server import EmbeddedServer

SERVERS = {"embedded": EmbeddedServer, "prosody": ProsodyServer}

AGENTS = {
    "a": ["ulm_joint1", "ulm_joint2", "ulm_joint3", "base"],
    "b": ["ulm_joint4", "ulm_joint5", "ulm_joint6"],
}


def serve(server: EmbeddedServer | ProsodyServer, team: str) -> list[subprocess.Popen[str]]:
    """RobuTER/ULM's agents served by two other processes, logged in."""
    env = {**os.environ, "MMAGENTS_XMPP_PASSWORD": server.password}
    processes = []
    for names in AGENTS.values():
        command = [sys.executable, "-m", "mmagents", "agents", "serve", "--xmpp", server.address]
        command += ["--ca", str(server.ca_file), "--team", team]
        command += [a for name in names for a in ("--agent", name)]
        process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env)
        assert process.stdout is not None and process.stdout.readline().startswith("serving")
        processes.append(process)
    return processes


def cpu_s(pid: int, children: bool = True) -> float:
    """CPU time (user + system) of a process, and its children's, so far [s], from /proc."""
    total = 0.0
    for task in Path(f"/proc/{pid}/task").iterdir():
        fields = (task / "stat").read_text().rpartition(")")[2].split()
        total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        for child in (task / "children").read_text().split() if children else ():
            total += cpu_s(int(child))
    return total


def rows(
    label: str, options: dict[str, object], repeats: int, cpu: dict[str, int] | None = None
) -> dict[str, float]:
    """One line per footsteps for a runtime: rounds, solve, setup, per round.

    With ``cpu`` (processes by name), the CPU time each spent a round of the {1,5,1} solves
    [ms], returned (the solver's without its children: the server and agents are counted
    apart).
    """
    robot, task = Robot.load("robuter_ulm"), paper_task(3)
    spent: dict[str, float] = {}
    for name, footsteps in (("exact", Footsteps(policy="exact")), ("{1,5,1}", Footsteps(1, 5, 1))):
        solves, setups, rounds = [], [], 0
        before = {key: cpu_s(pid, key != "solver") for key, pid in (cpu or {}).items()}
        for _ in range(repeats):
            args = (robot, task.target, task.configuration, task.base)
            solution = solve(*args, footsteps=footsteps, **options)  # type: ignore[arg-type]
            setup = solve(*args, footsteps=footsteps, max_iterations=0, **options)  # type: ignore[arg-type]
            solves.append(solution.wall_time_s)
            setups.append(setup.wall_time_s)
            rounds = solution.rounds
        spent = {
            key: (cpu_s(pid, key != "solver") - before[key]) / (rounds * repeats) * 1e3
            for key, pid in (cpu or {}).items()
        }
        solve_s, setup_s = statistics.median(solves), statistics.median(setups)
        per_round = (solve_s - setup_s) / rounds * 1e3
        print(
            f"  {label:<40} {name:<9} {rounds:>6} {solve_s:>10.3f} "
            f"{setup_s:>10.3f} {per_round:>15.3f}",
            flush=True,
        )
    return spent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--servers", default="embedded,prosody")
    args = parser.parse_args()
    print(f"RobuTER/ULM Task 3; medians of {args.repeats}")
    print(
        f"  {'runtime':<40} {'footsteps':<9} {'rounds':>6} {'solve [s]':>10} "
        f"{'setup [s]':>10} {'per round [ms]':>15}"
    )
    rows("in process", {}, args.repeats)
    budgets = {}
    for kind in args.servers.split(","):
        with SERVERS[kind]() as server:
            team = f"bench{uuid.uuid4().hex[:6]}"
            processes = serve(server, team)
            spade = {"runtime": "spade", "xmpp": server.address, "password": server.password}
            spade["ca"] = server.ca_file
            try:
                rows(f"SPADE on {kind}, agents here", spade, args.repeats)
                remote = {**spade, "remote_agents": True, "team": team}
                pids = {"solver": os.getpid(), "server": server.process.pid}
                pids |= {f"agents {key}": p.pid for key, p in zip(AGENTS, processes, strict=True)}
                label = f"SPADE on {kind}, agents in 2 processes"
                budgets[kind] = rows(label, remote, args.repeats, pids)
            finally:
                for process in processes:
                    process.kill()
                    process.wait()
    cores = len(os.sched_getaffinity(0))
    print(f"CPU time a round, agents in 2 processes, {{1,5,1}} [ms]; {cores} cores")
    names = next(iter(budgets.values()), {})
    print(f"  {'server':<10}" + "".join(f"{n:>10}" for n in names) + f"{'total':>8}{'/ cores':>9}")
    for kind, spent in budgets.items():
        total = sum(spent.values())
        row = "".join(f"{spent[n]:>10.2f}" for n in names)
        print(f"  {kind:<10}{row}{total:>8.2f}{total / cores:>9.2f}")


if __name__ == "__main__":
    main()
