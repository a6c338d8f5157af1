"""A small character and a walk made by the course's own code (no downloaded data), and a frame edited by IK.

:func:`walker` is a BVH-shaped figure: a root with 6 channels (it slides and turns) and ball joints of
3 rotation channels (``Zrotation Xrotation Yrotation``), y up, 1 unit = 1 m. :func:`walk_cycle` is one
stride of it, :func:`edit_frame` pulls points of one frame while pins hold others. The course ships the
walk as ``course/data/walk.bvh`` (written by ``python -m course.kinematics.figure_samples``; a test
checks that it is what this code makes).

>>> figure, motion = walk_cycle(frames=8)
>>> figure.n, motion.shape
(36, (8, 36))
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from course._validate import as_finite
from course.kinematics.chain import Joint
from course.kinematics.figure import Bone, Figure

__all__ = ["walker", "walk_cycle", "edit_frame", "WALK_BVH"]

#: The walk as the course ships it.
WALK_BVH = Path(__file__).resolve().parents[1] / "data" / "walk.bvh"

_ZXY = (("Z", (0, 0, 1)), ("X", (1, 0, 0)), ("Y", (0, 1, 0)))


def _ball(name):
    return tuple(Joint.revolute(0, axis=a, name=f"{name}.{c}rotation") for c, a in _ZXY)


def walker() -> Figure:
    """The character: hips (the root), spine, neck, two arms and two legs, each with an End Site.

    >>> walker().path("LeftHand_end")
    ['Hips', 'Spine', 'LeftArm', 'LeftForeArm', 'LeftHand', 'LeftHand_end']
    """
    slide = tuple(Joint.prismatic(a, name=f"Hips.{c}position") for c, a in (("X", (1, 0, 0)), ("Y", (0, 1, 0)),
                                                                             ("Z", (0, 0, 1))))
    bones = [Bone("Hips", None, (0, 0.95, 0), slide + _ball("Hips")),
             Bone("Spine", "Hips", (0, 0.25, 0), _ball("Spine")),
             Bone("Neck", "Spine", (0, 0.3, 0), _ball("Neck")), Bone("Neck_end", "Neck", (0, 0.2, 0))]
    for side, x in (("Left", 1.0), ("Right", -1.0)):
        bones += [Bone(f"{side}Arm", "Spine", (0.18 * x, 0.25, 0), _ball(f"{side}Arm")),
                  Bone(f"{side}ForeArm", f"{side}Arm", (0.28 * x, 0, 0), _ball(f"{side}ForeArm")),
                  Bone(f"{side}Hand", f"{side}ForeArm", (0.25 * x, 0, 0)),
                  Bone(f"{side}Hand_end", f"{side}Hand", (0.08 * x, 0, 0))]
    for side, x in (("Left", 1.0), ("Right", -1.0)):
        bones += [Bone(f"{side}UpLeg", "Hips", (0.1 * x, 0, 0), _ball(f"{side}UpLeg")),
                  Bone(f"{side}Leg", f"{side}UpLeg", (0, -0.45, 0), _ball(f"{side}Leg")),
                  Bone(f"{side}Foot", f"{side}Leg", (0, -0.45, 0)),
                  Bone(f"{side}Foot_end", f"{side}Foot", (0, -0.05, 0.12))]
    # a hand or a foot is the joint at the end of its bone: it has no dofs of its own here
    return Figure(bones, dim=3)


def walk_cycle(frames: int = 30, stride: float = 0.6):
    """``(walker(), motion (frames, n))``: one stride, legs and arms swinging in opposition, in radians.

    >>> figure, motion = walk_cycle(frames=4)
    >>> float(motion[:, 2].max()) > 0  # the hips move forward (+z)
    True
    """
    figure = walker()
    col = {d.name: k for k, d in enumerate(figure._c["dofs"])}
    phase = 2 * np.pi * np.arange(frames) / frames
    motion = np.zeros((frames, figure.n))
    motion[:, col["Hips.Zposition"]] = stride * np.arange(frames) / frames
    motion[:, col["Hips.Yposition"]] = 0.02 * np.cos(2 * phase)
    motion[:, col["Hips.Yrotation"]] = 0.08 * np.sin(phase)
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        swing = sign * np.sin(phase)
        motion[:, col[f"{side}UpLeg.Xrotation"]] = -0.45 * swing  # the thigh forward is a negative turn about x
        motion[:, col[f"{side}Leg.Xrotation"]] = 0.5 * np.maximum(0.0, np.sin(phase + sign * np.pi / 2))
        motion[:, col[f"{side}Arm.Zrotation"]] = -sign * 1.3  # the arms down along the body
        motion[:, col[f"{side}Arm.Xrotation"]] = 0.35 * swing
        motion[:, col[f"{side}ForeArm.Xrotation"]] = 0.2 * (1 + swing) * 0.5
    return figure, motion


def edit_frame(figure, motion, frame: int, targets: dict, *, pins=(), method: str = "dls", **solve_options):
    """``(edited motion, IKResult)``: frame ``frame`` solved from its own pose so that ``targets`` are met while
    ``pins`` stay where they are in that frame; the other frames and ``motion`` itself are unchanged.

    >>> figure, motion = walk_cycle(frames=4)
    >>> hand = figure.point(motion[1], "LeftHand") + [0.0, 0.2, 0.0]
    >>> edited, res = edit_frame(figure, motion, 1, {"LeftHand": hand}, pins=["LeftFoot", "RightFoot"])
    >>> res.success, bool(np.array_equal(edited[0], motion[0]))
    (True, True)
    """
    from course.kinematics.solvers import solve

    motion = as_finite(motion, "motion")
    if motion.ndim != 2 or motion.shape[1] != figure.n:
        raise ValueError(f"motion must have shape (frames, {figure.n}), got {motion.shape}")
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or not -len(motion) <= frame < len(motion):
        raise ValueError(f"frame must be a frame index in 0..{len(motion) - 1}, got {frame!r}")
    res = solve(figure, targets, motion[frame], method=method, pins=pins, **solve_options)
    edited = motion.copy()
    edited[frame] = res.q
    return edited, res


if __name__ == "__main__":  # python -m course.kinematics.figure_samples: (re)write the shipped walk
    WALK_BVH.parent.mkdir(exist_ok=True)
    walker_figure, walk = walk_cycle()
    walker_figure.to_bvh(WALK_BVH, walk, frame_time=1 / 30)
    print(f"wrote {WALK_BVH}")
