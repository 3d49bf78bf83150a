"""Memory: a Robot that ran a solve, and the World of its scene, are garbage once dropped.

Each test keeps only weak references to the robot and its World, drops everything else,
runs ``gc.collect()`` and asserts both are gone. A cache kept outside the robot whose values
refer to the robot (the supervisor's DKM evaluator was one, kept per thread) would keep it
alive for as long as the thread lives: for ever in the app's worker threads.
"""

from __future__ import annotations

import gc
import threading
import weakref
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor

import pytest

from mmagents import Robot, Scene, SolveSpec, solve, solve_many
from mmagents.scene.collisions import World
from mmagents.scene.scene import WorldSpec

#: A box beside the paper's robot, away from its start (a scene solve, not a refused start).
BOX = "[[box]]\nname = 'crate'\nsize = [200, 200, 200]\nposition = [1500, 0, 500]\n"
TARGET = (800.0, 300.0, 700.0)


def _scene() -> Scene:
    return Scene.loads(BOX)


def _live_robots() -> int:
    gc.collect()
    return sum(isinstance(o, Robot) for o in gc.get_objects())


def _dropped(run: Callable[[Robot], World | None]) -> tuple[weakref.ref, weakref.ref | None]:
    """Weak references to a fresh robot and to the World ``run`` returns, once run."""
    robot = Robot.load("robuter_ulm")
    world = run(robot)
    refs = weakref.ref(robot), None if world is None else weakref.ref(world)
    del robot, world
    gc.collect()
    return refs


def _assert_freed(refs: tuple[weakref.ref, weakref.ref | None]) -> None:
    robot, world = refs
    alive = [] if robot() is None else [robot()]
    if world is not None and world() is not None:
        alive.append(world())
    assert alive == [], f"still referenced: {alive}"


def test_a_robot_and_its_world_are_freed_after_a_scene_solve() -> None:
    def run(robot: Robot) -> World:
        scene = _scene()
        solution = solve(robot, TARGET, scene=scene, self_collision=False, max_iterations=30)
        assert solution.iterations > 0 and solution.min_distance_mm is not None
        return World.of(robot, WorldSpec(scene, self_collision=False))  # the solve's own

    refs = _dropped(run)
    assert refs[1] is not None
    _assert_freed(refs)


def test_a_robot_and_its_world_are_freed_after_a_solve_with_self_collision() -> None:
    def run(robot: Robot) -> World:
        scene = _scene()
        solution = solve(robot, TARGET, scene=scene, self_collision=True, max_iterations=30)
        assert solution.iterations > 0
        world = World.of(robot, WorldSpec(scene, self_collision=True))
        assert world.spec.self_collision and len(world.geometry.collisionPairs) > 0
        return world

    _assert_freed(_dropped(run))


def test_a_robot_is_freed_after_a_solve_without_a_scene() -> None:
    def run(robot: Robot) -> None:
        assert solve(robot, TARGET, max_iterations=30).iterations > 0

    _assert_freed(_dropped(run))


def test_a_robot_and_its_world_are_freed_after_solve_many_with_a_scene() -> None:
    def run(robot: Robot) -> World:
        scene = _scene()
        template = SolveSpec.from_user_units(robot, TARGET, scene=scene, max_iterations=20)
        specs = [template, template.aimed_at((700.0, -300.0, 800.0))]
        solutions = solve_many(robot, specs)
        assert len(solutions) == 2
        return World.of(robot, WorldSpec(scene))

    _assert_freed(_dropped(run))


def test_a_robot_solved_in_a_thread_that_lives_on_is_freed() -> None:
    """The app's case: worker threads outlive the robots they solve with."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        worker = pool.submit(threading.current_thread).result()

        def run(robot: Robot) -> World:
            scene = _scene()
            pool.submit(solve, robot, TARGET, scene=scene, max_iterations=30).result()
            return World.of(robot, WorldSpec(scene))

        refs = _dropped(run)
        assert worker.is_alive()
        _assert_freed(refs)


def test_a_dropped_robot_is_freed_at_once_not_at_the_next_cycle_collection() -> None:
    """No cycle through the robot: its World and DKM buffers go when its last user lets go.

    The robot's memory is mostly Pinocchio's and coal's (its model, meshes and hulls),
    which the cycle collector's thresholds do not count: robots left to it piled up.
    """
    gc.collect()
    gc.disable()
    try:
        robot = Robot.load("robuter_ulm")
        scene = _scene()
        solve(robot, TARGET, scene=scene, max_iterations=30)
        world = weakref.ref(World.of(robot, WorldSpec(scene)))
        dropped = weakref.ref(robot)
        del robot
        assert (dropped(), world()) == (None, None)
    finally:
        gc.enable()


def test_a_world_does_not_keep_its_robot_its_checks_outlive_it() -> None:
    robot = Robot.load("robuter_ulm")
    kept = World.of(robot, WorldSpec(_scene(), self_collision=False))
    assert kept.robot is robot
    q = robot.q(robot.neutral_state())
    before = kept.clearance(q)
    assert before[0] > 0
    del robot
    with pytest.raises(ReferenceError, match="the robot of this World was dropped"):
        kept.robot  # noqa: B018
    kept._starts.clear()  # measured again, not remembered
    assert kept.clearance(q) == before  # its checks still work


def test_what_a_robot_keeps_for_a_thread_goes_with_the_thread() -> None:
    robot = Robot.load("robuter_ulm")
    made: list[object] = []

    def build() -> object:
        made.append(object())
        return made[-1]

    here = robot.cached_per_thread("x", build)
    assert robot.cached_per_thread("x", build) is here and len(made) == 1
    thread = threading.Thread(target=robot.cached_per_thread, args=("x", build))
    thread.start()
    thread.join()
    assert len(made) == 2  # one each thread
    del thread
    gc.collect()
    assert len(robot._per_thread) == 1  # the ended thread's is forgotten


# --- the app: the extra robots that concurrent solves take are let go -----------------

httpx = pytest.importorskip("httpx")
pytest.importorskip("starlette")
uvicorn = pytest.importorskip("uvicorn")


@pytest.fixture
def app_url() -> Iterator[str]:
    """The app served by uvicorn in a thread of this process (to count its Robots)."""
    from mmagents.web import bind
    from mmagents.web.routes import create_app

    sock = bind(0)
    server = uvicorn.Server(uvicorn.Config(create_app(), log_level="warning", lifespan="on"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not server.started:
        thread.join(0.05)
        assert thread.is_alive()
    yield f"http://127.0.0.1:{sock.getsockname()[1]}"
    server.should_exit = True
    thread.join(10)
    sock.close()


def test_the_app_lets_go_of_the_robots_concurrent_scene_solves_took(app_url: str) -> None:
    from mmagents.batches.executor import usable_cores

    before = _live_robots()
    at_once = 6

    def one(page: int) -> int:
        with httpx.Client(base_url=app_url, timeout=120) as client:
            response = client.post(
                "/api/solve",
                json={"target": "800 300 700", "scene_text": BOX, "max_iterations": 40},
                headers={"X-Page": f"leak-{page}"},
            )
            return response.status_code

    for _ in range(2):
        with ThreadPoolExecutor(max_workers=at_once) as pool:
            assert list(pool.map(one, range(at_once))) == [200] * at_once
    # At most one robot per core is lent at a time, and kept idle after.
    assert _live_robots() - before <= usable_cores()
