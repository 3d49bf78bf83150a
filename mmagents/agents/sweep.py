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
TWO_PI = 2.0 * math.pi
#: A move to the minimum must lower f_Obj by this fraction at least: near a stationary point
#: the DKM's rounding alone would otherwise offer gains of a few 1e-16, round after round.
MIN_GAIN = 1e-12


def rotate(rows: Sequence[Vector], vector: Vector) -> tuple[float, float, float]:
    """``vector`` turned by the rotation matrix given by its ``rows``."""
    x, y, z = vector
    return tuple(row[0] * x + row[1] * y + row[2] * z for row in rows)  # type: ignore[return-value]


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
    along = (
        direction[0] * (target[0] - effector[0])
        + direction[1] * (target[1] - effector[1])
        + direction[2] * (target[2] - effector[2])
    )
    return min(max(along, lower), upper)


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
    ax, ay, az = axis
    lx, ly, lz = effector[0] - origin[0], effector[1] - origin[1], effector[2] - origin[2]
    mx, my, mz = target[0] - origin[0], target[1] - origin[1], target[2] - origin[2]
    along = ax * lx + ay * ly + az * lz
    # Of the lever and the aim projected on the plane normal to the axis: the dot product,
    # the cross product's component along the axis, and the lever's squared length.
    cosine = lx * mx + ly * my + lz * mz - along * (ax * mx + ay * my + az * mz)
    sine = ax * (ly * mz - lz * my) + ay * (lz * mx - lx * mz) + az * (lx * my - ly * mx)
    lever = lx * lx + ly * ly + lz * lz - along * along
    if lever < MIN_LEVER * MIN_LEVER or math.hypot(cosine, sine) < MIN_LEVER * MIN_LEVER:
        return 0.0
    best = math.atan2(sine, cosine)  # in [-pi, pi]: nearer zero than best +- 2 pi
    if lower <= best <= upper:
        return best
    other = best - TWO_PI if best > 0 else best + TWO_PI
    if lower <= other <= upper:
        return other
    return lower if math.cos(lower - best) >= math.cos(upper - best) else upper
