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

For a pose target the agents minimise the pose cost ``sqrt(|e|^2 + rho^2 (3 - tr M))``
[m] (:mod:`mmagents.robot.rotations`). Along a turn its orientation term is
``now + (1 - cos d) along - sin d across`` (a :data:`Twist`), and the squared offset
``|e|^2 + 2 S sin d + 2 C (1 - cos d)``: their sum has the form A + B cos d + C' sin d,
least at one ``atan2`` (:func:`turn_to_pose`). Along a slide the orientation does not
change, and the nearest point is the position's own (:func:`slide_to`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Vector = Sequence[float]

_sin, _hypot, _atan2, _cos, _sqrt = math.sin, math.hypot, math.atan2, math.cos, math.sqrt

#: A turn's orientation terms (now, along, across) [m^2], rho^2 included
#: (:meth:`~mmagents.robot.rotations.Alignment.about`); for a slide only ``now`` counts.
Twist = tuple[float, float, float]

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
    if lower <= best <= upper:  # (written out, not _within: this runs every round)
        return best
    other = best - TWO_PI if best > 0 else best + TWO_PI
    if lower <= other <= upper:
        return other
    return lower if _cos(lower - best) >= _cos(upper - best) else upper


def _within(best: float, lower: float, upper: float) -> float:
    """The turn ``best`` [rad] in [-pi, pi] moved into [lower, upper] (the nearest way)."""
    if lower <= best <= upper:  # nearer zero than best +- 2 pi
        return best
    other = best - TWO_PI if best > 0 else best + TWO_PI
    if lower <= other <= upper:
        return other
    return lower if _cos(lower - best) >= _cos(upper - best) else upper


def turned_pose(
    offset: Vector, velocity: Vector, bent: Vector, twist: Twist, angle: float
) -> float:
    """The pose cost [m] after a turn by ``angle`` [rad] (:func:`turned`, and the twist)."""
    s = _sin(angle)
    half = _sin(0.5 * angle)
    c = 2.0 * half * half
    x = offset[0] + s * velocity[0] + c * bent[0]
    y = offset[1] + s * velocity[1] + c * bent[1]
    z = offset[2] + s * velocity[2] + c * bent[2]
    now, along, across = twist
    return _sqrt(max(0.0, x * x + y * y + z * z + now + c * along - s * across))


def slid_pose(offset: Vector, direction: Vector, now: float, length: float) -> float:
    """The pose cost [m] after a slide of ``length`` [m]: the orientation term stays ``now``."""
    x = offset[0] + length * direction[0]
    y = offset[1] + length * direction[1]
    z = offset[2] + length * direction[2]
    return _sqrt(x * x + y * y + z * z + now)


def turn_to_pose(
    offset: Vector, velocity: Vector, bent: Vector, twist: Twist, lower: float, upper: float
) -> float:
    """The turn [rad] of least pose cost within [lower, upper] (:func:`turn_to`'s twin).

    The squared cost after a turn d is ``K + sigma sin d + kappa (1 - cos d)`` with
    ``sigma = 2 e.v - across`` and ``kappa = 2 (e.(a x v) + |v|^2) + along``, least at
    ``d = atan2(-sigma, kappa)``. Returns 0 when the turn moves neither the effector nor
    its orientation.
    """
    e0, e1, e2 = offset
    v0, v1, v2 = velocity
    lever = v0 * v0 + v1 * v1 + v2 * v2
    sigma = 2.0 * (e0 * v0 + e1 * v1 + e2 * v2) - twist[2]
    kappa = 2.0 * (e0 * bent[0] + e1 * bent[1] + e2 * bent[2] + lever) + twist[1]
    if _hypot(sigma, kappa) < MIN_LEVER * MIN_LEVER:
        return 0.0
    return _within(_atan2(-sigma, kappa), lower, upper)


def moved_by(
    offset: Vector, velocity: Vector, bent: Vector | None, by: float, twist: Twist | None = None
) -> float:
    """f_Obj [m] after moving one joint by ``by`` [rad, or m when ``bent`` is None].

    With a ``twist`` (a pose target), the pose cost.
    """
    if twist is None:
        return slid(offset, velocity, by) if bent is None else turned(offset, velocity, bent, by)
    if bent is None:
        return slid_pose(offset, velocity, twist[0], by)
    return turned_pose(offset, velocity, bent, twist, by)


def moved_to(
    offset: Vector,
    velocity: Vector,
    bent: Vector | None,
    twist: Twist | None,
    lower: float,
    upper: float,
) -> float:
    """The move [rad, or m when ``bent`` is None] of least f_Obj (or pose cost) in limits."""
    if bent is None:
        return slide_to(offset, velocity, lower, upper)  # a slide keeps the orientation
    if twist is None:
        return turn_to(offset, velocity, bent, lower, upper)
    return turn_to_pose(offset, velocity, bent, twist, lower, upper)
