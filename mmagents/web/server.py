"""The app's HTTP side: the page, its JSON API, and the downloads (Starlette on uvicorn).

Routes (every error is ``{"error": "<the CLI's one-line message>"}`` with status 400, and
an ``X-Error-Field`` header naming the form field at fault):

- ``GET /``: the page. ``GET /static/...``: its script and style.
- ``GET /api/robots``: the bundled robots and the URDFs of example-robot-data;
  ``GET /api/tasks``: the paper's Table 2.
- ``POST /api/robot``: a robot's joints (units, limits, default start), frames and agents.
- ``POST /api/solve``: solve-target's options as JSON; the answer is exactly what
  ``mmagents solve-target --json`` prints. Its ``X-Run`` header names the run, whose
  f_Obj history, trace, Solution, animation and Figure 4 are at ``/api/runs/<id>/...``.
- ``POST /api/study``, ``GET /api/studies/<id>[/<file>]``: a footstep study, run in the
  background; its progress, tables, figures and results.csv.
- ``GET /api/progress``, ``POST /api/cancel``: the page's running job (header ``X-Page``).
- ``GET /api/scene.html``: the robot at a start state, as a meshcat page.

Only 127.0.0.1 serves it (see :func:`mmagents.web.serve`); requests naming another host
(DNS rebinding) are refused, and a POST must be JSON from this origin, so another site's
page cannot drive it.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import tempfile
import threading
import warnings
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from html import escape
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import anyio.to_thread
from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, HTMLResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from mmagents.errors import AmbiguousFrame, AppError, InvalidInput, MMAgentsError
from mmagents.inputs import (
    SolveRequest,
    StudyRequest,
    from_json,
    parse_numbers,
    read_number,
)
from mmagents.solution import Solution
from mmagents.solve import solve, warn_if_metres
from mmagents.units import joint_from_si, m_to_mm, mm_to_m, point_to_si
from mmagents.web.jobs import Busy, Cancelled, Job, Pages, Robots, Store

STATIC = Path(__file__).with_name("static")
#: Host names the app answers to: its own address only.
HOSTS = ("127.0.0.1", "localhost")
#: One drawing at a time: pyplot (the viewer's label, Figure 4) is not thread-safe.
_DRAWING_LOCK = threading.Lock()
_WARNINGS_LOCK = threading.Lock()

#: The form field of an error's field, where it is not the field's own name.
FORM_FIELD_OF = {"configuration": "config"}


def field_of(error: MMAgentsError) -> str | None:
    """The form field an error is about (``footsteps.joint`` -> ``footsteps``), or None."""
    if error.field is None:
        return None
    root = error.field.split(".")[0].split("[")[0]
    return FORM_FIELD_OF.get(root, root)


def error_text(error: MMAgentsError) -> str:
    """The error on one line, in the library's words (the page shows it by its field)."""
    return " ".join(str(error).split())


def error_response(error: MMAgentsError) -> JSONResponse:
    """``{"error": ...}``, the CLI's line; the field in the ``X-Error-Field`` header."""
    status = error.status if isinstance(error, AppError) else 400
    headers = {"X-Error-Field": name} if (name := field_of(error)) else None
    return JSONResponse({"error": error_text(error)}, status_code=status, headers=headers)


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


