"""Where an agent's move along its own axis takes the effector, and how near the target.

Moving one joint (or the base) sweeps the effector along a simple curve: a circle about the
joint's axis for a revolute joint or a base turn, a straight line for a prismatic joint or a
base translation. Both curves follow from the joint's column of the effector's Jacobian in a
:class:`~mmagents.robot.kinematics.Snapshot`. With ``e`` the effector's offset from the
target, ``v`` the effector's velocity for a unit move and ``a`` the joint's axis, a turn by
an angle d leaves the offset at

    e + sin(d) v + (1 - cos(d)) (a x v)

(``v = a x r`` for the lever ``r`` from the axis, so ``a x v`` is minus the lever's part
normal to the axis), and a slide by d at ``e + d v``. An agent's candidate moves, and the
point of its curve nearest the target, thus come in closed form from one DKM pass, with no
DKM evaluation per move. Pure-Python floats: these run several times per agent per round,
where NumPy's per-call overhead would dominate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Vector = Sequence[float]

_sin, _hypot, _atan2, _cos = math.sin, math.hypot, math.atan2, math.cos

#: Below this lever arm [m] the effector barely moves with the joint: no turn is proposed.
MIN_LEVER = 1e-9
TWO_PI = 2.0 * math.pi
#: A move to the minimum must lower f_Obj by this fraction at least: near a stationary point
#: rounding alone would otherwise offer gains of a few 1e-16, round after round.
MIN_GAIN = 1e-12


def bend(axis: Vector, velocity: Vector) -> tuple[float, float, float]:
    """``axis x velocity``: where a turn's second-order term pulls the effector."""
    a0, a1, a2 = axis
    v0, v1, v2 = velocity
    return (a1 * v2 - a2 * v1, a2 * v0 - a0 * v2, a0 * v1 - a1 * v0)


def turned(offset: Vector, velocity: Vector, bent: Vector, angle: float) -> float:
    """f_Obj [m] after a turn by ``angle`` [rad], from the effector's ``offset`` to the target.

    Args:
        offset: effector minus target now [m].
        velocity: the effector's velocity per radian of the turn, ``a x r`` [m].
        bent: :func:`bend` of the axis and ``velocity`` [m].
        angle: the turn [rad].
    """
    s = _sin(angle)
    half = _sin(0.5 * angle)
    c = 2.0 * half * half  # 1 - cos(angle), without cancellation for small turns
    return _hypot(
        offset[0] + s * velocity[0] + c * bent[0],
        offset[1] + s * velocity[1] + c * bent[1],
        offset[2] + s * velocity[2] + c * bent[2],
    )


def slid(offset: Vector, direction: Vector, length: float) -> float:
    """f_Obj [m] after sliding ``length`` [m] along ``direction`` (the effector's velocity)."""
    return _hypot(
        offset[0] + length * direction[0],
        offset[1] + length * direction[1],
        offset[2] + length * direction[2],
    )


def slide_to(offset: Vector, direction: Vector, lower: float, upper: float) -> float:
    """The slide [m] along ``direction`` that brings the effector nearest the target.

    Args:
        offset: effector minus target now [m].
        direction: the effector's velocity per metre of the slide (a unit vector).
        lower: the smallest allowed slide (<= 0) [m].
        upper: the largest allowed slide (>= 0) [m].
    """
    d0, d1, d2 = direction
    norm = d0 * d0 + d1 * d1 + d2 * d2
    if norm < MIN_LEVER * MIN_LEVER:
        return 0.0
    along = -(offset[0] * d0 + offset[1] * d1 + offset[2] * d2) / norm
    return min(max(along, lower), upper)


def turn_to(offset: Vector, velocity: Vector, bent: Vector, lower: float, upper: float) -> float:
    """The turn [rad] that brings the effector nearest the target, within [lower, upper].

    The squared distance after a turn d is ``|e|^2 + 2 C - 2 (C cos d - S sin d)`` with
    ``S = e . v`` and ``C = e . (a x v) + |v|^2``, least at ``d = atan2(-S, C)``. Within the
    limits the answer is that turn plus the multiple of 2 pi nearest zero, or, when none
    lies there, the limit nearer it on the circle. Returns 0 when the lever is shorter than
    :data:`MIN_LEVER` or the target lies on the axis, where no turn helps.

    Args:
        offset: effector minus target now [m].
        velocity: the effector's velocity per radian, ``a x r`` [m].
        bent: :func:`bend` of the axis and ``velocity`` [m].
        lower: the smallest allowed turn (<= 0) [rad].
        upper: the largest allowed turn (>= 0) [rad].
    """
    e0, e1, e2 = offset
    v0, v1, v2 = velocity
    lever = v0 * v0 + v1 * v1 + v2 * v2
    sine = e0 * v0 + e1 * v1 + e2 * v2
    cosine = e0 * bent[0] + e1 * bent[1] + e2 * bent[2] + lever
    if lever < MIN_LEVER * MIN_LEVER or _hypot(cosine, sine) < MIN_LEVER * MIN_LEVER:
        return 0.0
    best = _atan2(-sine, cosine)  # in [-pi, pi]: nearer zero than best +- 2 pi
    if lower <= best <= upper:
        return best
    other = best - TWO_PI if best > 0 else best + TWO_PI
    if lower <= other <= upper:
        return other
    return lower if _cos(lower - best) >= _cos(upper - best) else upper


def moved_by(offset: Vector, velocity: Vector, bent: Vector | None, by: float) -> float:
    """f_Obj [m] after moving one joint by ``by`` [rad, or m when ``bent`` is None]."""
    return slid(offset, velocity, by) if bent is None else turned(offset, velocity, bent, by)
