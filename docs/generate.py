"""What the site shows that the sources make: run by ``make docs`` before Sphinx.

Into ``docs/_generated/`` (not committed):

- ``cli.md``: every command and option, read from the Typer app (never retyped);
- ``api.md``: every public name (each package's ``__all__``), autodoc'd from its docstring;
- ``figure4.png`` and ``figure4.jsonl``: the first two contract-net rounds of Task 1, drawn
  from the trace of a real solve (the paper's Figure 4);
- ``study/``: the paper's footstep study run in full (tables.md, Figures 7 and 8);
- ``app-*.png``: the app's page, screenshots taken by Playwright in Debian's chromium.

    python docs/generate.py [--skip-study] [--skip-app]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TypeVar

HERE = Path(__file__).resolve().parent
OUT = HERE / "_generated"


def cli_markdown() -> str:
    """Every command, its help and its options, as the Typer app declares them."""
    import typer.main

    from mmagents.cli.main import app

    group = typer.main.get_command(app)
    lines = [
        "# Command line",
        "",
        "Generated from the `mmagents` command's own declarations at each build. Exit codes,",
        "for every command: 0 it ran, 2 bad input (one line naming the value and the valid",
        "choices), 3 (`solve-target`) the target is unreachable, 1 an internal error.",
        "",
    ]
    for name, command in _commands(group):
        lines += [f"## `mmagents {name}`", "", (command.help or "").strip(), ""]
        arguments = [p for p in command.params if p.param_type_name == "argument"]
        options = [p for p in command.params if p.param_type_name == "option"]
        for param in arguments:
            lines.append(f"- **`{param.human_readable_name}`** (argument): {_help(param)}")
        for param in options:
            flags = " / ".join(f"`{o}`" for o in (*param.opts, *param.secondary_opts))
            default = param.default
            shown = "" if default in (None, False, ()) else f" Default: `{default}`."
            lines.append(f"- {flags}: {_help(param)}{shown}")
        lines.append("")
    return "\n".join(lines) + "\n"


def _help(param: object) -> str:
    return " ".join(str(getattr(param, "help", "") or "").split())


def _commands(group: object, prefix: str = "") -> Iterator[tuple[str, object]]:
    for name, command in sorted(getattr(group, "commands", {}).items()):
        full = f"{prefix}{name}"
        if getattr(command, "commands", None):
            yield from _commands(command, f"{full} ")
        else:
            yield full, command


#: The packages whose ``__all__`` is the public API, in the reference's order.
PUBLIC = (
    "mmagents",
    "mmagents.scene",
    "mmagents.motion",
    "mmagents.runtimes",
    "mmagents.solving.baseline",
    "mmagents.study",
    "mmagents.viz",
    "mmagents.robots",
)


#: The types the public names' signatures name that no package exports, documented where
#: they are defined: a signature's every type links to its documentation (the nitpicky
#: build refuses a type that names nothing). One a package exports is documented there.
SIGNATURE_TYPES = (
    "mmagents.robot.joints.JointInfo",
    "mmagents.scene.collisions.CheckTables",
    "mmagents.motion.timing.TimedSegment",
    "mmagents.motion.timing.Profile",
    "mmagents.agents.supervisor.Outcome",
    "mmagents.solving.solve.AttemptAsked",
    "mmagents.scene.collisions.StartChecks",
    "mmagents.agents.supervisor.Reported",
    "mmagents.robot.robot.T",
    "mmagents.robot.kinematics.Snapshot",
    "mmagents.robot.rotations.Aim",
    "mmagents.robot.rotations.Alignment",
    "mmagents.problem.solution.AgentFailure",
    "mmagents.agents.team.Member",
    "mmagents.solving.choose.RuntimeOptions",
    "mmagents.agents.runtime.Target",
    "mmagents.agents.runtime.Failures",
    "mmagents.agents.bus.Bus",
    "mmagents.agents.faults.Fault",
    "mmagents.agents.protocol.Message",
    "mmagents.agents.protocol.Performative",
    "mmagents.agents.protocol.Inform",
    "mmagents.agents.protocol.CallForProposal",
    "mmagents.agents.protocol.Proposal",
    "mmagents.agents.protocol.Ack",
    "mmagents.agents.protocol.Failure",
)


def public_names() -> Iterator[tuple[str, str, object]]:
    """(package, name, object) of every public name, each object once (where first seen)."""
    import importlib

    seen: set[int] = set()
    for package in PUBLIC:
        module = importlib.import_module(package)
        for name in module.__all__:
            value = getattr(module, name)
            if id(value) in seen:
                continue
            seen.add(id(value))
            yield package, name, value


def api_markdown() -> str:
    """The API reference: each public name autodoc'd where its package exports it."""
    import importlib

    lines = [
        "# API reference",
        "",
        "Generated at each build from the docstrings of every name the packages export",
        "(their `__all__`). Lengths at the edges are in mm, angles in degrees, as the",
        "paper writes them; inside (a `SolveSpec`, a `State`), SI: m and rad.",
        "",
    ]
    groups: dict[str, list[tuple[str, object]]] = {}
    for package, name, value in public_names():
        groups.setdefault(package, []).append((name, value))
    for package, members in groups.items():
        summary = (importlib.import_module(package).__doc__ or "").strip().splitlines()[0]
        lines += ["", f"## `{package}`", "", summary, "", "```{eval-rst}"]
        lines.append(f".. py:module:: {package}\n")
        lines += [_directive(package, name, value) for name, value in members]
        lines.append("```")
    return "\n".join(lines + signature_types()) + "\n"


