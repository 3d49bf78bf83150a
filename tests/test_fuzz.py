"""Fuzzed inputs: every call ends in a Solution or one of the project's own errors."""

from __future__ import annotations

import contextlib
import io
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mmagents import Footsteps, MMAgentsError, Robot, Solution, solve
from mmagents.cli.main import run

ROBOT = Robot.load("robuter_ulm")
NASTY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, 1e9, 1e10, -1.0]),
    st.integers(-(10**12), 10**12),
)
VECTOR = st.one_of(
    st.lists(NASTY, max_size=8),
    st.none(),
    st.just("abc"),
    st.just([]),
    st.just({"x": 1}),
    st.just([[1, 2, 3]]),
    st.just("z" * 10_000),
)
BROKEN = st.one_of(
    st.none(),
    st.sampled_from(["none", "joints_3_4", "base", "everything"]),
    st.lists(
        st.one_of(
            st.sampled_from([*ROBOT.joint_names, "base", "elbow", "0", "7", ""]), st.integers(-3, 9)
        ),
        max_size=4,
    ),
)
COORD = st.floats(-3000, 3000)
VALID = {
    "target": st.tuples(COORD, COORD, st.floats(0, 2000)),
    "configuration": st.lists(st.floats(-120, 120), min_size=6, max_size=6),
    "base": st.tuples(COORD, COORD, st.floats(-720, 720)),
    "footsteps": st.one_of(
        st.tuples(st.floats(0.01, 30), st.floats(0.01, 500), st.floats(0.01, 30)),
        st.sampled_from(["adaptive", "exact"]),
    ),
    "epsilon": st.floats(0.01, 100),
    "broken": st.one_of(st.none(), st.sampled_from(["none", "joints_3_4", "base"])),
}
HOSTILE = {
    "target": VECTOR,
    "configuration": VECTOR,
    "base": VECTOR,
    "footsteps": st.one_of(
        st.lists(NASTY, min_size=0, max_size=4), st.sampled_from(["fast", "", "exact " * 50])
    ),
    "epsilon": NASTY,
    "broken": BROKEN,
}


@st.composite
def calls(draw: st.DrawFn) -> dict:
    """A valid call with none, one or two of its arguments replaced by hostile values."""
    spoiled = draw(st.sets(st.sampled_from(sorted(VALID)), max_size=2))
    return {k: draw(HOSTILE[k] if k in spoiled else VALID[k]) for k in VALID}


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(call=calls(), max_iterations=st.integers(-2, 40))
def test_api_never_raises_a_foreign_exception(call: dict, max_iterations: int) -> None:
    if call["footsteps"] in ("adaptive", "exact"):
        call["footsteps"] = Footsteps(policy=call["footsteps"])
    try:
        result = solve(ROBOT, max_iterations=max_iterations, **call)
    except MMAgentsError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert isinstance(result, Solution)
    assert math.isfinite(result.f_obj_mm) and result.f_obj_mm <= result.f_obj_init_mm
    assert result.iterations <= max_iterations


TOKENS = st.sampled_from(
    [
        "--target",
        "--config",
        "--base",
        "--footsteps",
        "--epsilon",
        "--max-iterations",
        "--broken",
        "--task",
        "--robot",
        "--ee-frame",
        "--mobile-base",
        "--json",
        "--bogus",
        "adaptive",
        "exact",
        "base",
        "nan",
        "inf",
        "-inf",
        "1e400",
        "-0",
        "0",
        "1",
        "5",
        "-330",
        "1080",
        "abc",
        "",
        "ulm_joint3",
        "robuter_ulm",
        "/nonexistent.urdf",
        "3",
        "9",
        "-1",
        "1.5",
        "a" * 300,  # a name the file system refuses
        "/tmp/" + "b" * 300 + ".urdf",
        "x/" * 2000,
        "/dev/full",
        "/proc/version",
        "-",
    ]
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(TOKENS, max_size=12))
def test_cli_never_shows_a_traceback(tokens: list[str]) -> None:
    argv = ["solve-target", *tokens, "--max-iterations", "30"]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run(argv)
    assert code in (0, 2, 3), (argv, code)  # ran, bad input, unreachable; never 1 (internal)
    assert "Traceback" not in out.getvalue() + err.getvalue()
    if code == 2:
        lines = err.getvalue().strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (argv, err.getvalue())


def test_usage_errors_are_one_line() -> None:
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert run(["solve-target", "--epsilon", "abc"]) == 2
    assert err.getvalue().startswith("error: Invalid value for '--epsilon'")
    assert len(err.getvalue().strip().splitlines()) == 1
