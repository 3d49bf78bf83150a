"""Throughput of the footstep study [solves/s] on 1 and on 2 local worker processes.

Runs the same cells (default: the 27 combinations on Tasks 1 and 2, no breakdown: 54
solves) with 1 worker and with 2, alternating, several times, and prints the median
throughput of each and their ratio.

    python benchmarks/bench_study.py [--repeats 3] [--tasks 1 2]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from mmagents import paper_task
from mmagents.study import StudyConfig, run_study
from mmagents.study.grid import TaskSpec


def throughput(config: StudyConfig, workers: int, folder: Path) -> float:
    started = time.perf_counter()
    results = run_study(config, folder / f"results-{workers}.csv", workers=workers)
    return len(results) / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--tasks", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    tasks = tuple(
        TaskSpec(str(t.number), t.target, t.configuration, t.base)
        for t in map(paper_task, args.tasks)
    )
    config = StudyConfig(tasks=tasks, cases=("none",))
    rates: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(args.repeats):
            for workers in (1, 2):
                rates[workers].append(throughput(config, workers, Path(folder)))
    one, two = statistics.median(rates[1]), statistics.median(rates[2])
    cells = len(config.cells())
    print(f"{cells} solves (27 combinations x tasks {args.tasks}), medians of {args.repeats}")
    print(f"1 worker:  {one:7.2f} solves/s")
    print(f"2 workers: {two:7.2f} solves/s")
    print(f"ratio 2/1: {two / one:.2f}")


if __name__ == "__main__":
    main()
