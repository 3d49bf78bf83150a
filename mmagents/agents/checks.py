"""How the Supervisory agent vets a proposal before it accepts it.

A proposal must be well formed (:func:`malformed`): its own agent's, finite, lower than the
round's f_Obj, moving only what the sender drives and within its limits. Then the
supervisor recomputes its f_Obj with its own DKM (:func:`confirms`). A proposal that fails
either marks its agent failed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mmagents.agents.protocol import Inform, Proposal
from mmagents.robot.joints import JointInfo, State

#: How far a proposal's f_Obj may differ from the supervisor's own DKM, relative to (1 + f_Obj).
DKM_TOLERANCE = 1e-9


def malformed(
    sender: str, proposal: object, inform: Inform, own: int | None, joints: Sequence[JointInfo]
) -> str:
    """Why a PROPOSE's content is malformed, or "" when it is well formed.

    Args:
        sender: who sent it.
        proposal: the PROPOSE's content, as received.
        inform: this round's INFORM, whose state the proposal must start from.
        own: what the sender drives: its joint's index in the state, or None for the base.
        joints: the robot's actuated joints (their limits).
    """
    state = inform.state
    if not isinstance(proposal, Proposal) or proposal.agent != sender:
        return f"malformed PROPOSE content: {proposal!r:.80}"
    f_obj = proposal.f_obj
    if not (isinstance(f_obj, float) and math.isfinite(f_obj)):
        return f"proposed f_Obj is not a finite number: {f_obj!r:.40}"
    if not f_obj < inform.f_obj:
        return "proposed a move that does not lower f_Obj"
    moved = proposal.state
    if not isinstance(moved, State) or len(moved.joints) != len(state.joints):
        return f"proposed a malformed state: {moved!r:.80}"
    after, before = moved.joints, state.joints
    if own is None:
        if after != before:
            return "proposed to move what another agent drives"
        base = moved.base
        if not (isinstance(base, tuple) and len(base) == 3 and _finite(*base)):
            return f"proposed a malformed base: {base!r:.80}"
        return ""
    if (
        moved.base != state.base
        or after[:own] != before[:own]
        or after[own + 1 :] != before[own + 1 :]
    ):
        return "proposed to move what another agent drives"
    joint = joints[own]
    if not joint.lower <= after[own] <= joint.upper:
        return "proposed a joint value outside its limits"
    return ""


def _finite(x: object, y: object, theta: object) -> bool:
    try:
        return math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)  # type: ignore[arg-type]
    except TypeError:
        return False


def confirms(proposal: Proposal, checked: float) -> bool:
    """Whether the supervisor's own f_Obj ``checked`` [m] confirms the proposal's."""
    return abs(checked - proposal.f_obj) <= DKM_TOLERANCE * (1.0 + checked)
