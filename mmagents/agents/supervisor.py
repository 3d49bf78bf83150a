"""The Supervisory agent (the paper's §2.2.3 and §2.3): contract-net rounds to the target."""

from __future__ import annotations

import math
import operator
import time
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from mmagents.agents.checks import confirms, malformed
from mmagents.agents.protocol import Ack, Inform, Proposal, unchecked
from mmagents.problem.solution import AgentFailure, Status, Step
from mmagents.robot.joints import State
from mmagents.robot.kinematics import Kinematics, Snapshot, set_base, set_joint
from mmagents.robot.rotations import Aim

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from mmagents.agents.runtime import Attempt, Failures, Runtime
    from mmagents.scene.collisions import World

SUPERVISOR = "supervisor"
#: A solve stalls, and ends, when its last STALL_WINDOW accepted moves together lowered f_Obj
#: by less than STALL_GAIN [m] (0.01 mm): a base crawling back and forth a hair at a time.
#: On the paper's tasks the least gain over any 100 moves is 18 mm ({1, 5, 1} and {1, 1, 1},
#: both cases), so they end as they always did.
STALL_WINDOW = 100
STALL_GAIN = 1e-5
_dist = math.dist
#: A proposal's f_Obj (its field ``f_obj``), as a sort key.
_PROPOSED_F_OBJ = operator.itemgetter(Proposal._fields.index("f_obj"))


class RoundResult(NamedTuple):
    """How one contract-net round ended.

    Attributes:
        winner: the accepted, verified and acknowledged proposal; None when no agent
            proposed an improving move, or when the winner failed before its ACK.
        after: the next round's INFORM content: the winner's state, its f_Obj and DKM pass
            by the supervisor's own DKM; None without a winner.
        retry: the winner failed before its ACK: nothing moved, the round is run again
            with the others.
    """

    winner: Proposal | None
    after: Inform | None = None
    retry: bool = False


class Reported(NamedTuple):
    """An attempt's steps as a :class:`~mmagents.Solution` reports them, made by a runtime.

    Attributes:
        steps: each accepted move's :class:`~mmagents.Step` (distance [mm], orientation
            error [deg] or None).
        start_mm: the distance at the start [mm].
        start_deg: the orientation error at the start [deg]; None for a position target.
        effector: the effector's position at the end [m], as ``Kinematics.placement``
            finds it; None: not made (``Solver`` finds it).
        rpy_deg: the effector's roll, pitch, yaw at the end [deg], as ``rotations.rpy_deg``
            makes them; or None.
    """

    steps: tuple[Step, ...]
    start_mm: float
    start_deg: float | None
    effector: tuple[float, float, float] | None = None
    rpy_deg: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Outcome:
    """What the supervisor ends a run with (SI units).

    ``f_obj_init``, ``f_obj`` and the steps' f_Obj are what the agents lowered: the distance
    [m], or for a pose target the pose cost [m]. For a pose target ``errors`` holds the
    position error [m] and the orientation error [rad] at the start, then after each step.
    ``trajectory`` holds the state after each step. A runtime that makes the Solution's
    steps itself (the compiled core: one object a step, not three) gives them as
    ``reported`` and leaves ``steps`` and ``errors`` empty.
    """

    status: Status
    f_obj_init: float
    f_obj: float
    state: State
    trajectory: tuple[State, ...]
    steps: tuple[tuple[str, str, float], ...]
    moves: dict[str, int]
    failures: tuple[AgentFailure, ...] = ()
    rounds: int = 0
    errors: tuple[tuple[float, float], ...] = ()
    reported: Reported | None = None


