"""The contract-net messages agents exchange (the paper's §2.3 and Figure 4).

A message carries a performative, its sender and receivers, a conversation id, the round
it belongs to and an immutable content. Agents learn nothing except through these. As in
FIPA ACL, one message may go to several receivers (the supervisor's INFORM, CFP and
REJECT_PROPOSAL of a round): the bus hands it to each, and counts and records it once per
receiver.
"""

from __future__ import annotations

from enum import StrEnum
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from mmagents.robot.joints import State
from mmagents.robot.kinematics import Snapshot
from mmagents.robot.rotations import Aim

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from mmagents.agents.footsteps import Footsteps
    from mmagents.scene.scene import WorldSpec


class Performative(StrEnum):
    """FIPA performatives used by the paper's protocol."""

    INFORM = "INFORM"
    CFP = "CFP"
    PROPOSE = "PROPOSE"
    REFUSE = "REFUSE"
    ACCEPT_PROPOSAL = "ACCEPT_PROPOSAL"
    REJECT_PROPOSAL = "REJECT_PROPOSAL"
    ACK = "ACK"
    FAILURE = "FAILURE"


class Inform(NamedTuple):
    """INFORM content: the robot's current state, f_Obj [m] and Pinocchio configuration.

    For a pose target ``f_obj`` is the pose cost [m] the agents lower.

    ``q`` is the same state as Pinocchio's read-only configuration vector, shape (nq,), so
    that an agent need not convert the state itself. ``snapshot``, in process, is the
    supervisor's DKM pass at that state, shared read-only by every agent (a blackboard); an
    agent given none (one in another process) runs its own.
    """

    state: State
    f_obj: float
    q: NDArray[np.float64]
    snapshot: Snapshot | None = None


class CallForProposal(NamedTuple):
    """CFP content: the target position (x, y, z) [m] in the world frame.

    ``footsteps``, when given, are the solve's :class:`~mmagents.Footsteps`: an agent served
    for any solve (on an agent platform) sizes its moves by them. ``aim``, for a pose
    target, is its orientation and the pose cost's weight (the agents then minimise the
    pose cost, ``mmagents.agents.sweep``). ``world``, for a solve in a scene, is what
    its checks are built from (:class:`~mmagents.scene.scene.WorldSpec`): an agent served
    elsewhere keeps to the same scene and margin.
    """

    target: tuple[float, float, float]
    footsteps: Footsteps | None = None
    aim: Aim | None = None
    world: WorldSpec | None = None


class Proposal(NamedTuple):
    """PROPOSE content: an agent's best improving move.

    Attributes:
        agent: the proposing agent's name.
        move: the elementary move, e.g. "MoveUp", "MoveForward", "TurnLeft".
        f_obj: f_Obj after the move [m] (for a pose target, the pose cost).
        state: the robot's state after the move.
    """

    agent: str
    move: str
    f_obj: float
    state: State


class Ack(NamedTuple):
    """ACK content: the move done and the state it left the robot in."""

    move: str
    state: State


class Failure(NamedTuple):
    """FAILURE content: why an agent is no longer taking part."""

    reason: str


Content = Inform | CallForProposal | Proposal | Ack | Failure | None


#: Makes a NamedTuple from all its fields in order, unchecked: ``unchecked(Proposal, (...))``
#: is ``tuple.__new__``, which skips the class's generated ``__new__`` (its keywords,
#: defaults and count of fields: a missing field goes unnoticed). For the contents every
#: agent makes every round on the direct path: 135 ns for a Proposal, against 235 ns by
#: calling the class (timeit, CPython 3.11).
unchecked = tuple.__new__


class Message(NamedTuple):
    """One message on the bus: to one receiver, or to each of a tuple of them."""

    performative: Performative
    sender: str
    receiver: str | tuple[str, ...]
    conversation_id: str
    round: int
    content: Content = None
