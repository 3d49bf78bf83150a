"""``mmagents agents server`` and ``agents serve``: an XMPP server, a robot's agents on it."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer

from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import atomic_write

from .app import EeFrameOpt, MobileBaseOpt, RobotOpt, app, check_output_file, reports_errors
from .solve_target import read_password


def password_file_option(whose: str) -> Any:
    """The ``--password-file`` option: a file holding ``whose`` password, else the variable's."""
    return typer.Option(help=f"A file holding {whose} password (default: $MMAGENTS_XMPP_PASSWORD).")


agents_app = typer.Typer(
    help="Control agents served apart from the solver (SPADE over XMPP).",
    rich_markup_mode=None,
    no_args_is_help=True,
)
app.add_typer(agents_app, name="agents")


@agents_app.command("server")
@reports_errors
def server(
    port: Annotated[int, typer.Option(help="The client port.")] = 5222,
    host: Annotated[
        str,
        typer.Option(help="The one address to listen on; another machine's agents need a LAN one."),
    ] = "127.0.0.1",
    password_file: Annotated[Path | None, password_file_option("the platform's")] = None,
    kind: Annotated[
        str,
        typer.Option(
            "--server",
            help="'embedded' (SPADE's pyjabber) or 'prosody' (Debian's "
            "Prosody, configured for this run: apt-get install prosody).",
        ),
    ] = "embedded",
    robot: Annotated[
        str | None,
        typer.Option(
            help="With --server prosody: create this robot's team's accounts up front (a "
            "bundled name or a URDF path)."
        ),
    ] = None,
    team: Annotated[
        str | None, typer.Option(help="With --robot: the team's name (default: the robot's).")
    ] = None,
    ca_out: Annotated[
        Path | None,
        typer.Option(
            help="Write the run's CA certificate here, for the clients' --ca (default: it "
            "stays in the run's folder, removed at the end; its path is printed)."
        ),
    ] = None,
) -> None:
    """Run an XMPP server for agents served apart, until stopped.

    Only the platform's password ($MMAGENTS_XMPP_PASSWORD or --password-file) can create an
    account: give every side the same one. The server's certificate is signed by a CA made
    for the run; clients check it with --ca and the file this prints (or --ca-out writes).
    Ctrl-C, SIGTERM or SIGHUP stop the server and remove its folder.
    """
    from mmagents.xmpp.prosody import ProsodyServer
    from mmagents.xmpp.server import EmbeddedServer

    if not 0 < port < 65536:
        raise InvalidInput("--port", port, "a TCP port, 1-65535")
    if kind not in SERVERS:
        raise InvalidInput("--server", kind, f"one of: {', '.join(SERVERS)}")
    check_output_file("--ca-out", ca_out)
    secret = platform_password(password_file)
    started: EmbeddedServer | ProsodyServer
    if kind == "prosody":
        started = ProsodyServer(port, host, secret, team_accounts(robot, team))
    else:
        started = EmbeddedServer(port, host, secret)
    with started as embedded:
        ca = embedded.ca_file
        if ca_out is not None:
            with atomic_write(ca_out, "wb") as stream:
                stream.write(ca.read_bytes())
            ca = ca_out
        typer.echo(f"XMPP server on {embedded.address} (Ctrl-C stops)")
        typer.echo(f"its CA certificate: {ca} (clients: --ca {ca})")
        try:
            code = embedded.wait()
        except KeyboardInterrupt:
            typer.echo("stopped", err=True)
            return
    if code:
        raise typer.Exit(code=1)


#: The XMPP servers ``agents server`` runs.
SERVERS = ("embedded", "prosody")


def team_accounts(robot: str | None, team: str | None) -> list[str]:
    """The JIDs' local parts of a robot's team (none without a robot)."""
    if robot is None:
        return []
    from mmagents.agents.team import TeamPlan
    from mmagents.robot.robot import Robot
    from mmagents.xmpp.runtime import agent_jid

    model = Robot.load(robot)
    name = team or model.name
    return [agent_jid(name, agent, "x").partition("@")[0] for agent in TeamPlan.of(model).names]


def platform_password(path: Path | None) -> str:
    """The platform's password: from ``path``, else $MMAGENTS_XMPP_PASSWORD.

    Raises:
        InvalidInput: neither gives one.
    """
    from mmagents.xmpp.server import PASSWORD_VARIABLE

    secret = read_password(path) or os.environ.get(PASSWORD_VARIABLE)
    if not secret:
        raise InvalidInput(
            "--password-file", "(none)", f"the accounts' password in a file or ${PASSWORD_VARIABLE}"
        )
    return secret


@agents_app.command("serve")
@reports_errors
def serve(
    xmpp: Annotated[str, typer.Option(help="The XMPP server, HOST:PORT.")],
    robot: RobotOpt = "robuter_ulm",
    mobile_base: MobileBaseOpt = False,
    ee_frame: EeFrameOpt = None,
    agent: Annotated[
        list[str] | None,
        typer.Option(help="Serve this agent (repeat the option); default: every agent."),
    ] = None,
    team: Annotated[
        str | None, typer.Option(help="The team's name on the platform (default: the robot's).")
    ] = None,
    password_file: Annotated[Path | None, password_file_option("the accounts'")] = None,
    ca: Annotated[
        Path | None,
        typer.Option(
            help="A CA certificate file (PEM) the server's certificate is checked with, "
            "besides the system's: the one 'agents server' prints. The password goes only to "
            "a server it trusts, whose certificate names the HOST of --xmpp."
        ),
    ] = None,
    insecure: Annotated[
        bool,
        typer.Option(
            help="Accept any server certificate (warned: the password goes to whoever answers)."
        ),
    ] = False,
) -> None:
    """Serve a robot's Control agents (all, or those named) on the platform until Ctrl-C.

    Each keeps its own robot model and DKM; the footsteps come with each solve's CFP, so one
    served team serves any solve. Solve with: mmagents solve-target --runtime spade --xmpp
    HOST:PORT --remote-agents. Started again, it takes its agents' accounts over (an older
    process serving them stops); it exits 2, naming the server, once that server has gone.
    """
    from mmagents.agents.team import TeamPlan
    from mmagents.robot.robot import Robot
    from mmagents.xmpp.runtime import serve as serve_agents
    from mmagents.xmpp.server import check_reachable
    from mmagents.xmpp.tls import Trust

    trust = Trust.of(ca, insecure)
    model = Robot.load(robot, mobile_base=mobile_base, ee_frame=ee_frame)
    names = TeamPlan.of(model).names
    unknown = [name for name in agent or () if name not in names]
    if unknown:
        raise InvalidInput("--agent", unknown[0], f"one of: {', '.join(names)}")
    secret = platform_password(password_file)
    check_reachable(xmpp)

    def ready(jids: list[str]) -> None:
        typer.echo(f"serving {len(jids)} agents on {xmpp}: {', '.join(jids)} (Ctrl-C stops)")

    try:
        serve_agents(model, xmpp, secret, agent or names, team, ready=ready, trust=trust)
    except KeyboardInterrupt:
        typer.echo("stopped", err=True)