class App:
    """The state behind the routes: robots, pages' jobs, runs and studies."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        self.pages = Pages()
        self.robots = Robots()
        self.runs = Store()
        self.studies = Store(keep=8)

    # --- the page and robots ----------------------------------------------------------

    async def index(self, request: Request) -> Response:
        """GET /: the page."""
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def robots_list(self, request: Request) -> Response:
        """GET /api/robots: the bundled robots and the URDFs of example-robot-data."""
        from mmagents.robots import (
            bundled_names,
            example_robot_data_root,
            example_robot_data_urdfs,
        )

        root = example_robot_data_root()
        return JSONResponse(
            {
                "bundled": list(bundled_names()),
                "example_robot_data": [
                    {"name": name, "path": str(root / name)} for name in example_robot_data_urdfs()
                ]
                if root
                else [],
            }
        )

    async def tasks(self, request: Request) -> Response:
        """GET /api/tasks: the paper's Table 2 (target [mm], configuration [deg], base)."""
        from mmagents.paper import PAPER_TASKS

        return JSONResponse(
            [
                {
                    "number": t.number,
                    "target": list(t.target),
                    "configuration": list(t.configuration),
                    "base": list(t.base),
                }
                for t in PAPER_TASKS
            ]
        )

    async def robot_info(self, request: Request) -> Response:
        """POST /api/robot: a robot's joints (units, limits, default start), frames, base.

        When the robot has several plausible effector frames, the error also lists them as
        ``candidates``, for the page to offer.
        """
        fields = await _json_body(request)
        solve_request = from_json(
            SolveRequest,
            {k: v for k, v in fields.items() if k in ("robot", "mobile_base", "ee_frame")},
        )
        try:
            info = await anyio.to_thread.run_sync(self._robot_info, solve_request)
        except AmbiguousFrame as exc:
            body = {"error": error_text(exc), "candidates": list(exc.frames)}
            return JSONResponse(body, status_code=400, headers={"X-Error-Field": "ee_frame"})
        return JSONResponse(info)

    def _robot_info(self, request: SolveRequest) -> dict[str, Any]:
        with self.robots.use(request) as robot:
            start = robot.neutral_state()
            chain = {j.name for j in robot.chain_joints}
            joints = [
                {
                    "name": j.name,
                    "unit": j.unit,
                    "lower": _finite(joint_from_si(j.kind, j.lower)),
                    "upper": _finite(joint_from_si(j.kind, j.upper)),
                    "default": joint_from_si(j.kind, value),
                    "chain": j.name in chain,
                }
                for j, value in zip(robot.joints, start.joints, strict=True)
            ]
            return {
                "name": robot.name,
                "ee_frame": robot.ee_frame,
                "frames": list(robot.frame_names),
                "joints": joints,
                "base": robot.base is not None,
                "effector_mm": m_to_mm(robot.effector(start)).tolist(),
            }

    # --- solving ----------------------------------------------------------------------

    async def solve_target(self, request: Request) -> Response:
        """POST /api/solve: solve-target's options; answers solve-target --json's output."""
        solve_request = from_json(SolveRequest, await _json_body(request))
        with self.pages.job(_page(request), "solve") as job:
            try:
                run = await anyio.to_thread.run_sync(self._solve, solve_request, job)
            except Cancelled:
                raise AppError("the solve was cancelled", status=409) from None
        key = self.runs.add(run)
        return JSONResponse(run.summary, headers={"X-Run": key})

    def _solve(self, request: SolveRequest, job: Job) -> Run:
        def progress(iterations: int, f_obj_mm: float) -> None:
            job.progress = {"iterations": iterations, "f_obj_mm": f_obj_mm}
            job.check()

        with self.robots.use(request) as robot:
            arguments = request.arguments(robot)
            solution = solve(robot, **arguments, progress=progress)  # as solve-target runs it
        target = arguments["target"]
        return Run(request, solution, target, solution.summary(), _units_warnings(solution, target))

    def _run(self, request: Request) -> Run:
        return _kept(self.runs, request.path_params["run"], "run")

    async def runs_list(self, request: Request) -> Response:
        """GET /api/runs: the ids of the runs kept, oldest first."""
        return JSONResponse({"runs": self.runs.keys()})

    async def run_info(self, request: Request) -> Response:
        """GET /api/runs/ID: a run's f_Obj history [mm], rounds, warnings, trace kept."""
        run = self._run(request)
        solution = run.solution
        return JSONResponse(
            {
                "f_obj_history_mm": list(solution.f_obj_history_mm),
                "agents_of_steps": [step.agent for step in solution.steps],
                "rounds": solution.rounds,
                "target_mm": run.target_mm,
                "warnings": run.warnings,
                "trace": bool(solution.trace) or run.request.runtime == "local",
                "status_text": solution.status.description,
            }
        )

    async def run_solution(self, request: Request) -> Response:
        """GET /api/runs/ID/solution.json: the Solution, as solve-target --json."""
        run = self._run(request)
        return Response(
            json.dumps(run.summary, indent=2) + "\n",
            media_type="application/json",
            headers=_attachment("solution.json"),
        )

    async def run_trace(self, request: Request) -> Response:
        """GET /api/runs/ID/trace.jsonl: every message, as solve-target --trace writes.

        A run made without ``trace`` is run again with it (equal inputs give equal
        Solutions), so no trace is held in memory unless asked for.
        """
        run = self._run(request)
        records = run.solution.trace or await anyio.to_thread.run_sync(self._replay, run)
        text = "".join(json.dumps(record) + "\n" for record in records)
        return Response(text, media_type="application/x-ndjson", headers=_attachment("trace.jsonl"))

    async def run_figure4(self, request: Request) -> Response:
        """GET /api/runs/ID/figure4.png: the first two rounds' messages (the paper's Figure 4)."""
        run = self._run(request)
        png = await anyio.to_thread.run_sync(self._figure4, run)
        headers = _attachment("figure4.png") if "download" in request.query_params else None
        return Response(png, media_type="image/png", headers=headers)

    def _figure4(self, run: Run) -> bytes:
        from mmagents.trace import sequence_png

        records = run.solution.trace or self._replay(run)
        if not records:
            raise AppError("this run sent no messages (its target was unreachable)")
        with tempfile.TemporaryDirectory(dir=self.workdir) as folder, _DRAWING_LOCK:
            path = Path(folder) / "figure4.png"
            sequence_png(records, path, max_rounds=2)
            return path.read_bytes()

    def _replay(self, run: Run) -> tuple[dict[str, Any], ...]:
        """The trace of ``run``, from the same solve run again with the trace on."""
        req = run.request
        if req.runtime != "local":
            raise AppError(
                "a trace of agents on a platform is kept only when the solve asks for it: "
                "run it again with 'trace' on",
                field="trace",
            )
        with self.robots.use(req) as robot:
            again = dataclasses.replace(req, trace=True).run(robot)
        same = _timeless(again.summary()) == _timeless(run.summary)
        if not same or again.steps != run.solution.steps:
            raise AppError("the solve ran differently a second time; its trace is not this run's")
        return again.trace

    async def run_animation(self, request: Request) -> Response:
        """GET /api/runs/ID/animation.html: the solve played in a meshcat page."""
        run = self._run(request)
        if run.html is None:
            run.html = await anyio.to_thread.run_sync(self._animation, run)
        headers = _attachment("animation.html") if "download" in request.query_params else {}
        return HTMLResponse(run.html, headers=headers)

    def _animation(self, run: Run) -> str:
        from mmagents.viz import Viewer

        req = run.request
        with self.robots.use(req) as robot, _DRAWING_LOCK:
            with Viewer(robot) as viewer:
                viewer.play(run.solution, run.target_mm)
                return viewer.html()

    async def scene(self, request: Request) -> Response:
        """GET /api/scene.html?robot=&mobile_base=&ee_frame=&config=&base=: a start state."""
        query = request.query_params
        req = from_json(
            SolveRequest,
            {
                "robot": query.get("robot", "robuter_ulm"),
                "mobile_base": query.get("mobile_base") == "true",
                "ee_frame": query.get("ee_frame") or None,
                "config": query.get("config") or None,
                "base": query.get("base") or None,
            },
        )
        return HTMLResponse(await anyio.to_thread.run_sync(self._scene, req))

    def _scene(self, req: SolveRequest) -> str:
        from mmagents.viz import Viewer

        with self.robots.use(req) as robot, _DRAWING_LOCK:
            state = robot.state(
                parse_numbers("configuration", req.config, None, "[deg]"),
                parse_numbers("base", req.base, 3, "X [mm] Y [mm] THETA [deg]")
                if robot.base
                else None,
            )
            with Viewer(robot) as viewer:
                viewer.show(state)
                viewer.frame_view([m_to_mm(robot.effector(state))])
                return viewer.html()

    # --- the page's job ---------------------------------------------------------------

    async def progress(self, request: Request) -> Response:
        """GET /api/progress: the page's running job and how far it got."""
        return JSONResponse(self.pages.progress(_page(request)))

    async def cancel(self, request: Request) -> Response:
        """POST /api/cancel: stop the page's running job."""
        await _json_body(request)
        kind = self.pages.cancel(_page(request))
        return JSONResponse({"cancelled": kind})

    # --- studies ----------------------------------------------------------------------

    async def study(self, request: Request) -> Response:
        """POST /api/study: start a footstep study (study's options and "workers")."""
        fields = await _json_body(request)
        processes = read_number("workers", fields.pop("workers", 1), int)
        if processes < 1:
            raise InvalidInput("workers", processes, "a whole number >= 1")
        study_request = from_json(StudyRequest, fields)
        config = await anyio.to_thread.run_sync(_checked_study, study_request)
        page = _page(request)
        job = self.pages.start(page, "study")
        folder = Path(tempfile.mkdtemp(prefix="study-", dir=self.workdir))
        study = Study(study_request, folder, total=len(config.cells()))
        key = self.studies.add(study)
        thread = threading.Thread(
            target=self._run_study,
            args=(study, config, processes, page, job),
            name=f"study-{key}",
            daemon=True,
        )
        thread.start()
        return JSONResponse({"id": key, "total": study.total}, status_code=202)

    def _run_study(self, study: Study, config: Any, processes: int, page: str, job: Job) -> None:
        from mmagents.study import run_study
        from mmagents.study.outputs import write_outputs

        def progress(done: int, total: int) -> None:
            study.done, study.total = done, total
            job.progress = {"done": done, "total": total}
            job.check()

        try:
            results = run_study(
                config,
                study.folder / "results.csv",
                workers=processes,
                progress=progress,
                start_method="spawn",
            )
            outputs = write_outputs(results, config.cases, study.folder)
            study.tables_html = markdown_html(outputs.text)
            study.figures = [p.name for p in outputs.figures]
            study.selected = list(outputs.selection.selected)
            study.state = "done"
        except Cancelled:
            study.state = "cancelled"
        except MMAgentsError as exc:
            study.state, study.error = "failed", error_text(exc)
        except Exception as exc:  # reported to the page, not lost in a thread
            study.state, study.error = "failed", f"internal error: {exc!r}"
        finally:
            self.pages.finish(page, job)

    def _study(self, request: Request) -> Study:
        return _kept(self.studies, request.path_params["study"], "study")

    async def study_info(self, request: Request) -> Response:
        """GET /api/studies/ID: a study's progress and, once done, its tables."""
        study = self._study(request)
        return JSONResponse(
            {
                "state": study.state,
                "done": study.done,
                "total": study.total,
                "error": study.error,
                "tables_html": study.tables_html,
                "figures": study.figures,
                "selected": study.selected,
                "results": (study.folder / "results.csv").exists(),
            }
        )

    async def study_file(self, request: Request) -> Response:
        """GET /api/studies/ID/FILE: results.csv, tables.md or a figure's PNG."""
        study = self._study(request)
        name = request.path_params["file"]
        allowed = {"results.csv", "tables.md", *study.figures}
        if name not in allowed or not (study.folder / name).is_file():
            raise AppError(f"no file {name!r}; files are: {', '.join(sorted(allowed))}", 404)
        headers = _attachment(name) if "download" in request.query_params else None
        return FileResponse(study.folder / name, headers=headers)


