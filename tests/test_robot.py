"""Robot loading and the DKM, checked against the paper and independent computations."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yourdfpy

from mmagents.foundation.errors import (
    AmbiguousFrame,
    FrameNotFound,
    InvalidInput,
    RobotNotFound,
    UrdfError,
)
from mmagents.problem.paper import PAPER_TASKS
from mmagents.robot.robot import Robot
from mmagents.robots import example_robot_data
from tests.conftest import THIRD_PARTY, third_party_path


@pytest.mark.parametrize("task", PAPER_TASKS, ids=lambda t: f"task{t.number}")
def test_table2_f_obj_init_within_0_01_mm(robuter: Robot, task) -> None:
    ours = robuter.f_obj(task.target, task.base, task.configuration)
    assert abs(ours - task.f_obj_init) < 0.01


def test_robuter_structure(robuter: Robot) -> None:
    assert robuter.joint_names == tuple(f"ulm_joint{i}" for i in range(1, 7))
    assert all(j.kind == "revolute" for j in robuter.joints)
    assert robuter.base is not None and robuter.base.idx_q == 0 and not robuter.base.added
    assert robuter.ee_frame == "ulm_tool"
    assert robuter.model.nq == 10 and robuter.model.nv == 9
    assert robuter.passive_joints == ()


def _axis_rotation(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    k = np.asarray(axis, dtype=float)
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew


def _hand_chain_robuter(base_mm_deg: np.ndarray, q_deg: np.ndarray) -> np.ndarray:
    """RobuTER/ULM effector [mm], composed by hand from the dimensions in robots/README.md."""
    x, y, theta = base_mm_deg
    rotation = _axis_rotation((0, 0, 1), math.radians(theta))
    position = np.array([x, y, 0.0])
    steps = [
        ((122.0345, 0, 440.0), (0, 0, 1)),
        ((0, 0, 504.6266), (0, -1, 0)),
        ((0, 0, -397.5863), (0, -1, 0)),
        ((100.0, 0, 0), (1, 0, 0)),
        ((107.9416, 0, 0), (0, 1, 0)),
        ((60.0, 0, 0), (1, 0, 0)),
    ]
    for (offset, axis), angle in zip(steps, np.radians(q_deg), strict=True):
        position = position + rotation @ np.asarray(offset)
        rotation = rotation @ _axis_rotation(axis, angle)
    return position + rotation @ np.array([47.4786, 0, 0])


def test_dkm_matches_hand_composed_chain(robuter: Robot) -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = rng.uniform(-120, 120, size=6)
        base = np.array([*rng.uniform(-3000, 3000, size=2), rng.uniform(-180, 180)])
        np.testing.assert_allclose(robuter.dkm(base, q), _hand_chain_robuter(base, q), atol=1e-9)


def _world_T_base(base_si: tuple[float, float, float] | None) -> np.ndarray:
    transform = np.eye(4)
    if base_si is not None:
        x, y, theta = base_si
        transform[:3, :3] = _axis_rotation((0, 0, 1), theta)
        transform[:3, 3] = (x, y, 0.0)
    return transform


def _yourdfpy_effector(urdf: yourdfpy.URDF, robot: Robot, state) -> np.ndarray:
    """Effector [m] by yourdfpy's own forward kinematics (it holds planar joints fixed)."""
    urdf.update_cfg(dict(zip(robot.joint_names, state.joints, strict=True)))
    root_T_ee = urdf.get_transform(frame_to=robot.ee_frame, frame_from=urdf.base_link)
    return (_world_T_base(state.base) @ root_T_ee)[:3, 3]


def _random_state(robot: Robot, rng: np.random.Generator):
    joints = []
    for joint in robot.joints:
        lower, upper = (
            (-math.pi, math.pi) if joint.kind == "continuous" else (joint.lower, joint.upper)
        )
        joints.append(float(rng.uniform(lower, upper)))
    base = None
    if robot.base is not None:  # x, y [m] within 2 m, any heading
        base = tuple(rng.uniform((-2, -2, -math.pi), (2, 2, math.pi)).tolist())
    from mmagents.robot.joints import State

    return State(base=base, joints=tuple(joints))


def _compare_with_yourdfpy(robot: Robot, path, seed: int) -> None:
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    rng = np.random.default_rng(seed)
    for _ in range(25):
        state = _random_state(robot, rng)
        np.testing.assert_allclose(
            robot.effector(state), _yourdfpy_effector(urdf, robot, state), atol=1e-9
        )


def test_robuter_dkm_matches_yourdfpy(robuter: Robot) -> None:
    _compare_with_yourdfpy(robuter, robuter.urdf_path, seed=1)


@pytest.mark.parametrize("key", sorted(THIRD_PARTY))
@pytest.mark.parametrize("mobile_base", [False, True], ids=["fixed", "planar-base"])
def test_third_party_dkm_matches_yourdfpy(key: str, mobile_base: bool) -> None:
    robot = Robot.from_urdf(
        third_party_path(key), mobile_base=mobile_base, ee_frame=THIRD_PARTY[key][1]
    )
    assert (robot.base is not None) == mobile_base
    _compare_with_yourdfpy(robot, third_party_path(key), seed=len(key))


