"""Child processes that never outlive the command that started them, nor leave its folders.

One mechanism, in two halves, for every child a command starts (the embedded XMPP server,
Prosody):

- the parent: :func:`stop_on_signals` turns SIGTERM and SIGHUP into :class:`SystemExit` (as
  Python makes SIGINT a :class:`KeyboardInterrupt`), so every ``with`` block that started a
  child unwinds; a :class:`Child` stops its process (SIGTERM, then SIGKILL) and removes its
  run folder when its block ends, and at interpreter exit if it is still running.
- the child: :func:`guard` removes the run folder and exits on SIGTERM, SIGINT or SIGHUP,
  and when its parent is gone (killed with SIGKILL, say), which it checks every
  :data:`ORPHAN_POLL_S`: it cannot be orphaned for longer.

A child's temporary files go into its run folder (``TMPDIR`` points there), so nothing of a
run is left in the system's temporary folder.
"""

from __future__ import annotations

import atexit
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import weakref
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import IO, Any

#: How often a guarded child checks that its parent is still there [s].
ORPHAN_POLL_S = 0.2
#: How long a child has to stop after SIGTERM before SIGKILL [s].
STOP_TIMEOUT_S = 8.0
#: How long a guarded program has to stop after SIGTERM before SIGKILL [s]: well within
#: STOP_TIMEOUT_S, so that its guardian is never killed before it.
PROGRAM_STOP_S = 2.0
#: Linux's prctl option that sends a child a signal when the thread that made it ends.
PR_SET_PDEATHSIG = 1
#: The signals that stop a command (and, in a child, remove its folder first).
STOPPING = (signal.SIGTERM, signal.SIGHUP)

_RUNNING: weakref.WeakSet[Child] = weakref.WeakSet()


def stop_on_signals() -> None:
    """In the main thread: SIGTERM and SIGHUP raise SystemExit(128 + signal).

    ``with`` blocks and ``finally`` clauses then run as on Ctrl-C: what they started stops.
    A signal whose handler someone else set is left alone.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    for number in STOPPING:
        if signal.getsignal(number) in (signal.SIG_DFL, None):
            signal.signal(number, _exit)


def _exit(number: int, _frame: FrameType | None) -> None:
    for number_ in STOPPING:  # a second signal while unwinding must not interrupt the cleanup
        signal.signal(number_, signal.SIG_IGN)
    raise SystemExit(128 + number)


class Child:
    """A child process and its run folder, stopped and removed together.

    Args:
        command: the child's command line; ``{folder}`` in it becomes the run folder.
        prefix: the run folder's name prefix (in the system's temporary folder).
        env: extra environment variables for the child (``TMPDIR`` is its ``tmp`` folder).
        stdout: where its standard output goes (default nowhere).
        stderr: where its standard error goes (default nowhere).
        prepare: called with the run folder before the child starts (to write its
            configuration there).

    Attributes:
        folder: the run folder, removed when the child stops.
        process: the child process.
    """

    def __init__(
        self,
        command: Sequence[str],
        prefix: str,
        env: dict[str, str] | None = None,
        stdout: int | IO[Any] | None = subprocess.DEVNULL,
        stderr: int | IO[Any] | None = subprocess.DEVNULL,
        prepare: Callable[[Path], None] | None = None,
    ) -> None:
        self.folder = Path(tempfile.mkdtemp(prefix=prefix))
        scratch = self.folder / "tmp"
        scratch.mkdir()
        environment = {**os.environ, **(env or {}), "TMPDIR": str(scratch)}
        try:
            if prepare is not None:
                prepare(self.folder)
            arguments = [part.replace("{folder}", str(self.folder)) for part in command]
            self.process = subprocess.Popen(
                arguments, env=environment, stdin=subprocess.DEVNULL, stdout=stdout, stderr=stderr
            )
        except BaseException:
            shutil.rmtree(self.folder, ignore_errors=True)
            raise
        _RUNNING.add(self)

    def stop(self) -> None:
        """SIGTERM, SIGKILL after :data:`STOP_TIMEOUT_S`; then the run folder is removed."""
        terminate(self.process, STOP_TIMEOUT_S)
        shutil.rmtree(self.folder, ignore_errors=True)
        _RUNNING.discard(self)

    def __enter__(self) -> Child:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()


def terminate(process: subprocess.Popen[Any], timeout: float) -> None:
    """SIGTERM to a running ``process``, SIGKILL if it has not ended within ``timeout`` [s]."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@atexit.register
def _stop_all() -> None:
    for child in list(_RUNNING):
        child.stop()


def guard(folder: Path, cleanup: Callable[[], None] | None = None) -> None:
    """In a child: remove ``folder`` and exit on a stopping signal, or once orphaned.

    Args:
        folder: the child's run folder.
        cleanup: called first (stop a server of its own, say); must not block.
    """
    parent = os.getppid()

    def finish(*_args: object) -> None:
        try:
            if cleanup is not None:
                cleanup()
        finally:
            shutil.rmtree(folder, ignore_errors=True)
            os._exit(0)

    for number in (*STOPPING, signal.SIGINT):
        signal.signal(number, finish)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(ORPHAN_POLL_S)
        finish()

    threading.Thread(target=watch, daemon=True, name="orphan-guard").start()


def guarded(folder: str | Path, *command: str) -> list[str]:
    """The command line that runs ``command`` (any program) under :func:`guard`.

    ``python -P -m mmagents.foundation.children FOLDER COMMAND...``: a small Python parent
    that stops
    the program and removes ``FOLDER`` on a stopping signal or once itself orphaned.
    """
    return [sys.executable, "-P", "-m", "mmagents.foundation.children", str(folder), *command]


def _die_with_parent() -> None:
    """In the program, before exec: SIGKILL when the guardian dies, even by SIGKILL."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


def _stop_waited(program: subprocess.Popen[Any], timeout: float) -> None:
    """SIGTERM to ``program``, SIGKILL after ``timeout`` [s]; from a handler that broke its wait.

    Not :func:`terminate`: ``Popen.wait`` holds a lock while it waits, so a wait in the
    handler never got it; its ``kill`` then waited for ever, and the guardian lingered until
    its own SIGKILL (``agents server --server prosody`` took ~9 s to stop). ``waitpid``
    here needs no lock.
    """
    if program.returncode is not None:
        return
    program.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            if os.waitpid(program.pid, os.WNOHANG)[0]:
                return
            time.sleep(0.01)
        program.send_signal(signal.SIGKILL)
        os.waitpid(program.pid, 0)
    except ChildProcessError:  # reaped meanwhile by the main thread's wait
        pass


def _main(argv: Sequence[str]) -> int:
    """Run a program under :func:`guard` (see :func:`guarded`); its exit code."""
    folder, command = Path(argv[0]), list(argv[1:])
    program = subprocess.Popen(command, stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent)

    guard(folder, lambda: _stop_waited(program, PROGRAM_STOP_S))
    code = program.wait()
    shutil.rmtree(folder, ignore_errors=True)
    return code


__all__ = ["ORPHAN_POLL_S", "STOP_TIMEOUT_S", "Child", "guard", "guarded", "stop_on_signals"]

if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
