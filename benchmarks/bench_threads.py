"""solve_many on threads: the compiled core runs each attempt without the GIL.

N UR5 pose targets (FK-made from seeded random joint values, so each is reachable) are
solved by ``solve_many`` with exact footsteps on 1 thread and on 2 (``workers=2``: a Solver
each, no process started), in turn, several times; the Solutions must be equal. Prints the
median wall times and their ratio (the goal: at least 1.8 on 2 cores), and how much of a
solve the core's call takes (the part that runs without the GIL), which bounds the gain.

    python benchmarks/bench_threads.py [--n 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from mmagents import Footsteps, Solver, SolveSpec, solve_many
from mmagents.runtimes import compiled

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_identity import poses
from bench_pose import load


def core_share(robot: object, specs: list[SolveSpec]) -> float:
    """The fraction of one thread's solve time spent in the core's calls."""
    inside = [0.0]
    with Solver(robot, footsteps=Footsteps(policy="exact")) as solver:  # type: ignore[arg-type]
        team = solver.runtime._core  # type: ignore[attr-defined]

        class Timed:
            def run(self, *args: object) -> object:
                started = time.perf_counter()
                result = team.run(*args)
                inside[0] += time.perf_counter() - started
                return result

        solver.runtime._core = Timed()  # type: ignore[attr-defined]
        started = time.perf_counter()
        for spec in specs:
            solver.solve(spec)
        return inside[0] / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    if not compiled.available():
        raise SystemExit(f"the compiled core does not run here: {compiled.WHY_NOT}")
    robot = load("ur5")
    specs = [
        SolveSpec.from_user_units(robot, (p.translation * 1000).tolist(), orientation=p.rotation)
        for p in poses(robot, args.n, 7)
    ]
    times: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(args.repeats):
        solved = {}
        for workers in (1, 2):
            started = time.perf_counter()
            solved[workers] = solve_many(robot, specs, footsteps="exact", workers=workers)
            times[workers].append(time.perf_counter() - started)
        assert solved[1] == solved[2], "threads changed a Solution"
    one, two = statistics.median(times[1]), statistics.median(times[2])
    print(f"UR5, {args.n} pose targets, exact footsteps; medians of {args.repeats}")
    print(f"  solve_many, 1 thread:   {one:7.3f} s")
    print(f"  solve_many, 2 threads:  {two:7.3f} s   (same Solutions)")
    print(f"  speed-up 2 threads / 1: {one / two:.2f}")
    print(f"  the core's calls, share of a solve: {core_share(robot, specs):.2f}")


if __name__ == "__main__":
    main()
