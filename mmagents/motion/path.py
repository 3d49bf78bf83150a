"""A Solution's path as a robot drives it: straight joint segments and the base's own moves.

The agents' path is a list of states, one per accepted move: a single joint's move, or the
base's (a drive along its heading, a turn in place, or an arc of a circle about a point
of its wheels' axis). :func:`segments` reads it as the motions between consecutive kept
states: a :class:`JointSegment` is the straight line in joint space (the line the scene's
motion check follows, :meth:`World.reach <mmagents.scene.World.reach>`); a
:class:`BaseSegment` is the base's drive, turn or arc, which never slides sideways (a
differential drive's). :func:`shortcut` replaces runs of moves, the base's among them, by
a straight joint segment and the base's few moves (turn, drive, turn) where that keeps
the joint limits and, with a World, the margin.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mmagents.foundation.errors import InvalidInput

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from numpy.typing import NDArray

    from mmagents.robot.joints import State
    from mmagents.robot.robot import Robot
    from mmagents.scene.collisions import World

#: How far a base move's end may be from the drive, turn or arc that starts as it did [m]:
#: the agents' moves end on theirs to rounding; a larger gap is a base that slid sideways.
BASE_TOLERANCE_M = 1e-6
#: Below this turn [rad] a base move is a drive (no arc); below this drive [m], a turn.
STRAIGHT_RAD, IN_PLACE_M = 1e-12, 1e-12


@dataclass(frozen=True)
class JointSegment:
    """The straight line in joint space from ``start`` to ``end`` (joint values, SI), base still.

    Attributes:
        start: the joints' values at the start [rad or m], one per actuated joint.
        end: and at the end.
        base: the base the whole segment keeps (x [m], y [m], theta [rad]); None without one.
    """

    start: tuple[float, ...]
    end: tuple[float, ...]
    base: tuple[float, float, float] | None

    @property
    def delta(self) -> NDArray[np.float64]:
        """The joints' change over the segment, shape (n,)."""
        return np.subtract(self.end, self.start)


@dataclass(frozen=True)
class BaseSegment:
    """The base's move from ``start``: a drive of ``length`` [m] while it turns by ``turn`` [rad].

    ``turn`` 0 is a drive along the heading, ``length`` 0 a turn in place, both an arc of
    constant curvature ``turn / length``: the base never moves sideways.

    Attributes:
        start: the base at the start (x [m], y [m], theta [rad]).
        length: the signed distance driven along the heading [m] (negative: backward).
        turn: the signed change of heading [rad] (positive: counter-clockwise).
        joints: the joints' values the whole segment keeps.
    """

    start: tuple[float, float, float]
    length: float
    turn: float
    joints: tuple[float, ...]

    def at(self, driven: float, heading: float) -> tuple[float, float]:
        """The base's (x, y) [m] once it drove ``driven`` [m] and heads at ``heading`` [rad]."""
        x0, y0, theta0 = self.start
        if abs(self.turn) < STRAIGHT_RAD:  # a drive: the heading stays
            return x0 + driven * math.cos(theta0), y0 + driven * math.sin(theta0)
        if abs(self.length) < IN_PLACE_M:  # a turn in place
            return x0, y0
        radius = self.length / self.turn  # signed: the circle's centre on the left if > 0
        return (
            x0 + radius * (math.sin(heading) - math.sin(theta0)),
            y0 - radius * (math.cos(heading) - math.cos(theta0)),
        )

    @property
    def end(self) -> tuple[float, float, float]:
        """The base at the end (x [m], y [m], theta [rad])."""
        heading = self.start[2] + self.turn
        return (*self.at(self.length, heading), heading)


Segment = JointSegment | BaseSegment


def base_segment(
    start: tuple[float, float, float], end: tuple[float, float, float], joints: tuple[float, ...]
) -> BaseSegment:
    """The drive, turn or arc from the base ``start`` that ends at ``end``.

    Raises:
        InvalidInput: naming ``trajectory``: no such move ends there (the base would slide
            sideways by more than :data:`BASE_TOLERANCE_M`).
    """
    x0, y0, theta0 = start
    dx, dy = end[0] - x0, end[1] - y0
    turn = end[2] - theta0
    middle = theta0 + 0.5 * turn  # a circle's chord lies along the mean heading
    along = dx * math.cos(middle) + dy * math.sin(middle)
    sideways = -dx * math.sin(middle) + dy * math.cos(middle)
    half = 0.5 * turn
    length = along if abs(half) < STRAIGHT_RAD else along * half / math.sin(half)
    segment = BaseSegment(start, length, turn, joints)
    reached = segment.end
    gap = math.hypot(reached[0] - end[0], reached[1] - end[1])
    if abs(sideways) > BASE_TOLERANCE_M or gap > BASE_TOLERANCE_M:
        raise InvalidInput(
            "trajectory",
            f"a base move from {start} to {end}",
            "a drive, a turn or an arc (a differential drive does not move sideways: "
            f"{1e3 * max(abs(sideways), gap):.3g} mm off)",
        )
    return segment


