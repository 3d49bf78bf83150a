"""How long the command line takes to answer, against a bare ``import pinocchio``.

Each round runs, as fresh processes and in turn (so that a busy moment of the shared
machine hits all of them alike):

- ``python -c "import pinocchio"``: the floor, what any Pinocchio tool pays;
- ``mmagents --help``;
- ``mmagents solve-target --task 3``: the paper's Task 3 with {1, 5, 1}, solved and printed.

Workspace heights come from the on-disk cache, as on any run after a robot's first; the
first run with an empty cache is timed once beforehand and printed apart. Medians of the
wall times, and their ratios to the import:

    python benchmarks/bench_cli.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMANDS = {
    "import pinocchio": [sys.executable, "-c", "import pinocchio"],
    "mmagents --help": [sys.executable, "-m", "mmagents", "--help"],
    "solve-target --task 3": [sys.executable, "-m", "mmagents", "solve-target", "--task", "3"],
}


def wall_time(command: list[str], env: dict[str, str]) -> float:
    """Seconds from start to exit of ``command`` (which must succeed)."""
    started = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=env, cwd=tempfile.gettempdir())
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    cache = Path(tempfile.mkdtemp(prefix="mmagents-bench-cache-"))
    env = {**os.environ, "MMAGENTS_CACHE_DIR": str(cache)}
    try:
        first = wall_time(COMMANDS["solve-target --task 3"], env)  # fills the cache
        times: dict[str, list[float]] = {name: [] for name in COMMANDS}
        for _ in range(args.repeats):
            for name, command in COMMANDS.items():
                times[name].append(wall_time(command, env))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    floor = statistics.median(times["import pinocchio"])
    print(f"wall time, medians of {args.repeats} fresh processes, interleaved:")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"  {name:<24} {1000 * median:7.0f} ms  {median / floor:5.2f} x import")
    print(f"  {'(first run, no cache)':<24} {1000 * first:7.0f} ms  {first / floor:5.2f} x import")
    print(f"help/import ratio: {statistics.median(times['mmagents --help']) / floor:.2f}")
    print(f"cli/import ratio: {statistics.median(times['solve-target --task 3']) / floor:.2f}")


if __name__ == "__main__":
    main()
