"""``mmagents track``: follow a path of targets, each solved from the last, and time the motion."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from mmagents.adapters.inputs import RobotSpec, parse_footsteps
from mmagents.foundation import files
from mmagents.foundation.errors import InvalidInput, printable
from mmagents.motion.timing import DEFAULT_MAX_ACCELERATION, Limits, write_trajectory
from mmagents.motion.tracking import (
    DEFAULT_BUDGET,
    DEFAULT_PERIOD_S,
    Tracked,
    Tracking,
    read_targets,
    track,
)
from mmagents.problem.spec import DEFAULTS, SolveOptions
from mmagents.scene import Scene

from .app import (
    EeFrameOpt,
    MarginOpt,
    MobileBaseOpt,
    RobotOpt,
    app,
    check_output_file,
    reports_errors,
)


@app.command("track")
@reports_errors
def track_command(
    robot: RobotOpt = "robuter_ulm",
    path: Annotated[
        Path,
        typer.Option(
            help="The targets: CSV with a header row x,y,z [mm] (and roll,pitch,yaw [deg] for "
            'poses), or JSON (a list of {"position_mm": [x, y, z], "rpy_deg": [r, p, y]}).'
        ),
    ] = Path("targets.csv"),
    mobile_base: MobileBaseOpt = False,
    ee_frame: EeFrameOpt = None,
    footsteps: Annotated[
        str, typer.Option(help="The agents' footsteps: 'exact', or J B R [deg, mm, deg].")
    ] = "exact",
    max_iterations: Annotated[
        int, typer.Option(help="The budget of accepted moves a target [iterations].")
    ] = DEFAULT_BUDGET,
    max_seconds: Annotated[
        float | None,
        typer.Option(help="A time budget a target, its retries included [s]; default none."),
    ] = None,
    epsilon: Annotated[float, typer.Option(help="A target is reached within this [mm].")] = (
        DEFAULTS.epsilon
    ),
    epsilon_rot: Annotated[
        float, typer.Option(help="A pose's orientation is reached within this [deg].")
    ] = DEFAULTS.epsilon_rot,
    period: Annotated[
        float,
        typer.Option(
            help="The targets' spacing in time [s]: a flip is a joint that moved between two "
            "targets by more than its velocity limit allows over it."
        ),
    ] = DEFAULT_PERIOD_S,
    scene: Annotated[
        Path | None, typer.Option(help="A scene file (TOML) the robot keeps clear of.")
    ] = None,
    margin: MarginOpt = DEFAULTS.margin,
    srdf: Annotated[
        Path | None,
        typer.Option(help="With --scene: an SRDF whose disabled pairs are not checked."),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print every target's figures as one JSON object.")
    ] = False,
    trajectory: Annotated[
        Path | None,
        typer.Option(
            help="Write the timed motion through every target to FILE (JSON as JointTrajectory "
            "has it, SI; CSV if FILE ends in .csv)."
        ),
    ] = None,
    velocity_scale: Annotated[
        float, typer.Option(help="A fraction in (0, 1] of the URDF's velocity limits [1].")
    ] = 1.0,
    max_acceleration: Annotated[
        float, typer.Option(help="Every joint's acceleration limit [rad/s^2, or m/s^2].")
    ] = DEFAULT_MAX_ACCELERATION,
) -> None:
    """Follow a path of targets: each solved from the state the last one ended in.

    Prints each target's f_Obj [mm], orientation error [deg] and solve time, and how many
    targets flipped the configuration. Exit codes: 0 the targets were followed (reached or
    not); 2 bad input; 1 an internal error.
    """
    check_output_file("--trajectory", trajectory)
    files.check_apart(
        {"--trajectory": trajectory},
        {"--path": path, "--scene": scene, "--srdf": srdf, "robot's URDF": files.robot_file(robot)},
    )
    targets = read_targets(path)
    if not targets:
        raise InvalidInput("path", str(path), "at least one target")
    model = RobotSpec(robot, mobile_base, ee_frame).load()
    limits = Limits.of(model, velocity_scale=velocity_scale, max_acceleration=max_acceleration)
    options = SolveOptions(
        epsilon=epsilon,
        epsilon_rot=epsilon_rot,
        scene=None if scene is None else Scene.load(scene),
        margin=margin,
        srdf=None if srdf is None else str(srdf),
    )

    tracking = track(
        model,
        targets,
        footsteps=parse_footsteps(footsteps),
        options=options,
        max_iterations=max_iterations,
        max_seconds=max_seconds,
        period=period,
        trajectory=trajectory is not None,
        limits=limits,
        on_target=None if as_json else _report,
    )
    if trajectory is not None and tracking.trajectory is not None:
        write_trajectory(tracking.trajectory, trajectory)
    if as_json:
        typer.echo(json.dumps(tracking.summary()))
    else:
        _print_tracking(model.name, tracking, trajectory)


def _report(index: int, done: Tracked) -> None:
    """One line a target, as it is solved."""
    record = done.summary()
    angle = record["orientation_error_deg"]
    typer.echo(
        printable(
            f"  target {index + 1}: f_Obj {record['f_obj_mm']:.3f} mm"
            + ("" if angle is None else f", orientation error {angle:.3f} deg")
            + f", {record['iterations']} moves in {record['solve_time_s'] * 1e3:.1f} ms"
            + (", flipped" if record["flipped"] else "")
            + ("" if record["status"] == "reached" else f" ({record['status']})")
        )
    )


def _print_tracking(name: str, tracking: Tracking, trajectory: Path | None) -> None:
    summary = tracking.summary()
    typer.echo(
        printable(
            f"{name}: {len(tracking.targets)} targets, "
            f"{100 * summary['within_1mm_1deg']:.1f} % within 1 mm and 1 deg, "
            f"{tracking.flips} flips, median solve "
            f"{summary['median_solve_time_s'] * 1e3:.1f} ms"
        )
    )
    if tracking.trajectory is not None:
        typer.echo(
            printable(
                f"  trajectory: {tracking.trajectory.duration:.3f} s, written to {trajectory}"
            )
        )
