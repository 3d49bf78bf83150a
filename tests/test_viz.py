"""The meshcat viewer: headless scenes, HTML export, Chromium rendering, optional import."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess
import sys
import tempfile
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from mmagents import Robot, paper_task, solve

meshcat = pytest.importorskip("meshcat")  # the [viz] extra; make test installs it
umsgpack = pytest.importorskip("umsgpack")

from mmagents.viz import MissingMeshWarning, Viewer  # noqa: E402
from tests.conftest import run_cli, third_party_path  # noqa: E402


def commands(html: str) -> list[dict]:
    """The meshcat commands a static page replays, decoded from their base64 msgpack."""
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


@pytest.fixture(scope="module")
def task3(robuter):
    task = paper_task(3)
    return task, solve(robuter, task.target, task.configuration, task.base)


def _listening_addresses(port: int) -> set[str]:
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.rsplit(":", 1)
            if state == "0A" and int(hex_port, 16) == port:
                found.add(address)
    return found


def test_exported_html_holds_geometry_and_frames(robuter, task3, tmp_path) -> None:
    task, solution = task3
    with Viewer(robuter) as viewer:
        web_port = int(viewer.url.split(":")[2].split("/")[0])
        zmq_port = int(viewer.viewer.window.zmq_url.rsplit(":", 1)[1])
        # The server listens on 127.0.0.1 only, for the page and for its control socket.
        assert _listening_addresses(web_port) == {"0100007F"}
        assert _listening_addresses(zmq_port) == {"0100007F"}
        frames = viewer.play(solution, task.target)
        path = tmp_path / "task3.html"
        viewer.save_html(path)
    html = path.read_text()
    assert frames == 300  # 728 states, subsampled evenly
    decoded = commands(html)
    objects = {c["path"] for c in decoded if c["type"] == "set_object"}
    links = {
        "base_link",
        "ulm_link1",
        "ulm_link2",
        "ulm_link3",
        "ulm_link4",
        "ulm_link5",
        "ulm_link6",
    }
    assert {f"/meshcat/robuter_ulm/visuals/{name}_0" for name in links} <= objects
    assert {
        "/meshcat/mmagents/target",
        "/meshcat/mmagents/path",
        "/meshcat/mmagents/label",
    } <= objects
    (animation,) = [c for c in decoded if c["type"] == "set_animation"]
    tracks = {a["path"]: a["clip"]["tracks"] for a in animation["animations"]}
    base_track = tracks["/meshcat/robuter_ulm/visuals/base_link_0"]
    assert all(len(track["keys"]) == frames for track in base_track)
    # The last frame puts the base where the solution ends.
    position = next(t for t in base_track if t["name"] == ".position")["keys"][-1]["value"]
    assert position[:2] == pytest.approx([v / 1000 for v in solution.base[:2]], abs=1e-9)
    assert "f_Obj 3114.805 mm \u2192 2.089 mm" in html
    assert "<script" in html and "http://" not in html.split("<body")[1][:2000]  # self-contained


def test_missing_mesh_is_a_warning(tmp_path) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        '<robot name="arm"><link name="a"><visual><geometry><mesh filename="meshes/gone.stl"/>'
        '</geometry></visual></link><link name="b"><visual><geometry><box size="0.1 0.1 0.1"/>'
        '</geometry></visual></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    robot = Robot.from_urdf(urdf)
    with (
        pytest.warns(MissingMeshWarning, match=r"mesh 'meshes/gone.stl' not used \(not found\)"),
        Viewer(robot) as viewer,
    ):
        html = viewer.html()
    objects = {c["path"] for c in commands(html) if c["type"] == "set_object"}
    assert objects == {"/meshcat/arm/visuals/b_0"}


def test_package_meshes_of_a_third_party_robot() -> None:
    robot = Robot.from_urdf(third_party_path("ur5"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", MissingMeshWarning)
        with Viewer(robot) as viewer:
            html = viewer.html()
    meshes = [c for c in commands(html) if c["type"] == "set_object" and "visuals" in c["path"]]
    assert len(meshes) >= 7
    assert all(m["object"]["object"]["type"] == "_meshfile_object" for m in meshes)
    assert {m["object"]["object"]["format"] for m in meshes} == {"dae"}


def test_solver_runs_without_meshcat() -> None:
    code = (
        "import sys; sys.modules['meshcat'] = None\n"
        "from mmagents import Robot, solve\n"
        "from mmagents.foundation.errors import MMAgentsError\n"
        "robot = Robot.load('robuter_ulm')\n"
        "print(solve(robot, (-330, -630, 1080)).status.value)\n"
        "from mmagents.viz import Viewer\n"
        "try:\n    Viewer(robot)\nexcept MMAgentsError as exc:\n    print(exc)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    ).stdout
    assert out.splitlines()[0] in ("reached", "no_improving_move")
    assert "pip install 'mmagents[viz]'" in out.splitlines()[1]


def test_cli_view_without_meshcat_says_how_to_install(tmp_path) -> None:
    code = (
        "import sys; sys.modules['meshcat'] = None\n"
        "sys.argv = ['mmagents', 'view', 'robuter_ulm', '--html', sys.argv[1]]\n"
        "from mmagents.cli.main import main; main()\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path / "x.html")],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 2
    assert (
        done.stderr.strip()
        == "error: the viewer needs meshcat, which is not installed: pip install 'mmagents[viz]'"
    )
    assert not (tmp_path / "x.html").exists()


def _screenshot(html: Path, png: Path) -> np.ndarray:
    import matplotlib.image

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    assert chromium, (
        "Chromium is needed for this test: make test installs Debian's chromium package"
    )
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                chromium,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                f"--user-data-dir={profile}",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--window-size=800,600",
                "--virtual-time-budget=4000",
                f"--screenshot={png}",
                html.as_uri(),
            ],
            capture_output=True,
            timeout=120,
            check=True,
        )
    return (matplotlib.image.imread(png)[:, :, :3] * 255).astype(int)


def test_chromium_renders_the_robot(robuter, tmp_path) -> None:
    state = robuter.state((0, 60, 0, 0, 32, 0))
    pages = {}
    with Viewer(robuter) as viewer:
        viewer.show(state)
        viewer.frame_view(
            [robuter.dkm(configuration=(0, 60, 0, 0, 32, 0)), (500, 400, 0), (-500, -400, 0)]
        )
        viewer.save_html(tmp_path / "robot.html")
        viewer.viewer[robuter.name].set_property("visible", False)
        viewer.save_html(tmp_path / "empty.html")
    for name in ("robot", "empty"):
        pages[name] = _screenshot(tmp_path / f"{name}.html", tmp_path / f"{name}.png")
    robot, empty = pages["robot"], pages["empty"]
    assert robot.shape == (600, 800, 3)
    assert robot.std() > 10  # not a blank page
    changed = np.abs(robot - empty).sum(axis=2) > 30
    assert changed.mean() > 0.01  # the robot covers a visible part of the view
    red, green, blue = robot[..., 0], robot[..., 1], robot[..., 2]
    orange = (red > 170) & (green > 60) & (green < 170) & (blue < 90)  # the arm's orange links
    grey = (abs(red - green) < 12) & (abs(green - blue) < 16) & (red > 60) & (red < 200)  # the base
    assert (orange & changed).sum() > 200 and (orange & ~changed).sum() == 0
    assert (grey & changed).sum() > 500
    rows, cols = np.nonzero(changed)
    assert 100 < cols.mean() < 700 and 50 < rows.mean() < 550  # in the picture, not at its edge
    assert Counter(map(tuple, empty.reshape(-1, 3)[::97])).most_common(1)[0][1] < 0.5 * len(
        empty.reshape(-1, 3)[::97]
    )


def test_server_ignores_a_mmagents_folder_in_the_working_directory(
    robuter, tmp_path, monkeypatch
) -> None:
    # From a source checkout's root, ./mmagents/ must not shadow the installed package in the
    # server's process (a plain install has no mmagents.robots there).
    decoy = tmp_path / "mmagents"
    decoy.mkdir()
    (decoy / "__init__.py").write_text("raise ImportError('the checkout folder was imported')\n")
    monkeypatch.chdir(tmp_path)
    with Viewer(robuter) as viewer:
        assert viewer.url.startswith("http://127.0.0.1:")


def test_server_failure_names_its_cause(robuter, monkeypatch) -> None:
    import mmagents.viz.viewer as viz

    monkeypatch.setattr(viz, "SERVER_MODULE", "mmagents.no_such_server")
    with pytest.raises(
        viz.ViewerUnavailable, match=r"did not start: .*No module named mmagents.no_such_server"
    ):
        Viewer(robuter)


def test_the_scene_is_drawn_where_it_stands(robuter, task3, tmp_path) -> None:
    """Each obstacle a node of its own, its size in metres, placed at its centre (and a
    cylinder turned from meshcat's y onto its own z)."""
    from mmagents import Scene

    task, solution = task3
    scene = Scene()
    scene.add("box", size=[500, 800, 40], position=[450, 0, -100], name="table")
    scene.add("cylinder", radius=60, length=400, position=[0, 700, 200])
    with Viewer(robuter) as viewer:
        viewer.show_scene(scene)
        viewer.play(solution, task.target)
        path = tmp_path / "scene.html"
        viewer.save_html(path)
    decoded = commands(path.read_text())
    objects = {c["path"]: c for c in decoded if c["type"] == "set_object"}
    transforms = {c["path"]: c["matrix"] for c in decoded if c["type"] == "set_transform"}
    box = objects["/meshcat/mmagents/scene/1"]["object"]["geometries"][0]
    assert (box["type"], box["width"], box["height"], box["depth"]) == (
        "BoxGeometry",
        0.5,
        0.8,
        0.04,
    )
    placed = np.array(transforms["/meshcat/mmagents/scene/1"]).reshape(4, 4).T
    np.testing.assert_allclose(placed[:3, 3], [0.45, 0.0, -0.1], atol=1e-9)
    cylinder = np.array(transforms["/meshcat/mmagents/scene/2"]).reshape(4, 4).T
    np.testing.assert_allclose(cylinder[:3, 3], [0.0, 0.7, 0.2], atol=1e-9)
    np.testing.assert_allclose(cylinder[:3, :3] @ [0, 1, 0], [0, 0, 1], atol=1e-9)


def test_view_draws_a_start_in_collision_in_red(robuter, tmp_path) -> None:
    """``mmagents view --scene``: the scene, and the two bodies at fault red, named."""
    start = robuter.effector(robuter.state([0, 60, 0, 0, 32, 0], [0, 0, 0])) * 1000
    room = tmp_path / "room.toml"
    room.write_text(
        f"[[box]]\nname = 'crate'\nsize = [200, 200, 200]\nposition = {start.tolist()}\n"
    )
    page = tmp_path / "view.html"
    config = ["--config", "0", "60", "0", "0", "32", "0", "--scene", str(room)]
    shown = run_cli("view", "robuter_ulm", *config, "--html", str(page))
    assert shown.returncode == 0, shown.stderr
    assert shown.stderr.startswith("in collision: ulm_link6 with box 'crate' (")
    blobs = re.findall(
        r'"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', page.read_text()
    )
    drawn = [c for c in map(base64.b64decode, blobs) if b"mmagents/contact/" in c]
    assert len(drawn) == 4 and sum(b"\xce\x00\xe0\x20\x20" in c for c in drawn) == 2  # red
    clear = run_cli("view", "robuter_ulm", "--scene", str(room), "--html", str(page))
    assert clear.returncode == 0 and "in collision" not in clear.stderr  # the default start
