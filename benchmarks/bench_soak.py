"""Soak: many solves in one process, with memory measured as they go.

Runs N solves (default 10,000) on RobuTER/ULM against seeded random targets, four in five
reachable (made by forward kinematics from random configurations and base poses) and one
in five unreachable (above the workspace), alternating fixed {1, 5, 1} (at most 200
iterations) and adaptive footsteps, with traces recorded on every tenth solve. It prints
the resident memory every N/10 solves and the growth after the first tenth (the warm-up),
against a stated bound of 20 MB, and exits 1 if the bound is exceeded.

    python benchmarks/bench_soak.py [--n 10000]
"""

from __future__ import annotations

import argparse
import gc
import math
import sys
import time
from collections import Counter

import numpy as np

from mmagents import Footsteps, Robot, State, solve

BOUND_MB = 20.0


def rss_mb() -> float:
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return math.nan


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000)
    args = parser.parse_args()
    robot = Robot.load("robuter_ulm")
    rng = np.random.default_rng(2014)
    adaptive, fixed = Footsteps.adaptive(), Footsteps(1, 5, 1)
    statuses: Counter[str] = Counter()
    every = max(1, args.n // 10)
    started = time.perf_counter()
    warm = math.nan
    print(f"{'solves':>7} {'RSS [MB]':>9} {'elapsed [s]':>11}")
    for i in range(1, args.n + 1):
        if i % 5 == 0:
            target = (float(rng.uniform(-2000, 2000)), float(rng.uniform(-2000, 2000)), 5000.0)
        else:
            joints = tuple(float(rng.uniform(j.lower, j.upper)) for j in robot.joints)
            base = (float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), float(rng.uniform(-3, 3)))
            x, y, z = (float(v) for v in robot.effector(State(base, joints)) * 1000)
            target = (x, y, z)
        solution = solve(
            robot,
            target,
            footsteps=adaptive if i % 2 else fixed,
            max_iterations=200,
            record_trace=i % 10 == 0,
        )
        statuses[solution.status.value] += 1
        if i % every == 0:
            gc.collect()
            memory = rss_mb()
            if i == every:
                warm = memory
            print(f"{i:>7} {memory:>9.1f} {time.perf_counter() - started:>11.1f}")
    growth = rss_mb() - warm
    print(f"statuses: {dict(statuses)}")
    verdict = "within" if growth <= BOUND_MB else "EXCEEDS"
    print(f"memory growth after warm-up: {growth:.1f} MB ({verdict} the {BOUND_MB:g} MB bound)")
    return 0 if growth <= BOUND_MB else 1


if __name__ == "__main__":
    sys.exit(main())
