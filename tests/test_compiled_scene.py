"""The compiled core in a scene: the same Solutions as the Python agents, the same checks.

The core's twin of the World (core/src/world.hpp) is compared with the Python World on
random motions, reach for reach and clearance for clearance, to the bit; then whole scene
solves (UR5 and Panda over a table, RobuTER/ULM in a room with a table and a wall;
positions and poses made by forward kinematics from configurations that keep the margin;
exact and fixed footsteps; self-collision on and off) give equal Solutions on both
runtimes, the least clearance included.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from mmagents import Footsteps, Robot, Scene, Solver, SolveSpec, State
from mmagents.robots import example_robot_data
from mmagents.runtimes import compiled
from mmagents.runtimes.direct import DirectRuntime
from mmagents.scene.collisions import World
from mmagents.scene.scene import WorldSpec
from tests.conftest import THIRD_PARTY, third_party_path

if not compiled.available():
    pytest.skip(f"the compiled core does not run here: {compiled.WHY_NOT}", allow_module_level=True)

#: The scenes [mm]: a table in front of each arm (UR5's lower), a room around RobuTER/ULM.
SCENES = {
    "ur5": [("box", {"name": "table", "size": [600, 1000, 40], "position": [650, 0, -140]})],
    "panda": [("box", {"name": "table", "size": [600, 1000, 40], "position": [650, 0, -40]})],
    "robuter": [
        ("box", {"name": "table", "size": [800, 1200, 40], "position": [1100, 0, 600]}),
        ("box", {"name": "wall", "size": [4000, 100, 2500], "position": [0, -1100, 1250]}),
    ],
}
#: Besides, for the twin's motions: a ball and a post near each robot (every kind of
#: obstacle, and more motions cut short).
EXTRA = [
    ("sphere", {"name": "ball", "radius": 120, "position": [350, 350, 450]}),
    ("cylinder", {"name": "post", "radius": 60, "length": 800, "position": [-350, -300, 400]}),
]
#: The SRDFs example-robot-data ships, used with self-collision on (RobuTER/ULM: none).
SRDFS = {"ur5": "ur_description/srdf/ur5.srdf", "panda": "panda_description/srdf/panda.srdf"}
MARGIN_MM = 10.0


@pytest.fixture(scope="module")
def robots(robuter: Robot) -> dict[str, Robot]:
    arms = {
        key: Robot.from_urdf(third_party_path(key), ee_frame=THIRD_PARTY[key][1])
        for key in ("ur5", "panda")
    }
    return {**arms, "robuter": robuter}


def _scene(key: str, extra: bool = False) -> Scene:
    scene = Scene()
    for kind, fields in SCENES[key] + (EXTRA if extra else []):
        scene.add(kind, **fields)
    return scene


def _srdf(key: str, self_collision: bool) -> str | None:
    if not self_collision or key not in SRDFS:
        return None
    return str(example_robot_data(SRDFS[key]))


def _world(robot: Robot, key: str, self_collision: bool, extra: bool = False) -> World:
    srdf, scene = _srdf(key, self_collision), _scene(key, extra)
    return World.of(robot, WorldSpec.of(scene, MARGIN_MM / 1000, self_collision, srdf))


def _admitted(robot: Robot, world: World, rng: np.random.Generator) -> State:
    """A random state (the base within 0.5 m of the origin) that keeps the margin."""
    while True:
        joints = tuple(
            float(rng.uniform(max(j.lower, -math.pi), min(j.upper, math.pi))) for j in robot.joints
        )
        base = None
        if robot.base is not None:
            base = tuple(float(v) for v in rng.uniform((-0.5, -0.5, -math.pi), (0.5, 0.5, math.pi)))
        state = State(base, joints)
        if world.admits(robot.q(state)):
            return state


def _drawn(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """A random q, admitted or not: each joint within +-pi, the base within 0.5 m."""
    joints = tuple(float(rng.uniform(-math.pi, math.pi)) for _ in robot.joints)
    base = None if robot.base is None else (*rng.uniform(-0.5, 0.5, 2).tolist(), 0.3)
    return robot.q(State(base, joints))


def _moved(robot: Robot, state: State, rng: np.random.Generator) -> State:
    """``state`` with one agent's coordinates moved: a joint, or the base on an arc."""
    which = int(rng.integers(len(robot.joints) + (robot.base is not None)))
    if which < len(robot.joints):
        return state.with_joint(which, state.joints[which] + float(rng.normal(0.0, 1.5)))
    assert robot.base is not None
    step = np.zeros(robot.model.nv)
    step[robot.base.idx_v] = rng.normal(0.0, 0.4)
    step[robot.base.idx_v + 2] = rng.normal(0.0, 0.8)
    base = robot.state_from_q(pin.integrate(robot.model, robot.q(state), step)).base
    assert base is not None
    return state.with_base(base)


