"""The problem a solve is given, as one validated value: :class:`SolveSpec`."""

from mmagents.problem.spec import SolveSpec

__all__ = ["SolveSpec"]