_TYPE_VARIABLE = "A type variable: a signature's arguments and result of one same type."


def signature_types() -> list[str]:
    """The reference's last section: each of :data:`SIGNATURE_TYPES` no package exports."""
    import importlib
    import inspect

    public = {id(value) for _, _, value in public_names()}
    lines = [
        "",
        "## Types the signatures name",
        "",
        "Not exported: what a public name takes or gives, documented where it is defined.",
        "",
        "```{eval-rst}",
    ]
    for target in SIGNATURE_TYPES:
        module, name = target.rsplit(".", 1)
        value = getattr(importlib.import_module(module), name)
        if id(value) in public:
            continue
        if inspect.isclass(value):
            lines.append(f".. autoclass:: {target}\n   :members:\n")
        elif isinstance(value, TypeVar):  # its docstring would be typing's own
            lines.append(f".. py:data:: {name}\n   :module: {module}\n\n   {_TYPE_VARIABLE}\n")
        else:
            lines.append(f".. autodata:: {target}\n")
    lines.append("```")
    return lines


def data_home(package: str, name: str) -> str:
    """The module that assigns the public constant ``package.name`` (and documents it ``#:``).

    A constant has no docstring of its own: its documentation is the ``#:`` comment above
    its assignment, which autodoc reads in the module that assigns it.
    """
    import importlib
    import inspect
    import re

    value = getattr(importlib.import_module(package), name)
    for module in list(sys.modules.values()):
        if not (getattr(module, "__name__", "").startswith("mmagents")):
            continue
        if getattr(module, name, None) is not value:
            continue
        with contextlib.suppress(OSError, TypeError):
            if re.search(rf"^{name}\b[^=\n]*=", inspect.getsource(module), re.M):
                return str(module.__name__)
    return package


def data_comment(package: str, name: str) -> str:
    """The ``#:`` comment documenting the constant ``package.name``, or ""."""
    import importlib
    import inspect
    import re

    source = inspect.getsource(importlib.import_module(data_home(package, name)))
    found = re.search(rf"((?:^#:.*\n)+)^{name}\b", source, re.M)
    return "" if found is None else found.group(1)


