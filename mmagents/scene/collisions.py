"""Which configurations keep the robot clear of a scene and of itself: coal, via Pinocchio.

A :class:`World` holds the robot's collision geometry (its URDF's ``<collision>`` elements,
meshes resolved as the viewer resolves them, within the robot's folders; each mesh replaced
by its convex hull, which contains it: a hull's clearance is never more than the mesh's),
the scene's obstacles, and the pairs checked:

- every robot body against every obstacle;
- with self-collision on, every two robot bodies on different links, except links joined
  by one joint, the pairs an SRDF disables (``srdf=``), and, without an SRDF, the pairs
  in contact at the robot's default start (listed in :attr:`World.excluded`).

A state is admitted when every body is at least the margin from the scene and no two
bodies of the robot touch; a motion between two admitted states when the states along it
are too (:meth:`World.admits_motion`).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import coal
import numpy as np
import pinocchio as pin

from mmagents.errors import InvalidInput, MMAgentsError
from mmagents.scene.scene import Obstacle, Scene

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from mmagents.robot.robot import Robot

#: Within this of the margin, the longest step of any body between checked states [m].
STEP_M = 0.010
#: The least gap between two bodies of the robot [m]: they may not touch.
SELF_GAP_M = 0.0
#: How many motions' answers a World keeps (a round's proposals and its winner).
REACHES_KEPT = 32
#: How close to the margin a motion cut short ends [m] (of any body's travel).
CUT_M = 0.0001
#: The closest two checks of a motion come [m] (where a body is within this of the margin).
RESOLUTION_M = 0.001


def _shape(obstacle: Obstacle) -> coal.CollisionGeometry:
    """The coal shape of an obstacle (coal's boxes take full side lengths)."""
    if obstacle.kind == "box":
        return coal.Box(*obstacle.dimensions)
    if obstacle.kind == "sphere":
        return coal.Sphere(obstacle.dimensions[0])
    radius, length = obstacle.dimensions
    return coal.Cylinder(radius, length)


def _turning_components(kind: str, count: int) -> list[bool]:
    """Which tangent coordinates of a joint of Pinocchio kind ``kind`` turn (not slide)."""
    if kind == "JointModelPlanar":
        return [False, False, True]
    if kind == "JointModelFreeFlyer":
        return [False, False, False, True, True, True]
    if kind.startswith(("JointModelP", "JointModelTranslation")):
        return [False] * count
    return [True] * count


class _Motion(NamedTuple):
    """What a motion of some joints is checked with.

    Attributes:
        data: geometry data with only ``pairs`` active.
        pairs: the pairs the motion can bring closer (one body moved, the other not).
        bodies: each pair's moving body.
        centres: each moving body's AABB centre, in its own frame [m].
        radii: each moving body's AABB radius [m].
    """

    data: pin.GeometryData
    pairs: list[int]
    bodies: list[int]
    centres: list[NDArray[np.float64]]
    radii: NDArray[np.float64]


class InCollision(MMAgentsError):
    """The start is within the margin of an obstacle or of the robot itself.

    Attributes:
        pair: the two bodies closest ("forearm_link with box 'table'").
        distance_mm: their distance [mm] (negative: they overlap by that much).
        margin_mm: the margin [mm].
    """

    field = "start"

    def __init__(self, pair: str, distance_mm: float, margin_mm: float) -> None:
        self.pair, self.distance_mm, self.margin_mm = pair, distance_mm, margin_mm
        super().__init__(
            f"the start is in collision: {pair} ({distance_mm:.1f} mm apart, "
            f"the margin is {margin_mm:g} mm)"
        )


class World:
    """The robot's bodies, a scene, and the checks that keep them apart.

    Args:
        robot: the robot (its URDF's collision geometry).
        scene: the obstacles (default none: self-collision only).
        margin: the least clearance admitted [m].
        self_collision: check the robot against itself too.
        srdf: an SRDF file whose disabled pairs are not checked.
        package_dirs: where ``package://`` meshes are looked for.
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene | None = None,
        margin: float = 0.010,
        self_collision: bool = True,
        srdf: str | Path | None = None,
        package_dirs: Sequence[str | Path] = (),
    ) -> None:
        from mmagents.viz.meshes import collision_model

        self.robot, self.scene, self.margin = robot, scene or Scene(), margin
        model = robot.model
        geometry = collision_model(robot, package_dirs)
        for body in geometry.geometryObjects:
            if isinstance(body.geometry, coal.BVHModelBase):
                body.geometry.buildConvexHull(True, "Qt")
                body.geometry = body.geometry.convex
            body.geometry.computeLocalAABB()  # its centre and radius bound how fast it moves
        self.bodies = geometry.ngeoms
        for obstacle in self.scene:
            geometry.addGeometryObject(
                pin.GeometryObject(obstacle.label, 0, 0, obstacle.placement, _shape(obstacle))
            )
        self.labels = [self._label(geometry, i) for i in range(geometry.ngeoms)]
        for body in range(self.bodies):
            for obstacle in range(self.bodies, geometry.ngeoms):
                geometry.addCollisionPair(pin.CollisionPair(body, obstacle))
        self.excluded: list[str] = []
        if self_collision:
            self._add_self_pairs(geometry, srdf)
        self.geometry, self.data = geometry, geometry.createData()
        self._model_data = model.createData()
        if self_collision and srdf is None:
            self._exclude_at_start()
        self._required = np.array(
            [margin if p.second >= self.bodies else SELF_GAP_M for p in geometry.collisionPairs]
        )
        self._scene_data = geometry.createData()
        for index, pair in enumerate(geometry.collisionPairs):
            self._scene_data.activeCollisionPairs[index] = pair.second >= self.bodies
        self.weights = self._weights()
        self._lock = threading.RLock()
        self._reached: dict[tuple[bytes, bytes], float] = {}
        self._motions: dict[frozenset[int], _Motion] = {}

    def _label(self, geometry: pin.GeometryModel, index: int) -> str:
        if index >= self.bodies:
            return str(geometry.geometryObjects[index].name)
        frame = geometry.geometryObjects[index].parentFrame
        return str(self.robot.model.frames[frame].name)

    def _add_self_pairs(self, geometry: pin.GeometryModel, srdf: str | Path | None) -> None:
        parents = self.robot.model.parents
        joints = [geometry.geometryObjects[i].parentJoint for i in range(self.bodies)]
        for a in range(self.bodies):
            for b in range(a + 1, self.bodies):
                ja, jb = joints[a], joints[b]
                if ja == jb or parents[ja] == jb or parents[jb] == ja:
                    continue
                if self.labels[a] == self.labels[b]:
                    continue
                geometry.addCollisionPair(pin.CollisionPair(a, b))
        if srdf is not None:
            path = Path(srdf)
            if not path.is_file():
                raise InvalidInput("srdf", str(path), "an existing SRDF file")
            pin.removeCollisionPairs(self.robot.model, geometry, str(path))

    def _exclude_at_start(self) -> None:
        """Without an SRDF: the self pairs in contact at the default start are off."""
        distances = self._distances(self.robot.q(self.robot.neutral_state()))
        kept: list[pin.CollisionPair] = []
        for index, pair in enumerate(self.geometry.collisionPairs):
            if pair.second < self.bodies and distances[index] <= SELF_GAP_M:
                self.excluded.append(self._pair(index))
            else:
                kept.append(pin.CollisionPair(pair.first, pair.second))
        if self.excluded:
            self.geometry.removeAllCollisionPairs()
            for pair in kept:
                self.geometry.addCollisionPair(pair)
            self.data = self.geometry.createData()

    def _weights(self) -> NDArray[np.float64]:
        """How far a body can move [m] per unit of each tangent coordinate, at most.

        A turn of a joint moves a body by at most its distance from the joint, bounded for
        every configuration by the lengths of the chain between them (each joint's offset
        from its parent), the body's offset from its own joint and its radius; a slide moves
        it by the slide itself.
        """
        model, geometry = self.robot.model, self.geometry
        weights = np.ones(model.nv)
        for j in range(1, model.njoints):
            reach = 0.0
            for body in geometry.geometryObjects[: self.bodies]:
                k = body.parentJoint
                if k not in model.subtrees[j]:
                    continue
                chain = 0.0
                while k != j:
                    chain += float(np.linalg.norm(model.jointPlacements[k].translation))
                    k = model.parents[k]
                offset = float(np.linalg.norm(body.placement.translation))
                reach = max(reach, chain + offset + body.geometry.aabb_radius)
            kind, start, count = model.joints[j].shortname(), model.idx_vs[j], model.nvs[j]
            turning = _turning_components(kind, count)
            for c in range(count):
                weights[start + c] = reach if turning[c] else 1.0
        return weights

    def _distances(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        pin.computeDistances(self.robot.model, self._model_data, self.geometry, self.data, q)
        return np.array([result.min_distance for result in self.data.distanceResults])

    def _pair(self, index: int) -> str:
        pair = self.geometry.collisionPairs[index]
        return f"{self.labels[pair.first]} with {self.labels[pair.second]}"

    def clearance(self, q: NDArray[np.float64]) -> tuple[float, str]:
        """The least distance between a robot body and the scene at ``q`` [m], and the pair.

        The pair as errors name it: ``forearm_link with box 'table'``; (inf, "") for an
        empty scene.
        """
        with self._lock:
            return self._clearance(q)

    def _clearance(self, q: NDArray[np.float64]) -> tuple[float, str]:
        """:meth:`clearance`, unlocked."""
        if not len(self.scene):
            return math.inf, ""
        model, geometry, data = self.robot.model, self.geometry, self._scene_data
        index = pin.computeDistances(model, self._model_data, geometry, data, q)
        return float(data.distanceResults[index].min_distance), self._pair(index)

    def worst(self, q: NDArray[np.float64]) -> tuple[float, str, float]:
        """The pair nearest its limit at ``q``: its distance [m], its name, its limit [m].

        The limit is the margin from the scene, :data:`SELF_GAP_M` within the robot.
        """
        with self._lock:
            return self._worst(q)

    def _worst(self, q: NDArray[np.float64]) -> tuple[float, str, float]:
        """:meth:`worst`, unlocked."""
        if not self.geometry.collisionPairs:
            return math.inf, "", 0.0
        distances = self._distances(q)
        index = int(np.argmin(distances - self._required))
        return float(distances[index]), self._pair(index), float(self._required[index])

    def admits(self, q: NDArray[np.float64]) -> bool:
        """Whether ``q`` keeps the margin from the scene and is free of self-contact."""
        distance, _, limit = self.worst(q)
        return distance >= limit

    def admits_motion(self, q_from: NDArray[np.float64], q_to: NDArray[np.float64]) -> bool:
        """Whether the motion from ``q_from`` (admitted) to ``q_to`` keeps the margin."""
        return self.reach(q_from, q_to) >= 1.0

    def reach(self, q_from: NDArray[np.float64], q_to: NDArray[np.float64]) -> float:
        """How far along the motion from ``q_from`` (admitted) to ``q_to`` the margin holds.

        1.0 all the way, else the fraction where it stops holding (:meth:`_reach`). The
        last few answers are kept: the supervisor's check of a winner is the motion its
        agent checked. Safe from several threads (agents on a threaded bus).
        """
        key = (q_from.tobytes(), q_to.tobytes())
        with self._lock:
            known = self._reached.get(key)
            if known is None:
                known = self._reached[key] = self._reach(q_from, q_to)
                if len(self._reached) > REACHES_KEPT:
                    del self._reached[next(iter(self._reached))]
            return known

    def _reach(self, q_from: NDArray[np.float64], q_to: NDArray[np.float64]) -> float:
        """:meth:`reach`, unlocked and unkept: how far the margin holds along the motion.

        1.0 all the way, else the fraction where it stops holding, found to within
        :data:`CUT_M` of any body's travel (0.0 if it does not hold at all).

        The motion is the straight line in the configuration's tangent space (an arc for a
        base that drives and turns). Only the pairs it can bring closer are checked: one
        body moved by a joint that moves, the other not. The states along it are checked
        by conservative advancement: where a pair is ``d`` apart, its moving body cannot come
        more than ``d - margin`` closer before the next check (:meth:`_rates` bound how fast
        each moves); within :data:`STEP_M` of the margin the checks are at most that far
        apart, and never closer than :data:`RESOLUTION_M` of any body, ``q_to`` included.
        """
        model = self.robot.model
        delta = pin.difference(model, q_from, q_to)
        moving = frozenset(
            j
            for j in range(1, model.njoints)
            if np.any(delta[model.idx_vs[j] : model.idx_vs[j] + model.nvs[j]])
        )
        if not moving:
            return 1.0
        motion = self._motion(moving)
        data, pairs = motion.data, motion.pairs
        if not pairs:
            return 1.0
        rates = self._rates(q_from, delta, moving, motion)
        required = self._required[pairs]

        def slack_at(t: float) -> NDArray[np.float64]:
            q = pin.integrate(model, q_from, delta * t) if t < 1.0 else q_to
            pin.computeDistances(model, self._model_data, self.geometry, data, q)
            results = data.distanceResults
            found = np.fromiter((results[i].min_distance for i in pairs), float, len(pairs))
            return found - required

        t = last = 0.0
        while True:
            slack = slack_at(t)
            if slack.min() < 0.0:  # the margin is crossed between last and t: find where
                fastest = float(np.max(rates))
                while (t - last) * fastest > CUT_M:
                    middle = 0.5 * (last + t)
                    if slack_at(middle).min() < 0.0:
                        t = middle
                    else:
                        last = middle
                return last
            if t >= 1.0:
                return 1.0
            last = t
            near = np.minimum(np.maximum(slack, RESOLUTION_M), STEP_M)
            advance = np.where(slack < STEP_M, near, slack)
            t = min(1.0, t + float(np.min(advance / rates)))

    def _rates(
        self,
        q_from: NDArray[np.float64],
        delta: NDArray[np.float64],
        moving: frozenset[int],
        motion: _Motion,
    ) -> NDArray[np.float64]:
        """How fast each pair's moving body moves along the motion [m per unit of it].

        One joint moving (an agent's move: a joint, or the base) turns its subtree rigidly
        about a fixed screw: each point's speed is constant, ``|v + w x p|`` at the start,
        and a body's is at most its centre's plus ``|w|`` times its radius. Several joints:
        the bound of :attr:`weights`, for every body.
        """
        model = self.robot.model
        if len(moving) != 1:
            bound = max(float(np.dot(self.weights, np.abs(delta))), 1e-12)
            return np.full(len(motion.pairs), bound)
        (joint,) = moving
        pin.computeJointJacobians(model, self._model_data, q_from)
        data = motion.data
        pin.updateGeometryPlacements(model, self._model_data, self.geometry, data)
        twist = pin.getJointJacobian(model, self._model_data, joint, pin.WORLD) @ delta
        v, w = twist[:3], twist[3:]
        centres = zip(motion.bodies, motion.centres, strict=True)
        world = np.array([data.oMg[body].act(centre) for body, centre in centres])
        speeds = np.linalg.norm(v + np.cross(w, world), axis=1) + np.linalg.norm(w) * motion.radii
        return np.maximum(speeds, 1e-12)

    def _motion(self, moving: frozenset[int]) -> _Motion:
        """The pairs a motion of ``moving`` can change, and the data checking only those."""
        cached = self._motions.get(moving)
        if cached is not None:
            return cached
        model, objects = self.robot.model, self.geometry.geometryObjects
        moved = set().union(*(model.subtrees[j] for j in moving))
        pairs, bodies = [], []
        data = self.geometry.createData()
        for index, pair in enumerate(self.geometry.collisionPairs):
            first = objects[pair.first].parentJoint in moved
            active = first != (objects[pair.second].parentJoint in moved)
            data.activeCollisionPairs[index] = active
            if active:
                pairs.append(index)
                bodies.append(pair.first if first else pair.second)
        shapes = [objects[b].geometry for b in bodies]
        motion = _Motion(
            data,
            pairs,
            bodies,
            [np.array(shape.aabb_center) for shape in shapes],
            np.array([shape.aabb_radius for shape in shapes]),
        )
        self._motions[moving] = motion
        return motion

    def check_start(self, q: NDArray[np.float64]) -> float:
        """The start's clearance to the scene [m] (:meth:`clearance`).

        Raises:
            InCollision: within the margin of the scene, or in contact with itself.
        """
        distance, pair, limit = self.worst(q)
        if distance < limit:
            raise InCollision(pair, distance * 1000, limit * 1000)
        return self.clearance(q)[0]