def segments(states: Sequence[State]) -> list[JointSegment | BaseSegment]:
    """The motions between consecutive states: a joint segment, or the base's move.

    A change of the base and of joints at once is two segments: the joints first (at the
    base's start), then the base.
    """
    found: list[JointSegment | BaseSegment] = []
    for before, after in itertools.pairwise(states):
        if before.joints != after.joints:
            found.append(JointSegment(before.joints, after.joints, before.base))
        if before.base != after.base:
            if before.base is None or after.base is None:
                raise InvalidInput("trajectory", after, "states that all have a base, or none")
            found.append(base_segment(before.base, after.base, after.joints))
    return found


def shortcut(
    robot: Robot,
    states: Sequence[State],
    world: World | None = None,
    duration: Callable[[JointSegment | BaseSegment], float] | None = None,
) -> list[State]:
    """The states kept once runs of moves are replaced by fewer, longer motions.

    From each kept state, a later state as far along as found (doubling the reach, then
    halving back: the farthest admitted one is not looked for past a refused one) becomes
    the next kept state, reached by a *direct* motion: the joints' straight segment (the
    base still), then, if the base moved, its own drive, turn or arc when one such move
    ends there, or else a turn toward where it goes, a drive there (forward or backward,
    whichever turns less) and a turn to its heading. The base's intermediate states are
    kept too: each consecutive pair of kept states is one joint segment or one base move.

    A direct motion is admitted when each joint stays within its limits (a straight line
    between values within them does), a continuous joint turns by less than half a turn
    (the scene's check goes the short way), with a ``world`` every piece keeps the margin
    and the robot clear of itself (:meth:`World.admits_motion
    <mmagents.scene.World.admits_motion>`; joint segments sampled too, see
    :func:`admitted`; a base's turn by less than half a turn, as the check goes the short
    way), and, given ``duration`` (a segment's time [s]), it takes no longer
    than the moves it replaces (a turn, a drive and a turn may take longer than the base's
    arcs). The first and the last state are always kept; one agents' move is kept as it is.
    """
    if len(states) < 3:
        return list(states)
    search = _Search(robot, states, world, duration)
    kept = [states[0]]
    i = 0
    while i < len(states) - 1:
        j, plan = search.farthest(i)
        kept += plan
        i = j
    return kept


class _Search:
    """The shortcut's search over one path: which later states a direct motion reaches."""

    def __init__(
        self,
        robot: Robot,
        states: Sequence[State],
        world: World | None,
        duration: Callable[[Segment], float] | None,
    ) -> None:
        self.robot, self.states, self.world, self.duration = robot, states, world, duration
        self.continuous = [i for i, j in enumerate(robot.joints) if j.kind == "continuous"]
        self.elapsed = [0.0]  # the agents' path's time to each state, by ``duration``
        if duration is not None:
            for before, after in itertools.pairwise(states):
                moved = sum(duration(s) for s in segments([before, after]))
                self.elapsed.append(self.elapsed[-1] + moved)

    def farthest(self, i: int) -> tuple[int, list[State]]:
        """A far state directly reached from state ``i``, and the states its motion passes."""
        last = len(self.states) - 1
        good, plan = i + 1, [self.states[i + 1]]  # the agents' own move: admitted by their solve
        bad = last + 1
        reach = 2
        while i + reach <= last:  # doubling: 2, 4, 8, ... moves ahead, then the last state
            found = self.direct(i, i + reach)
            if found is None:
                bad = i + reach
                break
            good, plan = i + reach, found
            reach *= 2
        else:
            if good < last:
                found = self.direct(i, last)
                if found is not None:
                    return last, found
                bad = last
        while bad - good > 1:  # halving back between the farthest admitted and a refused one
            middle = (good + bad) // 2
            found = self.direct(i, middle)
            if found is None:
                bad = middle
            else:
                good, plan = middle, found
        return good, plan

    def direct(self, i: int, k: int) -> list[State] | None:
        """The states the direct motion from state ``i`` to ``k`` passes (``k`` last), or None."""
        robot, world = self.robot, self.world
        start, end = self.states[i], self.states[k]
        passed: list[State] = []
        here = start
        if start.joints != end.joints:
            here = start._replace(joints=end.joints)
            if not admitted(robot, start, here, world, self.continuous):
                return None
            passed.append(here)
        if start.base is not None and end.base is not None and start.base != end.base:
            for base in base_route(start.base, end.base):
                after = here._replace(base=base)
                if world is not None and not _base_admitted(robot, here, after, world):
                    return None
                passed.append(after)
                here = after
        elif start.base != end.base:
            return None
        if not passed or passed[-1] != end:
            passed.append(end)
        if self.duration is not None:
            taken = sum(self.duration(s) for s in segments([start, *passed]))
            if taken > self.elapsed[k] - self.elapsed[i]:
                return None
        return passed


