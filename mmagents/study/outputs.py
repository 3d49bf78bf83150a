"""What a finished study leaves on disk: tables.md and Figures 7-8 beside results.csv."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from mmagents.foundation.files import atomic_write
from mmagents.study.figures import histogram
from mmagents.study.ranking import Selection
from mmagents.study.report import report
from mmagents.study.runner import CellResult

#: The paper's figures: breakdown case, figure number, what it shows.
FIGURES = (
    ("none", 7, "without breakdown"),
    ("joints_3_4", 8, "with joints 3 and 4 broken"),
)


@dataclass(frozen=True)
class StudyOutputs:
    """The files :func:`write_outputs` wrote, and what the report says.

    Attributes:
        tables: tables.md, the paper's Tables 3-6 beside ours and the selection.
        figures: figure7.png and figure8.png, for the cases the study ran.
        text: the Markdown of tables.md.
        selection: the two-stage selection of footsteps.
    """

    tables: Path
    figures: tuple[Path, ...]
    text: str
    selection: Selection


def write_outputs(
    results: Sequence[CellResult], cases: Sequence[str], out: Path, keep_within: float = 0.1
) -> StudyOutputs:
    """Write a study's tables.md and figures into ``out``, each atomically.

    Args:
        results: the study's cells, as :func:`mmagents.study.run_study` returns them.
        cases: the breakdown cases the study ran; a figure is drawn for each of the paper's.
        out: the study's folder (it must exist).
        keep_within: footstep classes within this fraction of the best count are kept.
    """
    text, selection = report(results, keep_within)
    tables = out / "tables.md"
    with atomic_write(tables) as stream:
        stream.write(text)
    figures = []
    for case, number, title in FIGURES:
        if case in cases:
            path = out / f"figure{number}.png"
            histogram(results, case, path, f"Figure {number}: final f_Obj {title}")
            figures.append(path)
    return StudyOutputs(tables, tuple(figures), text, selection)
