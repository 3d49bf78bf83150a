"""Every input checked as it is given: bounded lengths and angles, URDF values, argument types.

Issue 30, items 11, 12, 15 and 16: each bad value is one line naming it and what is valid
(exit 2 in the CLI, 400 in the app, the project's own error in Python), never a numpy
warning, a C++ parser's lines or a bare TypeError.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mmagents import Robot, Scene, Solver, SolveSpec, solve, solve_many
from mmagents.foundation.errors import InvalidInput, MMAgentsError, UrdfError
from mmagents.problem.pose import Orientation
from mmagents.robot.joints import State
from mmagents.scene.collisions import World
from mmagents.scene.scene import WorldSpec
from tests.conftest import run_cli, third_party_path

ROOM = '[[box]]\nname = "table"\nsize = [100, 100, 100]\nposition = [2000, 2000, 0]\n'


def _one_error_line(completed, message: str) -> None:
    """Exit 2, stderr exactly one line holding ``message``, no warning, no traceback."""
    assert completed.returncode == 2, completed.stderr
    lines = completed.stderr.strip().splitlines()
    assert lines == [lines[0]] and lines[0].startswith("error: "), completed.stderr
    assert message in lines[0], lines[0]
    assert "warning" not in completed.stderr and "Traceback" not in completed.stderr


# --- item 11: every length and angle bounded the same way --------------------------------


def test_a_huge_quaternion_is_normalised_without_overflow() -> None:
    turned = Orientation.from_quaternion([1e308, 1e308, 0, 0])
    assert turned.quaternion == pytest.approx((2**-0.5, 2**-0.5, 0.0, 0.0), abs=1e-12)
    assert turned.rpy_deg[0] == pytest.approx(90.0, abs=1e-9)


def test_a_huge_quaternion_on_the_command_line_is_its_direction() -> None:
    completed = run_cli(
        "solve-target", "--task", "1", "--quat", "1e308", "1e308", "0", "0",
        "--max-iterations", "1", "--json",
    )  # fmt: skip
    assert completed.returncode == 0, completed.stderr
    assert completed.stderr == ""  # no "overflow encountered"
    summary = json.loads(completed.stdout)
    assert summary["target_orientation"]["quaternion_wxyz"] == pytest.approx(
        [2**-0.5, 2**-0.5, 0.0, 0.0], abs=1e-12
    )  # on dcfe413, the identity: [1, 0, 0, 0]
    assert summary["orientation_error_init_deg"] == pytest.approx(90.0, abs=1e-6)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--base", "0", "0", "1e300"],
            "invalid --base: [0.0, 0.0, 1e+300]; expected x and y within +-1e+09 mm, "
            "theta within +-1e+06 deg",
        ),
        (
            ["--rpy", "1e300", "0", "0"],
            "invalid --rpy: [1e+300, 0.0, 0.0]; expected roll, pitch, yaw within +-1e+06 [deg]",
        ),
        (
            ["--epsilon", "1e300"],
            "invalid --epsilon: 1e+300; expected a finite number > 0 and <= 1e+09 [mm]",
        ),
        (
            ["--footsteps", "1", "1e308", "1"],
            "invalid translation footstep: 1e+308; expected a finite number > 0 and <= 1e+09 [mm]",
        ),
        (
            ["--config", "1e300", "0", "0", "0", "0", "0"],
            "expected joint values within +-1e+06 (deg, or mm if prismatic)",
        ),
        (
            ["--rpy", "0", "0", "0", "--pose-weight", "1e300"],
            "invalid --pose-weight: 1e+300; expected a finite number > 0 and <= 1e+09 [mm/rad]",
        ),
    ],
    ids=["base-angle", "rpy", "epsilon", "footstep", "config", "pose-weight"],
)
def test_lengths_and_angles_past_their_bounds_are_refused(args, message) -> None:
    _one_error_line(run_cli("solve-target", "--task", "1", *args, "--max-iterations", "1"), message)


def test_a_huge_margin_is_refused_and_a_large_one_measured(tmp_path) -> None:
    room = tmp_path / "room.toml"
    room.write_text(ROOM)
    huge = run_cli("solve-target", "--task", "1", "--scene", str(room), "--margin", "1e308")
    _one_error_line(
        huge, "invalid --margin: 1e+308; expected a finite number >= 0 and <= 1e+09 [mm]"
    )
    large = run_cli("solve-target", "--task", "1", "--scene", str(room), "--margin", "1e9")
    # The distance is measured, not lost against the margin ("0.0 mm apart").
    _one_error_line(large, "the start is in collision: base_link with box 'table' (2160.")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("size = [1e308, 1e308, 1e308]", "box 'table': size: [1e+308, 1e+308, 1e+308]; "),
        ("position = [1e300, 0, 0]", "box 'table': position: [1e+300, 0, 0]; "),
        ("rpy = [0, 0, 1e300]", "box 'table': rpy: [0, 0, 1e+300]; "),
    ],
    ids=["size", "position", "rpy"],
)
def test_a_scene_past_the_bounds_is_refused(tmp_path, line, message) -> None:
    room = tmp_path / "room.toml"
    field = line.split(" ")[0]
    kept = [row for row in ROOM.splitlines() if not row.startswith(field)]
    room.write_text("\n".join([*kept, line]) + "\n")
    completed = run_cli("solve-target", "--task", "1", "--scene", str(room))
    _one_error_line(completed, message)
    unit = "[deg]" if field == "rpy" else "[mm]"
    assert completed.stderr.rstrip().endswith(
        f"within +-{'1e+06' if field == 'rpy' else '1e+09'} {unit}"
    )


def test_scene_bounds_in_python() -> None:
    with pytest.raises(
        InvalidInput,
        match=r"sphere 1: radius: 2000000000.0; expected 1 finite number within \+-1e\+09 \[mm\]",
    ):
        Scene().add("sphere", radius=2e9)
    edge = Scene().add("box", size=[1e9, 1e9, 1e9], position=[-1e9, 0, 0])
    assert edge.dimensions == (1e6, 1e6, 1e6)


# --- item 12: a URDF's numbers, names and the C++ parser's messages ------------------------

JOINT = (
    '<joint name="{name}" type="revolute"><parent link="a"/><child link="b"/>'
    '<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
    '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
)


def _urdf(tmp_path, xyz="0 0 0", axis="0 0 1", name="j", extra="", robot="x", link="b"):
    joint = JOINT.format(name=name, xyz=xyz, axis=axis).replace('link="b"', f'link="{link}"')
    path = tmp_path / "r.urdf"
    path.write_text(
        f'<robot name="{robot}"><link name="a"/><link name="{link}"/><link name="c"/>{joint}'
        f'<joint name="k" type="fixed"><parent link="{link}"/><child link="c"/></joint>{extra}'
        "</robot>"
    )
    return path


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"xyz": "inf 0 0"}, "<origin xyz='inf 0 0'> in joint 'j': not finite (no inf or nan)"),
        ({"xyz": "nan 0 0"}, "<origin xyz='nan 0 0'> in joint 'j': not finite (no inf or nan)"),
        ({"xyz": "1e300 0 0"}, "<origin xyz='1e300 0 0'> in joint 'j': beyond +-1e+06 m"),
        ({"axis": "0 0 0"}, "<axis xyz='0 0 0'> in joint 'j': a zero axis has no direction"),
        (
            {"extra": '<joint name="j" type="fixed"><parent link="c"/><child link="a"/></joint>'},
            "joint names used twice: 'j'",
        ),
    ],
    ids=["inf", "nan", "huge", "zero-axis", "duplicate-joint"],
)
def test_a_bad_urdf_number_or_name_is_our_one_line(tmp_path, fields, message) -> None:
    path = _urdf(tmp_path, **fields)
    with pytest.raises(UrdfError, match="cannot load URDF"):
        Robot.from_urdf(path)
    completed = run_cli("inspect", str(path))
    # On dcfe413: urdfdom's "Error:" lines first (or numpy's warnings and 1e300 mm numbers).
    _one_error_line(completed, f"cannot load URDF {path}: {message}")
    assert "Error:" not in completed.stderr


def test_infinite_joint_limits_are_our_one_line(tmp_path) -> None:
    path = _urdf(tmp_path)
    path.write_text(path.read_text().replace('lower="-1" upper="1"', 'lower="-inf" upper="1"'))
    completed = run_cli("inspect", str(path))
    _one_error_line(completed, "joint 'j' has limits [-inf, 1]; expected finite ones")
    assert "Error:" not in completed.stderr


def _in_a_process(code: str):
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )


def test_the_parsers_lines_are_silenced_and_its_reason_kept() -> None:
    """urdfdom's console lines are captured at the file descriptor, its reason kept."""
    completed = _in_a_process(
        "from pathlib import Path\n"
        "from mmagents.robot.urdf import UrdfDescription, build_model\n"
        'xml = (\'<robot name="x"><link name="a"/><link name="b"/>\'\n'
        '       \'<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>\'\n'
        '       \'<joint name="j" type="fixed"><parent link="b"/><child link="a"/></joint>\'\n'
        "       '</robot>')\n"
        "try:\n"
        "    build_model(UrdfDescription(Path('r.urdf'), xml, 'x', ()), False)\n"
        "except Exception as error:\n"
        "    print(type(error).__name__, error)\n"
    )
    assert completed.stderr == ""  # on dcfe413's parse: "Error:   joint 'j' is not unique."
    assert completed.stdout.strip() == (
        "UrdfError cannot load URDF r.urdf: Pinocchio cannot build a model: joint 'j' is not unique."
    )


