"""What a footstep policy is: how an agent sizes, and chooses, its next virtual move.

A policy holds all of its rule. An agent hands it the geometry of its own axis from the
round's DKM pass (a :class:`JointSweep` or a :class:`BaseSweep`) and the round's f_Obj, and
proposes what the policy returns; it tells the policy which way an accepted move went.
Adding a policy is one module under :mod:`mmagents.agents.policies` and one entry of
:data:`~mmagents.agents.policies.POLICIES` (whose module lists the few places that also
name the policies).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from mmagents.agents.sweep import Twist

#: A vector (x, y, z) [m, or m per rad or per m of a move].
Vector3 = tuple[float, float, float]


class JointSweep(NamedTuple):
    """One joint's axis as the round's DKM pass sees it.

    Attributes:
        value: the joint's value now [rad or m].
        lower: its lower limit [rad or m].
        upper: its upper limit [rad or m].
        offset: the effector minus the target [m].
        velocity: the effector's velocity per unit move of the joint [m per rad or m].
        bent: for a turn, ``axis x velocity`` (:func:`~mmagents.agents.sweep.bend`); None
            for a prismatic joint, which slides the effector along a line.
        twist: for a pose target, the orientation terms of the pose cost along the move
            (:data:`~mmagents.agents.sweep.Twist`); None for a position target.
    """

    value: float
    lower: float
    upper: float
    offset: Vector3
    velocity: Vector3
    bent: Vector3 | None
    twist: Twist | None = None


class BaseSweep(NamedTuple):
    """The mobile base's drive and turn as the round's DKM pass sees them.

    Attributes:
        base: the base now (x [m], y [m], theta [rad]).
        offset: the effector minus the target [m].
        heading: the effector's velocity per metre driven forward.
        turning: the effector's velocity per radian turned (counter-clockwise).
        bent: ``axis x turning``.
        axis: the base's turning axis in the world.
        twist: for a pose target, the orientation terms of the pose cost along a turn
            (driving keeps only ``now``); None for a position target.
    """

    base: Vector3
    offset: Vector3
    heading: Vector3
    turning: Vector3
    bent: Vector3
    axis: Vector3
    twist: Twist | None = None


#: A joint's chosen move: its name, the joint's new value [rad or m], f_Obj after it [m].
JointMove = tuple[str, float, float]
#: The base's chosen move: its name, the base after it (x, y, theta), f_Obj after it [m].
BaseMove = tuple[str, Vector3, float]


class StepPolicy(ABC):
    """One agent's footstep on one coordinate (a joint, the base's drive or its turn).

    Attributes:
        step: the current footstep [rad or m] (for exact footsteps, the last move's size).
    """

    step: float

    @abstractmethod
    def joint_move(self, sweep: JointSweep, f_obj: float) -> JointMove | None:
        """A Joint agent's best improving move on ``sweep`` from f_Obj ``f_obj`` [m], if any."""

    @abstractmethod
    def base_move(self, rotation: StepPolicy, sweep: BaseSweep, f_obj: float) -> BaseMove | None:
        """The base agent's best improving move, if any.

        This policy is the drive's footstep, ``rotation`` the turn's, both of one kind.
        """

    @abstractmethod
    def accepted(self, direction: int) -> None:
        """Learn that a move in ``direction`` (+1 or -1) was accepted."""

    @abstractmethod
    def reset(self) -> None:
        """Forget everything learnt: back to the policy as it was made, for a new solve."""


@dataclass(frozen=True)
class PolicyKind:
    """One footstep policy of the registry.

    Attributes:
        name: how users name it (``Footsteps(policy=...)``, ``--footsteps NAME``).
        make: builds one agent's policy from its starting step, smallest and largest step
            [rad or m].
        takes_footsteps: whether footsteps (J T R) size its moves; False for the exact
            policy, which sizes every move itself.
        summary: one line for help texts.
    """

    name: str
    make: Callable[[float, float, float], StepPolicy]
    takes_footsteps: bool
    summary: str
