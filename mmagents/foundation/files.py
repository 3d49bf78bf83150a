"""Reading input files within bounds, and writing output files: never half of one.

Reading: every file the project reads (a URDF, an SRDF, a scene, a trace, a study file, a
results file, a password file) goes through :func:`read_bounded`: it must be a regular file
(a link to one is followed) of at most a stated number of bytes, checked before it is
opened, and read no further than that bound even when it grows meanwhile. A device
(``/dev/zero``), a FIFO or a folder is never opened.

Writing: a regular file (or a new one) is written atomically: a temporary file beside it
replaces it in one step, so a reader sees the old file or the new one. A file that existed
keeps its permissions; a new one gets those the umask allows (as ``open`` would give it). A
symbolic link is followed, and its target written the same way in the target's folder (the
link stays a link). A FIFO, a character device (``/dev/stdout``, ``/dev/null``) or ``-``
(standard output) is written directly: renaming a file over one would replace it. A failed
write (a full device, a read-only place) raises
:class:`~mmagents.foundation.errors.OutputError`, the
path as it was. :func:`check_apart` refuses, before any work, an output that is one of the
command's inputs or another of its outputs.
"""

from __future__ import annotations

import errno
import io
import os
import stat
import sys
import tempfile
import tomllib
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from mmagents.foundation.errors import InvalidInput, OutputError

#: The path that names standard output.
STDOUT = "-"

#: The most a password file may hold [bytes]: its first line is the password.
MAX_PASSWORD_BYTES = 65_536

#: What each kind of file that is not a regular one is called in an error.
_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISSOCK, "a socket"),
)


class Unreadable(OSError):
    """An input file that is not read: missing, not a regular file, or over its bound.

    An :class:`OSError` (its ``strerror`` the reason in words), so that code which reports
    a file it cannot open reports this the same way.
    """


def _kind(mode: int) -> str:
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a regular file"


@contextmanager
def open_bounded(path: str | Path, limit: int) -> Iterator[IO[bytes]]:
    """``path`` opened to read bytes: a regular file (or a link to one) of at most ``limit``.

    The file is checked before it is opened (a device, a FIFO, a folder never is); reading
    it past ``limit`` bytes (a file that grows meanwhile) raises :class:`Unreadable`.

    Raises:
        Unreadable: there is no such file, it is not a regular file, or it has more than
            ``limit`` bytes (``strerror`` says which).
        OSError: it cannot be opened or read (no permission, a name too long).
    """
    try:
        before = os.stat(path)
    except FileNotFoundError:
        raise Unreadable(errno.ENOENT, "no such file") from None
    if not stat.S_ISREG(before.st_mode):
        raise Unreadable(errno.EINVAL, f"it is {_kind(before.st_mode)}, not a regular file")
    if before.st_size > limit:
        raise Unreadable(
            errno.EFBIG, f"it has {before.st_size} bytes, more than the {limit} allowed"
        )
    # O_NONBLOCK: were the path swapped for a FIFO since, opening it does not wait.
    handle = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    with os.fdopen(handle, "rb", buffering=0) as raw:
        now = os.fstat(raw.fileno())
        if not stat.S_ISREG(now.st_mode):
            raise Unreadable(errno.EINVAL, f"it is {_kind(now.st_mode)}, not a regular file")
        with io.BufferedReader(_Capped(raw, limit)) as stream:
            yield stream


class _Capped(io.RawIOBase):
    """A raw stream that refuses to read past ``limit`` bytes."""

    def __init__(self, raw: IO[bytes], limit: int) -> None:
        super().__init__()
        self._raw, self._limit, self._read = raw, limit, 0

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: Any) -> int:
        with memoryview(buffer) as view:
            # One byte past the limit at most: enough to know the file has more.
            allowed = min(len(view), self._limit + 1 - self._read)
            if allowed <= 0:
                count = 0
            else:
                count = self._raw.readinto(view[:allowed])  # type: ignore[attr-defined]
        self._read += count or 0
        if self._read > self._limit:
            raise Unreadable(errno.EFBIG, f"it has more than the {self._limit} bytes allowed")
        return count or 0

    def close(self) -> None:  # the raw file is closed by its owner
        super().close()


def read_bounded(path: str | Path, limit: int) -> bytes:
    """The bytes of ``path``, read as :func:`open_bounded` opens it.

    Raises:
        Unreadable, OSError: as :func:`open_bounded`.
    """
    with open_bounded(path, limit) as stream:
        return stream.read()


