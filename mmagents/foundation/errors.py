"""The exceptions mmagents raises: one root, each subclass naming the bad value and the choices.

Every error of bad input names the field at fault as data (:attr:`MMAgentsError.field`, a
path such as ``target`` or ``footsteps.joint``), never as an adapter's words: the CLI says
``--target``, the app its form field. Every one survives pickling (worker processes, Dask)
with its message and attributes.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


def _listing(choices: Iterable[str], limit: int = 40) -> str:
    items = list(choices)
    shown = ", ".join(items[:limit])
    return shown + (f", ... ({len(items) - limit} more)" if len(items) > limit else "")


def _rebuilt(kind: type[MMAgentsError], args: tuple[Any, ...], state: dict[str, Any]) -> Any:
    """An error as it was pickled: its class, message arguments and attributes."""
    error = kind.__new__(kind)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error


class MMAgentsError(Exception):
    """Root of every error mmagents raises on bad input.

    Attributes:
        field: the path of the input field at fault, where one is (``target``,
            ``footsteps.joint``, ``epsilon``); each adapter names it in its own words.
    """

    field: str | None = None

    def __reduce__(self) -> tuple[Any, ...]:
        # Subclasses take other arguments than their message: rebuild them from their state.
        return (_rebuilt, (type(self), self.args, dict(self.__dict__)))


class UrdfError(MMAgentsError):
    """A URDF file is missing, malformed, or describes a model Pinocchio cannot build."""

    field = "robot"

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"cannot load URDF {path}: {problem}")


class RobotNotFound(MMAgentsError):
    """A robot name is neither bundled nor a path to an existing file."""

    field = "robot"

    def __init__(self, name: str, bundled: Iterable[str]) -> None:
        self.name = name
        self.bundled = tuple(bundled)
        super().__init__(
            f"{shown(name)} is not a bundled robot nor an existing URDF file; "
            f"bundled robots are: {_listing(self.bundled)}"
        )


class FrameNotFound(MMAgentsError):
    """An end-effector frame name is not a frame of the robot."""

    field = "ee_frame"

    def __init__(self, frame: str, robot: str, frames: Iterable[str]) -> None:
        self.frame = frame
        self.frames = tuple(frames)
        super().__init__(
            f"{frame!r} is not a frame of {robot}; frames are: {_listing(self.frames)}"
        )


class AmbiguousFrame(MMAgentsError):
    """No end-effector frame was named and several are equally plausible."""

    field = "ee_frame"

    def __init__(self, robot: str, frames: Iterable[str]) -> None:
        self.frames = tuple(frames)
        super().__init__(
            f"{robot} has several plausible end-effector frames: {_listing(self.frames)}; "
            "name the one to drive"
        )


class JointNotFound(MMAgentsError):
    """A joint name or 1-based index does not name an actuated joint of the robot."""

    field = "broken"

    def __init__(self, joint: str, robot: str, joints: Iterable[str]) -> None:
        self.joint = joint
        self.joints = tuple(joints)
        super().__init__(
            f"{joint!r} is not an actuated joint of {robot} (give a name or a 1-based index); "
            f"joints are: {_listing(f'{i}={n}' for i, n in enumerate(self.joints, start=1))}"
        )


class InvalidInput(MMAgentsError):
    """An input has the wrong type or length, is not finite, or is out of its valid range.

    Args:
        what: what the value is, in words (``"footstep policy"``).
        value: the value given.
        expected: what is valid instead.
        field: the field's path (default ``what``).
    """

    def __init__(self, what: str, value: object, expected: str, field: str | None = None) -> None:
        self.what = what
        self.value = value
        self.expected = expected
        self.field = field or what
        super().__init__(f"invalid {what}: {shown(value)}; expected {expected}")


def shown(value: object, limit: int = 120) -> str:
    """``repr(value)`` cut to ``limit`` characters, as errors show it (a hostile one is huge)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[: limit - 5]}...{text[-2:]}"


class InCollision(MMAgentsError):
    """The start is within the margin of an obstacle or of the robot itself.

    Attributes:
        pair: the two bodies closest ("forearm_link with box 'table'").
        distance_mm: their distance [mm] (negative: they overlap by that much).
        margin_mm: the margin [mm].
        where: whose start, when not the solve's own ("task 2: ").
    """

    field = "start"

    def __init__(self, pair: str, distance_mm: float, margin_mm: float, where: str = "") -> None:
        self.pair, self.distance_mm, self.margin_mm = pair, distance_mm, margin_mm
        super().__init__(f"{where}the start is {self.reason}")

    @property
    def reason(self) -> str:
        """The collision in words, the one place they are written.

        ``in collision: forearm_link with box 'table' (2.0 mm apart, the margin is 10 mm)``:
        the message's end, and what the viewer writes over a state in collision.
        """
        return (
            f"in collision: {self.pair} ({self.distance_mm:.1f} mm apart, "
            f"the margin is {self.margin_mm:g} mm)"
        )


class UnitsWarning(UserWarning):
    """An input's numbers look as if they were given in another unit than the one asked."""


class PlatformUnreachable(MMAgentsError):
    """The XMPP server cannot be reached (or the embedded one did not start)."""

    field = "xmpp"

    def __init__(self, address: str, why: str) -> None:
        super().__init__(f"cannot reach the XMPP server at {address}: {why}")
        self.address = address


class ViewerUnavailable(MMAgentsError):
    """meshcat is not installed, or its server could not start."""


class AppUnavailable(MMAgentsError):
    """The app's packages (Starlette, uvicorn, meshcat) are not installed."""


class AppError(MMAgentsError):
    """A request the app cannot answer (not a bad value of the solve's own).

    Attributes:
        status: the HTTP status to answer with.
    """

    def __init__(self, message: str, status: int = 400, field: str | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.field = field


class Busy(MMAgentsError):
    """The app's page already runs a job."""

    def __init__(self, kind: str) -> None:
        super().__init__(
            f"a {kind} is already running on this page; wait for it or cancel it first"
        )


class OutputError(MMAgentsError):
    """An output file cannot be written: nothing was replaced or half-written.

    Attributes:
        path: the path as given.
    """

    def __init__(self, path: str, why: str) -> None:
        super().__init__(f"cannot write {path}: {why}")
        self.path = path


def printable(text: str) -> str:
    r"""``text`` with its control characters escaped, so a name prints as one plain line.

    A name from a URDF or a scene (``&#10;`` in XML is a newline) could otherwise start a
    line of its own in a text summary, or move the terminal's cursor (``\x1b``): each
    control character (Unicode's Cc and Cf, and the line and paragraph separators) is shown
    as Python writes it in a string (``\n``, ``\x1b``, ``\u202e``); other text is kept.
    """
    import unicodedata

    if text.isprintable():
        return text
    return "".join(
        repr(char)[1:-1] if unicodedata.category(char) in ("Cc", "Cf", "Zl", "Zp") else char
        for char in text
    )
