"""The agent solver on RobuTER/ULM's paper tasks and on third-party robots."""

from __future__ import annotations

import json
import math
import time
import warnings
from itertools import pairwise

import numpy as np
import pytest

from mmagents import (
    PAPER_TASKS,
    Footsteps,
    InvalidInput,
    JointNotFound,
    Robot,
    State,
    Status,
    paper_task,
    solve,
)
from mmagents.foundation.errors import UnitsWarning
from mmagents.robot.workspace import z_range
from mmagents.robots import example_robot_data
from mmagents.runtimes import compiled
from tests.conftest import THIRD_PARTY, third_party_path


@pytest.mark.parametrize("task", PAPER_TASKS, ids=lambda t: f"task{t.number}")
@pytest.mark.parametrize("footsteps", [(1, 5, 1), (1, 1, 1)], ids=["1-5-1", "1-1-1"])
def test_paper_tasks_end_near_the_target(robuter: Robot, task, footsteps) -> None:
    solution = solve(robuter, task.target, task.configuration, task.base, footsteps=footsteps)
    assert solution.status in (Status.REACHED, Status.NO_IMPROVING_MOVE)
    assert solution.f_obj_init_mm == pytest.approx(task.f_obj_init, abs=0.01)
    # Greedy fixed steps can stall in a local minimum ({1, 1, 1} on Task 3 stops at 76 mm),
    # but always far closer than it started.
    assert solution.f_obj_mm < 0.05 * solution.f_obj_init_mm
    if footsteps == (1, 5, 1):
        # The paper's choice ends at its footsteps' resolution: a few mm.
        assert solution.f_obj_mm < 10.0
    assert math.dist(solution.effector_mm, task.target) == pytest.approx(
        solution.f_obj_mm, abs=1e-9
    )
    assert solution.iterations == sum(solution.moves.values()) == len(solution.trajectory)


def test_history_never_increases(robuter: Robot) -> None:
    task = paper_task(3)
    solution = solve(robuter, task.target, task.configuration, task.base)
    history = solution.f_obj_history_mm
    assert all(later < earlier for earlier, later in pairwise(history))


def test_same_inputs_same_solution(robuter: Robot) -> None:
    task = paper_task(4)
    first = solve(robuter, task.target, task.configuration, task.base, record_trace=True)
    second = solve(robuter, task.target, task.configuration, task.base, record_trace=True)
    assert first == second
    assert first.trajectory[-1] == second.trajectory[-1] == first.final


def test_joints_3_4_preset_never_moves_them(robuter: Robot) -> None:
    task = paper_task(2)
    solution = solve(robuter, task.target, task.configuration, task.base, broken="joints_3_4")
    assert solution.broken == ("ulm_joint3", "ulm_joint4")
    assert "ulm_joint3" not in solution.agents and "ulm_joint4" not in solution.agents
    for state in solution.trajectory:
        assert state.joints[2] == solution.initial.joints[2]
        assert state.joints[3] == solution.initial.joints[3]


def test_broken_base_never_moves(robuter: Robot) -> None:
    task = paper_task(1)
    solution = solve(robuter, task.target, task.configuration, task.base, broken=["base"])
    assert "base" in solution.broken and "base" not in solution.moves
    assert all(state.base == solution.initial.base for state in solution.trajectory)


def test_broken_by_name_and_index_agree(robuter: Robot) -> None:
    task = paper_task(5)
    by_index = solve(robuter, task.target, task.configuration, task.base, broken=[2, 5])
    by_name = solve(
        robuter, task.target, task.configuration, task.base, broken=["ulm_joint2", "ulm_joint5"]
    )
    assert by_index == by_name


def test_unknown_broken_joint_lists_joints(robuter: Robot) -> None:
    with pytest.raises(JointNotFound, match=r"'elbow' is not an actuated joint .*1=ulm_joint1"):
        solve(robuter, (0, 0, 1000), broken=["elbow"])
    with pytest.raises(JointNotFound, match="'7'"):
        solve(robuter, (0, 0, 1000), broken=[7])


def test_unreachable_target_gets_no_iteration(robuter: Robot) -> None:
    z_min, z_max = z_range(robuter)
    solution = solve(robuter, (0, 0, z_max * 1000 + 1.001))
    assert solution.status is Status.UNREACHABLE
    assert solution.iterations == 0 and sum(solution.message_counts.values()) == 0
    assert solve(robuter, (0, 0, z_min * 1000 - 1.001)).status is Status.UNREACHABLE


