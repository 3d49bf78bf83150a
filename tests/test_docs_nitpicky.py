"""The site's build refuses a reference to nothing: Sphinx's nitpicky mode, warnings as errors.

Cheap checks of docs/conf.py and the Makefile (no build here: ``make docs`` is the build):
nitpicky is on, the names let through are other projects' only (never one mmagents
defines), and a constant's first line "Words: more" is not read as a type.
"""

from __future__ import annotations

import ast
import re
import shlex
from pathlib import Path
from types import ModuleType
from typing import Any

from sphinx.ext.napoleon import Config
from sphinx.ext.napoleon.docstring import GoogleDocstring

from tests.conftest import load_docs_module

ROOT = Path(__file__).parents[1]


def _conf() -> ModuleType:
    return load_docs_module("conf")


def _defined_names() -> set[str]:
    """Every class, function and module-level constant mmagents defines, bare and dotted."""
    names: set[str] = set()
    for path in (ROOT / "mmagents").rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        names.add(module)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
                found = [node.name]
            elif isinstance(node, ast.Assign):
                found = [t.id for t in node.targets if isinstance(t, ast.Name)]
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                found = [node.target.id]
            else:
                continue
            names.update(found)
            names.update(f"{module}.{name}" for name in found)
    return names


def test_the_docs_build_in_nitpicky_mode() -> None:
    assert _conf().nitpicky is True


def test_make_docs_runs_sphinx_with_every_warning_an_error() -> None:
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    recipe = re.search(r"^docs:.*\n((?:\t.*\n)+)", makefile, re.M)
    assert recipe is not None
    sphinx = [shlex.split(line) for line in recipe.group(1).splitlines() if "sphinx" in line]
    assert len(sphinx) == 1
    assert "-W" in sphinx[0]


def test_only_other_projects_names_are_let_through() -> None:
    conf = _conf()
    ours = _defined_names()
    assert {"mmagents.robot.robot.Robot", "Robot", "World", "BusRuntime"} <= ours
    ignored = [target for _, target in conf.nitpick_ignore]
    assert len(ignored) == len(conf.nitpick_ignore) == 16
    assert not [t for t in ignored if t.startswith("mmagents") or t in ours]
    patterns = [re.compile(pattern) for _, pattern in conf.nitpick_ignore_regex]
    assert len(patterns) == 1
    assert not [n for n in ours for p in patterns if p.fullmatch(n)]
    assert patterns[0].fullmatch("collections.abc.Mapping")


def _napoleon(text: str, what: Any) -> list[str]:
    """The lines napoleon makes of a docstring, configured as docs/conf.py configures it."""
    config: Any = Config(napoleon_use_ivar=True)
    return GoogleDocstring(text, config, what=what, name="X").lines()


def _rendered(text: str, what: str) -> list[str]:
    """The lines autodoc gets for a docstring: napoleon's, then docs/conf.py's handler."""
    lines = _napoleon(text, what)
    _conf()._keep_first_line(None, what, "X", None, {}, lines)
    return lines


def test_a_constants_first_line_is_not_read_as_a_type() -> None:
    first = "The paper's Table 2: five tasks of RobuTER/ULM [mm]."
    assert _napoleon(first, "data")[-2:] == ["", ":type: The paper's Table 2"]
    assert _rendered(first, "data") == [first]
    assert _rendered(f"{first}\nThe second line.", "attribute") == [first, "The second line."]
    assert _rendered("What each agent drives: one name a joint.", "property") == [
        "What each agent drives: one name a joint."
    ]
    assert _rendered("No colon at all.", "data") == ["No colon at all."]
    # A function's docstring is napoleon's alone (its Args: and Raises: sections).
    assert _rendered("Solve it.\n\nArgs:\n    x: a value.", "function") == [
        "Solve it.",
        "",
        ":param x: a value.",
        "",
    ]
