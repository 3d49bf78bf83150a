"""The peers of bench_pose.py and bench_scene.py: roboplan's SimpleIk and pink, set up once.

Each is made for one robot outside the timed region (as one TRAC-IK object is), starts every
solve from the same configuration of the robot's own Pinocchio model, and answers with a
configuration of that model, its time measured around the peer's own work alone:

- :class:`RoboplanIk`: roboplan's SimpleIk (C++ on Pinocchio, PyPI ``roboplan``) on the
  URDF's chain from its root link to the effector frame, its scene loaded from the same URDF
  with the collision meshes (and the SRDF's disabled pairs where one ships, adjacent links
  allowed), the obstacles added as boxes; its tolerances those of the benchmarks (1 mm, 1 deg).
- :class:`PinkIk`: pink's differential IK (PyPI ``pin-pink``, a QP a step solved by
  ``daqp``), iterated from the start until the pose is reached or a budget of steps runs out.

Both come with the ``bench`` extra: ``pip install 'mmagents[bench]'``. The benchmarks' own
check of a pose, :func:`reached`, lives here too, so that both scripts judge alike.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from mmagents.robots import example_robot_data_root

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from mmagents import Robot, Scene

#: Success: within these of the pose, by the benchmarks' own forward kinematics.
EPSILON_MM, EPSILON_DEG = 1.0, 1.0
#: Random restarts after a try that ends short (the agents' and DLS's count).
RESTARTS = 8
#: roboplan's name for the joint group it solves (the effector's chain).
GROUP = "chain"
#: What a robot's planar base adds to roboplan's copy of its URDF: a floor under its root.
FLOOR = "mmagents_floor"
PLANAR = (
    f'<link name="{FLOOR}"/><joint name="{{joint}}" type="planar"><parent link="{FLOOR}"/>'
    '<child link="{root}"/><axis xyz="0 0 1"/></joint>'
)


def error(placement: pin.SE3, pose: pin.SE3) -> tuple[float, float]:
    """How far ``placement`` is from ``pose``: distance [mm] and angle [deg]."""
    distance = float(np.linalg.norm(placement.translation - pose.translation)) * 1e3
    angle = math.degrees(float(np.linalg.norm(pin.log3(pose.rotation.T @ placement.rotation))))
    return distance, angle


def reached(robot: Robot, data: pin.Data, q: NDArray[np.float64], pose: pin.SE3) -> bool:
    """Within 1 mm and 1 deg of ``pose`` at ``q`` (nq,), by a forward kinematics of our own."""
    pin.framesForwardKinematics(robot.model, data, q)
    distance, angle = error(data.oMf[robot.ee_frame_id], pose)
    return distance < EPSILON_MM and angle < EPSILON_DEG


def chain_links(urdf: str, tip: str) -> tuple[str, list[str]]:
    """The URDF's root link above ``tip``, and the movable joints between, root first."""
    root = ET.fromstring(urdf)
    parent_of = {
        j.find("child").get("link"): (j.find("parent").get("link"), j)  # type: ignore[union-attr]
        for j in root.findall("joint")
    }
    link, joints = tip, []
    while link in parent_of:
        link, joint = parent_of[link]
        if joint.get("type") != "fixed":
            joints.append(joint.get("name") or "")
    return link, joints[::-1]


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """File descriptors 1 and 2 into /dev/null for a while (a C++ library's own prints)."""
    sys.stdout.flush()
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
        try:
            yield
        finally:
            for fd, copy in zip((1, 2), saved, strict=True):
                os.dup2(copy, fd)
                os.close(copy)


@dataclass(frozen=True)
class Answer:
    """A peer's answer to one pose."""

    q: NDArray[np.float64]  # (nq,) of the robot's model: the start's where none was found
    found: bool  # whether the peer says it reached the pose
    seconds: float  # the peer's own work