def test_the_redirect_is_thread_safe_and_loses_no_one_elses_output() -> None:
    completed = _in_a_process(
        "import sys, threading\n"
        "from pathlib import Path\n"
        "from mmagents.robot.urdf import UrdfDescription, build_model\n"
        'good = \'<robot name="x"><link name="a"/></robot>\'\n'
        'bad = (\'<robot name="x"><link name="a"/><link name="b"/>\'\n'
        '       \'<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>\'\n'
        '       \'<joint name="j" type="fixed"><parent link="b"/><child link="a"/></joint>\'\n'
        "       '</robot>')\n"
        "errors = []\n"
        "def parse(xml):\n"
        "    for _ in range(20):\n"
        "        try:\n"
        "            build_model(UrdfDescription(Path('r.urdf'), xml, 'x', ()), False)\n"
        "        except Exception as error:\n"
        "            errors.append(str(error))\n"
        "def talk():\n"
        "    for i in range(50):\n"
        "        sys.stderr.write(f'line {i}\\n')\n"  # one write a line: print() makes two
        "        sys.stderr.flush()\n"
        "threads = [threading.Thread(target=parse, args=(x,)) for x in (good, bad) * 3]\n"
        "threads.append(threading.Thread(target=talk))\n"
        "[t.start() for t in threads]\n"
        "[t.join() for t in threads]\n"
        "print(len(errors), len(set(errors)))\n"
    )
    assert completed.stdout.split() == ["60", "1"]
    assert sorted(completed.stderr.splitlines()) == sorted(f"line {i}" for i in range(50))


