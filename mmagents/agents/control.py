"""What every Control agent does: listen, propose its best virtual move, execute when chosen."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import cast

import numpy as np
from numpy.typing import NDArray

from mmagents.agents.bus import Bus
from mmagents.agents.protocol import Ack, CallForProposal, Inform, Message, Performative, Proposal
from mmagents.robot.joints import State
from mmagents.robot.kinematics import Kinematics

INFORM = Performative.INFORM
CFP = Performative.CFP
PROPOSE = Performative.PROPOSE
REFUSE = Performative.REFUSE
ACCEPT = Performative.ACCEPT_PROPOSAL
REJECT = Performative.REJECT_PROPOSAL
ACK = Performative.ACK
FAILURE = Performative.FAILURE

#: A configuration vector q, shape (nq,), and a target (x, y, z) [m].
Vector = NDArray[np.float64]
Target = tuple[float, float, float]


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
        self._q: NDArray[np.float64] | None = None
        self._f_obj = 0.0
        self._target: tuple[float, float, float] | None = None
        self._proposal: Proposal | None = None
        self._handlers = {
            INFORM: self._on_inform,
            CFP: self._on_cfp,
            ACCEPT: self._on_accept,
            REJECT: self._on_reject,
            FAILURE: self._on_failure,
        }
        bus.register(name, self.receive)

    def best_move(self, state: State, q: Vector, f_obj: float, target: Target) -> Proposal | None:
        """The best virtual move that improves on ``f_obj`` [m], or None if none does.

        With fixed or adaptive footsteps the agent tries its elementary moves
        (:meth:`_try`); when none improves, adaptive footsteps shrink and it tries again,
        down to their smallest steps. Exact footsteps instead move straight to the minimum
        of f_Obj along the agent's own axis (:meth:`_nearest`).

        Args:
            state: the current state.
            q: the same state as a read-only Pinocchio configuration vector, shape (nq,).
            f_obj: the current f_Obj [m].
            target: the target (x, y, z) [m].
        """
        q = q.copy()
        if self.exact:
            return self._nearest(state, q, f_obj, target)
        while True:
            proposal = self._try(state, q, f_obj, target)
            if proposal is not None or not self.shrink():
                return proposal

    @property
    @abstractmethod
    def exact(self) -> bool:
        """Whether the agent's footsteps are the exact policy."""

    @abstractmethod
    def shrink(self) -> bool:
        """Shrink the agent's footsteps after a miss; False when they cannot shrink."""

    @abstractmethod
    def _try(self, state: State, q: Vector, f_obj: float, target: Target) -> Proposal | None:
        """The best of the agent's elementary moves by its footsteps, if it improves."""

    @abstractmethod
    def _nearest(self, state: State, q: Vector, f_obj: float, target: Target) -> Proposal | None:
        """The exact policy's move to the minimum of f_Obj along the agent's axis, if any."""

    def accepted(self, proposal: Proposal) -> None:  # noqa: B027  (a hook; most agents keep it)
        """Hook: the agent's ``proposal`` was accepted and is being executed."""

    def receive(self, message: Message) -> None:
        """Handle one message from the Supervisory agent."""
        self._handlers[message.performative](message)

    def _on_inform(self, message: Message) -> None:
        self._state, self._f_obj, self._q = cast(Inform, message.content)
        if self._target is not None:
            self._answer(message)

    def _on_cfp(self, message: Message) -> None:
        self._target = cast(CallForProposal, message.content).target
        if self._state is not None:
            self._answer(message)

    def _on_accept(self, message: Message) -> None:
        proposal = self._proposal
        if proposal is not None:
            self.accepted(proposal)
            self._reply(message, ACK, Ack(proposal.move, proposal.state))

    def _on_reject(self, message: Message) -> None:
        self._proposal = None

    def _on_failure(self, message: Message) -> None:
        """The supervisor has left this agent out: it forgets its task."""
        self._proposal, self._target = None, None

    def _answer(self, message: Message) -> None:
        assert self._state is not None and self._q is not None and self._target is not None
        self._proposal = self.best_move(self._state, self._q, self._f_obj, self._target)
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
