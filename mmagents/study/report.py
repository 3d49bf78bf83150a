"""The study's report: Tables 3-6 in the paper's layout, beside the paper's own counts."""

from __future__ import annotations

from collections.abc import Sequence

from mmagents.foundation.errors import printable
from mmagents.problem.paper import PAPER_TABLE6_ITERATIONS, PAPER_TABLES, PAPER_TOTALS
from mmagents.study.ranking import (
    RANKED_CASES,
    ClassTable,
    Selection,
    best_counts,
    class_table,
    select,
    task_names,
)
from mmagents.study.runner import CellResult

TITLES = {
    "joint": ("Table 3", "Joint footstep"),
    "translation": ("Table 4", "Base Translation footstep"),
    "rotation": ("Table 5", "Base Rotation footstep"),
}
GROUP_LABEL = {"joint": "{v}, x, x", "translation": "x, {v}, x", "rotation": "x, x, {v}"}


def build_tables(results: Sequence[CellResult]) -> dict[str, ClassTable]:
    """Tables 3, 4 and 5 from a study's results."""
    tasks = task_names(results)
    values = {
        "joint": sorted({r.joint for r in results}),
        "translation": sorted({r.translation for r in results}),
        "rotation": sorted({r.rotation for r in results}),
    }
    counts = best_counts(results)
    return {kind: class_table(counts, kind, values, tasks) for kind in TITLES}


def cell(text: str) -> str:
    r"""``text`` as it may stand in a Markdown table's cell: one line, no column of its own.

    Control characters (a newline, an escape) are shown as Python writes them
    (:func:`~mmagents.foundation.errors.printable`); ``\`` and ``|`` are escaped, so a task's name
    neither ends its cell nor starts a row, and so is every other character Markdown reads
    as markup (``<``, ``&``, ``*``, ...): a name renders as its own text, never as HTML.
    """
    return "".join(f"\\{c}" if c in MARKUP else c for c in printable(text))


#: The characters Markdown may read as markup in a table's cell, each escaped by a ``\``.
MARKUP = frozenset("\\|<>&*_`[]!#~")


def _paper_row(kind: str, label: str, tasks: Sequence[str]) -> str:
    paper = PAPER_TABLES[kind].get(label)
    if paper is None or list(tasks) != ["1", "2", "3", "4", "5"]:
        return ""
    return " ".join("-" if n is None else str(n) for n in paper)


def table_markdown(table: ClassTable) -> str:
    """One of Tables 3-5 as Markdown, with the paper's counts in the last columns."""
    number, title = TITLES[table.kind]
    head = [
        "Footsteps",
        "",
        *[f"Task {cell(t)}" for t in table.tasks],
        "Sub-total",
        "Total",
        "paper (tasks 1-5)",
        "paper total",
    ]
    lines = [
        f"**{number}: Selection of the best {title}** "
        "(best solutions: without breakdown + breakdown of axes 3 and 4)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for value, rows in table.groups:
        total = sum(sum(c) for _, c in rows)
        paper_total = PAPER_TOTALS[table.kind].get(value, "")
        for index, (label, counts) in enumerate(rows):
            group = GROUP_LABEL[table.kind].format(v=f"{value:g}") if index == 0 else ""
            cells = [group, label, *map(str, counts), str(sum(counts))]
            cells += [str(total) if index == 0 else "", _paper_row(table.kind, label, table.tasks)]
            cells += [str(paper_total) if index == 0 else ""]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def table6_markdown(selection: Selection, tasks: Sequence[str]) -> str:
    """Table 6: the finalists' iterations, beside the paper's where it has them."""
    head = ["Footsteps", "", *[f"Task {cell(t)}" for t in tasks], "Sum", "paper (tasks 1-5)"]
    lines = [
        "**Table 6: Final selection of the best footsteps** (iterations)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    names = {"none": "Without breakdown", "joints_3_4": "With breakdown"}
    for combination in selection.finalists:
        label = ", ".join(f"{v:g}" for v in combination)
        for index, case in enumerate(RANKED_CASES):
            counts = [selection.iterations[combination].get((t, case)) for t in tasks]
            shown = ["-" if n is None else str(n) for n in counts]
            paper = PAPER_TABLE6_ITERATIONS.get((tuple(int(v) for v in combination), case))  # type: ignore[arg-type]
            paper_text = (
                " ".join(map(str, paper))
                if paper and list(tasks) == ["1", "2", "3", "4", "5"]
                else ""
            )
            total = sum(n for n in counts if n is not None)
            lines.append(
                "| "
                + " | ".join(
                    [
                        label if index == 0 else "",
                        cell(names.get(case, case)),
                        *shown,
                        str(total),
                        paper_text,
                    ]
                )
                + " |"
            )
    return "\n".join(lines) + "\n"


def selection_markdown(selection: Selection) -> str:
    """The two-stage reasoning, in words."""
    kept = ", ".join(
        f"{kind} {'/'.join(f'{v:g}' for v in values)}" for kind, values in selection.kept.items()
    )
    finalists = ", ".join("{" + ", ".join(f"{v:g}" for v in c) + "}" for c in selection.finalists)
    totals = "; ".join(
        "{" + ", ".join(f"{v:g}" for v in c) + "}" + f": {selection.totals[c]} iterations"
        for c in selection.finalists
    )
    chosen = "{" + ", ".join(f"{v:g}" for v in selection.selected) + "}"
    return (
        "**Selection**\n\n"
        f"1. By final f_Obj (Tables 3-5), the footstep values with the most best results: {kept}.\n"
        f"2. Crossed, they give the finalists {finalists}.\n"
        "3. By iterations (Table 6, summed over the tasks, with and without breakdown): "
        f"{totals}.\n\n"
        f"Selected combination: **{chosen}** (the paper selects {{1, 5, 1}}).\n"
    )


def report(results: Sequence[CellResult], keep_within: float = 0.1) -> tuple[str, Selection]:
    """The whole tables.md text and the selection."""
    tables = build_tables(results)
    selection = select(results, tables, keep_within)
    tasks = task_names(results)
    parts = [table_markdown(tables[k]) for k in TITLES]
    parts += [table6_markdown(selection, tasks), selection_markdown(selection)]
    return "\n".join(parts), selection
