"""Picking on real matplotlib figures (Agg): 2D axes and mplot3d axes, after limit and view changes."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from mpl_toolkits.mplot3d import proj3d  # noqa: E402

from course.kinematics.chain import Chain, Joint, planar_chain  # noqa: E402
from course.picking import (  # noqa: E402
    axes2d_camera,
    axes3d_camera,
    chain_scene,
    data_from_pixel,
    drag_in_screen_plane,
    hit_link,
    pick,
    pick_2d,
    pick_2d_on_axes,
    pixels_to_data,
    project,
    ray_from_axes3d,
    ray_through_pixel,
    unproject,
)


@pytest.fixture
def fig():
    f = plt.figure(figsize=(6, 4), dpi=100)
    yield f
    plt.close(f)


def _off_line(ray, p):
    v = np.asarray(p, float) - ray.origin
    d = ray.direction / np.linalg.norm(ray.direction)
    return np.linalg.norm(v - (v @ d) * d), v @ d


def _mpl_pixel_3d(ax, p):
    """Where matplotlib itself draws data point p: proj3d.proj_transform with the axes' matrix, then transData."""
    x, y, _ = proj3d.proj_transform(*p, ax.get_proj())
    return np.asarray(ax.transData.transform((x, y)))


# ------------------------------------------------------------------------------ 2D
def test_2d_pixel_to_data_and_ray_after_set_xlim(fig):
    ax = fig.add_subplot()
    rng = np.random.default_rng(0)
    for xlim, ylim in [((0, 10), (-1, 1)), ((-300, 5), (2, 2.5)), ((4, -4), (0, 1))]:  # also an inverted x axis
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        fig.canvas.draw()
        M, P, vp = axes2d_camera(ax)
        for _ in range(10):
            p = np.array([rng.uniform(*sorted(xlim)), rng.uniform(*ylim)])
            px = ax.transData.transform(p)
            np.testing.assert_allclose(data_from_pixel(ax, *px), p, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(project([*p, 0], M, P, vp)[:2], px, atol=1e-7)
            ray = ray_through_pixel(*px, M, P, vp)
            dist, _ = _off_line(ray, [*p, 0])
            assert dist < 1e-9 * (1 + np.abs(p).max())
            np.testing.assert_allclose(ray.direction, [0, 0, -1], atol=1e-12)  # looking along -z at the plane


def test_pixel_tolerance_in_data_units(fig):
    ax = fig.add_subplot()
    ax.set_xlim(0, 6)
    ax.set_ylim(0, 1)  # x: 6 units over the width, y: 1 unit over the height
    fig.canvas.draw()
    bb = ax.bbox
    per_px_x, per_px_y = 6 / bb.width, 1 / bb.height
    assert pixels_to_data(ax, 10) == pytest.approx(10 * max(per_px_x, per_px_y))


def test_pick_2d_on_axes_uses_screen_distance(fig):
    ax = fig.add_subplot()
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 1)  # very unequal scales
    fig.canvas.draw()
    chain = planar_chain([30, 30])
    q = [0.0, 0.0]
    P = chain.joint_positions(q) * [1, 0] + [0, 0.5]  # joints at y = 0.5
    joint_px = ax.transData.transform(P[1])
    assert pick_2d_on_axes(ax, P, *(joint_px + [3, 3]), tolerance_px=5) == 1
    assert pick_2d_on_axes(ax, P, *(joint_px + [0, 8]), tolerance_px=5) is None
    segs = np.stack([P[:-1], P[1:]], axis=1)
    mid_px = ax.transData.transform([45, 0.5])
    assert pick_2d_on_axes(ax, segs, *(mid_px + [0, 4]), tolerance_px=5) == 1
    assert pick_2d_on_axes(ax, segs, *(mid_px + [0, 6]), tolerance_px=5) is None
    # the same pick in data units, with a tolerance converted from pixels (the y scale dominates here)
    xy = data_from_pixel(ax, *(mid_px + [0, 4]))
    assert pick_2d(segs, xy, pixels_to_data(ax, 5)) == 1


def test_drag_on_2d_axes_moves_by_the_pixel_delta_in_data_units(fig):
    ax = fig.add_subplot()
    ax.set_xlim(-2, 2)
    ax.set_ylim(-1, 3)
    fig.canvas.draw()
    M, P, vp = axes2d_camera(ax)
    anchor = np.array([0.5, 1.0])
    from_px = ax.transData.transform(anchor)
    to_px = from_px + [40, -25]
    moved = drag_in_screen_plane(anchor, from_px, to_px, M, P, vp)
    np.testing.assert_allclose(moved, data_from_pixel(ax, *to_px), atol=1e-9)
    np.testing.assert_allclose(ax.transData.transform(moved), to_px, atol=1e-7)