def read_text_bounded(path: str | Path, limit: int) -> str:
    """The text of ``path`` (UTF-8), read as :func:`read_bounded` reads it.

    Raises:
        Unreadable, OSError: as :func:`read_bounded`.
        UnicodeDecodeError: the file is not UTF-8 text.
    """
    return read_bounded(path, limit).decode("utf-8")


def read_input(
    path: str | Path, what: str, limit: int, *, kind: str = "", field: str | None = None
) -> str:
    """The text of an input file, or one error naming it, the bound and the reason.

    Args:
        path: the file.
        what: what the file is, in words (``"trace file"``, ``"--password-file"``).
        limit: the most bytes it may have.
        kind: its format in words (``"TOML"``), for the error: "a regular TOML file".
        field: the input field at fault (default ``what``).

    Raises:
        InvalidInput: the file is missing, not a regular file, over ``limit`` bytes,
            unreadable, or not UTF-8 text.
    """
    regular = f"a regular {kind} file" if kind else "a regular file"
    try:
        return read_text_bounded(path, limit)
    except OSError as exc:
        why = exc.strerror or str(exc)
        raise InvalidInput(
            what, str(path), f"{regular} of at most {limit} bytes ({why})", field
        ) from None
    except UnicodeDecodeError as exc:
        raise InvalidInput(
            what, str(path), f"UTF-8 text (its byte at offset {exc.start} is not)", field
        ) from None


def parse_toml(text: str, what: str, value: object, field: str | None = None) -> dict[str, Any]:
    """The table a TOML text holds, or one error naming ``what`` and ``value``.

    Raises:
        InvalidInput: the text is not TOML, or is nested too deep to parse (thousands of
            arrays in arrays: Python's TOML parser recurses).
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInput(what, value, f"valid TOML ({exc})", field) from None
    except RecursionError:
        raise InvalidInput(
            what, value, "TOML nested less deep (arrays or tables within hundreds of others)", field
        ) from None


def read_toml(path: str | Path, what: str, limit: int, field: str | None = None) -> dict[str, Any]:
    """The table of a TOML file read as :func:`read_input` reads it.

    Raises:
        InvalidInput: as :func:`read_input` and :func:`parse_toml`.
    """
    text = read_input(path, what, limit, kind="TOML", field=field)
    return parse_toml(text, what, str(path), field)


def read_password(path: str | Path, option: str = "--password-file") -> str:
    """The first line of a password file, stripped.

    Raises:
        InvalidInput: naming ``option``: the file is not a regular text file of at most
            :data:`MAX_PASSWORD_BYTES`, or its first line is empty or holds a control
            character (a binary file).
    """
    text = read_input(path, option, MAX_PASSWORD_BYTES)
    lines = text.splitlines()
    first = lines[0].strip() if lines else ""
    if not first:
        raise InvalidInput(option, str(path), "a file whose first line is the password")
    if not first.isprintable():
        raise InvalidInput(
            option,
            str(path),
            "a text file whose first line is the password (no control characters)",
        )
    return first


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
    try:  # the path itself: /dev/stdout on a pipe is a link to no path ('pipe:[N]')
        kind = os.stat(path).st_mode
    except FileNotFoundError:  # a new file, or a link that leads nowhere yet
        kind = stat.S_IFREG
    except OSError as exc:
        raise OutputError(str(path), exc.strerror or str(exc)) from None
    if stat.S_ISDIR(kind):
        raise OutputError(str(path), "it is a folder")
    if not stat.S_ISREG(kind):  # a FIFO or a device: written where it is
        with _direct(str(path), Path(path), mode, open_args) as stream:
            yield stream
        return
    target = Path(os.path.realpath(path))  # a link's target: the link stays a link
    with _replacing(str(path), target, mode, open_args) as stream:
        yield stream


@contextmanager
def _replacing(shown: str, target: Path, mode: str, open_args: Any) -> Iterator[IO[Any]]:
    """A temporary file beside ``target`` that replaces it on success."""
    try:
        permissions = _permissions(target)
        handle, temporary = tempfile.mkstemp(
            dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"
        )
    except OSError as exc:
        raise OutputError(shown, exc.strerror or str(exc)) from None
    try:
        try:
            with os.fdopen(handle, mode, **open_args) as stream:
                yield stream
            os.chmod(temporary, permissions)
            os.replace(temporary, target)
        except OSError as exc:
            raise OutputError(shown, exc.strerror or str(exc)) from None
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _permissions(target: Path) -> int:
    """The permissions ``target`` keeps if it exists, else those a new file gets.

    Read, write and execute bits only: new contents never inherit set-user-ID, set-group-ID
    or sticky bits.
    """
    try:
        return stat.S_IMODE(os.stat(target).st_mode) & 0o777
    except FileNotFoundError:
        return 0o666 & ~_umask()


def _umask() -> int:
    """This process's umask, read without changing it (no race with other threads)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # no /proc: set and restore it (the one portable way)
    os.umask(mask)
    return mask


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
    return _unwritable_by(
        _file_folder, path, "a path that can be written", "a file in a writable folder ({} is not)"
    )


