"""``mmagents view`` and the viewer half of ``solve-target --view/--html``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mmagents.inputs import parse_numbers
from mmagents.robot.robot import Robot
from mmagents.scene.collisions import World
from mmagents.solution import Solution
from mmagents.units import m_to_mm

from .app import (
    EeFrameOpt,
    MobileBaseOpt,
    RobotArg,
    app,
    check_output_file,
    reports_errors,
)


def _wait(viewer_url: str) -> None:
    typer.echo(f"meshcat: {viewer_url}  (press Enter to quit)", err=True)
    try:
        input()
    except (EOFError, KeyboardInterrupt):
        pass


def show_solution(
    robot: Robot,
    solution: Solution,
    target: list[float],
    *,
    view: bool,
    html: Path | None,
    quiet: bool,
    world: World | None = None,
) -> None:
    """Play a solve in meshcat, its scene and clearance drawn; as HTML; until Enter if ``view``."""
    from mmagents.viz import Viewer

    with Viewer(robot) as viewer:
        frames = viewer.play(solution, target, world=world)
        if html is not None:
            viewer.save_html(html)
            if not quiet:
                typer.echo(f"  html: {frames} animation frames written to {html}")
        if view:
            _wait(viewer.url)


@app.command()
@reports_errors
def view(
    robot: RobotArg,
    mobile_base: MobileBaseOpt = False,
    ee_frame: EeFrameOpt = None,
    config: Annotated[
        str | None, typer.Option(help="Q1 ... Qn [deg] ([mm] for prismatic joints).")
    ] = None,
    base: Annotated[str | None, typer.Option(help="X [mm] Y [mm] THETA [deg].")] = None,
    html: Annotated[
        Path | None, typer.Option(help="Write the scene as one HTML file and quit.")
    ] = None,
) -> None:
    """Show a robot in meshcat (127.0.0.1) in a given configuration."""
    from mmagents.viz import Viewer

    check_output_file("--html", html)
    model = Robot.load(robot, mobile_base=mobile_base, ee_frame=ee_frame)
    state = model.state(
        parse_numbers("--config", config, None, "[deg]"),
        parse_numbers("--base", base, 3, "X [mm] Y [mm] THETA [deg]"),
    )
    with Viewer(model) as viewer:
        viewer.show(state)
        viewer.frame_view([m_to_mm(model.effector(state))])
        if html is not None:
            viewer.save_html(html)
            typer.echo(f"wrote {html}")
        else:
            _wait(viewer.url)
