"""Malformed URDF files get an error that names the problem."""

from __future__ import annotations

import pytest

from mmagents.foundation.errors import UrdfError
from mmagents.robot.robot import Robot

LINKS = '<link name="a"/><link name="b"/>'
CASES = {
    "not xml": ('<robot name="x"><link name="a"', "not well-formed XML"),
    "wrong root": ("<robo/>", "root element is <robo>"),
    "no links": ('<robot name="x"/>', "no <link> element"),
    "duplicate link": (
        '<robot name="x"><link name="a"/><link name="a"/></robot>',
        "link names used twice: a",
    ),
    "bad joint type": (
        f'<robot name="x">{LINKS}<joint name="j" type="hinge"><parent link="a"/><child link="b"/></joint></robot>',
        "joint 'j' has type 'hinge'; valid types are: revolute",
    ),
    "missing child": (
        '<robot name="x"><link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="z"/></joint></robot>',
        "child link 'z', which is not a <link>",
    ),
    "revolute without limit": (
        f'<robot name="x">{LINKS}<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>',
        "revolute joint 'j' has no <limit",
    ),
    "inverted limit": (
        f'<robot name="x">{LINKS}<joint name="j" type="prismatic"><parent link="a"/><child link="b"/>'
        '<limit lower="1" upper="-1" effort="1" velocity="1"/></joint></robot>',
        "lower limit 1.0 above upper limit -1.0",
    ),
    "two roots": (f'<robot name="x">{LINKS}</robot>', "expected one root link, found 2: a, b"),
    "a prismatic joint's limits past 1e6 m": (
        f'<robot name="x">{LINKS}<joint name="j" type="prismatic"><parent link="a"/><child link="b"/>'
        '<limit lower="-1e300" upper="1e300" effort="1" velocity="1"/></joint></robot>',
        "prismatic joint 'j' has limits [-1e+300, 1e+300] m; expected limits within +-1e+06 m",
    ),
    "a nan limit": (
        f'<robot name="x">{LINKS}<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<limit lower="nan" upper="1" effort="1" velocity="1"/></joint></robot>',
        "joint 'j' has limits [nan, 1]; expected finite ones",
    ),
    "a loop": (
        f'<robot name="x">{LINKS}<joint name="j" type="fixed"><parent link="a"/><child link="b"/>'
        '</joint><joint name="k" type="fixed"><parent link="b"/><child link="a"/></joint></robot>',
        "expected one root link, found 0 (the joints make a loop)",
    ),
    "mimic of no joint": (
        f'<robot name="x">{LINKS}<joint name="j" type="continuous"><parent link="a"/>'
        '<child link="b"/><mimic joint="nope"/></joint></robot>',
        "joint 'j' mimics 'nope', which is not another <joint>",
    ),
    "mimic of itself": (
        f'<robot name="x">{LINKS}<joint name="j" type="continuous"><parent link="a"/>'
        '<child link="b"/><mimic joint="j"/></joint></robot>',
        "joint 'j' mimics 'j', which is not another <joint>",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_malformed_urdf_is_named(tmp_path, case: str) -> None:
    text, message = CASES[case]
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError, match=r"cannot load URDF .*robot\.urdf: ") as caught:
        Robot.from_urdf(path)
    assert message in str(caught.value)


def test_missing_file(tmp_path) -> None:
    with pytest.raises(UrdfError, match="no such file"):
        Robot.from_urdf(tmp_path / "absent.urdf")
