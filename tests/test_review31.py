"""Issue 31's hostile review: inputs the new doors took wrongly, one test each."""

from __future__ import annotations

from pathlib import Path

import pytest

from mmagents import Robot, SolveOptions, Solver, SolveSpec, solve
from mmagents.adapters.inputs import solve_request_of
from mmagents.foundation.errors import InvalidInput
from mmagents.scene.scene import Scene, WorldSpec
from mmagents.solving.solve import solve_spec
from mmagents.study.grid import load_config
from tests.conftest import run_cli


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot.load("robuter_ulm")


def test_app_refuses_config_beside_configuration() -> None:
    """Both names of one field: the later one won silently (two different starts)."""
    with pytest.raises(InvalidInput) as error:
        solve_request_of(
            {"target": [500, 100, 500], "config": [10, 0, 0, 0, 0, 0], "configuration": [0] * 6}
        )
    assert str(error.value) == (
        "invalid configuration: 'config'; expected one of config or configuration, not both"
    )
    assert solve_request_of({"config": [10, 0, 0, 0, 0, 0]}).configuration == (
        10.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    )


def test_a_spec_in_si_refuses_a_world_whose_srdf_is_not_text(robot: Robot) -> None:
    """WorldSpec(srdf=5) made by hand: a TypeError at the solve, not an InvalidInput."""
    with pytest.raises(InvalidInput) as error:
        SolveSpec((0.5, 0.1, 0.5), robot.state(), world=WorldSpec(Scene(), 0.01, True, 5))  # type: ignore[arg-type]
    assert str(error.value) == (
        "invalid srdf: 5; expected an SRDF's text (WorldSpec.of reads a file), or None"
    )
    spec = SolveSpec((0.5, 0.1, 0.5), robot.state(), world=WorldSpec(Scene(), 0.01, True, None))
    assert spec.world is not None
    assert (spec.world.margin, spec.world.self_collision, spec.world.srdf) == (0.01, True, None)


@pytest.mark.parametrize("given", [None, 5, "epsilon"])
def test_solve_options_of_refuses_what_is_no_mapping(given: object) -> None:
    """``SolveOptions.of(None)`` raised a TypeError; ``of("epsilon")`` named option 'e'."""
    with pytest.raises(InvalidInput) as error:
        SolveOptions.of(given)  # type: ignore[arg-type]
    assert str(error.value) == (
        f"invalid options: {given!r}; expected a mapping of option names to values"
    )


def test_solver_refuses_a_runtime_name_without_saying_the_name_is_valid(robot: Robot) -> None:
    """``Solver(robot, runtime="spade")`` said: expected 'local', 'spade' or a runtime object."""
    with pytest.raises(InvalidInput) as error:
        Solver(robot, runtime="spade")  # type: ignore[arg-type]
    assert str(error.value) == (
        "invalid runtime: 'spade'; expected a runtime object (mmagents.runtimes), or None"
    )
    spec = SolveSpec.from_user_units(robot, (500, 100, 500))
    with pytest.raises(InvalidInput) as error:
        solve_spec(robot, spec, runtime="local")  # type: ignore[arg-type]
    assert str(error.value) == (
        "invalid runtime: 'local'; expected a runtime object, RuntimeOptions or None"
    )
    with pytest.raises(InvalidInput) as error:
        solve(robot, (500, 100, 500), runtime=5)
    assert str(error.value) == "invalid runtime: 5; expected 'local', 'spade' or a runtime object"


def test_load_config_refuses_an_unknown_override(tmp_path: Path) -> None:
    """``load_config(path, foo=1)`` raised a TypeError from StudyConfig's constructor."""
    study = tmp_path / "study.toml"
    study.write_text('max_iterations = 50\ntasks = [{name = "a", target = [500, 100, 500]}]\n')
    with pytest.raises(InvalidInput) as error:
        load_config(study, foo=1)
    assert error.value.field == "option"
    assert str(error.value).startswith("invalid option: 'foo'; expected one of: robot, joint, ")
    assert str(error.value).endswith(", margin, self_collision, srdf")
    assert load_config(study, epsilon=2.0, cases=("none",)).options.epsilon == 2.0


def test_the_app_refuses_epsilon_rot_without_a_pose_as_the_cli_does() -> None:
    """Given alone, epsilon_rot would be ignored: both doors refuse it, naming it."""
    with pytest.raises(InvalidInput) as error:
        solve_request_of({"task": 3, "epsilon_rot": 5})
    assert error.value.field == "epsilon_rot"
    assert (
        str(error.value)
        == "invalid epsilon_rot: 5.0; expected none without rpy or quat (a pose target)"
    )
    cli = run_cli("solve-target", "--task", "3", "--epsilon-rot", "5")
    assert cli.returncode == 2 and "invalid --epsilon-rot: 5.0" in cli.stderr
    with_pose = solve_request_of({"task": 3, "rpy": [0, 0, 0], "epsilon_rot": 5})
    assert with_pose.options.epsilon_rot == 5.0
