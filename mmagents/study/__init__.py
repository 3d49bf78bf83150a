"""The paper's footstep study (its §3.1-3.2), runnable locally or on a Dask cluster."""

from mmagents.study.grid import Cell, RobotSpec, StudyConfig, TaskSpec, load_config
from mmagents.study.outputs import StudyOutputs, write_outputs
from mmagents.study.ranking import (
    ClassTable,
    Selection,
    best_counts,
    class_table,
    five_best,
    select,
)
from mmagents.study.report import build_tables, report
from mmagents.study.runner import CellResult, read_results, run_study, write_results

__all__ = [
    "Cell",
    "CellResult",
    "ClassTable",
    "RobotSpec",
    "Selection",
    "StudyConfig",
    "StudyOutputs",
    "TaskSpec",
    "best_counts",
    "build_tables",
    "class_table",
    "five_best",
    "load_config",
    "read_results",
    "report",
    "run_study",
    "select",
    "write_outputs",
    "write_results",
]
