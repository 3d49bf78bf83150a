"""The Supervisory agent's round loop and its checks, with hand-made agents on a LocalBus."""

from __future__ import annotations

from mmagents import Footsteps, Robot, SolveSpec, Status
from mmagents.agents.bus import LocalBus
from mmagents.agents.checks import confirms, malformed
from mmagents.agents.protocol import Ack, Inform, Message, Performative, Proposal
from mmagents.agents.supervisor import Supervisor
from mmagents.agents.team import Member, TeamPlan
from mmagents.robot.joints import State
from mmagents.robot.kinematics import Kinematics
from mmagents.runtimes import Attempt
from mmagents.runtimes.direct import DirectRuntime
from mmagents.runtimes.messages import BusRuntime


def _attempt(start: State, target: tuple[float, float, float]) -> Attempt:
    """An attempt at ``target`` [m] from ``start``, epsilon 1 mm, no world."""
    return Attempt(SolveSpec(target, start, epsilon=1e-3), start)


def test_refusing_agents_end_the_run_without_a_move(robuter: Robot) -> None:
    bus = LocalBus(record=True)

    def refuse(message: Message) -> None:
        if message.performative is Performative.INFORM:
            bus.send(
                message._replace(
                    performative=Performative.REFUSE, sender="a", receiver="supervisor"
                )
            )

    runtime = BusRuntime(bus)
    runtime.connect(robuter, TeamPlan(()), Footsteps())  # no agent of its own: "a" below
    bus.register("a", refuse)
    supervisor = Supervisor(Kinematics(robuter), (-10.0, 10.0), ("a",), {"a": 0}, runtime)
    start = robuter.neutral_state()
    outcome = supervisor.run(_attempt(start, (1.0, 0.0, 0.5)), 10)
    assert outcome.status is Status.NO_IMPROVING_MOVE
    assert outcome.state == start and outcome.rounds == 1 and not outcome.failures


def test_checks_catch_what_the_agent_does_not_drive(robuter: Robot) -> None:
    start = robuter.neutral_state()
    inform = Inform(start, 1.0, robuter.q(start))
    moved_two = start._replace(joints=(0.1, 0.1, 0.0, 0.0, 0.0, 0.0))
    proposal = Proposal("ulm_joint1", "MoveUp", 0.5, moved_two)
    assert (
        malformed("ulm_joint1", proposal, inform, 0, robuter.joints)
        == "proposed to move what another agent drives"
    )
    good = proposal._replace(state=start.with_joint(0, 0.1))
    assert malformed("ulm_joint1", good, inform, 0, robuter.joints) == ""
    assert malformed("ulm_joint2", good, inform, 0, robuter.joints).startswith("malformed")
    assert malformed("ulm_joint1", good._replace(f_obj=2.0), inform, 0, robuter.joints) == (
        "proposed a move that does not lower f_Obj"
    )
    assert confirms(good, 0.5) and not confirms(good, 0.5 + 1e-6)
    assert Ack("MoveUp", start).state == start


class _Rogue:
    """An in-process agent that proposes to move a joint it does not drive."""

    name = "ulm_joint1"

    def decide(self, inform: Inform, target, aim=None) -> Proposal:
        return Proposal(self.name, "MoveUp", inform.f_obj / 2, inform.state.with_joint(1, 0.1))

    def reset(self) -> None:
        pass


def test_direct_calls_vet_the_proposal_they_examine(robuter: Robot) -> None:
    runtime = DirectRuntime()
    runtime.connect(robuter, TeamPlan(()), Footsteps())
    runtime._agents["ulm_joint1"] = _Rogue()  # type: ignore[assignment]
    plan = TeamPlan((Member("ulm_joint1", 0),))
    supervisor = Supervisor(Kinematics(robuter), (-10.0, 10.0), plan.names, plan.controls, runtime)
    outcome = supervisor.run(_attempt(robuter.neutral_state(), (1.0, 0.0, 0.5)), 10)
    assert outcome.status is Status.NO_IMPROVING_MOVE and outcome.state == robuter.neutral_state()
    (failure,) = outcome.failures
    assert (failure.agent, failure.round) == ("ulm_joint1", 1)
    assert failure.reason == "proposed to move what another agent drives"
    assert runtime.report().counts["FAILURE"] == 1


class _Raising(_Rogue):
    def decide(self, inform: Inform, target, aim=None) -> Proposal:
        raise RuntimeError("boom")


def test_direct_calls_fail_an_agent_that_raises_and_go_on(robuter: Robot) -> None:
    runtime = DirectRuntime()
    plan = TeamPlan.of(robuter)
    runtime.connect(robuter, plan, Footsteps(policy="exact"))
    runtime._agents["ulm_joint1"] = _Raising()  # type: ignore[assignment]
    supervisor = Supervisor(Kinematics(robuter), (-10.0, 10.0), plan.names, plan.controls, runtime)
    start = robuter.neutral_state()
    x, y, z = robuter.effector(start.with_joint(1, 0.4)).tolist()
    outcome = supervisor.run(_attempt(start, (x, y, z)), 50)
    (failure,) = outcome.failures
    assert (failure.agent, failure.round, failure.reason) == (
        "ulm_joint1",
        1,
        "raised RuntimeError: boom",
    )
    assert outcome.status is Status.REACHED  # the others carry on
    assert all(state.joints[0] == 0.0 for state in outcome.trajectory)
