"""The compiled core against the Python agents it twins: the same Solution, move for move.

Targets are made by forward kinematics of seeded random joint values (and bases), so each
is reachable; both runtimes solve each one with Solvers of their own, and the Solutions
must be equal as values (every field but the wall time: statuses, rounds, iterations, moves
per agent, restarts, message counts, every f_Obj and joint value). The twins do the same
floating-point operations in the same order, so equal here means to the last bit.
"""

from __future__ import annotations

import subprocess
import sys
import warnings

import pytest

from mmagents import Footsteps, Robot, Solver, SolveSpec, solve, solve_many
from mmagents.foundation.errors import InvalidInput
from mmagents.runtimes import compiled
from mmagents.runtimes.compiled import CompiledRuntime
from mmagents.runtimes.direct import DirectRuntime
from mmagents.solving.choose import RuntimeOptions, make_runtime
from tests.conftest import THIRD_PARTY, fk_poses, third_party_path

pytestmark = pytest.mark.skipif(not compiled.available(), reason=f"{compiled.WHY_NOT}")

#: Targets per robot, kind and policy: 4 robots x 2 kinds x 2 policies x 25 = 400 solves.
N = 25
#: The fixed policy stops where no step improves; a budget keeps the Python side short.
FIXED_BUDGET = 1500


def _robot(name: str) -> Robot:
    if name == "robuter_ulm":
        return Robot.load(name)
    key = "tiago" if name == "tiago+base" else name
    return Robot.from_urdf(
        third_party_path(key), ee_frame=THIRD_PARTY[key][1], mobile_base=name == "tiago+base"
    )


ROBOTS = {name: _robot(name) for name in ("robuter_ulm", "ur5", "panda", "tiago+base")}


def _specs(robot: Robot, kind: str, policy: str, seed: int) -> list[SolveSpec]:
    budget = {"max_iterations": FIXED_BUDGET} if policy == "fixed" else {}
    specs = []
    for pose in fk_poses(robot, N, seed):
        target = (pose.translation * 1000.0).tolist()
        extra = {"orientation": pose.rotation} if kind == "pose" else {}
        specs.append(SolveSpec.from_user_units(robot, target, **budget, **extra))
    return specs


def _footsteps(policy: str) -> Footsteps:
    return Footsteps(policy="exact") if policy == "exact" else Footsteps(1.0, 5.0, 1.0)


@pytest.mark.parametrize("policy", ["exact", "fixed"])
@pytest.mark.parametrize("kind", ["position", "pose"])
@pytest.mark.parametrize("name", list(ROBOTS))
def test_the_core_solves_as_the_python_agents(name: str, kind: str, policy: str) -> None:
    robot = ROBOTS[name]
    specs = _specs(robot, kind, policy, seed=len(name) + 7 * (kind == "pose"))
    footsteps = _footsteps(policy)
    with (
        Solver(robot, footsteps=footsteps, runtime=DirectRuntime()) as python,
        Solver(robot, footsteps=footsteps, runtime=CompiledRuntime()) as core,
    ):
        solutions = []
        for spec in specs:
            expected, got = python.solve(spec), core.solve(spec)
            assert got == expected, (name, kind, policy, spec.target)
            solutions.append(got)
    # Not a vacuous pass: the solves moved, and exact footsteps reached most targets.
    assert all(s.iterations > 0 and s.message_counts["ACK"] == s.iterations for s in solutions)
    if policy == "exact":
        assert sum(s.status == "reached" for s in solutions) >= 0.8 * N


def test_restarts_broken_agents_and_budgets_are_the_same() -> None:
    robot = ROBOTS["ur5"]
    pose = fk_poses(robot, 1, seed=3)[0]
    target = (pose.translation * 1000.0).tolist()
    cases = [
        {"footsteps": "exact", "restarts": 3, "seed": 5, "max_iterations": 40},
        {"footsteps": "exact", "broken": "joints_3_4", "orientation": pose.rotation},
        {"footsteps": (2.0, 5.0, 2.0), "max_iterations": 7},
        {"footsteps": "exact", "epsilon": 1e-3, "orientation": pose.rotation, "free_axis": "z"},
    ]
    for case in cases:
        expected = solve(robot, target, runtime="python", **case)
        got = solve(robot, target, runtime="compiled", **case)
        assert got == expected, case
        assert got.iterations > 0


def test_an_unreachable_height_and_a_met_start_end_alike() -> None:
    robot = ROBOTS["robuter_ulm"]
    start = robot.effector(robot.neutral_state()) * 1000.0
    for target in ([500.0, 0.0, 50_000.0], start.tolist()):
        expected = solve(robot, target, footsteps="exact", runtime="python")
        got = solve(robot, target, footsteps="exact", runtime="compiled")
        assert got == expected and got.iterations == 0


@pytest.mark.parametrize("name", ["ur5", "tiago+base"])
def test_the_cores_steps_and_states_are_the_solutions_types_and_untracked(name: str) -> None:
    """The core makes the Solution's Steps and States itself, as the cycle collector leaves them.

    Each is an instance of the Python type (equal values of another type would compare
    equal too), and neither they nor their tuples hold anything that could refer back, so
    the core leaves them untracked (CPython untracks such plain tuples, never a subtype's).
    """
    import gc

    from mmagents import State, Step

    robot = ROBOTS[name]
    pose = fk_poses(robot, 1, seed=5)[0]
    target = (pose.translation * 1000.0).tolist()
    for extra in ({}, {"orientation": pose.rotation}):
        expected = solve(robot, target, footsteps="exact", runtime="python", **extra)
        got = solve(robot, target, footsteps="exact", runtime="compiled", **extra)
        moves = len(got.steps)  # the best attempt's
        assert got == expected and moves > 0
        assert [type(s) for s in got.steps] == [Step] * moves
        assert [type(s) for s in got.trajectory] == [State] * moves
        for made, python in zip(got.steps, expected.steps, strict=True):
            assert [type(v) for v in made] == [type(v) for v in python]
        held = [got.steps, got.trajectory, *got.steps, *got.trajectory]
        held += [s.joints for s in got.trajectory] + [s.base for s in got.trajectory if s.base]
        assert not any(gc.is_tracked(item) for item in held)
        assert all(gc.is_tracked(item) for item in expected.steps)  # the Python's: a subtype's
        gc.collect()  # nothing the Solution holds is freed under it
        assert got == expected


