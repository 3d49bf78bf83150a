"""Every field of the problem reaches every door, with the one default SolveOptions declares.

The test walks SolveSpec's fields (its pose's and world's too): each must come from an option
of SolveOptions (or the target and start), and each option must be reachable from the Python
call, the CLI's ``solve-target``, the app's API and its page, and a study's TOML file — and
give the same value there. A new spec field fails here until every door has it.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import Any

import pytest
import typer.main

from mmagents import Orientation, Robot, Scene, SolveOptions, SolveSpec
from mmagents.adapters.inputs import solve_request_of
from mmagents.cli.main import app
from mmagents.cli.solve_target import _request
from mmagents.foundation.errors import InvalidInput
from mmagents.problem.spec import DEFAULTS, OPTION_NAMES, SPEC_SOURCES, PoseTarget
from mmagents.scene.scene import WorldSpec
from mmagents.study.grid import load_config
from tests.conftest import third_party_path

ROOT = Path(__file__).resolve().parent.parent
SCENE = "[[box]]\nname = 'crate'\nsize = [200, 200, 200]\nposition = [-900, 900, 300]\n"
SRDF = '<robot name="ur5"><disable_collisions link1="base_link" link2="shoulder_link"/></robot>'


def _leaves(kind: type, prefix: str = "") -> list[str]:
    """The paths of a spec's fields, nested values' fields by their path."""
    nested = {"pose": PoseTarget, "world": WorldSpec}
    found = []
    names = kind._fields if hasattr(kind, "_fields") else [f.name for f in dataclasses.fields(kind)]
    for name in names:
        if not prefix and name in nested:
            found += _leaves(nested[name], f"{name}.")
        else:
            found.append(prefix + name)
    return found


def test_every_field_of_the_spec_comes_from_one_option() -> None:
    assert sorted(_leaves(SolveSpec)) == sorted(SPEC_SOURCES)
    sources = set(SPEC_SOURCES.values()) - {"target", "configuration, base"}
    assert sorted(sources) == sorted(OPTION_NAMES)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("drift")
    (folder / "crate.toml").write_text(SCENE)
    (folder / "ur5.srdf").write_text(SRDF)
    return {"scene": folder / "crate.toml", "srdf": folder / "ur5.srdf", "folder": folder}


def _samples(files: dict[str, Path]) -> dict[str, dict[str, Any]]:
    """For each option: a value other than its default, as each door takes it.

    ``value`` is what SolveOptions then holds; ``cli`` the command line's words; ``json``
    the app's fields; ``toml`` a study file's lines.
    """
    scene, srdf = str(files["scene"]), str(files["srdf"])
    return {
        "epsilon": {"value": 0.5, "cli": ["--epsilon", "0.5"], "json": 0.5, "toml": "0.5"},
        "max_iterations": {
            "value": 7,
            "cli": ["--max-iterations", "7"],
            "json": 7,
            "toml": "7",
        },
        "restarts": {"value": 3, "cli": ["--restarts", "3"], "json": 3, "toml": "3"},
        "seed": {"value": 5, "cli": ["--seed", "5"], "json": 5, "toml": "5"},
        "orientation": {
            "value": Orientation.from_rpy([180, 0, 30]),
            "cli": ["--rpy", "180 0 30"],
            "json": {"rpy": [180, 0, 30]},
            "toml": "[180, 0, 30]",
            "key": "rpy",
        },
        "epsilon_rot": {"value": 2.0, "cli": ["--epsilon-rot", "2"], "json": 2, "toml": "2.0"},
        "pose_weight": {
            "value": 300.0,
            "cli": ["--pose-weight", "300"],
            "json": 300,
            "toml": "300.0",
        },
        "free_axis": {"value": "z", "cli": ["--free-axis", "z"], "json": "z", "toml": '"z"'},
        "scene": {
            "value": Scene.load(scene),
            "cli": ["--scene", scene],
            "json": scene,
            "toml": '"crate.toml"',
        },
        "margin": {"value": 20.0, "cli": ["--margin", "20"], "json": 20, "toml": "20.0"},
        "self_collision": {
            "value": False,
            "cli": ["--no-self-collision"],
            "json": False,
            "toml": "false",
        },
        "srdf": {"value": srdf, "cli": ["--srdf", srdf], "json": srdf, "toml": '"ur5.srdf"'},
    }


#: Options a pose target must come with, and those a scene must come with, for a door to take them.
_WITH = {
    "epsilon_rot": "orientation",
    "pose_weight": "orientation",
    "free_axis": "orientation",
}


def _same(name: str, got: object, expected: object) -> bool:
    if name == "scene":
        return isinstance(got, Scene) and got.key() == expected.key()  # type: ignore[union-attr]
    if name == "srdf":
        return got is not None and Path(str(got)).resolve() == Path(str(expected)).resolve()
    return got == expected


def test_every_option_has_a_sample(files: dict[str, Path]) -> None:
    """A new option fails here first: give it a sample for each door below."""
    assert sorted(_samples(files)) == sorted(OPTION_NAMES)


def _cli_options(argv: list[str]) -> SolveOptions:
    command = typer.main.get_command(app).commands["solve-target"]  # type: ignore[attr-defined]
    context = command.make_context("solve-target", ["--task", "1", *argv])
    return _request(dict(context.params)).solve_options()


def test_the_cli_has_every_option_with_the_same_default(files: dict[str, Path]) -> None:
    assert _cli_options([]) == DEFAULTS
    samples = _samples(files)
    for name, sample in samples.items():
        argv = list(sample["cli"])
        if name in _WITH:
            argv += samples[_WITH[name]]["cli"]
        got = getattr(_cli_options(argv), name)
        assert _same(name, got, sample["value"]), (name, got)


def _api_options(fields: dict[str, Any]) -> SolveOptions:
    return solve_request_of({"task": 1, **fields}).solve_options()


def _json_fields(name: str, sample: dict[str, Any]) -> dict[str, Any]:
    value = sample["json"]
    return value if isinstance(value, dict) else {name: value}


def test_the_api_has_every_option_with_the_same_default(files: dict[str, Path]) -> None:
    assert _api_options({}) == DEFAULTS
    samples = _samples(files)
    for name, sample in samples.items():
        fields = _json_fields(name, sample)
        if name in _WITH:
            fields.update(_json_fields(_WITH[name], samples[_WITH[name]]))
        got = getattr(_api_options(fields), name)
        assert _same(name, got, sample["value"]), (name, got)


def test_the_page_has_a_field_for_every_option() -> None:
    """The app's form names each option's field (``rpy`` and ``quat`` for the orientation)."""
    page = (ROOT / "mmagents" / "web" / "static" / "index.html").read_text()
    fields = set(re.findall(r'name="([a-z_]+)"', page))
    wanted = {"rpy", "quat", *OPTION_NAMES} - {"orientation"}
    assert sorted(wanted - fields) == []


def test_a_study_file_takes_every_option_with_the_same_default(files: dict[str, Path]) -> None:
    folder = files["folder"]
    empty = folder / "empty.toml"
    empty.write_text("")
    assert load_config(empty).options == DEFAULTS
    samples = _samples(files)
    for name, sample in samples.items():
        lines = [f"{sample.get('key', name)} = {sample['toml']}"]
        if name in _WITH:
            other = samples[_WITH[name]]
            lines.append(f"{other.get('key', _WITH[name])} = {other['toml']}")
        study = folder / f"{name}.toml"
        study.write_text("\n".join(lines) + "\n")
        got = getattr(load_config(study).options, name)
        assert _same(name, got, sample["value"]), (name, got)


def test_the_python_call_takes_every_option_into_the_spec(files: dict[str, Path]) -> None:
    """Each option lands in the spec's field that SPEC_SOURCES names for it, in SI."""
    robot = Robot.load(third_party_path("ur5"), ee_frame="tool0")
    samples = _samples(files)
    into = {source: path for path, source in SPEC_SOURCES.items()}
    default = SolveSpec.from_user_units(
        robot, (400, 200, 300), orientation=samples["orientation"]["value"], scene=Scene()
    )
    for name, sample in samples.items():
        options = {"orientation": samples["orientation"]["value"], "scene": Scene()}
        options[name] = sample["value"]
        spec = SolveSpec.from_user_units(robot, (400, 200, 300), **options)
        path = into[name].split(".")
        got, before = spec, default
        for part in path:
            got, before = getattr(got, part), getattr(before, part)
        assert got != before or name == "orientation", name


