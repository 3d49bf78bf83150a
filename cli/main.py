"""``mmagents``: the command line's entry point."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, TextIO

import typer

from mmagents.foundation.children import stop_on_signals
from mmagents.foundation.files import check_apart
from mmagents.solving.trace import (
    MAX_PNG_MESSAGES,
    check_drawable,
    mermaid,
    read_trace,
    sequence_png,
)

from . import agents, inspect, solve_target, study, track, view, web  # noqa: F401  (they register commands)
from .app import app, check_output_file, normalize_argv, reports_errors


@app.command("trace-diagram")
@reports_errors
def trace_diagram(
    trace: Annotated[Path, typer.Argument(help="A trace written by solve-target --trace.")],
    rounds: Annotated[int, typer.Option(help="Draw the first N rounds; 0 draws all.")] = 2,
    png: Annotated[
        Path | None,
        typer.Option(
            help=f"Also draw the rounds as a PNG picture (at most {MAX_PNG_MESSAGES} messages)."
        ),
    ] = None,
) -> None:
    """Print a recorded trace as a Mermaid sequence diagram (the paper's Figure 4)."""
    from mmagents.foundation.errors import InvalidInput

    if rounds < 0:
        raise InvalidInput("--rounds", rounds, "a whole number >= 0 (0 draws all)")
    check_output_file("--png", png)
    check_apart({"--png": png}, {"trace file": trace})
    records, total = read_trace(trace, rounds or None)
    drawn = rounds or max((r["round"] for r in records), default=1)
    if png is not None:
        try:
            check_drawable(records, drawn)
        except InvalidInput as error:
            raise InvalidInput("--rounds", rounds, error.expected) from None
    typer.echo(mermaid(records, rounds or None, total), nl=False)
    if png is not None:
        sequence_png(records, png, max_rounds=drawn)


def run(argv: Sequence[str]) -> int:
    """Run the command line on ``argv``; return the exit code.

    Usage errors (an unknown option, a value of the wrong type) come out as one line on
    stderr with exit code 2, like the project's own errors.
    """
    args = normalize_argv(list(argv))
    if not args:
        args = ["--help"]
    warnings.showwarning = _one_line_warning
    try:
        result = app(args=args, prog_name="mmagents", standalone_mode=False)
    except typer.TyperException as exc:  # a usage error: unknown option, bad value type
        message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        typer.echo(f"error: {' '.join(message.split())}", err=True)
        return int(getattr(exc, "exit_code", 2))
    except typer.Abort:
        typer.echo("error: aborted", err=True)
        return 1
    return result if isinstance(result, int) else 0


def _one_line_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Show a warning as one line on stderr: ``warning: ...``."""
    typer.echo(f"warning: {' '.join(str(message).split())}", err=True)


def main() -> None:
    """Entry point of the ``mmagents`` console script.

    SIGTERM and SIGHUP stop a command as Ctrl-C does: what it started stops with it
    (:func:`mmagents.foundation.children.stop_on_signals`).
    """
    stop_on_signals()
    sys.exit(run(sys.argv[1:]))


__all__ = ["app", "main", "run"]
