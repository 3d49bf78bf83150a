"""Rotations as nine floats: how far the effector's is from a target's, for the agents.

Pure-Python floats, as in :mod:`mmagents.agents.sweep`: these run once a round, where
NumPy's per-call overhead would dominate. A rotation is its matrix row by row.

With ``M = R R_target^T`` (the rotation still to undo, in world axes) and ``rho`` the pose
weight [m per rad], the orientation term of the agents' pose cost is
``rho^2 (3 - tr M) = rho^2 4 sin^2(angle / 2)``, about ``(rho angle)^2`` for small angles.
A turn by d about a world axis a makes it

    rho^2 [(3 - tr M) + (1 - cos d)(tr M - a.M a) - sin d (a . w)]

with ``w = (M12 - M21, M20 - M02, M01 - M10)``: :class:`Alignment` holds the round's
``rho^2``, ``tr M``, ``w`` and M, from which each agent takes its own axis's terms.

A tool free to turn about an axis ``e`` of its own frame aims that axis alone: with
``u = R e`` and ``v = R_target e`` (world axes), its term is ``rho^2 2 (1 - u.v)``
(``rho^2 4 sin^2(angle / 2)`` again, the angle now between u and v). A turn by d about a
world axis a rotates u, and the term becomes
``rho^2 [2 (1 - u.v) + (1 - cos d) 2 (u.v - (a.u)(a.v)) - sin d a.(2 u x v)]``: the
formula above, word for word, with ``M = 2 u v^T + I``, ``tr M`` read as ``2 u.v + 1`` and
``w = 2 u x v`` (the skew part of that M). So :func:`align` builds that Alignment, and the
agents' closed forms serve both targets unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

#: A rotation matrix, row by row (9 floats).
Matrix9 = tuple[float, float, float, float, float, float, float, float, float]

#: The axes of the effector's frame a tool may be free to turn about, by name.
FREE_AXES = ("x", "y", "z")


class Aim(NamedTuple):
    """The orientation half of a pose target, as the agents are given it (the CFP's).

    Attributes:
        rotation: the target rotation R_target in the world frame, row by row.
        weight: rho, the pose cost's metres per radian of orientation error [m/rad].
        free: the axis of the effector's frame ("x", "y" or "z") the tool is free to turn
            about, only its direction aimed; None aims the whole rotation.
    """

    rotation: Matrix9
    weight: float
    free: str | None = None


class Alignment(NamedTuple):
    """The round's orientation error, as every agent's closed form needs it.

    Attributes:
        weight2: rho^2 [m^2/rad^2].
        trace: tr M, M = R R_target^T.
        skew: w = (M12 - M21, M20 - M02, M01 - M10) (= 2 sin(angle) times M's axis).
        m: M, row by row.
    """

    weight2: float
    trace: float
    skew: tuple[float, float, float]
    m: Matrix9

    @property
    def term(self) -> float:
        """The orientation term of the pose cost now, rho^2 (3 - tr M) [m^2] (>= 0)."""
        return max(0.0, self.weight2 * (3.0 - self.trace))

    @property
    def angle(self) -> float:
        """The geodesic angle [rad] between the effector and the target, in [0, pi]."""
        w0, w1, w2 = self.skew
        return math.atan2(math.hypot(w0, w1, w2), self.trace - 1.0)

    def about(self, axis: Sequence[float]) -> tuple[float, float, float]:
        """A turn about ``axis``'s terms (now, along, across) [m^2], rho^2 included.

        The orientation term after a turn d is ``now + (1 - cos d) along - sin d across``.
        """
        a0, a1, a2 = axis
        m, k = self.m, self.weight2
        ama = (
            a0 * (m[0] * a0 + m[1] * a1 + m[2] * a2)
            + a1 * (m[3] * a0 + m[4] * a1 + m[5] * a2)
            + a2 * (m[6] * a0 + m[7] * a1 + m[8] * a2)
        )
        w = self.skew
        return (
            self.term,
            k * (self.trace - ama),
            k * (a0 * w[0] + a1 * w[1] + a2 * w[2]),
        )


def align(rotation: Sequence[float], aim: Aim) -> Alignment:
    """The :class:`Alignment` of an effector rotation (row by row) with ``aim``."""
    if aim.free is not None:
        return _align_axis(rotation, aim)
    m = misalignment(rotation, aim.rotation)
    skew = (m[5] - m[7], m[6] - m[2], m[1] - m[3])
    return Alignment(aim.weight * aim.weight, m[0] + m[4] + m[8], skew, m)


def _align_axis(rotation: Sequence[float], aim: Aim) -> Alignment:
    """The Alignment of a tool free about ``aim.free``: its axis u = R e aimed at v = R_t e.

    ``M = 2 u v^T + I``, ``tr M`` taken as ``2 u.v + 1`` and ``w = 2 u x v`` (see the
    module's docstring), so the term, the angle and each axis's terms are the axis's own.
    """
    k = FREE_AXES.index(aim.free or "")
    r, t = rotation, aim.rotation
    u = (r[k], r[3 + k], r[6 + k])  # R's column k: the tool's axis in world axes
    v = (t[k], t[3 + k], t[6 + k])
    dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    m = (
        2.0 * u[0] * v[0] + 1.0,
        2.0 * u[0] * v[1],
        2.0 * u[0] * v[2],
        2.0 * u[1] * v[0],
        2.0 * u[1] * v[1] + 1.0,
        2.0 * u[1] * v[2],
        2.0 * u[2] * v[0],
        2.0 * u[2] * v[1],
        2.0 * u[2] * v[2] + 1.0,
    )
    skew = (m[5] - m[7], m[6] - m[2], m[1] - m[3])
    return Alignment(aim.weight * aim.weight, 2.0 * dot + 1.0, skew, m)


def rpy_deg(rotation: object) -> tuple[float, float, float]:
    """Roll, pitch, yaw [deg] of a rotation matrix (3x3), as ``pinocchio.rpy.matrixToRpy``."""
    matrix = np.asarray(rotation, dtype=float).reshape(3, 3)
    r, p, y = pin.rpy.matrixToRpy(matrix).tolist()
    return (math.degrees(r), math.degrees(p), math.degrees(y))  # np.degrees' numbers


def angle_between(target: Sequence[float], rotation: Sequence[float]) -> float:
    """The geodesic angle [rad] between two rotations (row by row), in [0, pi].

    ``atan2(|w|, tr M - 1)``: exact near 0 and near pi, where ``acos`` of the trace is not.
    """
    return align(rotation, Aim(tuple(target), 1.0)).angle  # type: ignore[arg-type]


def misalignment(rotation: Sequence[float], target: Sequence[float]) -> Matrix9:
    """``M = R R_target^T``, row by row."""
    r, t = rotation, target
    return (
        r[0] * t[0] + r[1] * t[1] + r[2] * t[2],
        r[0] * t[3] + r[1] * t[4] + r[2] * t[5],
        r[0] * t[6] + r[1] * t[7] + r[2] * t[8],
        r[3] * t[0] + r[4] * t[1] + r[5] * t[2],
        r[3] * t[3] + r[4] * t[4] + r[5] * t[5],
        r[3] * t[6] + r[4] * t[7] + r[5] * t[8],
        r[6] * t[0] + r[7] * t[1] + r[8] * t[2],
        r[6] * t[3] + r[7] * t[4] + r[8] * t[5],
        r[6] * t[6] + r[7] * t[7] + r[8] * t[8],
    )


__all__ = [
    "FREE_AXES",
    "Aim",
    "Alignment",
    "Matrix9",
    "align",
    "angle_between",
    "misalignment",
    "rpy_deg",
]