class Supervisor:
    """Coordinates the Control agents, and carries on when some of them fail.

    Args:
        kinematics: its own DKM evaluator: the initial f_Obj, and a check of each winner.
        z_range: the reachable heights (z_min, z_max) [m].
        agents: names of the active Control agents, in tie-break order.
        controls: what each agent drives: its joint's index in the state, or None for the base.
        runtime: how the rounds reach the agents (connected to them).

    The problem comes with :meth:`run`: one attempt at it, given whole.
    """

    def __init__(
        self,
        kinematics: Kinematics,
        z_range: tuple[float, float],
        agents: tuple[str, ...],
        controls: Mapping[str, int | None],
        runtime: Runtime,
    ) -> None:
        self.name = SUPERVISOR
        # The attempt's (run's): a scene's collision checks (a proposal is accepted only if
        # its motion keeps the margin; None checks nothing), a pose target's aim and its
        # orientation threshold [rad].
        self._world: World | None = None
        #: With a world, the least clearance of the states so far [m] (each admitted motion
        #: in between kept at least the margin): the attempt's start's, on.
        self.clearance: float | None = None
        self._aim: Aim | None = None
        self._epsilon_rot = math.pi
        self._kinematics = kinematics
        self._joints = kinematics.robot.joints
        self._base = kinematics.robot.base
        self._z_range = z_range
        self._active = list(agents)
        self._controls = dict(controls)
        self._runtime = runtime
        self._failures: list[AgentFailure] = []

    def run(
        self,
        attempt: Attempt,
        max_iterations: int,
        on_move: Callable[[int, float], None] | None = None,
        deadline: float | None = None,
    ) -> Outcome:
        """Drive the effector from the attempt's start towards its target until f_Obj < epsilon.

        The attempt (:class:`~mmagents.runtimes.Attempt`) is the problem whole: its spec's
        target [m], epsilon [m], a pose target's aim and threshold, and its world. The
        runtime is begun with it (:meth:`~mmagents.runtimes.Runtime.begin`), the one way the
        problem reaches the agents; ``max_iterations`` caps this attempt's accepted moves.

        Each round: INFORM every active agent (the state, its f_Obj and the supervisor's DKM
        pass there), CFP (first round only: the target is stationary), collect
        PROPOSE/REFUSE, ACCEPT_PROPOSAL the lowest f_Obj (ties: the first agent in order)
        once its own DKM confirms it, REJECT_PROPOSAL all others, then wait for the winner's
        ACK. An agent that raises, does not answer in time or sends a malformed message is
        marked failed (a FAILURE message in the trace) and left out from then on; the round
        goes on with the others from the same state. A target whose height lies more than
        ``epsilon`` outside the reachable heights is refused (``unreachable``) before any
        round. A solve whose last :data:`STALL_WINDOW` moves gained less than
        :data:`STALL_GAIN` ends ``stalled``. ``on_move``, if given, is told the iterations
        and f_Obj [m] after each accepted move. A round that would begin at or past
        ``deadline`` (a :func:`time.perf_counter` time [s]) does not: the attempt ends
        ``time_limit``.

        With an aim (a pose target), f_Obj is the pose cost, and the solve is reached once
        the position error is below ``epsilon`` and the orientation error below the
        pose's ``epsilon_rot`` [rad].
        """
        state, target, epsilon = self._begin(attempt)
        inform = self._inform(state, self._frozen_q(state), target)
        f_obj_init = inform.f_obj
        errors = [self._errors(inform, target)] if self._aim is not None else []
        # A target within epsilon of the range's heights can still be met within epsilon.
        z_min, z_max = self._z_range
        if not z_min - epsilon <= target[2] <= z_max + epsilon:
            return Outcome(
                Status.UNREACHABLE, f_obj_init, f_obj_init, state, (), (), {}, errors=(*errors,)
            )
        return self._rounds(inform, target, epsilon, errors, max_iterations, on_move, deadline)

    def _rounds(
        self,
        inform: Inform,
        target: tuple[float, float, float],
        epsilon: float,
        errors: list[tuple[float, float]],
        max_iterations: int,
        on_move: Callable[[int, float], None] | None,
        deadline: float | None = None,
    ) -> Outcome:
        """The rounds from ``inform`` on, until the target is met or the solve ends short.

        ``errors`` holds a pose target's errors at the start (empty for a position target);
        the outcome's status says why the rounds ended (:meth:`run`).
        """
        state = inform.state
        f_obj_init = f_obj = inform.f_obj
        trajectory: list[State] = []
        steps: list[tuple[str, str, float]] = []
        moves: Counter[str] = Counter()
        status = Status.ITERATION_LIMIT
        number = 0
        met = self._met(errors, f_obj, epsilon)
        while not met and len(steps) < max_iterations:
            if deadline is not None and time.perf_counter() >= deadline:
                status = Status.TIME_LIMIT
                break
            number += 1
            result = self._round(number, inform, target)
            if result.retry:
                continue
            best, after = result.winner, result.after
            if best is None or after is None:
                status = Status.NO_IMPROVING_MOVE
                break
            inform, state, f_obj = after, after.state, after.f_obj
            trajectory.append(state)
            steps.append((best.agent, best.move, f_obj))
            moves[best.agent] += 1
            if errors:
                errors.append(self._errors(inform, target))
            met = self._met(errors, f_obj, epsilon)
            if on_move is not None:
                on_move(len(steps), f_obj)
            if not met and _stalled(steps, f_obj_init):
                status = Status.STALLED
                break
        if met:
            status = Status.REACHED
        return Outcome(
            status,
            f_obj_init,
            f_obj,
            state,
            tuple(trajectory),
            tuple(steps),
            dict(moves),
            tuple(self._failures),
            number,
            tuple(errors),
        )

    def _begin(self, attempt: Attempt) -> tuple[State, tuple[float, float, float], float]:
        """Take the attempt's problem and begin the runtime with it; its start, target, epsilon."""
        spec = attempt.spec
        self._world, self.clearance, self._aim = attempt.world, attempt.clearance, attempt.aim
        self._epsilon_rot = math.pi if spec.pose is None else spec.pose.epsilon_rot
        self._runtime.begin(attempt)
        return attempt.start, spec.target, spec.epsilon

    def _met(self, errors: list[tuple[float, float]], f_obj: float, epsilon: float) -> bool:
        """Whether the target is met: f_Obj < epsilon, or both errors within theirs."""
        if not errors:
            return f_obj < epsilon
        position, angle = errors[-1]
        return position < epsilon and angle < self._epsilon_rot

    @staticmethod
    def _errors(inform: Inform, target: tuple[float, float, float]) -> tuple[float, float]:
        """A pose target's position error [m] and orientation error [rad] at ``inform``."""
        snapshot = inform.snapshot
        assert snapshot is not None and snapshot.alignment is not None
        return _dist(snapshot.effector, target), snapshot.alignment.angle

    def _frozen_q(self, state: State) -> NDArray[np.float64]:
        q = self._kinematics.q(state)
        q.flags.writeable = False
        return q

    def _inform(
        self, state: State, q: NDArray[np.float64], target: tuple[float, float, float]
    ) -> Inform:
        """The INFORM content for ``state`` at ``q``: its f_Obj and DKM pass by the own DKM."""
        snapshot, f_obj = self._measured(q, target)
        return Inform(state, f_obj, q, snapshot)

    def _measured(
        self, q: NDArray[np.float64], target: tuple[float, float, float]
    ) -> tuple[Snapshot, float]:
        """The own DKM pass at ``q`` and f_Obj there: the distance [m], or the pose cost [m]."""
        snapshot = self._kinematics.snapshot(q, self._aim)
        return snapshot, snapshot.cost(target)

    def _round(
        self, number: int, inform: Inform, target: tuple[float, float, float]
    ) -> RoundResult:
        """One round: INFORM (and CFP), collect, accept the best verified proposal, ACK."""
        runtime = self._runtime
        answers, failures = runtime.call(number, inform, tuple(self._active))
        self._fail_all(failures, number)
        proposals = []
        if runtime.trusted:  # vetted as examined, in _verified_best
            proposals = [proposal for _, proposal in answers if proposal is not None]
        else:
            for agent, proposal in answers:
                if proposal is not None and self._well_formed(agent, proposal, inform, number):
                    proposals.append(proposal)
        verified = self._verified_best(proposals, inform, number, target, runtime.trusted)  # type: ignore[arg-type]
        if verified is None:
            return RoundResult(None)
        best, after = verified
        winner = best.agent
        losers = tuple(agent for agent in self._active if agent != winner)
        ack, failures = runtime.award(number, winner, losers)
        self._fail_all(failures, number)
        if winner not in self._active:
            return RoundResult(None, retry=True)
        if not (isinstance(ack, Ack) and ack.state == best.state):
            self._fail(winner, number, f"malformed ACK: {ack!r:.80}")
            return RoundResult(None, retry=True)
        return unchecked(RoundResult, (best, after, False))

    def _verified_best(
        self,
        proposals: list[Proposal],
        inform: Inform,
        number: int,
        target: tuple[float, float, float],
        vet: bool = False,
    ) -> tuple[Proposal, Inform] | None:
        """The lowest proposal the supervisor's own DKM confirms, and the INFORM after it.

        Confirmed: the DKM's f_Obj agrees with the agent's (:func:`confirms`) and is lower
        than this round's; f_Obj is the DKM's from then on. The proposals are well formed
        (:func:`malformed`; checked here as each is examined when ``vet``): each moves its
        own agent's coordinates alone, so its q is this round's with those rewritten.
        """
        for proposal in sorted(proposals, key=_PROPOSED_F_OBJ):  # stable: ties keep agent order
            if vet and not self._well_formed(proposal.agent, proposal, inform, number):
                continue
            q = self._moved(inform.q, proposal)
            snapshot, checked = self._measured(q, target)
            if not confirms(proposal, checked):
                self._fail(
                    proposal.agent,
                    number,
                    f"proposed f_Obj {proposal.f_obj!r} but the DKM gives {checked!r}",
                )
            elif checked < inform.f_obj and self._admits(inform.q, q):
                return proposal, unchecked(Inform, (proposal.state, checked, q, snapshot))
            # Else the agent's gain was its rounding alone: by the DKM the move gains nothing.
        return None

    def _admits(self, q_from: NDArray[np.float64], q_to: NDArray[np.float64]) -> bool:
        """With a world: whether the motion keeps the margin (its least clearance noted)."""
        world = self._world
        if world is None:
            return True
        if not world.admits_motion(q_from, q_to):
            return False
        least = world.clearance(q_to)[0]
        self.clearance = least if self.clearance is None else min(self.clearance, least)
        return True

    def _well_formed(self, agent: str, proposal: object, inform: Inform, number: int) -> bool:
        """Whether ``agent``'s PROPOSE content is well formed (:func:`malformed`), else fail it."""
        problem = malformed(agent, proposal, inform, self._controls.get(agent), self._joints)
        if problem:
            self._fail(agent, number, problem)
        return not problem

    def _moved(self, q: NDArray[np.float64], proposal: Proposal) -> NDArray[np.float64]:
        """A read-only copy of ``q`` with the proposing agent's coordinates as it proposes."""
        moved = q.copy()
        own = self._controls[proposal.agent]
        if own is None:
            assert self._base is not None and proposal.state.base is not None
            set_base(moved, self._base.idx_q, proposal.state.base)
        else:
            joint = self._joints[own]
            continuous = joint.kind == "continuous"
            set_joint(moved, joint.idx_q, continuous, proposal.state.joints[own])
        moved.flags.writeable = False
        return moved

    def _fail_all(self, failures: Failures, number: int) -> None:
        for agent, reason in failures:
            self._fail(agent, number, reason)

    def _fail(self, agent: str, number: int, reason: str) -> None:
        if agent not in self._active:
            return
        self._active.remove(agent)
        self._failures.append(AgentFailure(agent, number, reason))
        self._runtime.fail(agent, number, reason)


def _stalled(steps: list[tuple[str, str, float]], f_obj_init: float) -> bool:
    """Whether the last :data:`STALL_WINDOW` moves lowered f_Obj by less than STALL_GAIN."""
    if len(steps) < STALL_WINDOW:
        return False
    # f_Obj STALL_WINDOW moves ago: a step's, or the start's.
    before = steps[-STALL_WINDOW - 1][2] if len(steps) > STALL_WINDOW else f_obj_init
    return before - steps[-1][2] < STALL_GAIN
