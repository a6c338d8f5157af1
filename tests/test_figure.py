"""Figures (course.kinematics.figure): trees of bones, their points and Jacobians, chains and BVH files."""

from __future__ import annotations

import numpy as np
import pytest

import course
from course import Bone, Figure, Joint, numerical_jacobian
from course.kinematics import bvh

AXES3 = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0.6, 0.0, 0.8), (-0.48, 0.6, 0.64)]


def random_figure(rng, dim: int, bones: int = 9) -> Figure:
    """A random tree: each bone hangs from an earlier one, with 0 to 3 revolute or prismatic dofs."""
    out = []
    for i in range(bones):
        dofs = []
        for _ in range(int(rng.integers(0, 4))):
            if dim == 2:
                dofs.append(Joint.revolute(0, axis=(0, 0, rng.choice([-1, 1]))) if rng.random() < 0.7
                            else Joint.prismatic(axis=tuple(rng.normal(size=2))))
            else:
                axis = AXES3[int(rng.integers(len(AXES3)))]
                dofs.append(Joint.revolute(0, axis=axis) if rng.random() < 0.7 else Joint.prismatic(axis=axis))
        parent = None if i == 0 else f"b{int(rng.integers(i))}"
        out.append(Bone(f"b{i}", parent, tuple(rng.normal(size=dim)), tuple(dofs)))
    return Figure(out, dim=dim)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("seed", range(6))
def test_the_jacobian_of_any_point_is_its_finite_difference(dim, seed):
    rng = np.random.default_rng(seed)
    figure = random_figure(rng, dim)
    if figure.n == 0:
        pytest.skip("this tree has no degree of freedom")
    q = rng.uniform(-2, 2, figure.n)
    for name in figure.names:
        for s in (1.0,) if figure.parent(name) is None else (1.0, 0.5, 0.0):
            J = figure.jacobian(q, name, s)
            J_fd = numerical_jacobian(lambda q, name=name, s=s: figure.point(q, name, s), q)
            np.testing.assert_allclose(J, J_fd, atol=1e-6, err_msg=f"{name} at s={s}")


@pytest.mark.parametrize("dim", [2, 3])
def test_only_the_dofs_on_a_points_path_have_columns(dim):
    rng = np.random.default_rng(11)
    figure = random_figure(rng, dim, bones=12)
    q = rng.uniform(-2, 2, figure.n)
    owner = np.repeat(np.arange(len(figure.bones)), [len(b.dofs) for b in figure.bones])
    for name in figure.names:
        on_path = np.isin(owner, [figure.names.index(b) for b in figure.path(name)])
        J = figure.jacobian(q, name)
        assert not J[:, ~on_path].any(), name
        # and every dof off the path really leaves the point where it is
        moved = q + np.where(on_path, 0.0, rng.normal(size=figure.n))
        np.testing.assert_allclose(figure.point(moved, name), figure.point(q, name), atol=1e-12)


def test_a_batch_is_its_poses_one_by_one():
    rng = np.random.default_rng(3)
    figure = random_figure(rng, 3)
    Q = rng.uniform(-2, 2, (5, figure.n))
    P, J = figure.point_and_jacobian(Q, "b8", 0.3)
    for k in range(5):
        p, j = figure.point_and_jacobian(Q[k], "b8", 0.3)
        np.testing.assert_allclose(P[k], p, rtol=0, atol=1e-13)
        np.testing.assert_allclose(J[k], j, rtol=0, atol=1e-13)
    assert figure.frames(Q).shape == (5, len(figure.bones), 4, 4)


