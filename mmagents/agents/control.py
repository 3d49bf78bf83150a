"""What every Control agent does: listen, propose its best virtual move, execute when chosen."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, cast

from mmagents.agents.bus import Bus
from mmagents.agents.protocol import (
    Ack,
    CallForProposal,
    Inform,
    Message,
    Performative,
    Proposal,
    unchecked,
)
from mmagents.robot.joints import State
from mmagents.robot.kinematics import Kinematics, Snapshot
from mmagents.robot.rotations import Aim

if TYPE_CHECKING:
    from mmagents.scene.collisions import World

#: A target (x, y, z) [m].
Target = tuple[float, float, float]


class ControlAgent(ABC):
    """A Control agent of the paper (§2.2): it drives one mechanical subset of the robot.

    It knows only what messages told it: the state and f_Obj from the last INFORM, the
    target from the CFP. It answers each round with PROPOSE (its best improving virtual
    move) or REFUSE, and on ACCEPT_PROPOSAL executes the move and sends ACK. A runtime
    that delivers the round as calls asks the same of :meth:`decide` and :meth:`execute`.

    Its moves are judged from one DKM pass of the round's state (a :class:`Snapshot`): the
    one an in-process INFORM carries (computed once by the supervisor and shared read-only,
    as a blackboard), or else its own, from its own :class:`Kinematics`.
    """

    def __init__(self, name: str, kinematics: Kinematics) -> None:
        self.name = name
        self._kinematics = kinematics
        self._bus: Bus | None = None
        self._inform: Inform | None = None
        self._target: Target | None = None
        self._aim: Aim | None = None
        self._proposal: Proposal | None = None
        #: A scene's checks this agent keeps its proposals to (None: no scene).
        self.world: World | None = None
        #: Whether a move that would leave the margin is cut short at the last point that
        #: keeps it (exact footsteps), rather than not proposed.
        self.shortens = False

    def attach(self, bus: Bus) -> None:
        """Take messages from ``bus`` and answer on it (the message-by-message runtimes)."""
        self._bus = bus
        bus.register(self.name, self.receive)

    def decide(self, inform: Inform, target: Target, aim: Aim | None = None) -> Proposal | None:
        """This round's answer to the INFORM and CFP contents: a proposal, or None (REFUSE).

        ``aim``: a pose target's orientation (the CFP's); the agent then lowers the pose
        cost. The agent keeps its proposal until it is accepted (:meth:`execute`) or the
        next round.
        """
        snapshot = inform.snapshot or self._kinematics.snapshot(inform.q, aim)
        proposal = self.best_move(inform.state, inform.f_obj, target, snapshot)
        if proposal is not None and self.world is not None:
            proposal = self._kept_clear(proposal, inform, target, aim)
        self._proposal = proposal
        return proposal

    def _kept_clear(
        self, proposal: Proposal, inform: Inform, target: Target, aim: Aim | None
    ) -> Proposal | None:
        """``proposal`` if its motion keeps the world's margin, else cut short, or None.

        Cut short (when this agent shortens): the move up to the last point of its motion
        that keeps the margin, if that still lowers f_Obj.
        """
        assert self.world is not None
        kinematics = self._kinematics
        q_to = kinematics.q(proposal.state)
        reach = self.world.reach(inform.q, q_to)
        if reach >= 1.0:
            return proposal
        if not self.shortens or reach <= 0.0:
            return None
        state = self.cut(inform.state, proposal.state, reach)
        f_obj = kinematics.snapshot(kinematics.q(state), aim).cost(target)
        if f_obj >= inform.f_obj:
            return None
        return unchecked(Proposal, (self.name, proposal.move, f_obj, state))

    @abstractmethod
    def cut(self, state: State, moved: State, fraction: float) -> State:
        """The state ``fraction`` of the way along this agent's move to ``moved``.

        On the motion the world checks; only this agent's coordinates change.
        """

    def execute(self) -> Ack | None:
        """ACCEPT_PROPOSAL: execute the kept proposal; the ACK content, None without one."""
        proposal = self._proposal
        if proposal is None:
            return None
        self.accepted(proposal)
        return unchecked(Ack, (proposal.move, proposal.state))

    @abstractmethod
    def best_move(
        self, state: State, f_obj: float, target: Target, snapshot: Snapshot
    ) -> Proposal | None:
        """The best virtual move that improves on ``f_obj`` [m], or None if none does.

        The agent's footstep policy chooses it (:mod:`mmagents.agents.policies`) from the
        sweep of the agent's own axis, which ``snapshot`` gives in closed form
        (:mod:`mmagents.agents.sweep`): no DKM evaluation per move.

        Args:
            state: the current state.
            f_obj: the current f_Obj [m].
            target: the target (x, y, z) [m].
            snapshot: the DKM pass at ``state`` (with the alignment, for a pose target).
        """

    @abstractmethod
    def reset(self) -> None:
        """Forget the last solve (its messages and what the footsteps learnt) for a new one."""
        self._inform, self._target, self._proposal, self._aim = None, None, None, None

    def accepted(self, proposal: Proposal) -> None:  # noqa: B027  (a hook; most agents keep it)
        """Hook: the agent's ``proposal`` was accepted and is being executed."""

    def receive(self, message: Message) -> None:
        """Handle one message from the Supervisory agent."""
        _HANDLERS[message.performative](self, message)

    def _on_inform(self, message: Message) -> None:
        self._inform = inform = cast(Inform, message.content)
        target = self._target
        if target is not None:
            self._answer(message, inform, target)

    def _on_cfp(self, message: Message) -> None:
        cfp = cast(CallForProposal, message.content)
        self._target = target = cfp.target
        self._aim = cfp.aim
        if self._inform is not None:
            self._answer(message, self._inform, target)

    def _on_accept(self, message: Message) -> None:
        ack = self.execute()
        if ack is not None:
            self._reply(message, Performative.ACK, ack)

    def _on_reject(self, message: Message) -> None:
        self._proposal = None

    def _on_failure(self, message: Message) -> None:
        """The supervisor has left this agent out: it forgets its task."""
        self._proposal, self._target = None, None

    def _answer(self, message: Message, inform: Inform, target: Target) -> None:
        """PROPOSE the best move from the INFORM's state, or REFUSE."""
        proposal = self.decide(inform, target, self._aim)
        answer = Performative.REFUSE if proposal is None else Performative.PROPOSE
        self._reply(message, answer, proposal)

    def _reply(
        self, message: Message, performative: Performative, content: Ack | Proposal | None
    ) -> None:
        assert self._bus is not None, "attach() the agent to a bus first"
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


#: What a Control agent does on each performative it can receive (a table of functions, not
#: of bound methods, so that an agent holds no reference to itself).
_HANDLERS = {
    Performative.INFORM: ControlAgent._on_inform,
    Performative.CFP: ControlAgent._on_cfp,
    Performative.ACCEPT_PROPOSAL: ControlAgent._on_accept,
    Performative.REJECT_PROPOSAL: ControlAgent._on_reject,
    Performative.FAILURE: ControlAgent._on_failure,
}
