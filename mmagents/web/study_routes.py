"""The app's study routes: a footstep study run in the background, its progress and files."""

from __future__ import annotations

import tempfile
import threading
from pathlib import Path
from typing import Any

import anyio.to_thread
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response

from mmagents.adapters.inputs import StudyRequest, from_json, read_number
from mmagents.batches.executor import usable_cores
from mmagents.foundation.errors import AppError, InvalidInput, MMAgentsError
from mmagents.web.jobs import Cancelled, Job, Pages, Store, Study, kept
from mmagents.web.reading import json_body, page_of
from mmagents.web.render import attachment, error_text, markdown_html


class StudyRoutes:
    """The routes of ``POST /api/study`` and ``GET /api/studies/...`` (a part of the App)."""

    workdir: Path
    pages: Pages
    studies: Store

    async def study(self, request: Request) -> Response:
        """POST /api/study: start a footstep study (study's options and "workers").

        "workers" is 1 up to the machine's cores (:func:`~mmagents.batches.executor.usable_cores`).
        The study is cancelled when nobody asks about it (its ``GET /api/studies/ID`` or the
        page's ``GET /api/progress``) for the pages' idle time, and when the app forgets it
        (it keeps the last few), which removes its folder too.
        """
        fields = await json_body(request)
        processes = read_number("workers", fields.pop("workers", 1), int)
        cores = usable_cores()
        if not 1 <= processes <= cores:
            raise InvalidInput(
                "workers", processes, f"a whole number from 1 to {cores} (this machine's cores)"
            )
        study_request = from_json(StudyRequest, fields)
        config = await anyio.to_thread.run_sync(_checked_study, study_request)
        page = page_of(request)
        job = self.pages.start(page, "study", idle=True)
        folder = Path(tempfile.mkdtemp(prefix="study-", dir=self.workdir))
        study = Study(study_request, folder, total=len(config.cells()), job=job)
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

        state: str = "failed"  # what a BaseException leaves
        error: str | None = None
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
            state = "done"
        except Cancelled:
            state, error = "cancelled", job.why and f"cancelled: {job.why}"
        except MMAgentsError as exc:
            error = error_text(exc)
        except Exception as exc:  # reported to the page, not lost in a thread
            if job.cancel.is_set():  # its workers were stopped with the app
                state, error = "cancelled", job.why and f"cancelled: {job.why}"
            else:
                error = f"internal error: {exc!r}"
        finally:
            study.end(state, error)
            self.pages.finish(page, job)

    def _study(self, request: Request) -> Study:
        study: Study = kept(self.studies, request.path_params["study"], "study")
        study.touch()  # someone still asks about it
        return study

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
        headers = attachment(name) if "download" in request.query_params else None
        return FileResponse(study.folder / name, headers=headers)


def _checked_study(request: StudyRequest) -> Any:
    """The study's config, with its robot, tasks and cases checked (before it starts)."""
    from mmagents.study.grid import check_tasks

    config = request.config()
    check_tasks(config, config.robot.load())
    return config
