"""How the code reads: no function's body runs over 50 lines (its docstring aside).

A longer one does several things: the check names it, its file and line, so it is split
where its parts are (as ``solve-target`` and ``study`` are into their checks and their run).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The longest a function's body may be [lines], its docstring not counted.
MAX_BODY_LINES = 50


def body_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """The lines from a function's first statement after its docstring to its last."""
    body = node.body
    first = body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
        if isinstance(first.value.value, str):
            body = body[1:]
    return 0 if not body else (body[-1].end_lineno or body[-1].lineno) - body[0].lineno + 1


def long_functions(source: str, name: str) -> list[str]:
    """The functions of ``source`` whose body is longer than :data:`MAX_BODY_LINES`."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            lines = body_lines(node)
            if lines > MAX_BODY_LINES:
                found.append(f"{name}:{node.lineno} {node.name} ({lines} lines)")
    return found


def test_no_function_body_is_over_50_lines() -> None:
    found = [
        entry
        for folder in ("mmagents", "cli")
        for path in sorted((ROOT / folder).rglob("*.py"))
        for entry in long_functions(path.read_text(), str(path.relative_to(ROOT)))
    ]
    assert found == []


def test_the_count_leaves_the_docstring_out_and_counts_the_rest() -> None:
    statements = "\n".join(f"    x{i} = {i}" for i in range(MAX_BODY_LINES))
    fits = f'def f():\n    """A docstring\n\n    of four lines.\n    """\n{statements}\n'
    assert long_functions(fits, "a.py") == []
    over = fits + "    return x0\n"
    assert long_functions(over, "a.py") == ["a.py:1 f (51 lines)"]
