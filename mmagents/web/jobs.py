"""What the app keeps between requests: robots, each page's running job, finished runs.

Every solve and study runs in a worker thread, never on the event loop. A page (a browser
tab, named by the ``X-Page`` header it sends) runs one job at a time; the job's ``cancel``
event stops it at its next accepted move (a solve: once a round) or finished cell (a
study). A job is cancelled too when nobody waits for it any more:

- a solve, when the client of its ``POST /api/solve`` closes the connection (the request
  stays open for the whole solve; a closed tab or an interrupted script closes it);
- a study, whose ``POST /api/study`` answers at once, when nobody asked about it for
  :data:`IDLE_CANCEL_S` seconds: no ``GET /api/studies/ID`` (or one of its files) and no
  ``GET /api/progress`` from its page (the page polls every 0.4 s);
- every job when the app stops (:meth:`Pages.stop`).
"""

from __future__ import annotations

import contextlib
import secrets
import shutil
import threading
import time
from collections import OrderedDict
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mmagents.adapters.inputs import SolveRequest, StudyRequest
from mmagents.batches.executor import usable_cores
from mmagents.foundation.errors import AppError, Busy
from mmagents.problem.solution import Solution
from mmagents.robot.robot import Robot
from mmagents.robot.source import RobotSpec

if TYPE_CHECKING:
    from mmagents.motion.timing import Trajectory

#: Finished solves kept for their downloads; the oldest are forgotten first.
KEPT_RUNS = 32
#: Robots kept loaded (a third-party URDF takes about half a second to validate), and
#: idle instances kept of each.
KEPT_ROBOTS = 8
#: Studies kept (each in a folder of its own, removed when the study is forgotten).
KEPT_STUDIES = 8
#: A study nobody asked about for this long is cancelled [s]. Generous: a browser polls
#: a hidden tab's page as rarely as once a minute.
IDLE_CANCEL_S = 120.0


class Cancelled(Exception):
    """The page asked its job to stop."""


@dataclass
class Job:
    """A page's running solve or study.

    Attributes:
        kind: "solve" or "study".
        cancel: set to stop it.
        progress: what it reports so far (iterations and f_Obj [mm], or cells done).
    """

    kind: str
    cancel: threading.Event = field(default_factory=threading.Event)
    progress: dict[str, Any] = field(default_factory=dict)
    #: When someone last asked about it (:func:`time.monotonic` [s]).
    seen: float = field(default_factory=time.monotonic)
    #: Why it was cancelled, when not by its page's Cancel.
    why: str | None = None
    #: Set once it ended.
    done: threading.Event = field(default_factory=threading.Event)

    def check(self) -> None:
        """Raise :class:`Cancelled` if the page asked to stop."""
        if self.cancel.is_set():
            raise Cancelled

    def touch(self) -> None:
        """Someone asked about the job: it is not idle."""
        self.seen = time.monotonic()

    def stop(self, why: str | None = None) -> None:
        """Cancel the job, for ``why`` (None: its page asked). Takes no lock."""
        if not self.cancel.is_set():
            self.why = why
            self.cancel.set()


