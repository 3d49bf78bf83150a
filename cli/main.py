"""``mmagents``: inspect robots and check the paper's tasks from the shell."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Annotated, ParamSpec, TypeVar

import typer

from mmagents.errors import MMAgentsError
from mmagents.robot import Robot
from mmagents.tasks import PAPER_TASKS

app = typer.Typer(
    add_completion=False,
    pretty_exceptions_enable=False,
    no_args_is_help=True,
    help="Multi-agent kinematic control of mobile manipulators.",
)

P = ParamSpec("P")
R = TypeVar("R")


def reports_errors(command: Callable[P, R]) -> Callable[P, R]:
    """Turn an MMAgentsError into one line on stderr and exit code 2."""

    @functools.wraps(command)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return command(*args, **kwargs)
        except MMAgentsError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=2) from None

    return wrapper


RobotArg = Annotated[
    str, typer.Argument(help="A bundled robot name (e.g. robuter_ulm) or a URDF path.")
]
MobileBaseOpt = Annotated[
    bool, typer.Option("--mobile-base", help="Put a planar base under a fixed-base robot.")
]
EeFrameOpt = Annotated[
    str | None, typer.Option("--ee-frame", help="End-effector frame (default: the chain's tip).")
]


def _limit(value: float, unit: str) -> str:
    if math.isinf(value):
        return "-inf" if value < 0 else "inf"
    return f"{value * 1000:.1f}" if unit == "mm" else f"{math.degrees(value):.1f}"


@app.command()
@reports_errors
def inspect(
    robot: RobotArg, mobile_base: MobileBaseOpt = False, ee_frame: EeFrameOpt = None
) -> None:
    """Print a robot's joints, limits, frames and its DKM at the zero configuration."""
    model = Robot.load(robot, mobile_base=mobile_base, ee_frame=ee_frame)
    typer.echo(f"robot: {model.name}  ({model.urdf_path})")
    if model.base is not None:
        origin = "added by mmagents" if model.base.added else "from the URDF"
        typer.echo(
            f"mobile base: planar joint {model.base.name!r} ({origin}), "
            f"q[{model.base.idx_q}:{model.base.idx_q + 4}] = (x, y, cos theta, sin theta)"
        )
    else:
        typer.echo("mobile base: none (use --mobile-base to add one)")
    typer.echo(f"actuated joints ({len(model.joints)}):")
    typer.echo(
        f"  {'#':>2}  {'name':<28} {'kind':<10} {'q idx':>5} {'lower':>9} {'upper':>9}  unit"
    )
    for index, joint in enumerate(model.joints, start=1):
        typer.echo(
            f"  {index:>2}  {joint.name:<28} {joint.kind:<10} {joint.idx_q:>5} "
            f"{_limit(joint.lower, joint.unit):>9} {_limit(joint.upper, joint.unit):>9}  "
            f"{joint.unit}"
        )
    for passive in model.passive_joints:
        typer.echo(f"  not driven: {passive.name} ({passive.reason}), held at its neutral value")
    typer.echo(f"end-effector frame: {model.ee_frame}")
    typer.echo(f"frames ({len(model.frame_names)}): {', '.join(model.frame_names)}")
    x, y, z = model.dkm()
    typer.echo(f"DKM at the zero configuration, base at the origin: ({x:.4f}, {y:.4f}, {z:.4f}) mm")


@app.command("check-tasks")
@reports_errors
def check_tasks() -> None:
    """Recompute the paper's Table 2 f_Obj_Init on the bundled RobuTER/ULM and print residuals."""
    model = Robot.load("robuter_ulm")
    typer.echo(
        f"{'task':>4}  {'f_Obj_Init paper [mm]':>22}  {'ours [mm]':>12}  {'residual [mm]':>14}"
    )
    worst = 0.0
    for task in PAPER_TASKS:
        ours = model.f_obj(task.target, task.base, task.configuration)
        residual = ours - task.f_obj_init
        worst = max(worst, abs(residual))
        typer.echo(f"{task.number:>4}  {task.f_obj_init:>22.4f}  {ours:>12.4f}  {residual:>+14.6f}")
    typer.echo(f"largest |residual|: {worst:.6f} mm (Table 2 prints 4 decimals)")


def main() -> None:
    """Entry point of the ``mmagents`` console script."""
    app()
