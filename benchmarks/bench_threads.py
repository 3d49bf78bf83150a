"""solve_many on threads: the core's workers run the attempts, one thread the Python.

N UR5 pose targets (FK-made from seeded random joint values, so each is reachable) are
solved by ``solve_many`` with exact footsteps on 1 thread and on 2 (``workers=2``: the
calling thread and one thread of the core, a CorePool; no process started), in turn,
several times; the Solutions must be equal. Prints the median wall times and their ratio
(the goal: at least 1.8 on 2 cores), how busy the two threads were (the process's CPU
time over twice the wall time), how much of a solve the core's call takes (the rest is
Python, which the calling thread runs for both), the core's attempts alone replayed on
the pool (2 workers over 1: what the core gains with no Python beside it), and the
machine's own ceiling: SHA-256 on 2 threads, no GIL held.

    python benchmarks/bench_threads.py [--n 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import hashlib
import statistics
import sys
import threading
import time
from pathlib import Path

from mmagents import Footsteps, Robot, Solver, SolveSpec, solve_many
from mmagents.runtimes import compiled

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_identity import poses
from bench_pose import load


def core_share(robot: Robot, specs: list[SolveSpec]) -> float:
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


def machine_ceiling(seconds: float = 1.0) -> float:
    """What 2 threads gain here on work that never holds the GIL: SHA-256 of 4 MB buffers."""
    block = bytes(4 << 20)
    started = time.perf_counter()
    rounds = 0
    while time.perf_counter() - started < seconds:
        hashlib.sha256(block).digest()
        rounds += 1
    one = time.perf_counter() - started

    def work() -> None:
        for _ in range(rounds):
            hashlib.sha256(block).digest()

    threads = [threading.Thread(target=work) for _ in range(2)]
    started = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return 2 * one / (time.perf_counter() - started)


def attempts_on_the_pool(robot: Robot, specs: list[SolveSpec]) -> float:
    """What 2 workers gain over 1 on the core's attempts alone, replayed on a pool.

    The attempts are recorded from one thread's solves; the pool's calling thread gives
    them all, then takes them back, running its share.
    """
    recorded: list[tuple[object, ...]] = []
    with Solver(robot, footsteps=Footsteps(policy="exact")) as solver:  # type: ignore[arg-type]
        team = solver.runtime._core  # type: ignore[attr-defined]

        class Recorded:
            def run(self, *args: object) -> object:
                recorded.append(args)
                return team.run(*args)

        solver.runtime._core = Recorded()  # type: ignore[attr-defined]
        for spec in specs:
            solver.solve(spec)
        took: dict[int, list[float]] = {}
        for workers in (1, 2, 1, 2, 1, 2):
            pool = solver.runtime.pool(workers)  # type: ignore[attr-defined]
            started = time.perf_counter()
            for tag, args in enumerate(recorded):  # (..., active, on_move, world, clearance, s)
                pool.submit(tag, *args[:11], [], args[13])
            while pool.pending():
                pool.next()
            took.setdefault(workers, []).append(time.perf_counter() - started)
            pool.close()
    return statistics.median(took[1]) / statistics.median(took[2])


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
    busy = []  # the 2 threads' CPU time over twice the wall time, each run
    for _ in range(args.repeats):
        solved = {}
        for workers in (1, 2):
            started, cpu = time.perf_counter(), time.process_time()
            solved[workers] = solve_many(robot, specs, footsteps="exact", workers=workers)
            times[workers].append(time.perf_counter() - started)
            if workers == 2:
                busy.append((time.process_time() - cpu) / (2 * times[2][-1]))
        assert solved[1] == solved[2], "threads changed a Solution"
    one, two = statistics.median(times[1]), statistics.median(times[2])
    print(f"UR5, {args.n} pose targets, exact footsteps; medians of {args.repeats}")
    print(f"  solve_many, 1 thread:   {one:7.3f} s")
    print(f"  solve_many, 2 threads:  {two:7.3f} s   (same Solutions)")
    print(f"  speed-up 2 threads / 1: {one / two:.2f}")
    print(
        f"  2 threads busy: {statistics.median(busy):.2f} of the time"
        " (the rest: a thread with no attempt to run, or waiting for the machine)"
    )
    share = core_share(robot, specs)
    print(
        f"  the core's calls, share of a solve: {share:.2f}"
        f" (the rest, {1 - share:.2f}, is Python: one thread runs it for both)"
    )
    print(
        "  the core's attempts alone, replayed on the pool, 2 workers / 1: "
        f"{attempts_on_the_pool(robot, specs):.2f}"
    )
    print(f"  this machine's ceiling, SHA-256 (no GIL), 2 threads / 1: {machine_ceiling():.2f}")


if __name__ == "__main__":
    main()
