"""The Typer application and what its commands share: error reporting, list parsing, options."""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, ParamSpec, TypeVar

import typer

from mmagents.foundation.errors import AmbiguousFrame, InvalidInput, MMAgentsError, printable, shown
from mmagents.foundation.files import unwritable

#: Exit codes of every command.
EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_UNREACHABLE = 0, 1, 2, 3
EXIT_CODES = (
    "Exit codes: 0 the command ran (for solve-target: reached, no improving move, "
    "iteration limit or stalled); 2 bad input (one line on stderr); 3 target unreachable; "
    "1 an internal error."
)

app = typer.Typer(
    add_completion=False,
    pretty_exceptions_enable=False,
    no_args_is_help=True,
    # Plain help text: rich markup would eat the units in brackets ("[mm]", "[deg]").
    rich_markup_mode=None,
    help="Multi-agent kinematic control of mobile manipulators (Messous et al., ICINCO 2014).",
    epilog=EXIT_CODES,
)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version as package_version

        typer.echo(f"mmagents {package_version('mmagents')}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Multi-agent kinematic control of mobile manipulators (Messous et al., ICINCO 2014)."""


P = ParamSpec("P")
R = TypeVar("R")

#: Options that take several values (``--config 0 60 0 0 32 0``); see :func:`normalize_argv`.
LIST_OPTIONS = (
    "--target",
    "--rpy",
    "--quat",
    "--config",
    "--base",
    "--footsteps",
    "--broken",
    "--tasks",
    "--cases",
)


#: The option of each field an error may name, where it is not ``--field``.
OPTION_OF = {
    "configuration": "--config",
    "workers": "--processes",
    "idle_cancel_s": "--idle-cancel",
}


def option_of(field: str) -> str:
    """The command-line option of a field path: ``footsteps.joint`` -> ``--footsteps``."""
    if field.startswith("--"):  # a command's own option, named as such
        return field
    root = field.split(".")[0].split("[")[0]
    return OPTION_OF.get(root, "--" + root.replace("_", "-"))


def error_line(error: MMAgentsError) -> str:
    """The error in the CLI's words, on one line: the field named by its option.

    An :class:`InvalidInput` about a field as a whole (``invalid target: ...``) names the
    option (``invalid --target: ...``); an ambiguous frame asks for ``--ee-frame``.
    """
    if isinstance(error, InvalidInput) and error.field and error.what == error.field:
        text = f"invalid {option_of(error.field)}: {shown(error.value)}; expected {error.expected}"
    else:
        text = str(error)
        if isinstance(error, AmbiguousFrame):
            text += " with --ee-frame"
    return printable(" ".join(text.split()))  # a name's control characters escaped


def reports_errors(command: Callable[P, R]) -> Callable[P, R]:
    """Turn an MMAgentsError into one line on stderr and exit code 2, never a traceback."""

    @functools.wraps(command)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return command(*args, **kwargs)
        except MMAgentsError as exc:
            typer.echo(f"error: {error_line(exc)}", err=True)
            raise typer.Exit(code=EXIT_BAD_INPUT) from None

    return wrapper


def check_output_file(option: str, path: Path | None) -> None:
    """Check, before any work, that ``path`` can be written as a file (:func:`unwritable`).

    Raises:
        InvalidInput: ``path`` is a folder, or its folder does not exist or is not writable.
    """
    if path is None:
        return
    why = unwritable(path)
    if why:
        raise InvalidInput(option, str(path), why)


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


RobotArg = Annotated[
    str, typer.Argument(help="A bundled robot name (e.g. robuter_ulm) or a URDF path.")
]
RobotOpt = Annotated[str, typer.Option(help="A bundled robot name or a URDF path.")]
MobileBaseOpt = Annotated[
    bool, typer.Option("--mobile-base", help="Put a planar base under a fixed-base robot.")
]
EeFrameOpt = Annotated[
    str | None,
    typer.Option(
        "--ee-frame",
        help="End-effector frame (default: the arm's tool-like frame, e.g. tool0, *_tcp).",
    ),
]
BaseOpt = Annotated[str | None, typer.Option(help="X [mm] Y [mm] THETA [deg].")]
ConfigOpt = Annotated[
    str | None,
    typer.Option(
        "--config",
        "--configuration",
        help="Q1 ... Qn [deg] ([mm] for prismatic joints): every actuated joint, or the "
        "effector chain's alone (default: zero, mid-limit where zero is outside).",
    ),
]
MarginOpt = Annotated[float, typer.Option(help="With --scene: the least clearance to keep [mm].")]
