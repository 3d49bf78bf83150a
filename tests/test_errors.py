"""Every project exception names its field as data and survives pickling intact."""

from __future__ import annotations

import inspect
import pickle
from concurrent.futures import ProcessPoolExecutor

import pytest

from mmagents.foundation import errors

EXAMPLES = [
    errors.UrdfError("r.urdf", "no such file"),
    errors.RobotNotFound("nope", ["robuter_ulm"]),
    errors.FrameNotFound("tool", "ur5", ["tool0", "base"]),
    errors.AmbiguousFrame("pr2", ["l_gripper", "r_gripper"]),
    errors.JointNotFound("9", "ur5", ["a", "b"]),
    errors.InvalidInput("epsilon", -1, "a finite number > 0 [mm]"),
    errors.InvalidInput("joint footstep", 0, "a finite number > 0", field="footsteps.joint"),
    errors.PlatformUnreachable("127.0.0.1:5222", "refused"),
    errors.ViewerUnavailable("no meshcat"),
    errors.AppUnavailable("no uvicorn"),
    errors.AppError("too large", 413, "robot"),
    errors.Busy("solve"),
    errors.OutputError("/dev/full", "No space left on device"),
    errors.InCollision("forearm_link with box 'table'", -0.2, 10.0),
    errors.InCollision("ulm_link6 with sphere 1", -105.2, 10.0, "task two: "),
]


def test_every_exception_class_has_an_example() -> None:
    classes = {
        c
        for _, c in inspect.getmembers(errors, inspect.isclass)
        if issubclass(c, errors.MMAgentsError)
    }
    assert classes - {errors.MMAgentsError} == {type(e) for e in EXAMPLES}


def _raise(error: Exception) -> None:
    raise error


def _same(a: Exception, b: Exception) -> bool:
    return type(a) is type(b) and str(a) == str(b) and vars(a) == vars(b)


@pytest.mark.parametrize("error", EXAMPLES, ids=lambda e: type(e).__name__)
def test_it_pickles(error: Exception) -> None:
    assert _same(pickle.loads(pickle.dumps(error)), error)


def test_each_comes_back_intact_through_a_process_pool() -> None:
    with ProcessPoolExecutor(1) as pool:
        for error in EXAMPLES:
            with pytest.raises(type(error)) as caught:
                pool.submit(_raise, error).result()
            assert _same(caught.value, error), type(error).__name__


def test_errors_name_their_field() -> None:
    assert errors.InvalidInput("epsilon", -1, "x").field == "epsilon"
    assert errors.InvalidInput("joint footstep", 0, "x", field="footsteps.joint").field == (
        "footsteps.joint"
    )
    assert errors.RobotNotFound("x", []).field == "robot"
    assert errors.JointNotFound("x", "r", []).field == "broken"
