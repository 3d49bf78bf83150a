"""Messages and traces: the contract-net sequence of the paper's Figure 4."""

from __future__ import annotations

import json
import math

import pytest

from mmagents import Robot, paper_task, solve
from mmagents.solving.trace import mermaid, read_jsonl, write_jsonl

AGENTS = [f"ulm_joint{i}" for i in range(1, 7)] + ["base"]


def _expected_round(
    number: int, winner: str, replies: dict[str, str]
) -> list[tuple[str, str, str]]:
    """One round as Figure 4 draws it: INFORM, CFP (first round only), PROPOSE/REFUSE,
    ACCEPT to the winner, REJECT to every other agent, ACK from the winner."""
    rows = [("INFORM", "supervisor", a) for a in AGENTS]
    if number == 1:
        rows += [("CFP", "supervisor", a) for a in AGENTS]
    rows += [(replies[a], a, "supervisor") for a in AGENTS]
    rows.append(("ACCEPT_PROPOSAL", "supervisor", winner))
    rows += [("REJECT_PROPOSAL", "supervisor", a) for a in AGENTS if a != winner]
    rows.append(("ACK", winner, "supervisor"))
    return rows


def test_trace_follows_figure_4(robuter: Robot) -> None:
    task = paper_task(1)
    solution = solve(
        robuter, task.target, task.configuration, task.base, max_iterations=3, record_trace=True
    )
    trace = solution.trace
    assert [r["seq"] for r in trace] == list(range(1, len(trace) + 1))
    assert {r["conversation_id"] for r in trace} == {"cnp-1"}
    expected = []
    for number, step in enumerate(solution.steps, start=1):
        replies = {
            r["sender"]: r["performative"]
            for r in trace
            if r["round"] == number
            and r["receiver"] == "supervisor"
            and r["performative"] in ("PROPOSE", "REFUSE")
        }
        assert set(replies) == set(AGENTS)
        assert replies[step.agent] == "PROPOSE"
        expected += _expected_round(number, step.agent, replies)
    assert [(r["performative"], r["sender"], r["receiver"]) for r in trace] == expected
    # The accepted proposal is the lowest f_Obj of its round (the step's f_Obj is the
    # supervisor's own DKM of it, equal to the agent's closed form but for rounding).
    for number, step in enumerate(solution.steps, start=1):
        proposals = [
            r["content"] for r in trace if r["round"] == number and r["performative"] == "PROPOSE"
        ]
        lowest = min(proposals, key=lambda p: p["f_obj_mm"])
        assert lowest["agent"] == step.agent and lowest["move"] == step.move
        assert lowest["f_obj_mm"] == pytest.approx(step.f_obj_mm, rel=1e-12)
    assert solution.message_counts == {
        "INFORM": 21,
        "CFP": 7,
        "PROPOSE": sum(r["performative"] == "PROPOSE" for r in trace),
        "REFUSE": sum(r["performative"] == "REFUSE" for r in trace),
        "ACCEPT_PROPOSAL": 3,
        "REJECT_PROPOSAL": 18,
        "ACK": 3,
    }


def test_inform_carries_state_and_f_obj(robuter: Robot) -> None:
    task = paper_task(1)
    solution = solve(
        robuter, task.target, task.configuration, task.base, max_iterations=2, record_trace=True
    )
    informs = [r for r in solution.trace if r["performative"] == "INFORM" and r["round"] == 2]
    after_first = solution.trajectory[0]
    # Values at the edge are in mm and deg, each labelled with its unit.
    x, y, theta = after_first.base
    for record in informs:
        state = record["content"]["state"]
        assert state["base"] == pytest.approx(
            {"x_mm": 1000 * x, "y_mm": 1000 * y, "theta_deg": math.degrees(theta)}, abs=1e-12
        )
        assert [c["joint"] for c in state["configuration"]] == list(robuter.joint_names)
        assert [c["value"] for c in state["configuration"]] == pytest.approx(
            [math.degrees(v) for v in after_first.joints], abs=1e-12
        )
        assert {c["unit"] for c in state["configuration"]} == {"deg"}
        assert record["content"]["f_obj_mm"] == pytest.approx(solution.steps[0].f_obj_mm, rel=1e-15)
    cfp = [r for r in solution.trace if r["performative"] == "CFP"]
    assert cfp[0]["content"]["target_mm"] == pytest.approx(list(task.target), abs=1e-12)


def test_jsonl_round_trip_and_mermaid(robuter: Robot, tmp_path) -> None:
    task = paper_task(1)
    solution = solve(
        robuter, task.target, task.configuration, task.base, max_iterations=2, record_trace=True
    )
    path = tmp_path / "trace.jsonl"
    write_jsonl(solution.trace, path)
    assert read_jsonl(path) == [json.loads(json.dumps(r)) for r in solution.trace]
    assert not list(tmp_path.glob(".*.tmp"))
    diagram = mermaid(read_jsonl(path), max_rounds=1)
    assert diagram.startswith("sequenceDiagram\n    participant supervisor\n")
    assert "supervisor->>ulm_joint1: CFP" in diagram
    assert diagram.count("ACCEPT_PROPOSAL") == 1
    assert "more messages not drawn" in diagram
