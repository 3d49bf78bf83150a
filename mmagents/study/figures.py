"""The paper's Figures 7 and 8: final f_Obj per footstep combination, one bar group per task."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from mmagents.foundation.files import atomic_write
from mmagents.study.ranking import task_names
from mmagents.study.runner import CellResult

JOINT_COLOURS = {1.0: "Blues", 5.0: "Oranges", 10.0: "Greens"}


def histogram(results: Sequence[CellResult], case: str, path: str | Path, title: str) -> None:
    """Save a grouped bar chart of final f_Obj [mm] (log scale) for one breakdown case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in results if r.case == case]
    tasks = task_names(rows)
    combinations = sorted({r.combination for r in rows})
    value = {(r.combination, r.task): r.f_obj_mm for r in rows}
    joints = sorted({c[0] for c in combinations})
    figure, axes = plt.subplots(figsize=(15, 6), layout="constrained")
    width = 0.8 / len(combinations)
    for index, combination in enumerate(combinations):
        offsets = [t + (index - (len(combinations) - 1) / 2) * width for t in range(len(tasks))]
        heights = [value.get((combination, task), float("nan")) for task in tasks]
        axes.bar(
            offsets,
            heights,
            width,
            color=_colour(combination, combinations, joints),
            edgecolor="none",
            label="{" + ", ".join(f"{v:g}" for v in combination) + "}",
        )
    axes.set_yscale("log")
    # Task names are text: '$' in one starts no mathtext.
    axes.set_xticks(range(len(tasks)), [f"Task {t}" for t in tasks], fontsize=12, parse_math=False)
    axes.set_ylabel("final f_Obj [mm] (log scale)", fontsize=12)
    axes.set_xlabel(
        "task; one bar per combination {Joint [deg], Translation [mm], Rotation [deg]}",
        fontsize=11,
    )
    axes.set_title(title, fontsize=14)
    axes.grid(axis="y", which="both", alpha=0.3)
    axes.legend(
        title="footsteps",
        ncol=3,
        fontsize=8,
        title_fontsize=9,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
    )
    with atomic_write(path, "wb") as stream:
        figure.savefig(stream, format="png", dpi=110)
    plt.close(figure)


def _colour(
    combination: tuple[float, float, float], combinations: list, joints: list[float]
) -> tuple:
    import matplotlib

    same_joint = [c for c in combinations if c[0] == combination[0]]
    shade = 0.35 + 0.6 * same_joint.index(combination) / max(1, len(same_joint) - 1)
    names = list(JOINT_COLOURS.values())
    cmap = matplotlib.colormaps[names[joints.index(combination[0]) % len(names)]]
    return tuple(cmap(shade))
