"""The Mobile base agent (the paper's §2.2.2 and Table 1): four elementary base moves."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from mmagents.agents.control import ControlAgent
from mmagents.bus import Bus
from mmagents.kinematics import Kinematics, set_base
from mmagents.protocol import Proposal
from mmagents.state import State

#: The agent's name on the bus.
BASE_AGENT = "base"


class BaseAgent(ControlAgent):
    """Drives a differential-drive base: forward/backward along its heading, turn in place.

    Args:
        idx_q: where the planar joint's coordinates start in q.
        translation: Base translation footstep [m].
        rotation: Base rotation footstep [rad]; TurnLeft is counter-clockwise seen from above.
        kinematics: its own DKM evaluator.
        bus: where its messages go.
    """

    def __init__(
        self, idx_q: int, translation: float, rotation: float, kinematics: Kinematics, bus: Bus
    ) -> None:
        super().__init__(BASE_AGENT, kinematics, bus)
        self.idx_q = idx_q
        self.translation = translation
        self.rotation = rotation

    def best_move(
        self, state: State, q: NDArray[np.float64], f_obj: float, target: tuple[float, float, float]
    ) -> Proposal | None:
        """Try MoveForward, MoveBackward, TurnRight, TurnLeft; keep the best improving one.

        On ties the earlier move in that order is kept.
        """
        assert state.base is not None  # a base agent is only spawned for a robot with a base
        x, y, theta = state.base
        step_x = self.translation * math.cos(theta)
        step_y = self.translation * math.sin(theta)
        candidates = (
            ("MoveForward", (x + step_x, y + step_y, theta)),
            ("MoveBackward", (x - step_x, y - step_y, theta)),
            ("TurnRight", (x, y, theta - self.rotation)),
            ("TurnLeft", (x, y, theta + self.rotation)),
        )
        q = q.copy()
        best: tuple[str, tuple[float, float, float]] | None = None
        best_distance = f_obj
        for move, base in candidates:
            set_base(q, self.idx_q, base)
            distance = self._kinematics.distance(q, target)
            if distance < best_distance:
                best, best_distance = (move, base), distance
        if best is None:
            return None
        set_base(q, self.idx_q, best[1])
        q.flags.writeable = False
        return Proposal(self.name, best[0], best_distance, state.with_base(best[1]), q)
