"""``mmagents``: the command line's entry point."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from mmagents.trace import mermaid, read_jsonl

from . import inspect, solve_target, study, view  # noqa: F401  (they register their commands)
from .app import app, normalize_argv, reports_errors


@app.command("trace-diagram")
@reports_errors
def trace_diagram(
    trace: Annotated[Path, typer.Argument(help="A trace written by solve-target --trace.")],
    rounds: Annotated[int, typer.Option(help="Draw the first N rounds; 0 draws all.")] = 2,
) -> None:
    """Print a recorded trace as a Mermaid sequence diagram (the paper's Figure 4)."""
    from mmagents.errors import InvalidInput

    try:
        records = read_jsonl(trace)
    except (OSError, ValueError) as exc:
        raise InvalidInput("trace file", str(trace), f"a JSON-lines trace ({exc})") from None
    typer.echo(mermaid(records, rounds or None), nl=False)


def main() -> None:
    """Entry point of the ``mmagents`` console script."""
    app(args=normalize_argv(sys.argv[1:]), prog_name="mmagents")


__all__ = ["app", "main"]
