"""A meshcat viewer: the robot, the target, and a solve played as an animation.

This is the only module that imports meshcat, and only when a Viewer is made, so the solver
runs without it. The meshcat server it starts listens on 127.0.0.1 only.
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import html as html_text
import io
import math
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from mmagents.foundation.errors import ViewerUnavailable
from mmagents.foundation.files import atomic_write
from mmagents.foundation.units import m_to_mm, mm_to_m
from mmagents.problem.solution import Solution
from mmagents.robot.joints import State
from mmagents.robot.meshes import visual_model
from mmagents.robot.robot import Robot
from mmagents.scene.scene import Scene

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from mmagents.motion.timing import Trajectory
    from mmagents.scene.collisions import World

#: What to install for the viewer (meshcat).
INSTALL_HINT = "pip install 'mmagents[viz]'"
#: Most frames an animation gets; longer solves are subsampled evenly.
MAX_FRAMES = 300
#: A pose target's triad: each axis this long [m].
TRIAD_LENGTH = 0.1
#: The camera stands at least this far from what it frames [m].
NEAREST = 0.6
LOCALHOST = "127.0.0.1"


def _meshcat() -> Any:
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import meshcat.transformations
    except ImportError:
        raise ViewerUnavailable(
            f"the viewer needs meshcat, which is not installed: {INSTALL_HINT}"
        ) from None
    return meshcat


#: The module that runs meshcat's server (see :mod:`mmagents.viz._server`).
SERVER_MODULE = "mmagents.viz._server"


def _start_server(timeout_s: float = 30.0) -> tuple[subprocess.Popen[bytes], str]:
    """Start meshcat's server on 127.0.0.1; return the process and its ZeroMQ address.

    The server runs with ``python -P``, so the working directory is never put on its
    ``sys.path``: started from a source checkout, it still imports the installed mmagents,
    not the checkout's folder of the same name. What it writes on stderr goes to a
    temporary file, whose last line the error names when it does not start.
    """
    errors = tempfile.TemporaryFile()
    process = subprocess.Popen(
        [sys.executable, "-P", "-u", "-m", SERVER_MODULE],
        stdout=subprocess.PIPE,
        stderr=errors,
        start_new_session=True,
    )
    deadline = time.monotonic() + timeout_s
    assert process.stdout is not None
    while time.monotonic() < deadline:
        line = process.stdout.readline().decode("utf-8", "replace").strip()
        if line.startswith("zmq_url="):
            errors.close()
            return process, line.removeprefix("zmq_url=")
        if not line and process.poll() is not None:
            break
    process.kill()
    process.wait()
    errors.seek(0)
    lines = errors.read().decode("utf-8", "replace").split("\n")
    errors.close()
    cause = next((x.strip() for x in reversed(lines) if x.strip()), "it printed nothing")
    raise ViewerUnavailable(f"the meshcat server did not start: {cause}")


class Viewer:
    """The robot in a meshcat scene.

    Args:
        robot: the robot to show.
        package_dirs: extra folders in which ``package://`` meshes are looked for.
    """

    def __init__(self, robot: Robot, package_dirs: Sequence[str | Path] = ()) -> None:
        meshcat = _meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        self.robot = robot
        self._meshcat = meshcat
        self._visualizer = MeshcatVisualizer(
            robot.model, pin.GeometryModel(), visual_model(robot, package_dirs)
        )
        self._server, zmq_url = _start_server()
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL on stdout
            self.viewer = meshcat.Visualizer(zmq_url=zmq_url)
        self._visualizer.initViewer(viewer=self.viewer)
        self._visualizer.loadViewerModel(rootNodeName=robot.name)
        self._overlay = ""
        self._chart = ""
        self.show(robot.neutral_state())

    @property
    def url(self) -> str:
        """Where a browser shows the live scene (http://127.0.0.1:PORT/static/)."""
        return str(self.viewer.url())

    def show(self, state: State) -> None:
        """Place the robot at ``state``."""
        self._visualizer.display(self.robot.q(state))

    def render_static(self) -> Any:
        """The scene as an IPython HTML object, for a notebook cell (it needs IPython)."""
        from html import escape

        from IPython.display import HTML

        page = escape(self.html(), quote=True)
        return HTML(
            f'<div><iframe srcdoc="{page}" style="width:100%;height:480px;border:0"></iframe></div>'
        )

    def show_target(
        self, target: ArrayLike, radius: float = 0.03, orientation: ArrayLike | None = None
    ) -> None:
        """A red sphere at the target (x, y, z) [mm]; for a pose, its frame as a triad.

        Args:
            target: the target's position [mm].
            radius: the sphere's radius [m].
            orientation: a pose target's rotation (3x3): x red, y green, z blue, 0.1 m long.
        """
        g, tf = self._meshcat.geometry, self._meshcat.transformations
        node = self.viewer["mmagents/target"]
        node.set_object(g.Sphere(radius), g.MeshLambertMaterial(color=0xE02020))
        placement = tf.translation_matrix(mm_to_m(target))
        node.set_transform(placement)
        if orientation is not None:
            placement[:3, :3] = np.asarray(orientation, dtype=float)
            triad = self.viewer["mmagents/target_frame"]
            triad.set_object(g.triad(TRIAD_LENGTH))
            triad.set_transform(placement)

    def show_scene(self, scene: Scene) -> None:
        """The scene's obstacles, grey and half transparent (``mmagents/scene/N``)."""
        g = self._meshcat.geometry
        material = g.MeshLambertMaterial(color=0x8A8F98, opacity=0.5, transparent=True)
        for number, obstacle in enumerate(scene, 1):
            placement = np.asarray(obstacle.placement.homogeneous, dtype=float)
            if obstacle.kind == "box":
                shape = g.Box(list(obstacle.dimensions))
            elif obstacle.kind == "sphere":
                shape = g.Sphere(obstacle.dimensions[0])
            else:  # meshcat's cylinders stand along their y: turned onto the scene's z
                radius, length = obstacle.dimensions
                shape = g.Cylinder(length, radius)
                placement = placement @ self._meshcat.transformations.rotation_matrix(
                    np.pi / 2, [1, 0, 0]
                )
            node = self.viewer[f"mmagents/scene/{number}"]
            node.set_object(shape, material)
            node.set_transform(placement)

    def body_points(self, state: State) -> NDArray[np.float64]:
        """Every joint's and the effector's world position at ``state`` [mm], shape (N, 3)."""
        model = self.robot.model
        data = model.createData()
        pin.framesForwardKinematics(model, data, self.robot.q(state))
        points = [data.oMi[i].translation for i in range(model.njoints)]
        points.append(data.oMf[self.robot.ee_frame_id].translation)
        return np.asarray(m_to_mm(np.array(points)))

    def show_path(self, points_mm: ArrayLike) -> None:
        """The end-effector path, a line through ``points_mm`` of shape (N, 3) [mm]."""
        g = self._meshcat.geometry
        points = np.asarray(mm_to_m(points_mm), dtype=np.float32).reshape(-1, 3).T  # (3, N)
        material = g.LineBasicMaterial(color=0x1060FF, linewidth=3)
        self.viewer["mmagents/path"].set_object(g.Line(g.PointsGeometry(points), material))

    def show_contact(self, world: World, state: State) -> str | None:
        """If ``state`` breaks the world's margin, its two nearest bodies in red.

        The robot's body as the checks see it (its mesh's convex hull), the obstacle
        redrawn red, and the reason above the scene. Returns the reason (the end of the line
        a solve from ``state`` is refused with: :attr:`InCollision.reason
        <mmagents.InCollision.reason>`), or None for a state clear of
        everything.
        """
        q = self.robot.q(state)
        collision = world.collision(q)
        if collision is None:
            return None
        g = self._meshcat.geometry
        red = g.MeshLambertMaterial(color=0xE02020, opacity=0.8, transparent=True)
        for body in world.worst_bodies(q):
            shape, placement = world.placed(body, q)
            drawn, local = _meshcat_shape(g, shape)
            node = self.viewer[f"mmagents/contact/{body}"]
            node.set_object(drawn, red)
            node.set_transform(np.asarray(placement, dtype=float) @ local)
        self._overlay = collision.reason
        return self._overlay

    def show_clearance(self, world: World, states: Sequence[State]) -> list[float]:
        """The clearance to the scene of each state [mm], charted under the scene.

        Returns the clearances (the chart's values).
        """
        from mmagents.viz.charts import path_clearance

        found, self._chart = path_clearance(world, states)
        return found

    def play(
        self,
        solution: Solution,
        target: ArrayLike,
        fps: int = 30,
        world: World | None = None,
        motion: Trajectory | None = None,
    ) -> int:
        """Animate a solve: base and arm together, path, target, and the final f_Obj.

        With ``world``, its scene is drawn and the clearance along the path charted
        (:meth:`show_clearance`). With ``motion`` (the solve timed,
        :func:`mmagents.motion.timed`), the animation plays it at real time: a frame every
        1/fps s of its clock (fewer a second for a motion longer than ``MAX_FRAMES`` / fps
        seconds, the playback still lasting its duration); meshcat's animation controls
        give its time slider.

        Returns:
            The number of animation frames (at most ``MAX_FRAMES``, evenly subsampled).
        """
        states = [solution.initial, *solution.trajectory]
        if world is not None and len(world.scene):
            self.show_scene(world.scene)
            self.show_clearance(world, states)
        picks = np.unique(
            np.linspace(0, len(states) - 1, min(len(states), MAX_FRAMES)).round().astype(int)
        )
        frames: list[State] = [states[i] for i in picks]
        if motion is not None and motion.duration > 0:
            count = min(MAX_FRAMES, max(2, math.ceil(motion.duration * fps) + 1))
            times = np.linspace(0.0, motion.duration, count)
            frames = [motion.state_at(float(t)) for t in times]
            fps = max(1, round((count - 1) / motion.duration))
        effector = [m_to_mm(self.robot.effector(s)) for s in states]
        pose = solution.pose
        self.show_target(target, orientation=None if pose is None else pose.target.rotation)
        self.show_path(effector)
        animation = self._meshcat.animation.Animation(default_framerate=fps)
        for frame_index, state in enumerate(frames):
            with animation.at_frame(self.viewer, frame_index) as frame:
                self._visualizer.viewer = frame
                try:
                    self.show(state)
                finally:
                    self._visualizer.viewer = self.viewer
        self.show(solution.final)
        self.viewer.set_animation(animation, play=True, repetitions=1)
        self._overlay = (
            f"{self.robot.name}: {solution.status.description}; "
            f"f_Obj {solution.f_obj_init_mm:.3f} mm \u2192 {solution.f_obj_mm:.3f} mm "
            f"in {solution.iterations} iterations"
        )
        label = f"f_Obj = {solution.f_obj_mm:.3f} mm"
        if pose is not None:
            self._overlay += (
                f"; orientation error {pose.orientation_error_init_deg:.3f} deg \u2192 "
                f"{pose.orientation_error_deg:.3f} deg"
            )
            label += f", {pose.orientation_error_deg:.2f} deg"
        self.show_label(label, np.asarray(target, dtype=float))
        bodies = [*self.body_points(solution.initial), *self.body_points(solution.final)]
        self.frame_view([*effector, *bodies, np.asarray(target, dtype=float)])
        if motion is not None:
            self._overlay += f"; timed: {motion.duration:.2f} s at real time"
        return len(frames)

    def show_label(self, text: str, at_mm: np.ndarray) -> None:
        """A text panel in the scene, 20 cm above ``at_mm`` [mm], readable in the live viewer."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        g, tf = self._meshcat.geometry, self._meshcat.transformations
        figure = plt.figure(figsize=(4, 0.8), dpi=100)
        figure.text(0.5, 0.5, text, ha="center", va="center", fontsize=22)
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", facecolor="white")
        plt.close(figure)
        texture = g.ImageTexture(image=g.PngImage(buffer.getvalue()))
        node = self.viewer["mmagents/label"]
        node.set_object(g.Box([0.9, 0.002, 0.18]), g.MeshBasicMaterial(map=texture))
        node.set_transform(tf.translation_matrix(mm_to_m(at_mm) + np.array([0.0, 0.0, 0.2])))

    def frame_view(self, points_mm: ArrayLike, nearest: float = NEAREST) -> None:
        """Aim the camera at the middle of ``points_mm`` (N, 3) [mm] and the origin.

        The camera stands back by the points' extent: a small arm fills the view as a large
        mobile manipulator does (pass the robot's :meth:`body_points`).

        Args:
            points_mm: points that must be in view [mm].
            nearest: the camera stays at least this far from the centre [m].
        """
        tf = self._meshcat.transformations
        everything = mm_to_m(
            np.vstack([np.asarray(points_mm, dtype=float).reshape(-1, 3), [[0.0, 0.0, 0.0]]])
        )
        centre = (everything.min(axis=0) + everything.max(axis=0)) / 2
        span = float(np.max(everything.max(axis=0) - everything.min(axis=0)))
        distance = max(nearest, 1.1 * span)
        self.viewer["/Cameras/default"].set_transform(tf.translation_matrix(centre))
        # In three.js camera coordinates (y up, z = -world y): from the side, a little above.
        self.viewer["/Cameras/default/rotated/<object>"].set_property(
            "position", [0.3 * distance, 0.45 * distance, distance]
        )

    def html(self) -> str:
        """A self-contained HTML page of the scene and animation; it opens offline.

        Every name in it (the robot's, its bodies', the scene's objects') is escaped, and
        the page carries a Content-Security-Policy that lets only its own inline scripts
        run (by their hashes, ``page_policy``): markup that came in with a name runs
        nothing.
        """
        page = str(self.viewer.static_html())
        if self._overlay:
            banner = (
                '<div id="mmagents-banner" style="position:fixed;top:8px;left:8px;z-index:10;'
                "font:16px sans-serif;background:rgba(255,255,255,.85);padding:6px 10px;"
                f'border-radius:4px">{html_text.escape(self._overlay)}</div>'
            )
            page = page.replace("</body>", banner + "</body>", 1)
        if self._chart:
            chart = (
                '<div id="mmagents-clearance" style="position:fixed;bottom:8px;left:8px;'
                f'z-index:10">{self._chart}</div>'
            )
            page = page.replace("</body>", chart + "</body>", 1)
        policy = html_text.escape(page_policy(page), quote=True)
        meta = f'<meta http-equiv="Content-Security-Policy" content="{policy}">'
        return page.replace("<head>", "<head>" + meta, 1)

    def save_html(self, path: str | Path) -> None:
        """Write :meth:`html` to ``path``, atomically."""
        page = self.html()
        with atomic_write(path) as stream:
            stream.write(page)

    def close(self) -> None:
        """Stop the meshcat server."""
        if self._server.poll() is None:
            self._server.kill()
        self._server.wait()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


#: An inline script of a page: its text, exactly as the browser hashes it.
_INLINE_SCRIPT = re.compile(r"<script>(.*?)</script>", re.DOTALL)


def page_policy(page: str, frame_ancestors: str | None = None) -> str:
    """The Content-Security-Policy of a viewer page: its own inline scripts, nothing else.

    Each inline script of ``page`` (meshcat's bundle and the scene's commands) is allowed
    by its SHA-256; no other script, no inline event handler (``onerror=``), no plugin,
    no form and no ``<base>`` can act. Styles may be inline (meshcat's own and the
    banner's), images may be data or blob URLs (the scene's textures), and it may fetch
    data URLs only (meshcat decodes its commands so).

    Args:
        page: the page, as it will be served.
        frame_ancestors: who may frame it (``'self'`` for the app's own page); a
            ``<meta>`` policy cannot say this, so the page's own copy leaves it out.
    """
    hashes = " ".join(
        "'sha256-"
        + base64.b64encode(hashlib.sha256(script.encode("utf-8")).digest()).decode("ascii")
        + "'"
        for script in _INLINE_SCRIPT.findall(page)
    )
    policy = (
        f"default-src 'none'; script-src {hashes}; style-src 'unsafe-inline'; "
        "img-src data: blob:; connect-src data:; object-src 'none'; base-uri 'none'; "
        "form-action 'none'"
    )
    if frame_ancestors is not None:
        policy += f"; frame-ancestors {frame_ancestors}"
    return policy


__all__ = ["INSTALL_HINT", "Viewer", "ViewerUnavailable", "page_policy"]


def _meshcat_shape(g: Any, shape: Any) -> tuple[Any, NDArray[np.float64]]:
    """A coal shape as meshcat geometry, and the pose of that geometry in the shape's frame.

    A convex hull as its triangles; a box, sphere or cylinder as meshcat's (whose cylinders
    stand along their y); another shape as its bounding sphere.
    """
    import coal

    local = np.eye(4)
    if isinstance(shape, coal.ConvexBase):
        vertices = np.asarray(shape.points(), dtype=np.float32)
        faces = [[*(shape.polygons(i)[k] for k in range(3))] for i in range(shape.num_polygons)]
        return g.TriangularMeshGeometry(vertices, np.asarray(faces, dtype=np.uint32)), local
    if isinstance(shape, coal.Box):
        return g.Box(list(2 * np.asarray(shape.halfSide))), local
    if isinstance(shape, coal.Sphere):
        return g.Sphere(shape.radius), local
    if isinstance(shape, coal.Cylinder):
        local[:3, :3] = pin.rpy.rpyToMatrix(np.pi / 2, 0.0, 0.0)
        return g.Cylinder(2 * shape.halfLength, shape.radius), local
    return g.Sphere(float(shape.aabb_radius)), local
