"""``mmagents trace-diagram``: a recorded trace drawn as the paper's Figure 4."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mmagents.foundation.files import check_apart
from mmagents.solving.trace import (
    MAX_PNG_MESSAGES,
    check_drawable,
    mermaid,
    read_trace,
    sequence_png,
)

from .app import app, check_output_file, reports_errors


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