def base_route(
    start: tuple[float, float, float], end: tuple[float, float, float]
) -> list[tuple[float, float, float]]:
    """The base's states from ``start`` to ``end``: one drive, turn or arc; or turn, drive, turn.

    The drive goes forward or backward, whichever makes the two turns less; the last state
    is ``end`` itself.
    """
    try:
        base_segment(start, end, ())
    except InvalidInput:
        pass
    else:
        return [end]
    x0, y0, theta0 = start
    x1, y1, theta1 = end
    toward = math.atan2(y1 - y0, x1 - x0)
    best: tuple[float, float] | None = None
    for heading in (toward, toward + math.pi):  # forward, backward
        first = _wrapped(heading - theta0)
        cost = abs(first) + abs(theta1 - theta0 - first)
        if best is None or cost < best[0]:
            best = (cost, first)
    assert best is not None
    heading = theta0 + best[1]
    route = [] if best[1] == 0.0 else [(x0, y0, heading)]
    route.append((x1, y1, heading))
    if heading != theta1:
        route.append(end)
    return route


def _wrapped(angle: float) -> float:
    """``angle`` [rad] within [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _base_admitted(robot: Robot, start: State, end: State, world: World) -> bool:
    """Whether the world admits the base's move from ``start`` to ``end`` (one piece).

    A turn of half a turn or more is not: the World's check would follow the other way.
    """
    assert start.base is not None and end.base is not None
    if abs(end.base[2] - start.base[2]) >= math.pi:
        return False
    return world.admits_motion(robot.q(start), robot.q(end))


#: A shortcut's states checked on the way, every so much of its largest joint move [rad].
SAMPLE_RAD = math.radians(0.5)


def admitted(
    robot: Robot, start: State, end: State, world: World | None, continuous: list[int] | None = None
) -> bool:
    """Whether the straight joint segment from ``start`` to ``end`` (the base still) may run.

    ``continuous``: the continuous joints' places (default: the robot's).

    With a world: its motion check, and each state every ``SAMPLE_RAD`` (0.5 deg) of the
    largest joint move admitted too: the motion check lets a body come up to
    ``motions.DIP_M`` (0.5 mm) within its limit between its measurements, the sampled
    states keep the limit itself.
    """
    if continuous is None:
        continuous = [i for i, j in enumerate(robot.joints) if j.kind == "continuous"]
    change = np.subtract(end.joints, start.joints)
    if any(abs(change[i]) >= math.pi for i in continuous):
        return False
    if world is None:
        return True
    if not world.admits_motion(robot.q(start), robot.q(end)):
        return False
    samples = int(float(np.abs(change).max(initial=0.0)) / SAMPLE_RAD) + 2
    for fraction in np.linspace(0.0, 1.0, samples)[1:-1]:
        joints = tuple(np.add(start.joints, fraction * change).tolist())
        if not world.admits(robot.q(start._replace(joints=joints))):
            return False
    return True


def length(path: Sequence[JointSegment | BaseSegment]) -> tuple[float, float]:
    """The path's joint-space length [rad or m] and the base's driven distance [m].

    The first is the sum of the joint segments' Euclidean norms.
    """
    joints = sum(float(np.linalg.norm(s.delta)) for s in path if isinstance(s, JointSegment))
    base = sum(abs(s.length) for s in path if isinstance(s, BaseSegment))
    return joints, base


__all__ = [
    "BASE_TOLERANCE_M",
    "BaseSegment",
    "JointSegment",
    "Segment",
    "admitted",
    "base_route",
    "base_segment",
    "length",
    "segments",
    "shortcut",
]
