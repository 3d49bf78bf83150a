"""Hostile URDF files: entities, external DTDs, bombs, huge files, meshes from elsewhere."""

from __future__ import annotations

import warnings

import pytest

from mmagents import Robot, UrdfError
from mmagents.robot.meshes import MissingMeshWarning, resolve_mesh, visual_model

ARM = (
    '<link name="a"/><link name="b"><visual><geometry>{geometry}</geometry></visual></link>'
    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
    '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
)
STL = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n"


def _write(path, text: str):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "prolog",
    [
        '<!DOCTYPE robot [<!ENTITY secret SYSTEM "file:///etc/passwd">]>',  # XXE
        '<!DOCTYPE robot SYSTEM "http://127.0.0.1:9/robot.dtd">',  # external DTD
        "<!DOCTYPE robot ["
        + '<!ENTITY a "aaaaaaaaaa">'
        + "".join(f'<!ENTITY {chr(98 + i)} "{("&" + chr(97 + i) + ";") * 10}">' for i in range(8))
        + "]>",  # bomb
    ],
    ids=["external-entity", "external-dtd", "entity-bomb"],
)
def test_doctype_is_refused(tmp_path, prolog: str) -> None:
    entity = "&secret;" if "secret" in prolog else ("&i;" if "ENTITY a" in prolog else "")
    path = _write(tmp_path / "r.urdf", prolog + f'<robot name="x"><link name="a"/>{entity}</robot>')
    with pytest.raises(UrdfError, match="it has a DOCTYPE or an ENTITY declaration"):
        Robot.from_urdf(path)


def test_undeclared_entity_is_refused(tmp_path) -> None:
    path = _write(tmp_path / "r.urdf", '<robot name="&secret;"><link name="a"/></robot>')
    with pytest.raises(UrdfError, match="not well-formed XML: Entity 'secret' not defined"):
        Robot.from_urdf(path)


def test_huge_file_is_refused_unread(tmp_path) -> None:
    path = tmp_path / "huge.urdf"
    with open(path, "wb") as stream:
        stream.truncate(10_000_001)  # sparse: nothing to parse, and it is never read
    with pytest.raises(UrdfError, match="10000001 bytes, more than the 10000000 allowed"):
        Robot.from_urdf(path)


def test_too_many_elements_is_refused(tmp_path) -> None:
    links = "".join(f'<link name="l{i}"/>' for i in range(200_001))
    path = _write(tmp_path / "many.urdf", f'<robot name="x">{links}</robot>')
    with pytest.raises(UrdfError, match="200002 XML elements, more than the 200000 allowed"):
        Robot.from_urdf(path)


def test_deep_nesting_is_refused(tmp_path) -> None:
    path = _write(
        tmp_path / "deep.urdf", '<robot name="x">' + "<a>" * 300 + "</a>" * 300 + "</robot>"
    )
    with pytest.raises(UrdfError, match="not well-formed XML"):
        Robot.from_urdf(path)


def _robot_with_mesh(tmp_path, filename: str) -> Robot:
    urdf = _write(
        tmp_path / "robot" / "urdf" / "r.urdf",
        '<robot name="r">' + ARM.format(geometry=f'<mesh filename="{filename}"/>') + "</robot>",
    )
    return Robot.from_urdf(urdf)


@pytest.mark.parametrize(
    ("filename", "reason"),
    [
        ("../../outside/secret.stl", "outside the robot's folders"),
        ("{outside}/secret.stl", "outside the robot's folders"),
        ("file://{outside}/secret.stl", "outside the robot's folders"),
        ("package://robot/../../outside/secret.stl", "outside the robot's folders"),
        ("package://elsewhere/secret.stl", "not found"),
        ("http://127.0.0.1:9/secret.stl", "URLs are never fetched"),
        ("ftp://127.0.0.1:9/secret.stl", "URLs are never fetched"),
        ("../meshes/link.lnk.stl", "outside the robot's folders"),  # a symlink leading out
    ],
)
def test_meshes_outside_the_robot_are_not_read(tmp_path, filename: str, reason: str) -> None:
    outside = tmp_path / "outside"
    _write(outside / "secret.stl", STL)
    meshes = tmp_path / "robot" / "meshes"
    meshes.mkdir(parents=True)
    (meshes / "link.lnk.stl").symlink_to(outside / "secret.stl")
    robot = _robot_with_mesh(tmp_path, filename.format(outside=outside))
    with pytest.warns(MissingMeshWarning, match=reason):
        model = visual_model(robot)
    assert model.ngeoms == 0


@pytest.mark.parametrize(
    "filename", ["../meshes/ok.stl", "package://robot/meshes/ok.stl", "ok_here.stl"]
)
def test_meshes_inside_the_robot_are_read(tmp_path, filename: str) -> None:
    _write(tmp_path / "robot" / "meshes" / "ok.stl", STL)
    _write(tmp_path / "robot" / "urdf" / "ok_here.stl", STL)
    robot = _robot_with_mesh(tmp_path, filename)
    with warnings.catch_warnings():
        warnings.simplefilter("error", MissingMeshWarning)
        model = visual_model(robot)
    assert model.ngeoms == 1


def test_declared_package_dir_is_allowed(tmp_path) -> None:
    _write(tmp_path / "shared" / "parts" / "meshes" / "ok.stl", STL)
    robot = _robot_with_mesh(tmp_path, "package://parts/meshes/ok.stl")
    with pytest.warns(MissingMeshWarning, match="not found"):
        assert visual_model(robot).ngeoms == 0
    assert visual_model(robot, package_dirs=[tmp_path / "shared"]).ngeoms == 1


def test_resolve_mesh_never_touches_a_url(tmp_path) -> None:
    assert resolve_mesh("https://example.invalid/x.stl", tmp_path) == (
        None,
        "it is a URL, and URLs are never fetched",
    )
