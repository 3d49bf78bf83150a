"""What a solve's attempts add up to: the first attempt and its restarts, and the best one."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from mmagents.agents.supervisor import Outcome
from mmagents.foundation.units import length_from_si, rad_to_deg
from mmagents.problem.solution import AgentFailure, PoseResult, Status, made_at_once
from mmagents.robot.joints import State

if TYPE_CHECKING:
    from mmagents.agents.protocol import Message
    from mmagents.agents.runtime import Runtime
    from mmagents.problem.spec import SolveSpec


class Attempts:
    """What a solve's attempts (the first and its restarts) add up to."""

    def __init__(self, progress: Callable[[int, float], None] | None) -> None:
        self.iterations = self.rounds = self.restarts = 0
        self.best: Outcome | None = None
        self.best_start: State | None = None
        #: With a scene, the best attempt's least clearance over its path [m].
        self.best_clearance: float | None = None
        self.trace: list[Message] = []
        #: Messages sent, by performative, over the attempts.
        self.counts: dict[str, int] = {}
        self.dropped: list[dict[str, str]] = []
        self.failures: list[AgentFailure] = []
        self._progress = progress
        self.on_move = None if progress is None else self._moved

    def _moved(self, moves: int, f_obj: float) -> None:
        assert self._progress is not None
        self._progress(self.iterations + moves, length_from_si(f_obj))

    def add(
        self, outcome: Outcome, start: State, runtime: Runtime, clearance: float | None = None
    ) -> None:
        """Count one attempt from ``start``, and keep it if it is the best so far.

        ``clearance``: with a scene, the attempt's least clearance over its path [m].
        """
        record = runtime.report()
        self.trace.extend(record.trace)
        counts = self.counts
        if not counts:
            counts.update(record.counts)  # the first attempt's, as they are
        else:
            for performative, sent in record.counts.items():
                counts[performative] = counts.get(performative, 0) + sent
        self.dropped.extend(record.dropped)
        self.failures.extend(outcome.failures)
        self.iterations += len(outcome.trajectory)  # a state a step
        self.rounds += outcome.rounds
        if self.best is None or _better(outcome, self.best):
            self.best, self.best_start, self.best_clearance = outcome, start, clearance


def _better(outcome: Outcome, best: Outcome) -> bool:
    """Whether ``outcome`` beats ``best``: reached where it is not, else a lower f_Obj."""
    reached, was = outcome.status is Status.REACHED, best.status is Status.REACHED
    return reached > was or (reached == was and outcome.f_obj < best.f_obj)


def pose_result(
    spec: SolveSpec, first: float | None, last: float | None, rpy: tuple[float, float, float]
) -> PoseResult:
    """A pose target's Solution part: the orientations and their errors.

    ``first``, ``last``: the orientation error at the best attempt's start and end [deg];
    ``rpy``: the effector's roll, pitch, yaw at its end [deg] (``rotations.rpy_deg``).
    """
    pose = spec.pose
    assert pose is not None and pose.weight is not None
    assert first is not None and last is not None
    fields = {
        "target": pose.orientation,
        "orientation_error_init_deg": first,
        "orientation_error_deg": last,
        "effector_rpy_deg": rpy,
        "epsilon_rot_deg": rad_to_deg(pose.epsilon_rot),
        "weight_mm_per_rad": length_from_si(pose.weight),
        "free_axis": pose.free_axis,
    }
    return made_at_once(PoseResult, fields)  # set at once: PoseResult(**fields)


__all__ = ["Attempts", "pose_result"]