def test_control_characters_in_names_are_escaped_in_the_summaries(tmp_path) -> None:
    path = _urdf(
        tmp_path, name="j&#10;  1  evil", robot="x&#10;robot: spoofed", link="b&#13;fake&#x202E;"
    )
    inspected = run_cli("inspect", str(path))
    assert inspected.returncode == 0, inspected.stderr
    lines = inspected.stdout.splitlines()
    assert lines[0] == f"robot: x\\nrobot: spoofed  ({path})"
    assert "   1  j\\n  1  evil                  revolute       0     -57.3      57.3  deg" in lines
    assert "frames (6): universe, a, j\\n  1  evil, b\\rfake\\u202e, k, c" in lines
    assert not any(line.startswith(("robot: spoofed", "  1  evil")) for line in lines)
    assert "\r" not in inspected.stdout and "\u202e" not in inspected.stdout
    solved = run_cli("solve-target", "--robot", str(path), "--target", "100", "0", "0")
    assert solved.returncode == 0, solved.stderr
    lines = solved.stdout.splitlines()
    assert lines[0] == "x\\nrobot: spoofed: no improving move"
    assert "  configuration: j\\n  1  evil 0.000 deg" in lines
    refused = run_cli(
        "solve-target", "--robot", str(path), "--target", "1", "0", "0", "--ee-frame", "z"
    )
    _one_error_line(refused, "'z' is not a frame of x robot: spoofed; frames are: universe, a, ")
    assert "\r" not in refused.stderr and "b fake\\u202e, k, c" in refused.stderr


