"""Where along its own axis an agent's move brings the effector nearest to the target.

Moving one joint (or the base) sweeps the effector along a simple curve: a circle about the
joint's axis for a revolute joint or a base turn, a straight line for a prismatic joint or
a base translation. The point of that curve nearest to the target has a closed form, so an
agent can size its footstep exactly from one evaluation of its own DKM. Pure-Python floats:
these run once per agent per round, where NumPy's per-call overhead would dominate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Vector = Sequence[float]

#: Below this lever arm [m] the effector barely moves with the joint: no turn is proposed.
MIN_LEVER = 1e-9


def _dot(a: Vector, b: Vector) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def rotate(rows: Sequence[Vector], vector: Vector) -> tuple[float, float, float]:
    """``vector`` turned by the rotation matrix given by its ``rows``."""
    return _dot(rows[0], vector), _dot(rows[1], vector), _dot(rows[2], vector)


def slide_to(
    direction: Vector, effector: Vector, target: Vector, lower: float, upper: float
) -> float:
    """The offset along the unit ``direction`` that brings ``effector`` nearest ``target``.

    Args:
        direction: unit vector the effector moves along, per unit of the coordinate.
        effector: the effector's position now [m].
        target: the target [m].
        lower: the smallest allowed offset (<= 0) [m].
        upper: the largest allowed offset (>= 0) [m].
    """
    gap = (target[0] - effector[0], target[1] - effector[1], target[2] - effector[2])
    return min(max(_dot(direction, gap), lower), upper)


def turn_to(
    axis: Vector, origin: Vector, effector: Vector, target: Vector, lower: float, upper: float
) -> float:
    """The rotation [rad] about ``axis`` through ``origin`` that brings ``effector`` nearest.

    The effector sweeps a circle about the axis; the squared distance to the target is
    ``A - B cos(angle - best)``, where ``best`` is the signed angle from the effector's lever
    to the target's, both projected on the plane normal to the axis. Within [``lower``,
    ``upper``] the answer is the turn ``best + 2 k pi`` nearest zero, or, when none lies
    there, the bound nearer ``best`` on the circle. Returns 0 when the effector or the
    target lies on the axis, where no turn helps.

    Args:
        axis: unit vector of the rotation axis (right-handed: positive turns counter-clockwise
            seen from its tip).
        origin: any point of the axis [m].
        effector: the effector's position now [m].
        target: the target [m].
        lower: the smallest allowed turn (<= 0) [rad].
        upper: the largest allowed turn (>= 0) [rad].
    """
    lever = (effector[0] - origin[0], effector[1] - origin[1], effector[2] - origin[2])
    aim = (target[0] - origin[0], target[1] - origin[1], target[2] - origin[2])
    along_lever, along_aim = _dot(axis, lever), _dot(axis, aim)
    r = (
        lever[0] - along_lever * axis[0],
        lever[1] - along_lever * axis[1],
        lever[2] - along_lever * axis[2],
    )
    s = (aim[0] - along_aim * axis[0], aim[1] - along_aim * axis[1], aim[2] - along_aim * axis[2])
    cosine = _dot(r, s)
    cross = (r[1] * s[2] - r[2] * s[1], r[2] * s[0] - r[0] * s[2], r[0] * s[1] - r[1] * s[0])
    sine = _dot(axis, cross)
    if math.hypot(*r) < MIN_LEVER or math.hypot(cosine, sine) < MIN_LEVER * MIN_LEVER:
        return 0.0
    best = math.atan2(sine, cosine)  # in [-pi, pi]
    turns = [t for t in (best - 2 * math.pi, best, best + 2 * math.pi) if lower <= t <= upper]
    if turns:
        return min(turns, key=abs)
    return lower if math.cos(lower - best) >= math.cos(upper - best) else upper
