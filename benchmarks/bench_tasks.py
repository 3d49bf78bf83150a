"""The paper's five tasks on RobuTER/ULM, {1, 5, 1} and {1, 1, 1}, beside its Table 6.

For each footstep combination and breakdown case it solves the five tasks of Table 2 and
prints status, final f_Obj [mm] and iterations next to the paper's Table 6 iterations.
A second table sets adaptive and fuzzy footsteps (starting from {1, 5, 1}) and exact
footsteps, at epsilon 0.1 mm, beside the fixed {1, 5, 1} and Table 6, with the factors
Table 6 / iterations for each.

    python benchmarks/bench_tasks.py [--epsilon 1.0] [--cases none joints_3_4]
"""

from __future__ import annotations

import argparse

from mmagents import PAPER_TABLE6_ITERATIONS, PAPER_TASKS, Footsteps, Robot, solve

COMBINATIONS = ((1, 5, 1), (1, 1, 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epsilon", type=float, default=1.0, help="[mm]")
    parser.add_argument("--cases", nargs="+", default=["none", "joints_3_4"])
    args = parser.parse_args()
    robot = Robot.load("robuter_ulm")
    print(f"RobuTER/ULM, epsilon = {args.epsilon:g} mm; iterations ours vs the paper's Table 6")
    header = f"{'footsteps':<10} {'case':<11} {'task':>4}  {'status':<18} {'f_Obj [mm]':>10}"
    print(header + f"  {'iterations':>10}  {'Table 6':>7}  {'ours/paper':>10}")
    for combination in COMBINATIONS:
        for case in args.cases:
            paper = PAPER_TABLE6_ITERATIONS.get((combination, case))
            for task in PAPER_TASKS:
                solution = solve(
                    robot,
                    task.target,
                    task.configuration,
                    task.base,
                    footsteps=combination,
                    epsilon=args.epsilon,
                    broken=case,
                )
                label = "{" + ", ".join(map(str, combination)) + "}"
                published = paper[task.number - 1] if paper else None
                ratio = f"{solution.iterations / published:10.2f}" if published else f"{'-':>10}"
                print(
                    f"{label:<10} {case:<11} {task.number:>4}  {solution.status.value:<18} "
                    f"{solution.f_obj_mm:>10.3f}  {solution.iterations:>10}  "
                    f"{published if published else '-':>7}  {ratio}"
                )
    adaptive_table(robot, [c for c in args.cases if c in ("none", "joints_3_4")])


TUNED = ("adaptive", "fuzzy", "exact")


def adaptive_table(robot: Robot, cases: list[str], epsilon: float = 0.1) -> None:
    print(
        f"\nadaptive, fuzzy (from {{1, 5, 1}}) and exact footsteps, epsilon {epsilon:g} mm, "
        "beside fixed {1, 5, 1}"
    )
    header = f"{'case':<11} {'task':>4}  {'fixed f_Obj':>11} {'iterations':>10}  {'Table 6':>7}"
    for policy in TUNED:
        header += f"  {policy + ' f_Obj':>14} {'iterations':>10} {'Table 6/it':>10}"
    print(header)
    for case in cases:
        paper = PAPER_TABLE6_ITERATIONS[((1, 5, 1), case)]
        for task in PAPER_TASKS:
            start = (task.target, task.configuration, task.base)
            fixed = solve(robot, *start, footsteps=(1, 5, 1), epsilon=epsilon, broken=case)
            published = paper[task.number - 1]
            line = (
                f"{case:<11} {task.number:>4}  {fixed.f_obj_mm:>11.3f} {fixed.iterations:>10}  "
                f"{published:>7}"
            )
            for policy in TUNED:
                tuned = solve(
                    robot, *start, footsteps=Footsteps(policy=policy), epsilon=epsilon, broken=case
                )
                line += (
                    f"  {tuned.f_obj_mm:>14.4f} {tuned.iterations:>10} "
                    f"{published / tuned.iterations:>10.1f}"
                )
            print(line)


if __name__ == "__main__":
    main()
