"""Soak of the app: many concurrent solves, with and without a scene, its memory measured.

For each phase, one fresh ``mmagents app`` server takes N solves (default 1,000) of
RobuTER/ULM, AT_ONCE at a time (default 50, each from a page of its own, so that the app
lends extra robots to the concurrent solves and drops them after), on seeded targets made
by forward kinematics from random configurations and bases (four in five; one in five
above the workspace), at most 200 iterations each:

- "scene": in a room (a table and a wall, as ``scene_text``: the app builds each robot's
  World, its collision checks);
- "none": the same solves without a scene.

It prints the server's resident memory (VmRSS) every N/10 solves answered, and the
change from the first tenth (the warm-up) to the end, against a bound of 10 % of the
first tenth; it exits 1 if a phase exceeds it or a request is not answered 200.

    python benchmarks/bench_app_soak.py [--n 1000] [--at-once 50] [--phases scene,none]
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np

from mmagents import Robot, State

#: The bound on the growth after the warm-up, as a share of the RSS after it.
BOUND = 0.10
ROOM = """
[[box]]
name = "table"
size = [800, 1200, 40]
position = [1100, 0, 600]
[[box]]
name = "wall"
size = [4000, 100, 2500]
position = [0, -1100, 1250]
"""
MAX_ITERATIONS = 200


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return math.nan


def targets(n: int, seed: int) -> list[str]:
    """``n`` targets [mm] as the app's text fields: four in five reachable, one above."""
    robot = Robot.load("robuter_ulm")
    rng = np.random.default_rng(seed)
    found = []
    for i in range(1, n + 1):
        point: tuple[float, ...]
        if i % 5 == 0:
            point = (float(rng.uniform(-2000, 2000)), float(rng.uniform(-2000, 2000)), 5000.0)
        else:
            joints = tuple(float(rng.uniform(j.lower, j.upper)) for j in robot.joints)
            base = (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)), float(rng.uniform(-3, 3)))
            point = tuple(float(v) for v in robot.effector(State(base, joints)) * 1000)
        found.append(" ".join(f"{v:.3f}" for v in point))
    return found


def phase(name: str, n: int, at_once: int, seed: int) -> bool:
    """One phase on a fresh server; whether its growth is within the bound, all answered."""
    process = subprocess.Popen(
        [sys.executable, "-m", "mmagents", "app", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    assert process.stdout is not None
    url = process.stdout.readline().split()[2]
    local = threading.local()
    lock = threading.Lock()
    answered: Counter[str] = Counter()
    samples: list[tuple[int, float, float]] = []
    every = max(1, n // 10)
    started = time.perf_counter()

    def one(target: str) -> None:
        client = getattr(local, "client", None)
        if client is None:
            client = local.client = httpx.Client(base_url=url, timeout=600)
            local.page = f"soak-{threading.get_ident()}"
        fields = {"target": target, "max_iterations": MAX_ITERATIONS}
        if name == "scene":
            fields["scene_text"] = ROOM
        response = client.post("/api/solve", json=fields, headers={"X-Page": local.page})
        outcome = response.json().get("status", "?") if response.status_code == 200 else None
        with lock:
            answered[outcome or f"HTTP {response.status_code}"] += 1
            done = sum(answered.values())
            if done % every == 0:
                samples.append((done, rss_mb(process.pid), time.perf_counter() - started))

    print(f"phase {name!r}: {n} solves, {at_once} at once, app pid {process.pid}")
    print(f"{'solves':>7} {'RSS [MB]':>9} {'elapsed [s]':>11}")
    try:
        with ThreadPoolExecutor(max_workers=at_once) as pool:
            for _ in pool.map(one, targets(n, seed)):
                pass
    finally:
        process.terminate()
        process.wait(timeout=60)
    for done, memory, elapsed in sorted(samples):
        print(f"{done:>7} {memory:>9.1f} {elapsed:>11.1f}")
    first, last = min(samples)[1], max(samples)[1]
    growth = (last - first) / first
    failed = sum(v for k, v in answered.items() if k.startswith("HTTP"))
    within = abs(growth) <= BOUND
    print(f"answers: {dict(sorted(answered.items()))}")
    print(
        f"RSS after {every}: {first:.1f} MB, after {n}: {last:.1f} MB, change {growth:+.1%} "
        f"({'within' if within else 'EXCEEDS'} the {BOUND:.0%} bound)"
    )
    print()
    return within and not failed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--at-once", type=int, default=50)
    parser.add_argument("--phases", default="scene,none")
    parser.add_argument("--seed", type=int, default=2014)
    args = parser.parse_args()
    names = args.phases.split(",")
    unknown = sorted(set(names) - {"scene", "none"})
    if unknown:
        parser.error(f"--phases: {', '.join(unknown)} unknown; phases are scene, none")
    results = [phase(name, args.n, args.at_once, args.seed) for name in names]
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
