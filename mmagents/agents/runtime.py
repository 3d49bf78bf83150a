"""What a runtime is: how a solve's contract-net rounds reach its Control agents.

The Supervisory agent runs the rounds, picks and verifies the winner; a runtime carries
them to the agents and back. :class:`Runtime` is the one protocol every runtime implements:
connect a team plan (the Solver's, for its life), begin an attempt at a problem (given
whole, once: an :class:`Attempt`), run a round's two exchanges (:meth:`~Runtime.call`:
INFORM and CFP out, PROPOSE or REFUSE back; :meth:`~Runtime.award`: ACCEPT_PROPOSAL and
REJECT_PROPOSAL out, ACK back), tell an agent it is left out (FAILURE), and report what it
recorded.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple, Protocol

if TYPE_CHECKING:
    from mmagents.agents.footsteps import Footsteps
    from mmagents.agents.protocol import Inform, Message
    from mmagents.agents.team import TeamPlan
    from mmagents.problem.spec import SolveSpec
    from mmagents.robot.joints import State
    from mmagents.robot.robot import Robot
    from mmagents.robot.rotations import Aim
    from mmagents.scene.collisions import World

#: A target (x, y, z) [m].
Target = tuple[float, float, float]


class Attempt(NamedTuple):
    """One attempt at a problem: what a runtime and the supervisor are given at its start.

    A solve is one attempt, and one more for each restart (a new start, the same problem).

    Attributes:
        spec: the problem whole (:class:`~mmagents.SolveSpec`), a pose target's weight set
            (:meth:`~mmagents.SolveSpec.weighed`): the target, the aim, the thresholds, and
            the world's spec, which agents on other hosts build their checks from.
        start: where this attempt starts: the spec's start, or a restart's.
        world: the spec's world built (:class:`~mmagents.scene.World`), which the agents in
            this process and the supervisor keep to; None without one.
        clearance: with a world, the start's least clearance [m]; else None.
    """

    spec: SolveSpec
    start: State
    world: World | None = None
    clearance: float | None = None

    @property
    def target(self) -> Target:
        """The target (x, y, z) [m]."""
        return self.spec.target

    @property
    def aim(self) -> Aim | None:
        """A pose target's orientation and weight, as the agents take it; None for a position."""
        return self.spec.aim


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

    def begin(self, attempt: Attempt) -> None:
        """A new attempt at ``attempt.spec``: the agents forget the last; nothing recorded yet.

        The problem is given here once, whole; the rounds until the next begin are its. The
        agents keep to its target and aim, and to its world (the agents this runtime spawned
        keep to ``attempt.world``, agents elsewhere build theirs from the spec's; the
        supervisor checks every winner either way).
        """
        ...

    def call(
        self, number: int, inform: Inform, active: tuple[str, ...]
    ) -> tuple[list[Answer], Failures]:
        """Round ``number``'s INFORM (and on round 1 the CFP) to ``active``; their answers.

        The CFP's target and aim are the attempt's (:meth:`begin`).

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
