"""Several targets on a figure (course.kinematics.figure_solve): stacked tasks, pins held by priority."""

from __future__ import annotations

import numpy as np
import pytest

import course
from course import Bone, Figure, Joint

METHODS = ["pinv", "dls", "sdls", "transpose"]
TOL = 1e-6


def walker(dim: int = 3, limits: bool = False) -> Figure:
    """A small character: a pelvis that slides and turns, two legs (hip, knee) with feet, a spine and two arms."""
    lim = (-2.5, 2.5) if limits else None
    if dim == 2:
        def rot(name):
            return Joint.revolute(0, limits=lim, name=name)
        bones = [Bone("pelvis", None, (0, 1.0), (Joint.prismatic((1, 0)), Joint.prismatic((0, 1)), rot("pelvis.r"))),
                 Bone("l_hip", "pelvis", (0.1, 0), (rot("l_hip.r"),)), Bone("l_knee", "l_hip", (0, -0.5), (rot("l_knee.r"),)),
                 Bone("l_foot", "l_knee", (0, -0.5)),
                 Bone("r_hip", "pelvis", (-0.1, 0), (rot("r_hip.r"),)), Bone("r_knee", "r_hip", (0, -0.5), (rot("r_knee.r"),)),
                 Bone("r_foot", "r_knee", (0, -0.5)),
                 Bone("chest", "pelvis", (0, 0.5), (rot("chest.r"),)),
                 Bone("l_elbow", "chest", (0.2, 0), (rot("l_sh.r"),)), Bone("l_hand", "l_elbow", (0.3, 0), (rot("l_el.r"),)),
                 Bone("l_tip", "l_hand", (0.3, 0)),
                 Bone("r_elbow", "chest", (-0.2, 0), (rot("r_sh.r"),)), Bone("r_hand", "r_elbow", (-0.3, 0), (rot("r_el.r"),)),
                 Bone("r_tip", "r_hand", (-0.3, 0))]
        return Figure(bones, dim=2)

    def ball(name):  # three revolute dofs about z, x, y
        return tuple(Joint.revolute(0, axis=a, limits=lim, name=f"{name}.{k}")
                     for k, a in zip("zxy", [(0, 0, 1), (1, 0, 0), (0, 1, 0)], strict=True))
    slide = tuple(Joint.prismatic(a) for a in [(1, 0, 0), (0, 1, 0), (0, 0, 1)])
    bones = [Bone("pelvis", None, (0, 1.0, 0), slide + ball("pelvis")),
             Bone("l_hip", "pelvis", (0.1, 0, 0), ball("l_hip")), Bone("l_knee", "l_hip", (0, -0.5, 0), ball("l_knee")),
             Bone("l_foot", "l_knee", (0, -0.5, 0)),
             Bone("r_hip", "pelvis", (-0.1, 0, 0), ball("r_hip")), Bone("r_knee", "r_hip", (0, -0.5, 0), ball("r_knee")),
             Bone("r_foot", "r_knee", (0, -0.5, 0)),
             Bone("chest", "pelvis", (0, 0.5, 0), ball("chest")),
             Bone("l_arm", "chest", (0.2, 0, 0), ball("l_sh")), Bone("l_hand", "l_arm", (0.5, 0, 0), ball("l_el")),
             Bone("l_tip", "l_hand", (0.1, 0, 0))]
    return Figure(bones, dim=3)


def start(figure, rng):
    return rng.uniform(-0.3, 0.3, figure.n) * np.where(figure._c["revolute"], 1.0, 0.2)


def feasible_pull(figure, q0, pins, name, rng):
    """A target that a pose keeping the pins reaches: the point where a move of the dofs off the pins' paths puts it."""
    owner = np.repeat(np.arange(len(figure.bones)), [len(b.dofs) for b in figure.bones])
    pinned = np.isin(owner, [figure.names.index(b) for p in pins for b in figure.path(p)])
    q = q0 + np.where(pinned, 0.0, rng.uniform(-0.6, 0.6, figure.n))
    return figure.point(q, name)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("method", METHODS)
def test_a_pull_that_the_pins_allow_reaches_and_the_pins_hold(method, dim):
    rng = np.random.default_rng(7)
    figure = walker(dim)
    for _ in range(4):
        q0 = start(figure, rng)
        pins = ["l_foot", "r_foot"]
        goal = feasible_pull(figure, q0, pins, "l_tip", rng)
        res = course.solve(figure, {"l_tip": goal}, q0, method=method, pins=pins, tol=TOL, max_iter=3000)
        assert res.success, (res.reason, res.point_errors)
        assert max(res.point_errors.values()) < TOL
        for p in pins:
            assert np.linalg.norm(figure.point(res.q, p) - figure.point(q0, p)) < TOL


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("method", METHODS)
def test_a_pull_out_of_reach_never_moves_the_pins(method, dim):
    """Every pose of the history, not only the last, keeps the feet where they were."""
    rng = np.random.default_rng(8)
    figure = walker(dim)
    q0 = start(figure, rng)
    pins = ["l_foot", "r_foot"]
    far = figure.point(q0, "l_tip") + 5.0 * np.eye(dim)[0]
    res = course.solve(figure, {"l_tip": far}, q0, method=method, pins=pins, tol=TOL, max_iter=400)
    assert not res.success and res.reason in course.REASONS
    assert res.point_errors["l_tip"] > 1.0  # the miss is told, with its size
    feet = np.array([figure.point(q0, p) for p in pins])
    for step in res.history:
        moved = np.array([figure.point(step.q, p) for p in pins]) - feet
        assert np.linalg.norm(moved, axis=1).max() < TOL