def unwritable_folder(path: str | Path) -> str:
    """Why ``path`` cannot be (made) a writable folder, or "" when it can (checked early).

    The nearest part of the path that exists is judged: a folder that can be written, not
    a file, nor a link that leads nowhere (which ``mkdir`` could not make a folder).
    """
    return _unwritable_by(
        _nearest_folder,
        path,
        "a folder that can be made",
        "a writable folder ({} is not writable)",
    )


def _unwritable_by(
    judge: Callable[[str | Path], Path | str], path: str | Path, cannot: str, locked: str
) -> str:
    """Why ``path`` cannot be written, as ``judge`` finds it, or "" when it can.

    ``judge`` gives the folder to be written in, whose write permission decides (``locked``
    names it at ``{}`` when it is refused), or the answer itself (a reason, or "" when there
    is nothing more to check); an OSError on the way is ``cannot``, with its reason.
    """
    try:
        judged = judge(path)
    except OSError as exc:  # a name too long, a loop of links
        return f"{cannot} ({exc.strerror or exc})"
    if isinstance(judged, str):
        return judged
    if not os.access(judged, os.W_OK):
        return locked.format(judged)
    return ""


def _file_folder(path: str | Path) -> Path | str:
    """The folder an output file ``path`` is written in, or why there is none to check."""
    if os.path.exists(path) and not stat.S_ISREG(kind := os.stat(path).st_mode):
        return "a file name, not a folder" if stat.S_ISDIR(kind) else ""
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
    return folder


def _nearest_folder(path: str | Path) -> Path | str:
    """The nearest part of ``path`` that exists, when it is a folder, or why it is not one."""
    existing = Path(path)
    while not os.path.lexists(existing) and existing != existing.parent:
        existing = existing.parent
    if existing.is_symlink() and not existing.exists():
        leads = os.readlink(existing)
        return f"a folder ({existing} is a link to {leads}, which leads nowhere)"
    if not existing.is_dir():
        return f"a folder ({existing} is a file)"
    return existing


def same_file(first: str | Path, second: str | Path) -> bool:
    """Whether two paths name one file: the same one through links, or the same new path."""
    try:
        return os.path.samefile(first, second)
    except OSError:  # one of them does not exist (yet): compare where they lead
        return os.path.realpath(first) == os.path.realpath(second)


def check_apart(
    outputs: Mapping[str, str | Path | None], inputs: Mapping[str, str | Path | None]
) -> None:
    """Refuse an output file that is one of the inputs or another output (checked early).

    Args:
        outputs: each output option and its path (None: not given). ``-``, a device and a
            FIFO are written where they are and may be named more than once.
        inputs: each input (its option, or words: "the robot's URDF") and its path.

    Raises:
        InvalidInput: naming the output option, its path and what it would overwrite.
    """
    given_inputs = [(name, path) for name, path in inputs.items() if path is not None]
    earlier: list[tuple[str, str | Path]] = []
    for option, path in outputs.items():
        if path is None or str(path) == STDOUT or _special(path):
            continue
        for name, source in given_inputs:
            if same_file(path, source):
                raise InvalidInput(
                    option,
                    str(path),
                    f"a file other than the {name} input (it would be overwritten)",
                )
        for name, other in earlier:
            if same_file(path, other):
                raise InvalidInput(option, str(path), f"a file other than the {name} output")
        earlier.append((option, path))


def _special(path: str | Path) -> bool:
    """Whether ``path`` is an existing file that is written in place (a device, a FIFO)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def robot_file(robot: str | Path) -> Path | None:
    """The URDF file a robot argument names: a bundled robot's, or the path if it exists."""
    from mmagents.robots import bundled_path

    bundled = bundled_path(str(robot))
    if bundled is not None:
        return bundled
    return Path(robot) if os.path.lexists(robot) else None
