"""``mmagents solve-target``: drive a robot's effector to a target and report the Solution."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from mmagents.adapters.inputs import SolveRequest, numbers_of, parse_footsteps, parse_names
from mmagents.foundation import files
from mmagents.foundation.errors import InvalidInput, printable
from mmagents.motion.timing import (
    DEFAULT_JOINT_VELOCITY,
    DEFAULT_MAX_ACCELERATION,
    Limits,
    Trajectory,
    timed,
    write_trajectory,
)
from mmagents.problem.solution import Solution
from mmagents.problem.spec import DEFAULTS, SolveOptions, positive
from mmagents.robot.robot import Robot
from mmagents.robot.rotations import FREE_AXES
from mmagents.solving.trace import write_jsonl

from .app import (
    EXIT_UNREACHABLE,
    BaseOpt,
    ConfigOpt,
    EeFrameOpt,
    MarginOpt,
    MobileBaseOpt,
    RobotOpt,
    app,
    check_output_file,
    reports_errors,
)
from .progress import SolveProgress, on_terminal
from .view import show_solution

#: An option given as text, or not given.
OptionalText = str | None


@app.command("solve-target")
@reports_errors
def solve_target(
    robot: RobotOpt = "robuter_ulm",
    mobile_base: MobileBaseOpt = False,
    task: Annotated[
        int | None, typer.Option(help="A paper task, 1-5: its target, configuration and base.")
    ] = None,
    target: Annotated[OptionalText, typer.Option(help="X Y Z [mm], in the world frame.")] = None,
    rpy: Annotated[
        OptionalText,
        typer.Option(
            help="ROLL PITCH YAW [deg]: make the target a pose, the effector turned so "
            "(URDF's rpy, R = Rz(yaw) Ry(pitch) Rx(roll), in the world frame)."
        ),
    ] = None,
    quat: Annotated[
        OptionalText, typer.Option(help="W X Y Z: the pose target's orientation as a quaternion.")
    ] = None,
    epsilon_rot: Annotated[
        float | None,
        typer.Option(
            help="With --rpy or --quat: stop when the orientation error < this [deg] "
            f"(default: {DEFAULTS.epsilon_rot:g})."
        ),
    ] = None,
    pose_weight: Annotated[
        float | None,
        typer.Option(
            help="With --rpy or --quat: how many mm of position error weigh as one radian of "
            "orientation error in the agents' cost [mm/rad] (default: the robot's own, the "
            "longest lever of its last three revolute joints)."
        ),
    ] = None,
    free_axis: Annotated[
        OptionalText,
        typer.Option(
            help=f"With --rpy or --quat: an axis of the effector's frame ({', '.join(FREE_AXES)}) "
            "the tool is free to turn about (a drill, a suction cup): only that axis is aimed, "
            "and the orientation error is the angle between it and the target's."
        ),
    ] = None,
    config: ConfigOpt = None,
    base: BaseOpt = None,
    footsteps: Annotated[
        OptionalText,
        typer.Option(
            help="J T R: joint [deg], translation [mm], rotation [deg]; or 'adaptive' or "
            "'fuzzy' (optionally followed by J T R, the starting steps); or 'exact' (each "
            "agent moves to the minimum of f_Obj along its own axis)."
        ),
    ] = None,
    epsilon: Annotated[
        float, typer.Option(help="Stop when f_Obj < epsilon [mm].")
    ] = DEFAULTS.epsilon,
    max_iterations: Annotated[
        int, typer.Option(help="Stop after this many accepted moves [iterations].")
    ] = DEFAULTS.max_iterations,
    broken: Annotated[
        OptionalText, typer.Option(help="Broken agents: joint names, 1-based indices, or base.")
    ] = None,
    ee_frame: EeFrameOpt = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the Solution as one JSON object.")
    ] = False,
    trace: Annotated[
        Path | None,
        typer.Option(help="Write every message to FILE as JSON lines (values in [mm], [deg])."),
    ] = None,
    view: Annotated[
        bool, typer.Option(help="Play the solve in meshcat (127.0.0.1); Enter quits.")
    ] = False,
    html: Annotated[
        Path | None,
        typer.Option(help="Write the scene and animation as one HTML file (needs the viz extra)."),
    ] = None,
    restarts: Annotated[
        int | None,
        typer.Option(
            help="When a solve ends short of epsilon, start again from a random state within "
            "the limits, up to N times, and keep the best (default: none for fixed, "
            "adaptive and fuzzy footsteps, 8 for exact)."
        ),
    ] = None,
    seed: Annotated[int, typer.Option(help="The restarts' random seed.")] = DEFAULTS.seed,
    runtime: Annotated[
        str,
        typer.Option(
            help="Where the agents run: 'local' (in this process: compiled where the core "
            "runs them, else the Python agents), 'python' (the Python agents in this process, "
            "the reference), 'compiled' (the compiled core; refused where it is not built) "
            "or 'spade' (SPADE agents over XMPP; needs the spade extra)."
        ),
    ] = "local",
    xmpp: Annotated[
        OptionalText,
        typer.Option(
            help="With --runtime spade: the XMPP server HOST:PORT (default: an embedded one "
            "on 127.0.0.1 for this solve). The password comes from $MMAGENTS_XMPP_PASSWORD "
            "or --password-file."
        ),
    ] = None,
    password_file: Annotated[
        Path | None,
        typer.Option(help="With --xmpp: a file holding the accounts' password (first line)."),
    ] = None,
    remote_agents: Annotated[
        bool,
        typer.Option(
            help="With --xmpp: start no agent here; call those served by 'mmagents agents serve'."
        ),
    ] = False,
    ca: Annotated[
        Path | None,
        typer.Option(
            help="With --xmpp: a CA certificate file (PEM) the server's certificate is checked "
            "with, besides the system's: the one 'agents server' prints. The password goes "
            "only to a server it trusts, whose certificate names the HOST of --xmpp."
        ),
    ] = None,
    insecure: Annotated[
        bool,
        typer.Option(
            help="With --xmpp: accept any server certificate (warned: the password goes to "
            "whoever answers)."
        ),
    ] = False,
    team: Annotated[
        OptionalText,
        typer.Option(help="With --remote-agents: the served team's name (default: the robot's)."),
    ] = None,
    scene: Annotated[
        Path | None,
        typer.Option(
            help="A scene file (TOML: boxes, spheres, cylinders in [mm], [deg]) the robot "
            "keeps clear of."
        ),
    ] = None,
    margin: MarginOpt = DEFAULTS.margin,
    self_collision: Annotated[
        bool,
        typer.Option(
            "--self-collision/--no-self-collision",
            help="With --scene: keep the robot clear of itself too.",
        ),
    ] = DEFAULTS.self_collision,
    srdf: Annotated[
        Path | None,
        typer.Option(
            help="With --scene: an SRDF file whose disabled pairs are not checked for "
            "self-collision (default: the pairs in contact at the default start)."
        ),
    ] = None,
    round_timeout: Annotated[
        float | None,
        typer.Option(
            help="How long the supervisor waits for a round's answers [s] before it marks an "
            "agent failed (default: none locally, 10 s with --runtime spade)."
        ),
    ] = None,
    trajectory: Annotated[
        Path | None,
        typer.Option(
            help="Write the motion timed within the robot's limits to FILE: JSON as ROS's "
            "JointTrajectory has it (joint_names, points of positions, velocities, "
            "accelerations, time_from_start; SI: rad or m, s), or CSV if FILE ends in .csv."
        ),
    ] = None,
    velocity_scale: Annotated[
        float,
        typer.Option(
            help="With --trajectory: a fraction in (0, 1] of the URDF's velocity limits [1]."
        ),
    ] = 1.0,
    max_acceleration: Annotated[
        float,
        typer.Option(
            help="With --trajectory: every joint's acceleration limit [rad/s^2, or m/s^2 for a "
            "prismatic joint]."
        ),
    ] = DEFAULT_MAX_ACCELERATION,
    sample_period: Annotated[
        float,
        typer.Option(help="With --trajectory: the time between the file's points [s]."),
    ] = 0.01,
) -> None:
    """Drive the end-effector to a target with the paper's agents.

    Exit codes: 0 the solve ran (reached, no improving move, iteration limit, stalled); 2 bad
    input; 3 target unreachable (its height is outside the workspace's); 1 an internal
    error.
    """
    given = dict(locals())
    _check_given(given)
    request = _request(given)
    model = request.load_robot()
    limits = None if trajectory is None else _limits(model, velocity_scale, max_acceleration)
    positive("sample_period", sample_period, "[s]")
    secret = read_password(password_file)
    with SolveProgress() as progress:
        solution = request.run(
            model,
            progress=None if as_json or not on_terminal() else progress,
            password=secret,
            ca=None if ca is None else str(ca),
            insecure=insecure,
        )
    if trace is not None:
        write_jsonl(solution.trace, trace)
    timed_motion = None
    if trajectory is not None and limits is not None:
        start = request.problem(model).start
        timed_motion = timed(
            model, solution, start=start, world=request.world(model), limits=limits
        )
        write_trajectory(timed_motion, trajectory, sample_period)
    if as_json:
        summary = solution.summary()
        if timed_motion is not None:
            summary["trajectory"] = {"file": str(trajectory), **timed_motion.summary()}
        typer.echo(json.dumps(summary))
    else:
        _print_summary(model, solution, trace)
        if timed_motion is not None:
            _print_motion(timed_motion, trajectory)
    if view or html is not None:
        target_mm, world = request.target_mm(), request.world(model)
        show_solution(
            model,
            solution,
            target_mm,
            view=view,
            html=html,
            quiet=as_json,
            world=world,
            motion=timed_motion,
        )
    if solution.status.value == "unreachable":
        raise typer.Exit(code=EXIT_UNREACHABLE)


def _limits(model: Robot, velocity_scale: float, max_acceleration: float) -> Limits:
    """The limits a --trajectory keeps to, checked before the solve."""
    return Limits.of(model, velocity_scale=velocity_scale, max_acceleration=max_acceleration)


def _print_motion(motion: Trajectory, path: Path | None) -> None:
    summary = motion.summary()
    _line(
        f"  trajectory: {summary['duration_s']:.3f} s over {summary['segments']} segments "
        f"(the agents' own path: {summary['unsmoothed_duration_s']:.3f} s), written to {path}"
    )
    if motion.limits.defaulted:
        _line(
            "  no velocity limit in the URDF for "
            f"{', '.join(motion.limits.defaulted)}: {DEFAULT_JOINT_VELOCITY:g} rad/s (or m/s) used"
        )


def _check_given(given: dict[str, Any]) -> None:
    """Refuse, before any work, bad output paths and options that would be ignored."""
    trace, html, trajectory = given["trace"], given["html"], given["trajectory"]
    check_output_file("--trace", trace)
    check_output_file("--html", html)
    check_output_file("--trajectory", trajectory)
    if trajectory is None:
        for name, default in (
            ("velocity_scale", 1.0),
            ("max_acceleration", DEFAULT_MAX_ACCELERATION),
            ("sample_period", 0.01),
        ):
            if given[name] != default:
                option = "--" + name.replace("_", "-")
                raise InvalidInput(name, given[name], f"no {option} without --trajectory")
    _check_options(
        given["runtime"],
        given["xmpp"],
        given["password_file"],
        given["rpy"] or given["quat"],
        {k: given[k] for k in ("epsilon_rot", "pose_weight", "free_axis")},
    )
    files.check_apart(
        {"--trace": trace, "--html": html, "--trajectory": trajectory},
        {
            "robot's URDF": files.robot_file(given["robot"]),
            "--scene": given["scene"],
            "--srdf": given["srdf"],
            "--password-file": given["password_file"],
        },
    )


def _request(given: dict[str, Any]) -> SolveRequest:
    """The solve the command's options describe, their text parsed.

    The problem's options are the :class:`~mmagents.SolveOptions` of the same names.
    """
    options = {
        name: given[name]
        for name in ("epsilon", "max_iterations", "restarts", "seed", "pose_weight", "free_axis")
    }
    if given["rpy"] is not None and given["quat"] is not None:  # named as typed
        raise InvalidInput("quat", given["quat"], "no --quat with --rpy (one orientation)")
    epsilon_rot = given["epsilon_rot"]
    scene, srdf = given["scene"], given["srdf"]
    return SolveRequest(
        robot=given["robot"],
        mobile_base=given["mobile_base"],
        ee_frame=given["ee_frame"],
        task=given["task"],
        target=numbers_of("target", given["target"], 3, "[mm]"),
        configuration=numbers_of("configuration", given["config"], None, "[deg]"),
        base=numbers_of("base", given["base"], 3, "X [mm] Y [mm] THETA [deg]"),
        rpy=numbers_of("rpy", given["rpy"], 3, "ROLL PITCH YAW [deg]"),
        quat=numbers_of("quat", given["quat"], 4, "W X Y Z"),
        scene=None if scene is None else str(scene),
        options=SolveOptions(
            **options,
            epsilon_rot=DEFAULTS.epsilon_rot if epsilon_rot is None else epsilon_rot,
            margin=given["margin"],
            self_collision=given["self_collision"],
            srdf=None if srdf is None else str(srdf),
        ),
        footsteps=parse_footsteps(given["footsteps"]),
        broken=tuple(parse_names(given["broken"])),
        trace=given["trace"] is not None,
        runtime=given["runtime"],
        xmpp=given["xmpp"],
        remote_agents=given["remote_agents"],
        team=given["team"],
        round_timeout=given["round_timeout"],
    )


def read_password(path: Path | None) -> str | None:
    """The first line of a password file, or None without one."""
    return None if path is None else files.read_password(path, "--password-file")


def _line(text: str) -> None:
    """Print one line of the summary, each control character in its names escaped."""
    typer.echo(printable(text))


def _print_summary(model: Robot, solution: Solution, trace: Path | None) -> None:
    _line(f"{model.name}: {solution.status.description}")
    z_min, z_max = solution.z_range_mm
    if solution.status.value == "unreachable":
        _line(
            f"  the target's height is outside the workspace heights [{z_min:.1f}, {z_max:.1f}] mm"
        )
    _line(
        f"  f_Obj {solution.f_obj_init_mm:.4f} -> {solution.f_obj_mm:.4f} mm "
        f"(epsilon {solution.epsilon_mm:g} mm), {solution.iterations} iterations"
    )
    if solution.pose is not None:
        pose = solution.pose
        _line(
            f"  orientation error {pose.orientation_error_init_deg:.4f} -> "
            f"{pose.orientation_error_deg:.4f} deg (epsilon {pose.epsilon_rot_deg:g} deg; "
            f"weight {pose.weight_mm_per_rad:.1f} mm/rad"
            + ("" if pose.free_axis is None else f"; free about its {pose.free_axis} axis")
            + ")"
        )
    if solution.min_distance_mm is not None:
        _line(f"  least clearance along the path: {solution.min_distance_mm:.1f} mm")
    if solution.restarts:
        _line(f"  restarts: {solution.restarts} (the best attempt is shown; iterations count all)")
    moves = ", ".join(f"{name} {count}" for name, count in solution.moves.items()) or "none"
    _line(f"  moves per agent: {moves}")
    if solution.broken:
        _line(f"  broken (never moved): {', '.join(solution.broken)}")
    if solution.failed:
        failures = "; ".join(f"{f.agent} (round {f.round}: {f.reason})" for f in solution.failed)
        _line(f"  failed agents ({len(solution.failed)}): {failures}")
    x, y, z = solution.effector_mm
    _line(f"  effector: ({x:.3f}, {y:.3f}, {z:.3f}) mm")
    if solution.pose is not None:
        roll, pitch, yaw = solution.pose.effector_rpy_deg
        _line(f"  effector rpy: ({roll:.3f}, {pitch:.3f}, {yaw:.3f}) deg")
    if solution.base is not None:
        bx, by, bt = solution.base
        _line(f"  base: x {bx:.3f} mm, y {by:.3f} mm, theta {bt:.3f} deg")
    values = zip(solution.joint_names, solution.configuration, solution.joint_units, strict=True)
    _line(f"  configuration: {', '.join(f'{n} {v:.3f} {u}' for n, v, u in values)}")
    _line(f"  wall time: {solution.wall_time_s:.3f} s")
    if trace is not None:
        _line(f"  trace: {sum(solution.message_counts.values())} messages written to {trace}")


def _check_options(
    runtime: str,
    xmpp: str | None,
    password_file: Path | None,
    orientation: OptionalText,
    pose_options: dict[str, object],
) -> None:
    """Refuse, before any work, options that would be ignored or a password that is empty.

    ``--epsilon-rot``, ``--pose-weight`` and ``--free-axis`` given without ``--rpy`` or
    ``--quat``;
    ``--password-file`` without ``--xmpp``; with
    ``--runtime spade --xmpp``, no ``--password-file`` and ``$MMAGENTS_XMPP_PASSWORD``
    unset or blank.

    Raises:
        InvalidInput: naming the option or the variable.
    """
    import os

    from mmagents.foundation.errors import InvalidInput

    if orientation is None:
        for name, value in pose_options.items():
            option = "--" + name.replace("_", "-")
            if value is not None:
                raise InvalidInput(option, value, "none without --rpy or --quat (a pose target)")
    if password_file is not None and xmpp is None:
        raise InvalidInput(
            "--password-file",
            str(password_file),
            "none without --xmpp HOST:PORT (an embedded server makes its own password)",
        )
    if runtime == "spade" and xmpp is not None and password_file is None:
        from mmagents.xmpp.server import PASSWORD_VARIABLE  # the XMPP modules only for SPADE

        secret = os.environ.get(PASSWORD_VARIABLE)
        if secret is None or not secret.strip():
            raise InvalidInput(
                f"${PASSWORD_VARIABLE}",
                "(unset)" if secret is None else secret,
                f"the accounts' password for --xmpp {xmpp}, not empty (or --password-file FILE)",
                field="password",
            )
