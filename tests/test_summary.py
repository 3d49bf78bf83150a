"""The text summary says what the JSON says about agents that failed."""

from __future__ import annotations

import json

from tests.conftest import run_cli


def test_agents_that_failed_are_named_in_the_text_as_in_the_json() -> None:
    args = ("solve-target", "--task", "3", "--round-timeout", "1e-9")
    as_json = run_cli(*args, "--json")
    as_text = run_cli(*args)
    assert as_json.returncode == as_text.returncode == 0, as_json.stderr + as_text.stderr
    failed = json.loads(as_json.stdout)["failed"]
    assert [f["agent"] for f in failed] == [f"ulm_joint{i}" for i in range(1, 7)] + ["base"]
    line = next(x for x in as_text.stdout.splitlines() if x.startswith("  failed agents"))
    named = "; ".join(f"{f['agent']} (round {f['round']}: {f['reason']})" for f in failed)
    assert line == f"  failed agents ({len(failed)}): {named}"
    assert "no answer within 1e-09 s" in line


def test_no_failed_agents_line_when_none_failed() -> None:
    result = run_cli("solve-target", "--task", "3", "--footsteps", "exact")
    assert result.returncode == 0, result.stderr
    assert "failed agents" not in result.stdout
    assert "target reached" in result.stdout.splitlines()[0]
