"""Many targets: a reusable Solver and solve_many give what one solve per target gives."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from mmagents import (
    Footsteps,
    InvalidInput,
    Robot,
    Scene,
    Solver,
    SolveSpec,
    State,
    paper_task,
    solve,
    solve_many,
)
from mmagents.scene.collisions import InCollision
from tests.conftest import THIRD_PARTY, third_party_path


def _targets(robot: Robot, n: int, seed: int) -> list[list[float]]:
    """Reachable targets [mm]: the effector at seeded random joint values and bases."""
    rng = np.random.default_rng(seed)
    made = []
    for _ in range(n):
        joints = tuple(float(rng.uniform(j.lower, j.upper)) for j in robot.joints)
        base = None if robot.base is None else (*rng.uniform(-1, 1, 2).tolist(), 0.5)
        made.append((robot.effector(State(base, joints)) * 1000).tolist())
    return made


def _specs(
    robot: Robot,
    goals: list[list[float]],
    configuration: object = None,
    base: object = None,
    **options: Any,
) -> list[SolveSpec]:
    """One SolveSpec a goal [mm], all from one start (configuration [deg], base), one options."""
    return [SolveSpec.from_user_units(robot, g, configuration, base, **options) for g in goals]


@pytest.mark.parametrize("policy", ["fixed", "adaptive", "fuzzy", "exact"])
def test_a_solver_forgets_each_solve(robuter: Robot, policy: str) -> None:
    footsteps = Footsteps(2, 10, 2, policy=policy)
    goals = _targets(robuter, 4, seed=7)
    task = paper_task(3)
    one_by_one = [
        solve(robuter, g, task.configuration, task.base, footsteps=footsteps, max_iterations=400)
        for g in goals
    ]
    with Solver(robuter, footsteps=footsteps) as solver:
        specs = _specs(robuter, goals, task.configuration, task.base, max_iterations=400)
        reused = [solver.solve(spec) for spec in specs]
        again = solver.solve(specs[0])
    assert reused == one_by_one and again == one_by_one[0]
    assert len({s.iterations for s in reused}) > 1  # the targets differ: a real comparison


def test_solve_many_equals_one_solve_per_target_in_and_out_of_process() -> None:
    ur5 = Robot.from_urdf(third_party_path("ur5"), ee_frame=THIRD_PARTY["ur5"][1], mobile_base=True)
    goals = _targets(ur5, 12, seed=3)
    exact = Footsteps(policy="exact")
    expected = [solve(ur5, g, footsteps=exact) for g in goals]
    seen: list[tuple[int, int]] = []
    specs = _specs(ur5, goals)
    here = solve_many(ur5, specs, footsteps=exact, progress=lambda d, t: seen.append((d, t)))
    assert here == expected and seen[-1] == (12, 12) and len(seen) == 12
    pooled = solve_many(ur5, specs, footsteps=exact, processes=2)
    assert pooled == expected
    assert [s.wall_time_s > 0 for s in pooled] == [True] * 12


def test_solve_many_checks_its_input_first(robuter: Robot) -> None:
    spec = SolveSpec.from_user_units(robuter, (0, 0, 500))
    with pytest.raises(InvalidInput, match="processes"):
        solve_many(robuter, [spec], processes=-1)
    # A bad target or start is refused as its spec is made, before solve_many is called.
    with pytest.raises(InvalidInput, match="target"):
        SolveSpec.from_user_units(robuter, (0, float("nan"), 500))
    with pytest.raises(InvalidInput, match="target"):
        spec.aimed_at((0, float("nan"), 500))
    with pytest.raises(InvalidInput, match="configuration"):
        SolveSpec.from_user_units(robuter, (0, 0, 500), configuration=[1, 2])
    # What is no spec is refused naming the specs, the first good one unsolved.
    with pytest.raises(InvalidInput, match=r"invalid specs: 1; expected SolveSpecs") as caught:
        solve_many(robuter, [1, 2])
    assert caught.value.field == "specs"
    with pytest.raises(InvalidInput, match=r"invalid specs: \(0, 0, 500\); expected SolveSpecs"):
        solve_many(robuter, [spec, (0, 0, 500)], progress=lambda d, t: pytest.fail("solved"))
    with pytest.raises(InvalidInput, match=r"invalid specs: 5; expected an iterable of SolveSpec"):
        solve_many(robuter, 5)
    assert solve_many(robuter, []) == []


def test_solve_many_on_a_dask_cluster_equals_one_solve_per_target(robuter: Robot) -> None:
    distributed = pytest.importorskip("distributed")
    goals = _targets(robuter, 6, seed=11)
    exact = Footsteps(policy="exact")
    expected = [solve(robuter, g, footsteps=exact) for g in goals]
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        seen: list[int] = []
        on_dask = solve_many(
            robuter,
            _specs(robuter, goals),
            footsteps=exact,
            scheduler=cluster.scheduler_address,
            progress=lambda done, _: seen.append(done),
        )
    assert on_dask == expected and seen[-1] == 6


def test_a_bad_start_is_refused_before_any_worker_starts(robuter: Robot) -> None:
    # The start and the options are checked as the specs are made: no worker is started.
    with pytest.raises(InvalidInput, match="configuration") as caught:
        solve_many(robuter, _specs(robuter, [[0, 0, 500]] * 4, [999] * 6), processes=2)
    assert caught.value.field == "configuration"
    with pytest.raises(InvalidInput, match="epsilon"):
        solve_many(robuter, _specs(robuter, [[0, 0, 500]] * 4, epsilon=-1.0), processes=2)


def test_a_worker_keeps_a_bounded_number_of_solvers(robuter: Robot, monkeypatch) -> None:
    from mmagents.agents.breakdown import Breakdown
    from mmagents.batches import executor

    monkeypatch.setattr(executor, "KEPT_SOLVERS", 2)
    monkeypatch.setattr(executor, "_SOLVERS", executor.OrderedDict())
    spec, none = robuter.spec, Breakdown()
    first = executor.worker_solver(spec, Footsteps(1, 5, 1), none)
    assert executor.worker_solver(spec, Footsteps(1, 5, 1), none) is first  # kept
    for joint in (2, 3, 4):
        executor.worker_solver(spec, Footsteps(joint, 5, 1), none)
    assert len(executor._SOLVERS) == 2
    assert executor.worker_solver(spec, Footsteps(1, 5, 1), none) is not first  # made again


def test_solve_many_keeps_to_a_scene_as_solve_does() -> None:
    """A table under UR5: each worker builds the checks once; every solve as alone."""
    ur5 = Robot.from_urdf(third_party_path("ur5"), ee_frame=THIRD_PARTY["ur5"][1])
    scene = Scene()
    scene.add("box", size=[600, 600, 40], position=[500, 0, -120], name="table")
    goals = [g for g in _targets(ur5, 30, seed=5) if g[2] > -60][:8]
    exact = Footsteps(policy="exact")
    expected = [solve(ur5, g, footsteps=exact, scene=scene) for g in goals]
    for processes in (1, 2):
        found = solve_many(
            ur5, _specs(ur5, goals, scene=scene), footsteps=exact, processes=processes
        )
        assert [s.trajectory for s in found] == [s.trajectory for s in expected]
        assert [s.min_distance_mm for s in found] == pytest.approx(
            [s.min_distance_mm for s in expected], abs=1e-9
        )
        assert all(s.min_distance_mm >= 10.0 for s in found)
    with pytest.raises(InCollision, match="table"):  # a start in the table, before any worker
        solve_many(ur5, _specs(ur5, goals, [0, 45, 0, 0, 0, 0], scene=scene), processes=2)


#: Batches in a process of their own (no other test's threads leave garbage in it): each
#: policy on 1 and 2 workers, in a scene with restarts; the cycles each leaves, printed.
_CYCLES = """
import gc, sys
from mmagents import Footsteps, Robot, Scene, SolveSpec, paper_task, solve_many
from tests.test_batch import _specs, _targets
robot, task, scene = Robot.load("robuter_ulm"), paper_task(3), Scene()
scene.add("box", size=[400, 400, 400], position=[900, 600, 400], name="crate")
specs = _specs(robot, _targets(robot, 6, seed=11), task.configuration, task.base,
               scene=scene, restarts=1, max_iterations=300)
