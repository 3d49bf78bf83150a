"""One schema for message contents: SI on the wire (bit for bit), the paper's units in traces."""

from __future__ import annotations

import json
import math

import pytest

from mmagents import Footsteps, Robot
from mmagents.agents import schema
from mmagents.agents.protocol import Ack, CallForProposal, Failure, Inform, Performative, Proposal
from mmagents.scene.scene import Scene, WorldSpec


def _contents(robot: Robot):
    state = robot.state((10, 60.5, -3, 0, 32, 0.1), (1200.25, -40, 33.3))
    return {
        Performative.INFORM: Inform(state, 0.123456789012345, robot.q(state)),
        Performative.CFP: CallForProposal((-2.408, -0.108, 1.472), Footsteps(policy="exact")),
        Performative.PROPOSE: Proposal("ulm_joint2", "MoveUp", 0.1 + 1e-17, state),
        Performative.ACK: Ack("MoveUp", state),
        Performative.FAILURE: Failure("raised RuntimeError: boom"),
        Performative.REFUSE: None,
    }


@pytest.mark.parametrize("performative", list(_contents(Robot.load("robuter_ulm"))))
def test_si_contents_round_trip_bit_for_bit(robuter: Robot, performative) -> None:
    content = _contents(robuter)[performative]
    wire = json.loads(json.dumps(schema.to_dict(content, schema.SI)))
    back = schema.from_dict(performative, wire, robuter)
    if isinstance(content, Inform):
        assert back.state == content.state and back.f_obj == content.f_obj
        assert (back.q == content.q).all()
    else:
        assert back == content


def test_the_paper_units_label_every_value(robuter: Robot) -> None:
    contents = _contents(robuter)
    units = schema.paper_units(robuter.joints)
    inform = schema.to_dict(contents[Performative.INFORM], units)
    assert inform["f_obj_mm"] == pytest.approx(123.456789012345, rel=1e-15)
    assert inform["state"]["base"] == pytest.approx(
        {"x_mm": 1200.25, "y_mm": -40.0, "theta_deg": 33.3}, rel=1e-12
    )
    first = inform["state"]["configuration"][1]
    assert first["joint"] == "ulm_joint2" and first["unit"] == "deg"
    assert math.isclose(first["value"], 60.5, rel_tol=1e-12)
    cfp = schema.to_dict(contents[Performative.CFP], units)
    assert cfp["target_mm"] == pytest.approx([-2408, -108, 1472], rel=1e-12)
    assert cfp["footsteps"]["policy"] == "exact"


def test_a_malformed_content_is_refused(robuter: Robot) -> None:
    with pytest.raises(KeyError):
        schema.from_dict(Performative.PROPOSE, {"agent": "a", "move": "m"}, robuter)
    with pytest.raises(ValueError, match="carries no content"):
        schema.from_dict(Performative.REFUSE, {"x": 1}, robuter)


def _world() -> WorldSpec:
    scene = Scene()
    scene.add("box", size=[600, 1000, 40], position=[650.1, 0, -140], rpy=[10, 20, 33.3])
    scene.add("sphere", radius=80.7, position=[300, 300, 200], name="ball")
    scene.add("cylinder", radius=60, length=400, position=[0, 700, 200], rpy=[90, 0, 12.5])
    return WorldSpec(scene, 0.0123, False, '<robot name="r"><disable_collisions/></robot>')


def test_a_cfps_scene_round_trips_bit_for_bit(robuter: Robot) -> None:
    cfp = CallForProposal((0.5, 0.1, 0.9), Footsteps(policy="exact"), None, _world())
    wire = json.loads(json.dumps(schema.to_dict(cfp, schema.SI)))
    back = schema.from_dict(Performative.CFP, wire, robuter)
    assert back.world is not None and back.world.key() == cfp.world.key()
    assert [o.label for o in back.world.scene] == ["box 1", "sphere 'ball'", "cylinder 1"]
    paper = schema.to_dict(cfp, schema.paper_units(robuter.joints))["world"]
    assert paper["margin_mm"] == pytest.approx(12.3) and paper["srdf"] is True


@pytest.mark.parametrize(
    ("change", "value"),
    [
        ("kind", "cone"),
        ("dimensions_m", [0.6, -1.0, 0.04]),
        ("dimensions_m", [0.6, 1.0]),
        ("placement", [2.0] + [0.0] * 4 + [1.0] + [0.0] * 4 + [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
        ("placement", [float("nan")] * 16),
    ],
)
def test_a_malformed_scene_in_a_cfp_is_refused(robuter: Robot, change: str, value) -> None:
    cfp = CallForProposal((0.5, 0.1, 0.9), None, None, _world())
    wire = json.loads(json.dumps(schema.to_dict(cfp, schema.SI)))
    wire["world"]["scene"][0][change] = value
    with pytest.raises((ValueError, TypeError, KeyError)):
        schema.from_dict(Performative.CFP, wire, robuter)


@pytest.mark.parametrize(("key", "value"), [("self_collision", "yes"), ("margin_m", -0.01)])
def test_a_malformed_world_in_a_cfp_is_refused(robuter: Robot, key: str, value) -> None:
    cfp = CallForProposal((0.5, 0.1, 0.9), None, None, _world())
    wire = json.loads(json.dumps(schema.to_dict(cfp, schema.SI)))
    wire["world"][key] = value
    with pytest.raises(ValueError):
        schema.from_dict(Performative.CFP, wire, robuter)