@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("key", ["ur5", "panda", "robuter"])
def test_the_twin_world_reaches_and_clears_as_the_python_one(
    robots: dict[str, Robot], key: str, self_collision: bool
) -> None:
    """On 100 random one-agent motions from admitted states, the scene with a ball and a
    post besides: every reach (also where a motion is cut short) and every clearance equal
    to the bit."""
    robot = robots[key]
    world = _world(robot, key, self_collision, extra=True)
    twin = compiled._CORE.World(world.model, world.geometry, world.tables())
    rng = np.random.default_rng(11)
    cut = 0
    for _ in range(100):
        state = _admitted(robot, world, rng)
        q_from, q_to = robot.q(state), robot.q(_moved(robot, state, rng))
        assert twin.clearance(q_from) == world.clearance(q_from)[0]
        reach = world.reach(q_from, q_to)
        assert twin.reach(q_from, q_to) == reach
        cut += 0.0 < reach < 1.0
    assert cut >= 3  # some motions were cut short: the advancement's cut search compared


def _goals(robot: Robot, world: World, n: int) -> list[pin.SE3]:
    """Effector poses of ``n`` random states that keep the margin."""
    rng, data = np.random.default_rng(7), robot.model.createData()
    goals = []
    for _ in range(n):
        pin.framesForwardKinematics(robot.model, data, robot.q(_admitted(robot, world, rng)))
        goals.append(data.oMf[robot.ee_frame_id].copy())
    return goals


@pytest.mark.parametrize("policy", ["exact", "fixed"])
@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("key", ["ur5", "panda", "robuter"])
def test_scene_solves_are_the_python_agents_solutions(
    robots: dict[str, Robot], key: str, self_collision: bool, policy: str
) -> None:
    """Two positions and two poses a case: equal Solutions (statuses, moves, every value,
    the least clearance), each attempt run in the core."""
    robot, scene, srdf = robots[key], _scene(key), _srdf(key, self_collision)
    world = _world(robot, key, self_collision)
    footsteps = Footsteps(policy="exact") if policy == "exact" else Footsteps(1, 5, 1)
    runtime = compiled.CompiledRuntime()
    ran_compiled = []
    run_attempt = runtime.run_attempt

    def counted(*args, **kwargs):
        result = run_attempt(*args, **kwargs)
        ran_compiled.append(result is not None)
        return result

    runtime.run_attempt = counted
    options = {"scene": scene, "margin": MARGIN_MM, "self_collision": self_collision}
    with (
        Solver(robot, footsteps=footsteps, runtime=DirectRuntime()) as python,
        Solver(robot, footsteps=footsteps, runtime=runtime) as core,
    ):
        for i, goal in enumerate(_goals(robot, world, 4)):
            target = (goal.translation * 1000).tolist()
            pose = {"orientation": goal.rotation} if i % 2 else {}
            spec = SolveSpec.from_user_units(
                robot, target, max_iterations=1500, srdf=srdf, **options, **pose
            )
            expected = python.solve(spec)
            assert expected.min_distance_mm is not None  # the scene was checked
            assert expected.min_distance_mm >= MARGIN_MM - 1e-9
            assert core.solve(spec) == expected
    assert ran_compiled and all(ran_compiled)


