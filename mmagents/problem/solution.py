"""The typed result of a solve: how it ended, the agents that failed, the Solution."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, NamedTuple, TypeVar, cast

from mmagents.foundation.units import labelled_base, labelled_joints
from mmagents.robot.joints import State

_Frozen = TypeVar("_Frozen")


def made_at_once(cls: type[_Frozen], fields: dict[str, Any]) -> _Frozen:
    """What ``cls(**fields)`` makes, for a frozen dataclass with no ``__post_init__``.

    ``fields`` names every field. A frozen dataclass's ``__init__`` sets its fields one by
    one through ``object.__setattr__`` (~5 us for a :class:`Solution`'s 29, a fortieth of a
    compiled solve); here they are set at once, as the instance's dict.
    """
    names = _field_names(cast("Hashable", cls))
    assert fields.keys() == names, sorted(fields.keys() ^ names)
    made = object.__new__(cls)
    made.__dict__.update(fields)
    return made


@functools.cache
def _field_names(cls: Any) -> frozenset[str]:
    assert dataclasses.is_dataclass(cls) and not hasattr(cls, "__post_init__"), cls
    return frozenset(f.name for f in dataclasses.fields(cls))


class Status(StrEnum):
    """How a solve ended."""

    REACHED = "reached"
    NO_IMPROVING_MOVE = "no_improving_move"
    ITERATION_LIMIT = "iteration_limit"
    STALLED = "stalled"
    UNREACHABLE = "unreachable"
    TIME_LIMIT = "time_limit"

    @property
    def description(self) -> str:
        """The supervisor's message to the operator, e.g. "target reached"."""
        return {
            "reached": "target reached",
            "no_improving_move": "no improving move",
            "iteration_limit": "iteration limit",
            "stalled": "stalled (f_Obj no longer improves)",
            "unreachable": "target unreachable",
            "time_limit": "time limit",
        }[self.value]


@dataclass(frozen=True)
class AgentFailure:
    """A Control agent the supervisor stopped talking to.

    Attributes:
        agent: its name.
        round: the contract-net round in which it failed (1-based).
        reason: what went wrong: an exception, no answer in time, a malformed message.
    """

    agent: str
    round: int
    reason: str


class Step(NamedTuple):
    """One accepted move: which agent, which elementary move, f_Obj after it [mm].

    For a pose target, also the orientation error after it [deg]; else None.
    """

    agent: str
    move: str
    f_obj_mm: float
    orientation_error_deg: float | None = None


@dataclass(frozen=True)
class PoseResult:
    """A pose target's part of a :class:`Solution`.

    Attributes:
        target: the target orientation (an :class:`~mmagents.Orientation`).
        orientation_error_init_deg: the geodesic angle between the effector's orientation
            and the target's at the start [deg].
        orientation_error_deg: the same at the end [deg].
        effector_rpy_deg: the effector's final roll, pitch, yaw [deg].
        epsilon_rot_deg: the threshold on the orientation error [deg].
        weight_mm_per_rad: rho, the pose cost's weight of orientation against position
            [mm per rad].
        free_axis: the axis of the effector's frame the tool was free to turn about (the
            errors are then the angles between that axis and the target's); None for none.
    """

    target: Any
    orientation_error_init_deg: float
    orientation_error_deg: float
    effector_rpy_deg: tuple[float, float, float]
    epsilon_rot_deg: float
    weight_mm_per_rad: float
    free_axis: str | None = None

    def summary(self) -> dict[str, Any]:
        """The JSON keys a pose target adds to :meth:`Solution.summary`."""
        return {
            "orientation_error_init_deg": self.orientation_error_init_deg,
            "orientation_error_deg": self.orientation_error_deg,
            "effector_rpy_deg": list(self.effector_rpy_deg),
            "target_orientation": self.target.label(),
            "epsilon_rot_deg": self.epsilon_rot_deg,
            "pose_weight_mm_per_rad": self.weight_mm_per_rad,
            **({} if self.free_axis is None else {"free_axis": self.free_axis}),
        }


