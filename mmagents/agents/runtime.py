"""What a runtime is: how a solve's contract-net rounds reach its Control agents.

The Supervisory agent runs the rounds, picks and verifies the winner; a runtime carries
them to the agents and back. :class:`Runtime` is the one protocol every runtime implements:
connect a team plan, run a round's two exchanges (:meth:`~Runtime.call`: INFORM and CFP
out, PROPOSE or REFUSE back; :meth:`~Runtime.award`: ACCEPT_PROPOSAL and REJECT_PROPOSAL
out, ACK back), tell an agent it is left out (FAILURE), and report what it recorded.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple, Protocol

if TYPE_CHECKING:
    from mmagents.agents.footsteps import Footsteps
    from mmagents.agents.protocol import Inform, Message
    from mmagents.agents.team import TeamPlan
    from mmagents.robot.robot import Robot
    from mmagents.robot.rotations import Aim
    from mmagents.scene.collisions import World

#: A target (x, y, z) [m].
Target = tuple[float, float, float]


class Answer(NamedTuple):
    """An agent's answer to a call for proposals.

    Attributes:
        agent: who answered.
        proposal: its PROPOSE content as received (the supervisor vets it), or None for a
            REFUSE.
    """

    agent: str
    proposal: object | None


#: Agents that failed during an exchange, each with the reason, in the order found.
Failures = list[tuple[str, str]]


class Record(NamedTuple):
    """What a runtime recorded over one attempt.

    Attributes:
        trace: every message, in order, when recording (else empty).
        counts: messages by performative, each receiver of a message counted once.
        dropped: messages that reached the supervisor but were not of the solve, each as
            ``{"sender", "performative", "conversation_id", "reason"}``.
    """

    trace: tuple[Message, ...]
    counts: Mapping[str, int]
    dropped: tuple[dict[str, str], ...]


class Runtime(Protocol):
    """Where a solve's agents live and how its rounds reach them.

    Attributes:
        trusted: the runtime spawned the agents itself and calls them in this process, so
            an answer is the agent's own: the supervisor vets a proposal (well formed,
            confirmed by its DKM) when it examines it for acceptance. Else it vets every
            proposal as it arrives, and fails the senders of malformed ones at once.
    """

    trusted: bool

    def connect(self, robot: Robot, plan: TeamPlan, footsteps: Footsteps) -> None:
        """Spawn (or find) the plan's agents, sized by ``footsteps``."""
        ...

    def begin(self, world: World | None = None) -> None:
        """A new attempt: the agents forget the last one; nothing is recorded yet.

        ``world``: a scene's checks the agents keep their proposals to (agents this
        runtime spawned; the supervisor checks every winner either way).
        """
        ...

    def call(
        self,
        number: int,
        inform: Inform,
        target: Target,
        active: tuple[str, ...],
        aim: Aim | None = None,
    ) -> tuple[list[Answer], Failures]:
        """Round ``number``'s INFORM (and on round 1 the CFP) to ``active``; their answers.

        ``aim``: a pose target's orientation, which the CFP carries.

        Returns:
            the answers in ``active``'s order, and the agents that failed to answer.
        """
        ...

    def award(
        self, number: int, winner: str, losers: tuple[str, ...]
    ) -> tuple[object | None, Failures]:
        """ACCEPT_PROPOSAL to ``winner``, REJECT_PROPOSAL to ``losers``; the ACK content.

        Returns:
            the ACK's content as received (None when none came), and the failures.
        """
        ...

    def fail(self, agent: str, number: int, reason: str) -> None:
        """FAILURE to ``agent``: it is left out of the rest of the solve."""
        ...

    def report(self) -> Record:
        """What was recorded since :meth:`begin`."""
        ...

    def close(self) -> None:
        """Stop what the runtime started."""
        ...
