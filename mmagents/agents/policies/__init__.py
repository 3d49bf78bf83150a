"""Footstep policies: how big, and which, an agent's next virtual move is.

The paper uses a fixed footstep per agent (:mod:`~.fixed`). Its future work asks for steps
tuned on line: :mod:`~.adaptive` (and :mod:`~.fuzzy`, its fuzzy-rule variant). :mod:`~.exact`
goes further: each agent moves straight to the minimum of f_Obj along its own axis. Each
module holds all of its policy's rule (:mod:`~.policy` says what a policy is).

A new policy is one module and one entry of :data:`POLICIES`: the team, :class:`~mmagents.Footsteps`
and the ``footsteps`` text of the CLI and of the app's API take it from there. A few places
still name the policies by hand and are to be updated with it: Footsteps' docstring, the
CLI's ``--footsteps`` help (``cli/solve_target.py``), the app's form
(``mmagents/web/static/index.html``), the docs (``docs/method.md``), and for a policy that
restarts by default, ``DEFAULT_RESTARTS`` (``mmagents/solving/options.py``).
"""

from mmagents.agents.policies.adaptive import AdaptiveStep
from mmagents.agents.policies.exact import ExactStep
from mmagents.agents.policies.fixed import FixedStep
from mmagents.agents.policies.fuzzy import FuzzyStep
from mmagents.agents.policies.policy import BaseSweep, JointSweep, PolicyKind, StepPolicy
from mmagents.agents.policies.stepped import parabola_vertex

#: Every footstep policy, by name: where a new policy is registered (the module's docstring
#: lists the few places that also name the policies).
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
