"""The core's pool: many solves' attempts on worker threads, each Solution as one solve gives.

The Solutions a pool gives are compared with those of one Solver solving one problem after
another, on robots with and without a base, positions and poses, in a scene, with
restarts, and on more workers than the machine has cores.
"""

from __future__ import annotations

import os

import pytest

from mmagents import Footsteps, InvalidInput, Robot, Scene, Solver, SolveSpec, solve_many
from mmagents.batches.pool import CorePool
from mmagents.runtimes import compiled
from tests.conftest import fk_poses, third_party_robot

pytestmark = pytest.mark.skipif(not compiled.available(), reason=f"{compiled.WHY_NOT}")

UR5 = third_party_robot("ur5")
TIAGO = third_party_robot("tiago", mobile_base=True)


def _table() -> Scene:
    """A table under UR5's effector's reach: some FK-made targets are above it."""
    scene = Scene()
    scene.add("box", size=[600, 600, 40], position=[500, 0, -120], name="table")
    return scene


def _specs(robot: Robot, n: int, seed: int, pose: bool, **options: object) -> list[SolveSpec]:
    made = []
    for placement in fk_poses(robot, n, seed):
        target = (placement.translation * 1000.0).tolist()
        aim = {"orientation": placement.rotation} if pose else {}
        made.append(SolveSpec.from_user_units(robot, target, **aim, **options))  # type: ignore[arg-type]
    return made


def _one_by_one(robot: Robot, specs: list[SolveSpec], footsteps: Footsteps) -> list[object]:
    with Solver(robot, footsteps=footsteps) as solver:
        return [solver.solve(spec) for spec in specs]


CASES = {
    # robot, specs, footsteps, workers
    "ur5 poses, 3 workers": (UR5, lambda: _specs(UR5, 40, 3, True), "exact", 3),
    "tiago+base positions, fixed steps": (
        TIAGO,
        lambda: _specs(TIAGO, 16, 4, False, max_iterations=800),
        "fixed",
        2,
    ),
    "ur5 poses over a table, restarts": (
        UR5,
        lambda: [s for s in _specs(UR5, 40, 5, True, scene=_table(), restarts=2)][:12],
        "exact",
        2,
    ),
}


@pytest.mark.parametrize("in_flight", [1, CorePool.IN_FLIGHT])
@pytest.mark.parametrize("case", list(CASES))
def test_a_pool_gives_each_solve_the_solution_one_solve_gives(
    case: str, in_flight: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One solve a worker under way (each one's end begins the next) or all at once."""
    monkeypatch.setattr(CorePool, "IN_FLIGHT", in_flight)
    robot, made, policy, workers = CASES[case]
    specs = made()
    footsteps = Footsteps(policy="exact") if policy == "exact" else Footsteps(1.0, 5.0, 1.0)
    expected = _one_by_one(robot, specs, footsteps)
    told: list[tuple[int, int]] = []
    with Solver(robot, footsteps=footsteps) as solver, CorePool(solver, workers) as pool:
        found = pool.solve_all(specs, progress=lambda done, total: told.append((done, total)))
    assert found == expected
    assert told == [(i, len(specs)) for i in range(1, len(specs) + 1)]
    if specs[0].world is not None:  # the scene's case: restarts ran, and every path is clear
        assert sum(s.restarts for s in found) > 0  # type: ignore[attr-defined]
        assert all(s.min_distance_mm >= 10.0 for s in found)  # type: ignore[attr-defined]


def _threads() -> int:
    return len(os.listdir("/proc/self/task"))


def test_a_solve_that_raises_leaves_no_worker_running() -> None:
    """A spec of another robot is refused mid-batch; the pool's threads are joined."""
    specs = _specs(UR5, 6, 8, False)
    foreign = SolveSpec.from_user_units(TIAGO, [500, 0, 800])
    before = _threads()
    with Solver(UR5, footsteps="exact") as solver:
        pool = CorePool(solver, 3)
        assert _threads() == before + 2  # the caller is the third worker
        with pool, pytest.raises(InvalidInput):
            pool.solve_all([*specs, foreign, *specs])
        assert _threads() == before  # closed by the error, not by the with
        with pytest.raises(ValueError, match="the pool is closed"):
            pool.solve_all(specs)  # no attempt of the batch that failed comes back


def test_what_a_progress_callback_raises_goes_up_a_stop_iteration_too() -> None:
    spec = _specs(UR5, 1, 12, False)[0]

    def stopped(moves: int, f_obj_mm: float) -> None:
        raise StopIteration

    with Solver(UR5, footsteps="exact") as solver, pytest.raises(StopIteration):
        solver.solve(spec, progress=stopped)  # not taken for the solve's end


def test_a_pool_is_only_for_the_cores_policies_and_whole_workers() -> None:
    with Solver(UR5, footsteps="fuzzy") as solver, pytest.raises(InvalidInput) as refused:
        CorePool(solver, 2)
    assert str(refused.value) == (
        "invalid footstep policy and runtime: 'fuzzy on CompiledRuntime';"
        " expected one of exact, fixed on CompiledRuntime (the core's)"
    )
    with Solver(UR5, footsteps="exact") as solver:
        for workers in (0, 1.5, True):
            with pytest.raises(InvalidInput, match="invalid workers"):
                CorePool(solver, workers)  # type: ignore[arg-type]


def test_the_binding_refuses_what_the_pool_never_does() -> None:
    core = compiled._CORE
    with pytest.raises(ValueError, match="a team for each worker"):
        core.Pool([])
    with Solver(UR5, footsteps="exact") as solver, CorePool(solver, 2) as pool:
        with pytest.raises(ValueError, match="no attempt is pending"):
            pool._pool.next()
        pool.close()
        pool.close()  # twice is once
        spec = _specs(UR5, 1, 9, False)[0]
        with pytest.raises(ValueError, match="the pool is closed"):
            pool.solve_all([spec])


def test_solve_many_on_threads_uses_the_pool_and_equals_one_thread(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    specs = _specs(UR5, 30, 10, True)
    one = solve_many(UR5, specs, footsteps="exact")
    made: list[int] = []
    real = CorePool.__init__

    def counted(self: CorePool, solver: Solver, workers: int) -> None:
        made.append(workers)
        real(self, solver, workers)

    monkeypatch.setattr(CorePool, "__init__", counted)
    two = solve_many(UR5, specs, footsteps="exact", workers=2)
    adaptive = solve_many(UR5, specs[:3], footsteps="adaptive", workers=2)
    assert two == one and made == [2]  # the adaptive batch ran on Python threads
    assert adaptive == solve_many(UR5, specs[:3], footsteps="adaptive")
