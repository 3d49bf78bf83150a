"""Which runtime a solve's arguments ask for: direct calls, a message bus, or SPADE."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from mmagents.foundation.errors import InvalidInput
from mmagents.problem.spec import positive
from mmagents.runtimes.compiled import CompiledRuntime, default_runtime
from mmagents.runtimes.direct import DirectRuntime
from mmagents.runtimes.messages import BusRuntime
from mmagents.solving.options import check_options, check_runtime

if TYPE_CHECKING:
    from mmagents.agents.runtime import Runtime
    from mmagents.robot.robot import Robot

#: Where the agents run: in this process (compiled where the core runs them, else the
#: Python agents), the Python agents in this process, the compiled core (refused where it
#: is not built), or SPADE agents over XMPP.
RUNTIMES = ("local", "python", "compiled", "spade")


#: The longest round timeout [s]: a day (a thread's wait cannot be much longer).
MAX_ROUND_TIMEOUT_S = 86_400.0


@dataclass(frozen=True)
class RuntimeOptions:
    """Where a solve's agents run, and what the runtime records: :func:`~mmagents.solve`'s.

    Attributes:
        runtime: "local" (the agents in this process: compiled where the core runs them,
            :class:`~mmagents.runtimes.compiled.CompiledRuntime`, else the Python agents),
            "python" (the Python agents in this process, the reference), "compiled" (the
            core, refused where it is not built; the attempts it does not run go to the
            Python agents)
            or "spade" (SPADE agents over XMPP: ``pip install 'mmagents[spade]'``; see
            ``mmagents.xmpp``).
        record_trace: keep every message in ``Solution.trace``.
        round_timeout: how long the supervisor waits for a round's answers [s]; an agent
            silent for longer is marked failed. Setting it runs the agents on a
            ``ThreadedBus`` (one thread each); None (the default)
            runs them in this thread, where an agent cannot hang.
        xmpp: with "spade", the XMPP server, "HOST:PORT"; None starts an embedded one on
            127.0.0.1 for this solve.
        remote_agents: with "spade", start no Control agent here: call the ones served
            elsewhere (``mmagents agents serve``).
        team: the served team's name on the platform; default the robot's name.
        password: the accounts' password on ``xmpp``; default the environment variable
            ``MMAGENTS_XMPP_PASSWORD``. Never shown (not in the repr).
        ca: with ``xmpp``, a CA file (PEM) the server's certificate is checked against,
            besides the system's trust store (``mmagents agents server`` writes one); the
            password goes only to a server whose certificate is trusted and names its host.
        insecure: with ``xmpp``, accept any certificate (warned).

    Raises:
        InvalidInput: an option of the wrong type, or one the others make it ignore.
    """

    runtime: str = "local"
    record_trace: bool = False
    round_timeout: float | None = None
    xmpp: str | None = None
    remote_agents: bool = False
    team: str | None = None
    password: str | None = field(default=None, repr=False)
    ca: str | Path | None = None
    insecure: bool = False

    def __post_init__(self) -> None:
        check_options(record_trace=self.record_trace, remote_agents=self.remote_agents)
        check_options(xmpp=self.xmpp, team=self.team, password=self.password)
        check_runtime(self.runtime, self.xmpp, self.remote_agents, self.team, self.password)


#: The runtime's options, as :class:`RuntimeOptions` declares them.
RUNTIME_OPTION_NAMES = tuple(f.name for f in dataclasses.fields(RuntimeOptions))


def make_runtime(robot: Robot, options: RuntimeOptions) -> Runtime:
    """The runtime ``options`` ask for.

    "local" without a trace or a round timeout: each attempt in the compiled core where it
    runs it (:class:`~mmagents.runtimes.compiled.CompiledRuntime`), else rounds as direct
    calls (:class:`~mmagents.runtimes.direct.DirectRuntime`, what "python" asks for); with
    either, message by message
    (:class:`~mmagents.runtimes.messages.BusRuntime`, a thread per agent when timed).
    "spade": :class:`~mmagents.xmpp.platform.SpadeRuntime`.

    Raises:
        InvalidInput: an unknown runtime, a round timeout that is not > 0 [s], or a CA
            file or ``insecure`` for another runtime than "spade".
    """
    kind, ca, insecure, round_timeout = (
        options.runtime,
        options.ca,
        options.insecure,
        options.round_timeout,
    )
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

        platform = SpadePlatform(
            robot,
            options.xmpp,
            options.remote_agents,
            options.team,
            options.password,
            ca,
            insecure,
        )
        return SpadeRuntime(platform, options.record_trace, round_timeout)
    if options.record_trace or round_timeout is not None:
        if kind == "compiled":  # the core runs a whole attempt in one call
            what = "record_trace" if options.record_trace else "round_timeout"
            given = True if options.record_trace else round_timeout
            valid = "runtime 'local' or 'python' (the core records no messages)"
            raise InvalidInput(what, given, valid)
        return BusRuntime(record=options.record_trace, timeout=round_timeout)
    if kind == "python":
        return DirectRuntime()
    if kind == "compiled":
        return CompiledRuntime()
    return default_runtime()
