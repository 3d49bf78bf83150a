"""A Solution's path timed within the robot's limits, by toppra, segment after segment.

Each segment of the path (:mod:`mmagents.motion.path`) is timed by TOPP-RA (toppra's
reachability-based time-optimal parametrization) from rest to rest: the fastest motion
along it whose every joint keeps its velocity limit (the URDF's ``<limit velocity>``, as
Pinocchio reads it into ``model.velocityLimit``, times ``velocity_scale``) and the
acceleration limit given, and whose base keeps its linear and angular limits. The robot
stops at each kept state: a path of straight segments has corners, which only a stop
passes within an acceleration limit, and a blend would leave the segments the scene's
checks admitted. :func:`~mmagents.motion.path.shortcut` first makes the corners few.

toppra's constant-acceleration parametrization (``ParametrizeConstAccel``) holds the path
acceleration constant between grid points and the path velocity squared linear in the
path position, so on a straight segment the limits hold everywhere between the grid
points, not only at them.
"""

from __future__ import annotations

import bisect
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import atomic_write
from mmagents.motion.path import (
    BaseSegment,
    JointSegment,
    admitted,
    length,
    segments,
    shortcut,
)
from mmagents.problem.spec import positive

if TYPE_CHECKING:
    from pathlib import Path

    from numpy.typing import NDArray

    from mmagents.problem.solution import Solution
    from mmagents.robot.joints import State
    from mmagents.robot.robot import Robot
    from mmagents.scene.collisions import World

#: Default acceleration limit of every joint [rad/s^2, or m/s^2 for a prismatic one].
DEFAULT_MAX_ACCELERATION = 2.0
#: A joint whose URDF states no velocity limit (or 0) moves at most this [rad/s or m/s].
DEFAULT_JOINT_VELOCITY = 1.0
#: Default limits of a mobile base: [mm/s], [deg/s], [mm/s^2], [deg/s^2].
DEFAULT_BASE_SPEED_MM_S, DEFAULT_BASE_TURN_DEG_S = 500.0, 45.0
DEFAULT_BASE_ACCELERATION_MM_S2, DEFAULT_BASE_TURN_ACCELERATION_DEG_S2 = 500.0, 90.0
#: toppra's grid points along a segment: its timing is then within 0.2 % of the time-optimal
#: one (:func:`optimal_duration`), never below it.
GRID_POINTS = 21
#: A segment shorter than this [rad or m] is timed in closed form (:func:`_closed_form`),
#: not by toppra, whose tolerances are of its order (as is one toppra finds no timing of).
TINY = 1e-6
#: The base's coordinates in a trajectory, before the joints'.
BASE_NAMES = ("base_x", "base_y", "base_theta")


