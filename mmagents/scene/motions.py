"""How far a motion keeps the margin: conservative advancement, each body's speed bounded.

A motion is the straight line in the configuration's tangent space from ``q_from`` to
``q_to`` (an arc for a base that drives and turns), parametrised by ``t`` in [0, 1]. Where
a pair is ``d`` apart and its limit is ``l`` (the margin from the scene, 0 within the
robot), its moving body cannot close the slack ``d - l`` before it has travelled that far;
each body's travel per unit of ``t`` is bounded (:func:`rates`), so a pair is measured again
where it could first have used up its slack and :data:`DIP_M` more (:func:`advance`): along
an admitted motion no pair comes more than :data:`DIP_M` within its limit, and wherever
it could have come within its limit at all it is measured at the motion's end, which keeps
the limit. Far from everything the first check proves the whole motion clear.

One joint moving turns its bodies about a fixed screw, and a measured pair of convex
shapes gives a plane between them as well (coal's normal): the two stay at least their
gap across that plane apart less how far the moved body's points can travel towards it
(:func:`closing`), which for a motion along the plane (a base driving over a table, a
torso sliding up its column) is little or nothing. A pair is measured again when the
later of the two bounds says so (:func:`later`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    import pinocchio as pin
    from numpy.typing import NDArray

#: How far within its limit a pair can come between two checks of a motion, at most [m]
#: (0.5 mm): a pair measured with slack ``s`` is measured again before its body could have
#: travelled ``s + DIP_M``. The distance changes no faster than the body travels, so this
#: holds whatever the shapes; a pair that sits at its limit is measured every 0.5 mm of
#: travel.
DIP_M = 0.0005
#: How close to the margin a motion cut short ends [m] (of any body's travel).
CUT_M = 0.0001
#: The least speed bound used [m per unit of motion] (a divisor).
_SLOWEST = 1e-12


#: ``carried(i, bound)``: whether ``bound``, a lower bound of pair ``i``'s slack at the
#: point of the motion being measured [m], carries that pair past the motion's end.
Carried = Callable[[int, float], bool]


class Found(NamedTuple):
    """What a pair's measurement at a point of a motion says of the rest of it.

    Attributes:
        slack: the pair's distance less its limit [m] (or a lower bound of it).
        gap: its gap across the plane between its shapes, less its limit [m]: at most
            ``slack`` (-inf: no plane, the shapes not both convex, or not measured; nan or
            -inf where it is not needed, ``closing`` no slower than the speed bound).
        closing: how fast the gap can close [m per unit of motion] (inf: no plane).
    """

    slack: float
    gap: float
    closing: float


def slack_only(slack: float) -> Found:
    """A :class:`Found` of ``slack`` alone (a bounding spheres' bound, a pair with no plane)."""
    return Found(slack, -math.inf, math.inf)


#: ``slack_at(t, which, carried)``: what the pairs ``which`` (their places in the motion's
#: pairs) are found at point ``t`` of the motion (:class:`Found`); a pair that ``carried``
#: (if given) says is carried past the end by its bounding spheres' bound gets that bound,
#: unmeasured.
SlackAt = Callable[[float, list[int], Carried | None], list[Found]]


class Start(NamedTuple):
    """A state's facts, shared by every motion that leaves it (a round's proposals).

    Attributes:
        q: the state.
        slack: each pair's distance less its limit [m]: a lower bound, exact where
            ``exact`` (both refined in place as pairs are measured).
        exact: which of ``slack`` are measured.
        centres: each body's AABB centre in the world [m], shape (bodies, 3): the
            robot's, then the scene's.
        jacobian: the joints' Jacobians in the world frame, Pinocchio's ``data.J`` (6, nv).
        normals: each measured pair's plane between its shapes, coal's unit normal
            (pairs, 3).
        gaps: each measured pair's gap across that plane less its limit [m], found the
            first time a motion needs it (nan until then).
        guesses: where coal's GJK ended on each measured pair (pairs, 3), and
        hints: the vertices its support functions ended at (pairs, 2): where a measure
            of the pair further along a motion from here starts.
    """

    q: NDArray[np.float64]
    slack: NDArray[np.float64]
    exact: NDArray[np.bool_]
    centres: NDArray[np.float64]
    jacobian: NDArray[np.float64]
    normals: NDArray[np.float64]
    gaps: NDArray[np.float64]
    guesses: NDArray[np.float64]
    hints: NDArray[np.int32]


class Screw(NamedTuple):
    """A motion of one joint: its bodies turn about a fixed screw, ``v + w x p`` at ``p``.

    Attributes:
        turn: ``w``, the turn per unit of motion [rad].
        slide: ``v``, the velocity of the world's origin as if it moved with the bodies [m].
        pitch: how far the bodies slide along the axis per unit of ``w`` (``v.w / |w|^2``;
            0 without a turn) [m/rad].
    """

    turn: tuple[float, float, float]
    slide: tuple[float, float, float]
    pitch: float


class Rates(NamedTuple):
    """How fast a motion can close each pair's distance, and across a plane.

    Attributes:
        speeds: each pair's closing speed bound [m per unit of motion] (:func:`rates`).
        screw: the motion's screw (None: several joints move).
        levers: each pair's bound of how far its points are from the screw's axis [m],
            the nearer of its two bodies (0 without a turn).
    """

    speeds: NDArray[np.float64]
    screw: Screw | None
    levers: NDArray[np.float64]


class Motion(NamedTuple):
    """What a motion of some joints is checked with.

    Attributes:
        pairs: the pairs the motion can bring closer (one body moved, the other not).
        ends: each pair's moved body, then each pair's still one (2 x pairs).
        radii: the AABB radius of each of ``ends`` [m].
        columns: the tangent coordinates of the one joint moving (None: several move).
    """

    pairs: NDArray[np.intp]
    ends: NDArray[np.intp]
    radii: NDArray[np.float64]
    columns: slice | None


def rates(
    start: Start, delta: NDArray[np.float64], motion: Motion, weights: NDArray[np.float64]
) -> Rates:
    """How fast each pair can close its distance along the motion [m per unit of it].

    One joint moving (an agent's move: a joint, or the base) turns its subtree rigidly
    about a fixed screw: each point's speed is constant, ``|v + w x p|`` at the start, and a
    body's is at most its centre's plus ``|w|`` times its radius. A pair's distance is that
    of the moved body from the still one, or as well of the still one moved back by the
    inverse motion from the body where it started: it closes no faster than the slower of
    the two bodies would move (a base's body near the axis its upper arm turns about
    bounds the pair better than the arm does). Several joints: the bound
    ``weights . |delta|`` of the moved body. For :func:`closing`, the screw and each
    pair's lever: a body's points are no farther from the axis than its centre's distance
    ``|w x (v + w x c)| / |w|^2`` and its radius, the nearer body's.

    Plain arithmetic in a fixed order, element by element (no BLAS product, no einsum,
    whose sums' order and fused multiply-adds vary with the machine's kernels): a bound's
    last bit, which decides where a motion is cut short, is the same on every machine and
    in the compiled core's twin (``core/src/motions.hpp``).
    """
    half = len(motion.pairs)
    if motion.columns is None:
        bound = 0.0
        for weight, step in zip(weights.tolist(), delta.tolist(), strict=True):
            bound += weight * abs(step)
        return Rates(np.full(half, max(bound, _SLOWEST)), None, np.zeros(half))
    columns = motion.columns
    jacobian, steps = start.jacobian[:, columns], delta[columns].tolist()
    twist = jacobian[:, 0] * steps[0]  # the joint's twist, column after column
    for column, step in enumerate(steps[1:], 1):
        twist = twist + jacobian[:, column] * step
    v0, v1, v2, wx, wy, wz = twist.tolist()
    ends = start.centres[motion.ends]
    x, y, z = ends[:, 0], ends[:, 1], ends[:, 2]
    vx = v0 + (wy * z - wz * y)  # v + w x p, at each end
    vy = v1 + (wz * x - wx * z)
    vz = v2 + (wx * y - wy * x)
    squared = (wx * wx + wy * wy) + wz * wz
    turn = math.sqrt(squared)
    speeds = np.sqrt(vx * vx + vy * vy + vz * vz) + turn * motion.radii
    pitch, levers = 0.0, np.zeros(half)
    if squared > 0.0:
        pitch = ((v0 * wx + v1 * wy) + v2 * wz) / squared
        ax = wy * vz - wz * vy  # w x (v + w x p): |w|^2 times the end's offset from the axis
        ay = wz * vx - wx * vz
        az = wx * vy - wy * vx
        away = np.sqrt((ax * ax + ay * ay) + az * az) / squared + motion.radii
        levers = np.minimum(away[:half], away[half:])
    screw = Screw((wx, wy, wz), (v0, v1, v2), pitch)
    return Rates(np.maximum(np.minimum(speeds[:half], speeds[half:]), _SLOWEST), screw, levers)


def closing(screw: Screw, lever: float, normal: tuple[float, float, float]) -> float:
    """How fast a pair's gap across a plane of unit ``normal`` can close [m per unit of motion].

    The moved body's points move at ``v_a + w x r``, ``v_a`` the slide along the axis
    (``pitch * w``) and ``r`` a point's offset from it; towards the plane at
    ``|normal . v_a| + |normal x w| |r|`` at most, ``|r|`` at most ``lever`` (the same for
    the still body moved back by the inverse motion, whose plane turns about the axis with
    it). Without a turn, ``|normal . v|``.
    """
    nx, ny, nz = normal
    wx, wy, wz = screw.turn
    if wx == 0.0 and wy == 0.0 and wz == 0.0:
        vx, vy, vz = screw.slide
        return abs((nx * vx + ny * vy) + nz * vz)
    along = abs(screw.pitch * ((nx * wx + ny * wy) + nz * wz))
    cx, cy, cz = ny * wz - nz * wy, nz * wx - nx * wz, nx * wy - ny * wx
    return along + math.sqrt((cx * cx + cy * cy) + cz * cz) * lever


def advance(slack_at: SlackAt, first: list[Found], speeds: list[float]) -> float:
    """How far along a motion the margin holds: 1.0 all the way, else where it stops.

    Args:
        slack_at: what the pairs given (their places in ``first``) are found at a point
            ``t`` of the motion, or a lower bound of their slack that carries a pair past the
            end (:data:`SlackAt`: such a pair would not be measured again, so its distance
            is not needed).
        first: each pair as found at ``t = 0``.
        speeds: each pair's closing speed bound [m per unit of motion] (:func:`rates`).

    Each pair is measured again only where it could first have used its slack and
    :data:`DIP_M` up (:func:`later`); where one is found at or past its limit, the point
    where it stops holding is found between its last two measurements to :data:`CUT_M` of
    travel (:func:`_cut`; 0.0: not even at the start). Plain floats: a motion has few pairs to
    follow, and numpy's cost per call would be most of the work.
    """
    if min((f.slack for f in first), default=0.0) < 0.0:
        return 0.0
    measured = [0.0] * len(first)  # where each pair was measured last
    kept = [f.slack for f in first]  # and its slack there
    horizons = [later(0.0, f, v) for f, v in zip(first, speeds, strict=True)]
    while horizons:
        t = min(horizons)
        if t > 1.0:
            break
        due = [i for i, h in enumerate(horizons) if h <= t]
        found = slack_at(t, due, functools.partial(_carried, t, speeds))
        crossed = [(i, f.slack) for i, f in zip(due, found, strict=True) if f.slack <= 0.0]
        if crossed:
            low = min(measured[i] for i, _ in crossed)
            fastest = max(speeds[i] for i, _ in crossed)
            below = math.nan  # the least slack at low, where every crossed pair was measured
            if all(measured[i] == low for i, _ in crossed):
                below = min(kept[i] for i, _ in crossed)
            above = min(s for _, s in crossed)
            return _cut(slack_at, [i for i, _ in crossed], (low, below), (t, above), fastest)
        if t >= 1.0:
            break
        for i, f in zip(due, found, strict=True):
            measured[i], kept[i], horizons[i] = t, f.slack, later(t, f, speeds[i])
    return 1.0


def later(t: float, found: Found, speed: float) -> float:
    """Up to where a pair found so at ``t`` need not be measured again: the later bound's.

    Its distance closes no faster than ``speed`` (:func:`horizon` of its slack), and its
    gap across the plane no faster than its closing speed there, where that is slower
    (:func:`horizon` of the gap): each bound holds on its own.
    """
    reach = horizon(t, found.slack, speed)
    if found.closing < speed:
        reach = max(reach, horizon(t, found.gap, max(found.closing, _SLOWEST)))
    return reach


def _carried(t: float, speeds: list[float], pair: int, bound: float) -> bool:
    """Whether a slack of at least ``bound`` at ``t`` carries ``pair`` past the motion's end.

    As :func:`horizon` would take it: a pair measured with that slack would not be
    measured again (a greater slack carries it as far).
    """
    return horizon(t, bound, speeds[pair]) > 1.0


def horizon(t: float, slack: float, speed: float) -> float:
    """Up to where a pair measured at ``t`` with this slack need not be measured again.

    Until its body could have closed its slack and :data:`DIP_M` more (past 1: never); and
    at the motion's end at the latest where it could have closed its slack before it (the
    end keeps the limit, not :data:`DIP_M` less).
    """
    further = t + (slack + DIP_M) / speed
    if t + slack / speed >= 1.0:
        return further
    return min(further, 1.0)


def _cut(
    slack_at: SlackAt,
    pairs: list[int],
    held: tuple[float, float],
    broke: tuple[float, float],
    fastest: float,
) -> float:
    """The last point where ``pairs`` hold, to :data:`CUT_M` of travel, between two points.

    ``held`` is a point where they hold and their least slack there (nan: not known);
    ``broke`` one where they do not, and theirs (negative). Each probe is ``CUT_M / 2`` of
    travel short of where the least slack, taken as linear between the two, crosses zero
    (false position, the Illinois way: an end kept twice running has its slack halved),
    and as far inside them; the midpoint where the slack at ``held`` is not known, where
    the pair at ``broke`` touches (0: no slope to follow), or where three probes did not
    halve the interval. A probe holds where the slack is above zero (a pair found touching
    does not: coal gives 0 to shapes within its tolerance). The slack is most often near
    linear there, and two or three probes end where halving would take four to eight.
    """
    (low, below), (high, above) = held, broke
    inset = 0.5 * CUT_M / fastest
    widths: list[float] = []
    side = 0  # which end the last probe moved: 1 low, -1 high
    while (high - low) * fastest > CUT_M:
        width = high - low
        if not below > 0.0 > above or (len(widths) >= 3 and width > 0.5 * widths[-3]):
            middle = 0.5 * (low + high)  # the slack at low not known (nan), or a touch
        else:
            crossing = low + width * (below / (below - above))
            middle = min(max(crossing - inset, low + inset), high - inset)
        widths.append(width)
        least = min(f.slack for f in slack_at(middle, pairs, None))
        if least <= 0.0:
            high, above = middle, least
            if side == -1:
                below *= 0.5
            side = -1
        else:
            low, below = middle, least
            if side == 1:
                above *= 0.5
            side = 1
    return low


def turning_components(kind: str, count: int) -> list[bool]:
    """Which tangent coordinates of a joint of Pinocchio kind ``kind`` turn (not slide)."""
    if kind == "JointModelPlanar":
        return [False, False, True]
    if kind == "JointModelFreeFlyer":
        return [False, False, False, True, True, True]
    if kind.startswith(("JointModelP", "JointModelTranslation")):
        return [False] * count
    return [True] * count


def weights(model: pin.Model, geometry: pin.GeometryModel, bodies: int) -> NDArray[np.float64]:
    """How far a robot body can move [m] per unit of each tangent coordinate, at most.

    A turn of a joint moves a body by at most its distance from the joint, bounded for
    every configuration by the lengths of the chain between them (each joint's offset from
    its parent), the body's offset from its own joint and its radius; a slide moves it by
    the slide itself. ``bodies``: the first so many geometry objects are the robot's.
    """
    found = np.ones(model.nv)
    for j in range(1, model.njoints):
        reach = 0.0
        for body in geometry.geometryObjects[:bodies]:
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
        turning = turning_components(kind, count)
        for c in range(count):
            found[start + c] = reach if turning[c] else 1.0
    return found