@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("key", ["ur5", "panda", "robuter"])
def test_the_twins_box_bounds_are_no_more_than_the_slack_coal_measures(
    robots: dict[str, Robot], key: str, self_collision: bool
) -> None:
    """The oriented boxes by which the twin spares measures (World::box_bound), on 150
    random states (admitted or not; meshes' hulls, primitives, every kind of obstacle): each
    pair's bound no more than its slack as coal measures it, and above the spheres' bound
    for some pairs (the boxes prove what the spheres do not)."""
    robot = robots[key]
    world = _world(robot, key, self_collision, extra=True)
    tables = world.tables()
    twin = compiled._CORE.World(world.model, world.geometry, tables)
    data = world.geometry.createData()
    required = np.asarray(tables.required)
    rng = np.random.default_rng(17)
    tighter = 0
    for _ in range(150):
        q = _drawn(robot, rng)
        slack = world._distances(data, q) - required
        boxes = np.asarray(twin.box_bounds(q))
        assert np.all(boxes <= slack), (boxes - slack).max()
        tighter += int(np.sum(boxes > world._start(q).slack))
    assert tighter >= 150


@pytest.mark.parametrize("self_collision", [False, True])
@pytest.mark.parametrize("key", ["ur5", "panda", "robuter"])
def test_the_twin_admits_and_clears_a_start_as_the_python_world(
    robots: dict[str, Robot], key: str, self_collision: bool
) -> None:
    """A restart's questions of a drawn start, on 150 random states (admitted or not): the
    same answer, the same clearance to the bit, the same pair."""
    robot = robots[key]
    world = _world(robot, key, self_collision, extra=True)
    twin = compiled.CompiledRuntime.twins(world, 1)[0]
    checks = compiled._TwinStarts(world, twin)
    rng = np.random.default_rng(13)
    admitted = 0
    for _ in range(150):
        q = _drawn(robot, rng)
        assert checks.admits(q) is world.admits(q)
        assert checks.clearance(q) == world.clearance(q)  # the distance to the bit, the pair
        admitted += world.admits(q)
    assert 10 <= admitted <= 140  # both answers were compared


def test_the_twin_checks_a_start_in_a_world_of_the_robot_alone(robots: dict[str, Robot]) -> None:
    """No scene, self-collision only: no clearance to speak of (inf, no pair) either way."""
    robot = robots["panda"]
    world = World.of(robot, WorldSpec.of(Scene(), MARGIN_MM / 1000, True, _srdf("panda", True)))
    checks = compiled._TwinStarts(world, compiled.CompiledRuntime.twins(world, 1)[0])
    rng = np.random.default_rng(14)
    folded = 0
    for _ in range(60):
        q = robot.q(State(None, tuple(float(rng.uniform(-3, 3)) for _ in robot.joints)))
        assert checks.clearance(q) == world.clearance(q) == (math.inf, "")
        assert checks.admits(q) is world.admits(q)
        folded += not world.admits(q)
    assert folded > 0  # some states in self-contact were compared


def test_a_restart_checks_its_start_on_the_twin_and_solves_as_the_python_agents(
    robots: dict[str, Robot], monkeypatch: pytest.MonkeyPatch
) -> None:
    """UR5 over its table with restarts: the core's solves ask the Python World nothing of
    a restart's start, and end as the Python agents' do, restarts and clearance included."""
    robot, scene = robots["ur5"], _scene("ur5")
    world = _world(robot, "ur5", False)
    options = {"scene": scene, "margin": MARGIN_MM, "restarts": 3, "max_iterations": 600}
    specs = [
        SolveSpec.from_user_units(robot, (g.translation * 1000).tolist(), **options)
        for g in _goals(robot, world, 12)
    ]
    with Solver(robot, footsteps="fixed", runtime=DirectRuntime()) as python:
        expected = [python.solve(spec) for spec in specs]
    asked = []
    admits = World.admits
    monkeypatch.setattr(World, "admits", lambda self, q: asked.append(q) or admits(self, q))
    with Solver(robot, footsteps="fixed") as core:
        found = [core.solve(spec) for spec in specs]
    assert found == expected
    assert sum(s.restarts for s in found) > 0 and not asked