WORKSPACE_ROBOTS = [
    ("robuter_ulm", None, False),
    ("ur_description/urdf/ur5_robot.urdf", "tool0", False),
    ("panda_description/urdf/panda.urdf", "panda_hand_tcp", False),
    ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", False),
    ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link", True),
]


def _load(relative: str, frame: str | None, mobile_base: bool) -> Robot:
    if relative == "robuter_ulm":
        return Robot.load(relative)
    return Robot.from_urdf(example_robot_data(relative), ee_frame=frame, mobile_base=mobile_base)


@pytest.mark.parametrize(("relative", "frame", "mobile_base"), WORKSPACE_ROBOTS)
def test_reachable_heights_are_never_refused(relative, frame, mobile_base) -> None:
    robot = _load(relative, frame, mobile_base)
    z_min, z_max = z_range(robot)
    # Seeded random states within limits: the estimate never lies inside their heights by
    # more than rounding.
    rng = np.random.default_rng(7)
    heights = []
    for _ in range(2000):
        joints = tuple(
            rng.uniform(-math.pi, math.pi)
            if j.kind == "continuous"
            else rng.uniform(j.lower, j.upper)
            for j in robot.joints
        )
        heights.append(robot.effector(robot.neutral_state()._replace(joints=joints))[2])
    assert z_min <= min(heights) + 1e-12 and max(heights) - 1e-12 <= z_max
    # The start's own effector, and targets at and within epsilon of the extremes, are solved.
    start = 1000 * robot.effector(robot.neutral_state())
    for target in (start, (0, 0, 1000 * z_max + 0.99), (0, 0, 1000 * z_min - 0.99)):
        solution = solve(robot, target, footsteps=Footsteps(policy="exact"), max_iterations=5)
        assert solution.status is not Status.UNREACHABLE, target
    assert solve(robot, (0, 0, 1000 * z_max + 1.01)).status is Status.UNREACHABLE
    assert solve(robot, (0, 0, 1000 * z_min - 1.01)).status is Status.UNREACHABLE


def test_kinova_upright_start_is_not_refused() -> None:
    kinova = _load("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", False)
    start = 1000 * kinova.effector(kinova.neutral_state())
    solution = solve(kinova, start, epsilon=1e-6)
    assert solution.status is Status.REACHED and solution.iterations == 0


def test_a_target_in_metres_is_warned_about(robuter: Robot) -> None:
    with pytest.warns(
        UnitsWarning, match=r"the target \(-0.33, -0.63, 1.08\) is in mm.*\(-330, -630, 1080\) mm"
    ):
        solve(robuter, (-0.33, -0.63, 1.08), max_iterations=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        solve(robuter, (-330, -630, 1080), max_iterations=1)  # in mm: no warning
        solve(robuter, (0, 0, 0.1), max_iterations=1)  # read as metres, still too low to reach


def test_progress_is_told_every_accepted_move(robuter: Robot) -> None:
    seen: list[tuple[int, float]] = []
    solution = solve(
        robuter, (-330, -630, 1080), max_iterations=30, progress=lambda i, f: seen.append((i, f))
    )
    assert seen == [(i, step.f_obj_mm) for i, step in enumerate(solution.steps, start=1)]


def test_z_range_matches_hand_geometry(robuter: Robot) -> None:
    # Lowest: the arm straight down from the 944.6266 mm shoulder, every link in line.
    lowest = 944.6266 - 397.5863 - 207.9416 - 107.4786
    # Highest: q2 at its 170 deg limit tilts the upper arm 10 deg off vertical; forearm
    # and tool then point straight up.
    highest = 944.6266 + 397.5863 * math.cos(math.radians(10)) + 207.9416 + 107.4786
    z_min, z_max = z_range(robuter)
    assert z_min * 1000 == pytest.approx(lowest, abs=0.01)
    assert z_max * 1000 == pytest.approx(highest, abs=0.01)


def test_iteration_limit(robuter: Robot) -> None:
    task = paper_task(2)
    solution = solve(robuter, task.target, task.configuration, task.base, max_iterations=10)
    assert solution.status is Status.ITERATION_LIMIT and solution.iterations == 10


def test_already_there_takes_no_iteration(robuter: Robot) -> None:
    target = robuter.dkm()
    solution = solve(robuter, target)
    assert solution.status is Status.REACHED and solution.iterations == 0


def test_per_agent_footstep_override(robuter: Robot) -> None:
    task = paper_task(1)
    footsteps = Footsteps(1, 5, 1, per_agent={"ulm_joint2": 2.0})
    solution = solve(robuter, task.target, task.configuration, task.base, footsteps=footsteps)
    moved = [s for s in solution.trajectory if s.joints[1] != solution.initial.joints[1]]
    assert moved
    # Every value joint 2 takes is a whole multiple of its own 2 deg footstep.
    for state in solution.trajectory:
        assert math.degrees(state.joints[1]) / 2.0 == pytest.approx(
            round(math.degrees(state.joints[1]) / 2.0)
        )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"footsteps": (0, 5, 1)}, "joint footstep"),
        ({"footsteps": (1, -5, 1)}, "translation footstep"),
        ({"footsteps": (1, 5, math.nan)}, "rotation footstep"),
        ({"footsteps": (1, 5)}, "3 values"),
        ({"epsilon": 0.0}, "epsilon"),
        ({"epsilon": math.inf}, "epsilon"),
        ({"max_iterations": -1}, "max_iterations"),
        ({"configuration": [0, 0, 0]}, "6 values"),
        ({"base": [0, math.nan, 0]}, "finite"),
    ],
)
def test_bad_solve_input(robuter: Robot, kwargs, match: str) -> None:
    with pytest.raises(InvalidInput, match=match):
        solve(robuter, (0, 0, 1000), **kwargs)


