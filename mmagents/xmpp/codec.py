"""Contract-net messages as XMPP messages: FIPA performatives in SPADE's metadata, JSON bodies.

Every message carries, in its metadata, the FIPA ``performative``, the ``ontology``
(:data:`ONTOLOGY`), the ``language`` (json), the ``conversation-id`` (one per solve) and
the ``round``; its body is the content as JSON, states and f_Obj in SI. The paper's
performatives map onto FIPA's as follows:

==================  ===================  ==============================================
paper / mmagents    FIPA performative    content (JSON)
==================  ===================  ==============================================
INFORM              inform               ``{"state": S, "f_obj_m": f}``
CFP                 cfp                  ``{"target_m": [x, y, z], "footsteps": F}``,
                                         and ``"aim": A`` for a pose target,
                                         ``"world": W`` in a scene
PROPOSE             propose              ``{"agent", "move", "f_obj_m", "state": S}``
REFUSE              refuse               ``null``
ACCEPT_PROPOSAL     accept-proposal      ``null``
REJECT_PROPOSAL     reject-proposal      ``null``
ACK                 inform (``step``     ``{"move", "state": S}``: FIPA's inform-done,
                    "done")              the contract net's report of a task performed
FAILURE             cancel               ``{"reason"}``: the initiator calls the task off
==================  ===================  ==============================================

``S`` is ``{"base": [x, y, theta] or null, "joints": [...]}`` [m, rad]; ``F`` the
:class:`~mmagents.Footsteps`' fields, so that one served team serves solves with any
footsteps; ``A`` the target's orientation and the pose cost's weight,
``{"rotation": [...], "weight_m_per_rad": w}`` (the rotation matrix's 9 numbers, row by
row); ``W`` the scene's :class:`~mmagents.scene.scene.WorldSpec` (obstacles [m] with 4x4
poses, ``margin_m``, ``self_collision``, the SRDF's text or null). INFORM and ACK, both
``inform``, differ by the metadata ``step`` ("state" or "done"). Floats travel as JSON
numbers written by ``repr``: they arrive bit for bit.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from mmagents.agents import schema
from mmagents.agents.protocol import Message, Performative

if TYPE_CHECKING:
    from mmagents.robot.robot import Robot

#: The ontology every message names.
ONTOLOGY = "mmagents-contract-net-1"

FIPA = {
    Performative.INFORM: "inform",
    Performative.CFP: "cfp",
    Performative.PROPOSE: "propose",
    Performative.REFUSE: "refuse",
    Performative.ACCEPT_PROPOSAL: "accept-proposal",
    Performative.REJECT_PROPOSAL: "reject-proposal",
    Performative.ACK: "inform",
    Performative.FAILURE: "cancel",
}
_STEP = {Performative.INFORM: "state", Performative.ACK: "done"}
_OURS = {(fipa, _STEP.get(ours, "")): ours for ours, fipa in FIPA.items()}


class Malformed(ValueError):
    """An XMPP message that is not one of ours, or not well formed."""


def metadata(message: Message) -> dict[str, str]:
    """The metadata of ``message`` as an XMPP message."""
    return {
        "performative": FIPA[message.performative],
        "step": _STEP.get(message.performative, ""),
        "ontology": ONTOLOGY,
        "language": "json",
        "conversation-id": message.conversation_id,
        "round": str(message.round),
    }


#: The metadata keys a message of ours carries.
KEYS = ("performative", "step", "ontology", "language", "conversation-id", "round")


def read_metadata(received: Any) -> dict[str, str]:
    """The metadata of a SPADE message, by :data:`KEYS`."""
    return {key: received.get_metadata(key) or "" for key in KEYS}


def body(message: Message) -> str:
    """The JSON body of ``message``."""
    return json.dumps(schema.to_dict(message.content, schema.SI))


def decode(
    meta: dict[str, str], text: str | None, sender: str, receiver: str, robot: Robot | None
) -> Message:
    """The Message an XMPP message carries.

    Args:
        meta: its metadata.
        text: its body.
        sender: the sending agent's name (already told from its JID).
        receiver: the receiving agent's name.
        robot: the receiver's robot, to give an INFORM's state its configuration vector;
            None where no INFORM is expected (the supervisor).

    Raises:
        Malformed: not one of ours, or not well formed.
    """
    if meta.get("ontology") != ONTOLOGY:
        raise Malformed(f"ontology {meta.get('ontology')!r}, not {ONTOLOGY!r}")
    performative = _OURS.get((meta.get("performative", ""), meta.get("step", "")))
    if performative is None:
        raise Malformed(f"performative {meta.get('performative')!r}")
    try:
        number = int(meta.get("round", ""))
        data = json.loads(text or "null")
        content = schema.from_dict(performative, data, robot)
    except (ValueError, TypeError, KeyError) as exc:
        raise Malformed(f"{performative.value} content: {exc}") from None
    return Message(performative, sender, receiver, meta.get("conversation-id", ""), number, content)