@dataclass(frozen=True)
class Limits:
    """What a timed motion keeps to (SI).

    Attributes:
        velocity: each actuated joint's velocity limit [rad/s or m/s], scale applied.
        acceleration: each joint's acceleration limit [rad/s^2 or m/s^2].
        base_velocity: the base's (linear [m/s], angular [rad/s]) limits, scale applied.
        base_acceleration: and its (linear [m/s^2], angular [rad/s^2]) ones.
        defaulted: the joints whose URDF gave no velocity limit: they move at
            ``DEFAULT_JOINT_VELOCITY`` (1 rad/s or m/s), scaled.
    """

    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    base_velocity: tuple[float, float]
    base_acceleration: tuple[float, float]
    defaulted: tuple[str, ...] = ()

    def duration(self, segment: JointSegment | BaseSegment) -> float:
        """The segment's time-optimal rest-to-rest duration within these limits [s]."""
        return optimal_duration(segment, self)

    @classmethod
    def of(
        cls,
        robot: Robot,
        velocity_scale: float = 1.0,
        max_acceleration: float | Mapping[str, float] = DEFAULT_MAX_ACCELERATION,
        base_velocity: tuple[float, float] = (DEFAULT_BASE_SPEED_MM_S, DEFAULT_BASE_TURN_DEG_S),
        base_acceleration: tuple[float, float] = (
            DEFAULT_BASE_ACCELERATION_MM_S2,
            DEFAULT_BASE_TURN_ACCELERATION_DEG_S2,
        ),
    ) -> Limits:
        """The robot's limits: velocities from its URDF, the rest as given (user units).

        Args:
            robot: the robot.
            velocity_scale: a fraction in (0, 1] of every velocity limit.
            max_acceleration: every joint's acceleration limit [rad/s^2 or m/s^2], or a
                mapping of joint names to theirs (the others keep the default).
            base_velocity: the base's linear [mm/s] and angular [deg/s] limits.
            base_acceleration: the base's linear [mm/s^2] and angular [deg/s^2] limits.

        Raises:
            InvalidInput: naming the bad value and what is expected.
        """
        scale = positive("velocity_scale", velocity_scale, "")
        if scale > 1.0:
            raise InvalidInput("velocity_scale", velocity_scale, "a fraction in (0, 1]")
        names = robot.joint_names
        if isinstance(max_acceleration, Mapping):
            unknown = sorted(set(max_acceleration) - set(names))
            if unknown:
                raise InvalidInput("max_acceleration", unknown[0], f"one of: {', '.join(names)}")
            given = {n: positive("max_acceleration", v, "") for n, v in max_acceleration.items()}
            acceleration = tuple(given.get(n, DEFAULT_MAX_ACCELERATION) for n in names)
        else:
            every = positive("max_acceleration", max_acceleration, "")
            acceleration = (every,) * len(names)
        limits = robot.model.velocityLimit
        velocity, defaulted = [], []
        for joint in robot.joints:
            stated = float(limits[joint.idx_v])
            if not (math.isfinite(stated) and stated > 0.0):
                stated = DEFAULT_JOINT_VELOCITY
                defaulted.append(joint.name)
            velocity.append(scale * stated)
        speed = positive("base_velocity", base_velocity[0], "[mm/s]") / 1000.0
        turn = math.radians(positive("base_velocity", base_velocity[1], "[deg/s]"))
        linear = positive("base_acceleration", base_acceleration[0], "[mm/s^2]") / 1000.0
        angular = math.radians(positive("base_acceleration", base_acceleration[1], "[deg/s^2]"))
        return cls(
            tuple(velocity),
            acceleration,
            (scale * speed, scale * turn),
            (linear, angular),
            tuple(defaulted),
        )


class _Line:
    """A straight path p(s) = start + s u, s in [0, |end - start|], as toppra evaluates one.

    By its length (u a unit vector), so that its path velocity is of the order of the
    joints' (a tiny move timed over s in [0, 1] asks toppra for a huge one).
    """

    def __init__(self, start: NDArray[np.float64], end: NDArray[np.float64]) -> None:
        self.length = float(np.linalg.norm(end - start))
        self.start, self.delta = start, (end - start) / self.length

    def __call__(self, s: float | NDArray[np.float64], order: int = 0) -> NDArray[np.float64]:
        s = np.asarray(s, dtype=float)
        if order == 0:
            return self.start + np.multiply.outer(s, self.delta)
        if order == 1:
            return np.broadcast_to(self.delta, (*s.shape, len(self.delta))).copy()
        return np.zeros((*s.shape, len(self.delta)))

    @property
    def dof(self) -> int:
        return len(self.delta)

    @property
    def path_interval(self) -> NDArray[np.float64]:
        return np.array([0.0, self.length])

    @property
    def waypoints(self) -> None:
        return None

    def eval(self, s: Any) -> NDArray[np.float64]:
        return self(s, 0)

    def evald(self, s: Any) -> NDArray[np.float64]:
        return self(s, 1)

    def evaldd(self, s: Any) -> NDArray[np.float64]:
        return self(s, 2)


