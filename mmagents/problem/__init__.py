"""The problem a solve is given, as one validated value: :class:`SolveSpec`.

A pose target's orientation is an :class:`Orientation` (:mod:`mmagents.problem.pose`).
"""

from mmagents.problem.pose import Orientation
from mmagents.problem.spec import PoseTarget, SolveOptions, SolveSpec

__all__ = ["Orientation", "PoseTarget", "SolveOptions", "SolveSpec"]
