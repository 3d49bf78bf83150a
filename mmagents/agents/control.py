"""What every Control agent does: listen, propose its best virtual move, execute when chosen."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import cast

from mmagents.bus import Bus
from mmagents.kinematics import Kinematics
from mmagents.protocol import Ack, CallForProposal, Inform, Message, Performative, Proposal
from mmagents.state import State

INFORM = Performative.INFORM
CFP = Performative.CFP
PROPOSE = Performative.PROPOSE
REFUSE = Performative.REFUSE
ACCEPT = Performative.ACCEPT_PROPOSAL
REJECT = Performative.REJECT_PROPOSAL
ACK = Performative.ACK


class ControlAgent(ABC):
    """A Control agent of the paper (§2.2): it drives one mechanical subset of the robot.

    It knows only what messages told it: the state and f_Obj from the last INFORM, the
    target from the CFP. It answers each round with PROPOSE (its best improving virtual
    move) or REFUSE, and on ACCEPT_PROPOSAL executes the move and sends ACK.
    """

    def __init__(self, name: str, kinematics: Kinematics, bus: Bus) -> None:
        self.name = name
        self._kinematics = kinematics
        self._bus = bus
        self._state: State | None = None
        self._f_obj = 0.0
        self._target: tuple[float, float, float] | None = None
        self._proposal: Proposal | None = None
        bus.register(name, self.receive)

    @abstractmethod
    def best_move(
        self, state: State, f_obj: float, target: tuple[float, float, float]
    ) -> Proposal | None:
        """The best virtual move that improves on ``f_obj`` [m], or None if none does."""

    def receive(self, message: Message) -> None:
        """Handle one message from the Supervisory agent."""
        performative = message.performative
        if performative is INFORM:
            inform = cast(Inform, message.content)
            self._state, self._f_obj = inform.state, inform.f_obj
            if self._target is not None:
                self._answer(message)
        elif performative is CFP:
            self._target = cast(CallForProposal, message.content).target
            if self._state is not None:
                self._answer(message)
        elif performative is ACCEPT:
            proposal = self._proposal
            if proposal is not None:
                self._reply(message, ACK, Ack(proposal.move, proposal.state))
        elif performative is REJECT:
            self._proposal = None

    def _answer(self, message: Message) -> None:
        assert self._state is not None and self._target is not None  # set by INFORM and CFP
        self._proposal = self.best_move(self._state, self._f_obj, self._target)
        if self._proposal is None:
            self._reply(message, REFUSE, None)
        else:
            self._reply(message, PROPOSE, self._proposal)

    def _reply(
        self, message: Message, performative: Performative, content: Ack | Proposal | None
    ) -> None:
        self._bus.send(
            Message(
                performative,
                self.name,
                message.sender,
                message.conversation_id,
                message.round,
                content,
            )
        )
