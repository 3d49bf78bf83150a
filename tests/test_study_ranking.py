"""The paper's selection logic on small hand-made result tables, counts worked out by hand."""

from __future__ import annotations

from mmagents.study.ranking import best_counts, class_table, five_best, select
from mmagents.study.report import build_tables, report
from mmagents.study.runner import CellResult


def row(
    j: float, t: float, r: float, task: str, case: str, f: float, iterations: int = 10
) -> CellResult:
    return CellResult(j, t, r, task, case, "no_improving_move", 100.0, f, iterations, 0.0)


def test_five_best_includes_ties_at_fifth_place() -> None:
    # f_Obj: a=1, b=2, c=3, d=4, e=5, f=5 (tie at 5th), g=6.
    values = [1, 2, 3, 4, 5, 5, 6]
    results = [row(i, 1, 1, "1", "none", f) for i, f in enumerate(values, start=1)]
    best = five_best(results, "1", "none")
    assert sorted(c[0] for c in best) == [1, 2, 3, 4, 5, 6]  # 6 combos: fifth place is shared


def test_five_best_treats_round_off_as_a_tie() -> None:
    results = [row(i, 1, 1, "1", "none", 1.0 + i * 1e-9) for i in range(1, 8)]
    assert len(five_best(results, "1", "none")) == 7


def _grid() -> list[CellResult]:
    """2 x 2 x 2 grid ({1, 5} for each footstep), tasks "1" and "2", cases none and joints_3_4.

    Task 1, none: f = j + t + r, so the ranks are {1,1,1}=3, then {1,1,5},{1,5,1},{5,1,1}=7,
    then {1,5,5},{5,1,5},{5,5,1}=11, {5,5,5}=15. Five best: 3, 7, 7, 7 and the three 11s
    (fewer than five are strictly lower than 11) -> 7 combinations; only {5,5,5} is out.
    Task 1, joints_3_4: f = 10 * j + r: {1,1,1},{1,5,1}=11; {1,1,5},{1,5,5}=15;
    {5,1,1},{5,5,1}=51 (four lower -> in); {5,1,5},{5,5,5}=55 (six lower -> out).
    Task 2, both cases: f = r * 10 + t: {x,1,1}=11, {x,5,1}=15, {x,1,5}=51, {x,5,5}=55,
    each value shared by j = 1 and 5: 11,11,15,15 then 51,51 (four lower -> in), 55 out.
    """
    out = []
    for j in (1.0, 5.0):
        for t in (1.0, 5.0):
            for r in (1.0, 5.0):
                out.append(row(j, t, r, "1", "none", j + t + r, iterations=int(j * t * r)))
                out.append(
                    row(j, t, r, "1", "joints_3_4", 10 * j + r, iterations=int(j * t * r) + 1)
                )
                out.append(row(j, t, r, "2", "none", 10 * r + t))
                out.append(row(j, t, r, "2", "joints_3_4", 10 * r + t))
                out.append(row(j, t, r, "1", "base", 0.0))  # not ranked
    return out


def test_best_counts_by_hand() -> None:
    counts = best_counts(_grid())
    # Task 1: {5,5,5} is in neither case; {1,1,1} in both; {5,5,1} only in joints_3_4 (51)
    # and in none (11): both.
    assert counts[((1.0, 1.0, 1.0), "1")] == 2
    assert counts[((5.0, 5.0, 5.0), "1")] == 0
    assert counts[((5.0, 1.0, 5.0), "1")] == 1  # none: 11 in; joints_3_4: 55 out
    assert counts[((5.0, 5.0, 1.0), "1")] == 2
    # Task 2: every combination with r = 1 or with (r = 5, t = 1) is in, in both cases.
    assert counts[((1.0, 5.0, 5.0), "2")] == 0
    assert counts[((5.0, 1.0, 5.0), "2")] == 2
    assert sum(n for (_, task), n in counts.items() if task == "1") == 7 + 6
    assert sum(n for (_, task), n in counts.items() if task == "2") == 6 + 6


