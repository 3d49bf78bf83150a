"""The exceptions mmagents raises: one root, each subclass naming the bad value and the choices."""

from __future__ import annotations

from collections.abc import Iterable


def _listing(choices: Iterable[str], limit: int = 40) -> str:
    items = list(choices)
    shown = ", ".join(items[:limit])
    return shown + (f", ... ({len(items) - limit} more)" if len(items) > limit else "")


class MMAgentsError(Exception):
    """Root of every error mmagents raises on bad input.

    Attributes:
        parameter: the name of the API parameter at fault, where one is (the CLI names its
            option from it); else None.
    """

    parameter: str | None = None


class UrdfError(MMAgentsError):
    """A URDF file is missing, malformed, or describes a model Pinocchio cannot build."""

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"cannot load URDF {path}: {problem}")


class RobotNotFound(MMAgentsError):
    """A robot name is neither bundled nor a path to an existing file."""

    def __init__(self, name: str, bundled: Iterable[str]) -> None:
        self.name = name
        self.bundled = tuple(bundled)
        super().__init__(
            f"{name!r} is not a bundled robot nor an existing URDF file; "
            f"bundled robots are: {_listing(self.bundled)}"
        )


class FrameNotFound(MMAgentsError):
    """An end-effector frame name is not a frame of the robot."""

    def __init__(self, frame: str, robot: str, frames: Iterable[str]) -> None:
        self.frame = frame
        self.frames = tuple(frames)
        super().__init__(
            f"{frame!r} is not a frame of {robot}; frames are: {_listing(self.frames)}"
        )


class AmbiguousFrame(MMAgentsError):
    """No end-effector frame was named and several are equally plausible."""

    parameter = "ee_frame"

    def __init__(self, robot: str, frames: Iterable[str]) -> None:
        self.frames = tuple(frames)
        super().__init__(
            f"{robot} has several plausible end-effector frames: {_listing(self.frames)}; "
            "name the one to drive"
        )


class JointNotFound(MMAgentsError):
    """A joint name or 1-based index does not name an actuated joint of the robot."""

    def __init__(self, joint: str, robot: str, joints: Iterable[str]) -> None:
        self.joint = joint
        self.joints = tuple(joints)
        super().__init__(
            f"{joint!r} is not an actuated joint of {robot} (give a name or a 1-based index); "
            f"joints are: {_listing(f'{i}={n}' for i, n in enumerate(self.joints, start=1))}"
        )


class InvalidInput(MMAgentsError):
    """A numeric input has the wrong length, is not finite, or is out of its valid range."""

    def __init__(self, what: str, value: object, expected: str) -> None:
        self.what = what
        self.value = value
        super().__init__(f"invalid {what}: {value!r}; expected {expected}")


class UnitsWarning(UserWarning):
    """An input's numbers look as if they were given in another unit than the one asked."""