# --- item 15: the Python API checks its arguments' types -----------------------------------


@pytest.fixture(scope="module")
def robuter_ulm() -> Robot:
    return Robot.load("robuter_ulm")


TARGET = [1000.0, 0.0, 500.0]


def _solver_solve(robot: Robot, spec: object) -> None:
    """A Solver of ``robot`` given ``spec`` to solve (closed after)."""
    with Solver(robot) as solver:
        solver.solve(spec)


@pytest.mark.parametrize(
    ("call", "field", "message"),
    [
        (
            lambda r: solve("robuter_ulm", TARGET),
            "robot",
            "invalid robot: 'robuter_ulm'; expected a Robot (Robot.load loads one by name or path)",
        ),
        (lambda r: solve(None, TARGET), "robot", "invalid robot: None; expected a Robot"),
        (
            lambda r: solve(r, TARGET, broken=5),
            "broken",
            "invalid broken: 5; expected joint names or 1-based indices (a list), 'base', a "
            "preset name, or None",
        ),
        (
            lambda r: solve(r, TARGET, progress=5),
            "progress",
            "invalid progress: 5; expected a function of (iterations, f_Obj [mm]) to call, or None",
        ),
        (
            lambda r: solve(r, TARGET, record_trace="yes"),
            "record_trace",
            "invalid record_trace: 'yes'; expected True or False",
        ),
        (lambda r: solve(r, TARGET, xmpp=5222), "xmpp", "invalid xmpp: 5222; expected HOST:PORT"),
        (
            lambda r: solve(r, TARGET, srdf=5),
            "srdf",
            "invalid srdf: 5; expected an SRDF file's path",
        ),
        (lambda r: Solver(None), "robot", "invalid robot: None; expected a Robot"),
        (
            lambda r: Solver(r, runtime=5),
            "runtime",
            "invalid runtime: 5; expected a runtime object (mmagents.runtimes), or None",
        ),
        (
            lambda r: Scene.from_dict(None),
            "scene",
            "invalid scene: None; expected a table of box, sphere, cylinder lists",
        ),
        (lambda r: Scene.from_dict([]), "scene", "invalid scene: []; expected a table of box"),
        (lambda r: Scene.from_dict({1: []}), "scene", "invalid scene: '1'; expected tables of box"),
        (
            lambda r: Scene.load(None),
            "scene",
            "invalid scene file: None; expected a path to a TOML file",
        ),
        (lambda r: Scene.loads(None), "scene", "invalid scene: None; expected a scene file's text"),
        (lambda r: Scene(5), "scene", "invalid scene: 5; expected obstacles"),
        (lambda r: Scene([5]), "scene", "invalid scene: 5; expected an Obstacle"),
        (lambda r: Scene().add(["box"]), "scene", "invalid scene object: ['box']; expected one of"),
        *(
            (
                (lambda r, v=value: Robot.from_urdf(v)),
                "path",
                f"invalid path: {value!r}; expected a URDF file's path (a str or a pathlib.Path",
            )
            for value in (None, 5, [], b"<robot/>")
        ),
        (lambda r: Robot.load(None), "robot", "invalid robot: None; expected a bundled robot's"),
        (
            lambda r: Robot.from_urdf(r.urdf_path, ee_frame=5),
            "ee_frame",
            "invalid ee_frame: 5; expected a frame's name (a str), or None",
        ),
        (
            lambda r: Robot.load("robuter_ulm", mobile_base="no"),
            "mobile_base",
            "invalid mobile_base: 'no'; expected True or False",
        ),
        (
            lambda r: solve_many("robuter_ulm", [(1, 2, 3)]),
            "robot",
            "invalid robot: 'robuter_ulm'; expected a Robot",
        ),
        (
            lambda r: solve_many(r, 5),
            "specs",
            "invalid specs: 5; expected an iterable of SolveSpec",
        ),
        (
            lambda r: solve_many(r, [1, 2]),
            "specs",
            "invalid specs: 1; expected SolveSpecs (SolveSpec.from_user_units makes one)",
        ),
        (
            lambda r: solve_many(r, [SolveSpec.from_user_units(r, TARGET)], broken=5),
            "broken",
            "invalid broken: 5; expected",
        ),
        (
            lambda r: _solver_solve(r, (1, 2, 3)),
            "spec",
            "invalid spec: (1, 2, 3); expected a SolveSpec (SolveSpec.from_user_units makes one)",
        ),
        (
            lambda r: solve(r, TARGET, bogus=1),
            "option",
            "invalid option: 'bogus'; expected one of: runtime, record_trace, round_timeout, "
            "xmpp, remote_agents, team, password, ca, insecure, epsilon, max_iterations, "
            "restarts, seed, orientation, epsilon_rot, pose_weight, free_axis, scene, margin, "
            "self_collision, srdf",
        ),
        (
            lambda r: SolveSpec.from_user_units(r, TARGET, bogus=1),
            "option",
            "invalid option: 'bogus'; expected one of: epsilon, max_iterations, restarts, seed, "
            "orientation, epsilon_rot, pose_weight, free_axis, scene, margin, self_collision, "
            "srdf",
        ),
        (
            lambda r: World.of(None, WorldSpec.of()),
            "robot",
            "invalid robot: None; expected a Robot",
        ),
        (
            lambda r: World.of("ur5", WorldSpec.of()),
            "robot",
            "invalid robot: 'ur5'; expected a Robot",
        ),
        (
            lambda r: solve_many(r, [SolveSpec.from_user_units(r, TARGET)], progress=5),
            "progress",
            "invalid progress: 5; expected None or a function of (done, total)",
        ),
    ],
)
def test_each_public_entry_point_names_its_argument(robuter_ulm, call, field, message) -> None:
    # On dcfe413: AttributeError, TypeError or Boost.Python.ArgumentError, naming nothing.
    with pytest.raises(MMAgentsError) as caught:
        call(robuter_ulm)
    assert caught.value.field == field
    assert str(caught.value).startswith(message), str(caught.value)