@dataclass(frozen=True)
class Profile:
    """A segment's timing along its path: the fraction s in [0, 1] of it done at each time.

    A segment of no length has one grid point, passed at time 0.

    Attributes:
        grid: toppra's grid points, as fractions of the segment.
        speeds: ds/dt at each [1/s].
        times: when each is passed [s].
    """

    grid: NDArray[np.float64]
    speeds: NDArray[np.float64]
    times: NDArray[np.float64]

    @property
    def duration(self) -> float:
        """How long the segment takes [s]."""
        return float(self.times[-1])

    def at(self, t: float) -> tuple[float, float, float]:
        """(s, ds/dt, d2s/dt2) at ``t`` [s] from the segment's start.

        The path acceleration is constant between grid points, as toppra's
        ``ParametrizeConstAccel`` makes it.
        """
        if len(self.grid) < 2:
            return 1.0, 0.0, 0.0
        t = min(max(t, 0.0), self.duration)
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        i = min(max(i, 0), len(self.grid) - 2)
        ds = self.grid[i + 1] - self.grid[i]
        v0, v1 = self.speeds[i], self.speeds[i + 1]
        accel = (v1 * v1 - v0 * v0) / (2.0 * ds) if ds > 0 else 0.0
        tau = t - self.times[i]
        return (
            float(self.grid[i] + v0 * tau + 0.5 * accel * tau * tau),
            float(v0 + accel * tau),
            float(accel),
        )


def _profile(
    start: NDArray[np.float64],
    end: NDArray[np.float64],
    velocity: NDArray[np.float64],
    acceleration: NDArray[np.float64],
) -> Profile:
    """The time-optimal rest-to-rest timing of the straight path ``start`` -> ``end`` (toppra)."""
    import toppra
    import toppra.algorithm as algorithm
    import toppra.constraint as constraint

    moving = np.abs(end - start) > 0.0
    if not moving.any():
        return Profile(np.ones(1), np.zeros(1), np.zeros(1))
    path = _Line(start[moving], end[moving])
    speed, push = _path_limits(np.abs(path.delta), velocity[moving], acceleration[moving])
    if path.length < TINY:  # a move of rounding's size: toppra finds it uncontrollable
        return _closed_form(path.length, speed, push)
    velocity_limit = constraint.JointVelocityConstraint(
        np.column_stack([-velocity[moving], velocity[moving]])
    )
    acceleration_limit = constraint.JointAccelerationConstraint(
        np.column_stack([-acceleration[moving], acceleration[moving]]),
        discretization_scheme=constraint.DiscretizationType.Interpolation,
    )
    grid = np.linspace(0.0, path.length, GRID_POINTS)
    solver = algorithm.TOPPRA(
        [velocity_limit, acceleration_limit], path, gridpoints=grid, solver_wrapper="seidel"
    )
    solver.compute_parameterization(0.0, 0.0)
    data = solver.problem_data
    if data.return_code != algorithm.ParameterizationReturnCode.Ok or data.sd_vec is None:
        return _closed_form(path.length, speed, push)  # the same optimum, in closed form
    speeds = np.maximum(np.asarray(data.sd_vec, dtype=float), 0.0)  # ds/dt, toppra's sd
    del toppra  # imported for its submodules
    steps = np.diff(grid)
    mean = speeds[:-1] + speeds[1:]
    with np.errstate(divide="ignore"):
        dt = np.where(mean > 0.0, 2.0 * steps / mean, 0.0)
    fractions = grid / path.length
    fractions[-1] = 1.0
    return Profile(fractions, speeds / path.length, np.concatenate([[0.0], np.cumsum(dt)]))


def _path_limits(
    unit: NDArray[np.float64], velocity: NDArray[np.float64], acceleration: NDArray[np.float64]
) -> tuple[float, float]:
    """A straight path's speed and acceleration limits, along its unit direction's ``|u|``.

    Each moving coordinate i keeps ``|u_i| s' <= v_i`` and ``|u_i| s'' <= a_i``.
    """
    return float((velocity / unit).min()), float((acceleration / unit).min())


def _closed_form(distance: float, speed: float, push: float) -> Profile:
    """The time-optimal rest-to-rest timing of a straight path of length ``distance``.

    At most ``speed`` and ``push`` along it (its velocity and acceleration limits): it
    accelerates, cruises if it gets to ``speed``, and brakes (:func:`optimal_duration`).
    """
    rise = speed / push  # the time to full speed [s]
    if distance < speed * rise:  # never at full speed
        half = math.sqrt(distance / push)
        peak = push * half / distance  # [1/s]
        return Profile(
            np.array([0.0, 0.5, 1.0]), np.array([0.0, peak, 0.0]), np.array([0.0, half, 2 * half])
        )
    ramp = 0.5 * speed * rise / distance  # the fraction of the path each ramp takes
    cruise = (distance - speed * rise) / speed  # [s]
    return Profile(
        np.array([0.0, ramp, 1.0 - ramp, 1.0]),
        np.array([0.0, speed, speed, 0.0]) / distance,
        np.array([0.0, rise, rise + cruise, 2 * rise + cruise]),
    )