for policy in ("exact", "fixed", "adaptive"):
    for workers in (1, 2):
        footsteps = Footsteps(2, 10, 2, policy=policy)
        solve_many(robot, specs[:1], footsteps=footsteps, workers=workers)  # the World made
        gc.collect()
        solved = solve_many(robot, specs, footsteps=footsteps, workers=workers)
        assert gc.isenabled() and len(solved) == len(specs)
        print(policy, workers, gc.collect())
"""


def test_a_batch_makes_no_reference_cycles_and_the_collector_runs_after_it(
    robuter: Robot,
) -> None:
    """solve_many pauses the cycle collector (collector_paused): its solves leave no cycle."""
    import gc
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    ran = subprocess.run(
        [sys.executable, "-c", _CYCLES], cwd=root, capture_output=True, text=True, timeout=300
    )
    assert ran.returncode == 0, ran.stderr
    assert ran.stdout.split("\n")[:-1] == [
        f"{policy} {workers} 0" for policy in ("exact", "fixed", "adaptive") for workers in (1, 2)
    ]
    specs = _specs(robuter, _targets(robuter, 2, seed=11), max_iterations=300)

    def refused(done: int, total: int) -> None:
        raise RuntimeError("a progress callback that fails")

    with pytest.raises(RuntimeError, match="fails"):
        solve_many(robuter, specs, footsteps="exact", progress=refused)
    assert gc.isenabled()
    gc.disable()
    try:
        solve_many(robuter, specs[:1], footsteps="exact")
        assert not gc.isenabled()  # paused before, paused after
    finally:
        gc.enable()
