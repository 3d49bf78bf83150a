"""The runtime gets the problem once an attempt, whole: ``Runtime.begin(attempt)``.

The team's settings (its plan, its footsteps) reach a runtime at ``connect``, once for a
Solver's life; the problem (the spec: target, aim, world, thresholds) and the attempt's
start at ``begin``, once an attempt, a restart beginning again with its new start; a round's
``call`` carries the round alone (its number, the INFORM content, the active agents).
"""

from __future__ import annotations

import inspect

from mmagents import Footsteps, Robot, Scene, Solver, SolveSpec, Status, paper_task
from mmagents.agents.protocol import CallForProposal, Inform, Performative
from mmagents.agents.supervisor import Supervisor
from mmagents.runtimes import Attempt, BusRuntime, DirectRuntime, Runtime

#: {1, 5, 1} stops 2.09 mm short of task 3: a restart has something to do.
SHORT = paper_task(3)
#: Task 1, which {1, 5, 1} ends 1.12 mm short of, with no restart by default.
FIRST = paper_task(1)


class _Recording:
    """What a runtime is given: each begin's attempt (and how many calls came before it),
    each call's arguments. ``call`` takes the round's three alone: a target or an aim
    given it would raise TypeError."""

    def __init__(self, **options: object) -> None:
        super().__init__(**options)  # type: ignore[call-arg]
        self.begun: list[tuple[Attempt, int]] = []
        self.calls: list[tuple[int, Inform, tuple[str, ...]]] = []

    def begin(self, attempt: Attempt) -> None:
        self.begun.append((attempt, len(self.calls)))
        super().begin(attempt)  # type: ignore[misc]

    def call(self, number: int, inform: Inform, active: tuple[str, ...]):  # type: ignore[no-untyped-def]
        self.calls.append((number, inform, active))
        return super().call(number, inform, active)  # type: ignore[misc]


class _RecordingDirect(_Recording, DirectRuntime):
    pass


class _RecordingBus(_Recording, BusRuntime):
    pass


def _spec(robot: Robot, task=FIRST, **options) -> SolveSpec:  # type: ignore[no-untyped-def]
    return SolveSpec.from_user_units(robot, task.target, task.configuration, task.base, **options)


def test_the_protocol_takes_the_problem_at_begin_and_the_round_alone_at_call() -> None:
    def parameters(function: object) -> list[str]:
        return list(inspect.signature(function).parameters)  # type: ignore[arg-type]

    assert parameters(Runtime.connect) == ["self", "robot", "plan", "footsteps"]
    assert parameters(Runtime.begin) == ["self", "attempt"]
    assert parameters(Runtime.call) == ["self", "number", "inform", "active"]
    for runtime in (DirectRuntime, BusRuntime):
        assert parameters(runtime.begin) == ["self", "attempt"]
        assert parameters(runtime.call) == ["self", "number", "inform", "active"]
    # The Supervisor is the team's; the problem comes with run, once (with the attempt's
    # budgets: its moves, and a time no round begins past).
    assert not {"aim", "epsilon_rot", "world", "target"} & set(parameters(Supervisor))
    assert parameters(Supervisor.run) == [
        "self",
        "attempt",
        "max_iterations",
        "on_move",
        "deadline",
    ]
    assert Attempt._fields == ("spec", "start", "world", "clearance")


def test_a_solve_begins_its_runtime_once_with_the_spec_whole(robuter: Robot) -> None:
    spec = _spec(robuter)
    runtime = _RecordingDirect()
    with Solver(robuter, runtime=runtime) as solver:
        solution = solver.solve(spec)
    with Solver(robuter) as plain:
        alike = plain.solve(spec)
    assert solution.status is alike.status is Status.NO_IMPROVING_MOVE  # 1.12 mm short
    assert solution.restarts == 0  # none by default
    ((attempt, calls_before),) = runtime.begun
    assert calls_before == 0
    assert attempt.spec is spec  # a position spec is solved as given (nothing to weigh)
    assert attempt.start == spec.start and attempt.target == spec.target
    assert attempt.aim is None and attempt.world is None and attempt.clearance is None
    # Every round's call carries the round alone: its number, the INFORM, the active agents.
    assert [number for number, _, _ in runtime.calls] == list(range(1, solution.rounds + 1))
    assert all(isinstance(inform, Inform) for _, inform, _ in runtime.calls)
    assert all(active == solution.agents for _, _, active in runtime.calls)
    assert runtime.calls[0][1].state == spec.start
    # The recording changed nothing.
    assert (solution.iterations, solution.steps, solution.final, solution.message_counts) == (
        alike.iterations,
        alike.steps,
        alike.final,
        alike.message_counts,
    )