@dataclass(frozen=True)
class TimedSegment:
    """One segment and its timing, from ``begin`` [s] on.

    Attributes:
        segment: the motion.
        profile: its timing.
        begin: when it starts [s].
    """

    segment: JointSegment | BaseSegment
    profile: Profile
    begin: float

    @property
    def end(self) -> float:
        """When the segment ends [s]."""
        return self.begin + self.profile.duration


@dataclass(frozen=True)
class Trajectory:
    """A timed motion: positions, velocities and accelerations of every coordinate in time.

    The coordinates are the base's (``base_x`` [m], ``base_y`` [m], ``base_theta`` [rad])
    for a robot with one, then each actuated joint's [rad or m], named as ROS's
    ``trajectory_msgs/JointTrajectory`` names them (``joint_names``).

    Attributes:
        joint_names: the coordinates' names.
        timed: the segments and their timings, in order.
        start: the state at time 0.
        limits: the limits it keeps to.
        kept: the states the path passes (the ends of its segments), the first included.
        unsmoothed_duration: how long the agents' own path (no shortcut) takes [s]: each
            move's time-optimal rest-to-rest duration (:func:`optimal_duration`; toppra's
            timing is within 0.2 % of it).
        unsmoothed_length: its joint-space and base lengths [rad or m, m].
    """

    joint_names: tuple[str, ...]
    timed: tuple[TimedSegment, ...]
    start: State
    limits: Limits
    kept: tuple[State, ...]
    has_base: bool
    unsmoothed_duration: float = 0.0
    unsmoothed_length: tuple[float, float] = (0.0, 0.0)
    _begins: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_begins", tuple(t.begin for t in self.timed))

    @property
    def duration(self) -> float:
        """How long the motion takes [s]."""
        return self.timed[-1].end if self.timed else 0.0

    @property
    def path_length(self) -> tuple[float, float]:
        """The joint-space length [rad or m] and the base's driven distance [m]."""
        return length([t.segment for t in self.timed])

    def sample(self, t: float) -> tuple[NDArray[np.float64], ...]:
        """(positions, velocities, accelerations) at ``t`` [s], each one per coordinate."""
        if not self.timed:
            return _at_rest(self.start, self.has_base)
        t = min(max(float(t), 0.0), self.duration)
        i = max(bisect.bisect_right(self._begins, t) - 1, 0)  # O(log n): no array made
        piece = self.timed[i]
        s, sd, sdd = piece.profile.at(t - piece.begin)
        segment = piece.segment
        if isinstance(segment, JointSegment):
            delta = segment.delta
            joints = np.asarray(segment.start) + s * delta
            base = _base(segment.base, self.has_base)
            zero = np.zeros(len(base))
            return (
                np.concatenate([base, joints]),
                np.concatenate([zero, sd * delta]),
                np.concatenate([zero, sdd * delta]),
            )
        driven, heading = s * segment.length, segment.start[2] + s * segment.turn
        x, y = segment.at(driven, heading)
        speed, turn = sd * segment.length, sd * segment.turn
        push, spin = sdd * segment.length, sdd * segment.turn
        c, n = math.cos(heading), math.sin(heading)
        zeros = np.zeros(len(segment.joints))
        return (
            np.concatenate([[x, y, heading], segment.joints]),
            np.concatenate([[c * speed, n * speed, turn], zeros]),
            np.concatenate(
                [[c * push - n * turn * speed, n * push + c * turn * speed, spin], zeros]
            ),
        )

    def state_at(self, t: float) -> State:
        """The robot's State at ``t`` [s] (SI), for a viewer or a check."""
        from mmagents.robot.joints import State

        positions = self.sample(t)[0].tolist()
        if self.has_base:
            x, y, theta = positions[:3]
            return State((x, y, theta), tuple(positions[3:]))
        return State(None, tuple(positions))

    def points(self, period: float = 0.01) -> list[dict[str, Any]]:
        """Samples every ``period`` [s] and at each segment's end, as JointTrajectory points.

        Each: ``positions``, ``velocities``, ``accelerations`` (SI) and ``time_from_start``
        [s].
        """
        period = positive("period", period, "[s]")
        times = set(np.arange(0.0, self.duration, period).tolist())
        times.update(t.end for t in self.timed)
        times.add(0.0)
        found = []
        for t in sorted(times):
            positions, velocities, accelerations = self.sample(t)
            found.append(
                {
                    "positions": positions.tolist(),
                    "velocities": velocities.tolist(),
                    "accelerations": accelerations.tolist(),
                    "time_from_start": t,
                }
            )
        return found

    def summary(self) -> dict[str, Any]:
        """The JSON-ready figures: durations [s] and lengths, before and after smoothing."""
        joints, base = self.path_length
        return {
            "duration_s": self.duration,
            "unsmoothed_duration_s": self.unsmoothed_duration,
            "segments": len(self.timed),
            "joint_path_length": joints,
            "unsmoothed_joint_path_length": self.unsmoothed_length[0],
            "base_path_length_m": base,
        }

    def to_dict(self, period: float = 0.01) -> dict[str, Any]:
        """As JointTrajectory has it (SI: rad or m, s), with the units said."""
        return {
            "units": "SI: positions in rad (revolute, continuous, base_theta) or m (prismatic, "
            "base_x, base_y); velocities per s, accelerations per s^2; time_from_start in s",
            "joint_names": list(self.joint_names),
            "points": self.points(period),
            **self.summary(),
        }

    def to_csv(self, period: float = 0.01) -> str:
        """One row a sample: time, then each coordinate's position, velocity, acceleration."""
        header = ["time_from_start"]
        for kind in ("position", "velocity", "acceleration"):
            header += [f"{name}_{kind}" for name in self.joint_names]
        rows = [",".join(header)]
        for point in self.points(period):
            values = [
                point["time_from_start"],
                *point["positions"],
                *point["velocities"],
                *point["accelerations"],
            ]
            rows.append(",".join(repr(float(v)) for v in values))
        return "\n".join(rows) + "\n"


