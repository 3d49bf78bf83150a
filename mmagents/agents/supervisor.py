"""The Supervisory agent (the paper's §2.2.3 and §2.3): contract-net rounds to the target."""

from __future__ import annotations

import queue
import time
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from mmagents.agents.bus import Bus
from mmagents.agents.checks import confirms, malformed
from mmagents.agents.protocol import (
    Ack,
    CallForProposal,
    Failure,
    Inform,
    Message,
    Performative,
    Proposal,
)
from mmagents.robot.joints import State
from mmagents.robot.kinematics import Kinematics
from mmagents.solution import AgentFailure, Status

SUPERVISOR = "supervisor"
INFORM, CFP, PROPOSE = Performative.INFORM, Performative.CFP, Performative.PROPOSE
REFUSE, ACK, FAILURE = Performative.REFUSE, Performative.ACK, Performative.FAILURE
ACCEPT, REJECT = Performative.ACCEPT_PROPOSAL, Performative.REJECT_PROPOSAL
CONVERSATION = "cnp-1"


class RoundResult(NamedTuple):
    """How one contract-net round ended.

    Attributes:
        winner: the accepted, verified and acknowledged proposal; None when no agent
            proposed an improving move, or when the winner failed before its ACK.
        q: the winner's state as a read-only configuration vector, shape (nq,), for the
            next INFORM; None without a winner.
        retry: the winner failed before its ACK: nothing moved, the round is run again
            with the others.
    """

    winner: Proposal | None
    q: NDArray[np.float64] | None = None
    retry: bool = False


@dataclass(frozen=True)
class Outcome:
    """What the supervisor ends a run with (SI units)."""

    status: Status
    f_obj_init: float
    f_obj: float
    state: State
    trajectory: tuple[State, ...]
    steps: tuple[tuple[str, str, float], ...]
    moves: dict[str, int]
    failures: tuple[AgentFailure, ...] = ()
    rounds: int = 0


