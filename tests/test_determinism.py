"""The same question about a scene gets the same answer, to the last bit, whatever came before.

coal starts a distance query from where the pair's previous query ended unless told
otherwise; the World starts each from the same guess, so a solve in a scene, replayed
(the app's Figure 4, a trace), is the same solve.
"""

from __future__ import annotations

import random

import pytest

from mmagents import Robot, solve
from mmagents.scene.collisions import World
from mmagents.scene.scene import Scene, WorldSpec

ROOM = "[[box]]\nsize = [150, 150, 150]\nposition = [900, 900, 300]\n"
TASK = dict(target=(-2408, -108, 1472), configuration=(0, 60, 0, 0, 32, 0), footsteps=(1, 5, 1))


@pytest.fixture(scope="module")
def path() -> tuple[Robot, Scene, list]:
    robot, scene = Robot.load("robuter_ulm"), Scene.loads(ROOM)
    solution = solve(
        robot, TASK["target"], TASK["configuration"], footsteps=TASK["footsteps"], scene=scene
    )
    assert solution.iterations > 300  # a long path through many states
    return robot, scene, [robot.q(s) for s in (solution.initial, *solution.trajectory)]


def test_a_state_s_clearance_does_not_depend_on_the_queries_before_it(path) -> None:
    _, scene, states = path
    fresh = [Robot.load("robuter_ulm") for _ in range(2)]  # two Worlds, each measured afresh
    in_order = World.of(fresh[0], WorldSpec(scene))
    forward = [in_order.clearance(q) for q in states]
    shuffled = list(range(len(states)))
    random.Random(7).shuffle(shuffled)
    other = World.of(fresh[1], WorldSpec(scene))
    answers = {i: other.clearance(states[i]) for i in shuffled}
    assert [answers[i] for i in range(len(states))] == forward  # exactly, name and distance
    again = [in_order.clearance(q) for q in reversed(states)][::-1]
    assert again == forward


def test_a_scene_solve_on_a_fresh_or_a_used_robot_is_the_same_solve() -> None:
    scene = Scene.loads(ROOM)
    used = Robot.load("robuter_ulm")
    runs = [
        solve(used, TASK["target"], TASK["configuration"], footsteps=TASK["footsteps"], scene=scene)
        for _ in range(2)
    ]
    fresh = Robot.load("robuter_ulm")
    runs.append(
        solve(
            fresh, TASK["target"], TASK["configuration"], footsteps=TASK["footsteps"], scene=scene
        )
    )
    summaries = [{k: v for k, v in r.summary().items() if k != "wall_time_s"} for r in runs]
    assert summaries[0] == summaries[1] == summaries[2]
    assert runs[0].steps == runs[1].steps == runs[2].steps
    assert runs[0].min_distance_mm is not None