class Pages:
    """The job each page runs, at most one a page.

    Args:
        idle_cancel_s: a job started with ``idle=True`` is cancelled when nobody asked
            about it (:meth:`Job.touch`) for this long [s].
    """

    def __init__(self, idle_cancel_s: float = IDLE_CANCEL_S) -> None:
        self._lock = threading.Lock()
        self._jobs: dict[str, Job] = {}
        self.idle_cancel_s = idle_cancel_s
        self.stopping = False

    @contextlib.contextmanager
    def job(self, page: str, kind: str) -> Iterator[Job]:
        """Run a job for ``page`` inside the block (its request watches its client).

        Raises:
            Busy: the page runs one already.
            AppError: 503, the app is stopping.
        """
        job = self.start(page, kind)
        try:
            yield job
        finally:
            self.finish(page, job)

    def start(self, page: str, kind: str, *, idle: bool = False) -> Job:
        """Register a job that a thread of its own runs; :meth:`finish` it there.

        Args:
            page: the page (its ``X-Page``).
            kind: "solve" or "study".
            idle: cancel it once nobody asked about it for :attr:`idle_cancel_s` (a job
                that no open request waits for).

        Raises:
            Busy: the page runs one already.
            AppError: 503, the app is stopping.
        """
        with self._lock:
            if self.stopping:
                raise AppError("the app is stopping; it starts no more solves or studies", 503)
            running = self._jobs.get(page)
            if running is not None:
                raise Busy(running.kind)
            job = self._jobs[page] = Job(kind)
        if idle:
            watch = threading.Thread(
                target=self._cancel_when_idle, args=(job,), name=f"idle-{page}", daemon=True
            )
            watch.start()
        return job

    def _cancel_when_idle(self, job: Job) -> None:
        limit = self.idle_cancel_s
        while not job.done.wait(min(1.0, limit / 10)):
            if time.monotonic() - job.seen > limit:
                job.stop(f"nobody asked about it for {limit:g} s")
                return

    def finish(self, page: str, job: Job) -> None:
        """Forget ``job`` as ``page``'s running job."""
        job.done.set()
        with self._lock:
            if self._jobs.get(page) is job:
                del self._jobs[page]

    def cancel(self, page: str) -> str | None:
        """Ask ``page``'s job to stop; the kind of job asked, or None when it runs none."""
        with self._lock:
            job = self._jobs.get(page)
        if job is None:
            return None
        job.cancel.set()
        return job.kind

    def cancel_all(self) -> None:
        """Ask every page's job to stop (the app is stopping)."""
        with self._lock:
            jobs = list(self._jobs.values())
        for job in jobs:
            job.stop("the app is stopping")

    def stop(self) -> None:
        """Cancel every job and start no more: the app is stopping.

        Takes no lock, so a signal handler may call it (the event loop's thread, which it
        interrupts, may hold the lock): copying the dict is one step under the GIL.
        """
        self.stopping = True
        for job in list(self._jobs.values()):
            job.stop("the app is stopping")

    def progress(self, page: str) -> dict[str, Any]:
        """``page``'s running job and its progress, or ``{"kind": None}``.

        The page's asking keeps its job from being idle.
        """
        with self._lock:
            job = self._jobs.get(page)
        if job is None:
            return {"kind": None}
        job.touch()
        return {"kind": job.kind, **job.progress}


class Robots:
    """Loaded robots, each lent to one thread at a time (a Robot's DKM data is its own).

    At most ``at_once`` are lent at a time (default: the cores this process may use):
    the solves run Python under one interpreter lock, so more at once would finish no
    sooner, and each would need a robot and its collision checks of its own. Two jobs on
    the same robot get two instances; a third waits for one to be given back, and is
    lent that one, so concurrent requests reuse robots rather than load and drop them.
    """

    def __init__(self, at_once: int | None = None) -> None:
        self.at_once = usable_cores() if at_once is None else at_once
        self._slots = threading.BoundedSemaphore(self.at_once)
        self._lock = threading.Lock()
        self._idle: OrderedDict[tuple[RobotSpec, Any], list[Robot]] = OrderedDict()

    @contextlib.contextmanager
    def use(self, request: SolveRequest, cancel: threading.Event | None = None) -> Iterator[Robot]:
        """The robot ``request`` names, lent in the block (a URDF path is read as untrusted).

        A URDF file is loaded again when it changed on disk. While every robot is lent,
        this waits for one; ``cancel``, set meanwhile, ends the wait.

        Raises:
            Cancelled: ``cancel`` was set while waiting.
            MMAgentsError: the loader's errors (no such robot, a bad URDF, a bad frame).
        """
        while not self._slots.acquire(timeout=0.1):
            if cancel is not None and cancel.is_set():
                raise Cancelled
        try:
            spec = request.robot_spec
            key = (spec, _stamp(spec.robot))
            with self._lock:
                idle = self._idle.get(key)
                robot = idle.pop() if idle else None
            if robot is None:
                robot = spec.load()
            try:
                yield robot
            finally:
                with self._lock:
                    idle = self._idle.setdefault(key, [])
                    self._idle.move_to_end(key)
                    if len(idle) < self.at_once:
                        idle.append(robot)
                    while len(self._idle) > KEPT_ROBOTS:
                        self._idle.popitem(last=False)
        finally:
            self._slots.release()