def test_options_over_others_are_those_made_whole(files: dict[str, Path]) -> None:
    """``SolveOptions.over`` (how keywords go over the options) checks only the keywords, yet
    makes what construction makes, from the defaults or from other options."""
    samples = _samples(files)
    values = {name: sample["value"] for name, sample in samples.items()}
    others = SolveOptions(epsilon=0.25, seed=9, orientation=[0, 0, 90])
    for name, value in values.items():
        given = {name: value, **({} if name not in _WITH else {_WITH[name]: values[_WITH[name]]})}
        assert DEFAULTS.over(given) == SolveOptions(**given), name
        assert others.over(given) == dataclasses.replace(others, **given), name
    assert DEFAULTS.over(values) == SolveOptions(**values)
    matrix = Orientation.from_rpy([10, 20, 30]).rotation  # kept as its Orientation
    assert DEFAULTS.over({"orientation": matrix}).orientation == Orientation.of(matrix)
    # Two bad ones: the first in the fields' order is named, as construction names it.
    for bad in ({"seed": -1, "epsilon": 0}, {"epsilon": 0, "seed": -1}):
        with pytest.raises(InvalidInput) as over:
            DEFAULTS.over(bad)
        with pytest.raises(InvalidInput) as made:
            SolveOptions(**bad)
        assert over.value.field == made.value.field == "epsilon"
    with pytest.raises(InvalidInput, match="option") as unknown:
        DEFAULTS.over({"epsilom": 1.0})
    assert "epsilon" in str(unknown.value)