def test_each_restart_begins_again_with_its_new_start(robuter: Robot) -> None:
    spec = _spec(robuter, SHORT, restarts=3, seed=7)
    runtime = _RecordingDirect()
    with Solver(robuter, runtime=runtime) as solver:
        solution = solver.solve(spec)
    assert solution.restarts >= 1
    assert len(runtime.begun) == solution.restarts + 1
    attempts = [attempt for attempt, _ in runtime.begun]
    assert all(attempt.spec is spec for attempt in attempts)  # the one problem, whole
    assert attempts[0].start == spec.start
    starts = [attempt.start for attempt in attempts]
    assert len(set(starts)) == len(starts)  # each restart its own start
    assert all(start.base == spec.start.base for start in starts)  # joints drawn alone
    assert solution.initial in starts
    # Each attempt's rounds are numbered from 1 again, and its first INFORM is at its start.
    edges = [before for _, before in runtime.begun]
    for attempt, first in zip(attempts, edges, strict=True):
        number, inform, _ = runtime.calls[first]
        assert number == 1 and inform.state == attempt.start
    assert edges == sorted(edges) and len(set(edges)) == len(edges)
    assert len(runtime.calls) == solution.rounds


def _table() -> Scene:
    return Scene.loads("[[box]]\nname = 'table'\nsize = [600, 600, 40]\nposition = [900, 0, 0]\n")


def test_the_bus_runtime_makes_each_attempts_cfp_from_its_begin(robuter: Robot) -> None:
    spec = _spec(
        robuter,
        max_iterations=30,
        restarts=0,
        orientation=(0.0, 90.0, 0.0),
        scene=_table(),
    )
    assert spec.world is not None and spec.pose is not None
    runtime = _RecordingBus(record=True)
    footsteps = Footsteps(policy="exact")
    with Solver(robuter, footsteps=footsteps, runtime=runtime) as solver:
        solver.solve(spec)
        ((attempt, _),) = runtime.begun
        weighed = spec.weighed(robuter)
        assert attempt.spec == weighed and attempt.aim == weighed.aim is not None
        assert attempt.world is not None and attempt.world.spec == spec.world
        assert attempt.clearance is not None and attempt.clearance > spec.world.margin
        cfps = [m for m in runtime.report().trace if m.performative is Performative.CFP]
        # One CFP an attempt (the trace lists it to each agent), on round 1: the attempt's
        # target and aim, the team's footsteps and the world's spec (what agents on other
        # hosts build their checks from).
        assert [m.receiver for m in cfps] == list(solver.plan.names)
        expected = CallForProposal(spec.target, footsteps, weighed.aim, spec.world)
        assert all(m.round == 1 and m.content == expected for m in cfps)
        # The agents spawned here keep to the attempt's built world.
        assert runtime._team is not None
        assert all(agent.world is attempt.world for agent in runtime._team.agents)
        # Another problem, begun on the same runtime: its CFP is its own.
        other = spec.aimed_at((400.0, 100.0, 900.0))
        solver.solve(other)
        cfp = next(m for m in runtime.report().trace if m.performative is Performative.CFP)
        assert cfp.content.target == other.target == (0.4, 0.1, 0.9)
        assert len(runtime.begun) == 2 and runtime.begun[1][0].spec.target == other.target


def test_a_direct_runtime_keeps_the_attempts_target_and_aim_for_its_agents(
    robuter: Robot,
) -> None:
    spec = _spec(robuter, orientation=(0.0, 90.0, 0.0), max_iterations=5, restarts=0)
    decided: list[tuple[object, object]] = []
    runtime = DirectRuntime()
    with Solver(robuter, runtime=runtime) as solver:
        for agent in runtime._agents.values():
            decide = agent.decide

            def recording(inform, target, aim=None, decide=decide):  # type: ignore[no-untyped-def]
                decided.append((target, aim))
                return decide(inform, target, aim)

            agent.decide = recording  # type: ignore[method-assign]
        solver.solve(spec)
    weighed = spec.weighed(robuter)
    assert decided and all(pair == (spec.target, weighed.aim) for pair in decided)
