"""The counts the paper prints in its Tables 3, 4 and 5, row by row, tasks 1 to 5.

Rows are keyed by the paper's row label. The paper's own sub-totals are not repeated: they
are the row sums, except where the paper's arithmetic slips (Table 4, row "5, 1, x" prints
5 for 2+1+2+0+1; Table 5, row "x, 10, 5" prints "-" for task 1 and a sub-total of 1), which
the report points out. None stands for the printed "-".
"""

from __future__ import annotations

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