def test_third_party_joint_kinds() -> None:
    tiago = Robot.from_urdf(third_party_path("tiago"), ee_frame="arm_tool_link")
    kinds = {j.name: j.kind for j in tiago.joints}
    assert kinds["torso_lift_joint"] == "prismatic"
    assert kinds["wheel_left_joint"] == "continuous"
    assert kinds["arm_1_joint"] == "revolute"
    assert math.isinf(tiago.joints[tiago.joint_names.index("wheel_left_joint")].upper)
    chain = [j.name for j in tiago.chain_joints]
    assert chain == ["torso_lift_joint"] + [f"arm_{i}_joint" for i in range(1, 8)]


#: Robot, whether a base is added, its default effector frame and the chain's last joint.
DEFAULT_FRAMES = """
ur_description/urdf/ur5_robot.urdf             fixed  tool0                    wrist_3_joint
panda_description/urdf/panda.urdf              fixed  panda_hand_tcp           panda_joint7
kinova_description/robots/kinova.urdf          fixed  j2s6s200_end_effector    j2s6s200_joint_6
tiago_description/robots/tiago.urdf            base   hand_tool_link           arm_7_joint
tiago_description/robots/tiago_no_hand.urdf    base   wrist_ft_tool_link       arm_7_joint
talos_data/robots/talos_left_arm.urdf          fixed  wrist_left_ft_tool_link  arm_left_7_joint
"""


@pytest.mark.parametrize(
    ("relative", "mobile_base", "frame", "last_joint"),
    [
        (relative, added == "base", frame, last)
        for relative, added, frame, last in map(str.split, DEFAULT_FRAMES.strip().splitlines())
    ],
)
def test_default_ee_frame_is_the_arms_tool(relative, mobile_base, frame, last_joint) -> None:
    robot = Robot.from_urdf(example_robot_data(relative), mobile_base=mobile_base)
    assert robot.ee_frame == frame
    # The agents drive the arm up to its last joint, and no finger joint.
    arm = set(robot.model.supports[robot.model.getJointId(last_joint)])
    assert {j.joint_id for j in robot.chain_joints} == {j.joint_id for j in robot.joints} & arm


@pytest.mark.parametrize(
    ("relative", "mobile_base", "frames"),
    [
        ("pr2_description/urdf/pr2.urdf", True, ["l_gripper_tool_frame", "r_gripper_tool_frame"]),
        (
            "talos_data/robots/talos_full_v2.urdf",
            False,
            ["wrist_left_ft_tool_link", "wrist_right_ft_tool_link"],
        ),
        (
            "tiago_pro_description/robots/tiago_pro.urdf",
            True,
            ["arm_left_tool_link", "arm_right_tool_link"],
        ),
        (
            "solo_description/robots/solo12.urdf",
            False,
            ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"],
        ),
    ],
)
def test_several_arms_refuse_a_default_frame(relative, mobile_base, frames) -> None:
    path = example_robot_data(relative)
    with pytest.raises(AmbiguousFrame) as raised:
        Robot.from_urdf(path, mobile_base=mobile_base)
    assert list(raised.value.frames) == frames
    assert ", ".join(frames) in str(raised.value)
    assert (
        Robot.from_urdf(path, mobile_base=mobile_base, ee_frame=frames[-1]).ee_frame == frames[-1]
    )


def test_configuration_of_the_chain_alone_or_of_every_joint() -> None:
    panda = Robot.from_urdf(third_party_path("panda"))  # 7 arm joints, 1 finger off the chain
    assert len(panda.joints) == 8 and len(panda.chain_joints) == 7
    arm = [10, -20, 30, -60, 5, 90, 45]  # [deg]
    finger = panda.neutral_state().joints[7]
    chain_only = panda.state(arm)
    np.testing.assert_allclose(chain_only.joints[:7], np.radians(arm), rtol=0, atol=1e-15)
    assert chain_only.joints[7] == finger
    assert panda.state([*arm, 20.0]).joints[7] == pytest.approx(0.02, abs=1e-15)  # [mm] -> [m]
    with pytest.raises(
        InvalidInput,
        match=r"8 values, one per actuated joint .*or 7, one per joint of the effector chain",
    ):
        panda.state(arm[:5])


def test_default_start_is_zero_or_mid_limit() -> None:
    panda = Robot.from_urdf(third_party_path("panda"))
    start = panda.neutral_state()
    for joint, value in zip(panda.joints, start.joints, strict=True):
        expected = 0.0 if joint.lower <= 0.0 <= joint.upper else (joint.lower + joint.upper) / 2
        assert value == expected
    assert panda.mid_limit_joints == ("panda_joint4",)


