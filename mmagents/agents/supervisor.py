"""The Supervisory agent (the paper's §2.2.3 and §2.3): contract-net rounds to the target."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from enum import StrEnum
from typing import cast

from mmagents.bus import Bus
from mmagents.kinematics import Kinematics
from mmagents.protocol import CallForProposal, Inform, Message, Performative, Proposal
from mmagents.state import State

SUPERVISOR = "supervisor"
INFORM, CFP, PROPOSE = Performative.INFORM, Performative.CFP, Performative.PROPOSE
ACCEPT, REJECT = Performative.ACCEPT_PROPOSAL, Performative.REJECT_PROPOSAL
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
class Outcome:
    """What the supervisor ends a run with (SI units)."""

    status: Status
    f_obj_init: float
    f_obj: float
    state: State
    trajectory: tuple[State, ...]
    steps: tuple[tuple[str, str, float], ...]
    moves: dict[str, int]


class Supervisor:
    """Coordinates the Control agents.

    Args:
        kinematics: its own DKM evaluator, for the initial f_Obj.
        z_range: the reachable heights (z_min, z_max) [m].
        agents: names of the active Control agents, in tie-break order.
        bus: the message bus the agents are registered on.
    """

    def __init__(
        self,
        kinematics: Kinematics,
        z_range: tuple[float, float],
        agents: tuple[str, ...],
        bus: Bus,
    ) -> None:
        self.name = SUPERVISOR
        self._kinematics = kinematics
        self._z_range = z_range
        self._agents = agents
        self._bus = bus
        self._inbox: list[Message] = []
        bus.register(self.name, self._inbox.append)

    def run(
        self, state: State, target: tuple[float, float, float], epsilon: float, max_iterations: int
    ) -> Outcome:
        """Drive the effector from ``state`` towards ``target`` [m] until f_Obj < ``epsilon`` [m].

        Each round: INFORM every agent, CFP (first round only: the target is stationary),
        collect PROPOSE/REFUSE, ACCEPT_PROPOSAL the lowest f_Obj (ties: the first agent in
        order) and REJECT_PROPOSAL all others, then wait for the winner's ACK.
        """
        q = self._kinematics.q(state)
        q.flags.writeable = False
        f_obj_init = self._kinematics.distance(q, target)
        z_min, z_max = self._z_range
        if not z_min <= target[2] <= z_max:
            return Outcome(Status.UNREACHABLE, f_obj_init, f_obj_init, state, (), (), {})
        f_obj = f_obj_init
        trajectory: list[State] = []
        steps: list[tuple[str, str, float]] = []
        moves: Counter[str] = Counter()
        status = Status.ITERATION_LIMIT
        while f_obj >= epsilon and len(steps) < max_iterations:
            best = self._round(len(steps) + 1, Inform(state, f_obj, q), target)
            if best is None:
                status = Status.NO_IMPROVING_MOVE
                break
            state, f_obj, q = best.state, best.distance, best.q
            trajectory.append(state)
            steps.append((best.agent, best.move, best.distance))
            moves[best.agent] += 1
        if f_obj < epsilon:
            status = Status.REACHED
        return Outcome(
            status, f_obj_init, f_obj, state, tuple(trajectory), tuple(steps), dict(moves)
        )

    def _round(
        self, number: int, inform: Inform, target: tuple[float, float, float]
    ) -> Proposal | None:
        send, name, agents = self._bus.send, self.name, self._agents
        for agent in agents:
            send(Message(INFORM, name, agent, CONVERSATION, number, inform))
        if number == 1:
            cfp = CallForProposal(target)
            for agent in agents:
                send(Message(CFP, name, agent, CONVERSATION, number, cfp))
        proposals = [
            cast(Proposal, m.content) for m in self._collect() if m.performative is PROPOSE
        ]
        if not proposals:
            return None
        best = min(proposals, key=_distance)
        winner = best.agent
        send(Message(ACCEPT, name, winner, CONVERSATION, number))
        for agent in agents:
            if agent != winner:
                send(Message(REJECT, name, agent, CONVERSATION, number))
        self._collect()  # the winner's ACK
        return best

    def _collect(self) -> list[Message]:
        """Deliver what was sent; the replies, ordered as the agents are (tie-break order)."""
        self._bus.deliver()
        by_sender = {m.sender: m for m in self._inbox}
        self._inbox.clear()
        return [by_sender[a] for a in self._agents if a in by_sender]


def _distance(proposal: Proposal) -> float:
    return proposal.distance