def test_bad_target(robuter: Robot) -> None:
    with pytest.raises(InvalidInput, match="target"):
        solve(robuter, (0, math.inf, 1000))


def _near_start_target(robot: Robot, rng: np.random.Generator) -> tuple[State, np.ndarray]:
    """A target made by forward kinematics from a random state near the start state."""
    start = robot.neutral_state()
    joints = tuple(
        float(np.clip(v + rng.uniform(-0.6, 0.6), j.lower, j.upper))
        for j, v in zip(robot.joints, start.joints, strict=True)
    )
    base = None
    if robot.base is not None:
        base = (
            float(rng.uniform(-0.5, 0.5)),
            float(rng.uniform(-0.5, 0.5)),
            float(rng.uniform(-0.5, 0.5)),
        )
    state = State(base, joints)
    return state, robot.effector(state) * 1000


@pytest.mark.parametrize(
    ("key", "mobile_base"),
    [("ur5", False), ("ur5", True), ("panda", False), ("panda", True), ("tiago", True)],
    ids=["ur5", "ur5+base", "panda", "panda+base", "tiago+base"],
)
def test_third_party_robots_reach_fk_targets(key: str, mobile_base: bool) -> None:
    robot = Robot.from_urdf(
        third_party_path(key), mobile_base=mobile_base, ee_frame=THIRD_PARTY[key][1]
    )
    rng = np.random.default_rng(5)
    reached = 0
    for _ in range(10):
        _, target = _near_start_target(robot, rng)
        solution = solve(robot, target, footsteps=(0.5, 5, 0.5), epsilon=5.0)
        assert solution.status in (Status.REACHED, Status.NO_IMPROVING_MOVE)
        assert solution.f_obj_mm <= solution.f_obj_init_mm
        assert math.dist(solution.effector_mm, target) == pytest.approx(solution.f_obj_mm, abs=1e-6)
        reached += solution.status is Status.REACHED
    # Greedy fixed-footstep search can stall at a joint limit; most targets are reached.
    assert reached >= 8


