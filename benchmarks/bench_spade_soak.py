"""Many solves in a row over one XMPP server: memory of every process, and nothing left.

One server (embedded or Prosody), RobuTER/ULM's team served by two other processes, then
N solves of the paper's tasks in turn (exact footsteps) from this process. The resident
memory (RSS, from /proc) of this process, the server and the two agents' processes, ten
times along the way, and their growth once warm (an agent host keeps its last 16
conversations' agents, so its memory rises over the first solves); then, once everything
is stopped, the folders, listening ports and processes left behind (there should be none).

    python benchmarks/bench_spade_soak.py [--n 1000] [--server embedded]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

from mmagents import PAPER_TASKS, Robot, solve
from mmagents.xmpp.prosody import ProsodyServer
from mmagents.xmpp.server import PASSWORD_VARIABLE, EmbeddedServer

AGENTS = (
    ["ulm_joint1", "ulm_joint2", "ulm_joint3", "base"],
    ["ulm_joint4", "ulm_joint5", "ulm_joint6"],
)


def rss_mb(pid: int, children: bool = True) -> float:
    """A process's resident memory [MB], with its children's (the server's program) or not.

    The solver's children are the server and the agents' processes, counted apart.
    """
    total = 0.0
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            total += int(line.split()[1]) / 1024
    for task in Path(f"/proc/{pid}/task").iterdir():
        for child in (task / "children").read_text().split() if children else ():
            total += rss_mb(int(child))
    return total


def ours() -> set[str]:
    """Our run folders in the temporary folder."""
    return {p.name for p in Path(tempfile.gettempdir()).glob("mmagents-*")} | {
        p.name for p in Path(tempfile.gettempdir()).glob("pyjabber_*")
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--server", choices=("embedded", "prosody"), default="embedded")
    args = parser.parse_args()
    before = ours()
    robot = Robot.load("robuter_ulm")
    kind = EmbeddedServer if args.server == "embedded" else ProsodyServer
    with kind() as server:
        team = f"soak{uuid.uuid4().hex[:6]}"
        env = {**os.environ, PASSWORD_VARIABLE: server.password}
        served = []
        for names in AGENTS:
            command = [sys.executable, "-m", "mmagents", "agents", "serve"]
            command += ["--xmpp", server.address, "--ca", str(server.ca_file), "--team", team]
            command += [a for n in names for a in ("--agent", n)]
            process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env)
            assert process.stdout is not None and process.stdout.readline().startswith("serving")
            served.append(process)
        pids = {"solver": os.getpid(), "server": server.process.pid}
        pids |= {f"agents {i + 1}": p.pid for i, p in enumerate(served)}
        options: dict[str, Any] = {"runtime": "spade", "xmpp": server.address}
        options |= {"password": server.password}
        options |= {"ca": server.ca_file, "remote_agents": True, "team": team}
        every = max(1, args.n // 10)
        samples: dict[int, dict[str, float]] = {}
        started, failures = time.perf_counter(), 0
        for i in range(args.n):
            task = PAPER_TASKS[i % len(PAPER_TASKS)]
            solution = solve(
                robot, task.target, task.configuration, task.base, footsteps="exact", **options
            )
            failures += bool(solution.failed or solution.dropped)
            if (i + 1) % every == 0 or i + 1 == args.n:
                samples[i + 1] = {name: rss_mb(pid, name != "solver") for name, pid in pids.items()}
                print(f"  {i + 1} solves, {time.perf_counter() - started:.0f} s", flush=True)
        for process in served:
            process.terminate()
            process.wait(timeout=30)
    print(
        f"{args.n} solves on {args.server} in {time.perf_counter() - started:.0f} s; "
        f"{failures} with a failed agent or a dropped message"
    )
    print("resident memory (RSS) [MB] after so many solves; growth from the second sample on")
    print(f"  {'process':<10}" + "".join(f"{n:>8}" for n in samples) + f"{'growth':>9}")
    counts = list(samples)
    warm = counts[1] if len(counts) > 1 else counts[0]
    for name in pids:
        row = "".join(f"{samples[n][name]:>8.1f}" for n in counts)
        print(f"  {name:<10}{row}{samples[counts[-1]][name] - samples[warm][name]:>9.1f}")
    left = ours() - before
    alive = [p for p in pids.values() if p != os.getpid() and Path(f"/proc/{p}").exists()]
    print(f"left behind: folders {sorted(left) or 'none'}, processes {alive or 'none'}")


if __name__ == "__main__":
    main()
