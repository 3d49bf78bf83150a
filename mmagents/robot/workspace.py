"""The heights the end-effector can reach: the Supervisory agent's reachability check.

The paper's supervisor accepts a target only if z_T lies in [z_min, z_max], the reachable
heights of the robot's workspace. On a flat floor the planar base does not change heights,
so the range depends on the arm joints and their limits alone. It is found from the model:
seeded random configurations within limits, then a coordinate search from the best of them
with steps halving down to 1e-9 rad (or m), at most 20,000 evaluations a start; the start
configuration the supervisor is given also counts. The result is an inner estimate of the
true range, found to within rounding at the extremes the search reaches (a step of 1e-9
rad misses a smooth extreme by about 1e-18 m); the supervisor refuses only targets more
than epsilon outside it.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from mmagents.robot.kinematics import Kinematics, set_joint
from mmagents.robot.robot import Robot

SAMPLES = 1024
STARTS = 3
MAX_EVALUATIONS = 20_000
#: The coordinate search's last step [rad or m].
MIN_STEP = 1e-9
_CACHE: weakref.WeakKeyDictionary[Robot, tuple[float, float]] = weakref.WeakKeyDictionary()


def z_range(robot: Robot) -> tuple[float, float]:
    """The lowest and highest end-effector heights (z_min, z_max) [m] within joint limits."""
    if robot not in _CACHE:
        _CACHE[robot] = (_extreme(robot, -1.0), _extreme(robot, +1.0))
    return _CACHE[robot]


def _bounds(robot: Robot) -> list[tuple[int, bool, float, float]]:
    bounds = []
    for joint in robot.chain_joints:
        lower, upper = (
            (-math.pi, math.pi) if joint.kind == "continuous" else (joint.lower, joint.upper)
        )
        bounds.append((joint.idx_q, joint.kind == "continuous", lower, upper))
    return bounds


def _extreme(robot: Robot, sign: float) -> float:
    """The extreme effector height [m]: the lowest for sign -1, the highest for sign +1."""
    kinematics = Kinematics(robot)
    bounds = _bounds(robot)
    neutral = kinematics.q(robot.neutral_state())
    if not bounds:
        return float(kinematics.effector(neutral)[2])
    rng = np.random.default_rng(20140901)

    def height(values: list[float]) -> float:
        q = neutral.copy()
        for (idx_q, continuous, _, _), value in zip(bounds, values, strict=True):
            set_joint(q, idx_q, continuous, value)
        return sign * float(kinematics.effector(q)[2])

    samples = [[float(rng.uniform(lo, hi)) for (_, _, lo, hi) in bounds] for _ in range(SAMPLES)]
    samples.append([min(max(0.0, lo), hi) for (_, _, lo, hi) in bounds])
    ranked = sorted(samples, key=height, reverse=True)[:STARTS]
    return sign * max(_climb(kinematics, neutral, bounds, start, sign) for start in ranked)


def _climb(
    kinematics: Kinematics,
    neutral: np.ndarray,
    bounds: list[tuple[int, bool, float, float]],
    values: list[float],
    sign: float,
) -> float:
    """Coordinate search on sign * z from ``values``, with steps halving to ``MIN_STEP``."""
    q = neutral.copy()
    values = list(values)
    for (idx_q, continuous, _, _), value in zip(bounds, values, strict=True):
        set_joint(q, idx_q, continuous, value)
    current = sign * float(kinematics.effector(q)[2])
    step = 0.5
    budget = MAX_EVALUATIONS
    while step > MIN_STEP and budget > 0:
        improved = False
        for i, (idx_q, continuous, lower, upper) in enumerate(bounds):
            for candidate in (values[i] + step, values[i] - step):
                candidate = min(max(candidate, lower), upper)
                set_joint(q, idx_q, continuous, candidate)
                height = sign * float(kinematics.effector(q)[2])
                budget -= 1
                if height > current:
                    values[i], current, improved = candidate, height, True
                    break
                set_joint(q, idx_q, continuous, values[i])
        if not improved:
            step /= 2
    return current
