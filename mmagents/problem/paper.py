"""The paper's data, in one place: its tasks, footsteps, breakdowns and published tables.

Messous, Hentout and Bouzouia (ICINCO 2014): the five validation tasks (Table 2), the
chosen footsteps {1, 5, 1} (§3.2.4), the three breakdown cases (§3.2), the counts of
Tables 3-5 and the iterations of Table 6.

The counts of Tables 3-5 are keyed by the paper's row label, tasks 1 to 5. The paper's own
sub-totals are not repeated: they are the row sums, except where the paper's arithmetic
slips (Table 4, row "5, 1, x" prints 5 for 2+1+2+0+1; Table 5, row "x, 10, 5" prints "-"
for task 1 and a sub-total of 1), which the study's report points out. None stands for the
printed "-".
"""

from __future__ import annotations

from dataclasses import dataclass

from mmagents.foundation.errors import InvalidInput

#: The paper's robot, bundled under this name: RobuTER/ULM, whose tasks these are.
PAPER_ROBOT = "robuter_ulm"

#: The paper's footstep set (its §3.2): {1, 5, 10} for every footstep.
PAPER_FOOTSTEP_SET = (1.0, 5.0, 10.0)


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


#: The paper's Table 2: five tasks of RobuTER/ULM (start [deg], base [mm, deg], target [mm])
#: with the paper's f_Obj_Init [mm].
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


#: The breakdown cases the paper's study runs (the third is reported, not ranked).
PAPER_CASES = ("none", "joints_3_4", "base")

PAPER_TABLE3: dict[str, tuple[int | None, ...]] = {
    "1, 1, x": (6, 2, 2, 2, 1),
    "1, 5, x": (2, 2, 2, 2, 3),
    "1, 10, x": (2, 2, 2, 2, 2),
    "5, 1, x": (2, 1, 2, 0, 1),
    "5, 5, x": (1, 2, 2, 1, 2),
    "5, 10, x": (1, 0, 1, 1, 0),
    "10, 1, x": (0, 0, 1, 1, 0),
    "10, 5, x": (0, 0, 0, 1, 0),
    "10, 10, x": (0, 1, 0, 0, 0),
}

PAPER_TABLE4: dict[str, tuple[int | None, ...]] = {
    "1, 1, x": (6, 2, 2, 2, 2),
    "5, 1, x": (2, 1, 2, 0, 1),
    "10, 1, x": (0, 0, 1, 1, 0),
    "1, 5, x": (2, 2, 2, 2, 2),
    "5, 5, x": (1, 2, 2, 1, 2),
    "10, 5, x": (0, 0, 0, 1, 1),
    "1, 10, x": (2, 2, 2, 2, 2),
    "5, 10, x": (1, 0, 1, 1, 0),
    "10, 10, x": (0, 1, 0, 0, 0),
}

PAPER_TABLE5: dict[str, tuple[int | None, ...]] = {
    "x, 1, 1": (3, 3, 5, 3, 3),
    "x, 5, 1": (1, 4, 4, 4, 5),
    "x, 10, 1": (1, 3, 3, 3, 2),
    "x, 1, 5": (3, 0, 0, 0, 0),
    "x, 5, 5": (1, 0, 0, 0, 0),
    "x, 10, 5": (None, 0, 0, 0, 0),
    "x, 1, 10": (2, 0, 0, 0, 0),
    "x, 5, 10": (1, 0, 0, 0, 0),
    "x, 10, 10": (1, 0, 0, 0, 0),
}

#: The paper's Total column per footstep value, as printed.
PAPER_TOTALS = {
    "joint": {1.0: 34, 5.0: 17, 10.0: 4},
    "translation": {1.0: 21, 5.0: 20, 10.0: 14},
    "rotation": {1.0: 47, 5.0: 5, 10.0: 4},
}

PAPER_TABLES = {"joint": PAPER_TABLE3, "translation": PAPER_TABLE4, "rotation": PAPER_TABLE5}
