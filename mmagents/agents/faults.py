"""Fault injection for tests: make an agent raise, hang or garble from a given round on.

    solve(robot, target, runtime=BusRuntime(faults={"ulm_joint2": Fault("raise", round=5)}))

The wrapper sits between the bus and the agent: until ``round`` it passes every message
through; from then on it misbehaves as asked. Nothing here is used by a normal solve.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from mmagents.agents.bus import Bus
from mmagents.agents.control import ControlAgent
from mmagents.agents.protocol import Message, Performative, Proposal
from mmagents.foundation.errors import InvalidInput

KINDS = ("raise", "hang", "garble")


@dataclass(frozen=True)
class Fault:
    """How and when an agent fails.

    Attributes:
        kind: "raise" (an exception while handling a message), "hang" (no answer for
            ``hang_s`` seconds), or "garble" (a PROPOSE whose f_Obj is NaN).
        round: the first contract-net round (1-based) in which it misbehaves.
        hang_s: how long a hanging agent stays silent [s].
        on: the performatives it misbehaves on (e.g. ``("ACCEPT_PROPOSAL",)``); empty: all.
    """

    kind: str
    round: int = 1
    hang_s: float = 1.0
    on: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InvalidInput("fault kind", self.kind, f"one of: {', '.join(KINDS)}")
        if self.round < 1:
            raise InvalidInput("fault round", self.round, "a round number >= 1")


class FaultyAgent:
    """Wraps a Control agent on the bus and fails as its :class:`Fault` says."""

    def __init__(self, agent: ControlAgent, fault: Fault, bus: Bus) -> None:
        self.agent = agent
        self.fault = fault
        self._bus = bus
        bus.register(agent.name, self.receive)

    def receive(self, message: Message) -> None:
        """Pass ``message`` to the agent, or misbehave from the fault's round on."""
        spared = self.fault.on and message.performative.value not in self.fault.on
        if (
            message.round < self.fault.round
            or message.performative is Performative.FAILURE
            or spared
        ):
            self.agent.receive(message)
            return
        if self.fault.kind == "raise":
            raise RuntimeError(f"injected fault in {self.agent.name} at round {message.round}")
        if self.fault.kind == "hang":
            time.sleep(self.fault.hang_s)
            return
        if message.performative in (Performative.INFORM, Performative.CFP):
            garbled = Proposal(self.agent.name, "MoveUp", math.nan, None)  # type: ignore[arg-type]
            self._bus.send(
                Message(
                    Performative.PROPOSE,
                    self.agent.name,
                    message.sender,
                    message.conversation_id,
                    message.round,
                    garbled,
                )
            )