def roboplan_scene(
    robot: Robot, urdf: Path, srdf: Path | None, obstacles: Scene | None, margin: float
) -> tuple[Any, str]:
    """The robot and the boxes in a roboplan scene (see :class:`RoboplanIk`), and its chain's root.

    roboplan reads a robot from a URDF (or MJCF) alone: a robot's planar base (one the robot
    was given, ``Robot.from_urdf(mobile_base=True)``) is written into its copy of the URDF,
    a planar joint of the same name from a floor link to the URDF's root, as Pinocchio's own
    planar joint under the root.
    """
    import roboplan.core as core  # the bench extra

    xml = urdf.read_text()
    root, _ = chain_links(xml, robot.ee_frame)
    if robot.base is not None and robot.base.added:
        head, end, tail = xml.rpartition("</robot>")
        xml = head + PLANAR.format(joint=robot.base.name, root=root) + end + tail
        root = FLOOR
    share = str(example_robot_data_root().parents[1])  # package:// meshes under it
    world = core.Scene(robot.name, core.loadUrdfSceneDescriptionFromXml(xml, [share]))
    if srdf is not None:
        world.importSrdf(srdf.read_text())
    world.allowAdjacentLinkCollisions()
    for obstacle in obstacles or ():
        if obstacle.kind != "box":
            raise ValueError(f"{obstacle.label}: only boxes go to roboplan here")
        size = core.Box(*(np.asarray(obstacle.dimensions) + 2 * margin))
        grey = np.array([0.5, 0.5, 0.5, 1.0])
        world.addBoxGeometry(obstacle.name, "universe", size, obstacle.placement.homogeneous, grey)
    return world, root


class RoboplanIk:
    """The SimpleIk of roboplan for one robot, from one start.

    Its options: the benchmarks' tolerances (1 mm, 1 deg), :data:`RESTARTS` random restarts
    (drawn collision-free by roboplan), and its defaults otherwise: 100 iterations a try,
    5 ms in all, a step of 0.25, damping 1e-3, the first answer returned. It keeps the joints
    within their limits itself (its steps saturate at them; a planar base and continuous
    joints are unbounded).
    """

    def __init__(
        self,
        robot: Robot,
        urdf: Path,
        q_start: NDArray[np.float64],
        *,
        srdf: Path | None = None,
        obstacles: Scene | None = None,
        margin: float = 0.0,
        check_collisions: bool = False,
        seed: int = 7,
    ) -> None:
        """Load the robot into a roboplan scene and make its solver.

        Args:
            robot: the robot (its model's q is what goes in and out).
            urdf: the robot's URDF, loaded by roboplan with its collision meshes.
            q_start: the start, shape (nq,) of ``robot.model``.
            srdf: the robot's SRDF (its disabled collision pairs), where one ships.
            obstacles: boxes for roboplan's scene.
            margin: the clearance the solve must keep [m]: each box grows by it on each side,
                as roboplan's collision check has no margin of its own.
            check_collisions: whether roboplan checks its answer for collisions.
            seed: the seed of roboplan's restarts.
        """
        import roboplan.core as core  # the bench extra
        import roboplan.simple_ik as simple_ik

        world, root = roboplan_scene(robot, urdf, srdf, obstacles, margin)
        world.addGroupFromChain(GROUP, root, robot.ee_frame)
        names = world.getJointGroupInfo(GROUP).joint_names
        joints = [robot.model.joints[robot.model.getJointId(name)] for name in names]
        self.slices = [slice(j.idx_q, j.idx_q + j.nq) for j in joints]  # continuous: (cos, sin)
        options = simple_ik.SimpleIkOptions(
            group_name=GROUP,
            max_restarts=RESTARTS,
            max_linear_error_norm=EPSILON_MM * 1e-3,
            max_angular_error_norm=math.radians(EPSILON_DEG),
            check_collisions=check_collisions,
        )
        self.solver = simple_ik.SimpleIk(world, options)
        self.solver.setRngSeed(seed)
        self.core, self.frame, self.q_start = core, robot.ee_frame, q_start
        start = np.concatenate([q_start[part] for part in self.slices])
        self.start = core.JointConfiguration(names, start)

    def solve(self, pose: pin.SE3) -> Answer:
        """Its answer to ``pose`` (in the world frame: a fixed arm's root, a base's floor).

        A restart roboplan cannot draw free of collisions (it raises) is a pose not found.
        """
        goal = self.core.CartesianConfiguration("universe", self.frame, pose.homogeneous)
        answer = self.core.JointConfiguration()
        started = time.perf_counter()
        try:
            found = self.solver.solveIk(goal, self.start, answer)
        except RuntimeError:
            found = False
        seconds = time.perf_counter() - started
        q = self.q_start.copy()
        if found:
            at = 0
            for part in self.slices:
                size = part.stop - part.start
                q[part] = answer.positions[at : at + size]
                at += size
        return Answer(q, bool(found), seconds)