def test_prismatic_configuration_is_in_mm() -> None:
    tiago = Robot.from_urdf(third_party_path("tiago"), ee_frame="arm_tool_link")
    index = tiago.joint_names.index("torso_lift_joint")
    lifted = np.zeros(len(tiago.joints))
    lifted[index] = 100.0  # [mm]
    rise = tiago.dkm(configuration=lifted) - tiago.dkm()
    np.testing.assert_allclose(rise, [0.0, 0.0, 100.0], atol=1e-9)


CONTINUOUS_ARM = """<robot name="spinner">
  <link name="root"/><link name="arm"/><link name="tip"/>
  <joint name="spin" type="continuous"><parent link="root"/><child link="arm"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="reach" type="fixed"><parent link="arm"/><child link="tip"/>
    <origin xyz="0.5 0 0.2"/></joint>
</robot>"""


def test_continuous_joint_goes_all_the_way_round(tmp_path) -> None:
    path = tmp_path / "spinner.urdf"
    path.write_text(CONTINUOUS_ARM)
    robot = Robot.from_urdf(path)
    assert robot.ee_frame == "tip"
    for angle in (0.0, 90.0, 200.0, -270.0, 720.0):
        expected = [500 * math.cos(math.radians(angle)), 500 * math.sin(math.radians(angle)), 200]
        np.testing.assert_allclose(robot.dkm(configuration=[angle]), expected, atol=1e-9)


def test_added_base_moves_the_effector(tmp_path) -> None:
    path = tmp_path / "spinner.urdf"
    path.write_text(CONTINUOUS_ARM)
    robot = Robot.from_urdf(path, mobile_base=True)
    assert robot.base is not None and robot.base.added
    np.testing.assert_allclose(
        robot.dkm(base=(1000, -200, 90), configuration=[0]), [1000, 300, 200], atol=1e-9
    )


def test_unknown_robot_lists_bundled() -> None:
    with pytest.raises(RobotNotFound, match="bundled robots are: robuter_ulm"):
        Robot.load("robutter")


def test_unknown_frame_lists_frames() -> None:
    with pytest.raises(FrameNotFound, match=r"frames are: .*ulm_tool"):
        Robot.load("robuter_ulm", ee_frame="gripper")


def test_second_planar_base_is_refused() -> None:
    with pytest.raises(UrdfError, match="already has a planar base joint 'base_planar'"):
        Robot.load("robuter_ulm", mobile_base=True)


@pytest.mark.parametrize(
    ("configuration", "match"),
    [
        ([0, 0, 0], "6 values, one per actuated joint"),
        ([0, 0, math.nan, 0, 0, 0], "finite"),
        ([0, 0, 0, math.inf, 0, 0], "finite"),
        ("abc", "sequence of numbers"),
    ],
)
def test_bad_configuration(robuter: Robot, configuration, match: str) -> None:
    with pytest.raises(InvalidInput, match=match):
        robuter.dkm(configuration=configuration)


def test_bad_target_and_base(robuter: Robot) -> None:
    with pytest.raises(InvalidInput, match="target"):
        robuter.f_obj([1, 2])
    with pytest.raises(InvalidInput, match="base"):
        robuter.dkm(base=[0, 0])
    ur5 = Robot.from_urdf(third_party_path("ur5"))
    with pytest.raises(InvalidInput, match="no planar base"):
        ur5.dkm(base=[0, 0, 0])


def test_configuration_outside_limits_is_refused(robuter: Robot) -> None:
    with pytest.raises(
        InvalidInput, match=r"ulm_joint5: 130.0; expected within its limits \[-120, 120\] deg"
    ):
        robuter.state([0, 0, 0, 0, 130, 0])


def test_limit_round_off_is_snapped(robuter: Robot) -> None:
    upper = robuter.joints[1].upper
    state = robuter.state([0, math.degrees(upper) * (1 + 1e-15), 0, 0, 0, 0])
    assert state.joints[1] == upper


def test_paper_units_of_a_state_are_the_unit_conversions_to_the_bit() -> None:
    """``configuration_deg`` and ``base_paper`` multiply by a factor (CPython's degrees is
    ``x * (180 / pi)``): the numbers of ``joint_from_si`` and ``base_from_si``, prismatic,
    continuous and revolute joints and a base alike."""
    from mmagents.foundation.units import base_from_si, joint_from_si

    tiago = Robot.from_urdf(third_party_path("tiago"), ee_frame="arm_tool_link", mobile_base=True)
    rng = np.random.default_rng(11)
    for _ in range(200):
        state = _random_state(tiago, rng)
        expected = tuple(
            joint_from_si(j.kind, v) for j, v in zip(tiago.joints, state.joints, strict=True)
        )
        assert tiago.configuration_deg(state) == expected
        assert tiago.base_paper(state) == tuple(base_from_si(state.base).tolist())
    assert tiago.base_paper(tiago.neutral_state()) == (0.0, 0.0, 0.0)
