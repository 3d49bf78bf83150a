"""How the exact footsteps' parameters were chosen, reproducibly.

Stage 1: each over-relaxation (gain, cap) of a small grid, with the default fraction of the
way to a joint limit, solves N FK-made targets per robot (the robots of ``bench_ik.py``)
drawn with a seed other than the benchmark's (default 1; the benchmark's is 0), epsilon
1 mm. Stage 2: the same for a few fractions to the limit at the chosen (gain, cap). Each
choice is the fewest iterations on average over all those targets, ties going to the
higher success rate, then to the smaller value. The paper's tasks take no part in it; their
iterations (epsilon 0.1 mm, no breakdown then joints 3-4 broken) are printed beside each row
to show how sensitive they are to the choice.

    python benchmarks/tune_exact.py [--n 300] [--seed 1]
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
from bench_ik import robots, targets

from mmagents import PAPER_TASKS, Footsteps, Status, solve
from mmagents.agents.policies import exact as policy

GAINS = (0.3, 0.5, 0.7, 1.0)
CAPS = (1.3, 1.5, 1.7, 1.9)
TO_LIMIT = (0.25, 0.5, 0.75, 1.0)
EXACT = Footsteps(policy="exact")


def measure(models: dict, goals: dict) -> tuple[float, float, float, list[int]]:
    """Mean and p95 iterations, success [%] on the targets; iterations on the paper's tasks."""
    iterations, reached = [], []
    for name, robot in models.items():
        for goal in goals[name]:
            solution = solve(robot, goal, footsteps=EXACT, epsilon=1.0)
            iterations.append(solution.iterations)
            reached.append(solution.status is Status.REACHED)
    tasks = [
        solve(
            models["robuter_ulm"], t.target, t.configuration, t.base,
            footsteps=EXACT, epsilon=0.1, broken=case,
        ).iterations
        for case in ("none", "joints_3_4")
        for t in PAPER_TASKS
    ]  # fmt: skip
    mean, p95 = float(np.mean(iterations)), float(np.percentile(iterations, 95))
    return mean, p95, 100 * float(np.mean(reached)), tasks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    models = robots()
    goals = {name: targets(robot, args.n, args.seed) for name, robot in models.items()}
    print(f"{args.n} targets per robot ({', '.join(models)}), seed {args.seed}, epsilon 1 mm")
    head = f"{'mean it':>8} {'p95 it':>7} {'success':>8}  paper tasks (0.1 mm): none, joints_3_4"
    print(f"\nstage 1, to_limit {policy.EXACT_TO_LIMIT}\n{'gain':>5} {'cap':>4} {head}")
    rows = []
    for gain, cap in ((0.0, 1.0), *itertools.product(GAINS, CAPS)):
        policy.EXACT_RELAXATION_GAIN, policy.EXACT_MAX_RELAXATION = gain, cap
        mean, p95, success, tasks = measure(models, goals)
        rows.append((mean, -success, gain, cap))
        print(
            f"{gain:>5} {cap:>4} {mean:>8.1f} {p95:>7.0f} {success:>7.2f}%  {tasks[:5]} {tasks[5:]}"
        )
    _, _, gain, cap = min(rows)
    policy.EXACT_RELAXATION_GAIN, policy.EXACT_MAX_RELAXATION = gain, cap
    print(f"chosen: gain {gain}, cap {cap}")
    print(f"\nstage 2, gain {gain}, cap {cap}\n{'to_limit':>10} {head}")
    rows = []
    for to_limit in TO_LIMIT:
        policy.EXACT_TO_LIMIT = to_limit
        mean, p95, success, tasks = measure(models, goals)
        rows.append((mean, -success, to_limit, 0.0))
        print(f"{to_limit:>10} {mean:>8.1f} {p95:>7.0f} {success:>7.2f}%  {tasks[:5]} {tasks[5:]}")
    print(f"chosen: to_limit {min(rows)[2]}")


if __name__ == "__main__":
    main()