class PinkIk:
    """pink's differential IK for one robot, from one start, iterated to the pose.

    A step: a FrameTask on the effector (position and orientation costs 1), a PostureTask
    toward the start (cost 1e-3, as in pink's arm examples: it settles the redundant joints
    and the base), pink's ConfigurationLimit (gain 0.5; a planar base and continuous joints
    unbounded), a QP solved by daqp, a step of ``dt`` integrated on the model's Lie group
    (the base too). The q is then clipped into the limits (daqp's tolerance can leave a
    bounded joint 1e-6 rad past one, which pink's next step refuses). It stops at 1 mm and
    1 deg, or after ``budget`` steps, or where the QP has no solution.
    """

    def __init__(
        self, robot: Robot, q_start: NDArray[np.float64], *, dt: float = 0.01, budget: int = 300
    ) -> None:
        """Make the tasks and the limit, once.

        Args:
            robot: the robot (its model's q is what goes in and out).
            q_start: the start, shape (nq,).
            dt: the integration step [s].
            budget: the most steps a solve takes.
        """
        import pink  # the bench extra
        from pink.exceptions import NoSolutionFound
        from pink.limits import ConfigurationLimit
        from pink.tasks import FrameTask, PostureTask

        self.model = pin.Model(robot.model)  # pink hangs its limits on the model: its own
        self.data = self.model.createData()
        self.limit = ConfigurationLimit(self.model)
        self.lower = np.full(self.model.nq, -np.inf)
        self.upper = np.full(self.model.nq, np.inf)
        for joint in self.limit.joints:
            part = slice(joint.idx_q, joint.idx_q + joint.nq)
            self.lower[part] = self.model.lowerPositionLimit[part]
            self.upper[part] = self.model.upperPositionLimit[part]
        self.effector = FrameTask(robot.ee_frame, position_cost=1.0, orientation_cost=1.0)
        posture = PostureTask(cost=1e-3)
        posture.set_target(q_start)
        self.tasks = [self.effector, posture]
        self.pink, self.frame_id, self.q_start = pink, robot.ee_frame_id, q_start
        self.dt, self.budget, self.no_solution = dt, budget, NoSolutionFound

    def solve(self, pose: pin.SE3) -> Answer:
        """Its answer to ``pose`` (in the world frame)."""
        pink, dt, steps = self.pink, self.dt, 0
        started = time.perf_counter()
        self.effector.set_target(pose)
        configuration = pink.Configuration(self.model, self.data, self.q_start, copy_data=False)
        while not (found := self.close(pose)) and steps < self.budget:
            try:
                velocity = pink.solve_ik(
                    configuration, self.tasks, dt, solver="daqp", limits=[self.limit]
                )
            except self.no_solution:
                break
            q = np.clip(configuration.integrate(velocity, dt), self.lower, self.upper)
            configuration.update(q)
            steps += 1
        seconds = time.perf_counter() - started
        return Answer(configuration.q.copy(), found, seconds)

    def close(self, pose: pin.SE3) -> bool:
        """Whether the effector, as the last step left it, is within 1 mm and 1 deg."""
        distance, angle = error(self.data.oMf[self.frame_id], pose)
        return distance < EPSILON_MM and angle < EPSILON_DEG
