"""A progress line for long solves: iterations and f_Obj, on stderr, only on a terminal."""

from __future__ import annotations

import sys
import time
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:  # rich is imported only once a line is drawn: most solves draw none
    from rich.console import Console
    from rich.progress import Progress, TaskID

#: A solve shows progress once it has run this long [s].
DELAY_S = 1.0
#: The line is redrawn at most this often [s].
REFRESH_S = 0.1


class SolveProgress:
    """The ``progress`` callback of :func:`mmagents.solve`: a rich line after ``delay_s``.

    Nothing is drawn before ``delay_s`` has passed, so short solves print nothing; a
    console that is not a terminal (a pipe, a file) never gets anything.

    Args:
        console: where to draw; default stderr.
        delay_s: how long a solve runs before the line appears [s].
    """

    def __init__(self, console: Console | None = None, delay_s: float = DELAY_S) -> None:
        self.console = console
        self.delay_s = delay_s
        self._started = time.monotonic()
        self._drawn = 0.0
        self._bar: Progress | None = None
        self._task: TaskID | None = None

    def __call__(self, iterations: int, f_obj_mm: float) -> None:
        """Show ``iterations`` and ``f_obj_mm`` [mm], once the delay has passed."""
        now = time.monotonic()
        if now - self._started < self.delay_s or now - self._drawn < REFRESH_S:
            return
        self._drawn = now
        if self._bar is None:
            from rich.console import Console
            from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

            self._bar = Progress(
                SpinnerColumn(),
                TextColumn(
                    "solving: {task.fields[iterations]} iterations, f_Obj {task.fields[f_obj]}"
                ),
                TimeElapsedColumn(),
                console=self.console or Console(stderr=True),
                transient=True,
            )
            self._bar.start()
            self._task = self._bar.add_task("solve", total=None, iterations=0, f_obj="")
        assert self._task is not None
        self._bar.update(self._task, iterations=iterations, f_obj=f"{f_obj_mm:.4f} mm")

    def __enter__(self) -> SolveProgress:
        return self

    def __exit__(self, *_exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()


def on_terminal(stream: IO[str] | None = None) -> bool:
    """Whether ``stream`` (default stderr) is a terminal a progress line can be drawn on."""
    stream = sys.stderr if stream is None else stream
    return bool(getattr(stream, "isatty", lambda: False)())