def _base(base: tuple[float, float, float] | None, has_base: bool) -> NDArray[np.float64]:
    return np.asarray(base if has_base and base is not None else (), dtype=float)


def _at_rest(state: State, has_base: bool) -> tuple[NDArray[np.float64], ...]:
    positions = np.concatenate([_base(state.base, has_base), state.joints])
    return positions, np.zeros(len(positions)), np.zeros(len(positions))


def optimal_duration(segment: JointSegment | BaseSegment, limits: Limits) -> float:
    """The time-optimal rest-to-rest duration of one straight segment [s], in closed form.

    Along a straight line of length L (in the coordinates that move, unit direction u),
    the path speed is bounded by ``v = min(v_i / abs(u_i))`` and its acceleration by
    ``a = min(a_i / abs(u_i))``: the fastest motion accelerates at a, cruises at v if it gets
    there (L > v^2 / a) and brakes at a. toppra's timing of the same segment (what
    :func:`timed` does) is within 0.2 % of it, never below.
    """
    if isinstance(segment, JointSegment):
        delta, velocity, acceleration = segment.delta, limits.velocity, limits.acceleration
    else:
        delta = np.array([segment.length, segment.turn])
        velocity, acceleration = limits.base_velocity, limits.base_acceleration
    moving = np.abs(delta) > 0.0
    if not moving.any():
        return 0.0
    distance = float(np.linalg.norm(delta[moving]))
    speed, push = _path_limits(
        np.abs(delta[moving]) / distance,
        np.asarray(velocity)[moving],
        np.asarray(acceleration)[moving],
    )
    if distance < speed * speed / push:  # never at full speed: accelerate, then brake
        return 2.0 * math.sqrt(distance / push)
    return distance / speed + speed / push


