"""A solve's options that are not its problem: the team's (footsteps, breakdown), the runtime's.

The problem itself is a :class:`~mmagents.SolveSpec`; these are what the :class:`~mmagents.Solver`
and its runtime are made with, checked here for :func:`~mmagents.solve`, the Solver and
:func:`~mmagents.solve_many` alike.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable
from typing import TYPE_CHECKING, cast

from mmagents.agents.breakdown import Breakdown
from mmagents.agents.footsteps import Footsteps
from mmagents.agents.policies import POLICIES
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.units import bounded

if TYPE_CHECKING:
    from mmagents.robot.robot import Robot

#: Restarts by footstep policy when a spec asks for none in particular (its ``restarts`` is
#: None): the paper's fixed footsteps have none; exact footsteps, whose solves are short,
#: restart (see benchmarks/bench_suite.py).
DEFAULT_RESTARTS = {"exact": 8}


def footsteps_of(value: Footsteps | Iterable[float] | str) -> Footsteps:
    """Footsteps from a :class:`Footsteps`, a (J [deg], T [mm], R [deg]) triple or a policy.

    Raises:
        InvalidInput: naming ``footsteps`` and the valid forms, policies listed.
    """
    if isinstance(value, Footsteps):
        return _bounded_steps(value)
    if isinstance(value, str):
        if value in POLICIES:
            return Footsteps(policy=value)
        raise InvalidInput(
            "footsteps",
            value,
            f"a policy ({', '.join(POLICIES)}), a Footsteps or a (J [deg], T [mm], R [deg]) triple",
        )
    try:
        values = tuple(value)
    except TypeError:
        raise InvalidInput(
            "footsteps", value, "a Footsteps or a (J [deg], T [mm], R [deg]) triple"
        ) from None
    return _bounded_steps(Footsteps.of(values))


#: The footstep sizes found within their bounds so far (each solve checks its footsteps
#: where it is given them; a size checked once need not be again).
_WITHIN_BOUNDS: set[tuple[object, ...]] = set()


def _bounded_steps(steps: Footsteps) -> Footsteps:
    """``steps`` if each is within the bound of its unit (a length's, an angle's)."""
    key: tuple[object, ...] = (steps.joint, steps.translation, steps.rotation, steps.prismatic)
    key += tuple(steps.per_agent.items())
    if key in _WITHIN_BOUNDS:
        return steps
    sizes = [
        ("joint", steps.joint, "[deg]"),
        ("translation", steps.translation, "[mm]"),
        ("rotation", steps.rotation, "[deg]"),
        ("prismatic", steps.prismatic, "[mm]"),
        *((f"per_agent.{k}", v, "[deg]") for k, v in steps.per_agent.items()),
    ]
    for name, value, unit in sizes:
        if value is not None:
            what = f"footstep of {name[10:]}" if "." in name else f"{name} footstep"
            bounded(what, value, unit, minimum=0.0, strictly=True, field=f"footsteps.{name}")
    if len(_WITHIN_BOUNDS) < 1024:  # bounded: a study's combinations, a few per_agent
        _WITHIN_BOUNDS.add(key)
    return steps


def checked_broken(robot: Robot, broken: object) -> Breakdown:
    """The :class:`Breakdown` of ``broken``: names, 1-based indices, "base" or a preset.

    Raises:
        InvalidInput: naming ``broken``: not None, a str, a Breakdown or a list of them.
        JointNotFound: an item names no actuated joint.
    """
    listed = isinstance(broken, list | tuple | set | frozenset) and all(
        isinstance(item, str | numbers.Integral) and not isinstance(item, bool) for item in broken
    )
    if not (broken is None or isinstance(broken, str | Breakdown) or listed):
        raise InvalidInput(
            "broken",
            broken,
            "joint names or 1-based indices (a list), 'base', a preset name, or None",
        )
    return Breakdown.parse(robot, cast("Iterable[str | int] | str | Breakdown | None", broken))


def check_progress(progress: object) -> None:
    """Refuse a ``progress`` that cannot be called.

    Raises:
        InvalidInput: naming ``progress``.
    """
    if progress is not None and not callable(progress):
        raise InvalidInput(
            "progress", progress, "a function of (iterations, f_Obj [mm]) to call, or None"
        )


def check_options(**options: object) -> None:
    """Refuse a runtime option of the wrong type, naming it.

    ``record_trace`` and ``remote_agents`` are True or False; ``xmpp``, ``team`` and
    ``password`` a str or None.

    Raises:
        InvalidInput: naming the option.
    """
    for name, value in options.items():
        if name in ("record_trace", "remote_agents", "insecure"):
            if not isinstance(value, bool):
                raise InvalidInput(name, value, "True or False")
        elif value is not None and not isinstance(value, str):
            expected = "HOST:PORT (a str), or None" if name == "xmpp" else "a str, or None"
            # A secret is named by its type, never shown (an error may be logged or printed).
            shown = f"(a {type(value).__name__})" if name == "password" else value
            raise InvalidInput(name, shown, expected)


def check_runtime(
    runtime: object,
    xmpp: object,
    remote_agents: object,
    team: object = None,
    password: object = None,
) -> None:
    """Refuse options that the runtime and the other options make it ignore.

    The "spade" runtime's ``xmpp`` and ``remote_agents`` given to the "local" one; a
    ``team`` without ``remote_agents`` (only served agents have one); a ``password``
    without ``xmpp`` (an embedded server makes its own).

    Raises:
        InvalidInput: naming ``xmpp``, ``remote_agents``, ``team`` or ``password``.
    """
    if team is not None and not remote_agents:
        raise InvalidInput(
            "team", team, "no team name unless the agents are served elsewhere (remote_agents)"
        )
    if password is not None and xmpp is None:
        raise InvalidInput(
            "password",
            "(given)",
            "no password without an XMPP server (xmpp=HOST:PORT); an embedded server makes its own",
        )
    if runtime == "spade":
        return
    if xmpp is not None:
        raise InvalidInput(
            "xmpp", xmpp, "no XMPP server unless the runtime is 'spade' (local agents need none)"
        )
    if remote_agents:
        raise InvalidInput(
            "remote_agents",
            remote_agents,
            "False unless the runtime is 'spade' (with an XMPP server)",
        )


__all__ = [
    "DEFAULT_RESTARTS",
    "check_options",
    "check_progress",
    "check_runtime",
    "checked_broken",
    "footsteps_of",
]