def _kept(store: Store, key: str, what: str) -> Any:
    """The run or study ``key``.

    Raises:
        AppError: 404, the app never had it or has forgotten it.
    """
    item = store.get(key)
    if item is None:
        raise AppError(f"no such {what} (the app keeps the last {store.keep})", status=404)
    return item


def _checked_study(request: StudyRequest) -> Any:
    """The study's config, with its robot, tasks and cases checked (before it starts)."""
    from mmagents.study.grid import check_tasks

    config = request.config()
    check_tasks(config, config.robot.load())
    return config


def _timeless(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in summary.items() if k != "wall_time_s"}


def _finite(value: float) -> float | None:
    return value if abs(value) != float("inf") else None


def _units_warnings(solution: Solution, target_mm: list[float]) -> list[str]:
    """The warning the CLI prints when the target looks as if it were in metres."""
    low, high = mm_to_m(solution.z_range_mm).tolist()
    with _WARNINGS_LOCK, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn_if_metres(point_to_si(target_mm), (low, high))
    return [" ".join(str(w.message).split()) for w in caught]


def _attachment(name: str) -> dict[str, str]:
    return {"Content-Disposition": f'attachment; filename="{name}"'}


def _page(request: Request) -> str:
    """The page a request comes from (its ``X-Page`` header); API clients share one."""
    return request.headers.get("x-page", "api")[:64]


