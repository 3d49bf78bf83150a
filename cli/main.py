"""``mmagents``: the command line's entry point."""

from __future__ import annotations

import importlib
import sys
import warnings
from collections.abc import Sequence
from typing import TextIO

import typer

from mmagents.foundation.children import stop_on_signals

from .app import app as _commands  # commands registered as they are needed (register)
from .app import normalize_argv

#: Each command, and the module of this package whose import registers it (imported all,
#: in this order, they register the commands in the order ``mmagents --help`` lists).
COMMAND_MODULES: dict[str, str] = {
    "agents": "agents",
    "inspect": "inspect",
    "check-tasks": "inspect",
    "solve-target": "solve_target",
    "study": "study",
    "track": "track",
    "view": "view",
    "app": "web",
    "trace-diagram": "trace",
}


def register(args: Sequence[str]) -> None:
    """Register the commands ``args`` can run: the one it names, else every one.

    A command's module is imported only when that command runs, or when all are listed
    (``--help``, no command, a misspelt one): a solve does not pay for the imports of the
    app, the study or the XMPP agents.
    """
    named = next((arg for arg in args if not arg.startswith("-")), None)
    wanted = [COMMAND_MODULES[named]] if named in COMMAND_MODULES else COMMAND_MODULES.values()
    for module in dict.fromkeys(wanted):
        importlib.import_module(f".{module}", __package__)


def run(argv: Sequence[str]) -> int:
    """Run the command line on ``argv``; return the exit code.

    Usage errors (an unknown option, a value of the wrong type) come out as one line on
    stderr with exit code 2, like the project's own errors.
    """
    args = normalize_argv(list(argv))
    if not args:
        args = ["--help"]
    register(args)
    warnings.showwarning = _one_line_warning
    try:
        result = _commands(args=args, prog_name="mmagents", standalone_mode=False)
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


def __getattr__(name: str) -> typer.Typer:
    """``app``: the Typer application with every command registered (docs, tests, embedders)."""
    if name == "app":
        register(())
        return _commands
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["COMMAND_MODULES", "main", "register", "run"]