class Supervisor:
    """Coordinates the Control agents, and carries on when some of them fail.

    Args:
        kinematics: its own DKM evaluator: the initial f_Obj, and a check of each winner.
        z_range: the reachable heights (z_min, z_max) [m].
        agents: names of the active Control agents, in tie-break order.
        controls: what each agent drives: its joint's index in the state, or None for the base.
        bus: the message bus the agents are registered on.
        timeout: how long to wait for the answers of a round [s]; None waits for the bus to
            deliver (right for :class:`~mmagents.agents.bus.LocalBus`, which cannot hang).
    """

    def __init__(
        self,
        kinematics: Kinematics,
        z_range: tuple[float, float],
        agents: tuple[str, ...],
        controls: Mapping[str, int | None],
        bus: Bus,
        timeout: float | None = None,
    ) -> None:
        self.name = SUPERVISOR
        self._kinematics = kinematics
        self._joints = kinematics.robot.joints
        self._z_range = z_range
        self._active = list(agents)
        self._controls = dict(controls)
        self._bus = bus
        self._timeout = timeout
        self._inbox: queue.SimpleQueue[Message] = queue.SimpleQueue()
        self._failures: list[AgentFailure] = []
        bus.register(self.name, self._inbox.put)

    def run(
        self,
        state: State,
        target: tuple[float, float, float],
        epsilon: float,
        max_iterations: int,
        on_move: Callable[[int, float], None] | None = None,
    ) -> Outcome:
        """Drive the effector from ``state`` towards ``target`` [m] until f_Obj < ``epsilon`` [m].

        Each round: INFORM every active agent, CFP (first round only: the target is
        stationary), collect PROPOSE/REFUSE, ACCEPT_PROPOSAL the lowest f_Obj (ties: the
        first agent in order) and REJECT_PROPOSAL all others, then wait for the winner's ACK.
        An agent that raises, does not answer in time or sends a malformed message is marked
        failed (a FAILURE message in the trace) and left out from then on; the round goes on
        with the others from the same state. A target whose height lies more than
        ``epsilon`` outside the reachable heights is refused (``unreachable``) before any round.
        ``on_move``, if given, is told the iterations and f_Obj [m] after each accepted move.
        """
        q = self._frozen_q(state)
        f_obj_init = self._kinematics.distance(q, target)
        # A target within epsilon of the range's heights can still be met within epsilon.
        z_min, z_max = self._z_range
        if not z_min - epsilon <= target[2] <= z_max + epsilon:
            return Outcome(Status.UNREACHABLE, f_obj_init, f_obj_init, state, (), (), {})
        f_obj = f_obj_init
        trajectory: list[State] = []
        steps: list[tuple[str, str, float]] = []
        moves: Counter[str] = Counter()
        status = Status.ITERATION_LIMIT
        number = 0
        while f_obj >= epsilon and len(steps) < max_iterations:
            number += 1
            result = self._round(number, Inform(state, f_obj, q), target)
            if result.retry:
                continue
            best = result.winner
            if best is None or result.q is None:
                status = Status.NO_IMPROVING_MOVE
                break
            state, f_obj, q = best.state, best.distance, result.q
            trajectory.append(state)
            steps.append((best.agent, best.move, best.distance))
            moves[best.agent] += 1
            if on_move is not None:
                on_move(len(steps), f_obj)
        if f_obj < epsilon:
            status = Status.REACHED
        return Outcome(
            status,
            f_obj_init,
            f_obj,
            state,
            tuple(trajectory),
            tuple(steps),
            dict(moves),
            tuple(self._failures),
            number,
        )

    def _frozen_q(self, state: State) -> NDArray[np.float64]:
        q = self._kinematics.q(state)
        q.flags.writeable = False
        return q

    def _round(
        self, number: int, inform: Inform, target: tuple[float, float, float]
    ) -> RoundResult:
        """One round: INFORM (and CFP), collect, accept the best verified proposal, ACK."""
        send, name = self._bus.send, self.name
        for agent in self._active:
            send(Message(INFORM, name, agent, CONVERSATION, number, inform))
        if number == 1:
            cfp = CallForProposal(target)
            for agent in self._active:
                send(Message(CFP, name, agent, CONVERSATION, number, cfp))
        replies = self._collect(number, (PROPOSE, REFUSE))
        proposals = []
        for message in replies:
            if message.performative is PROPOSE:
                own = self._controls.get(message.sender)
                problem = malformed(message, inform, own, self._joints)
                if problem:
                    self._fail(message.sender, number, problem)
                else:
                    proposals.append(message.content)
        verified = self._verified_best(proposals, number, target)  # type: ignore[arg-type]
        if verified is None:
            return RoundResult(None)
        best, q = verified
        winner = best.agent
        send(Message(ACCEPT, name, winner, CONVERSATION, number))
        for agent in self._active:
            if agent != winner:
                send(Message(REJECT, name, agent, CONVERSATION, number))
        acks = self._collect(number, (ACK,), only=winner)
        ack = acks[0].content if acks else None
        if winner not in self._active:
            return RoundResult(None, retry=True)
        if not (isinstance(ack, Ack) and ack.state == best.state):
            self._fail(winner, number, f"malformed ACK: {ack!r:.80}")
            return RoundResult(None, retry=True)
        return RoundResult(best, q)

    def _verified_best(
        self, proposals: list[Proposal], number: int, target: tuple[float, float, float]
    ) -> tuple[Proposal, NDArray[np.float64]] | None:
        """The lowest proposal whose f_Obj the supervisor's own DKM confirms, and its q."""
        for proposal in sorted(proposals, key=_distance):  # stable: ties keep agent order
            q = self._frozen_q(proposal.state)
            checked = self._kinematics.distance(q, target)
            if confirms(proposal, checked):
                return proposal, q
            self._fail(
                proposal.agent,
                number,
                f"proposed f_Obj {proposal.distance!r} but the DKM gives {checked!r}",
            )
        return None

    def _collect(
        self, number: int, expected: tuple[Performative, ...], only: str | None = None
    ) -> list[Message]:
        """The answers of this round, in agent order; agents that give none are failed."""
        waiting = [only] if only is not None else list(self._active)
        asked = set(waiting)
        self._bus.deliver()
        deadline = None if self._timeout is None else time.monotonic() + self._timeout
        answers: dict[str, Message] = {}
        while len(answers) < len(waiting):
            try:
                if deadline is None:
                    message = self._inbox.get_nowait()
                else:
                    message = self._inbox.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                break
            sender = message.sender
            if message.round != number or sender not in asked or sender in answers:
                continue  # late, unasked or repeated: ignored
            if message.performative not in expected:
                wanted = " or ".join(p.value for p in expected)
                self._fail(
                    sender, number, f"answered {message.performative.value}, expected {wanted}"
                )
                asked.discard(sender)
                continue
            answers[sender] = message
        for agent in waiting:
            if agent not in answers and agent in self._active:
                error = self._bus.errors.pop(agent, None)
                waited = "" if self._timeout is None else f" within {self._timeout:g} s"
                self._fail(agent, number, f"raised {error}" if error else f"no answer{waited}")
        return [answers[a] for a in waiting if a in answers]

    def _fail(self, agent: str, number: int, reason: str) -> None:
        if agent not in self._active:
            return
        self._active.remove(agent)
        self._failures.append(AgentFailure(agent, number, reason))
        self._bus.send(Message(FAILURE, self.name, agent, CONVERSATION, number, Failure(reason)))


def _distance(proposal: Proposal) -> float:
    return proposal.distance