def _stamp(name: str) -> tuple[int, int] | None:
    """A URDF file's size and modification time, or None for a name."""
    try:
        stat = Path(name).stat()
    except (OSError, ValueError):
        return None
    return (stat.st_size, stat.st_mtime_ns)


class Store:
    """Finished runs or studies by id, the oldest forgotten past ``keep``."""

    def __init__(self, keep: int = KEPT_RUNS) -> None:
        self._lock = threading.Lock()
        self._items: OrderedDict[str, Any] = OrderedDict()
        self.keep = keep

    def add(self, item: Any) -> str:
        """Keep ``item``; return its new id."""
        key = secrets.token_hex(8)
        with self._lock:
            self._items[key] = item
            dropped = []
            while len(self._items) > self.keep:
                dropped.append(self._items.popitem(last=False)[1])
        for old in dropped:
            self.dropped(old)
        return key

    def dropped(self, item: Any) -> None:
        """Called with each item forgotten (nothing to do for a run)."""

    def get(self, key: str) -> Any | None:
        """The item of id ``key``, or None."""
        with self._lock:
            return self._items.get(key)

    def keys(self) -> list[str]:
        """The ids kept, oldest first."""
        with self._lock:
            return list(self._items)


@dataclass
class Run:
    """A finished solve, kept for the page's plot and downloads."""

    request: SolveRequest
    solution: Solution
    target_mm: list[float]
    summary: dict[str, Any]
    warnings: list[str]
    html: str | None = None
    #: The solve timed within the robot's limits (made when first asked for).
    motion: Trajectory | None = None


class Studies(Store):
    """Studies by id: a study forgotten is cancelled, and its folder removed."""

    def __init__(self, keep: int = KEPT_STUDIES) -> None:
        super().__init__(keep)

    def dropped(self, item: Any) -> None:
        """Cancel ``item``, a study, if it runs; remove its folder once it ended."""
        item.forget(f"the app keeps the last {self.keep} studies")


@dataclass
class Study:
    """A study the app runs or ran, in a folder of its own.

    Attributes:
        job: the page's job that runs it.
        forgotten: the app no longer keeps it; its folder goes once it ended.
    """

    request: StudyRequest
    folder: Path
    total: int
    done: int = 0
    state: str = "running"  # running, done, cancelled, failed
    error: str | None = None
    tables_html: str = ""
    figures: list[str] = field(default_factory=list)
    selected: list[float] | None = None
    job: Job | None = None
    forgotten: bool = False
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    def touch(self) -> None:
        """Someone asked about the study: it is not idle."""
        if self.job is not None:
            self.job.touch()

    def end(self, state: str, error: str | None = None) -> None:
        """Its thread ended it: ``state`` is done, cancelled or failed.

        A study forgotten meanwhile has its folder removed now.
        """
        with self._lock:
            self.state, self.error = state, error
            forgotten = self.forgotten
        if forgotten:
            shutil.rmtree(self.folder, ignore_errors=True)

    def forget(self, why: str) -> None:
        """The app no longer keeps it: remove its folder, once it ended (cancelled for ``why``)."""
        with self._lock:
            self.forgotten = True
            running = self.state == "running"
        if not running:
            shutil.rmtree(self.folder, ignore_errors=True)
        elif self.job is not None:
            self.job.stop(why)


def kept(store: Store, key: str, what: str) -> Any:
    """The run or study ``key``.

    Raises:
        AppError: 404, the app never had it or has forgotten it.
    """
    item = store.get(key)
    if item is None:
        raise AppError(f"no such {what} (the app keeps the last {store.keep})", status=404)
    return item