#: The largest request body the app reads [bytes], and the deepest JSON it takes.
MAX_BODY_BYTES = 1 << 20
MAX_JSON_DEPTH = 16


async def _body(request: Request) -> bytes:
    """The request's body, refused (413) past :data:`MAX_BODY_BYTES` before it is read."""
    too_large = AppError(f"the request body is over {MAX_BODY_BYTES} bytes", 413)
    declared = request.headers.get("content-length", "")
    if declared.isdigit() and int(declared) > MAX_BODY_BYTES:
        raise too_large
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_BODY_BYTES:  # sent without a length, or with a false one
            raise too_large
        chunks.append(chunk)
    return b"".join(chunks)


def _depth(value: object) -> int:
    """How deeply a parsed JSON value nests (a scalar: 0), without recursion."""
    deepest, level = 0, [(value, 1)]
    while level:
        item, depth = level.pop()
        children = (
            item.values() if isinstance(item, dict) else item if isinstance(item, list) else ()
        )
        for child in children:
            if isinstance(child, dict | list):
                if depth + 1 > MAX_JSON_DEPTH:
                    return depth + 1
                level.append((child, depth + 1))
        deepest = max(deepest, depth)
    return deepest


async def _json_body(request: Request) -> dict[str, Any]:
    """The request's JSON object; only JSON from this origin is taken.

    Raises:
        AppError: not JSON, or sent from another site's page.
    """
    origin = request.headers.get("origin")
    if origin is not None and urlsplit(origin).netloc != request.headers.get("host"):
        raise AppError(f"requests from {origin!r} are refused; use the app's own page", 403)
    if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
        raise AppError("the request body must be JSON (Content-Type: application/json)", 415)
    try:
        data = json.loads(await _body(request) or b"{}")
    except ValueError as exc:
        raise AppError(f"the request body is not JSON: {exc}") from None
    except RecursionError:
        raise AppError(f"the request body is nested more than {MAX_JSON_DEPTH} deep") from None
    if _depth(data) > MAX_JSON_DEPTH:
        raise AppError(f"the request body is nested more than {MAX_JSON_DEPTH} deep")
    if not isinstance(data, dict):
        raise AppError(f"the request body must be a JSON object, not {type(data).__name__}")
    return data


