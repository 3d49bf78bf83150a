"""The Typer application and what every command shares: error reporting and list parsing."""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Annotated, ParamSpec, TypeVar

import typer

from mmagents.errors import InvalidInput, MMAgentsError

app = typer.Typer(
    add_completion=False,
    pretty_exceptions_enable=False,
    no_args_is_help=True,
    help="Multi-agent kinematic control of mobile manipulators (Messous et al., ICINCO 2014).",
)

P = ParamSpec("P")
R = TypeVar("R")

#: Options that take several values (``--config 0 60 0 0 32 0``); see :func:`normalize_argv`.
LIST_OPTIONS = ("--target", "--config", "--base", "--footsteps", "--broken", "--tasks", "--cases")


def reports_errors(command: Callable[P, R]) -> Callable[P, R]:
    """Turn an MMAgentsError into one line on stderr and exit code 2, never a traceback."""

    @functools.wraps(command)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return command(*args, **kwargs)
        except MMAgentsError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=2) from None

    return wrapper


def normalize_argv(argv: Sequence[str]) -> list[str]:
    """Join the values after a list option into one comma-separated argument.

    ``--config 0 60 0 0 32 0`` becomes ``--config 0,60,0,0,32,0``: the values run up to the
    next token that starts with ``--``, so negative numbers are values.
    """
    result: list[str] = []
    index = 0
    while index < len(argv):
        token = argv[index]
        result.append(token)
        index += 1
        if token in LIST_OPTIONS:
            values = []
            while index < len(argv) and not argv[index].startswith("--"):
                values.append(argv[index])
                index += 1
            result.append(",".join(values))
    return result


def parse_numbers(
    option: str, text: str | None, count: int | None, unit: str
) -> list[float] | None:
    """Parse a list option's comma-separated values; None when the option was not given.

    Raises:
        InvalidInput: a value is not a number, or there are not ``count`` of them.
    """
    if text is None:
        return None
    parts = [p for p in text.replace(",", " ").split() if p]
    expected = f"{count} numbers {unit}" if count else f"numbers {unit}"
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InvalidInput(option, text, expected) from None
    if not values or (count is not None and len(values) != count):
        raise InvalidInput(option, text, expected)
    return values


def parse_names(text: str | None) -> list[str]:
    """Split a comma-separated list of names; empty when not given."""
    return [p for p in (text or "").replace(",", " ").split() if p]


RobotArg = Annotated[
    str, typer.Argument(help="A bundled robot name (e.g. robuter_ulm) or a URDF path.")
]
MobileBaseOpt = Annotated[
    bool, typer.Option("--mobile-base", help="Put a planar base under a fixed-base robot.")
]
EeFrameOpt = Annotated[
    str | None, typer.Option("--ee-frame", help="End-effector frame (default: the chain's tip).")
]
