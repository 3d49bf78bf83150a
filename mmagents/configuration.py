"""Writing a state's values into Pinocchio's configuration vector q, in place."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def set_base(q: NDArray[np.float64], idx_q: int, base: tuple[float, float, float]) -> None:
    """Write a base (x [m], y [m], theta [rad]) into a planar joint's four coordinates of q."""
    x, y, theta = base
    q[idx_q] = x
    q[idx_q + 1] = y
    q[idx_q + 2] = math.cos(theta)
    q[idx_q + 3] = math.sin(theta)


def set_joint(q: NDArray[np.float64], idx_q: int, continuous: bool, value: float) -> None:
    """Write one joint value [rad or m] into q (cos and sin for a continuous joint)."""
    if continuous:
        q[idx_q] = math.cos(value)
        q[idx_q + 1] = math.sin(value)
    else:
        q[idx_q] = value
