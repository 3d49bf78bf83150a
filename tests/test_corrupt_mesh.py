"""A corrupt mesh in a robot's folder: the one-line warning a missing mesh gets, never a crash.

Three files coal's loader (assimp) cannot read: a garbage STL, a binary STL whose header
claims more triangles than it holds, a malformed COLLADA file; each referenced, as visual
and as collision geometry, by a small URDF of its own in a temporary folder. The CLI runs
in subprocesses; the app answers real requests.
"""

from __future__ import annotations

import struct
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from mmagents import Robot
from mmagents.robot.meshes import MissingMeshWarning, collision_model, visual_model
from mmagents.scene.collisions import World
from mmagents.scene.scene import WorldSpec
from tests.conftest import run_cli

_TRIANGLE = struct.pack("<12fH", *([0.0] * 3 + [0, 0, 0, 1, 0, 0, 0, 1, 0]), 0)
#: The bad files, and what assimp says of each.
CORRUPT = {
    "garbage.stl": (
        b"\x00\xffnot an stl at all\n" * 50,
        "Failed to determine STL storage representation for {path}.",
    ),
    "short.stl": (  # binary: an 80-byte header, 1,000 triangles claimed, one given
        b"x" * 80 + struct.pack("<I", 1000) + _TRIANGLE,
        "Failed to determine STL storage representation for {path}.",
    ),
    "bad.dae": (
        b'<?xml version="1.0"?><COLLADA version="1.4.1"><library_geometries><geometry id="g">'
        b'<mesh><source id="s"><float_array id="a" count="9">0 0 0 1 1</float_array>',
        "Unable to read file, malformed XML",
    ),
}
#: A mesh that reads well but has no convex hull (one flat triangle): checked as it is.
FLAT = b"x" * 80 + struct.pack("<I", 1) + _TRIANGLE
URDF = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base">
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <link name="arm">
    <visual><geometry><mesh filename="{mesh}"/></geometry></visual>
    <collision><geometry><mesh filename="{mesh}"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="arm"/><child link="tool"/><origin xyz="0.5 0 0"/>
  </joint>
