"""Writing output files: never half of one, never over what the path names.

A regular file (or a new one) is written atomically: a temporary file beside it replaces it
in one step, so a reader sees the old file or the new one. A symbolic link is followed, and
its target written the same way in the target's folder (the link stays a link). A FIFO, a
character device (``/dev/stdout``, ``/dev/null``) or ``-`` (standard output) is written
directly: renaming a file over one would replace it. A failed write (a full device, a
read-only place) raises :class:`~mmagents.errors.OutputError`, the path as it was.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from mmagents.errors import OutputError

#: The path that names standard output.
STDOUT = "-"


@contextmanager
def atomic_write(path: str | Path, mode: str = "w", **open_args: Any) -> Iterator[IO[Any]]:
    """Open ``path`` for writing as this module says; on an exception nothing is replaced.

    Args:
        path: the file to write, or ``-`` for standard output.
        mode: "w" (text, UTF-8 unless ``encoding`` is given) or "wb".
        open_args: passed to :func:`open` (e.g. ``newline=""`` for CSV).

    Raises:
        OutputError: the path cannot be written (a folder, a full device, no permission).
    """
    if "b" not in mode:
        open_args.setdefault("encoding", "utf-8")
    if str(path) == STDOUT:
        with _stdout(mode) as stream:
            yield stream
        return
    target = Path(os.path.realpath(path))  # a link's target: the link stays a link
    try:
        kind = target.stat().st_mode
    except FileNotFoundError:
        kind = stat.S_IFREG
    except OSError as exc:
        raise OutputError(str(path), exc.strerror or str(exc)) from None
    if stat.S_ISDIR(kind):
        raise OutputError(str(path), "it is a folder")
    if not stat.S_ISREG(kind):  # a FIFO or a device: written where it is
        with _direct(str(path), target, mode, open_args) as stream:
            yield stream
        return
    with _replacing(str(path), target, mode, open_args) as stream:
        yield stream


@contextmanager
def _replacing(shown: str, target: Path, mode: str, open_args: Any) -> Iterator[IO[Any]]:
    """A temporary file beside ``target`` that replaces it on success."""
    try:
        handle, temporary = tempfile.mkstemp(
            dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"
        )
    except OSError as exc:
        raise OutputError(shown, exc.strerror or str(exc)) from None
    try:
        try:
            with os.fdopen(handle, mode, **open_args) as stream:
                yield stream
            os.chmod(temporary, 0o644)
            os.replace(temporary, target)
        except OSError as exc:
            raise OutputError(shown, exc.strerror or str(exc)) from None
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


@contextmanager
def _direct(shown: str, target: Path, mode: str, open_args: Any) -> Iterator[IO[Any]]:
    """``target`` opened as it is (a FIFO or a device); a failed write is an OutputError."""
    try:
        with open(target, mode, **open_args) as stream:
            yield stream
    except OSError as exc:
        raise OutputError(shown, exc.strerror or str(exc)) from None


@contextmanager
def _stdout(mode: str) -> Iterator[IO[Any]]:
    stream: IO[Any] = sys.stdout.buffer if "b" in mode else sys.stdout
    try:
        yield stream
        stream.flush()
    except OSError as exc:
        raise OutputError(STDOUT, exc.strerror or str(exc)) from None


def unwritable(path: str | Path) -> str:
    """Why ``path`` cannot be written as an output file, or "" when it can (checked early).

    A link is judged by its target; a FIFO or a device, and ``-``, by nothing more.
    """
    if str(path) == STDOUT:
        return ""
    try:
        target = Path(os.path.realpath(path))
        if target.exists():
            kind = target.stat().st_mode
            if stat.S_ISDIR(kind):
                return "a file name, not a folder"
            if not stat.S_ISREG(kind):
                return ""
        folder = target.parent
        if not folder.is_dir():
            return f"a file in an existing folder (there is no folder {folder})"
    except OSError as exc:  # a name too long, a loop of links
        return f"a path that can be written ({exc.strerror or exc})"
    if not os.access(folder, os.W_OK):
        return f"a file in a writable folder ({folder} is not)"
    return ""
