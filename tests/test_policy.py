"""The footstep policies' registry: one place names every policy, and everything uses it."""

from __future__ import annotations

import pytest

from mmagents import Footsteps, InvalidInput
from mmagents.adapters.inputs import parse_footsteps
from mmagents.agents.policies import POLICIES, AdaptiveStep, ExactStep, FixedStep, FuzzyStep


def test_registry_builds_each_policy() -> None:
    assert list(POLICIES) == ["fixed", "adaptive", "fuzzy", "exact"]
    kinds = {name: type(kind.make(0.1, 0.001, 1.0)) for name, kind in POLICIES.items()}
    assert kinds == {
        "fixed": FixedStep,
        "adaptive": AdaptiveStep,
        "fuzzy": FuzzyStep,
        "exact": ExactStep,
    }
    adaptive = POLICIES["adaptive"].make(0.1, 0.001, 1.0)
    assert (adaptive.step, adaptive.minimum, adaptive.maximum) == (0.1, 0.001, 1.0)


def test_footsteps_and_the_cli_accept_exactly_the_registry() -> None:
    for name, kind in POLICIES.items():
        assert Footsteps(policy=name).policy == name
        assert parse_footsteps(name).policy == name
        if kind.takes_footsteps:
            assert parse_footsteps(f"{name} 2 4 3") == Footsteps(2, 4, 3, policy=name)
        else:
            with pytest.raises(InvalidInput, match=f"'{name}' alone"):
                parse_footsteps(f"{name} 2 4 3")
    with pytest.raises(InvalidInput, match="one of: fixed, adaptive, fuzzy, exact"):
        Footsteps(policy="greedy")
    with pytest.raises(InvalidInput, match="or a policy: fixed, adaptive, fuzzy, exact"):
        parse_footsteps("greedy")