</robot>
"""
SCENE = "[[box]]\nname = 'crate'\nsize = [100, 100, 100]\nposition = [0, 600, 300]\n"


def _robot(folder: Path, mesh: str, content: bytes | None) -> Path:
    """A URDF in ``folder`` whose arm is the mesh ``mesh`` (not written for None)."""
    folder.mkdir(parents=True, exist_ok=True)
    if content is not None:
        (folder / mesh).write_bytes(content)
    urdf = folder / f"{Path(mesh).stem}.urdf"
    urdf.write_text(URDF.format(mesh=mesh))
    return urdf


def _reason(tmp_path: Path, mesh: str) -> str:
    return CORRUPT[mesh][1].format(path=(tmp_path / mesh).resolve())


def _warning(mesh: str, reason: str, shown: str) -> str:
    return f"warning: arm: mesh {mesh!r} not used ({reason}); {shown}"


BODY, VISUAL = "that body is not checked", "that visual is not shown"


@pytest.fixture
def scene_file(tmp_path: Path) -> Path:
    path = tmp_path / "room.toml"
    path.write_text(SCENE)
    return path


@pytest.mark.parametrize("mesh", sorted(CORRUPT))
def test_the_geometry_leaves_a_corrupt_mesh_out_with_a_warning(tmp_path: Path, mesh: str) -> None:
    robot = Robot.from_urdf(_robot(tmp_path, mesh, CORRUPT[mesh][0]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        collision, visual = collision_model(robot), visual_model(robot)
    reason = f"it cannot be read: {_reason(tmp_path, mesh)}"
    assert [(w.category, str(w.message)) for w in caught] == [
        (MissingMeshWarning, f"arm: mesh {mesh!r} not used ({reason}); {BODY}"),
        (MissingMeshWarning, f"arm: mesh {mesh!r} not used ({reason}); {VISUAL}"),
    ]
    assert [o.name for o in collision.geometryObjects] == ["base_0"]
    assert [o.name for o in visual.geometryObjects] == ["base_0"]


def test_a_mesh_without_a_hull_is_checked_as_it_is(tmp_path: Path) -> None:
    robot = Robot.from_urdf(_robot(tmp_path, "flat.stl", FLAT))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        world = World.of(robot, WorldSpec.of(None, self_collision=True))
    assert world.labels == ["base", "arm"]
    assert type(world.geometry.geometryObjects[1].geometry).__name__ == "BVHModelOBBRSS"


@pytest.mark.parametrize("mesh", sorted(CORRUPT))
def test_inspect_warns_in_one_line_as_for_a_missing_mesh(tmp_path: Path, mesh: str) -> None:
    result = run_cli("inspect", str(_robot(tmp_path, mesh, CORRUPT[mesh][0])))
    assert result.returncode == 0, result.stderr
    reason = f"it cannot be read: {_reason(tmp_path, mesh)}"
    assert result.stderr.splitlines() == [_warning(mesh, reason, BODY)]
    assert "collision bodies (1, on 1 links): base\n" in result.stdout
    missing = run_cli("inspect", str(_robot(tmp_path / "missing", mesh, None)))
    assert missing.returncode == 0
    assert missing.stderr.splitlines() == [_warning(mesh, "not found", BODY)]
    assert missing.stdout.replace(str(tmp_path / "missing"), "") == result.stdout.replace(
        str(tmp_path), ""
    )


@pytest.mark.parametrize("mesh", sorted(CORRUPT))
def test_view_html_warns_and_writes_the_page(tmp_path: Path, mesh: str, scene_file: Path) -> None:
    urdf = _robot(tmp_path, mesh, CORRUPT[mesh][0])
    reason = f"it cannot be read: {_reason(tmp_path, mesh)}"
    plain = run_cli("view", str(urdf), "--html", str(tmp_path / "plain.html"))
    assert plain.returncode == 0, plain.stderr
    assert plain.stderr.splitlines() == [_warning(mesh, reason, VISUAL)]
    scened = run_cli(
        "view", str(urdf), "--html", str(tmp_path / "scene.html"), "--scene", str(scene_file)
    )
    assert scened.returncode == 0, scened.stderr
    assert scened.stderr.splitlines() == [
        _warning(mesh, reason, BODY),
        _warning(mesh, reason, VISUAL),
    ]
    for page in ("plain.html", "scene.html"):
        assert (tmp_path / page).read_text().lstrip().startswith("<!DOCTYPE html>")


@pytest.mark.parametrize("mesh", sorted(CORRUPT))
def test_solve_target_in_a_scene_warns_and_solves(
    tmp_path: Path, mesh: str, scene_file: Path
) -> None:
    urdf = _robot(tmp_path, mesh, CORRUPT[mesh][0])
    html = tmp_path / "solve.html"
    result = run_cli(
        "solve-target", "--robot", str(urdf), "--target", "300", "300", "100",
        "--scene", str(scene_file), "--html", str(html), "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    reason = f"it cannot be read: {_reason(tmp_path, mesh)}"
    assert result.stderr.splitlines() == [
        _warning(mesh, reason, BODY),
        _warning(mesh, reason, VISUAL),
    ]
    assert '"min_distance_mm": ' in result.stdout
    assert html.read_text().lstrip().startswith("<!DOCTYPE html>")


def test_solve_target_with_a_flat_mesh_checks_it(tmp_path: Path, scene_file: Path) -> None:
    urdf = _robot(tmp_path, "flat.stl", FLAT)
    result = run_cli(
        "solve-target", "--robot", str(urdf), "--target", "300", "300", "100",
        "--scene", str(scene_file), "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""


# --- the app ---------------------------------------------------------------------------

httpx = pytest.importorskip("httpx")
pytest.importorskip("starlette")


def test_the_app_answers_with_a_corrupt_mesh_never_a_500(tmp_path: Path) -> None:
    process = subprocess.Popen(
        [sys.executable, "-m", "mmagents", "app", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout is not None
        url = process.stdout.readline().split()[2]
        with httpx.Client(base_url=url, timeout=120) as client:
            for mesh in sorted(CORRUPT):
                urdf = str(_robot(tmp_path / Path(mesh).stem, mesh, CORRUPT[mesh][0]))
                solved = client.post(
                    "/api/solve",
                    json={"robot": urdf, "target": "300 300 100", "scene_text": SCENE},
                    headers={"X-Page": mesh},
                )
                assert solved.status_code == 200, solved.text
                assert solved.json()["min_distance_mm"] > 0
                run = solved.headers["X-Run"]
                animation = client.get(f"/api/runs/{run}/animation.html")
                assert animation.status_code == 200, animation.text
                assert animation.headers["content-type"].startswith("text/html")
                scene = client.get("/api/scene.html", params={"robot": urdf, "scene_text": SCENE})
                assert scene.status_code == 200, scene.text
                assert scene.text.lstrip().startswith("<!DOCTYPE html>")
    finally:
        process.terminate()
        _, stderr = process.communicate(timeout=30)
    assert "Traceback" not in stderr and "ValueError" not in stderr
    lines = set(stderr.splitlines())
    for mesh in sorted(CORRUPT):
        reason = f"it cannot be read: {_reason(tmp_path / Path(mesh).stem, mesh)}"
        assert {_warning(mesh, reason, BODY), _warning(mesh, reason, VISUAL)} <= lines
