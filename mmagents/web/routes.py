"""The app's routes: the page, its JSON API, and the downloads (Starlette on uvicorn).

Routes (every error is ``{"error": "<one line>"}`` with status 400 (413 for a body over
1 MB, 409 while the page runs a job), and an ``X-Error-Field`` header naming the form field
at fault):

- ``GET /``: the page. ``GET /static/...``: its script and style.
- ``GET /api/robots``: the bundled robots and the URDFs of example-robot-data;
  ``GET /api/tasks``: the paper's Table 2; ``GET /api/limits``: the most worker
  processes a study may take, its most cells, the largest body [bytes] and the idle time
  after which a study nobody asks about is cancelled [s] (null: never).
- ``POST /api/robot``: a robot's joints (units, limits, default start), frames and agents.
- ``POST /api/solve``: solve-target's options as JSON; the answer is exactly what
  ``mmagents solve-target --json`` prints. Its ``X-Run`` header names the run, whose
  f_Obj history, trace, Solution, animation, Figure 4 and (in a scene) clearance chart are
  at ``/api/runs/<id>/...``.
- ``POST /api/study``, ``GET /api/studies/<id>[/<file>]``: a footstep study, run in the
  background; its progress, tables, figures and results.csv.
- ``GET /api/progress``, ``POST /api/cancel``: the page's running job (header ``X-Page``).
- ``GET /api/scene.html``: the robot at a start state (in its scene), as a meshcat page.

Only 127.0.0.1 serves it (see :func:`mmagents.web.serve`); requests naming another host
(DNS rebinding) are refused, a POST must be JSON from this origin, and no ``/api/`` request
from another site's page is answered (:mod:`mmagents.web.security`), so another site's
page can neither drive it nor make it render what it chose.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import tempfile
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

import anyio.to_thread
from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, HTMLResponse, JSONResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from mmagents.adapters.inputs import (
    SolveRequest,
    from_json,
    read_flag,
    read_number,
)
from mmagents.foundation.errors import AmbiguousFrame, AppError, InvalidInput
from mmagents.motion.timing import Trajectory, timed
from mmagents.viz.charts import path_clearance
from mmagents.web.jobs import (
    IDLE_CANCEL_S,
    Cancelled,
    Job,
    Pages,
    Robots,
    Run,
    Store,
    Studies,
    kept,
)
from mmagents.web.reading import json_body, json_query, page_of, while_connected
from mmagents.web.render import (
    animation_html,
    attachment,
    error_text,
    figure4_png,
    finite,
    handled,
    robot_json,
    sample_pose,
    scene_html,
    timeless,
    units_warnings,
    viewer_headers,
)
from mmagents.web.security import GuardMiddleware
from mmagents.web.study_routes import StudyRoutes

STATIC = Path(__file__).with_name("static")
#: Host names the app answers to: its own address only.
HOSTS = ("127.0.0.1", "localhost")
#: The most samples of a timed motion the page's plot gets.
MOTION_SAMPLES = 200


class App(StudyRoutes):
    """The state behind the routes: robots, pages' jobs, runs and studies."""

    def __init__(self, workdir: Path, idle_cancel_s: float = IDLE_CANCEL_S) -> None:
        self.workdir = workdir
        self.pages = Pages(idle_cancel_s)
        self.robots = Robots()
        self.runs = Store()
        self.studies = Studies()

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
        from mmagents.problem.paper import PAPER_TASKS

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

    async def limits(self, request: Request) -> Response:
        """GET /api/limits: the largest request the app takes (its page shows them)."""
        from mmagents.batches.executor import usable_cores
        from mmagents.study.grid import MAX_CELLS
        from mmagents.web.reading import MAX_BODY_BYTES

        return JSONResponse(
            {
                "workers": usable_cores(),
                "study_cells": MAX_CELLS,
                "body_bytes": MAX_BODY_BYTES,
                "idle_cancel_s": finite(self.pages.idle_cancel_s),
            }
        )

    async def robot_info(self, request: Request) -> Response:
        """POST /api/robot: a robot's joints (units, limits, default start), frames, base.

        When the robot has several plausible effector frames, the error also lists them as
        ``candidates``, for the page to offer.
        """
        fields = await json_body(request)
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
            return robot_json(robot)

    async def sample(self, request: Request) -> Response:
        """POST /api/sample: a reachable pose, FK of a random configuration (``seed``)."""
        fields = await json_body(request)
        seed = int(read_number("seed", fields.pop("seed", 0), int))
        if not 0 <= seed < 2**63:
            raise InvalidInput("seed", seed, "a whole number from 0 to 2**63 - 1")
        solve_request = from_json(SolveRequest, fields)
        return JSONResponse(await anyio.to_thread.run_sync(self._sample, solve_request, seed))

    def _sample(self, request: SolveRequest, seed: int) -> dict[str, Any]:
        with self.robots.use(request) as robot:
            return sample_pose(robot, seed)

    # --- solving ----------------------------------------------------------------------

    async def solve_target(self, request: Request) -> Response:
        """POST /api/solve: solve-target's options; answers solve-target --json's output."""
        solve_request = from_json(SolveRequest, await json_body(request))
        with self.pages.job(page_of(request), "solve") as job:
            try:
                # A client that goes away mid-solve cancels it (at its next round).
                gone = lambda: job.stop("its client went away")  # noqa: E731
                run = await while_connected(request, gone, self._solve, solve_request, job)
            except Cancelled:
                raise AppError("the solve was cancelled", status=409) from None
        key = self.runs.add(run)
        return JSONResponse(run.summary, headers={"X-Run": key})

    def _solve(self, request: SolveRequest, job: Job) -> Run:
        def progress(iterations: int, f_obj_mm: float) -> None:
            job.progress = {"iterations": iterations, "f_obj_mm": f_obj_mm}
            job.check()

        with self.robots.use(request, job.cancel) as robot:
            solution = request.run(robot, progress=progress)  # as solve-target runs it
        target = request.target_mm()
        return Run(request, solution, target, solution.summary(), units_warnings(solution, target))

    def _run(self, request: Request) -> Run:
        return kept(self.runs, request.path_params["run"], "run")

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
                "orientation_history_deg": list(solution.orientation_history_deg),
                "agents_of_steps": [step.agent for step in solution.steps],
                "rounds": solution.rounds,
                "target_mm": run.target_mm,
                "warnings": run.warnings,
                "trace": bool(solution.trace) or run.request.runtime == "local",
                "status_text": solution.status.description,
                "scene": run.request.scene_of() is not None,
                "margin_mm": run.request.options.margin,
                "min_distance_mm": solution.min_distance_mm,
            }
        )

    async def run_solution(self, request: Request) -> Response:
        """GET /api/runs/ID/solution.json: the Solution, as solve-target --json."""
        run = self._run(request)
        return Response(
            json.dumps(run.summary, indent=2) + "\n",
            media_type="application/json",
            headers=attachment("solution.json"),
        )

    async def run_trace(self, request: Request) -> Response:
        """GET /api/runs/ID/trace.jsonl: every message, as solve-target --trace writes.

        A run made without ``trace`` is run again with it (equal inputs give equal
        Solutions), so no trace is held in memory unless asked for.
        """
        run = self._run(request)
        records = run.solution.trace or await anyio.to_thread.run_sync(self._replay, run)
        text = "".join(json.dumps(record) + "\n" for record in records)
        return Response(text, media_type="application/x-ndjson", headers=attachment("trace.jsonl"))

    async def run_figure4(self, request: Request) -> Response:
        """GET /api/runs/ID/figure4.png: the first two rounds' messages (the paper's Figure 4)."""
        run = self._run(request)
        png = await anyio.to_thread.run_sync(self._figure4, run)
        headers = attachment("figure4.png") if "download" in request.query_params else None
        return Response(png, media_type="image/png", headers=headers)

    def _figure4(self, run: Run) -> bytes:
        records = run.solution.trace or self._replay(run)
        if not records:
            raise AppError("this run sent no messages (its target was unreachable)")
        return figure4_png(records, self.workdir)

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
        same = timeless(again.summary()) == timeless(run.summary)
        if not same or again.steps != run.solution.steps:
            raise AppError("the solve ran differently a second time; its trace is not this run's")
        return again.trace

    async def run_animation(self, request: Request) -> Response:
        """GET /api/runs/ID/animation.html: the solve played in a meshcat page."""
        run = self._run(request)
        if run.html is None:
            run.html = await anyio.to_thread.run_sync(self._animation, run)
        headers = attachment("animation.html") if "download" in request.query_params else {}
        return HTMLResponse(run.html, headers={**viewer_headers(run.html), **headers})

    def _animation(self, run: Run) -> str:
        with self.robots.use(run.request) as robot:
            return animation_html(robot, run.solution, run.target_mm, run.request.world(robot))

    async def run_motion(self, request: Request) -> Response:
        """GET /api/runs/ID/motion: the solve timed, sampled for the page's plot (SI).

        At most :data:`MOTION_SAMPLES` samples of every joint's position [rad or m] and
        velocity [rad/s or m/s] (the base's x, y [m] and theta [rad] first), with their
        times [s]; the duration before and after smoothing.
        """
        run = self._run(request)
        motion = await anyio.to_thread.run_sync(self._motion, run)
        count = min(MOTION_SAMPLES, max(2, int(motion.duration / 0.01) + 1))
        times = [motion.duration * k / (count - 1) for k in range(count)]
        samples = [motion.sample(t) for t in times]
        base = len(motion.joint_names) - len(motion.limits.velocity)  # the base's, unlimited
        return JSONResponse(
            {
                "joint_names": list(motion.joint_names),
                "times_s": times,
                "positions": [p.tolist() for p, _, _ in samples],
                "velocities": [v.tolist() for _, v, _ in samples],
                "velocity_limits": [*([None] * base), *motion.limits.velocity],
                **motion.summary(),
            }
        )

    async def run_trajectory(self, request: Request) -> Response:
        """GET /api/runs/ID/trajectory.json: the solve timed, as solve-target --trajectory."""
        run = self._run(request)
        motion = await anyio.to_thread.run_sync(self._motion, run)
        text = json.dumps(motion.to_dict()) + "\n"
        return Response(text, media_type="application/json", headers=attachment("trajectory.json"))

    def _motion(self, run: Run) -> Trajectory:
        if run.motion is None:
            with self.robots.use(run.request) as robot:
                start = run.request.problem(robot).start
                run.motion = timed(robot, run.solution, start=start, world=run.request.world(robot))
        return run.motion

    async def run_clearance(self, request: Request) -> Response:
        """GET /api/runs/ID/clearance.svg: the clearance along a scene solve's path."""
        run = self._run(request)
        svg = await anyio.to_thread.run_sync(self._clearance, run)
        if svg is None:
            raise AppError("this run had no scene: there is no clearance to chart", 404)
        return Response(svg, media_type="image/svg+xml")

    def _clearance(self, run: Run) -> str | None:
        with self.robots.use(run.request) as robot:
            world = run.request.world(robot)
            if world is None:
                return None
            return path_clearance(world, [run.solution.initial, *run.solution.trajectory])[1]

    async def scene(self, request: Request) -> Response:
        """GET /api/scene.html?robot=&...&config=&base=&scene=&obstacles=&margin=: a start.

        The query's values are text as typed, but ``obstacles``: a scene's tables as JSON
        text, as ``POST /api/solve`` takes them (the page's boxes); ``scene_text`` is a
        scene file's TOML text. With a scene, it is drawn, and a start that breaks the margin
        shows the two bodies at fault in red.
        """
        query = request.query_params
        scene: dict[str, Any] = {
            k: query[k] for k in ("scene", "scene_text", "srdf", "margin") if query.get(k)
        }
        if query.get("obstacles"):
            scene["obstacles"] = json_query("obstacles", query["obstacles"])
        req = from_json(
            SolveRequest,
            {
                "robot": query.get("robot", "robuter_ulm"),
                "mobile_base": read_flag("mobile_base", query.get("mobile_base"), False),
                "ee_frame": query.get("ee_frame") or None,
                "config": query.get("config") or None,
                "base": query.get("base") or None,
                "self_collision": read_flag("self_collision", query.get("self_collision"), True),
                **scene,
            },
        )
        page = await anyio.to_thread.run_sync(self._scene, req)
        return HTMLResponse(page, headers=viewer_headers(page))

    def _scene(self, req: SolveRequest) -> str:
        with self.robots.use(req) as robot:
            configuration, base = req.start(robot)
            state = robot.state(configuration, base if robot.base else None)
            return scene_html(robot, state, req.world(robot))

    # --- the page's job ---------------------------------------------------------------

    async def progress(self, request: Request) -> Response:
        """GET /api/progress: the page's running job and how far it got."""
        return JSONResponse(self.pages.progress(page_of(request)))

    async def cancel(self, request: Request) -> Response:
        """POST /api/cancel: stop the page's running job."""
        await json_body(request)
        kind = self.pages.cancel(page_of(request))
        return JSONResponse({"cancelled": kind})


