"""Footstep policies: how big, and which, an agent's next virtual move is.

The paper uses a fixed footstep per agent (:mod:`~.fixed`). Its future work asks for steps
tuned on line: :mod:`~.adaptive` (and :mod:`~.fuzzy`, its fuzzy-rule variant). :mod:`~.exact`
goes further: each agent moves straight to the minimum of f_Obj along its own axis. Each
module holds all of its policy's rule (:mod:`~.policy` says what a policy is); a new policy
is one module and one line of :data:`POLICIES`.
"""

from mmagents.agents.policies.adaptive import AdaptiveStep
from mmagents.agents.policies.exact import ExactStep
from mmagents.agents.policies.fixed import FixedStep
from mmagents.agents.policies.fuzzy import FuzzyStep
from mmagents.agents.policies.policy import BaseSweep, JointSweep, PolicyKind, StepPolicy
from mmagents.agents.policies.stepped import parabola_vertex

#: Every footstep policy, by name: the one place a new policy is added.
POLICIES: dict[str, PolicyKind] = {
    kind.name: kind
    for kind in (
        PolicyKind(
            "fixed",
            lambda step, _lo, _hi: FixedStep(step),
            takes_footsteps=True,
            summary="the paper's fixed steps",
        ),
        PolicyKind(
            "adaptive",
            lambda step, lo, hi: AdaptiveStep(step, lo, hi),
            takes_footsteps=True,
            summary="steps grow on a streak and halve on a miss",
        ),
        PolicyKind(
            "fuzzy",
            lambda step, lo, hi: FuzzyStep(step, lo, hi),
            takes_footsteps=True,
            summary="adaptive, with the factors from fuzzy rules",
        ),
        PolicyKind(
            "exact",
            lambda _step, _lo, _hi: ExactStep(),
            takes_footsteps=False,
            summary="each agent moves to the minimum of f_Obj along its own axis",
        ),
    )
}

__all__ = [
    "POLICIES",
    "AdaptiveStep",
    "BaseSweep",
    "ExactStep",
    "FixedStep",
    "FuzzyStep",
    "JointSweep",
    "PolicyKind",
    "StepPolicy",
    "parabola_vertex",
]