def time_path(
    robot: Robot, path: Sequence[JointSegment | BaseSegment], limits: Limits
) -> list[TimedSegment]:
    """Each segment timed from rest to rest (toppra), one after another."""
    velocity, acceleration = np.asarray(limits.velocity), np.asarray(limits.acceleration)
    base_velocity = np.asarray(limits.base_velocity)
    base_acceleration = np.asarray(limits.base_acceleration)
    timed, clock = [], 0.0
    for segment in path:
        if isinstance(segment, JointSegment):
            profile = _profile(
                np.asarray(segment.start), np.asarray(segment.end), velocity, acceleration
            )
        else:
            end = np.array([segment.length, segment.turn])
            profile = _profile(np.zeros(2), end, base_velocity, base_acceleration)
        timed.append(TimedSegment(segment, profile, clock))
        clock += profile.duration
    return timed


def timed(
    robot: Robot,
    solution: Solution | Sequence[State],
    *,
    start: State | None = None,
    world: World | None = None,
    smooth: bool = True,
    limits: Limits | None = None,
) -> Trajectory:
    """A Solution's path (or states) as a timed trajectory within the robot's limits.

    Args:
        robot: the robot the path is of.
        solution: a Solution (its start, then the state after each accepted move), or the
            states themselves (SI).
        start: where the robot is, if not the path's first state (a solve that restarted
            begins its path at the restart's start): reached first by a straight joint
            segment, which ``world`` must admit.
        world: with a scene, the World its solve kept to: shortcuts keep its margin too.
        smooth: shorten the staircase of single-joint moves first (:func:`shortcut`).
        limits: the limits (:meth:`Limits.of`); default the robot's with the defaults.

    Raises:
        InvalidInput: a base move that is no drive, turn or arc; a start the world does not
            let reach the path's first state in a straight line.
    """
    states = _states(robot, solution)
    if start is not None and start != states[0]:
        if start.base != states[0].base:
            raise InvalidInput("start", start, "the base the path starts at (a restart keeps it)")
        if not admitted(robot, start, states[0], world):
            raise InvalidInput(
                "start", start, "a start from which the path's first state is reached clear"
            )
        states = [start, *states]
    limits = limits or Limits.of(robot)
    agents_path = segments(states)
    kept = shortcut(robot, states, world, limits.duration) if smooth else list(states)
    path = segments(kept) if smooth else agents_path
    timed_path = time_path(robot, path, limits)
    if smooth:  # the staircase's thousands of moves: in closed form, not by toppra
        unsmoothed = sum(optimal_duration(segment, limits) for segment in agents_path)
    else:
        unsmoothed = timed_path[-1].end if timed_path else 0.0
    has_base = robot.base is not None
    names = (*BASE_NAMES, *robot.joint_names) if has_base else robot.joint_names
    return Trajectory(
        names,
        tuple(timed_path),
        states[0],
        limits,
        tuple(kept),
        has_base,
        unsmoothed,
        length(agents_path),
    )


def write_trajectory(motion: Trajectory, path: str | Path, period: float = 0.01) -> None:
    """Write ``motion`` to ``path``: CSV if it ends in ``.csv``, else JSON.

    The JSON is :meth:`Trajectory.to_dict`'s; the CSV :meth:`Trajectory.to_csv`'s.

    Atomically: the file appears whole, or an earlier one stays as it was.
    """
    text = (
        motion.to_csv(period)
        if str(path).lower().endswith(".csv")
        else json.dumps(motion.to_dict(period)) + "\n"
    )
    with atomic_write(path) as stream:
        stream.write(text)


def _states(robot: Robot, solution: Solution | Sequence[State]) -> list[State]:
    from mmagents.problem.solution import Solution

    if isinstance(solution, Solution):
        return [solution.initial, *solution.trajectory]
    states = list(solution)
    if not states:
        raise InvalidInput("solution", solution, "a Solution, or at least one State")
    for index, state in enumerate(states):  # the robot's: its joints, and a base if it has one
        robot.check_state(state, f"states[{index}]")
    return states


__all__ = [
    "BASE_NAMES",
    "DEFAULT_BASE_ACCELERATION_MM_S2",
    "DEFAULT_BASE_SPEED_MM_S",
    "DEFAULT_BASE_TURN_ACCELERATION_DEG_S2",
    "DEFAULT_BASE_TURN_DEG_S",
    "DEFAULT_JOINT_VELOCITY",
    "DEFAULT_MAX_ACCELERATION",
    "Limits",
    "Profile",
    "TimedSegment",
    "Trajectory",
    "optimal_duration",
    "time_path",
    "timed",
    "write_trajectory",
]