def test_numpy_numbers_are_numbers(robuter_ulm) -> None:
    scene = Scene()
    box = scene.add("box", size=np.ones(3) * 100, position=np.array([3000, 0, 0]), rpy=np.zeros(3))
    ball = scene.add("sphere", radius=np.int64(5), position=[np.float32(3000), 500, 0])
    assert box.dimensions == (0.1, 0.1, 0.1) and ball.dimensions == (0.005,)
    solution = solve(
        robuter_ulm,
        np.array(TARGET),
        epsilon=np.float32(5),
        max_iterations=np.int64(3),
        margin=np.int64(10),
        seed=np.int32(0),
        scene=scene,
    )
    assert solution.iterations == 3
    assert solution.epsilon_mm == 5.0


# --- item 16: what was accepted silently ---------------------------------------------------


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--epsilon-rot", "2"],
            "invalid --epsilon-rot: 2.0; expected none without --rpy or --quat (a pose target)",
        ),
        (
            ["--pose-weight", "100"],
            "invalid --pose-weight: 100.0; expected none without --rpy or --quat (a pose target)",
        ),
        (
            ["--xmpp", "127.0.0.1:5222"],
            "invalid --xmpp: '127.0.0.1:5222'; expected no XMPP server unless the runtime is "
            "'spade' (local agents need none)",
        ),
        (
            ["--remote-agents"],
            "invalid --remote-agents: True; expected False unless the runtime is 'spade'",
        ),
    ],
    ids=["epsilon-rot", "pose-weight", "xmpp", "remote-agents"],
)
def test_options_that_would_be_ignored_are_refused(args, message) -> None:
    _one_error_line(run_cli("solve-target", "--task", "1", *args), message)