@dataclass(frozen=True)
class Solution:
    """What :func:`mmagents.solve` returns. Equal inputs give equal Solutions (wall time aside).

    A solve within a time budget (``max_seconds``) stops where the machine's clock says.

    Attributes:
        status: reached, no_improving_move, iteration_limit, stalled (f_Obj improved by less
            than ``STALL_GAIN`` over the last ``STALL_WINDOW`` moves), unreachable, or
            time_limit (a time budget spent).
        f_obj_init_mm: effector-to-target distance at the start [mm].
        f_obj_mm: the distance at the end [mm]; the best state found.
        iterations: accepted moves (contract-net rounds that ended in a move).
        moves: accepted moves per agent name.
        effector_mm: final effector position (x, y, z) [mm].
        base: final base (x [mm], y [mm], theta [deg]), or None without a base.
        configuration: final joint values, each in its unit (``joint_units``): [deg], or
            [mm] for a prismatic joint.
        initial: the start state (SI).
        final: the final state (SI).
        trajectory: the state after each accepted move (SI).
        steps: each accepted move with f_Obj after it.
        message_counts: messages sent, by performative.
        agents: the active Control agents, in tie-break order.
        broken: agents declared broken (never moved).
        idle: actuated joints off the effector chain (no agent).
        z_range_mm: the reachable heights (z_min, z_max) [mm] the supervisor checked.
        epsilon_mm: the stopping threshold [mm].
        failed: agents that failed during the solve, with the round and the reason.
        rounds: contract-net rounds run (more than ``iterations`` when a round ended
            without a move because its winner failed).
        wall_time_s: time the solve took [s]; not part of equality.
        joint_names: the actuated joints, in the order of ``configuration``.
        joint_units: each joint's unit in ``configuration``: "deg", or "mm" if prismatic.
        trace: every message, in order, as JSON-ready records (see
            ``mmagents.solving.trace.message_record``) when recorded; else empty.
        dropped: on an agent platform, the messages the supervisor dropped (from an agent
            it did not call, or of another conversation): sender, performative,
            conversation id and why.
        restarts: how many restarts ran (see :func:`mmagents.solve`); 0 when the first
            attempt sufficed or none were allowed.
        pose: for a pose target, its orientations and errors (``f_obj_mm`` is then the
            position error, and the agents lowered the pose cost); None for a position.
        min_distance_mm: with a scene, the least distance between a robot body and the
            scene [mm], over the start and every accepted state (every motion in between was
            checked to keep the margin, and the robot free of self-contact); None without a
            scene or with an empty one (self-collision alone).
    """

    status: Status
    f_obj_init_mm: float
    f_obj_mm: float
    iterations: int
    moves: Mapping[str, int]
    effector_mm: tuple[float, float, float]
    base: tuple[float, float, float] | None
    configuration: tuple[float, ...]
    initial: State
    final: State
    trajectory: tuple[State, ...]
    steps: tuple[Step, ...]
    message_counts: Mapping[str, int]
    agents: tuple[str, ...]
    broken: tuple[str, ...]
    idle: tuple[str, ...]
    z_range_mm: tuple[float, float]
    epsilon_mm: float
    failed: tuple[AgentFailure, ...]
    rounds: int
    wall_time_s: float = field(compare=False)
    joint_names: tuple[str, ...] = ()
    joint_units: tuple[str, ...] = ()
    trace: tuple[dict[str, Any], ...] = ()
    dropped: tuple[dict[str, str], ...] = ()
    restarts: int = 0
    pose: PoseResult | None = None
    min_distance_mm: float | None = None

    @property
    def f_obj_history_mm(self) -> tuple[float, ...]:
        """f_Obj [mm] at the start and after each accepted move."""
        return (self.f_obj_init_mm, *(step.f_obj_mm for step in self.steps))

    @property
    def orientation_error_deg(self) -> float | None:
        """For a pose target, the final orientation error [deg]; None for a position."""
        return None if self.pose is None else self.pose.orientation_error_deg

    @property
    def orientation_history_deg(self) -> tuple[float, ...]:
        """For a pose target, the orientation error [deg] at the start and after each move."""
        if self.pose is None:
            return ()
        return (
            self.pose.orientation_error_init_deg,
            *(step.orientation_error_deg or 0.0 for step in self.steps),
        )

    def summary(self) -> dict[str, Any]:
        """The JSON-ready summary the CLI prints with ``--json``."""
        return {
            "status": self.status.value,
            "f_obj_init_mm": self.f_obj_init_mm,
            "f_obj_mm": self.f_obj_mm,
            "iterations": self.iterations,
            "moves": dict(self.moves),
            "effector_mm": list(self.effector_mm),
            "base": labelled_base(self.final.base),
            "configuration": labelled_joints(
                self.joint_names, self.joint_units, self.configuration
            ),
            "epsilon_mm": self.epsilon_mm,
            "agents": list(self.agents),
            "broken": list(self.broken),
            "idle": list(self.idle),
            "z_range_mm": list(self.z_range_mm),
            "message_counts": dict(self.message_counts),
            "failed": [
                {"agent": f.agent, "round": f.round, "reason": f.reason} for f in self.failed
            ],
            "dropped": [dict(d) for d in self.dropped],
            "restarts": self.restarts,
            "wall_time_s": self.wall_time_s,
            **({} if self.pose is None else self.pose.summary()),
            **({} if self.min_distance_mm is None else {"min_distance_mm": self.min_distance_mm}),
        }
