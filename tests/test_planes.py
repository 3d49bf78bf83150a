"""The motion checks' planes: a pair's gap across coal's normal, and how fast it closes.

A measured pair of convex shapes has a plane between them (coal's normal). Its gap across
that plane is a lower bound of the pair's distance whatever GJK's tolerance, and along a
motion of one joint it closes no faster than ``motions.closing`` says: that is what lets a
body moving along a surface (a base beside a wall) be measured once, not every few mm.
Each claim is checked here against placements computed independently (the shapes'
vertices, corners and rims in the world, coal's distances along the motion).
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
import pytest

from mmagents import Robot, Scene
from mmagents.scene import motions
from mmagents.scene.collisions import World
from mmagents.scene.scene import WorldSpec
from tests.conftest import QueryCount, third_party_robot


@pytest.fixture(scope="module")
def ur5() -> Robot:
    return third_party_robot("ur5")


@pytest.fixture(scope="module")
def tiago() -> Robot:
    return third_party_robot("tiago", mobile_base=True)


def _scene() -> Scene:
    """One obstacle of each kind around the robots' reach [mm]."""
    scene = Scene()
    scene.add("box", name="table", size=[600, 1000, 40], position=[650, 0, 200])
    scene.add("sphere", name="ball", radius=80, position=[0, 550, 500])
    scene.add("cylinder", name="post", radius=60, length=900, position=[-500, -300, 450])
    return scene


def _random_q(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """A random configuration within the joints' limits [rad, m], a base near the origin."""
    neutral = robot.neutral_state()
    joints = tuple(float(rng.uniform(max(j.lower, -3.0), min(j.upper, 3.0))) for j in robot.joints)
    base = neutral.base
    if base is not None:
        base = tuple(float(v) for v in rng.uniform((-0.3, -0.3, -math.pi), (0.3, 0.3, math.pi)))
    return robot.q(neutral._replace(joints=joints, base=base))


def _reach_along(world: World, body: int, direction: np.ndarray) -> tuple[float, float]:
    """How far object ``body`` reaches along ``direction`` at world.data's placements [m],
    from its shape's own points placed in the world: (at least, at most)."""
    shape = world.geometry.geometryObjects[body].geometry
    placement = world.data.oMg[body]
    rotation, origin = placement.rotation, placement.translation
    if isinstance(shape, coal.ConvexBase):
        points = np.asarray(shape.points()) @ rotation.T + origin
    elif isinstance(shape, coal.Box):
        half = np.asarray(shape.halfSide)
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        points = (signs * half) @ rotation.T + origin
    elif isinstance(shape, coal.Sphere):
        return (float(direction @ origin + shape.radius),) * 2
    elif isinstance(shape, coal.Cylinder):  # its two rims, 7200 points each
        angles = np.linspace(0.0, 2 * math.pi, 7200, endpoint=False)
        rim = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], 1) * shape.radius
        ends = [rim + np.array([0.0, 0.0, z]) for z in (-shape.halfLength, shape.halfLength)]
        points = np.concatenate(ends) @ rotation.T + origin
        most = float(np.max(points @ direction))
        return most, most + shape.radius * (1.0 - math.cos(math.pi / 7200))
    else:
        raise AssertionError(f"no convex shape: {type(shape).__name__}")
    most = float(np.max(points @ direction))
    return most, most


@pytest.mark.parametrize("key", ["ur5", "tiago"])
def test_a_pairs_gap_across_coals_plane_is_a_lower_bound_of_its_distance(
    key: str, request: pytest.FixtureRequest
) -> None:
    """At random configurations, every pair of convex shapes (hulls, boxes, spheres and
    cylinders, the robot's and a scene's): the gap across coal's plane is the second
    shape's least reach along the normal less the first's most, as the shapes' own points
    placed in the world give it; it is never more than coal's distance (to 1e-9 m), and
    near it (the plane is the one between them)."""
    robot: Robot = request.getfixturevalue(key)
    world = World.of(robot, WorldSpec.of(_scene(), 0.01, True, None))
    rng = np.random.default_rng(11)
    below, kinds = [], set()
    for _ in range(12):
        q = _random_q(robot, rng)
        pin.updateGeometryPlacements(world.model, world._model_data, world.geometry, world.data, q)
        for index, pair in enumerate(world.geometry.collisionPairs):
            if not world._planed[index]:
                continue
            distance, normal, _, _ = world._query(index, None, np.zeros(2, dtype=np.int32))
            if distance <= 0.0:
                continue  # in contact: no plane between them
            n = np.array(normal)
            gap = world._gap(index, normal) + world._required[index]
            back_low, back_high = _reach_along(world, pair.first, n)
            ahead_low, ahead_high = _reach_along(world, pair.second, -n)
            assert -ahead_high - back_high - 1e-12 <= gap <= -ahead_low - back_low + 1e-12
            assert gap <= distance + 1e-9
            below.append(distance - gap)
            kinds.add(type(world.geometry.geometryObjects[pair.second].geometry).__name__)
    assert {"Box", "Sphere", "Cylinder"} <= kinds
    assert len(below) > 100
    assert float(np.median(below)) < 1e-6 and max(below) < 1e-3