def test_spade_options_that_other_options_make_it_ignore_are_refused(tmp_path) -> None:
    password = tmp_path / "password"
    password.write_text("secret\n")
    spade = ("solve-target", "--task", "1", "--runtime", "spade")
    _one_error_line(
        run_cli(*spade, "--team", "t"),
        "invalid --team: 't'; expected no team name unless the agents are served elsewhere "
        "(remote_agents)",
    )
    _one_error_line(
        run_cli(*spade, "--password-file", str(password)),
        f"invalid --password-file: '{password}'; expected none without --xmpp HOST:PORT (an "
        "embedded server makes its own password)",
    )
    from mmagents import Robot, solve
    from mmagents.foundation.errors import InvalidInput

    robot = Robot.load("robuter_ulm")
    with pytest.raises(InvalidInput, match=r"^invalid password: '\(given\)'; expected no "):
        solve(robot, (-2408, -108, 1472), runtime="spade", password="secret")


def test_a_pose_target_takes_its_options() -> None:
    completed = run_cli(
        "solve-target", "--task", "1", "--rpy", "0", "0", "0", "--epsilon-rot", "2",
        "--pose-weight", "100", "--max-iterations", "1", "--json",
    )  # fmt: skip
    assert completed.returncode == 0, completed.stderr
    summary = json.loads(completed.stdout)
    assert (summary["epsilon_rot_deg"], summary["pose_weight_mm_per_rad"]) == (2.0, 100.0)


@pytest.mark.parametrize("value", ["", "   "], ids=["empty", "blank"])
def test_an_empty_platform_password_is_refused_before_any_work(value) -> None:
    import os
    import subprocess
    import sys

    environment = {**os.environ, "MMAGENTS_XMPP_PASSWORD": value}
    completed = subprocess.run(
        [sys.executable, "-m", "mmagents", "solve-target", "--task", "1", "--runtime", "spade",
         "--xmpp", "127.0.0.1:9"],
        capture_output=True, text=True, timeout=120, check=False, env=environment,
    )  # fmt: skip
    # On dcfe413: "cannot reach the XMPP server" (an empty one was tried), or, with a server,
    # "invalid --password" (an option solve-target does not have); a blank one was sent.
    _one_error_line(
        completed,
        f"invalid $MMAGENTS_XMPP_PASSWORD: {' '.join(repr(value).split())}; expected the "
        "accounts' password for "
        "--xmpp 127.0.0.1:9, not empty (or --password-file FILE)",
    )


SRDF = (
    '<robot name="robuter_ulm">'
    '<disable_collisions link1="base_link" link2="{link}" reason="Adjacent"/></robot>'
)


