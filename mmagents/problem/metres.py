"""A target given in metres where millimetres were meant: the one units mistake warned of."""

from __future__ import annotations

import os
import sys
import warnings
from typing import TYPE_CHECKING

from mmagents.foundation.errors import UnitsWarning
from mmagents.foundation.units import length_from_si

if TYPE_CHECKING:
    from types import FrameType

#: A target nearer the robot's base than this fraction of its height range looks like metres.
METRES_FRACTION = 0.01


def warn_if_metres(target: tuple[float, float, float], heights: tuple[float, float]) -> None:
    """Warn when a target [m] looks as if its coordinates had been given in metres, not mm.

    That is: each coordinate is within 1 % of the robot's height range, while the same
    numbers read as metres give a height the robot reaches.
    """
    span = heights[1] - heights[0]
    x, y, z = target
    offset = max(abs(x), abs(y), abs(z))
    if not (span > 0 and offset < METRES_FRACTION * span):
        return  # not within 1 % of the range: mm as given (most targets: nothing made)
    numbers = [length_from_si(v) for v in target]  # as given [mm]
    meant_z = numbers[2]  # the height [m] if the numbers were metres
    if heights[0] <= meant_z <= heights[1]:
        given = ", ".join(f"{v:g}" for v in numbers)
        meant = ", ".join(f"{length_from_si(v):g}" for v in numbers)
        warnings.warn(
            f"the target ({given}) is in mm, within {length_from_si(offset):.3g} mm of the "
            f"origin for a robot {length_from_si(span):.0f} mm high: if it was in metres, give "
            f"({meant}) mm",
            UnitsWarning,
            stacklevel=_outside_level(),
        )


def _outside_level() -> int:
    """The stack level of the first caller outside mmagents (where a warning points)."""
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    frame: FrameType | None = sys._getframe(2)  # the caller of warn_if_metres
    level = 2
    while frame is not None and frame.f_code.co_filename.startswith(package):
        frame, level = frame.f_back, level + 1
    return level


__all__ = ["METRES_FRACTION", "warn_if_metres"]