def test_weights_alone_let_the_feet_slide_and_priorities_do_not():
    """The chapter's point: feet given as heavy targets still slide under a pull out of reach; pins do not."""
    figure = walker(2)
    q0 = np.zeros(figure.n)
    feet = {p: figure.point(q0, p) for p in ("l_foot", "r_foot")}
    far = figure.point(q0, "l_tip") + [4.0, 0.0]
    weighted = course.solve(figure, {"l_tip": far, **feet}, q0, method="dls", weights={"l_foot": 10, "r_foot": 10},
                            max_iter=400)
    pinned = course.solve(figure, {"l_tip": far}, q0, method="dls", pins=list(feet), max_iter=400)
    slide = max(weighted.point_errors[p] for p in feet)
    assert slide > 1e-3, slide
    assert max(pinned.point_errors[p] for p in feet) < TOL
    # both pull as far as they may: the pinned figure reaches no further than the weighted one
    assert pinned.point_errors["l_tip"] >= weighted.point_errors["l_tip"] - 1e-9


def test_one_target_on_a_chains_figure_solves_as_the_chain():
    chain = course.planar_chain([1.0, 0.8, 0.5], limits=(-2.0, 2.0))
    figure = Figure.from_chain(chain)
    rng = np.random.default_rng(2)
    for method in METHODS:
        for _ in range(5):
            q0 = rng.uniform(-1, 1, 3)
            goal = chain.end_point(rng.uniform(-1.5, 1.5, 3))
            a = course.solve(chain, goal, q0, method=method)
            b = course.solve(figure, {"end": goal}, q0, method=method)
            assert a.success == b.success and a.reason == b.reason
            np.testing.assert_allclose(b.q, a.q, atol=1e-6)
            assert a.point_errors is None and set(b.point_errors) == {"end"}


def test_limits_the_clamp_and_the_history_work_as_for_a_chain():
    figure = walker(2, limits=True)
    rng = np.random.default_rng(4)
    q0 = start(figure, rng)
    goal = figure.point(q0, "l_tip") + [0.2, 0.4]
    res = course.solve(figure, {"l_tip": goal}, q0, method="pinv", pins=["l_foot", "r_foot"])
    steps = np.array([h.step for h in res.history[1:]])
    assert np.abs(steps).max() <= np.deg2rad(2.0) + 1e-12  # the lecture's 2-degree clamp
    Q = np.array([h.q for h in res.history])
    assert (Q >= figure.limits[:, 0] - 1e-12).all() and (Q <= figure.limits[:, 1] + 1e-12).all()
    assert res.history[0].error > res.history[-1].error and len(res.history) == res.iterations + 1


def test_a_point_on_a_bone_and_two_targets_at_once():
    figure = walker(3)
    rng = np.random.default_rng(5)
    q0 = start(figure, rng)
    pins = ["l_foot"]
    goals = {("l_hand", 0.5): figure.point(q0, "l_hand", 0.5) + [0.05, 0.1, 0.0],
             "r_foot": figure.point(q0, "r_foot") + [0.1, 0.05, 0.1]}
    res = course.solve(figure, goals, q0, method="dls", pins=pins, max_iter=3000)
    assert res.success, res.point_errors
    assert set(res.point_errors) == {"l_foot", "l_hand", "r_foot"}


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(method="ccd"), ValueError, "for a figure"),
    (dict(method="fabrik"), ValueError, "for a figure"),
    (dict(targets=[1.0, 1.0]), ValueError, "targets must be a dict"),
    (dict(targets={}), ValueError, "targets must be a dict"),
    (dict(targets={"hand": [1.0, 1.0]}), ValueError, "name must be a bone"),
    (dict(targets={"end": [1.0]}), ValueError, r"targets\['end'\]"),
    (dict(targets={("end", 2.0): [1.0, 1.0]}), ValueError, "s must be a fraction"),
    (dict(pins=["end"]), ValueError, "both pinned and pulled"),
    (dict(weights={"j1": 2.0}), ValueError, "not targets"),
    (dict(weights={"end": -1.0}), ValueError, r"weights\['end'\]"),
    (dict(q_pref=[0, 0, 0]), ValueError, "q_pref is not supported"),
    (dict(q0=[0.0, 0.0]), ValueError, "q0"),
])
def test_bad_figure_solves_are_clear_errors(kwargs, error, match):
    figure = Figure.from_chain(course.planar_chain([1.0, 1.0, 1.0]))
    args = dict(targets={"end": [1.0, 1.0]}, q0=[0.1, 0.2, 0.3])
    args.update(kwargs)
    with pytest.raises(error, match=match):
        course.solve(figure, args.pop("targets"), args.pop("q0"), **args)