#: Every route: its path, the App method that answers it, and its HTTP method.
ROUTES = (
    ("/", "index", "GET"),
    ("/api/robots", "robots_list", "GET"),
    ("/api/tasks", "tasks", "GET"),
    ("/api/limits", "limits", "GET"),
    ("/api/robot", "robot_info", "POST"),
    ("/api/sample", "sample", "POST"),
    ("/api/solve", "solve_target", "POST"),
    ("/api/runs", "runs_list", "GET"),
    ("/api/runs/{run}", "run_info", "GET"),
    ("/api/runs/{run}/solution.json", "run_solution", "GET"),
    ("/api/runs/{run}/trace.jsonl", "run_trace", "GET"),
    ("/api/runs/{run}/animation.html", "run_animation", "GET"),
    ("/api/runs/{run}/figure4.png", "run_figure4", "GET"),
    ("/api/runs/{run}/clearance.svg", "run_clearance", "GET"),
    ("/api/runs/{run}/motion", "run_motion", "GET"),
    ("/api/runs/{run}/trajectory.json", "run_trajectory", "GET"),
    ("/api/scene.html", "scene", "GET"),
    ("/api/progress", "progress", "GET"),
    ("/api/cancel", "cancel", "POST"),
    ("/api/study", "study", "POST"),
    ("/api/studies/{study}", "study_info", "GET"),
    ("/api/studies/{study}/{file}", "study_file", "GET"),
)


def create_app(workdir: Path | None = None, idle_cancel_s: float = IDLE_CANCEL_S) -> Starlette:
    """The app; a study's files go to ``workdir`` (default: a temporary folder it removes).

    A study nobody asks about for ``idle_cancel_s`` seconds is cancelled (see
    :mod:`mmagents.web.jobs`).
    """
    own = workdir is None
    folder = Path(tempfile.mkdtemp(prefix="mmagents-app-")) if workdir is None else workdir
    state = App(folder, idle_cancel_s)

    @asynccontextmanager
    async def lifespan(_app: Starlette) -> AsyncIterator[None]:
        try:
            yield
        finally:
            state.pages.cancel_all()
            if own:
                shutil.rmtree(folder, ignore_errors=True)

    routes: list[Route | Mount] = [
        Route(path, handled(getattr(state, name)), methods=[method])
        for path, name, method in ROUTES
    ]
    routes.append(Mount("/static", StaticFiles(directory=STATIC), name="static"))
    app = Starlette(
        routes=routes,
        middleware=[
            Middleware(GuardMiddleware),
            Middleware(TrustedHostMiddleware, allowed_hosts=list(HOSTS)),
        ],
        lifespan=lifespan,
    )
    app.state.mmagents = state
    return app
