"""Which runtime a solve's arguments ask for: direct calls, a message bus, or SPADE."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from mmagents.foundation.errors import InvalidInput
from mmagents.problem.spec import positive
from mmagents.runtimes.direct import DirectRuntime
from mmagents.runtimes.messages import BusRuntime

if TYPE_CHECKING:
    from mmagents.robot.robot import Robot
    from mmagents.agents.runtime import Runtime

#: Where the agents run: objects in this process, or SPADE agents over XMPP.
RUNTIMES = ("local", "spade")


#: The longest round timeout [s]: a day (a thread's wait cannot be much longer).
MAX_ROUND_TIMEOUT_S = 86_400.0


def make_runtime(
    robot: Robot,
    kind: str = "local",
    record_trace: bool = False,
    round_timeout: float | None = None,
    xmpp: str | None = None,
    remote_agents: bool = False,
    team: str | None = None,
    password: str | None = None,
    ca: str | Path | None = None,
    insecure: bool = False,
) -> Runtime:
    """The runtime :func:`solve`'s arguments of these names ask for.

    "local" without a trace or a round timeout: rounds as direct calls
    (:class:`~mmagents.runtimes.direct.DirectRuntime`); with either, message by message
    (:class:`~mmagents.runtimes.messages.BusRuntime`, a thread per agent when timed).
    "spade": :class:`~mmagents.xmpp.platform.SpadeRuntime`.

    Raises:
        InvalidInput: an unknown runtime, a round timeout that is not > 0 [s], or a CA
            file or ``insecure`` for another runtime than "spade".
    """
    if kind not in RUNTIMES:
        raise InvalidInput("runtime", kind, f"one of: {', '.join(RUNTIMES)}")
    if kind != "spade" and (ca is not None or insecure):
        what, value = ("ca", str(ca)) if ca is not None else ("insecure", True)
        raise InvalidInput(what, value, "runtime 'spade' with an XMPP server (xmpp=HOST:PORT)")
    if round_timeout is not None:
        positive("round_timeout", round_timeout, "[s], or None")
        if round_timeout > MAX_ROUND_TIMEOUT_S:  # threading's waits take no longer
            raise InvalidInput(
                "round_timeout", round_timeout, f"at most {MAX_ROUND_TIMEOUT_S:g} [s], or None"
            )
    if kind == "spade":
        # SPADE needs the spade extra: imported only when asked for.
        from mmagents.xmpp.platform import SpadePlatform, SpadeRuntime

        platform = SpadePlatform(robot, xmpp, remote_agents, team, password, ca, insecure)
        return SpadeRuntime(platform, record_trace, round_timeout)
    if record_trace or round_timeout is not None:
        return BusRuntime(record=record_trace, timeout=round_timeout)
    return DirectRuntime()
