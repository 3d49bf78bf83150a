"""What the app keeps between requests: robots, each page's running job, finished runs.

Every solve and study runs in a worker thread, never on the event loop. A page (a browser
tab, named by the ``X-Page`` header it sends) runs one job at a time; the job's ``cancel``
event stops it at its next accepted move (a solve) or finished cell (a study).
"""

from __future__ import annotations

import contextlib
import secrets
import threading
from collections import OrderedDict
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mmagents.errors import AppError, Busy
from mmagents.inputs import SolveRequest, StudyRequest
from mmagents.robot.robot import Robot
from mmagents.robot.source import RobotSpec
from mmagents.solution import Solution

#: Finished solves kept for their downloads; the oldest are forgotten first.
KEPT_RUNS = 32
#: Robots kept loaded (a third-party URDF takes about half a second to validate), and
#: idle instances kept of each.
KEPT_ROBOTS = 8
IDLE_PER_ROBOT = 2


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

    def check(self) -> None:
        """Raise :class:`Cancelled` if the page asked to stop."""
        if self.cancel.is_set():
            raise Cancelled


class Pages:
    """The job each page runs, at most one a page."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._jobs: dict[str, Job] = {}

    @contextlib.contextmanager
    def job(self, page: str, kind: str) -> Iterator[Job]:
        """Run a job for ``page`` inside the block.

        Raises:
            Busy: the page runs one already.
        """
        job = self.start(page, kind)
        try:
            yield job
        finally:
            self.finish(page, job)

    def start(self, page: str, kind: str) -> Job:
        """Register a job that a thread of its own runs; :meth:`finish` it there.

        Raises:
            Busy: the page runs one already.
        """
        with self._lock:
            running = self._jobs.get(page)
            if running is not None:
                raise Busy(running.kind)
            job = self._jobs[page] = Job(kind)
            return job

    def finish(self, page: str, job: Job) -> None:
        """Forget ``job`` as ``page``'s running job."""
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
            job.cancel.set()

    def progress(self, page: str) -> dict[str, Any]:
        """``page``'s running job and its progress, or ``{"kind": None}``."""
        with self._lock:
            job = self._jobs.get(page)
        if job is None:
            return {"kind": None}
        return {"kind": job.kind, **job.progress}


class Robots:
    """Loaded robots, each lent to one thread at a time (a Robot's DKM data is its own).

    Two jobs on the same robot get two instances: one waits for neither.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._idle: OrderedDict[tuple[RobotSpec, Any], list[Robot]] = OrderedDict()

    @contextlib.contextmanager
    def use(self, request: SolveRequest) -> Iterator[Robot]:
        """The robot ``request`` names, lent in the block (a URDF path is read as untrusted).

        A URDF file is loaded again when it changed on disk.

        Raises:
            MMAgentsError: the loader's errors (no such robot, a bad URDF, a bad frame).
        """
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
                if len(idle) < IDLE_PER_ROBOT:
                    idle.append(robot)
                while len(self._idle) > KEPT_ROBOTS:
                    self._idle.popitem(last=False)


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
            while len(self._items) > self.keep:
                self._items.popitem(last=False)
        return key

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


@dataclass
class Study:
    """A study the app runs or ran, in a folder of its own."""

    request: StudyRequest
    folder: Path
    total: int
    done: int = 0
    state: str = "running"  # running, done, cancelled, failed
    error: str | None = None
    tables_html: str = ""
    figures: list[str] = field(default_factory=list)
    selected: list[float] | None = None


def kept(store: Store, key: str, what: str) -> Any:
    """The run or study ``key``.

    Raises:
        AppError: 404, the app never had it or has forgotten it.
    """
    item = store.get(key)
    if item is None:
        raise AppError(f"no such {what} (the app keeps the last {store.keep})", status=404)
    return item
