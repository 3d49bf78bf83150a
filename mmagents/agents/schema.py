"""One schema for a message's content: to a dict and back, the units a parameter.

The trace writes contents in the paper's units, each value labelled with its unit
(``f_obj_mm``, states as ``{"base": {"x_mm", ...}, "configuration": [...]}``); the SPADE
codec sends them in SI (``f_obj_m``, states as ``{"base": [x, y, theta], "joints": [...]}``)
so that floats arrive bit for bit. Both go through :func:`to_dict`; the codec reads SI
contents back with :func:`from_dict`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from mmagents.agents.footsteps import Footsteps
from mmagents.agents.protocol import (
    Ack,
    CallForProposal,
    Content,
    Failure,
    Inform,
    Performative,
    Proposal,
)
from mmagents.foundation.units import joint_from_si, labelled_base, labelled_joints, length_from_si
from mmagents.robot.joints import JointInfo, State
from mmagents.robot.rotations import FREE_AXES, Aim, rpy_deg
from mmagents.scene.scene import Scene, WorldSpec

if TYPE_CHECKING:
    from mmagents.robot.robot import Robot


@dataclass(frozen=True)
class Units:
    """How a content's numbers are written.

    Attributes:
        suffix: the length unit in the keys (``f_obj_m``, ``target_mm``).
        length: a length [m] in that unit.
        state: a State as written.
        aim: a pose target's :class:`~mmagents.robot.rotations.Aim` as written.
        world: a scene's :class:`~mmagents.scene.scene.WorldSpec` as written.
    """

    suffix: str
    length: Callable[[float], float]
    state: Callable[[State], Any]
    aim: Callable[[Aim], dict[str, Any]]
    world: Callable[[WorldSpec], dict[str, Any]]


def _si_state(state: State) -> dict[str, Any]:
    return {"base": None if state.base is None else list(state.base), "joints": list(state.joints)}


def _si_aim(aim: Aim) -> dict[str, Any]:
    written = {"rotation": list(aim.rotation), "weight_m_per_rad": aim.weight}
    return written if aim.free is None else {**written, "free_axis": aim.free}


def _paper_aim(aim: Aim) -> dict[str, Any]:
    rotation = [aim.rotation[0:3], aim.rotation[3:6], aim.rotation[6:9]]
    written = {"rpy_deg": list(rpy_deg(rotation)), "weight_mm_per_rad": length_from_si(aim.weight)}
    return written if aim.free is None else {**written, "free_axis": aim.free}


def _si_world(world: WorldSpec) -> dict[str, Any]:
    return {
        "scene": world.scene.to_si(),
        "margin_m": world.margin,
        "self_collision": world.self_collision,
        "srdf": world.srdf,
    }


def _paper_world(world: WorldSpec) -> dict[str, Any]:
    return {
        "scene": [o.label for o in world.scene],
        "margin_mm": length_from_si(world.margin),
        "self_collision": world.self_collision,
        "srdf": world.srdf is not None,
    }


#: SI, as the wire carries it: states as SI lists, rotations as matrices row by row.
SI = Units("m", float, _si_state, _si_aim, _si_world)


def paper_units(joints: Sequence[JointInfo]) -> Units:
    """The paper's units, as the trace writes them: each joint value labelled with its unit."""
    names, units = [j.name for j in joints], [j.unit for j in joints]

    def state(value: State) -> dict[str, Any]:
        values = [joint_from_si(j.kind, v) for j, v in zip(joints, value.joints, strict=True)]
        return {
            "base": labelled_base(value.base),
            "configuration": labelled_joints(names, units, values),
        }

    return Units("mm", length_from_si, state, _paper_aim, _paper_world)


def to_dict(content: Content, units: Units) -> dict[str, Any] | None:
    """A message's content as a JSON-ready dict in ``units``; None for none."""
    key, length, state = units.suffix, units.length, units.state
    if isinstance(content, Inform):
        return {"state": state(content.state), f"f_obj_{key}": length(content.f_obj)}
    if isinstance(content, CallForProposal):
        steps = None if content.footsteps is None else dataclasses.asdict(content.footsteps)
        cfp = {f"target_{key}": [length(v) for v in content.target], "footsteps": steps}
        if content.aim is not None:  # a pose target
            cfp["aim"] = units.aim(content.aim)
        if content.world is not None:  # a scene
            cfp["world"] = units.world(content.world)
        return cfp
    if isinstance(content, Proposal):
        moved = content.state
        return {
            "agent": content.agent,
            "move": content.move,
            f"f_obj_{key}": length(content.f_obj),
            "state": state(moved) if isinstance(moved, State) else repr(moved),
        }
    if isinstance(content, Ack):
        return {"move": content.move, "state": state(content.state)}
    if isinstance(content, Failure):
        return {"reason": content.reason}
    return None


def from_dict(performative: Performative, data: Any, robot: Robot | None) -> Content:
    """The content of a ``performative`` message from its SI dict (:data:`SI`).

    Args:
        performative: the message's performative.
        data: the dict (None for a content-less message).
        robot: the receiver's robot, to give an INFORM's state its configuration vector;
            None where no INFORM is expected (the supervisor).

    Raises:
        ValueError, TypeError, KeyError: not a well-formed content of that performative.
    """
    if performative is Performative.INFORM:
        state = _read_state(data["state"])
        q = robot.q(state) if robot is not None else None
        return Inform(state, float(data["f_obj_m"]), q)  # type: ignore[arg-type]
    if performative is Performative.CFP:
        x, y, z = (float(v) for v in data["target_m"])
        steps = data["footsteps"]
        aim = data.get("aim")
        footsteps = None if steps is None else Footsteps(**steps)
        return CallForProposal((x, y, z), footsteps, _read_aim(aim), _read_world(data))
    if performative is Performative.PROPOSE:
        return Proposal(
            str(data["agent"]),
            str(data["move"]),
            float(data["f_obj_m"]),
            _read_state(data["state"]),
        )
    if performative is Performative.ACK:
        return Ack(str(data["move"]), _read_state(data["state"]))
    if performative is Performative.FAILURE:
        return Failure(str(data["reason"]))
    if data is not None:
        raise ValueError(f"{performative.value} carries no content, got {data!r:.60}")
    return None


def _read_aim(data: dict[str, Any] | None) -> Aim | None:
    if data is None:
        return None
    rotation = tuple(float(v) for v in data["rotation"])
    weight = float(data["weight_m_per_rad"])
    free = data.get("free_axis")
    if len(rotation) != 9 or not all(math.isfinite(v) for v in (*rotation, weight)):
        raise ValueError(f"aim: {data!r:.80}")
    if free is not None and free not in FREE_AXES:
        raise ValueError(f"aim: free_axis {free!r:.20}")
    return Aim(rotation, weight, free)  # type: ignore[arg-type]


def _read_world(data: dict[str, Any]) -> WorldSpec | None:
    world = data.get("world")
    if world is None:
        return None
    margin, self_collision, srdf = world["margin_m"], world["self_collision"], world["srdf"]
    if not isinstance(self_collision, bool) or not (srdf is None or isinstance(srdf, str)):
        raise ValueError(f"world: {world!r:.80}")
    if not (math.isfinite(float(margin)) and float(margin) >= 0.0):
        raise ValueError(f"world: margin_m {margin!r}")
    return WorldSpec(Scene.from_si(world["scene"]), float(margin), self_collision, srdf)


def _read_state(data: dict[str, Any]) -> State:
    base = data["base"]
    joints = tuple(float(v) for v in data["joints"])
    if base is None:
        return State(None, joints)
    x, y, theta = (float(v) for v in base)
    return State((x, y, theta), joints)