def test_an_srdf_naming_links_the_robot_lacks_is_refused(tmp_path) -> None:
    room = tmp_path / "room.toml"
    room.write_text(ROOM)
    srdf = tmp_path / "robot.srdf"
    srdf.write_text(SRDF.format(link="no_such_link"))
    completed = run_cli("solve-target", "--task", "1", "--scene", str(room), "--srdf", str(srdf))
    _one_error_line(
        completed,
        f"invalid --srdf: '{srdf}'; expected an SRDF of robuter_ulm's links ('no_such_link' is "
        "none of them; they are: world, base_link, ulm_link1, ulm_link2, ulm_link3, ulm_link4, "
        "ulm_link5, ulm_link6, ulm_tool, wheel_left, wheel_right)",
    )
    robot = Robot.load("robuter_ulm")
    with pytest.raises(InvalidInput, match="'no_such_link' is none of them") as caught:
        solve(robot, TARGET, scene=Scene(), srdf=srdf, max_iterations=1)
    assert caught.value.field == "srdf"
    srdf.write_text(SRDF.format(link="ulm_link1"))
    valid = solve(robot, TARGET, scene=Scene(), srdf=srdf, self_collision=False, max_iterations=1)
    assert valid.iterations == 1


@pytest.fixture(scope="module")
def app_server():
    from tests.test_app import AppServer

    server = AppServer()
    yield server
    server.close()


@pytest.mark.parametrize("field", ["self_collision", "mobile_base"])
def test_the_apps_query_flags_are_true_or_false(app_server, field) -> None:
    crate = "[[box]]\nsize = [100, 100, 100]\nposition = [3000, 0, 0]\n"
    params = {"scene_text": crate, field: "maybe"}
    refused = app_server.client.get("/api/scene.html", params=params)
    # On dcfe413: 200, "maybe" read as true (self_collision) or false (mobile_base).
    assert refused.status_code == 400
    assert refused.headers["X-Error-Field"] == field
    assert refused.json()["error"] == f"invalid {field}: 'maybe'; expected true or false"
    robot = str(third_party_path("ur5")) if field == "mobile_base" else "robuter_ulm"
    for value in ("true", "false", ""):
        shown = app_server.client.get(
            "/api/scene.html", params={"scene_text": crate, "robot": robot, field: value}
        )
        assert shown.status_code == 200, shown.text


def test_numpy_whole_numbers_become_ints(robuter_ulm) -> None:
    spec = SolveSpec.from_user_units(
        robuter_ulm, TARGET, max_iterations=np.int64(3), seed=np.int32(2), restarts=np.int8(1)
    )
    assert (spec.max_iterations, spec.seed, spec.restarts) == (3, 2, 1)
    assert {type(v) for v in (spec.max_iterations, spec.seed, spec.restarts)} == {int}
    with pytest.raises(InvalidInput, match=r"invalid max_iterations: np.True_; expected a whole"):
        SolveSpec.from_user_units(robuter_ulm, TARGET, max_iterations=np.True_)


def test_a_password_of_the_wrong_type_is_not_shown_in_the_error(robuter_ulm) -> None:
    for secret in (b"MyS3cretBytes", 271828):
        with pytest.raises(InvalidInput) as refused:
            solve(
                robuter_ulm,
                (-2408, -108, 1472),
                runtime="spade",
                xmpp="127.0.0.1:9",
                password=secret,
            )
        assert str(refused.value) == (
            f"invalid password: '(a {type(secret).__name__})'; expected a str, or None"
        )
        assert "MyS3cretBytes" not in str(refused.value) and "271828" not in str(refused.value)


@pytest.mark.parametrize("address", ["::1:5222", "[::1]:5222", "fe80::1:5222"])
def test_an_ipv6_xmpp_address_is_one_line(address) -> None:
    import os

    environment = {**os.environ, "MMAGENTS_XMPP_PASSWORD": "a-platform-password"}
    args = ("solve-target", "--task", "1", "--runtime", "spade", "--xmpp", address)
    done = run_cli(*args, env=environment)
    _one_error_line(
        done,
        f"invalid --xmpp: '{address}'; expected HOST:PORT with a host name or an IPv4 address "
        "(not IPv6)",
    )


