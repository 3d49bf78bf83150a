"""Agents that fail mid-run: the solve carries on without them."""

from __future__ import annotations

import pytest

from mmagents import InvalidInput, Robot, Status, paper_task, solve
from mmagents.agents.faults import Fault
from mmagents.runtimes.messages import BusRuntime

TASK = paper_task(1)


def _solve(robot: Robot, faults=None, record_trace=False, round_timeout=None, **kwargs):
    """Task 1; with faults, on a bus whose agents are behind fault injectors."""
    if faults is None:
        kwargs.update(record_trace=record_trace, round_timeout=round_timeout)
    else:
        kwargs["runtime"] = BusRuntime(record=record_trace, timeout=round_timeout, faults=faults)
    return solve(robot, TASK.target, TASK.configuration, TASK.base, **kwargs)


@pytest.mark.parametrize("kind", ["raise", "garble"])
def test_failed_joint_never_moves_again(robuter: Robot, kind: str) -> None:
    solution = _solve(robuter, faults={"ulm_joint2": Fault(kind, round=4)}, record_trace=True)
    assert solution.status in (Status.REACHED, Status.NO_IMPROVING_MOVE)
    (failure,) = solution.failed
    assert (failure.agent, failure.round) == ("ulm_joint2", 4)
    assert (
        "raised RuntimeError: injected fault" if kind == "raise" else "not a finite number"
    ) in failure.reason
    moved_after = [
        s for s in solution.trajectory[3:] if s.joints[1] != solution.trajectory[2].joints[1]
    ]
    assert moved_after == []
    failures = [r for r in solution.trace if r["performative"] == "FAILURE"]
    assert [(r["receiver"], r["round"]) for r in failures] == [("ulm_joint2", 4)]
    assert not any(
        r["receiver"] == "ulm_joint2" for r in solution.trace if r["seq"] > failures[0]["seq"]
    )


def test_failure_at_round_k_equals_breaking_the_joint_from_round_k(robuter: Robot) -> None:
    k = 6
    faulty = _solve(robuter, faults={"ulm_joint2": Fault("raise", round=k)})
    before = _solve(robuter, max_iterations=k - 1)
    assert before.iterations == k - 1 and faulty.trajectory[: k - 1] == before.trajectory
    after = solve(
        robuter,
        TASK.target,
        robuter.configuration_deg(before.final),
        robuter.base_paper(before.final),
        broken=["ulm_joint2"],
    )
    assert faulty.final == after.final
    assert faulty.trajectory[k - 1 :] == after.trajectory
    assert (
        faulty.f_obj_mm == after.f_obj_mm
        and faulty.iterations == before.iterations + after.iterations
    )


def test_hanging_agent_times_out_on_a_threaded_bus(robuter: Robot) -> None:
    solution = _solve(
        robuter,
        faults={"base": Fault("hang", round=3, hang_s=1.0)},
        round_timeout=0.2,
        max_iterations=40,
    )
    (failure,) = solution.failed
    assert (failure.agent, failure.round) == ("base", 3)
    assert failure.reason == "no answer within 0.2 s"
    assert all(s.base == solution.trajectory[1].base for s in solution.trajectory[2:])
    # Without the fault the same threaded solve equals the synchronous one.
    threaded = _solve(robuter, round_timeout=5.0, max_iterations=40)
    local = _solve(robuter, max_iterations=40)
    assert threaded.final == local.final and threaded.steps == local.steps


def test_winner_failing_before_ack_loses_nothing(robuter: Robot) -> None:
    # Unfaulted, the base wins round 1 with TurnRight.
    assert _solve(robuter, max_iterations=1).steps[0][:2] == ("base", "TurnRight")
    solution = _solve(
        robuter,
        faults={"base": Fault("raise", round=1, on=("ACCEPT_PROPOSAL",))},
        max_iterations=5,
        record_trace=True,
    )
    (failure,) = solution.failed
    assert (failure.agent, failure.round) == ("base", 1)
    assert solution.rounds == solution.iterations + 1  # round 1 ended without a move
    assert all(s.base == solution.initial.base for s in solution.trajectory)
    # Round 2 starts from the untouched initial state.
    informs = [r for r in solution.trace if r["performative"] == "INFORM" and r["round"] == 2]
    assert informs[0]["content"]["f_obj_mm"] == pytest.approx(solution.f_obj_init_mm, rel=1e-15)


def test_every_agent_failing_ends_with_no_improving_move(robuter: Robot) -> None:
    faults = {name: Fault("raise", round=2) for name in (*robuter.joint_names, "base")}
    solution = _solve(robuter, faults=faults)
    assert solution.status is Status.NO_IMPROVING_MOVE
    assert solution.iterations == 1 and len(solution.failed) == 7


def test_bad_fault_and_timeout(robuter: Robot) -> None:
    with pytest.raises(InvalidInput, match="one of: raise, hang, garble"):
        Fault("explode")
    with pytest.raises(InvalidInput, match="round_timeout"):
        _solve(robuter, round_timeout=0.0)
