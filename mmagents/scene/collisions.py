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
are too (:meth:`World.admits_motion`, by :mod:`mmagents.scene.motions`).

Most questions are answered without measuring most pairs: each state's pairs start from
cheap lower bounds (bounding spheres; a body's sphere to the obstacle itself), and a pair
is measured by coal only when its bound cannot answer (a round's agents share the state
they move from, so a pair is measured once a round at most).
"""

from __future__ import annotations

import math
import threading
import weakref
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import coal
import numpy as np
import pinocchio as pin

from mmagents.foundation.errors import InCollision, InvalidInput
from mmagents.foundation.units import length_from_si
from mmagents.scene import motions
from mmagents.scene.motions import Found, Motion, Start
from mmagents.scene.scene import Obstacle, Scene, WorldSpec, srdf_root

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from mmagents.robot.robot import Robot

#: The least gap between two bodies of the robot [m]: they may not touch.
SELF_GAP_M = 0.0
#: How many motions' answers a World keeps (a round's proposals and its winner).
REACHES_KEPT = 32
#: How many states' distances a World keeps (a round's start, and its winner's end).
STARTS_KEPT = 4
#: Where GJK starts a state's distance query: from one shape's AABB centre to the other's
#: (:meth:`World._cold_guess`), and no support-function hint, whatever was measured
#: before. Left to itself, coal starts each query from where the pair's previous one
#: ended, so a distance's last bits depend on the queries before it: the same solve gave
#: another least clearance the second time (and coal's own BoundingVolumeGuess keeps the
#: last query's support hint). Along one motion a pair's queries start from where its last
#: one on that motion ended (:meth:`World._query`): the same steps, the same distances.
_SUPPORT_HINT = np.zeros(2, dtype=np.int32)
#: How a World is got, as errors say it.
_ONE_WAY = "World.of(robot, WorldSpec.of(scene, margin, self_collision, srdf)) builds one"


def _check_robot(robot: object) -> None:
    """Refuse a ``robot`` that is not a Robot, naming it."""
    from mmagents.robot.robot import Robot

    if not isinstance(robot, Robot):
        raise InvalidInput("robot", robot, "a Robot (Robot.load loads one by name or path)")


def _bounding_sphere(shape: coal.CollisionGeometry) -> tuple[NDArray[np.float64], float]:
    """A sphere containing ``shape``, in its own frame: its centre [m] and radius [m].

    About the shape's AABB centre; for a convex hull as far as its farthest vertex (closer
    than the AABB's corners), for other shapes the AABB's half-diagonal.
    """
    shape.computeLocalAABB()
    centre = np.array(shape.aabb_center)
    radius = float(shape.aabb_radius)
    if isinstance(shape, coal.ConvexBase) and shape.num_points:
        points = np.asarray(shape.points())
        radius = min(radius, float(np.max(np.linalg.norm(points - centre, axis=1))))
    return centre, radius


def _hull(mesh: coal.BVHModelBase) -> coal.CollisionGeometry:
    """A mesh's convex hull (it contains the mesh), or the mesh itself when it has none."""
    try:
        mesh.buildConvexHull(True, "Qt")
    except (ValueError, RuntimeError):  # flat, or under 4 vertices
        return mesh
    return mesh.convex if mesh.convex is not None else mesh


def _shape(obstacle: Obstacle) -> coal.CollisionGeometry:
    """The coal shape of an obstacle (coal's boxes take full side lengths).

    Its AABB computed: a query's first guess starts from its centre.
    """
    shape: coal.CollisionGeometry
    if obstacle.kind == "box":
        shape = coal.Box(*obstacle.dimensions)
    elif obstacle.kind == "sphere":
        shape = coal.Sphere(obstacle.dimensions[0])
    else:
        radius, length = obstacle.dimensions
        shape = coal.Cylinder(radius, length)
    shape.computeLocalAABB()
    return shape


#: A convex shape's kind for its extent (:class:`Extent`); -1: not one (a mesh left as it is).
_HULL, _BOX, _SPHERE, _CYLINDER, _CAPSULE = range(5)


class Extent(NamedTuple):
    """A shape as far as how far it reaches along a direction needs (:func:`_farthest`).

    Attributes:
        kind: a hull, box, sphere, cylinder or capsule (``_HULL`` ...), -1 for any other
            shape (a mesh with no hull, a swept-sphere shape): it gives no plane.
        sizes: a box's half sides, a sphere's radius, a cylinder's or capsule's radius
            and half length [m].
        points: a hull's vertices' x, y and z in its own frame [m] (empty otherwise).
    """

    kind: int
    sizes: tuple[float, ...]
    points: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def _extent(shape: coal.CollisionGeometry) -> Extent:
    """What :func:`_farthest` needs of ``shape`` (its twin reads the same coal shape)."""
    empty = np.zeros(0)
    nothing = (empty, empty, empty)
    if not isinstance(shape, coal.ShapeBase) or shape.getSweptSphereRadius() != 0.0:
        return Extent(-1, (), nothing)
    if isinstance(shape, coal.ConvexBase):
        points = np.array(shape.points(), dtype=float).reshape(-1, 3)
        if not len(points):
            return Extent(-1, (), nothing)
        columns = (points[:, 0].copy(), points[:, 1].copy(), points[:, 2].copy())
        return Extent(_HULL, (), columns)
    if isinstance(shape, coal.Box):
        return Extent(_BOX, tuple(float(h) for h in shape.halfSide), nothing)
    if isinstance(shape, coal.Sphere):
        return Extent(_SPHERE, (float(shape.radius),), nothing)
    if isinstance(shape, coal.Cylinder):
        return Extent(_CYLINDER, (float(shape.radius), float(shape.halfLength)), nothing)
    if isinstance(shape, coal.Capsule):
        return Extent(_CAPSULE, (float(shape.radius), float(shape.halfLength)), nothing)
    return Extent(-1, (), nothing)


def _farthest(extent: Extent, placement: pin.SE3, direction: tuple[float, float, float]) -> float:
    """How far the placed shape reaches along the unit ``direction``: its most ``u . x`` [m].

    ``direction`` turned into the shape's frame, then its support there: a hull's
    vertices', a box's corner, a sphere's radius, a cylinder's rim, a capsule's cap.
    Plain arithmetic in a fixed order, as in the twin (``core/src/world.hpp``).
    """
    ux, uy, uz = direction
    r = placement.rotation.tolist()
    p = placement.translation.tolist()
    lx = (r[0][0] * ux + r[1][0] * uy) + r[2][0] * uz  # R^T u
    ly = (r[0][1] * ux + r[1][1] * uy) + r[2][1] * uz
    lz = (r[0][2] * ux + r[1][2] * uy) + r[2][2] * uz
    offset = (ux * p[0] + uy * p[1]) + uz * p[2]
    kind, sizes = extent.kind, extent.sizes
    if kind == _HULL:
        x, y, z = extent.points
        local = float(((lx * x + ly * y) + lz * z).max())
    elif kind == _BOX:
        local = (abs(lx) * sizes[0] + abs(ly) * sizes[1]) + abs(lz) * sizes[2]
    elif kind == _SPHERE:
        local = sizes[0]
    elif kind == _CYLINDER:
        local = abs(lz) * sizes[1] + sizes[0] * math.sqrt(lx * lx + ly * ly)
    else:
        local = abs(lz) * sizes[1] + sizes[0]
    return offset + local


class CheckTables(NamedTuple):
    """A World's checks as plain lists (its ``World._index``), for a twin of them.

    What the compiled core's World (``core/src/world.hpp``) is built from, beside the World's
    own GeometryModel: nothing is re-read or rebuilt.

    Attributes:
        bodies: the first so many geometry objects are the robot's; the scene's follow.
        required: each pair's limit [m] (the margin from the scene, 0 within the robot).
        scene_pairs: the pairs of a body and an obstacle.
        centres: each object's bounding sphere centre in its own frame [m].
        radii: each object's bounding sphere radius [m].
        fixed: each obstacle's centre in the world [m].
        firsts: each pair's first object.
        seconds: each pair's second object.
        reaches: each pair's two radii summed [m].
        scene_radii: each scene pair's body radius plus the margin [m].
        joint_of: the joint of each tangent coordinate.
        weights: how far a body can move per unit of each coordinate (motions.weights).
        obstacles: each obstacle as (kind: 0 box, 1 sphere, 2 cylinder; its dimensions [m];
            its rotation, row by row; its centre [m]).
    """

    bodies: int
    required: list[float]
    scene_pairs: list[int]
    centres: list[list[float]]
    radii: list[float]
    fixed: list[list[float]]
    firsts: list[int]
    seconds: list[int]
    reaches: list[float]
    scene_radii: list[float]
    joint_of: list[int]
    weights: list[float]
    obstacles: list[tuple[int, list[float], list[float], list[float]]]


#: An obstacle's kind as :class:`~mmagents.scene.collisions.CheckTables` numbers it.
_KIND_NUMBERS = {"box": 0, "sphere": 1, "cylinder": 2}


class StartChecks(Protocol):
    """What a restart asks of a World about a start it drew.

    A World answers, or its compiled twin
    (:meth:`~mmagents.runtimes.CompiledRuntime.start_checks`), which answers alike.
    """

    def admits(self, q: NDArray[np.float64]) -> bool:
        """Whether ``q`` keeps the margin from the scene and is free of self-contact."""
        ...

    def clearance(self, q: NDArray[np.float64]) -> tuple[float, str]:
        """The least distance between a robot body and the scene at ``q`` [m], and the pair."""
        ...


class World:
    """The robot's bodies, a scene, and the checks that keep them apart.

    There is one way to get one, :meth:`World.of` (``World()`` refuses): a World is built
    once per robot and :class:`~mmagents.scene.WorldSpec`, and shared by every solve
    of that robot in that world.
    """

    def __init__(self, *_: object, **__: object) -> None:
        raise TypeError(f"World() makes no World: {_ONE_WAY}")

    @classmethod
    def of(cls, robot: Robot, spec: WorldSpec) -> World:
        """The World of ``spec``, built once per robot and spec, and cached with the robot.

        Building reads the meshes and their hulls (tens of ms); solves of one robot in one
        scene share it (:meth:`Robot.cached <mmagents.Robot.cached>`). A scene changed
        since (:meth:`Scene.add <mmagents.Scene.add>`) is a new World.

        Args:
            robot: the robot (its URDF's collision geometry; ``package://`` meshes within
                its folders).
            spec: the world: scene, margin [m], self-collision, SRDF text
                (:meth:`WorldSpec.of <mmagents.scene.WorldSpec.of>` reads a file).

        Raises:
            InvalidInput: ``robot`` is not a Robot, ``spec`` not a WorldSpec, or its SRDF
                not an SRDF.
        """
        _check_robot(robot)
        if not isinstance(spec, WorldSpec) or not isinstance(spec.scene, Scene):
            raise InvalidInput("world", spec, _ONE_WAY)

        def build() -> World:
            world = cls.__new__(cls)
            world._build(robot, spec)
            return world

        return robot.cached(("world", spec.key()), build)

    def _build(self, robot: Robot, spec: WorldSpec) -> None:
        # The robot is held weakly: the robot caches its Worlds (of), and one holding it
        # would make a cycle with it, and the robot's memory (its model, meshes and hulls)
        # would wait for the next cycle collection once dropped.
        self._robot: weakref.ref[Robot] = weakref.ref(robot)
        self.model: pin.Model = robot.model
        self.spec, self.scene, self.margin = spec, spec.scene, spec.margin
        geometry = self._robot_geometry()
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
        if spec.self_collision:
            self._add_self_pairs(geometry, spec.srdf)
        self.geometry = geometry
        self._spheres = [_bounding_sphere(o.geometry) for o in geometry.geometryObjects]
        self._centres = [centre for centre, _ in self._spheres]
        self._use_data(geometry.createData())
        self._model_data = robot.model.createData()
        if spec.self_collision and spec.srdf is None:
            self._exclude_at_start()
        self._index()
        self.weights = motions.weights(robot.model, geometry, self.bodies)
        self._lock = threading.RLock()
        self._reached: dict[tuple[bytes, bytes], float] = {}
        self._starts: dict[bytes, Start] = {}
        self._motions: dict[frozenset[int], Motion] = {}
        #: check_start's answers (a clearance, or the error), by start.
        self._checked: dict[bytes, float | InCollision] = {}

    @property
    def robot(self) -> Robot:
        """The robot whose bodies these are.

        Raises:
            ReferenceError: the World outlived its robot (which caches it: :meth:`of`).
        """
        robot = self._robot()
        if robot is None:
            raise ReferenceError("the robot of this World was dropped")
        return robot

    def _robot_geometry(self) -> pin.GeometryModel:
        """The robot's collision bodies, each mesh replaced by its convex hull.

        A mesh that has no hull (flat, or fewer than 4 vertices: qhull refuses it) is
        checked as it is. Meshes that cannot be read at all are left out, with a warning
        (:func:`mmagents.robot.meshes.collision_model`).
        """
        from mmagents.robot.meshes import collision_model

        geometry = collision_model(self.robot)
        for body in geometry.geometryObjects:
            if isinstance(body.geometry, coal.BVHModelBase):
                body.geometry = _hull(body.geometry)
            body.geometry.computeLocalAABB()  # its radius bounds its travel (motions.weights)
        return geometry

    def _index(self) -> None:
        """Arrays over the pairs, bodies and tangent coordinates, for the checks."""
        model, pairs = self.model, self.geometry.collisionPairs
        scene = [p.second >= self.bodies for p in pairs]
        self._required = np.array([self.margin if s else SELF_GAP_M for s in scene])
        self._scene_pairs = np.flatnonzero(np.array(scene, dtype=bool))
        objects = self.geometry.geometryObjects
        self._radii = np.array([radius for _, radius in self._spheres])
        scene_objects = zip(objects[self.bodies :], self._centres[self.bodies :], strict=True)
        self._fixed = [o.placement.act(c) for o, c in scene_objects]  # obstacles' world centres
        self._firsts = np.array([p.first for p in pairs], dtype=np.intp)
        self._seconds = np.array([p.second for p in pairs], dtype=np.intp)
        self._reaches = self._radii[self._firsts] + self._radii[self._seconds]
        bodies, obstacles = self._firsts[self._scene_pairs], self._seconds[self._scene_pairs]
        self._scene_at = (obstacles - self.bodies) * self.bodies + bodies  # obstacle-major
        self._scene_radii = self._radii[bodies] + self.margin
        self._all_pairs = np.arange(len(pairs), dtype=np.intp)
        self._extents = [_extent(o.geometry) for o in objects]
        convex = np.array([e.kind >= 0 for e in self._extents], dtype=bool)
        self._planed = convex[self._firsts] & convex[self._seconds]  # coal's normal a plane
        self._joint_of = np.zeros(model.nv, dtype=np.intp)  # of each tangent coordinate
        self._joint_of_q = np.zeros(model.nq, dtype=np.intp)  # of each coordinate of q
        joints = np.array([o.parentJoint for o in objects], dtype=np.intp)  # obstacles': 0
        self._first_joints, self._second_joints = joints[self._firsts], joints[self._seconds]
        for j in range(1, model.njoints):
            columns = slice(model.idx_vs[j], model.idx_vs[j] + model.nvs[j])
            self._joint_of[columns] = j
            self._joint_of_q[model.idx_qs[j] : model.idx_qs[j] + model.nqs[j]] = j

    def tables(self) -> CheckTables:
        """The arrays this World's checks run on, as plain lists (a ``CheckTables``)."""
        obstacles = [
            (
                _KIND_NUMBERS[o.kind],
                [float(d) for d in o.dimensions],
                o.placement.rotation.reshape(-1).tolist(),
                o.placement.translation.tolist(),
            )
            for o in self.scene
        ]
        return CheckTables(
            self.bodies,
            self._required.tolist(),
            self._scene_pairs.tolist(),
            [np.asarray(c, dtype=float).tolist() for c in self._centres],
            self._radii.tolist(),
            [np.asarray(c, dtype=float).tolist() for c in self._fixed],
            self._firsts.tolist(),
            self._seconds.tolist(),
            self._reaches.tolist(),
            self._scene_radii.tolist(),
            self._joint_of.tolist(),
            self.weights.tolist(),
            obstacles,
        )

    def _label(self, geometry: pin.GeometryModel, index: int) -> str:
        if index >= self.bodies:
            return str(geometry.geometryObjects[index].name)
        frame = geometry.geometryObjects[index].parentFrame
        return str(self.model.frames[frame].name)

    def _add_self_pairs(self, geometry: pin.GeometryModel, srdf: str | None) -> None:
        parents = self.model.parents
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
            srdf_root(srdf, "the SRDF")  # whatever brought the text: Pinocchio must not crash
            try:
                pin.removeCollisionPairsFromXML(self.model, geometry, srdf)
            except (RuntimeError, ValueError) as error:  # not XML, not an SRDF
                reason = str(error).splitlines()[0] if str(error) else type(error).__name__
                raise InvalidInput("srdf", reason, "an SRDF file (XML)") from None

    def _exclude_at_start(self) -> None:
        """Without an SRDF: the self pairs in contact at the default start are off."""
        distances = self._distances(self.data, self.robot.q(self.robot.neutral_state()))
        kept: list[pin.CollisionPair] = []
        for index, pair in enumerate(self.geometry.collisionPairs):
            if pair.second < self.bodies and distances[index] <= SELF_GAP_M:
                self.excluded.append(self.pair_name(index))
            else:
                kept.append(pin.CollisionPair(pair.first, pair.second))
        if self.excluded:
            self.geometry.removeAllCollisionPairs()
            for pair in kept:
                self.geometry.addCollisionPair(pair)
            self._use_data(self.geometry.createData())

    def _use_data(self, data: pin.GeometryData) -> None:
        """Measure with ``data``, each query started where :meth:`_query` says."""
        for request in data.distanceRequests:
            request.gjk_initial_guess = coal.GJKInitialGuess.CachedGuess
        self.data = data
        self._requests = list(data.distanceRequests)

    def _cold_guess(self, data: pin.GeometryData, index: int) -> NDArray[np.float64]:
        """Where GJK starts pair ``index`` at ``data``'s placements, whatever came before.

        From the second shape's AABB centre to the first's, in the first's frame (coal's
        BoundingVolumeGuess, computed here in a fixed order as in the twin); (1, 0, 0)
        where the centres meet.
        """
        pair = self.geometry.collisionPairs[index]
        first, second = data.oMg[pair.first], data.oMg[pair.second]
        r, t = first.rotation.tolist(), first.translation.tolist()
        centre = second.act(self._centres[pair.second]).tolist()
        d = [centre[0] - t[0], centre[1] - t[1], centre[2] - t[2]]
        own = np.asarray(self._centres[pair.first], dtype=float).tolist()
        guess = [own[j] - ((r[0][j] * d[0] + r[1][j] * d[1]) + r[2][j] * d[2]) for j in range(3)]
        if guess == [0.0, 0.0, 0.0]:
            return np.array([1.0, 0.0, 0.0])
        return np.array(guess)

    def _query(
        self, index: int, guess: NDArray[np.float64] | None, hint: NDArray[np.int32]
    ) -> tuple[float, tuple[float, float, float], NDArray[np.float64], NDArray[np.int32]]:
        """Pair ``index`` at the placements in :attr:`data`, GJK started at ``guess``, ``hint``.

        Its distance [m], coal's unit normal from its first shape to its second, and where
        GJK and its support functions ended (where a measure of the pair nearby starts).
        ``guess`` None: a state's measure, started from the shapes' centres
        (:meth:`_cold_guess`); along a motion, from where the pair's last measure on it
        ended.
        """
        request = self._requests[index]
        request.cached_gjk_guess = self._cold_guess(self.data, index) if guess is None else guess
        request.cached_support_func_guess = hint
        result = pin.computeDistance(self.geometry, self.data, index)
        normal = np.asarray(result.normal, dtype=float).tolist()
        return (
            float(result.min_distance),
            (normal[0], normal[1], normal[2]),
            np.array(result.cached_gjk_guess, dtype=float),
            np.array(result.cached_support_func_guess, dtype=np.int32),
        )

    def _gap(self, index: int, normal: tuple[float, float, float]) -> float:
        """Pair ``index``'s gap across the plane of ``normal`` at :attr:`data` less its limit.

        How far its second shape lies beyond its first along ``normal`` (coal's, from the
        first to the second): the least ``normal . x`` of the second less the most of the
        first, a lower bound of their distance, whatever GJK's tolerance; -inf for a pair
        whose shapes are not both convex.
        """
        if not self._planed[index]:
            return -math.inf
        first, second = int(self._firsts[index]), int(self._seconds[index])
        placements = self.data.oMg
        back = _farthest(self._extents[first], placements[first], normal)
        opposite = (-normal[0], -normal[1], -normal[2])
        ahead = -_farthest(self._extents[second], placements[second], opposite)
        return (ahead - back) - float(self._required[index])

    def _distances(self, data: pin.GeometryData, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each pair's distance at ``q`` [m] (pairs inactive in ``data``: stale values)."""
        pin.updateGeometryPlacements(self.model, self._model_data, self.geometry, data, q)
        for index, request in enumerate(data.distanceRequests):
            request.gjk_initial_guess = coal.GJKInitialGuess.CachedGuess
            request.cached_gjk_guess = self._cold_guess(data, index)
            request.cached_support_func_guess = _SUPPORT_HINT
        pin.computeDistances(self.geometry, data)
        results = data.distanceResults
        return np.fromiter((r.min_distance for r in results), float, len(results))

    def pair_name(self, index: int) -> str:
        """Collision pair ``index`` as errors name it: ``forearm_link with box 'table'``."""
        pair = self.geometry.collisionPairs[index]
        return f"{self.labels[pair.first]} with {self.labels[pair.second]}"

    def _start(self, q: NDArray[np.float64]) -> Start:
        """The facts of ``q`` every motion from it needs (computed once, a few kept).

        Each pair's slack starts as its bounding spheres' (a lower bound): a pair is
        measured exactly only when a question about ``q`` needs it (:meth:`_measure`).
        """
        key = q.tobytes()
        start = self._starts.get(key)
        if start is None:
            model, data = self.model, self._model_data
            pin.computeJointJacobians(model, data, q)
            pin.updateGeometryPlacements(model, data, self.geometry, self.data)
            centres = self._placed_centres()
            bounds = self._bounds(centres)
            pairs = len(bounds)
            exact = np.zeros(pairs, dtype=bool)
            start = Start(
                q.copy(),
                bounds,
                exact,
                centres,
                data.J.copy(),
                np.zeros((pairs, 3)),
                np.full(pairs, math.nan),
                np.zeros((pairs, 3)),
                np.zeros((pairs, 2), dtype=np.int32),
            )
            if self._starts:
                self._inherit(start, next(reversed(self._starts.values())))
            self._starts[key] = start
            if len(self._starts) > STARTS_KEPT:
                del self._starts[next(iter(self._starts))]
        return start

    def _placed_centres(self) -> NDArray[np.float64]:
        """Each body's bounding sphere centre at :attr:`data`'s placements [m] (bodies, 3)."""
        robot = zip(self.data.oMg, self._centres[: self.bodies], strict=False)
        return np.array([*(place.act(c) for place, c in robot), *self._fixed]).reshape(-1, 3)

    def _bounds(self, centres: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each pair's slack bounded below by the bounding spheres at ``centres`` [m].

        The spheres' gap less the limit; for a scene pair, from the body's sphere to the
        obstacle itself.
        """
        first, second = centres[self._firsts], centres[self._seconds]
        apart = np.sqrt(np.einsum("ij,ij->i", first - second, first - second))
        bounds = apart - self._reaches - self._required
        if self.scene.obstacles:
            robot_centres = centres[: self.bodies]
            away = np.concatenate([o.distances(robot_centres) for o in self.scene])
            bounds[self._scene_pairs] = away[self._scene_at] - self._scene_radii
        return bounds

    def _inherit(self, start: Start, last: Start) -> None:
        """Take from ``last`` the measured slack of the pairs placed as they were there.

        A body whose joint's ancestors have the same coordinates in both states (to the
        bit) is placed the same to the bit, so a pair of two such bodies (or of one and
        the scene) measures the same: an agent's move of one joint leaves the pairs above
        it as the last state measured them.
        """
        changed = np.flatnonzero(start.q.view(np.int64) != last.q.view(np.int64))
        moved = np.zeros(self.model.njoints, dtype=bool)
        for joint in set(self._joint_of_q[changed].tolist()):
            moved[list(self.model.subtrees[joint])] = True
        kept = last.exact & ~moved[self._first_joints] & ~moved[self._second_joints]
        start.slack[kept] = last.slack[kept]
        start.exact[kept] = True
        start.normals[kept], start.gaps[kept] = last.normals[kept], last.gaps[kept]
        start.guesses[kept], start.hints[kept] = last.guesses[kept], last.hints[kept]

    def _measure(self, start: Start, pairs: NDArray[np.intp]) -> None:
        """Measure these pairs' slack at the start exactly (those not measured yet)."""
        pairs = pairs[~start.exact[pairs]]
        if not pairs.size:
            return
        model, geometry, data = self.model, self.geometry, self.data
        pin.updateGeometryPlacements(model, self._model_data, geometry, data, start.q)
        for index in pairs.tolist():
            distance, normal, guess, hint = self._query(index, None, _SUPPORT_HINT)
            start.slack[index] = distance - self._required[index]
            start.normals[index], start.gaps[index] = normal, math.nan  # found where needed
            start.guesses[index], start.hints[index] = guess, hint
        start.exact[pairs] = True

    def _least(self, start: Start, among: NDArray[np.intp]) -> int:
        """The pair of ``among`` of least slack at the start, measured exactly.

        Pairs are measured in the order of their bounds, until the next bound is no
        less than the least slack measured.
        """
        slack, exact = start.slack, start.exact
        least = min((float(s) for s in slack[among][exact[among]]), default=math.inf)
        for index in among[np.argsort(slack[among])].tolist():
            if slack[index] >= least:
                break
            if not exact[index]:
                self._measure(start, np.array([index]))
            least = min(least, float(slack[index]))
        return int(among[np.argmin(slack[among])])

    def clearance(self, q: NDArray[np.float64]) -> tuple[float, str]:
        """The least distance between a robot body and the scene at ``q`` [m], and the pair.

        The pair as errors name it: ``forearm_link with box 'table'``; (inf, "") for an
        empty scene.
        """
        if not self._scene_pairs.size:
            return math.inf, ""
        with self._lock:
            start = self._start(q)
            index = self._least(start, self._scene_pairs)
            distance = float(start.slack[index] + self._required[index])
        return distance, self.pair_name(index)

    def worst(self, q: NDArray[np.float64]) -> tuple[float, str, float]:
        """The pair nearest its limit at ``q``: its distance [m], its name, its limit [m].

        The limit is the margin from the scene, ``SELF_GAP_M`` within the robot.
        """
        if not self._required.size:
            return math.inf, "", 0.0
        with self._lock:
            start = self._start(q)
            index = self._least(start, self._all_pairs)
            limit = float(self._required[index])
            distance = float(start.slack[index]) + limit
        return distance, self.pair_name(index), limit

    def worst_bodies(self, q: NDArray[np.float64]) -> tuple[int, int]:
        """The geometry indices of :meth:`worst`'s pair at ``q`` (the robot's first)."""
        with self._lock:
            pair = self.geometry.collisionPairs[self._least(self._start(q), self._all_pairs)]
        return int(pair.first), int(pair.second)

    def placed(self, body: int, q: NDArray[np.float64]) -> tuple[coal.CollisionGeometry, Any]:
        """A body's shape as checked (a mesh's convex hull) and its pose at ``q`` (4x4)."""
        model, data = self.model, self.model.createData()
        geometry_data = self.geometry.createData()
        pin.updateGeometryPlacements(model, data, self.geometry, geometry_data, q)
        shape = self.geometry.geometryObjects[body].geometry
        return shape, geometry_data.oMg[body].homogeneous

    def admits(self, q: NDArray[np.float64]) -> bool:
        """Whether ``q`` keeps the margin from the scene and is free of self-contact."""
        distance, _, limit = self.worst(q)
        return distance >= limit

    def admits_motion(self, q_from: NDArray[np.float64], q_to: NDArray[np.float64]) -> bool:
        """Whether the motion from ``q_from`` (admitted) to ``q_to`` keeps the margin."""
        return self.reach(q_from, q_to) >= 1.0

    def reach(self, q_from: NDArray[np.float64], q_to: NDArray[np.float64]) -> float:
        """How far along the motion from ``q_from`` (admitted) to ``q_to`` the margin holds.

        1.0 all the way, else the fraction where it stops holding (``_reach``). The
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
        :data:`~mmagents.scene.motions.CUT_M` of any body's travel (0.0 if it does not hold
        at all). The motion is the straight line in the configuration's tangent space (an
        arc for a base that drives and turns); only the pairs it can bring closer are
        checked, one body moved by a joint that moves and the other not, by conservative
        advancement (:func:`~mmagents.scene.motions.advance`) from the start's distances.
        """
        model = self.model
        delta = pin.difference(model, q_from, q_to)
        moved = np.flatnonzero(delta)
        if not moved.size:
            return 1.0
        motion = self._motion(frozenset(self._joint_of[moved].tolist()))
        if not motion.pairs.size:
            return 1.0
        start = self._start(q_from)
        rates = motions.rates(start, delta, motion, self.weights)
        pending = start.slack[motion.pairs] < rates.speeds  # not proven by the spheres
        if not pending.any():
            return 1.0
        self._measure(start, motion.pairs[pending])
        check = _MotionCheck(self, start, (q_from, delta, q_to), rates, pending, motion.pairs)
        return motions.advance(check.slack_at, check.first(), check.speeds)

    def _motion(self, moving: frozenset[int]) -> Motion:
        """The pairs a motion of ``moving`` can change, and their bodies."""
        cached = self._motions.get(moving)
        if cached is not None:
            return cached
        model, objects = self.model, self.geometry.geometryObjects
        moved = set().union(*(model.subtrees[j] for j in moving))
        pairs, bodies, still = [], [], []
        for index, pair in enumerate(self.geometry.collisionPairs):
            first = objects[pair.first].parentJoint in moved
            if first != (objects[pair.second].parentJoint in moved):
                pairs.append(index)
                bodies.append(pair.first if first else pair.second)
                still.append(pair.second if first else pair.first)
        columns = None
        if len(moving) == 1:
            (joint,) = moving
            columns = slice(model.idx_vs[joint], model.idx_vs[joint] + model.nvs[joint])
        ends = np.array(bodies + still, dtype=np.intp)
        motion = Motion(np.array(pairs, dtype=np.intp), ends, self._radii[ends], columns)
        self._motions[moving] = motion
        return motion

    def collision(self, q: NDArray[np.float64]) -> InCollision | None:
        """What keeps ``q`` from being admitted, as the error a start there raises; None if none.

        The pair nearest its limit (:meth:`worst`), when it is within it; its
        :attr:`~mmagents.InCollision.reason` is what the viewer shows.
        """
        distance, pair, limit = self.worst(q)
        if distance >= limit:
            return None
        return InCollision(pair, length_from_si(distance), length_from_si(limit))

    def check_start(self, q: NDArray[np.float64]) -> float:
        """The start's clearance to the scene [m] (:meth:`clearance`).

        Raises:
            InCollision: within the margin of the scene, or in contact with itself
                (:meth:`collision`).
        """
        key = np.asarray(q, dtype=float).tobytes()
        with self._lock:
            answer = self._checked.get(key)
            if answer is None:  # measured once a start: every solve from it asks
                answer = self.collision(q)
                if answer is None:
                    answer = self.clearance(q)[0]
                self._checked[key] = answer
                if len(self._checked) > STARTS_KEPT:
                    del self._checked[next(iter(self._checked))]
        if isinstance(answer, InCollision):
            raise InCollision(answer.pair, answer.distance_mm, answer.margin_mm)  # a fresh one
        return answer


class _MotionCheck:
    """One motion being checked by a World (:meth:`World._reach`).

    Its pending pairs (those the spheres do not prove clear), each one's bounds, and where
    GJK last ended on each along the motion.
    """

    def __init__(
        self,
        world: World,
        start: Start,
        path: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
        rates: motions.Rates,
        pending: NDArray[np.bool_],
        pairs: NDArray[np.intp],
    ) -> None:
        self.world, self.start, (self.q_from, self.delta, self.q_to) = world, start, path
        pairs = pairs[pending]
        self.indices, self.speeds = pairs.tolist(), rates.speeds[pending].tolist()
        self.screw, self.levers = rates.screw, rates.levers[pending].tolist()
        self.planed = world._planed[pairs].tolist()
        self.required = world._required[pairs].tolist()
        self.guesses, self.hints = list(start.guesses[pairs]), list(start.hints[pairs])

    def closing(self, i: int, normal: tuple[float, float, float]) -> float:
        """How fast pending pair ``i``'s gap across ``normal``'s plane can close (inf: none)."""
        if self.screw is None or not self.planed[i]:
            return math.inf
        return motions.closing(self.screw, self.levers[i], normal)

    def first(self) -> list[Found]:
        """Each pending pair as found at the start (its gap found there where it is needed)."""
        start, world, indices = self.start, self.world, self.indices
        found = []
        for i, index in enumerate(indices):
            normal = start.normals[index].tolist()
            across = self.closing(i, (normal[0], normal[1], normal[2]))
            found.append(Found(float(start.slack[index]), float(start.gaps[index]), across))
        gapless = [
            i for i, f in enumerate(found) if f.closing < self.speeds[i] and math.isnan(f.gap)
        ]
        if gapless:  # at the start's placements
            pin.updateGeometryPlacements(
                world.model, world._model_data, world.geometry, world.data, start.q
            )
            for i in gapless:
                normal = start.normals[indices[i]].tolist()
                start.gaps[indices[i]] = world._gap(indices[i], (normal[0], normal[1], normal[2]))
                found[i] = found[i]._replace(gap=float(start.gaps[indices[i]]))
        return found

    def slack_at(self, t: float, which: list[int], carried: motions.Carried | None) -> list[Found]:
        """:data:`motions.SlackAt`: the pending pairs ``which`` at point ``t`` of the motion."""
        world = self.world
        q = pin.integrate(world.model, self.q_from, self.delta * t) if t < 1.0 else self.q_to
        pin.updateGeometryPlacements(world.model, world._model_data, world.geometry, world.data, q)
        bounds = [] if carried is None else world._bounds(world._placed_centres()).tolist()
        answers = []
        for i in which:
            index = self.indices[i]
            if carried is not None and carried(i, bounds[index]):
                answers.append(motions.slack_only(bounds[index]))  # the spheres carry it
                continue
            distance, normal, self.guesses[i], self.hints[i] = world._query(
                index, self.guesses[i], self.hints[i]
            )
            across = self.closing(i, normal)  # the plane's bound, used where it is the slower
            gap = world._gap(index, normal) if across < self.speeds[i] else -math.inf
            answers.append(Found(distance - self.required[i], gap, across))
        return answers
