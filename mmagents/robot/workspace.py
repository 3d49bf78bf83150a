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

import json
import math
import os
import weakref
from pathlib import Path

import numpy as np
import pinocchio as pin

from mmagents.foundation.files import atomic_write, read_bounded
from mmagents.robot.kinematics import Kinematics, set_joint
from mmagents.robot.robot import Robot

SAMPLES = 1024
STARTS = 3
MAX_EVALUATIONS = 20_000
#: The coordinate search's last step [rad or m].
MIN_STEP = 1e-9
SEED = 20140901
#: Changes whenever the search changes, so that older cached results are not used.
SEARCH_VERSION = 1
_CACHE: weakref.WeakKeyDictionary[Robot, tuple[float, float]] = weakref.WeakKeyDictionary()


def z_range(robot: Robot) -> tuple[float, float]:
    """The lowest and highest end-effector heights (z_min, z_max) [m] within joint limits."""
    cached = _CACHE.get(robot)
    if cached is None:
        path = _cache_file(robot)
        cached = _read(path) if path is not None else None
        if cached is None:
            cached = (_extreme(robot, -1.0), _extreme(robot, +1.0))
            if path is not None:
                _write(path, cached)
        _CACHE[robot] = cached
    return cached


def cache_dir() -> Path:
    """Where results worth keeping across processes go."""
    configured = os.environ.get("MMAGENTS_CACHE_DIR")
    if configured:
        return Path(configured)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "mmagents"


def _cache_file(robot: Robot) -> Path | None:
    """The cache file for ``robot``'s heights; None for a robot without a URDF text."""
    if not robot.urdf_xml:
        return None
    key = json.dumps(
        [
            SEARCH_VERSION,
            robot.urdf_xml,
            robot.ee_frame,
            [SAMPLES, STARTS, MAX_EVALUATIONS, MIN_STEP, SEED],
            pin.__version__,
        ]
    )
    import hashlib  # here: the only user, and --help need not load it

    digest = hashlib.sha256(key.encode()).hexdigest()[:32]
    return cache_dir() / f"z_range-{digest}.json"


def _read(path: Path) -> tuple[float, float] | None:
    try:
        data = json.loads(read_bounded(path, 4096))  # two numbers: never /dev/zero
        z_min, z_max = float(data["z_min_m"]), float(data["z_max_m"])
    except (OSError, ValueError, TypeError, KeyError):
        return None
    if not (math.isfinite(z_min) and math.isfinite(z_max) and z_min <= z_max):
        return None
    return z_min, z_max


def _write(path: Path, heights: tuple[float, float]) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path) as stream:
            json.dump({"z_min_m": heights[0], "z_max_m": heights[1]}, stream)
    except OSError:
        pass  # a cache that cannot be written is no cache: the next process searches again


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
    rng = np.random.default_rng(SEED)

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
