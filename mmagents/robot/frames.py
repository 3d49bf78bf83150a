"""The end-effector frame a user means, when they name none.

A URDF names many frames: links, sensors, finger tips, fixed-joint frames. The frame a user
means by "the end-effector" is the tool of the arm: a link or operational frame named like
a tool (tcp, tool, end_effector, ee, grasp, gripper, hand, in that order of preference), on
the arm, never on a finger or a sensor. When tool-like frames sit on several arms (PR2,
Talos, Baxter, TIAGo-Pro), or a robot has no tool-like frame and several equally long
chains (a quadruped's feet), no choice is the obvious one and the robot's caller must name
it.
"""

from __future__ import annotations

import re

import pinocchio as pin

from mmagents.foundation.errors import AmbiguousFrame

#: Name words of a tool-like frame, by preference (lower is preferred).
TOOL_WORDS = {
    "tcp": 0,
    "tool": 1,
    "flange": 1,
    "effector": 2,
    "eef": 2,
    "ee": 2,
    "grasp": 3,
    "grasping": 3,
    "gripper": 4,
    "hand": 5,
    "palm": 5,
}
#: Name words of frames that are never the end-effector: fingers and sensors.
EXCLUDED_WORDS = frozenset(
    "finger fingertip thumb index middle ring little pinky knuckle phalanx phalange "
    "inner outer parallel abd virtual mrl camera cam optical depth rgb rgbd laser imu "
    "accelerometer led motor range sonar sensor antenna wheel caster safety box visual "
    "collision".split()
)
_FRAME_TYPES = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)


def _words(name: str) -> list[str]:
    return [w for w in re.split(r"[^a-z]+", name.lower()) if w]


def _depth(model: pin.Model, index: int) -> int:
    depth = 0
    while index != 0 and model.frames[index].parentFrame != index:
        index = model.frames[index].parentFrame
        depth += 1
    return depth


def _supports(model: pin.Model, ancestor: int, joint: int) -> bool:
    return ancestor in set(model.supports[joint])


def _candidates(model: pin.Model) -> tuple[list[int], list[int]]:
    """Frames named like a tool, and leaf frames, neither on a finger nor a sensor."""
    parents = {int(f.parentFrame) for i, f in enumerate(model.frames) if i != f.parentFrame}
    tools, leaves = [], []
    for index, frame in enumerate(model.frames):
        words = _words(str(frame.name))
        if frame.type not in _FRAME_TYPES or EXCLUDED_WORDS.intersection(words):
            continue
        if any(w in TOOL_WORDS for w in words):
            tools.append(index)
        elif index not in parents:
            leaves.append(index)
    return tools, leaves


def _arms(model: pin.Model, frames: list[int]) -> list[list[int]]:
    """Group frames by arm: two frames share one when one's joint carries the other's."""
    arms: list[list[int]] = []
    for index in frames:
        joint = int(model.frames[index].parentJoint)
        for arm in arms:
            other = int(model.frames[arm[0]].parentJoint)
            if _supports(model, joint, other) or _supports(model, other, joint):
                arm.append(index)
                break
        else:
            arms.append([index])
    return arms


def _tool_rank(model: pin.Model, index: int) -> tuple[int, int, int, int]:
    frame = model.frames[index]
    tier = min(TOOL_WORDS[w] for w in _words(str(frame.name)) if w in TOOL_WORDS)
    return (tier, -len(model.supports[frame.parentJoint]), -_depth(model, index), index)


def _tip_rank(model: pin.Model, index: int) -> tuple[int, int, int]:
    frame = model.frames[index]
    return (-len(model.supports[frame.parentJoint]), -_depth(model, index), index)


def default_ee_frame(model: pin.Model, robot: str) -> str:
    """The end-effector frame of ``model`` when none is named.

    On one arm: its best tool-like frame (by :data:`TOOL_WORDS`, then the farthest along
    the chain). Without any tool-like frame: the tip of the longest chain.

    Raises:
        AmbiguousFrame: tool-like frames lie on several arms, or (without any) several
            chains are equally long; it lists the best frame of each.
    """
    tools, leaves = _candidates(model)
    if tools:
        best = [min(arm, key=lambda i: _tool_rank(model, i)) for arm in _arms(model, tools)]
        rank = _tool_rank
    else:
        deepest = max((len(model.supports[model.frames[i].parentJoint]) for i in leaves), default=0)
        longest = [i for i in leaves if len(model.supports[model.frames[i].parentJoint]) == deepest]
        best = [min(arm, key=lambda i: _tip_rank(model, i)) for arm in _arms(model, longest)]
        rank = _tip_rank  # type: ignore[assignment]
    if not best:
        return str(model.frames[len(model.frames) - 1].name)
    if len(best) > 1:
        names = [str(model.frames[i].name) for i in sorted(best, key=lambda i: rank(model, i))]
        raise AmbiguousFrame(robot, names)
    return str(model.frames[best[0]].name)
