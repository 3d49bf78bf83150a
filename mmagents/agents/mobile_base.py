"""The Mobile base agent (the paper's §2.2.2 and Table 1): the base's elementary moves."""

from __future__ import annotations

import pinocchio as pin

from mmagents.agents.control import ControlAgent, Target
from mmagents.agents.moves import ARC_LEFT, ARC_RIGHT, BACKWARD, FORWARD, LEFT, RIGHT
from mmagents.agents.policies.policy import BaseSweep, StepPolicy
from mmagents.agents.protocol import Proposal, unchecked
from mmagents.agents.sweep import bend
from mmagents.robot.joints import BaseInfo, State
from mmagents.robot.kinematics import Kinematics, Snapshot

__all__ = ["ARC_LEFT", "ARC_RIGHT", "BACKWARD", "BASE_AGENT", "FORWARD", "LEFT", "RIGHT"]

#: The agent's name on the bus.
BASE_AGENT = "base"


class MobileBaseAgent(ControlAgent):
    """Drives a differential-drive base: forward/backward along its heading, turn in place.

    Its translation policy chooses each move, with its rotation policy for the turns
    (exact footsteps also drive along arcs).

    Args:
        base: the planar joint it drives.
        translation: Base translation footstep policy [m].
        rotation: Base rotation footstep policy [rad]; TurnLeft is counter-clockwise seen
            from above.
        kinematics: its own DKM evaluator.
    """

    def __init__(
        self,
        base: BaseInfo,
        translation: StepPolicy,
        rotation: StepPolicy,
        kinematics: Kinematics,
    ) -> None:
        super().__init__(BASE_AGENT, kinematics)
        self.base = base
        self._drive, self._turn = base.idx_v, base.idx_v + 2  # (drive, slide, turn) columns
        self.translation = translation
        self.rotation = rotation

    def best_move(
        self, state: State, f_obj: float, target: Target, snapshot: Snapshot
    ) -> Proposal | None:
        """The move the footstep policies find for the base, if it lowers ``f_obj``.

        How the effector moves per metre driven and per radian turned comes from the base's
        Jacobian columns (:mod:`mmagents.agents.sweep`).
        """
        assert state.base is not None  # a base agent is only spawned for a robot with a base
        p, columns = snapshot.effector, snapshot.columns
        offset = (p[0] - target[0], p[1] - target[1], p[2] - target[2])
        drive = columns[self._drive]
        t0, t1, t2, a0, a1, a2 = columns[self._turn]
        turning, axis = (t0, t1, t2), (a0, a1, a2)
        heading = (drive[0], drive[1], drive[2])
        alignment = snapshot.alignment
        twist = None if alignment is None else alignment.about(axis)
        sweep = unchecked(
            BaseSweep, (state.base, offset, heading, turning, bend(axis, turning), axis, twist)
        )
        move = self.translation.base_move(self.rotation, sweep, f_obj)
        if move is None:
            return None
        name, base, after = move  # after: f_Obj after the move
        return unchecked(Proposal, (self.name, name, after, state.with_base(base)))

    def cut(self, state: State, moved: State, fraction: float) -> State:
        """The base ``fraction`` of the way to ``moved``'s, on its drive, turn or arc.

        Its heading is the state's turned by the fraction of the move's turn: continuous
        with the path (an angle read back from the configuration would wrap at pi).
        """
        kinematics = self._kinematics
        model = kinematics.robot.model
        q_from, q_to = kinematics.q(state), kinematics.q(moved)
        step = pin.difference(model, q_from, q_to) * fraction
        base = kinematics.robot.state_from_q(pin.integrate(model, q_from, step)).base
        assert base is not None and state.base is not None
        return state.with_base((base[0], base[1], state.base[2] + float(step[self._turn])))

    def reset(self) -> None:
        """Forget the last solve, both footsteps included."""
        super().reset()
        self.translation.reset()
        self.rotation.reset()

    def accepted(self, proposal: Proposal) -> None:
        """Tell the translation or rotation policy which way the accepted move went."""
        if proposal.move in (FORWARD, BACKWARD):
            self.translation.accepted(1 if proposal.move == FORWARD else -1)
        else:
            self.rotation.accepted(1 if proposal.move in (LEFT, ARC_LEFT) else -1)