def test_z_range_is_cached_on_disk_and_a_bad_cache_is_ignored(tmp_path, monkeypatch) -> None:
    from mmagents.robot import workspace

    monkeypatch.setenv("MMAGENTS_CACHE_DIR", str(tmp_path / "cache"))
    searched = Robot.load("robuter_ulm")
    heights = z_range(searched)  # a new Robot: searched, then written to the cache
    (cached,) = (tmp_path / "cache").glob("z_range-*.json")
    assert json.loads(cached.read_text()) == {"z_min_m": heights[0], "z_max_m": heights[1]}
    calls = []
    monkeypatch.setattr(workspace, "_extreme", lambda robot, sign: calls.append(sign) or 0.0)
    assert z_range(Robot.load("robuter_ulm")) == heights and calls == []  # read, not searched
    # Another effector frame is another cache entry.
    z_range(Robot.load("robuter_ulm", ee_frame="ulm_link6"))
    assert calls == [-1.0, 1.0] and len(list((tmp_path / "cache").glob("*.json"))) == 2
    # A damaged or nonsensical file is searched again (and rewritten); no error.
    for damage in ("{not json", '{"z_min_m": 1.0, "z_max_m": 0.0}', '{"z_min_m": NaN}'):
        cached.write_text(damage)
        calls.clear()
        assert z_range(Robot.load("robuter_ulm")) == (0.0, 0.0) and calls == [-1.0, 1.0]
    # A cache that cannot be written is no cache, and no error either.
    monkeypatch.setenv("MMAGENTS_CACHE_DIR", str(cached))  # a file, not a folder
    calls.clear()
    assert z_range(Robot.load("robuter_ulm")) == (0.0, 0.0) and calls == [-1.0, 1.0]


def test_a_crawling_solve_ends_stalled(robuter: Robot) -> None:
    from mmagents.agents.supervisor import STALL_GAIN, STALL_WINDOW

    task = PAPER_TASKS[2]
    crawl = solve(
        robuter,
        task.target,
        task.configuration,
        task.base,
        footsteps=Footsteps(1e-6, 1e-6, 1e-6),  # [deg, mm, deg]: a hair a move
    )
    assert crawl.status is Status.STALLED and crawl.iterations == STALL_WINDOW
    history = crawl.f_obj_history_mm
    assert all(b < a for a, b in pairwise(history))  # it did improve...
    assert (history[0] - history[-1]) / 1000 < STALL_GAIN  # ...by less than the stall gain
    # The paper's tasks with {1, 5, 1} never stall (their least gain over 100 moves: 18 mm).
    for paper in PAPER_TASKS:
        solution = solve(robuter, paper.target, paper.configuration, paper.base)
        assert solution.status is not Status.STALLED


@pytest.mark.parametrize(
    "runtime",
    [
        "python",
        pytest.param(
            "compiled",
            marks=pytest.mark.skipif(not compiled.available(), reason="the core is not built"),
        ),
    ],
)
def test_a_time_budget_ends_the_rounds_with_a_prefix_of_the_whole_solve(
    robuter: Robot, runtime: str
) -> None:
    """Each move made slow (2 ms, by the progress callback): 0.05 s lets few of them be."""
    task = paper_task(2)
    whole = solve(robuter, task.target, task.configuration, task.base, runtime=runtime)
    assert whole.status is not Status.TIME_LIMIT and whole.iterations > 100
    started = time.perf_counter()
    cut = solve(
        robuter,
        task.target,
        task.configuration,
        task.base,
        runtime=runtime,
        progress=lambda *_: time.sleep(0.002),
        max_seconds=0.05,
    )
    elapsed = time.perf_counter() - started
    assert cut.status is Status.TIME_LIMIT and 0 < cut.iterations < whole.iterations
    assert cut.trajectory == whole.trajectory[: cut.iterations]  # the same moves, fewer
    assert elapsed < 0.05 + 1.0  # one move's time past it, with room for a loaded machine
    with pytest.raises(InvalidInput, match="max_seconds"):
        solve(robuter, task.target, max_seconds=0)


def test_a_solution_made_at_once_is_the_one_its_init_makes(robuter: Robot) -> None:
    """``made_at_once`` (how a solve makes its Solution, PoseResult and compiled Outcome)
    gives what the frozen dataclass's own ``__init__`` gives, and refuses a missing field."""
    import dataclasses

    from mmagents.problem.solution import Solution, made_at_once

    solution = solve(robuter, [1000, 200, 700], orientation=[180, 0, 0])
    assert solution.pose is not None
    for value in (solution, solution.pose):
        fields = {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
        made = made_at_once(type(value), fields)
        again = type(value)(**fields)
        assert made == again == value and repr(made) == repr(again)
        assert vars(made) == vars(again)
        with pytest.raises(dataclasses.FrozenInstanceError):
            made.status = "x"  # type: ignore[misc,union-attr]
    fields = {f.name: getattr(solution, f.name) for f in dataclasses.fields(solution)}
    del fields["rounds"]
    with pytest.raises(AssertionError, match="rounds"):
        made_at_once(Solution, fields)
