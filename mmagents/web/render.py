"""How the app renders: errors as JSON beside their form field, the study's Markdown as HTML."""

from __future__ import annotations

import math
import sys
import tempfile
import threading
import traceback
import warnings
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

import numpy as np
from markdown_it import MarkdownIt
from starlette.requests import Request
from starlette.responses import JSONResponse, Response

from mmagents.foundation.errors import AppError, Busy, MMAgentsError
from mmagents.foundation.units import joint_from_si, m_to_mm, mm_to_m, point_to_si
from mmagents.problem.paper import PAPER_ROBOT
from mmagents.problem.solution import Solution
from mmagents.robot.joints import State
from mmagents.robot.kinematics import Kinematics
from mmagents.robot.robot import Robot
from mmagents.robot.rotations import rpy_deg
from mmagents.scene.collisions import World
from mmagents.solving.solve import warn_if_metres

#: The start's preview stands the camera this far back at least [m]: the page's frame is
#: wide and low, and the robot's top (where a start in collision mostly is) must show.
PREVIEW_NEAREST = 1.8
_WARNINGS_LOCK = threading.Lock()
#: One drawing at a time: pyplot (the viewer's label, Figure 4) is not thread-safe.
_DRAWING_LOCK = threading.Lock()
#: CommonMark with pipe tables; HTML in the text is escaped, never passed through.
_MARKDOWN = MarkdownIt("commonmark", {"html": False}).enable("table")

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


def markdown_html(text: str) -> str:
    """The study report's Markdown (pipe tables, bold, lists) as HTML, its own HTML escaped."""
    return _MARKDOWN.render(text)


def timeless(summary: dict[str, Any]) -> dict[str, Any]:
    """A Solution's JSON summary without its wall time (equal runs compare equal)."""
    return {k: v for k, v in summary.items() if k != "wall_time_s"}


def finite(value: float) -> float | None:
    """``value``, or None for an infinite one (JSON has no infinity)."""
    return value if abs(value) != float("inf") else None


def units_warnings(solution: Solution, target_mm: list[float]) -> list[str]:
    """The warning the CLI prints when the target looks as if it were in metres."""
    low, high = mm_to_m(solution.z_range_mm).tolist()
    with _WARNINGS_LOCK, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn_if_metres(point_to_si(target_mm), (low, high))
    return [" ".join(str(w.message).split()) for w in caught]


def attachment(name: str) -> dict[str, str]:
    """The header that makes a response a download named ``name``."""
    return {"Content-Disposition": f'attachment; filename="{name}"'}


def robot_json(robot: Robot) -> dict[str, Any]:
    """A robot as the page shows it: joints (units, limits, default start), frames, base."""
    start = robot.neutral_state()
    chain = {j.name for j in robot.chain_joints}
    joints = [
        {
            "name": j.name,
            "unit": j.unit,
            "lower": finite(joint_from_si(j.kind, j.lower)),
            "upper": finite(joint_from_si(j.kind, j.upper)),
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
        "paper": robot.name == PAPER_ROBOT,
    }


def sample_pose(robot: Robot, seed: int) -> dict[str, Any]:
    """A reachable pose: FK of random joint values within the limits (continuous: +-pi).

    The base, if any, stays at the default start's. Target [mm] and roll, pitch, yaw [deg].
    """
    rng = np.random.default_rng(seed)
    start = robot.neutral_state()
    joints = tuple(
        float(rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi))) for j in robot.joints
    )
    state = State(start.base, joints)
    q = robot.q(state)
    rotation = Kinematics(robot).rotation(q)
    return {
        "target_mm": m_to_mm(robot.effector(state)).tolist(),
        "rpy_deg": list(rpy_deg(rotation)),
        "configuration": list(robot.configuration_deg(state)),
    }


def figure4_png(records: tuple[dict[str, Any], ...], workdir: Path) -> bytes:
    """The first two rounds of a trace as the paper's Figure 4, a PNG drawn in ``workdir``."""
    from mmagents.solving.trace import sequence_png

    with tempfile.TemporaryDirectory(dir=workdir) as folder, _DRAWING_LOCK:
        path = Path(folder) / "figure4.png"
        sequence_png(records, path, max_rounds=2)
        return path.read_bytes()


def animation_html(
    robot: Robot, solution: Solution, target_mm: list[float], world: World | None = None
) -> str:
    """A solve played in a self-contained meshcat page (its scene and clearance too)."""
    from mmagents.viz import Viewer

    with _DRAWING_LOCK, Viewer(robot) as viewer:
        viewer.play(solution, target_mm, world=world)
        return viewer.html()


def scene_html(robot: Robot, state: State, world: World | None = None) -> str:
    """The robot at ``state``, in a self-contained meshcat page.

    With ``world``, its scene is drawn, and a state that breaks its margin shows the two
    bodies at fault in red (a start the solve would refuse).
    """
    from mmagents.viz import Viewer

    with _DRAWING_LOCK, Viewer(robot) as viewer:
        viewer.show(state)
        framed = [*viewer.body_points(state)]
        if world is not None:
            viewer.show_scene(world.scene)
            viewer.show_contact(world, state)
            framed += [o.position_mm for o in world.scene]
        viewer.frame_view(framed, nearest=PREVIEW_NEAREST)
        return viewer.html()


def viewer_headers(page: str) -> dict[str, str]:
    """A viewer page's own policy: its inline scripts by hash, framed by the app's page only."""
    from mmagents.viz.viewer import page_policy

    return {
        "Content-Security-Policy": page_policy(page, frame_ancestors="'self'"),
        "X-Frame-Options": "SAMEORIGIN",
    }


def handled(
    handler: Callable[[Request], Awaitable[Response]],
) -> Callable[[Request], Awaitable[Response]]:
    """``handler``, answering the library's errors as JSON (a busy page's with 409).

    Anything else it raises is a bug: its traceback goes to the app's stderr and the
    answer is a JSON 500 naming it in one line, with the headers every answer carries
    (an error left to Starlette would be answered outside them).
    """

    async def wrapper(request: Request) -> Response:
        try:
            return await handler(request)
        except Busy as exc:
            return JSONResponse({"error": error_text(exc)}, status_code=409)
        except MMAgentsError as exc:
            return error_response(exc)
        except Exception as exc:  # a bug: answered and logged, not raised
            traceback.print_exc(file=sys.stderr)
            line = " ".join(f"{type(exc).__name__}: {exc}".split())[:300]
            return JSONResponse({"error": f"internal error: {line}"}, status_code=500)

    return wrapper