def test_class_tables_by_hand() -> None:
    results = _grid()
    values = {"joint": [1.0, 5.0], "translation": [1.0, 5.0], "rotation": [1.0, 5.0]}
    counts = best_counts(results)
    table3 = class_table(counts, "joint", values, ["1", "2"])
    rows = dict(table3.groups[0][1])  # joint = 1
    # (1, 1, x), task 1: {1,1,1} 2 + {1,1,5} 2 (none 7 in; joints_3_4 15 in) = 4.
    # Task 2: {1,1,1} 2 + {1,1,5} 2 = 4.
    assert rows["1, 1, x"] == (4, 4)
    # (1, 5, x), task 1: {1,5,1} 2 + {1,5,5} 2 = 4; task 2: {1,5,1} 2 + {1,5,5} 0 = 2.
    assert rows["1, 5, x"] == (4, 2)
    rows5 = dict(table3.groups[1][1])  # joint = 5
    # (5, 1, x), task 1: {5,1,1} 2 + {5,1,5} 1 = 3; task 2: 2 + 2 = 4.
    assert rows5["5, 1, x"] == (3, 4)
    # (5, 5, x), task 1: {5,5,1} 2 + {5,5,5} 0 = 2; task 2: 2 + 0 = 2.
    assert rows5["5, 5, x"] == (2, 2)
    assert table3.total(1.0) == 14 and table3.total(5.0) == 11
    table5 = class_table(counts, "rotation", values, ["1", "2"])
    assert [label for label, _ in table5.groups[0][1]] == ["x, 1, 1", "x, 5, 1"]
    assert table5.total(1.0) == 16 and table5.total(5.0) == 9


def test_selection_two_stages_by_hand() -> None:
    results = _grid()
    tables = build_tables(results)
    # Totals: joint 1 -> 14, 5 -> 11; translation 1 -> 4+4+3+4 = 15, 5 -> 4+2+2+2 = 10;
    # rotation 1 -> 16, 5 -> 9. keep_within 0.1 keeps one value each: {1, 1, 1}.
    selection = select(results, tables, keep_within=0.1)
    assert selection.kept == {"joint": (1.0,), "translation": (1.0,), "rotation": (1.0,)}
    assert selection.finalists == ((1.0, 1.0, 1.0),)
    # keep_within 0.3 also keeps joint 5 (11 >= 9.8), not translation 5 (10 < 10.5) nor rotation 5.
    wide = select(results, tables, keep_within=0.3)
    assert wide.finalists == ((1.0, 1.0, 1.0), (5.0, 1.0, 1.0))
    # Iterations: {1,1,1}: task 1 none 1, joints_3_4 2, task 2: 10 + 10 -> 23.
    # {5,1,1}: task 1: 5 + 6, task 2: 20 -> 31. The fewest wins.
    assert wide.totals == {(1.0, 1.0, 1.0): 23, (5.0, 1.0, 1.0): 31}
    assert wide.selected == (1.0, 1.0, 1.0)


def test_report_mentions_selection() -> None:
    text, selection = report(_grid())
    assert "**Table 3: Selection of the best Joint footstep**" in text
    assert "Selected combination: **{1, 1, 1}**" in text
    assert selection.selected == (1.0, 1.0, 1.0)


def test_tie_for_most_keeps_both() -> None:
    # f_Obj ignores the Joint footstep, so joint 1 and joint 5 count the same best results.
    results = [
        row(j, t, r, task, case, 10 * r + t)
        for j in (1.0, 5.0)
        for t in (1.0, 5.0)
        for r in (1.0, 5.0)
        for task in ("1", "2")
        for case in ("none", "joints_3_4")
    ]
    tables = build_tables(results)
    assert tables["joint"].total(1.0) == tables["joint"].total(5.0)
    assert select(results, tables, keep_within=0.0).kept["joint"] == (1.0, 5.0)