def _chain_urdf(path, joints: int, kind: str = "revolute"):
    """A chain of ``joints`` joints of ``kind``, 1 mm apart, ending in a link named 'e'."""
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind != "fixed" else ""
    parts = ['<robot name="chain">', '<link name="l0"/>']
    for i in range(1, joints + 1):
        child = "e" if i == joints else f"l{i}"
        parts.append(f'<link name="{child}"/>')
        parts.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{i - 1}"/><child link="{child}"/>'
            f'<origin xyz="0 0 0.001"/><axis xyz="0 0 1"/>{limit}</joint>'
        )
    path.write_text("".join(parts) + "</robot>")
    return path


@pytest.mark.parametrize(
    ("joints", "kind", "problem"),
    [
        (5000, "fixed", "it has 5001 links, more than the 1000 allowed"),
        (300, "revolute", "it has 300 moving joints, more than the 200 allowed"),
    ],
    ids=["5000-fixed-links", "300-moving-joints"],
)
def test_a_urdf_too_large_to_load_safely_is_one_line(tmp_path, joints, kind, problem) -> None:
    """Pinocchio's parser crashed the process on a 5,000-link chain; 300 joints took 2.8 GB."""
    urdf = _chain_urdf(tmp_path / "chain.urdf", joints, kind)
    done = run_cli("inspect", str(urdf), "--ee-frame", "e", bounded=True, timeout=120)
    _one_error_line(done, f"cannot load URDF {urdf}: {problem}")


def test_a_deeply_nested_srdf_is_one_line(tmp_path) -> None:
    """Pinocchio's SRDF reader crashed the process on a file nested 50,000 deep."""
    srdf = tmp_path / "deep.srdf"
    srdf.write_text("<robot>" + "<a>" * 50_000 + "</a>" * 50_000 + "</robot>")
    scene = tmp_path / "far.toml"
    scene.write_text("[[box]]\nsize = [100, 100, 100]\nposition = [3000, 3000, 0]\n")
    done = run_cli("solve-target", "--task", "3", "--scene", str(scene), "--srdf", str(srdf))
    _one_error_line(
        done, f"invalid --srdf: '{srdf}'; expected an SRDF file nested at most 32 elements deep"
    )
    from mmagents.scene.scene import srdf_root

    text = "<robot>" + "<group>" * 31 + "</group>" * 31 + "</robot>"
    assert srdf_root(text, "ok").tag == "robot"  # 32 levels: taken
    with pytest.raises(InvalidInput, match="nested at most 32"):
        srdf_root("<robot>" + "<g>" * 32 + "</g>" * 32 + "</robot>", "deep")


def test_a_round_timeout_past_a_day_is_one_line() -> None:
    _one_error_line(
        run_cli("solve-target", "--task", "3", "--round-timeout", "1e10"),
        "invalid --round-timeout: 10000000000.0; expected at most 86400 [s], or None",
    )


@pytest.mark.parametrize(
    ("start", "expected"),
    [
        (State((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), "a State of 6 joint values"),
        (State((0.0, 0.0, 0.0), (0.0,) * 9), "a State of 6 joint values"),
        (State(None, (0.0,) * 6), "a State with a base (x, y, theta)"),
        (State((0.0, 0.0, 0.0), (99.0,) * 6), "ulm_joint1 within its limits"),
        (State((math.nan, 0.0, 0.0), (0.0,) * 6), "a base of finite numbers"),
    ],
)
def test_a_spec_made_in_si_for_another_robot_is_refused_naming_its_start(
    robuter_ulm: Robot, start: State, expected: str
) -> None:
    """A SolveSpec built by hand is checked against the Solver's robot before it is solved."""
    spec = SolveSpec((-0.33, -0.63, 1.08), start)
    with Solver(robuter_ulm) as solver, pytest.raises(InvalidInput) as error:
        solver.solve(spec)
    assert error.value.field == "start" and expected in str(error.value)
    with pytest.raises(InvalidInput) as batch:
        solve_many(robuter_ulm, [spec])
    assert batch.value.field == "start"