def test_cpythons_hypot_is_no_less_than_its_larger_argument() -> None:
    """The premise of the core's py_hypot_below: a norm below a bound needs both below it.

    The core decides ``math.hypot(x, y) < bound`` by the larger magnitude alone when it
    reaches the bound; that is the Python's answer only if CPython's hypot never rounds
    below its larger argument. Checked on pairs of every scale, ratio and sign.
    """
    import math
    import random

    rng = random.Random(3)
    for _ in range(200_000):
        x = math.ldexp(rng.random(), rng.randint(-1074, 1023)) * rng.choice((1.0, -1.0))
        y = x * math.ldexp(rng.random(), -rng.randint(0, 60)) * rng.choice((1.0, -1.0))
        for a, b in ((x, y), (y, x)):
            assert math.hypot(a, b) >= max(abs(a), abs(b)), (a, b)


def test_progress_is_told_each_move_from_the_core() -> None:
    robot = ROBOTS["panda"]
    told: list[tuple[int, float]] = []
    pose = fk_poses(robot, 1, seed=11)[0]
    target = (pose.translation * 1000.0).tolist()
    got = solve(
        robot, target, footsteps="exact", runtime="compiled", progress=lambda *a: told.append(a)
    )
    assert [n for n, _ in told] == list(range(1, got.iterations + 1))
    assert told[-1][1] == pytest.approx(got.f_obj_mm, abs=1e-12)


def test_the_default_runtime_is_the_core_and_python_is_the_reference() -> None:
    robot = ROBOTS["ur5"]
    assert isinstance(make_runtime(robot, RuntimeOptions()), CompiledRuntime)
    assert type(make_runtime(robot, RuntimeOptions(runtime="python"))) is DirectRuntime
    with Solver(robot, footsteps="exact") as solver:
        assert isinstance(solver.runtime, CompiledRuntime)


def test_the_core_records_no_trace_and_says_so() -> None:
    robot = ROBOTS["ur5"]
    with pytest.raises(InvalidInput, match=r"record_trace.*'local' or 'python'"):
        make_runtime(robot, RuntimeOptions(runtime="compiled", record_trace=True))
    traced = solve(robot, [400, 100, 300], footsteps="exact", record_trace=True)
    assert traced.trace  # on the message runtime, as ever


@pytest.mark.parametrize("policy", ["adaptive", "fuzzy"])
def test_other_policies_fall_back_to_the_python_agents(policy: str) -> None:
    robot = ROBOTS["robuter_ulm"]
    runtime = CompiledRuntime()
    with Solver(robot, footsteps=Footsteps(policy=policy), runtime=runtime) as solver:
        spec = SolveSpec.from_user_units(robot, [900, 200, 700])
        assert runtime.run_attempt is not None
        got = solver.solve(spec)
    expected = solve(robot, [900, 200, 700], footsteps=Footsteps(policy=policy), runtime="python")
    assert got == expected and got.iterations > 0


def test_solve_many_on_threads_equals_one_thread() -> None:
    robot = ROBOTS["panda"]
    specs = _specs(robot, "pose", "exact", seed=21)
    one = solve_many(robot, specs, footsteps="exact")
    two = solve_many(robot, specs, footsteps="exact", workers=2)
    assert two == one and len(two) == N
    with pytest.raises(InvalidInput, match="workers"):
        solve_many(robot, specs, workers=2, processes=2)


def test_no_core_runs_the_python_agents(tmp_path: object) -> None:
    code = (
        "from mmagents.runtimes import compiled; from mmagents import Robot, Solver;"
        "from mmagents.runtimes.direct import DirectRuntime;"
        "assert not compiled.available(), compiled.WHY_NOT;"
        "s = Solver(Robot.load('robuter_ulm'), footsteps='exact');"
        "assert type(s.runtime) is DirectRuntime; print(compiled.WHY_NOT)"
    )
    env = {"MMAGENTS_NO_CORE": "1", "PATH": "/usr/bin:/bin"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "MMAGENTS_NO_CORE is set"


def test_a_core_built_against_another_pinocchio_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    import pinocchio

    monkeypatch.setattr(pinocchio, "__version__", "0.0.1")
    core, why = compiled._load_core()
    assert core is None
    assert why is not None and "built against Pinocchio 4.1.0 but Pinocchio 0.0.1" in why
    monkeypatch.setattr(compiled, "_CORE", None)
    monkeypatch.setattr(compiled, "WHY_NOT", why)
    monkeypatch.setattr(compiled, "_warned", False)
    with pytest.warns(RuntimeWarning, match="the Python agents run"):
        runtime = compiled.default_runtime()
    assert type(runtime) is DirectRuntime
    with pytest.raises(InvalidInput, match=r"runtime.*compiled.*reinstall"):
        CompiledRuntime()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compiled.default_runtime()  # said once
