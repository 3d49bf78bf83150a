"""The one State <-> q mapping and the one forward-kinematics routine."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from mmagents import Robot, State
from mmagents.robot.kinematics import Kinematics, effector_position
from tests.conftest import third_party_path


def test_state_q_round_trip_on_a_robot_with_a_base_and_a_prismatic_joint() -> None:
    tiago = Robot.from_urdf(third_party_path("tiago"), ee_frame="arm_tool_link", mobile_base=True)
    rng = np.random.default_rng(3)
    joints = tuple(float(rng.uniform(max(j.lower, -3), min(j.upper, 3))) for j in tiago.joints)
    state = State((0.25, -1.5, 2.0), joints)
    q = tiago.q(state)
    assert q.shape == (tiago.model.nq,)
    back = tiago.state_from_q(q)
    assert back.base is not None and tiago.base is not None
    np.testing.assert_allclose(back.base, state.base, rtol=0, atol=1e-15)
    np.testing.assert_allclose(back.joints, state.joints, rtol=0, atol=1e-15)
    i = tiago.base.idx_q
    assert q[i + 2] == math.cos(2.0) and q[i + 3] == math.sin(2.0)


def test_every_fk_path_agrees_with_pinocchio(robuter: Robot) -> None:
    state = robuter.state((10, 60, -20, 30, 32, 5), (100, -50, 15))
    q = robuter.q(state)
    data = robuter.model.createData()
    pin.framesForwardKinematics(robuter.model, data, q)
    expected = data.oMf[robuter.ee_frame_id].translation.copy()
    kinematics = Kinematics(robuter)
    np.testing.assert_allclose(robuter.effector(state), expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(kinematics.effector(q), expected, rtol=0, atol=1e-15)
    own = robuter.model.createData()
    np.testing.assert_allclose(
        effector_position(robuter.model, own, robuter.ee_frame_id, q), expected, rtol=0, atol=1e-15
    )
    target = (1.0, 2.0, 0.5)
    assert kinematics.distance(q, target) == math.dist(expected.tolist(), target)
