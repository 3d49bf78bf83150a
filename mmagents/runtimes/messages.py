"""Rounds message by message on a bus: the reference path (threads, a trace, faults, SPADE).

The supervisor's INFORM, CFP, ACCEPT_PROPOSAL, REJECT_PROPOSAL and FAILURE are
:class:`~mmagents.agents.protocol.Message` objects on a
:class:`~mmagents.agents.bus.Bus`; the agents' answers come back to the supervisor's
mailbox, and are collected in the order asked. An agent that does not answer (within the
round timeout, on a bus with threads) or answers out of turn has failed.
"""

from __future__ import annotations

import queue
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING

from mmagents.agents.bus import Bus, LocalBus, ThreadedBus
from mmagents.agents.faults import Fault, FaultyAgent
from mmagents.agents.protocol import CallForProposal, Failure, Message, Performative
from mmagents.agents.runtime import Answer, Failures, Record
from mmagents.agents.supervisor import SUPERVISOR
from mmagents.agents.team import Team, spawn

if TYPE_CHECKING:
    from mmagents.agents.footsteps import Footsteps
    from mmagents.agents.protocol import Inform
    from mmagents.agents.runtime import Attempt
    from mmagents.agents.team import TeamPlan
    from mmagents.robot.robot import Robot

INFORM, CFP, PROPOSE = Performative.INFORM, Performative.CFP, Performative.PROPOSE
REFUSE, ACK, FAILURE = Performative.REFUSE, Performative.ACK, Performative.FAILURE
ACCEPT, REJECT = Performative.ACCEPT_PROPOSAL, Performative.REJECT_PROPOSAL