def markdown_html(text: str) -> str:
    """The study report's Markdown (pipe tables, bold, numbered lines) as HTML."""
    out: list[str] = []
    rows: list[list[str]] = []

    def inline(value: str) -> str:
        parts = escape(value).split("**")
        return "".join(f"<strong>{p}</strong>" if i % 2 else p for i, p in enumerate(parts))

    def flush() -> None:
        if not rows:
            return
        head, body = rows[0], rows[2:]
        out.append("<table><thead><tr>" + "".join(f"<th>{inline(c)}</th>" for c in head))
        out.append("</tr></thead><tbody>")
        for row in body:
            out.append("<tr>" + "".join(f"<td>{inline(c)}</td>" for c in row) + "</tr>")
        out.append("</tbody></table>")
        rows.clear()

    for line in text.splitlines():
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
            continue
        flush()
        if line.strip():
            out.append(f"<p>{inline(line)}</p>")
    flush()
    return "\n".join(out)


def _handled(
    handler: Callable[[Request], Awaitable[Response]],
) -> Callable[[Request], Awaitable[Response]]:
    async def wrapper(request: Request) -> Response:
        try:
            return await handler(request)
        except Busy as exc:
            return JSONResponse({"error": error_text(exc)}, status_code=409)
        except MMAgentsError as exc:
            return error_response(exc)

    return wrapper


#: Every route: its path, the App method that answers it, and its HTTP method.
ROUTES = (
    ("/", "index", "GET"),
    ("/api/robots", "robots_list", "GET"),
    ("/api/tasks", "tasks", "GET"),
    ("/api/robot", "robot_info", "POST"),
    ("/api/solve", "solve_target", "POST"),
    ("/api/runs", "runs_list", "GET"),
    ("/api/runs/{run}", "run_info", "GET"),
    ("/api/runs/{run}/solution.json", "run_solution", "GET"),
    ("/api/runs/{run}/trace.jsonl", "run_trace", "GET"),
    ("/api/runs/{run}/animation.html", "run_animation", "GET"),
    ("/api/runs/{run}/figure4.png", "run_figure4", "GET"),
    ("/api/scene.html", "scene", "GET"),
    ("/api/progress", "progress", "GET"),
    ("/api/cancel", "cancel", "POST"),
    ("/api/study", "study", "POST"),
    ("/api/studies/{study}", "study_info", "GET"),
    ("/api/studies/{study}/{file}", "study_file", "GET"),
)


def create_app(workdir: Path | None = None) -> Starlette:
    """The app; a study's files go to ``workdir`` (default: a temporary folder it removes)."""
    own = workdir is None
    folder = Path(tempfile.mkdtemp(prefix="mmagents-app-")) if workdir is None else workdir
    state = App(folder)

    @asynccontextmanager
    async def lifespan(_app: Starlette) -> AsyncIterator[None]:
        try:
            yield
        finally:
            state.pages.cancel_all()
            if own:
                shutil.rmtree(folder, ignore_errors=True)

    routes: list[Route | Mount] = [
        Route(path, _handled(getattr(state, name)), methods=[method])
        for path, name, method in ROUTES
    ]
    routes.append(Mount("/static", StaticFiles(directory=STATIC), name="static"))
    app = Starlette(
        routes=routes,
        middleware=[Middleware(TrustedHostMiddleware, allowed_hosts=list(HOSTS))],
        lifespan=lifespan,
    )
    app.state.mmagents = state
    return app
