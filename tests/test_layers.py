"""The package's layers, from its imports: no module imports a layer above its own.

Every import counts, a function's or a type checker's as much as a module's: each is a
dependency the layer list in docs/layout.md promises is not there.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: The layers, bottom first; a module may import its own layer and those below it.
LAYERS = (
    ("foundation", "robots"),
    ("robot",),
    ("scene",),
    ("problem",),
    ("agents",),
    ("runtimes",),
    ("xmpp",),
    ("solving",),
    ("batches",),
    ("motion",),
    ("study",),
    ("viz",),
    ("adapters",),
    ("web",),
    ("",),  # the public face: mmagents/__init__.py
    ("cli",),  # the command line, python -m mmagents (mmagents/__main__.py) included
)
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def _layer(module: str) -> str:
    """The layer of a module ``mmagents.X...``: X, or "" for the package itself."""
    parts = module.split(".")
    if parts[1:2] == ["__main__"]:
        return "cli"
    return parts[1] if len(parts) > 1 and parts[1] in RANK else ""


def _modules() -> dict[str, Path]:
    found = {}
    for path in sorted((ROOT / "mmagents").rglob("*.py")):
        relative = path.relative_to(ROOT / "mmagents").with_suffix("")
        parts = [p for p in relative.parts if p != "__init__"]
        found[".".join(["mmagents", *parts])] = path
    for path in sorted((ROOT / "cli").glob("*.py")):
        name = path.stem
        found["mmagents.cli" + ("" if name == "__init__" else f".{name}")] = path
    return found


def _imports(module: str, source: str, package: bool = False) -> list[tuple[int, str]]:
    """Every mmagents module ``source`` imports, with the line, relative imports resolved.

    Args:
        module: the importing module's name.
        source: its text.
        package: it is a package's ``__init__.py``.
    """
    anchor_name = module if package else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = anchor_name.split(".")
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            if base == "mmagents":  # from mmagents import solving: the layer is the name's
                found += [(node.lineno, f"{base}.{alias.name}") for alias in node.names]
            else:
                found.append((node.lineno, base))
    return [(line, name) for line, name in found if name.split(".")[0] == "mmagents"]


def _upward(module: str, source: str, package: bool = False) -> list[str]:
    """``module``'s imports of a layer above its own, as "line: imported (its layer)"."""
    own = "cli" if module.startswith("mmagents.cli") else _layer(module)
    wrong = []
    for line, imported in _imports(module, source, package):
        layer = "cli" if imported.startswith("mmagents.cli") else _layer(imported)
        if RANK[layer] > RANK[own]:
            wrong.append(f"{line}: {imported} ({layer or 'the public face'}, above {own})")
    return wrong


def test_no_import_runs_upward() -> None:
    wrong = [
        f"{path.relative_to(ROOT)}:{found}"
        for module, path in _modules().items()
        for found in _upward(module, path.read_text(), path.name == "__init__.py")
    ]
    assert wrong == []


def test_every_folder_of_the_package_is_a_layer() -> None:
    folders = {p.name for p in (ROOT / "mmagents").iterdir() if (p / "__init__.py").exists()}
    assert folders == set(RANK) - {"", "cli", "robots"}  # robots/ installs as mmagents.robots


def test_the_top_level_holds_the_public_face_only() -> None:
    loose = sorted(p.name for p in (ROOT / "mmagents").glob("*.py"))
    assert loose == ["__init__.py", "__main__.py"]


def test_the_layout_page_lists_every_module_and_no_other() -> None:
    """docs/layout.md's tree names each module under its folder, and names none that is not."""
    block = (ROOT / "docs" / "layout.md").read_text().split("```")[1]
    listed, folders = set(), []  # the folders open above the line, as (indent, name)
    for line in block.splitlines()[1:]:
        if not line.strip():
            continue
        indent, name = len(line) - len(line.lstrip()), line.split()[0]
        while folders and folders[-1][0] >= indent:
            folders.pop()
        path = "".join(folder for _, folder in folders) + name
        if name.endswith("/"):
            folders.append((indent, name))
        elif path.startswith("mmagents/") and name.endswith(".py"):
            listed.add(path)
    # A folder's __init__.py is listed where it holds more than the folder's name says.
    listed = {path for path in listed if not path.endswith("/__init__.py") or path.count("/") == 1}
    actual = {
        str(p.relative_to(ROOT))
        for p in (ROOT / "mmagents").rglob("*.py")
        if p.name != "__init__.py" or p.parent == ROOT / "mmagents"
    }
    assert sorted(actual - listed) == [] and sorted(listed - actual) == []


def test_the_check_sees_upward_imports_of_every_kind() -> None:
    """A module's, a function's, a type checker's and a relative import are all found."""
    source = (
        "from typing import TYPE_CHECKING\n"
        "from mmagents.robot.joints import State\n"  # below: allowed
        "from .. import solving\n"  # mmagents.solving, relative
        "if TYPE_CHECKING:\n"
        "    from mmagents.scene.collisions import World\n"
        "def f():\n"
        "    import mmagents.web.routes\n"
    )
    assert _upward("mmagents.problem.spec", source) == [
        "3: mmagents.solving (solving, above problem)",
        "7: mmagents.web.routes (web, above problem)",
    ]
    assert _upward("mmagents.problem.spec", "from mmagents import Robot\n") == [
        "1: mmagents.Robot (the public face, above problem)"
    ]
    assert _upward("mmagents.robot.robot", source)[1:] == [
        "5: mmagents.scene.collisions (scene, above robot)",
        "7: mmagents.web.routes (web, above robot)",
    ]
