"""One of each: one way to get a World, one text of a collision, mm from m through units.py."""

from __future__ import annotations

import html

import numpy as np
import pytest

from mmagents import InvalidInput, Robot, Scene
from mmagents.foundation.errors import InCollision
from mmagents.foundation.units import length_from_si
from mmagents.scene.collisions import World
from mmagents.scene.scene import DEFAULT_MARGIN_MM, WorldSpec
from mmagents.viz.charts import path_clearance

#: A crate around the effector of robuter_ulm at :data:`CONFIG` (its start in collision).
CONFIG, BASE = [0, 60, 0, 0, 32, 0], [0, 0, 0]


@pytest.fixture
def robot() -> Robot:
    """A robot of its own: its cache of Worlds holds only this test's."""
    return Robot.load("robuter_ulm")


def _crate(robot: Robot) -> Scene:
    """A 200 mm box named 'crate' centred on the effector at :data:`CONFIG`."""
    scene = Scene()
    at = robot.effector(robot.state(CONFIG, BASE)) * 1000
    scene.add("box", size=[200, 200, 200], position=at.tolist(), name="crate")
    return scene


def _table() -> Scene:
    return Scene.loads("[[box]]\nname = 'table'\nsize = [600, 600, 40]\nposition = [900, 0, 0]\n")


def test_equal_specs_give_the_same_world_a_changed_one_another(robot: Robot) -> None:
    world = World.of(robot, WorldSpec(_table()))
    assert World.of(robot, WorldSpec(_table())) is world  # equal specs, other objects
    assert World.of(robot, WorldSpec.of(_table())) is world  # the default margin, read once
    assert world.margin == WorldSpec.of().margin == DEFAULT_MARGIN_MM / 1000.0
    assert World.of(robot, WorldSpec(_table(), margin=0.02)) is not world
    assert World.of(robot, WorldSpec(_table(), self_collision=False)) is not world
    grown = _table()
    assert World.of(robot, WorldSpec(grown)) is world
    grown.add("sphere", radius=50, position=[0, 0, 2000])
    other = World.of(robot, WorldSpec(grown))
    assert other is not world and len(other.scene) == 2 and len(world.scene) == 1
    assert World.of(Robot.load("robuter_ulm"), WorldSpec(_table())) is not world  # per robot


def test_world_of_is_the_only_way_to_a_world(robot: Robot) -> None:
    spec = WorldSpec(_table())
    with pytest.raises(TypeError, match=r"World\(\) makes no World: World\.of\(robot, "):
        World(robot, spec)
    with pytest.raises(TypeError, match="makes no World"):
        World()
    assert not hasattr(World, "built")
    with pytest.raises(InvalidInput, match="invalid robot: 'ur5'; expected a Robot"):
        World.of("ur5", spec)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match=r"invalid world: .*expected World\.of\(robot, "):
        World.of(robot, "a scene")  # type: ignore[arg-type]


def test_the_viewer_writes_the_collision_as_the_error_does(robot: Robot) -> None:
    pytest.importorskip("meshcat")
    from mmagents.viz import Viewer

    world = World.of(robot, WorldSpec(_crate(robot)))
    state = robot.state(CONFIG, BASE)
    with pytest.raises(InCollision) as raised:
        world.check_start(robot.q(state))
    error = raised.value
    assert str(error) == f"the start is {error.reason}"
    assert error.reason.startswith("in collision: ulm_link6 with box 'crate' (")
    assert error.reason.endswith(" mm apart, the margin is 10 mm)")
    with Viewer(robot) as viewer:
        overlay = viewer.show_contact(world, state)
        page = viewer.html()
    assert overlay == error.reason
    assert f">{html.escape(error.reason)}</div>" in page
    assert world.collision(robot.q(robot.neutral_state())) is None


def test_the_collision_is_in_mm_by_units(robot: Robot) -> None:
    world = World.of(robot, WorldSpec(_crate(robot)))
    q = robot.q(robot.state(CONFIG, BASE))
    distance, pair, limit = world.worst(q)
    error = world.collision(q)
    assert error is not None and error.pair == pair
    assert (error.distance_mm, error.margin_mm) == (length_from_si(distance), length_from_si(limit))


def test_the_chart_s_clearances_are_the_world_s_in_mm_by_units(robot: Robot) -> None:
    world = World.of(robot, WorldSpec(_table(), margin=0.0137))
    states = [robot.neutral_state(), robot.state([10, 30, -20, 0, 15, 5], [100, -50, 12])]
    found, chart = path_clearance(world, states)
    expected = [length_from_si(world.clearance(robot.q(s))[0]) for s in states]
    assert found == expected and all(np.isfinite(found))
    assert length_from_si(0.0137) != 0.0137 / 0.001  # a by-hand factor is another number
    assert f"margin {length_from_si(0.0137):g} mm" in chart
