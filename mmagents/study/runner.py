"""Running a study's cells on local processes or a Dask cluster, into one tidy CSV file."""

from __future__ import annotations

import csv
import io
import re
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.footsteps import Footsteps
from mmagents.batches.executor import run_each, usable_cores, worker_robot, worker_solver
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import atomic_write, open_bounded
from mmagents.study.grid import Cell, StudyConfig, check_tasks


@dataclass(frozen=True)
class CellResult(Cell):
    """One row of the results file: the cell, and how its solve ended."""

    status: str
    f_obj_init_mm: float
    f_obj_mm: float
    iterations: int
    wall_time_s: float
    #: With a scene, the least clearance over the path [mm]; None without.
    min_distance_mm: float | None = None


COLUMNS = tuple(CellResult.__dataclass_fields__)
#: The columns of a results file written before scenes (read as without one).
_BEFORE_SCENES = COLUMNS[:-1]


def run_cell(config: StudyConfig, cell: Cell) -> CellResult:
    """Solve one cell, on this worker's Solver for its footsteps and breakdown case."""
    robot = worker_robot(config.robot)
    breakdown = Breakdown.parse(robot, config.breakdowns[cell.case])
    solver = worker_solver(config.robot, Footsteps.of(cell.combination), breakdown)
    solution = solver.solve(config.problem(robot, config.task(cell.task)))
    return CellResult(
        *cell.key,
        status=solution.status.value,
        f_obj_init_mm=solution.f_obj_init_mm,
        f_obj_mm=solution.f_obj_mm,
        iterations=solution.iterations,
        wall_time_s=solution.wall_time_s,
        min_distance_mm=solution.min_distance_mm,
    )


def write_results(path: str | Path, results: Iterable[CellResult]) -> None:
    """Write results as CSV, atomically: a reader sees the old file or the new, never half."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=COLUMNS)
        writer.writeheader()
        for result in results:
            writer.writerow(
                {
                    k: repr(v) if isinstance(v, float) else "" if v is None else v
                    for k, v in asdict(result).items()
                }
            )


#: The most a results file may hold [bytes]: ~150 bytes a cell, MAX_CELLS cells, and room.
MAX_RESULTS_BYTES = 100_000_000


def read_results(path: str | Path) -> list[CellResult]:
    """Read a results file written by :func:`write_results` (at most ``MAX_RESULTS_BYTES``, 100 MB).

    Raises:
        InvalidInput: the file is not a regular file within its bound (a link to
            ``/dev/zero`` is never read), or not a results file of this layout.
    """
    try:
        with (
            open_bounded(path, MAX_RESULTS_BYTES) as raw,
            io.TextIOWrapper(raw, encoding="utf-8", newline="") as stream,
        ):
            reader = csv.DictReader(stream)
            if tuple(reader.fieldnames or ()) not in (COLUMNS, _BEFORE_SCENES):
                raise InvalidInput(
                    "results file",
                    str(path),
                    f"a CSV with columns {', '.join(COLUMNS)}",
                    field="resume",
                )
            return [_row(r) for r in reader]
    except OSError as exc:
        why = exc.strerror or exc
        raise InvalidInput(
            "results file",
            str(path),
            f"a regular file of at most {MAX_RESULTS_BYTES} bytes ({why})",
            field="resume",
        ) from None
    except (ValueError, KeyError, TypeError, csv.Error) as exc:
        why = f"a readable results CSV ({exc})"
        raise InvalidInput("results file", str(path), why, field="resume") from None


def _row(record: dict[str, str]) -> CellResult:
    return CellResult(
        joint=float(record["joint"]),
        translation=float(record["translation"]),
        rotation=float(record["rotation"]),
        task=record["task"],
        case=record["case"],
        status=record["status"],
        f_obj_init_mm=float(record["f_obj_init_mm"]),
        f_obj_mm=float(record["f_obj_mm"]),
        iterations=int(record["iterations"]),
        wall_time_s=float(record["wall_time_s"]),
        min_distance_mm=float(record["min_distance_mm"]) if record.get("min_distance_mm") else None,
    )


Progress = Callable[[int, int], None]


def run_study(
    config: StudyConfig,
    results_path: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Progress | None = None,
    snapshot_s: float = 2.0,
    start_method: str | None = None,
) -> list[CellResult]:
    """Run every cell of ``config`` and write the results file.

    Args:
        config: the study.
        results_path: the CSV file; rewritten atomically every ``snapshot_s`` seconds and at
            the end, so an interrupted run leaves the cells finished so far.
        workers: local processes; default all cores. Ignored with ``scheduler``.
        scheduler: a Dask distributed scheduler address (``tcp://host:8786``); needs
            ``pip install 'mmagents[dask]'``.
        resume: skip the cells already in ``results_path``.
        progress: called with (cells done, cells in all) as cells finish.
        snapshot_s: how often the results file is rewritten while running [s].
        start_method: how local worker processes start ("fork", "spawn", "forkserver");
            default the platform's. A threaded caller (the app) should use "spawn".

    Returns:
        Every cell's result, in the config's cell order.
    """
    if scheduler is not None:
        check_scheduler(scheduler)
    check_tasks(config, config.robot.load())
    cells = config.cells()
    done: dict[tuple[float, float, float, str, str], CellResult] = {}
    if resume and Path(results_path).exists():
        wanted = {c.key for c in cells}
        done = {r.key: r for r in read_results(results_path) if r.key in wanted}
    todo = [c for c in cells if c.key not in done]
    order = {c.key: i for i, c in enumerate(cells)}

    def snapshot() -> None:
        write_results(results_path, sorted(done.values(), key=lambda r: order[r.key]))

    if progress:
        progress(len(done), len(cells))
    last = time.monotonic()
    try:
        for result in _execute(config, todo, workers, scheduler, start_method):
            done[result.key] = result
            if progress:
                progress(len(done), len(cells))
            if time.monotonic() - last > snapshot_s:
                snapshot()
                last = time.monotonic()
    finally:
        snapshot()
    return [done[c.key] for c in cells]


#: A Dask scheduler's address: [PROTOCOL://]HOST:PORT (an IPv6 host in brackets).
_SCHEDULER = re.compile(
    r"(?:(?:tcp|tls|ucx|ws|wss)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9.-]*):(\d{1,5})"
)


def check_scheduler(address: str) -> None:
    """Refuse what is not a Dask scheduler's address, before a study starts.

    Raises:
        InvalidInput: not ``[tcp://]HOST:PORT`` (tls, ucx, ws and wss too), the port 1-65535.
    """
    found = _SCHEDULER.fullmatch(address) if isinstance(address, str) else None
    if found is None or not 0 < int(found.group(1)) < 65536:
        raise InvalidInput(
            "scheduler",
            address,
            "a Dask scheduler's address, [tcp://]HOST:PORT (e.g. tcp://127.0.0.1:8786)",
        )


def _execute(
    config: StudyConfig,
    cells: list[Cell],
    workers: int | None,
    scheduler: str | None,
    start_method: str | None = None,
) -> Iterator[CellResult]:
    jobs = [(config, cell) for cell in cells]
    processes = workers or usable_cores()
    for _, result in run_each(
        _run_job, jobs, processes=processes, scheduler=scheduler, start_method=start_method
    ):
        yield result


def _run_job(job: tuple[StudyConfig, Cell]) -> CellResult:
    return run_cell(*job)
