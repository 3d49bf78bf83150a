"""The paper's five validation tasks (its Table 2) and published results (its Table 6)."""

from __future__ import annotations

from dataclasses import dataclass

from mmagents.errors import InvalidInput


@dataclass(frozen=True)
class PaperTask:
    """One task of the paper's Table 2, in the paper's units.

    Attributes:
        number: 1 to 5.
        configuration: initial joint values q1..q6 [deg]. The paper prints seven zeros for
            tasks 1 and 2 of a six-joint arm; they are read as six.
        base: initial base situation (x [mm], y [mm], theta [deg]).
        target: target position (x, y, z) [mm].
        f_obj_init: the initial effector-to-target distance the paper prints [mm].
    """

    number: int
    configuration: tuple[float, ...]
    base: tuple[float, float, float]
    target: tuple[float, float, float]
    f_obj_init: float


PAPER_TASKS: tuple[PaperTask, ...] = (
    PaperTask(1, (0, 0, 0, 0, 0, 0), (0, 0, 0), (-330, -630, 1080), 1126.9129),
    PaperTask(2, (0, 0, 0, 0, 0, 0), (0, 0, 0), (-4260, 0, 665), 4698.9355),
    PaperTask(3, (0, 60, 0, 0, 32, 0), (0, 0, 0), (-2408, -108, 1472), 3114.8048),
    PaperTask(4, (0, 87, 0, 0, 5, 0), (0, 0, 0), (-2400, -63, 1325), 2946.8779),
    PaperTask(5, (0, 87, 0, 0, 5, 0), (0, 0, 0), (-2400, -67, 1320), 2946.8226),
)

#: The paper's Table 6: iterations per task (1..5) by footsteps and breakdown case.
PAPER_TABLE6_ITERATIONS: dict[tuple[tuple[int, int, int], str], tuple[int, ...]] = {
    ((1, 1, 1), "none"): (75, 3555, 1719, 1647, 1638),
    ((1, 1, 1), "joints_3_4"): (110, 4039, 2004, 1932, 1933),
    ((1, 5, 1), "none"): (75, 810, 395, 410, 411),
    ((1, 5, 1), "joints_3_4"): (85, 905, 444, 422, 420),
}


def paper_task(number: int) -> PaperTask:
    """The paper's task ``number`` (1 to 5).

    Raises:
        InvalidInput: there is no such task.
    """
    for task in PAPER_TASKS:
        if task.number == number:
            return task
    raise InvalidInput("task", number, "one of 1, 2, 3, 4, 5 (the paper's Table 2)")
