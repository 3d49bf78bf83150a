"""The Supervisory agent (the paper's §2.2.3 and §2.3): contract-net rounds to the target."""

from __future__ import annotations

import math
import queue
import time
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from mmagents.bus import Bus
from mmagents.kinematics import Kinematics
from mmagents.protocol import Ack, CallForProposal, Failure, Inform, Message, Performative, Proposal
from mmagents.state import State

SUPERVISOR = "supervisor"
INFORM, CFP, PROPOSE = Performative.INFORM, Performative.CFP, Performative.PROPOSE
REFUSE, ACK, FAILURE = Performative.REFUSE, Performative.ACK, Performative.FAILURE
ACCEPT, REJECT = Performative.ACCEPT_PROPOSAL, Performative.REJECT_PROPOSAL
#: A round whose winner failed before its ACK: nothing moved, the round is run again.
RETRY = object()
CONVERSATION = "cnp-1"


class Status(StrEnum):
    """How a solve ended."""

    REACHED = "reached"
    NO_IMPROVING_MOVE = "no_improving_move"
    ITERATION_LIMIT = "iteration_limit"
    UNREACHABLE = "unreachable"

    @property
    def description(self) -> str:
        """The supervisor's message to the operator, e.g. "target reached"."""
        return {
            "reached": "target reached",
            "no_improving_move": "no improving move",
            "iteration_limit": "iteration limit",
            "unreachable": "target unreachable",
        }[self.value]


@dataclass(frozen=True)
class AgentFailure:
    """A Control agent the supervisor stopped talking to.

    Attributes:
        agent: its name.
        round: the contract-net round in which it failed (1-based).
        reason: what went wrong: an exception, no answer in time, a malformed message.
    """

    agent: str
    round: int
    reason: str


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
            deliver (right for :class:`~mmagents.bus.LocalBus`, which cannot hang).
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
        self._winner_q: NDArray[np.float64] | None = None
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
            best = self._round(number, Inform(state, f_obj, q), target)
            if best is RETRY:
                continue
            if best is None:
                status = Status.NO_IMPROVING_MOVE
                break
            assert isinstance(best, Proposal)
            assert self._winner_q is not None  # set when the winner was verified
            state, f_obj, q = best.state, best.distance, self._winner_q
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

    def _round(self, number: int, inform: Inform, target: tuple[float, float, float]) -> object:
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
                problem = self._check(message, inform)
                if problem:
                    self._fail(message.sender, number, problem)
                else:
                    proposals.append(message.content)
        best = self._verified_best(proposals, number, target)  # type: ignore[arg-type]
        if best is None:
            return None
        winner = best.agent
        send(Message(ACCEPT, name, winner, CONVERSATION, number))
        for agent in self._active:
            if agent != winner:
                send(Message(REJECT, name, agent, CONVERSATION, number))
        acks = self._collect(number, (ACK,), only=winner)
        ack = acks[0].content if acks else None
        if winner not in self._active:
            return RETRY
        if not (isinstance(ack, Ack) and ack.state == best.state):
            self._fail(winner, number, f"malformed ACK: {ack!r:.80}")
            return RETRY
        return best

    def _verified_best(
        self, proposals: list[Proposal], number: int, target: tuple[float, float, float]
    ) -> Proposal | None:
        """The lowest proposal whose f_Obj the supervisor's own DKM confirms."""
        for proposal in sorted(proposals, key=_distance):  # stable: ties keep agent order
            q = self._frozen_q(proposal.state)
            checked = self._kinematics.distance(q, target)
            if abs(checked - proposal.distance) <= 1e-9 * (1.0 + checked):
                self._winner_q = q  # the next INFORM's configuration vector
                return proposal
            self._fail(
                proposal.agent,
                number,
                f"proposed f_Obj {proposal.distance!r} but the DKM gives {checked!r}",
            )
        return None

    def _check(self, message: Message, inform: Inform) -> str:
        """Why a PROPOSE is malformed, or "" when it is well formed."""
        proposal, state = message.content, inform.state
        if not isinstance(proposal, Proposal) or proposal.agent != message.sender:
            return f"malformed PROPOSE content: {proposal!r:.80}"
        if not (isinstance(proposal.distance, float) and math.isfinite(proposal.distance)):
            return f"proposed f_Obj is not a finite number: {proposal.distance!r:.40}"
        if not proposal.distance < inform.f_obj:
            return "proposed a move that does not lower f_Obj"
        moved = proposal.state
        if not isinstance(moved, State) or len(moved.joints) != len(state.joints):
            return f"proposed a malformed state: {moved!r:.80}"
        own = self._controls.get(message.sender)
        if own is None:
            others_still = moved.joints == state.joints
        else:
            others_still = (
                moved.base == state.base
                and moved.joints[:own] == state.joints[:own]
                and moved.joints[own + 1 :] == state.joints[own + 1 :]
            )
        if not others_still:
            return "proposed to move what another agent drives"
        if own is not None and not self._joints[own].within_limits(moved.joints[own]):
            return "proposed a joint value outside its limits"
        if own is None and not (
            moved.base is not None
            and len(moved.base) == 3
            and all(math.isfinite(v) for v in moved.base)
        ):
            return f"proposed a malformed base: {moved.base!r:.80}"
        return ""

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
