"""``mmagents view`` and the viewer half of ``solve-target --view/--html``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from mmagents.adapters.inputs import SolveRequest, numbers_of
from mmagents.foundation.files import check_apart, robot_file
from mmagents.foundation.units import m_to_mm
from mmagents.motion.timing import Trajectory
from mmagents.problem.solution import Solution
from mmagents.problem.spec import DEFAULTS, SolveOptions
from mmagents.robot.robot import Robot
from mmagents.scene.collisions import World

from .app import (
    BaseOpt,
    ConfigOpt,
    EeFrameOpt,
    MarginOpt,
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
    motion: Trajectory | None = None,
) -> None:
    """Play a solve in meshcat, its scene and clearance drawn; as HTML; until Enter if ``view``.

    With ``motion`` (its timed trajectory), at real time.
    """
    from mmagents.viz import Viewer

    with Viewer(robot) as viewer:
        frames = viewer.play(solution, target, world=world, motion=motion)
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
    config: ConfigOpt = None,
    base: BaseOpt = None,
    html: Annotated[
        Path | None, typer.Option(help="Write the scene as one HTML file and quit.")
    ] = None,
    scene: Annotated[
        Path | None,
        typer.Option(help="A scene file (TOML, mm and deg) to draw; bodies in collision red."),
    ] = None,
    margin: MarginOpt = DEFAULTS.margin,
) -> None:
    """Show a robot in meshcat (127.0.0.1) in a given configuration (and a scene)."""
    from mmagents.viz import Viewer

    check_output_file("--html", html)
    check_apart({"--html": html}, {"robot's URDF": robot_file(robot), "--scene": scene})
    request = SolveRequest(
        robot=robot,
        mobile_base=mobile_base,
        ee_frame=ee_frame,
        configuration=numbers_of("configuration", config, None, "[deg]"),
        base=numbers_of("base", base, 3, "X [mm] Y [mm] THETA [deg]"),
        scene=None if scene is None else str(scene),
        options=SolveOptions(margin=margin),
    )
    model = request.load_robot()
    state = model.state(*request.start(model))
    world = request.world(model)
    with Viewer(model) as viewer:
        viewer.show(state)
        if world is not None:
            viewer.show_scene(world.scene)
            contact = viewer.show_contact(world, state)
            if contact is not None:
                typer.echo(contact, err=True)
        viewer.frame_view([m_to_mm(model.effector(state))])
        if html is not None:
            viewer.save_html(html)
            typer.echo(f"wrote {html}")
        else:
            _wait(viewer.url)
