"""The documentation: its Python examples run as written, every public name has a docstring,
every number an option takes states its unit.

The site itself (``make docs``) is built with every warning an error: a broken internal
link or reference fails it, and so does a failing notebook cell.
"""

from __future__ import annotations

import inspect
import re
import textwrap
from pathlib import Path

import pytest
import typer.main

from mmagents.cli.main import app
from tests.conftest import load_docs_module

ROOT = Path(__file__).parents[1]
#: The pages whose ``python`` blocks run: the README and the site's own pages. A block that
#: is shown but not run is fenced ``{code-block} python`` instead.
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _blocks(page: Path) -> list[str]:
    text = page.read_text(encoding="utf-8")
    return [textwrap.dedent(b) for b in re.findall(r"```python\n(.*?)```", text, re.S)]


def _generate() -> object:
    return load_docs_module("generate")


def test_the_pages_have_python_examples() -> None:
    assert sum(len(_blocks(p)) for p in PAGES) >= 6
    assert _blocks(ROOT / "README.md")  # a first visit's example


@pytest.mark.parametrize("page", [p for p in PAGES if _blocks(p)], ids=lambda p: p.name)
def test_a_pages_examples_run_in_order(page: Path, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # an example that writes a file writes it here
    namespace: dict[str, object] = {}
    for number, block in enumerate(_blocks(page), 1):
        exec(compile(block, f"{page.name} python block {number}", "exec"), namespace)


def _public() -> list[tuple[str, object]]:
    return [(f"{p}.{n}", v) for p, n, v in _generate().public_names()]  # type: ignore[attr-defined]


def _documented(value: object, name: str) -> bool:
    doc = inspect.getdoc(value) or ""
    short = name.rsplit(".", 1)[-1]
    return bool(doc.strip()) and not doc.startswith(f"{short}(")  # not a dataclass's default


def test_every_public_name_has_a_docstring() -> None:
    """A function's or class's docstring; a constant's ``#:`` comment where it is assigned."""
    generate = _generate()
    missing = []
    for package, name, value in generate.public_names():  # type: ignore[attr-defined]
        if inspect.isclass(value) or callable(value):
            documented = _documented(value, name)
        else:
            documented = bool(generate.data_comment(package, name).strip())  # type: ignore[attr-defined]
        if not documented:
            missing.append(f"{package}.{name}")
    assert missing == []
    assert len(_public()) > 60  # every package's __all__ was read


def test_every_public_method_and_property_has_a_docstring() -> None:
    missing = []
    for name, value in _public():
        if not inspect.isclass(value):
            continue
        for member, attribute in vars(value).items():
            if member.startswith("_"):
                continue
            function = attribute.fget if isinstance(attribute, property) else attribute
            if isinstance(function, staticmethod | classmethod):
                function = function.__func__
            if inspect.isfunction(function) and not (inspect.getdoc(function) or "").strip():
                missing.append(f"{name}.{member}")
    assert missing == []


#: Options whose text holds numbers with units (the others' numbers are counts or ids).
QUANTITIES = {
    *(f"solve-target {o}" for o in ("--target", "--config", "--base", "--footsteps", "--rpy")),
    "study --footsteps",
    "view --config",
    "view --base",
}


def _options() -> list[tuple[str, object]]:
    found = []
    for command, params in _generate()._commands(typer.main.get_command(app)):  # type: ignore[attr-defined]
        found += [(f"{command} {p.opts[0]}", p) for p in params.params]
    return found


def test_every_option_taking_a_quantity_states_its_unit() -> None:
    lacking = [
        name
        for name, param in _options()
        if (getattr(param.type, "name", "") == "float" or name in QUANTITIES)
        and not re.search(r"\[[^\]]+\]", param.help or "")
    ]
    assert lacking == []
    assert QUANTITIES <= {name for name, _ in _options()}  # every one is still an option


def test_every_option_has_help() -> None:
    assert [name for name, param in _options() if not (param.help or "").strip()] == []
