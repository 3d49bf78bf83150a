"""Where a solve's agents live on SPADE: the server, the agents' hosts, the supervisor's bus."""

from __future__ import annotations

import importlib.util
import os
import uuid
from pathlib import Path
from typing import TYPE_CHECKING

from mmagents.foundation.errors import InvalidInput
from mmagents.runtimes.messages import BusRuntime
from mmagents.xmpp.runtime import AgentHost, XmppBus, agent_jid
from mmagents.xmpp.server import (
    PASSWORD_VARIABLE,
    EmbeddedServer,
    check_reachable,
    parse_address,
)
from mmagents.xmpp.tls import Trust

if TYPE_CHECKING:
    from mmagents.agents.team import TeamPlan
    from mmagents.robot.robot import Robot

#: How long the supervisor waits for a round's answers on the platform, by default [s].
ROUND_TIMEOUT_S = 10.0


class SpadePlatform:
    """SPADE agents over XMPP for one Solver.

    Args:
        robot: the robot.
        xmpp: the XMPP server "HOST:PORT"; None starts an embedded one (127.0.0.1, a free
            port, a random password) for as long as this platform lives.
        remote_agents: call agents served elsewhere instead of starting them here.
        team: the served team's name (default the robot's name).
        password: the accounts' password on ``xmpp`` (default ``$MMAGENTS_XMPP_PASSWORD``).
        ca: with ``xmpp``, a CA file (PEM) the server's certificate is checked against,
            besides the system's trust store: the one ``mmagents agents server`` writes.
            The certificate must also name the server's host; the embedded server's is
            checked with its own CA.
        insecure: with ``xmpp``, accept any certificate (a warning says the password may
            go to a stranger).

    Raises:
        InvalidInput: a bad address, remote agents without a server, no password, a CA
            file that is not one, or ``ca`` or ``insecure`` without ``xmpp``.
        PlatformUnreachable: nothing listens at ``xmpp``, or the embedded server did not start.
    """

    round_timeout = ROUND_TIMEOUT_S

    def __init__(
        self,
        robot: Robot,
        xmpp: str | None = None,
        remote_agents: bool = False,
        team: str | None = None,
        password: str | None = None,
        ca: str | Path | None = None,
        insecure: bool = False,
    ) -> None:
        if importlib.util.find_spec("spade") is None:
            raise InvalidInput(
                "runtime",
                "spade",
                "'local', or install the spade extra: pip install 'mmagents[spade]'",
            )
        self.robot = robot
        self._server: EmbeddedServer | None = None
        self._hosts: list[AgentHost] = []
        if xmpp is None:
            if remote_agents:
                raise InvalidInput(
                    "remote_agents", True, "an XMPP server (xmpp=HOST:PORT) to find them on"
                )
            if ca is not None or insecure:
                raise InvalidInput(
                    "ca" if ca is not None else "insecure",
                    str(ca) if ca is not None else True,
                    "an XMPP server (xmpp=HOST:PORT) to check: the embedded one's is checked "
                    "with its own CA",
                )
            self._server = EmbeddedServer()
            self.address, self.password = self._server.address, self._server.password
            self.trust = Trust.of(self._server.ca_file)
        else:
            parse_address(xmpp)
            self.trust = Trust.of(ca, insecure)
            check_reachable(xmpp)
            secret = password or os.environ.get(PASSWORD_VARIABLE)
            if not secret:
                raise InvalidInput(
                    "password",
                    "(none)",
                    f"the accounts' password in ${PASSWORD_VARIABLE} or a file",
                )
            self.address, self.password = xmpp, secret
        self.remote = remote_agents
        self.team = team or robot.name

    def connect(self, plan: TeamPlan, record: bool) -> XmppBus:
        """Start the plan's hosts here (unless remote) and the supervisor's bus."""
        conversation = uuid.uuid4().hex[:16]
        host, _ = parse_address(self.address)
        name = self.team if self.remote else f"{self.team}.{conversation}"
        try:
            if not self.remote:
                for agent in plan.names:
                    self._hosts.append(
                        AgentHost(self.robot, agent, self.address, self.password, name, self.trust)
                    )
            jids = {agent: agent_jid(name, agent, host) for agent in plan.names}
            return XmppBus(self.address, self.password, conversation, jids, record, self.trust)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        """Log every agent out and stop the embedded server."""
        for host in self._hosts:
            host.close()
        self._hosts.clear()
        if self._server is not None:
            self._server.stop()
            self._server = None


class SpadeRuntime(BusRuntime):
    """The rounds message by message over XMPP, the agents SPADE agents on ``platform``.

    Args:
        platform: where the agents are (started here, or served elsewhere); closed with
            this runtime.
        record: keep every message sent and received in the trace.
        timeout: how long the supervisor waits for a round's answers [s]; default
            :data:`ROUND_TIMEOUT_S`.
    """

    def __init__(
        self, platform: SpadePlatform, record: bool = False, timeout: float | None = None
    ) -> None:
        super().__init__(record=record, timeout=timeout or ROUND_TIMEOUT_S, spawn_agents=False)
        self.platform = platform

    def _open_bus(self, plan: TeamPlan) -> XmppBus:
        """The supervisor's bus to the plan's agents, started here (unless remote)."""
        return self.platform.connect(plan, self._record)

    def close(self) -> None:
        """Log the supervisor and every agent out; stop the embedded server."""
        try:
            super().close()
        finally:
            self.platform.close()