def _directive(package: str, name: str, value: object) -> str:
    """The autodoc directive of one public name."""
    import inspect

    target = f"{package}.{name}"
    if inspect.isclass(value) and issubclass(value, BaseException):
        return f".. autoexception:: {target}\n   :members:\n"
    if inspect.isclass(value):
        return f".. autoclass:: {target}\n   :members:\n"
    if callable(value):
        return f".. autofunction:: {target}\n"
    return f".. autodata:: {data_home(package, name)}.{name}\n   :no-value:\n"


def figure4() -> None:
    """Task 1's first two rounds, from a real solve's trace."""
    import json

    from mmagents import Robot, paper_task, solve
    from mmagents.solving.trace import sequence_png

    task = paper_task(1)
    robot = Robot.load("robuter_ulm")
    solution = solve(
        robot, task.target, task.configuration, task.base, max_iterations=2, record_trace=True
    )
    (OUT / "figure4.jsonl").write_text("".join(json.dumps(r) + "\n" for r in solution.trace))
    sequence_png(solution.trace, OUT / "figure4.png", max_rounds=2)


def study() -> None:
    """The paper's study, every cell ({1, 5, 10}^3 x 5 tasks x 3 cases)."""
    from mmagents.study import StudyConfig, run_study
    from mmagents.study.outputs import write_outputs

    folder = OUT / "study"
    config = StudyConfig()
    results = run_study(config, folder / "results.csv", workers=os.cpu_count() or 1)
    write_outputs(results, config.cases, folder)


@contextlib.contextmanager
def _app() -> Iterator[str]:
    process = subprocess.Popen(
        [sys.executable, "-m", "mmagents", "app", "--port", "0"],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout is not None
        yield process.stdout.readline().split()[2]
    finally:
        process.terminate()
        process.wait(timeout=30)


def app_screenshots() -> None:
    """The page after Task 3 with exact footsteps, and a start refused in a box."""
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("the app's screenshots need Debian's chromium (make browser)")
    with _app() as url, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(url)
        page.wait_for_selector("body[data-ready=true]", timeout=60_000)
        page.select_option('select[name="policy"]', "exact")
        page.click("#run")
        page.wait_for_selector("#result:not([hidden])", timeout=120_000)
        page.frame_locator("#scene").locator("canvas").first.wait_for(timeout=60_000)
        page.wait_for_timeout(3000)  # the animation plays to its end
        page.screenshot(path=OUT / "app-solve.png", full_page=True)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(url)
        page.wait_for_selector("body[data-ready=true]", timeout=60_000)
        page.click("#add-box")
        row = page.locator("#boxes .box").last
        row.locator('input[name="box_name"]').fill("crate")
        row.locator('input[name="box_position"]').fill("665 0 976")
        row.locator('input[name="box_size"]').fill("200 200 200")
        page.click("#run")
        page.locator('.error[data-field="start"]').wait_for(state="visible", timeout=60_000)
        # The preview's query holds the page's boxes (as the app sends them): the crate.
        page.wait_for_function("() => document.querySelector('#scene').src.includes('crate')")
        banner = page.frame_locator("#scene").locator("#mmagents-banner")
        banner.filter(has_text="in collision").wait_for(timeout=60_000)
        page.wait_for_timeout(1500)
        page.screenshot(path=OUT / "app-refused.png", full_page=True)
        page.click("#tab-study")
        page.screenshot(path=OUT / "app-study.png")
        browser.close()


def main() -> None:
    """Generate every file the site shows, timing each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-study", action="store_true", help="keep the last study's files")
    parser.add_argument("--skip-app", action="store_true", help="keep the last screenshots")
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    steps = [
        ("cli.md", lambda: (OUT / "cli.md").write_text(cli_markdown())),
        ("api.md", lambda: (OUT / "api.md").write_text(api_markdown())),
        ("figure 4", figure4),
    ]
    if not args.skip_study:
        steps.append(("the study", study))
    if not args.skip_app:
        steps.append(("the app's screenshots", app_screenshots))
    for name, step in steps:
        started = time.perf_counter()
        step()
        print(f"  generated {name} in {time.perf_counter() - started:.1f} s", flush=True)


if __name__ == "__main__":
    main()
