"""Rounds as direct calls on agents in this process: no message objects, no mailbox.

The contract-net is the same as on a bus: each active agent gets the round's INFORM content
(and the attempt's target and aim, as the CFP gives them) through
:meth:`~mmagents.agents.control.ControlAgent.decide`, whose return value is its PROPOSE or
REFUSE; the winner's ACCEPT_PROPOSAL is :meth:`~mmagents.agents.control.ControlAgent.execute`,
whose return value is its ACK. Each agent still decides alone, from its own state and the
INFORM content. Messages are counted as a bus would count them (each receiver once), so a
Solution reports the same counts on either runtime; nothing is recorded message by message
(a trace needs :class:`~mmagents.runtimes.messages.BusRuntime`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mmagents.agents.protocol import Performative, unchecked
from mmagents.agents.runtime import Answer, Failures, Record, Target
from mmagents.agents.team import Team, spawn

if TYPE_CHECKING:
    from mmagents.agents.control import ControlAgent
    from mmagents.agents.footsteps import Footsteps
    from mmagents.agents.protocol import Inform
    from mmagents.agents.runtime import Attempt
    from mmagents.agents.team import TeamPlan
    from mmagents.robot.robot import Robot
    from mmagents.robot.rotations import Aim

_ORDER = tuple(Performative)


class DirectRuntime:
    """The agents as objects in this process, each round's exchanges as method calls."""

    trusted = True

    def __init__(self) -> None:
        self._team: Team | None = None
        self._agents: dict[str, ControlAgent] = {}
        self._counts = dict.fromkeys(_ORDER, 0)
        self._target: Target = (0.0, 0.0, 0.0)  # the attempt's, from begin
        self._aim: Aim | None = None

    def connect(self, robot: Robot, plan: TeamPlan, footsteps: Footsteps) -> None:
        """Spawn the plan's agents here."""
        self._team = spawn(robot, plan, footsteps)
        self._agents = {agent.name: agent for agent in self._team.agents}

    def begin(self, attempt: Attempt) -> None:
        """The agents forget the last attempt and keep to this one's world; counts restart.

        The attempt's target and aim are kept for each agent's ``decide`` (the CFP's).
        """
        if self._team is not None:
            self._team.reset(attempt.world)
        self._target, self._aim = attempt.target, attempt.aim
        self._counts = dict.fromkeys(_ORDER, 0)

    def call(
        self, number: int, inform: Inform, active: tuple[str, ...]
    ) -> tuple[list[Answer], Failures]:
        """Each active agent's ``decide``; an agent that raises has failed."""
        counts, agents, target, aim = self._counts, self._agents, self._target, self._aim
        counts[Performative.INFORM] += len(active)
        if number == 1:
            counts[Performative.CFP] += len(active)
        answers: list[Answer] = []
        failures: Failures = []
        proposed = 0
        for name in active:
            try:
                proposal = agents[name].decide(inform, target, aim)
            except Exception as exc:  # an agent's failure must not take the others down
                failures.append((name, f"raised {type(exc).__name__}: {exc}"))
                continue
            answers.append(unchecked(Answer, (name, proposal)))
            if proposal is not None:
                proposed += 1
        counts[Performative.PROPOSE] += proposed
        counts[Performative.REFUSE] += len(answers) - proposed
        return answers, failures

    def award(
        self, number: int, winner: str, losers: tuple[str, ...]
    ) -> tuple[object | None, Failures]:
        """The winner's ``execute``; the losers need no call (they decide anew)."""
        counts = self._counts
        counts[Performative.ACCEPT_PROPOSAL] += 1
        counts[Performative.REJECT_PROPOSAL] += len(losers)
        try:
            ack = self._agents[winner].execute()
        except Exception as exc:
            return None, [(winner, f"raised {type(exc).__name__}: {exc}")]
        if ack is not None:
            counts[Performative.ACK] += 1
        return ack, []

    def fail(self, agent: str, number: int, reason: str) -> None:
        """Count the FAILURE; the agent is simply not called again."""
        self._counts[Performative.FAILURE] += 1

    def report(self) -> Record:
        """The counts since :meth:`begin` (no trace, nothing dropped)."""
        return Record((), {str(k): v for k, v in self._counts.items()}, ())

    def close(self) -> None:
        """Let go of the agents."""
        self._team, self._agents = None, {}