def test_pins_on_a_chain_are_refused():
    with pytest.raises(ValueError, match="pins need a course.Figure"):
        course.solve(course.planar_chain([1.0, 1.0]), [1.0, 1.0], [0.1, 0.2], pins=["j0"])


def test_the_shipped_walk_is_what_the_course_makes(tmp_path):
    from course.kinematics.figure_samples import WALK_BVH, walk_cycle

    figure, motion = walk_cycle()
    figure.to_bvh(tmp_path / "walk.bvh", motion, frame_time=1 / 30)
    assert WALK_BVH.read_text() == (tmp_path / "walk.bvh").read_text(), \
        "course/data/walk.bvh is stale: python -m course.kinematics.figure_samples"
    read, back = Figure.from_bvh(WALK_BVH)
    assert read.names == figure.names
    np.testing.assert_allclose(back, motion, rtol=2e-16, atol=1e-300)
    read.to_bvh(tmp_path / "again.bvh", back, frame_time=1 / 30)  # a file read and written back is the same file
    assert (tmp_path / "again.bvh").read_text() == WALK_BVH.read_text()


def test_a_frame_edited_by_ik_keeps_the_feet_and_the_other_frames(tmp_path):
    from course.kinematics.figure_samples import edit_frame, walk_cycle

    figure, motion = walk_cycle(frames=12)
    frame = 5
    hand = figure.point(motion[frame], "LeftHand") + [0.0, 0.25, 0.1]
    feet = [figure.point(motion[frame], p) for p in ("LeftFoot", "RightFoot")]
    before = motion.copy()
    edited, res = edit_frame(figure, motion, frame, {"LeftHand": hand}, pins=["LeftFoot", "RightFoot"])
    np.testing.assert_array_equal(motion, before)  # the caller's motion is not touched
    assert res.success and res.point_errors["LeftHand"] < TOL
    for p, foot in zip(("LeftFoot", "RightFoot"), feet, strict=True):
        assert np.linalg.norm(figure.point(edited[frame], p) - foot) < TOL
    others = np.arange(len(motion)) != frame
    np.testing.assert_array_equal(edited[others], motion[others])
    figure.to_bvh(tmp_path / "edited.bvh", edited)
    _, back = Figure.from_bvh(tmp_path / "edited.bvh")
    np.testing.assert_allclose(back, edited, rtol=2e-16, atol=1e-300)
    with pytest.raises(ValueError, match="frame must be"):
        edit_frame(figure, motion, 12, {"LeftHand": hand})


@pytest.mark.parametrize("method", METHODS)
def test_a_batch_of_figure_solves_is_each_row_solved_alone(method):
    rng = np.random.default_rng(9)
    figure = walker(2)
    B = 6
    Q0 = np.array([start(figure, rng) for _ in range(B)])
    pins = ["l_foot", "r_foot"]
    goals = np.array([feasible_pull(figure, q0, pins, "l_tip", rng) for q0 in Q0])
    goals[-1] += [5.0, 0.0]  # one row out of reach
    out = course.solve_many(figure, {"l_tip": goals}, Q0, method=method, pins=pins, max_iter=2000)
    for k in range(B):
        one = course.solve(figure, {"l_tip": goals[k]}, Q0[k], method=method, pins=pins, max_iter=2000)
        assert out.success[k] == one.success and out.reason[k] == one.reason
        np.testing.assert_allclose(out.q[k], one.q, atol=1e-9)
        for p in pins:  # every row keeps its own feet
            assert np.linalg.norm(figure.point(out.q[k], p) - figure.point(Q0[k], p)) < TOL
    assert out.success[:-1].all() and not out.success[-1]


def test_a_batch_needs_rows_of_the_same_length():
    figure = Figure.from_chain(course.planar_chain([1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="same number of rows"):
        course.solve_many(figure, {"end": np.ones((3, 2)), "j2": np.ones((2, 2))}, [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"q0 must have shape"):
        course.solve_many(figure, {"end": np.ones((3, 2))}, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="pins need a course.Figure"):
        course.solve_many(course.planar_chain([1.0, 1.0]), [[1.0, 1.0]], [0.1, 0.2], pins=["j0"])


def test_a_pull_the_pins_forbid_takes_no_step():
    """Pinning j2 fixes the joints that move j1: J2 N1 is rounding noise, and must not become a huge step."""
    figure = Figure.from_chain(course.planar_chain([1.0, 1.0, 1.0]))
    q0 = np.array([0.1, 0.2, 0.3])
    for method in METHODS:
        res = course.solve(figure, {"j1": [0.5, 0.5]}, q0, method=method, pins=["j2"])
        assert not res.success and res.point_errors["j2"] < TOL, method
        assert max(np.abs(h.step).max() for h in res.history) < 1e-9, method
