"""The viewer: a robot and a solve in meshcat, and self-contained HTML pages of them.

meshcat is imported only when a :class:`Viewer` is made (see :mod:`~mmagents.viz.viewer`);
:mod:`~mmagents.robot.meshes` finds a URDF's meshes within bounds, and
:mod:`~mmagents.viz._server` is meshcat's server pinned to 127.0.0.1.
"""

from mmagents.robot.meshes import MissingMeshWarning
from mmagents.viz.viewer import INSTALL_HINT, Viewer, ViewerUnavailable

__all__ = ["INSTALL_HINT", "MissingMeshWarning", "Viewer", "ViewerUnavailable"]
