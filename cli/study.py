"""``mmagents study``: the paper's footstep study, Tables 3-6 and Figures 7-8."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from mmagents.adapters.inputs import StudyRequest
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import check_apart, robot_file, unwritable_folder
from mmagents.problem.paper import PAPER_CASES
from mmagents.problem.spec import DEFAULTS

from .app import EeFrameOpt, MobileBaseOpt, app, reports_errors

if TYPE_CHECKING:  # imported when the command runs: other commands need neither
    from rich.progress import Progress, TaskID

    from mmagents.study.grid import StudyConfig
    from mmagents.study.runner import CellResult


#: An option given as text, or not given.
OptionalText = str | None

#: The files a study writes into its --out folder.
OUTPUTS = ("results.csv", "tables.md", "figure7.png", "figure8.png")


@app.command()
@reports_errors
def study(
    out: Annotated[
        Path, typer.Option(help="Folder for results.csv, tables.md, figure7.png, figure8.png.")
    ] = Path("study"),
    config: Annotated[
        Path | None,
        typer.Option(
            help="A TOML study file (grid, tasks, cases, robot, and every solve's options)."
        ),
    ] = None,
    robot: Annotated[str | None, typer.Option(help="A bundled robot name or a URDF path.")] = None,
    mobile_base: MobileBaseOpt = False,
    ee_frame: EeFrameOpt = None,
    footsteps: Annotated[
        OptionalText,
        typer.Option(
            help="The footstep set for all three footsteps: joint [deg], translation [mm], "
            "rotation [deg] (default 1 5 10)."
        ),
    ] = None,
    tasks: Annotated[
        OptionalText, typer.Option(help="Task names or paper task numbers (default all).")
    ] = None,
    cases: Annotated[
        OptionalText, typer.Option(help=f"Breakdown cases (default {' '.join(PAPER_CASES)}).")
    ] = None,
    epsilon: Annotated[
        float | None,
        typer.Option(
            help=f"Stop a solve when f_Obj < epsilon [mm] (default {DEFAULTS.epsilon:g})."
        ),
    ] = None,
    max_iterations: Annotated[
        int | None,
        typer.Option(help=f"Iteration cap per solve (default {DEFAULTS.max_iterations})."),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(help="Local worker processes, at most the machine's cores (default: all)."),
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option(help="Run on a Dask scheduler at this address instead.")
    ] = None,
    resume: Annotated[bool, typer.Option(help="Skip cells already in OUT/results.csv.")] = False,
    keep_within: Annotated[
        float,
        typer.Option(
            help="Keep footstep classes within this fraction of the best count "
            "[fraction, 0 <= f < 1]."
        ),
    ] = 0.1,
) -> None:
    """Run every footstep combination on every task and case; print Tables 3-6 and the choice."""
    from mmagents.study.outputs import write_outputs

    given = dict(locals())
    study_config = _checked_study(given)
    results = _run_with_a_bar(study_config, out, workers, scheduler, resume)
    outputs = write_outputs(results, study_config.cases, out, keep_within)
    typer.echo(outputs.text)
    typer.echo(f"wrote {out / 'results.csv'}, {out / 'tables.md'} and the figures in {out}/")


def _checked_study(given: dict[str, Any]) -> StudyConfig:
    """The study the options describe, every option and task checked, and --out made.

    Raises:
        InvalidInput: naming the option at fault, before any file is written.
    """
    from mmagents.batches.executor import usable_cores
    from mmagents.study import load_config
    from mmagents.study.grid import check_tasks
    from mmagents.study.runner import check_scheduler

    out, workers, scheduler = given["out"], given["workers"], given["scheduler"]
    cores = usable_cores()
    if workers is not None and not 1 <= workers <= cores:
        raise InvalidInput("--workers", workers, f"a whole number from 1 to {cores} (the cores)")
    if not 0 <= given["keep_within"] < 1:
        raise InvalidInput("--keep-within", given["keep_within"], "a fraction in [0, 1)")
    if scheduler is not None:
        try:
            check_scheduler(scheduler)
        except InvalidInput as error:
            raise InvalidInput("--scheduler", scheduler, error.expected) from None
    why = unwritable_folder(out)
    if why:
        raise InvalidInput("--out", str(out), why)
    fields = ("robot", "mobile_base", "ee_frame", "footsteps", "tasks", "cases")
    request = StudyRequest(**{name: given[name] for name in (*fields, "epsilon", "max_iterations")})
    config = given["config"]
    study_config = request.config(load_config(config) if config is not None else None)
    check_apart(
        {f"--out's {name}": out / name for name in OUTPUTS},
        {
            "--config": config,
            "robot's URDF": robot_file(study_config.robot.robot),
            "the study's scene": study_config.scene_file,
        },
    )
    check_tasks(study_config, study_config.robot.load())  # before any file is written
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidInput(
            "--out", str(out), f"a folder that can be made ({exc.strerror})"
        ) from None
    return study_config


def _run_with_a_bar(
    study_config: StudyConfig, out: Path, workers: int | None, scheduler: str | None, resume: bool
) -> list[CellResult]:
    """Run the study's cells into OUT/results.csv, a progress bar showing the rate."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from mmagents.study import run_study

    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[rate]}"),
        TimeRemainingColumn(),
    )
    with Progress(*columns) as bar:
        task_id = bar.add_task("study", total=len(study_config.cells()), rate="")
        return run_study(
            study_config,
            out / "results.csv",
            workers=workers,
            scheduler=scheduler,
            resume=resume,
            progress=_RateBar(bar, task_id),
        )


class _RateBar:
    """Progress callback: cells done, and the rate [cells/s] since this run started."""

    def __init__(self, bar: Progress, task_id: TaskID) -> None:
        self.bar, self.task_id = bar, task_id
        self.start: float | None = None
        self.first = 0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if self.start is None:
            self.start, self.first = now, done
        elapsed = now - self.start
        rate = (
            f"{(done - self.first) / elapsed:.1f} cells/s"
            if elapsed > 0 and done > self.first
            else ""
        )
        self.bar.update(self.task_id, completed=done, total=total, rate=rate)
