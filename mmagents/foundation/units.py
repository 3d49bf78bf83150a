"""The one place where the paper's units meet Pinocchio's.

The paper and the CLI speak millimetres and degrees; Pinocchio and everything inside
mmagents speak metres and radians. Every conversion goes through here, and so does every
label of a value with its unit at the edges (JSON, traces).
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from mmagents.foundation.errors import InvalidInput

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

MM_PER_M = 1000.0
#: x * MM_PER_M, as a C function (``length_from_si`` over many values).
_MM_PER_M_TIMES = MM_PER_M.__rmul__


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


def lengths_from_si(values_m: Iterable[float]) -> list[float]:
    """Lengths [m] in millimetres, each as :func:`length_from_si` makes it (in C: many)."""
    return list(map(_MM_PER_M_TIMES, values_m))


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


def rad_to_deg(value_rad: float) -> float:
    """Radians to degrees."""
    return math.degrees(value_rad)


def rads_to_deg(values_rad: Iterable[float]) -> list[float]:
    """Angles [rad] in degrees, each as :func:`rad_to_deg` makes it (in C: many)."""
    return list(map(math.degrees, values_rad))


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


# --- the bounds of every length and angle given ------------------------------------------

#: The largest magnitude of any length given [mm]: a coordinate, a size, a margin, a step
#: (1,000 km: past it, no robot's numbers mean anything, and squares of them overflow).
MAX_LENGTH_MM = 1e9
#: The largest magnitude of any angle given [deg] (a million degrees, 2,778 turns).
MAX_ANGLE_DEG = 1e6

#: The bound of each unit, as the unit is written: lengths, angles, a length per angle.
LIMITS = {
    "[mm]": MAX_LENGTH_MM,
    "[m]": MAX_LENGTH_MM / MM_PER_M,
    "[deg]": MAX_ANGLE_DEG,
    "[rad]": math.radians(MAX_ANGLE_DEG),
    "[mm/rad]": MAX_LENGTH_MM,
    "[m/rad]": MAX_LENGTH_MM / MM_PER_M,
}


@functools.cache
def limit_of(unit: str) -> float:
    """The largest magnitude accepted in ``unit`` (``"[mm]"``, ``"[deg]"``...); inf for others."""
    return LIMITS.get(unit.split(",")[0].strip(), math.inf)


def real(value: object) -> float | None:
    """``value`` as a float if it is a real number (Python's or NumPy's, not a bool), else None."""
    if type(value) is float:  # the common case, before the ABC's slower check
        return value
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        return None
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):  # a huge Fraction, an int past 1e308
        return None


def bounded(
    what: str,
    value: object,
    unit: str,
    *,
    minimum: float | None = None,
    strictly: bool = False,
    field: str | None = None,
) -> float:
    """``value`` as a float if it is a finite real number within the bound of its ``unit``.

    Args:
        what: the field, as errors name it.
        value: the value given.
        unit: its unit as written (``"[mm]"``); its bound is :func:`limit_of` it.
        minimum: the least value accepted (None: -bound).
        strictly: ``minimum`` itself is refused.
        field: the field's path, if not ``what``.

    Raises:
        InvalidInput: naming ``what``, the range and the unit.
    """
    limit = limit_of(unit)
    number = real(value)
    low = -limit if minimum is None else minimum
    if number is None or not math.isfinite(number) or number < low or (strictly and number == low):
        raise InvalidInput(what, value, _range(low, math.inf, strictly, unit), field)
    if abs(number) > limit:
        raise InvalidInput(what, value, _range(low, limit, strictly, unit), field)
    return number


def _range(low: float, limit: float, strictly: bool, unit: str) -> str:
    """A range in words: ``a finite number > 0 [mm]``, ``... and <= 1e+09 [mm]`` past it."""
    if math.isinf(low) and math.isinf(limit):
        return f"a finite number {unit}".rstrip()
    if math.isinf(low) or low == -limit:
        return f"a number within +-{limit:g} {unit}".rstrip()
    above = f"a finite number {'>' if strictly else '>='} {low:g}"
    if math.isinf(limit):
        return f"{above} {unit}".rstrip()
    return f"{above} and <= {limit:g} {unit}".rstrip()


#: The unit of each coordinate of the vectors :func:`check_bounds` knows.
VECTOR_UNITS = {
    "target": ("[mm]", "[mm]", "[mm]"),
    "base": ("[mm]", "[mm]", "[deg]"),
}
_VECTOR_WORDS = {
    "target": f"coordinates within +-{MAX_LENGTH_MM:g} mm",
    "base": f"x and y within +-{MAX_LENGTH_MM:g} mm, theta within +-{MAX_ANGLE_DEG:g} deg",
    "configuration": f"joint values within +-{MAX_ANGLE_DEG:g} (deg, or mm if prismatic)",
}


def check_bounds(what: str, vector: NDArray[np.float64]) -> None:
    """Refuse a ``target``, ``base`` or ``configuration`` past the bounds of its units.

    Other vectors pass unchecked.

    Raises:
        InvalidInput: naming ``what`` and each coordinate's bound.
    """
    if what == "configuration":
        limits = np.full(vector.shape, MAX_ANGLE_DEG)
    elif what in VECTOR_UNITS and vector.shape == (3,):
        limits = np.array([limit_of(u) for u in VECTOR_UNITS[what]])
    else:
        return
    if np.any(np.abs(vector) > limits):
        raise InvalidInput(what, vector.tolist(), _VECTOR_WORDS[what])
