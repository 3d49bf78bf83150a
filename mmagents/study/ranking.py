"""The paper's selection method (its §3.2): best-result counts, then iterations.

For each task and each of the cases ranked (no breakdown, joints 3 and 4 broken), the
combinations are ranked by final f_Obj; a combination is among the *five best* when fewer
than five combinations have a strictly lower f_Obj (competition ranking, so ties at fifth
place all count; f_Obj values equal to 1e-6 mm are a tie). Tables 3, 4 and 5 count those best
results by Joint, Base translation and Base rotation footstep; the classes with the most
(and any within ``keep_within`` of the most, as the paper kept translation 1 mm with 21 and
5 mm with 20) are crossed into finalists, and the finalist with the fewest iterations, summed
over tasks and ranked cases (Table 6), is the selected combination.
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mmagents.study.runner import CellResult

Combination = tuple[float, float, float]
RANKED_CASES = ("none", "joints_3_4")
KINDS = ("joint", "translation", "rotation")
TIE_MM = 1e-6


def five_best(
    results: Sequence[CellResult], task: str, case: str, places: int = 5
) -> list[Combination]:
    """Combinations among the ``places`` best final f_Obj of one task and case, ties included."""
    cell = sorted(
        (r for r in results if r.task == task and r.case == case), key=lambda r: r.f_obj_mm
    )
    best = []
    for result in cell:
        better = sum(1 for other in cell if other.f_obj_mm < result.f_obj_mm - TIE_MM)
        if better < places:
            best.append(result.combination)
    return best


def best_counts(
    results: Sequence[CellResult], cases: Sequence[str] = RANKED_CASES
) -> Counter[tuple[Combination, str]]:
    """How often each combination is among the five best, per task, over ``cases``."""
    counts: Counter[tuple[Combination, str]] = Counter()
    tasks = sorted({r.task for r in results}, key=_task_order)
    for task, case in itertools.product(tasks, cases):
        for combination in five_best(results, task, case):
            counts[(combination, task)] += 1
    return counts


@dataclass(frozen=True)
class ClassTable:
    """One of the paper's Tables 3-5: best-result counts grouped by one footstep's value.

    Attributes:
        kind: "joint" (Table 3), "translation" (Table 4) or "rotation" (Table 5).
        tasks: the task names, in column order.
        groups: for each value of ``kind``, its rows: (label, counts per task).
    """

    kind: str
    tasks: tuple[str, ...]
    groups: tuple[tuple[float, tuple[tuple[str, tuple[int, ...]], ...]], ...]

    def total(self, value: float) -> int:
        """The Total column of the group for footstep ``value``."""
        for group_value, rows in self.groups:
            if group_value == value:
                return sum(sum(counts) for _, counts in rows)
        raise KeyError(value)


def _label(parts: Sequence[float | None]) -> str:
    return ", ".join("x" if p is None else f"{p:g}" for p in parts)


#: Which footstep each table's rows pair with the grouped one, as the paper prints them.
ROW_KIND = {"joint": "translation", "translation": "joint", "rotation": "translation"}


def class_table(
    counts: Counter[tuple[Combination, str]],
    kind: str,
    values: Mapping[str, Sequence[float]],
    tasks: Sequence[str],
) -> ClassTable:
    """Build Table 3 (kind "joint"), 4 ("translation") or 5 ("rotation").

    Table 3 groups by Joint footstep with rows (joint, translation, x); Table 4 groups by
    translation with rows (joint, translation, x); Table 5 groups by rotation with rows
    (x, translation, rotation). x sums over the footstep left free.
    """
    group_at, row_at = KINDS.index(kind), KINDS.index(ROW_KIND[kind])
    groups = []
    for value in values[kind]:
        rows = []
        for row_value in values[ROW_KIND[kind]]:
            fixed: list[float | None] = [None, None, None]
            fixed[group_at], fixed[row_at] = value, row_value
            per_task = tuple(
                sum(n for (combo, t), n in counts.items() if t == task and _matches(combo, fixed))
                for task in tasks
            )
            rows.append((_label(fixed), per_task))
        groups.append((value, tuple(rows)))
    return ClassTable(kind, tuple(tasks), tuple(groups))


def _matches(combination: Combination, fixed: Sequence[float | None]) -> bool:
    return all(f is None or c == f for c, f in zip(combination, fixed, strict=True))


@dataclass(frozen=True)
class Selection:
    """The outcome of the two-stage selection.

    Attributes:
        kept: for each footstep kind, the values kept by the f_Obj count (stage one).
        finalists: the combinations crossed from them.
        iterations: per finalist, (task, case) -> iterations (Table 6).
        totals: per finalist, its iterations summed over tasks and ranked cases.
        selected: the finalist with the fewest total iterations (first in order on a tie).
    """

    kept: dict[str, tuple[float, ...]]
    finalists: tuple[Combination, ...]
    iterations: dict[Combination, dict[tuple[str, str], int]]
    totals: dict[Combination, int]
    selected: Combination


def select(
    results: Sequence[CellResult],
    tables: dict[str, ClassTable],
    keep_within: float = 0.1,
    cases: Sequence[str] = RANKED_CASES,
) -> Selection:
    """Select a combination in the paper's two stages.

    Stage one keeps, per footstep kind, the values with the most best results and those
    within ``keep_within`` (relative) of the most; stage two picks the finalist with the
    fewest iterations.
    """
    kept: dict[str, tuple[float, ...]] = {}
    for kind, table in tables.items():
        class_totals = {value: table.total(value) for value, _ in table.groups}
        top = max(class_totals.values())
        kept[kind] = tuple(v for v, n in class_totals.items() if n >= (1 - keep_within) * top)
    finalists = tuple(itertools.product(kept["joint"], kept["translation"], kept["rotation"]))
    iterations: dict[Combination, dict[tuple[str, str], int]] = {}
    for combination in finalists:
        iterations[combination] = {
            (r.task, r.case): r.iterations
            for r in results
            if r.combination == combination and r.case in cases
        }
    totals = {c: sum(its.values()) for c, its in iterations.items()}
    selected = min(finalists, key=lambda c: totals[c])
    return Selection(kept, finalists, iterations, totals, selected)


def _task_order(name: str) -> tuple[int, str]:
    return (int(name), "") if name.isdigit() else (1 << 30, name)


def task_names(results: Sequence[CellResult]) -> list[str]:
    """The tasks in the results, numbered ones first in number order."""
    return sorted({r.task for r in results}, key=_task_order)