class BusRuntime:
    """The agents on a message bus: synchronous in this thread, or a thread each.

    Args:
        bus: the bus to use; default a ``LocalBus``, or a ``ThreadedBus`` when
            ``timeout`` is set. A bus given is reset at each attempt, not closed.
        record: keep every message in the report's trace.
        timeout: how long to wait for a round's answers [s]; None waits for the bus to
            deliver (right for a ``LocalBus``, where an agent cannot hang).
        faults: for tests, agents to make fail (``mmagents.agents.faults``).
        spawn_agents: spawn the plan's agents here; False when they are served elsewhere
            and the bus reaches them (SPADE).
    """

    trusted = False

    def __init__(
        self,
        bus: Bus | None = None,
        *,
        record: bool = False,
        timeout: float | None = None,
        faults: Mapping[str, Fault] | None = None,
        spawn_agents: bool = True,
    ) -> None:
        self._given = bus
        self._bus: Bus | None = None
        self._record = record
        self.timeout = timeout
        self._faults = dict(faults or {})
        self._spawn = spawn_agents
        self._team: Team | None = None
        self._footsteps: Footsteps | None = None
        self._cfp: CallForProposal | None = None  # the attempt's, from begin
        self._inbox: queue.SimpleQueue[Message] = queue.SimpleQueue()

    @property
    def bus(self) -> Bus:
        """The bus the rounds travel on (from :meth:`connect` on)."""
        if self._bus is None:
            raise RuntimeError("connect() the runtime first")
        return self._bus

    def _open_bus(self, plan: TeamPlan) -> Bus:
        """The bus to connect ``plan`` on: the one given, else a fresh one of its own."""
        if self._given is not None:
            return self._given
        return LocalBus(self._record) if self.timeout is None else ThreadedBus(self._record)

    def connect(self, robot: Robot, plan: TeamPlan, footsteps: Footsteps) -> None:
        """Spawn the plan's agents on the bus (unless served elsewhere), faults wrapped."""
        self._bus = self._open_bus(plan)
        self._footsteps = footsteps
        if self._spawn:
            self._team = spawn(robot, plan, footsteps)
            for agent in self._team.agents:
                agent.attach(self.bus)
                if agent.name in self._faults:
                    FaultyAgent(agent, self._faults[agent.name], self.bus)
        self._listen()

    def _listen(self) -> None:
        self._inbox = queue.SimpleQueue()
        self.bus.register(SUPERVISOR, self._inbox.put, mailbox=True)

    def begin(self, attempt: Attempt) -> None:
        """A fresh bus record and inbox; the agents forget the last attempt.

        The attempt's CFP is made here: its target, the team's footsteps, its aim and its
        world's spec (agents served elsewhere build their checks from it). Agents spawned
        here keep to ``attempt.world`` from now on.
        """
        self.bus.reset()
        spec = attempt.spec
        self._cfp = CallForProposal(spec.target, self._footsteps, attempt.aim, spec.world)
        if self._team is not None:
            self._team.reset(attempt.world)
        self._listen()

    def call(
        self, number: int, inform: Inform, active: tuple[str, ...]
    ) -> tuple[list[Answer], Failures]:
        """INFORM (and CFP on round 1) to ``active``; their PROPOSE or REFUSE, in order."""
        send, conversation = self.bus.send, self.bus.conversation
        send(Message(INFORM, SUPERVISOR, active, conversation, number, inform))
        if number == 1:
            if self._cfp is None:
                raise RuntimeError("begin() an attempt first")
            send(Message(CFP, SUPERVISOR, active, conversation, number, self._cfp))
        messages, failures = self._collect(number, (PROPOSE, REFUSE), active)
        answers = [
            Answer(m.sender, m.content if m.performative is PROPOSE else None) for m in messages
        ]
        return answers, failures

    def award(
        self, number: int, winner: str, losers: tuple[str, ...]
    ) -> tuple[object | None, Failures]:
        """ACCEPT_PROPOSAL and REJECT_PROPOSAL; the winner's ACK content."""
        send, conversation = self.bus.send, self.bus.conversation
        send(Message(ACCEPT, SUPERVISOR, winner, conversation, number, None))
        if losers:
            send(Message(REJECT, SUPERVISOR, losers, conversation, number, None))
        acks, failures = self._collect(number, (ACK,), (winner,))
        return (acks[0].content if acks else None), failures

    def fail(self, agent: str, number: int, reason: str) -> None:
        """FAILURE to ``agent``."""
        conversation = self.bus.conversation
        self.bus.send(Message(FAILURE, SUPERVISOR, agent, conversation, number, Failure(reason)))

    def _collect(
        self, number: int, expected: tuple[Performative, ...], waiting: tuple[str, ...]
    ) -> tuple[list[Message], Failures]:
        """The answers of this round from ``waiting``, in their order, and who failed."""
        self.bus.deliver()
        inbox, timeout = self._inbox, self.timeout
        deadline = None if timeout is None else time.monotonic() + timeout
        asked = set(waiting)
        answers: dict[str, Message] = {}
        failures: Failures = []
        while len(answers) < len(asked):
            try:
                if deadline is None:
                    message = inbox.get_nowait()
                else:
                    message = inbox.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                break
            sender = message.sender
            if message.round != number or sender not in asked or sender in answers:
                continue  # late, unasked or repeated: ignored
            if message.performative not in expected:
                wanted = " or ".join(p.value for p in expected)
                failures.append(
                    (sender, f"answered {message.performative.value}, expected {wanted}")
                )
                asked.discard(sender)
                continue
            answers[sender] = message
        for agent in waiting:
            if agent not in answers and agent in asked:
                error = self.bus.errors.pop(agent, None)
                waited = "" if timeout is None else f" within {timeout:g} s"
                failures.append((agent, f"raised {error}" if error else f"no answer{waited}"))
        return [answers[a] for a in waiting if a in answers], failures

    def report(self) -> Record:
        """The bus's trace, counts and dropped messages since :meth:`begin`."""
        bus = self.bus
        counts = {str(k): v for k, v in bus.counts.items()}
        return Record(tuple(bus.trace), counts, tuple(bus.dropped))

    def close(self) -> None:
        """Stop the bus's threads (a bus of its own) and let go of the agents."""
        if self._bus is not None and self._given is None:
            self._bus.close()
        self._bus, self._team = None, None