# ------------------------------------------------------------------------------ 3D
@pytest.mark.parametrize("proj_type", ["persp", "ortho"])
@pytest.mark.parametrize(
    "view, limits",
    [
        ((30, -60, 0), ((-1, 1), (-1, 1), (-1, 1))),
        ((10, 35, 0), ((-5, 2), (0, 8), (-1, 0.5))),
        ((-40, 120, 25), ((0, 1), (-3, 3), (10, 12))),
        ((89, 0, 0), ((-2, 2), (-2, 2), (-2, 2))),
    ],
)
def test_3d_ray_under_the_pixel_passes_through_the_point(fig, proj_type, view, limits):
    ax = fig.add_subplot(projection="3d", proj_type=proj_type)
    ax.view_init(elev=view[0], azim=view[1], roll=view[2])
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    fig.canvas.draw()
    rng = np.random.default_rng(1)
    lo, hi = np.array(limits).T
    span = np.max(hi - lo)
    M, P, vp = axes3d_camera(ax)
    for _ in range(15):
        p = rng.uniform(lo, hi)
        px = _mpl_pixel_3d(ax, p)
        np.testing.assert_allclose(project(p, M, P, vp)[:2], px, atol=1e-6)
        ray = ray_from_axes3d(ax, *px)
        dist, along = _off_line(ray, p)
        assert dist < 1e-8 * span
        assert along > 0  # in front of the ray origin
        # depth grows away from the viewer: a point further along the ray has a larger zwin
        z_near = project(p, M, P, vp)[2]
        z_far = project(p + 0.1 * span * ray.direction, M, P, vp)[2]
        assert z_far > z_near


def test_3d_ray_points_away_from_the_camera(fig):
    ax = fig.add_subplot(projection="3d")
    for elev, azim, expect in [(90, -90, [0, 0, -1]), (-90, 0, [0, 0, 1]), (0, 0, [-1, 0, 0]), (0, 90, [0, -1, 0])]:
        ax.view_init(elev=elev, azim=azim)
        fig.canvas.draw()
        centre = _mpl_pixel_3d(ax, [0.5 * sum(ax.get_xlim()), 0.5 * sum(ax.get_ylim()), 0.5 * sum(ax.get_zlim())])
        ray = ray_from_axes3d(ax, *centre)
        assert ray.direction @ expect > 0.99


def test_3d_ray_follows_view_changes_and_equal_aspect(fig):
    ax = fig.add_subplot(projection="3d")
    p = np.array([0.3, -0.2, 0.6])
    for change in (lambda: ax.view_init(20, 10), lambda: ax.set_xlim(-3, 1), lambda: ax.set_aspect("equal"),
                   lambda: ax.set_box_aspect((2, 1, 0.5)), lambda: ax.set_proj_type("persp", focal_length=0.3)):
        change()
        fig.canvas.draw()
        ray = ray_from_axes3d(ax, *_mpl_pixel_3d(ax, p))
        assert _off_line(ray, p)[0] < 1e-8


def test_3d_pick_a_chain_link_under_the_mouse_and_drag_it(fig):
    ax = fig.add_subplot(projection="3d")
    chain = Chain([Joint.revolute(1.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0)),
                   Joint.revolute(0.7, axis=(0, 1, 0))], dim=3)
    q = np.array([0.5, -0.6, 0.8])
    ax.set_xlim(-2, 2)
    ax.set_ylim(-2, 2)
    ax.set_zlim(-2, 2)
    ax.view_init(25, -50)
    fig.canvas.draw()
    scene = chain_scene(chain, q, 0.05)
    for i in range(chain.n):
        p = chain.point_on_link(q, i, 0.5)
        hit = pick(scene, ray_from_axes3d(ax, *_mpl_pixel_3d(ax, p)))
        assert hit is not None and hit.path[-1] == i
        link, s = hit_link(hit)
        assert link == i and s == pytest.approx(0.5, abs=0.05)
    # drag the picked point 30 pixels right: it stays at its depth and under the mouse
    M, P, vp = axes3d_camera(ax)
    anchor = chain.point_on_link(q, 2, 0.5)
    px = _mpl_pixel_3d(ax, anchor)
    moved = drag_in_screen_plane(anchor, px, px + [30, 0], M, P, vp)
    np.testing.assert_allclose(_mpl_pixel_3d(ax, moved), px + [30, 0], atol=1e-6)
    assert project(moved, M, P, vp)[2] == pytest.approx(project(anchor, M, P, vp)[2], abs=1e-9)
    np.testing.assert_allclose(unproject(project(moved, M, P, vp), M, P, vp), moved, atol=1e-9)


def test_axes_helpers_reject_log_scales(fig):
    ax = fig.add_subplot()
    ax.set_xscale("log")
    fig.canvas.draw()
    with pytest.raises(ValueError, match="linear scales"):
        axes2d_camera(ax)
