"""``mmagents inspect`` and ``mmagents check-tasks``."""

from __future__ import annotations

import math

import typer

from mmagents.agents.team import TeamPlan
from mmagents.foundation.errors import printable
from mmagents.foundation.units import joint_from_si, m_to_mm
from mmagents.problem.paper import PAPER_TASKS
from mmagents.robot.robot import Robot
from mmagents.robot.workspace import z_range

from .app import EeFrameOpt, MobileBaseOpt, RobotArg, app, reports_errors


def _line(text: str) -> None:
    """Print one line of a summary, each control character in its names escaped."""
    typer.echo(printable(text))


def _limit(value: float, unit: str) -> str:
    if math.isinf(value):
        return "-inf" if value < 0 else "inf"
    return f"{joint_from_si('prismatic' if unit == 'mm' else 'revolute', value):.1f}"


@app.command()
@reports_errors
def inspect(
    robot: RobotArg, mobile_base: MobileBaseOpt = False, ee_frame: EeFrameOpt = None
) -> None:
    """Print a robot's joints, limits, frames, agents, workspace heights, default start and DKM."""
    model = Robot.load(robot, mobile_base=mobile_base, ee_frame=ee_frame)
    _line(f"robot: {model.name}  ({model.urdf_path})")
    if model.base is not None:
        origin = "added by mmagents" if model.base.added else "from the URDF"
        _line(
            f"mobile base: planar joint {model.base.name!r} ({origin}), "
            f"q[{model.base.idx_q}:{model.base.idx_q + 4}] = (x, y, cos theta, sin theta)"
        )
    else:
        _line("mobile base: none (use --mobile-base to add one)")
    _line(f"actuated joints ({len(model.joints)}):")
    _line(f"  {'#':>2}  {'name':<28} {'kind':<10} {'q idx':>5} {'lower':>9} {'upper':>9}  unit")
    for index, joint in enumerate(model.joints, start=1):
        _line(
            f"  {index:>2}  {joint.name:<28} {joint.kind:<10} {joint.idx_q:>5} "
            f"{_limit(joint.lower, joint.unit):>9} {_limit(joint.upper, joint.unit):>9}"
            f"  {joint.unit}"
        )
    for passive in model.passive_joints:
        _line(f"  not driven: {passive.name} ({passive.reason}), held at its neutral value")
    _line(f"end-effector frame: {model.ee_frame}")
    team = TeamPlan.of(model)
    names = ", ".join(team.names)
    _line(f"agents: supervisor + {len(team.names)} control agents: {names}")
    if team.idle:
        _line(f"  off the effector chain, no agent: {', '.join(team.idle)}")
    z_min, z_max = z_range(model)
    low, high = m_to_mm((z_min, z_max))
    _line(f"workspace heights: z in [{low:.1f}, {high:.1f}] mm")
    _line(f"frames ({len(model.frame_names)}): {', '.join(model.frame_names)}")
    start = model.neutral_state()
    how = "each joint at zero"
    if model.mid_limit_joints:
        how += f"; mid-limit where zero is outside the limits ({', '.join(model.mid_limit_joints)})"
    values = ", ".join(
        f"{j.name} {v:g} {j.unit}"
        for j, v in zip(model.joints, model.configuration_deg(start), strict=True)
    )
    _line(f"default start ({how}): {values or 'no joints'}")
    base = ", base at the origin" if model.base is not None else ""
    x, y, z = m_to_mm(model.effector(start))
    _line(f"DKM at the default start{base}: ({x:.4f}, {y:.4f}, {z:.4f}) mm")
    _collision_bodies(model)


def _collision_bodies(model: Robot) -> None:
    """The collision bodies a scene is checked against, and the self pairs left out."""
    from mmagents.scene.collisions import World
    from mmagents.scene.scene import WorldSpec

    world = World.of(model, WorldSpec.of())
    if not world.bodies:
        _line("collision bodies: none (the URDF has no <collision>: scenes see nothing)")
        return
    names = list(dict.fromkeys(world.labels[: world.bodies]))
    _line(f"collision bodies ({world.bodies}, on {len(names)} links): {', '.join(names)}")
    left = ", ".join(world.excluded) or "none"
    _line(f"  self pairs in contact at the default start, not checked: {left}")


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
