"""The one place where the paper's units meet Pinocchio's.

The paper and the CLI speak millimetres and degrees; Pinocchio and everything inside
mmagents speak metres and radians. Every conversion goes through here, and so does every
label of a value with its unit at the edges (JSON, traces).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

MM_PER_M = 1000.0


def mm_to_m(value_mm: ArrayLike) -> NDArray[np.float64]:
    """Millimetres to metres."""
    return np.asarray(value_mm, dtype=float) / MM_PER_M


def m_to_mm(value_m: ArrayLike) -> NDArray[np.float64]:
    """Metres to millimetres."""
    return np.asarray(value_m, dtype=float) * MM_PER_M


def length_to_si(value_mm: float) -> float:
    """A length [mm] in metres."""
    return value_mm / MM_PER_M


def length_from_si(value_m: float) -> float:
    """A length [m] in millimetres."""
    return value_m * MM_PER_M


def point_to_si(point_mm: Sequence[float]) -> tuple[float, float, float]:
    """A point (x, y, z) [mm] to metres, as plain floats."""
    x, y, z = point_mm
    return (x / MM_PER_M, y / MM_PER_M, z / MM_PER_M)


def point_from_si(point_m: Sequence[float]) -> tuple[float, float, float]:
    """A point (x, y, z) [m] to millimetres, as plain floats."""
    x, y, z = point_m
    return (x * MM_PER_M, y * MM_PER_M, z * MM_PER_M)


def deg_to_rad(value_deg: float) -> float:
    """Degrees to radians."""
    return math.radians(value_deg)


def joint_to_si(kind: str, value: float) -> float:
    """A joint value in paper units ([deg] or [mm] by kind) to SI ([rad] or [m])."""
    return value / MM_PER_M if kind == "prismatic" else math.radians(value)


def joint_from_si(kind: str, value: float) -> float:
    """A joint value in SI ([rad] or [m]) to paper units ([deg] or [mm] by kind)."""
    return value * MM_PER_M if kind == "prismatic" else math.degrees(value)


def base_to_si(base: ArrayLike) -> NDArray[np.float64]:
    """Base situation (x [mm], y [mm], theta [deg]) to (x [m], y [m], theta [rad])."""
    x, y, theta = np.asarray(base, dtype=float)
    return np.array([x / MM_PER_M, y / MM_PER_M, math.radians(theta)])


def base_from_si(base: ArrayLike) -> NDArray[np.float64]:
    """Base situation (x [m], y [m], theta [rad]) to (x [mm], y [mm], theta [deg])."""
    x, y, theta = np.asarray(base, dtype=float)
    return np.array([x * MM_PER_M, y * MM_PER_M, math.degrees(theta)])


def labelled_base(base: Sequence[float] | None) -> dict[str, float] | None:
    """A base (x [m], y [m], theta [rad]) as ``{"x_mm", "y_mm", "theta_deg"}``, or None."""
    if base is None:
        return None
    x, y, theta = (float(v) for v in base_from_si(base))
    return {"x_mm": x, "y_mm": y, "theta_deg": theta}


def labelled_joints(
    names: Sequence[str], units: Sequence[str], values: Sequence[float]
) -> list[dict[str, Any]]:
    """Joint values at the edges: ``[{"joint", "value", "unit"}]``, value in its unit."""
    return [
        {"joint": name, "value": float(value), "unit": unit}
        for name, unit, value in zip(names, units, values, strict=True)
    ]
