"""What the app adds to a solve: ``POST /api/solve`` against ``solve()`` and the CLI.

One ``mmagents app`` server runs for the whole benchmark. Each round, in turn (so that a
busy moment of the shared machine hits all of them alike), the same solve is run

- in this process, ``solve()`` on a loaded robot: the floor;
- through the app, ``POST /api/solve`` on a kept-alive connection: the JSON parsing, the
  worker thread and the answer on top of that same ``solve()``;
- as ``mmagents solve-target ... --json``, a fresh process: what a script pays per solve
  without the app.

and the three answers are checked equal (wall time aside). Medians of the wall times and
their ratios:

    python benchmarks/bench_app.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

import httpx

from mmagents import Footsteps, Robot, paper_task, solve

#: The solves timed: the paper's Task 3, with the exact footsteps and with {1, 5, 1}.
CASES = {
    "Task 3, exact": ({"task": 3, "footsteps": "exact"}, ["--footsteps", "exact"]),
    "Task 3, {1, 5, 1}": ({"task": 3}, []),
}


def timeless(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "wall_time_s"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    repeats = parser.parse_args().repeats
    server = subprocess.Popen(
        [sys.executable, "-m", "mmagents", "app", "--port", "0"],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert server.stdout is not None
        url = server.stdout.readline().split()[2]
        robot = Robot.load("robuter_ulm")
        task = paper_task(3)
        with httpx.Client(base_url=url, timeout=120) as client:
            for name, (fields, args) in CASES.items():
                steps = Footsteps(policy="exact") if "footsteps" in fields else (1, 5, 1)
                times: dict[str, list[float]] = {"solve()": [], "POST /api/solve": [], "CLI": []}
                client.post("/api/solve", json=fields)  # the server loads the robot once
                for _ in range(repeats):
                    started = time.perf_counter()
                    local = solve(
                        robot, task.target, task.configuration, task.base, footsteps=steps
                    )
                    times["solve()"].append(time.perf_counter() - started)
                    started = time.perf_counter()
                    answer = client.post("/api/solve", json=fields).json()
                    times["POST /api/solve"].append(time.perf_counter() - started)
                    started = time.perf_counter()
                    cli = subprocess.run(
                        [sys.executable, "-m", "mmagents", "solve-target", "--task", "3",
                         *args, "--json"],
                        capture_output=True, text=True, check=True,
                    )  # fmt: skip
                    times["CLI"].append(time.perf_counter() - started)
                    printed = json.loads(cli.stdout)
                    assert timeless(answer) == timeless(printed) == timeless(local.summary())
                medians = {k: statistics.median(v) for k, v in times.items()}
                print(f"{name} ({local.iterations} iterations), medians of {repeats}:")
                for key, value in medians.items():
                    print(f"  {key:16s} {value * 1e3:9.2f} ms")
                print(f"  api/solve() ratio: {medians['POST /api/solve'] / medians['solve()']:.2f}")
                print(f"  cli/api ratio:     {medians['CLI'] / medians['POST /api/solve']:.1f}")
                print("  same answer from all three on every repeat")
    finally:
        server.terminate()
        server.wait()


if __name__ == "__main__":
    main()