@pytest.mark.parametrize("case", ["planar", "planar limits base tip", "spatial", "spatial prismatic"])
def test_the_figure_of_a_chain_has_the_chains_points_and_jacobians(case):
    rng = np.random.default_rng(5)
    if case == "planar":
        chain = course.planar_chain([1.0, 0.7, 0.4])
    elif case == "planar limits base tip":
        chain = course.planar_chain([1.0, 0.5], limits=(-1, 1), base=course.trans2(0.3, -0.2) @ course.rot2(0.4),
                                    tip=course.trans2(0.1, 0.2))
    else:
        joints = [Joint.revolute(1.0, axis=(0, 0, 1)), Joint.revolute(0.8, axis=(0, 1, 0)),
                  Joint.prismatic(axis=(1, 0, 0), length=0.2) if case == "spatial prismatic"
                  else Joint.revolute(0.5, axis=(1, 0, 0))]
        chain = course.Chain(joints, dim=3, base=course.trans3(0.1, 0.2, 0.3))
    figure = Figure.from_chain(chain)
    assert figure.n == chain.n and figure.names[-1] == "end"
    np.testing.assert_array_equal(figure.limits, chain.limits)
    for q in rng.uniform(-2, 2, (5, chain.n)):
        np.testing.assert_allclose(figure.point(q, "end"), chain.end_point(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(figure.jacobian(q, "end"), chain.jacobian(q), rtol=0, atol=1e-12)
        for i in range(chain.n):
            bone = figure.names[i + 1]
            # a chain's prismatic link telescopes from the pivot of its joint to the next one; a bone runs
            # from its parent's joint to its own, each after its own slide: they differ next to a slide
            near_slide = any(not j.is_revolute for j in chain.joints[i : i + 2])
            for s in () if near_slide else (0.0, 0.4, 1.0):
                p, J = figure.point_and_jacobian(q, bone, s)
                np.testing.assert_allclose(p, chain.point_on_link(q, i, s), rtol=0, atol=1e-12)
                np.testing.assert_allclose(J, chain.jacobian_at(q, i, s), rtol=0, atol=1e-12)


BVH = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Spine
\t{
\t\tOFFSET 0 1 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tJOINT LeftArm
\t\t{
\t\t\tOFFSET 0.5 0.5 0
\t\t\tCHANNELS 3 Zrotation Yrotation Xrotation
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET 0.8 0 0
\t\t\t}
\t\t}
\t\tJOINT RightArm
\t\t{
\t\t\tOFFSET -0.5 0.5 0
\t\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET -0.8 0 0
\t\t\t}
\t\t}
\t}
\tJOINT LeftLeg
\t{
\t\tOFFSET 0.2 -0.1 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -1 0
\t\t}
\t}
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 0.9 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
0.1 0.95 -0.05 12.5 -3.25 7 10 0 -4.5 30 15 -20 -33.3333 1.5 0.25 5 -2.5 1
0.2 1 -0.1 25 -6.5 14 20 0.1 -9 60 30 -40 -66.6667 3 0.5 10 -5 2
"""


@pytest.fixture
def bvh_file(tmp_path):
    path = tmp_path / "walk.bvh"
    path.write_text(BVH, encoding="utf-8")
    return path


def test_a_bvh_file_becomes_a_figure_with_its_motion_in_radians(bvh_file):
    figure, motion = Figure.from_bvh(bvh_file)
    assert figure.names == ["Hips", "Spine", "LeftArm", "LeftArm_end", "RightArm", "RightArm_end", "LeftLeg",
                            "LeftLeg_end"]
    assert figure.n == 18 and motion.shape == (3, 18)
    assert figure.path("LeftArm_end") == ["Hips", "Spine", "LeftArm", "LeftArm_end"]
    np.testing.assert_array_equal(motion[1, 3:6], np.deg2rad([12.5, -3.25, 7]))
    np.testing.assert_array_equal(motion[1, :3], [0.1, 0.95, -0.05])


def test_the_figures_joints_are_where_the_bvh_reader_puts_them(bvh_file):
    """Two independent forward kinematics (4x4 products in bvh.py, the figure's kernel) agree."""
    figure, motion = Figure.from_bvh(bvh_file)
    hierarchy, degrees = bvh.read_bvh(bvh_file)
    for q, frame in zip(motion, degrees, strict=True):
        expected = bvh.joint_positions(hierarchy, frame)
        got = np.array([figure.point(q, j.name) for j in hierarchy.joints])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
        ends = np.array([figure.point(q, j.name + "_end") for j in hierarchy.joints if j.end_site is not None])
        np.testing.assert_allclose(ends, bvh.end_site_positions(hierarchy, frame), rtol=0, atol=1e-12)


def test_a_bvh_file_written_back_is_the_same_file(bvh_file, tmp_path):
    figure, motion = Figure.from_bvh(bvh_file)
    first = tmp_path / "first.bvh"
    figure.to_bvh(first, motion)
    again, motion_again = Figure.from_bvh(first)
    np.testing.assert_array_equal(motion_again, motion)  # bit for bit
    assert again.names == figure.names and [b.offset for b in again.bones] == [b.offset for b in figure.bones]
    second = tmp_path / "second.bvh"
    again.to_bvh(second, motion_again)
    assert second.read_text() == first.read_text()
    hierarchy, degrees = bvh.read_bvh(first)  # every angle is written as the file had it
    np.testing.assert_array_equal(degrees, bvh.read_bvh(bvh_file)[1])
    assert hierarchy.frame_time == 0.0333333


def test_an_edited_frame_is_written_and_read_back(bvh_file, tmp_path):
    figure, motion = Figure.from_bvh(bvh_file)
    edited = motion.copy()
    edited[2, 9:12] += [0.3, -0.2, 0.1]  # an angle no short decimal gives: still read back within an ulp
    figure.to_bvh(tmp_path / "edited.bvh", edited)
    _, back = Figure.from_bvh(tmp_path / "edited.bvh")
    np.testing.assert_allclose(back, edited, rtol=2e-16, atol=0)


@pytest.mark.parametrize("bones, match", [
    ([], "at least the root"),
    ([Bone("a", None, (0, 0)), Bone("a", "a", (1, 0))], "used twice"),
    ([Bone("a", None, (0, 0)), Bone("b", "c", (1, 0))], "listed before it"),
    ([Bone("a", "b", (0, 0))], "the root"),
    ([Bone("a", None, (0, 0)), Bone("b", None, (1, 0))], "the root"),
    ([Bone("a", None, (0, 0, 0))], "2 components in a 2D figure"),
    ([Bone("a", None, (0, 0), (Joint.revolute(0, axis=(1, 0, 0)),))], "rotate about z"),
    ([Bone("a", None, (0, 0), (Joint.prismatic(axis=(0, 0, 1)),))], "slide in the plane"),
    (["a bone"], "must be a Bone"),
])
def test_a_malformed_figure_is_a_clear_error(bones, match):
    with pytest.raises((ValueError, TypeError), match=match):
        Figure(bones, dim=2)


def test_bad_bones_and_points_are_clear_errors():
    with pytest.raises(ValueError, match="length"):
        Bone("a", None, (0, 0), (Joint.revolute(1.0),))
    with pytest.raises(ValueError, match="offset"):
        Bone("a", None, (0, np.nan))
    figure = Figure.from_chain(course.planar_chain([1, 1]))
    with pytest.raises(ValueError, match="j0, j1, end"):
        figure.point([0, 0], "hand")
    with pytest.raises(ValueError, match=r"s must be a fraction"):
        figure.point([0, 0], "end", 1.5)
    with pytest.raises(ValueError, match="root"):
        figure.point([0, 0], "j0", 0.5)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        figure.point([0, 0, 0], "end")
    with pytest.raises(ValueError, match="3D figure"):
        figure.to_bvh("x.bvh", np.zeros((1, 2)))


def test_a_figure_bvh_cannot_hold_is_refused_before_anything_is_written(tmp_path):
    chain = course.Chain([Joint.revolute(1.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0))], dim=3)
    path = tmp_path / "chain.bvh"
    with pytest.raises(ValueError, match="0, 3 or 6"):  # one channel a joint
        Figure.from_chain(chain).to_bvh(path, np.zeros((1, 2)))
    tilted = Figure([Bone("a", None, (0, 0, 0), (Joint.revolute(0, axis=(0.6, 0, 0.8)),) * 3)])
    with pytest.raises(ValueError, match="no BVH channel"):
        tilted.to_bvh(path, np.zeros((1, 3)))
    with pytest.raises(ValueError, match=r"shape \(frames, 3\)"):
        tilted.to_bvh(path, np.zeros(3))
    assert not path.exists()