def _one_joint_motions(robot: Robot, rng: np.random.Generator, n: int):
    """Random motions of one joint each (an arm's joint; the base driving and turning at
    once, an arc)."""
    model = robot.model
    for _ in range(n):
        q = _random_q(robot, rng)
        joint = int(rng.integers(1, model.njoints))
        delta = np.zeros(model.nv)
        first, count = model.idx_vs[joint], model.nvs[joint]
        delta[first : first + count] = rng.normal(0.0, 0.6, size=count)
        yield q, delta


@pytest.mark.parametrize("key", ["ur5", "tiago"])
def test_along_a_one_joint_motion_a_pairs_distance_keeps_its_gap_less_the_closing(
    key: str, request: pytest.FixtureRequest
) -> None:
    """On random one-coordinate motions, every pair the motion can bring closer whose
    shapes are convex: at 41 points along the motion, its distance (coal's, measured anew)
    is at least the gap across the start's plane less ``motions.closing`` times the way
    gone (1e-6 m for coal's tolerance). The bound is what makes the check cheaper: it is
    under half the pair's speed bound for a good share of the pairs."""
    robot: Robot = request.getfixturevalue(key)
    world = World.of(robot, WorldSpec.of(_scene(), 0.01, True, None))
    model, rng = world.model, np.random.default_rng(3)
    checked = slower = 0
    for q, delta in _one_joint_motions(robot, rng, 40):
        moving = frozenset(world._joint_of[np.flatnonzero(delta)].tolist())
        motion = world._motion(moving)
        if not motion.pairs.size:
            continue
        world._starts.clear()
        start = world._start(q)
        rates = motions.rates(start, delta, motion, world.weights)
        assert rates.screw is not None
        pin.updateGeometryPlacements(model, world._model_data, world.geometry, world.data, q)
        bounds = []
        for k, index in enumerate(motion.pairs.tolist()):
            if not world._planed[index]:
                continue
            distance, normal, _, _ = world._query(index, None, np.zeros(2, dtype=np.int32))
            if distance <= 0.0:
                continue
            closing = motions.closing(rates.screw, float(rates.levers[k]), normal)
            bounds.append((index, world._gap(index, normal), closing))
            slower += closing < 0.5 * rates.speeds[k]
        for t in np.linspace(0.0, 1.0, 41):
            found = world._distances(world.data, pin.integrate(model, q, delta * t))
            for index, gap, closing in bounds:
                limit = world._required[index]
                assert found[index] - limit >= gap - t * closing - 1e-6, (index, t)
        checked += len(bounds)
    assert checked > 200
    assert slower > 0.05 * checked


def test_a_base_driving_beside_a_wall_is_measured_once_not_every_few_mm(
    robuter: Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    """RobuTER/ULM drives 1 m along a wall 5 mm beyond the margin (10 mm): the motion
    is admitted, with a handful of distance queries; with the speed bounds alone (no
    plane) each pair near the wall is measured every 5.5 mm of the drive, some 180 times.
    Driving into the wall is still stopped at the margin (to 0.1 mm of travel)."""
    q = robuter.q(robuter.neutral_state())
    probe = Scene()
    probe.add("box", name="wall", size=[4000, 100, 2500], position=[0, -2000, 1250])
    clearance, _ = World.of(robuter, WorldSpec.of(probe, 0.01, False, None)).clearance(q)
    scene = Scene()  # the same wall moved to 15 mm of the robot
    y = -2000.0 + (clearance - 0.015) * 1000
    scene.add("box", name="wall", size=[4000, 100, 2500], position=[0, y, 1250])
    world = World.of(robuter, WorldSpec.of(scene, 0.01, False, None))
    assert world.clearance(q)[0] == pytest.approx(0.015, abs=1e-9)
    assert robuter.base is not None
    drive = robuter.q(robuter.neutral_state()._replace(base=(1.0, 0.0, 0.0)))
    count = QueryCount(monkeypatch)

    def checked() -> tuple[float, int]:
        world._starts.clear()
        world._reached.clear()
        count.queries = 0
        return world.reach(q, drive), count.queries

    with_planes = checked()
    monkeypatch.setattr(motions, "closing", lambda *_: math.inf)
    without = checked()
    assert with_planes[0] == without[0] == 1.0
    assert with_planes[1] <= 10 and without[1] >= 150
    monkeypatch.undo()
    into = robuter.q(robuter.neutral_state()._replace(base=(0.0, -0.1, 0.0)))
    world._reached.clear()
    reach = world.reach(q, into)
    assert 0.0 < reach < 1.0
    assert 0.005 - 1e-4 <= reach * 0.1 <= 0.005 + 1e-9  # 5 mm of its 100 mm drive
