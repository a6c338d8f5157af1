"""course.picking.rays: the ray under a pixel, and its first point on a sphere, a box, a capsule or a planar segment."""

import numpy as np
import pytest

from course.maths.geometry import MAX_COORDINATE
from course.maths.transforms import rot3, trans3
from course.picking.camera import eye_position, look_at, ortho, perspective, project, unproject
from course.picking.rays import (
    Ray,
    intersect_box,
    intersect_capsule,
    intersect_segment_2d,
    intersect_sphere,
    ray_through_pixel,
)

from .picking_cameras import random_camera


# ---------------------------------------------------------------------------- rays
def _distance_to_line(ray, p):
    v = np.asarray(p) - ray.origin
    d = ray.direction / np.linalg.norm(ray.direction)
    return np.linalg.norm(v - (v @ d) * d), v @ d


@pytest.mark.parametrize("kind", ["persp", "ortho", "frustum"])
def test_ray_through_projected_pixel_passes_through_the_point(kind):
    rng = np.random.default_rng(5)
    for _ in range(100):
        M, P, vp, near, far = random_camera(rng, kind)
        win = [rng.uniform(vp[0], vp[0] + vp[2]), rng.uniform(vp[1], vp[1] + vp[3]), rng.uniform(0.05, 0.95)]
        p = unproject(win, M, P, vp)  # a point inside the view volume
        px = project(p, M, P, vp)
        ray = ray_through_pixel(px[0], px[1], M, P, vp)
        dist, along = _distance_to_line(ray, p)
        assert dist < 1e-8 * (1 + far)
        assert along > 0  # the point is in front of the near-plane origin
        assert np.linalg.norm(ray.direction) == pytest.approx(1.0)
        if kind != "ortho":  # the lecture's line eye -> pixel: the eye is on it, behind the origin
            d_eye, along_eye = _distance_to_line(ray, eye_position(M))
            assert d_eye < 1e-8 * (1 + far) and along_eye < 0


def test_ray_is_validated_and_maps_to_local_frames_with_the_same_t():
    with pytest.raises(ValueError, match="direction must be a non-zero vector"):
        Ray([0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="origin must have shape"):
        Ray([0, 0], [0, 0, 1])
    ray = Ray([1, 2, 3], [0.5, -1, 2])
    T = trans3(1, -2, 0.5) @ rot3([1, 2, 3], 0.7) @ np.diag([2.0, 0.5, 1.5, 1.0])
    local = ray.to_local(T)
    for t in (0.0, 0.3, 2.0):
        p_world = ray.at(t)
        np.testing.assert_allclose((T @ np.append(local.at(t), 1))[:3], p_world, atol=1e-12)
    with pytest.raises(AttributeError):
        ray.origin = np.zeros(3)



# ------------------------------------------------------------------ intersections
def test_sphere_intersections():
    assert intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], 1) == pytest.approx(4.0)
    assert intersect_sphere(Ray([0, 0, 5], [0, 0, -2]), [0, 0, 0], 1) == pytest.approx(2.0)  # t in |d| units
    assert intersect_sphere(Ray([0, 0, 0.5], [1, 0, 0]), [0, 0, 0], 1) == 0.0  # starts inside
    assert intersect_sphere(Ray([0, 0, 5], [0, 0, 1]), [0, 0, 0], 1) is None  # behind
    assert intersect_sphere(Ray([0, 1.01, 5], [0, 0, -1]), [0, 0, 0], 1) is None
    # tangent-ish grazing still hits at the expected depth
    assert intersect_sphere(Ray([0.6, 0, 5], [0, 0, -1]), [0, 0, 0], 1) == pytest.approx(5 - 0.8)


def test_box_slab_intersections():
    lo, hi = [0, 0, 0], [1, 2, 3]
    assert intersect_box(Ray([-1, 1, 1], [1, 0, 0]), lo, hi) == pytest.approx(1.0)
    assert intersect_box(Ray([-1, -1, -1], [1, 1, 1]), lo, hi) == pytest.approx(1.0)
    assert intersect_box(Ray([-1, 2.5, 1], [1, 0, 0]), lo, hi) is None  # parallel slab, outside
    assert intersect_box(Ray([0.5, 1, 1], [0, 0, 1]), lo, hi) == 0.0
    assert intersect_box(Ray([2, 1, 1], [1, 0, 0]), lo, hi) is None
    assert intersect_box(Ray([0.5, 1, 10], [0, 0, -1]), lo, hi) == pytest.approx(7.0)


def test_capsule_intersections():
    a, b, r = [0, 0, 0], [2, 0, 0], 0.5
    assert intersect_capsule(Ray([1, 0, 5], [0, 0, -1]), a, b, r) == pytest.approx(4.5)  # side
    assert intersect_capsule(Ray([-3, 0, 0], [1, 0, 0]), a, b, r) == pytest.approx(2.5)  # along the axis: cap
    assert intersect_capsule(Ray([2.3, 0, 5], [0, 0, -1]), a, b, r) == pytest.approx(5 - 0.4)  # rounded end
    assert intersect_capsule(Ray([2.6, 0, 5], [0, 0, -1]), a, b, r) is None
    assert intersect_capsule(Ray([1, 0.2, 0], [0, 1, 0]), a, b, r) == 0.0  # inside
    assert intersect_capsule(Ray([1, 0, 5], [0, 0, -1]), a, a, r) is None  # degenerate = sphere at a
    assert intersect_capsule(Ray([0, 0, 5], [0, 0, -1]), a, a, r) == pytest.approx(4.5)
    # oblique link: brute-force sampling of the distance to the segment agrees
    rng = np.random.default_rng(6)
    for _ in range(200):
        A, B = rng.normal(size=(2, 3))
        R = rng.uniform(0.1, 1)
        ray = Ray(rng.normal(size=3) * 4, rng.normal(size=3))
        t = intersect_capsule(ray, A, B, R)
        ts = np.linspace(0, 15, 30001)
        pts = ray.origin + ts[:, None] * ray.direction
        ab = B - A
        s = np.clip((pts - A) @ ab / (ab @ ab), 0, 1)
        dist = np.linalg.norm(pts - (A + s[:, None] * ab), axis=1)
        inside = np.flatnonzero(dist <= R)
        if inside.size == 0:
            assert t is None or t > 15 - 1e-3
        else:
            assert t is not None and abs(t - ts[inside[0]]) <= 1e-3


def test_segment_2d_with_tolerance():
    assert intersect_segment_2d(Ray([1, 0.05, 2], [0, 0, -1]), [0, 0], [2, 0], 0.1) == pytest.approx(2.0)
    assert intersect_segment_2d(Ray([1, 0.2, 2], [0, 0, -1]), [0, 0], [2, 0], 0.1) is None
    assert intersect_segment_2d(Ray([2.05, 0, 1], [0, 0, -1]), [0, 0], [2, 0], 0.1) == pytest.approx(1.0)
    assert intersect_segment_2d(Ray([1, 0, 1], [1, 0, 0]), [0, 0], [2, 0], 0.1) is None  # parallel to the plane


# --------------------------------------------------------------------- bad input
def test_bad_input_messages():
    M, P = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), perspective(60, 1, 1, 10)
    for vp in [(0, 0, 0, 480), (0, 0, 640, 0), (0, 0, -1, 10)]:
        with pytest.raises(ValueError, match="viewport .* must have width > 0 and height > 0"):
            ray_through_pixel(1, 1, M, P, vp)
    with pytest.raises(ValueError, match="singular"):
        ray_through_pixel(1, 1, M, np.zeros((4, 4)), (0, 0, 100, 100))
    with pytest.raises(ValueError, match="direction must be a non-zero vector"):
        Ray([1, 2, 3], [0.0, 0.0, 0.0])
    for make in (lambda: intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], -1),
                 lambda: intersect_capsule(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], [1, 0, 0], -2)):
        with pytest.raises(ValueError, match="radius must be >= 0"):
            make()
    with pytest.raises(ValueError, match="lo must be <= hi"):
        intersect_box(Ray([0, 0, 5], [0, 0, -1]), [1, 0, 0], [0, 1, 1])
    with pytest.raises(TypeError, match="ray must be a Ray"):
        intersect_sphere(([0, 0, 0], [1, 0, 0]), [0, 0, 0], 1)


# ------------------------------------------------------ huge and tiny finite inputs
BOUND = "must have entries of magnitude <= 1e\\+150 \\(larger ones overflow squared distances\\)"


@pytest.mark.parametrize("call, match", [
    (lambda: Ray([0, 0, 1e154], [0, 0, -1]), "origin " + BOUND),
    (lambda: Ray([0, 0, 5], [0, 0, -1e200]), "direction " + BOUND),
    (lambda: Ray([0, 0, 5], [0, 0, -1e-200]),
     r"direction must have a component of magnitude >= 1e-150 \(its squared length must not underflow\)"),
    (lambda: intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [1e200, 0, 0], 1), "center " + BOUND),
    (lambda: intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], 1e300),
     r"radius must be <= 1e\+150 \(larger ones overflow squared distances\), got 1e\+300"),
    (lambda: intersect_box(Ray([0, 0, 5], [0, 0, -1]), [-1e308] * 3, [1e308] * 3), "lo " + BOUND),
    (lambda: intersect_capsule(Ray([0, 0, 5], [0, 0, -1]), [-1e154, 0, 0], [1, 0, 0], 1), "a " + BOUND),
    (lambda: intersect_segment_2d(Ray([0, 0, 5], [0, 0, -1]), [0, 0], [1e300, 0], 1), "b " + BOUND),
    (lambda: intersect_segment_2d(Ray([0, 0, 5], [0, 0, -1]), [0, 0], [1, 0], 1e200), r"tolerance must be <= 1e\+150"),
    (lambda: ray_through_pixel(1e300, 50, look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), perspective(60, 1, 1, 10),
                               (0, 0, 100, 100)), r"x must be a pixel coordinate of magnitude <= 1e\+09, got 1e\+300"),
])
def test_coordinates_beyond_the_bound_are_a_clear_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_coordinates_up_to_the_bound_give_exact_hits():
    big = MAX_COORDINATE  # squared distances of 1e300 still fit in a float
    assert intersect_sphere(Ray([0, 0, big], [0, 0, -1]), [0, 0, 0], 1) == pytest.approx(big)
    assert intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], big) == 0.0  # inside a huge ball
    assert intersect_sphere(Ray([0, 0, 5], [0, 0, -2]), [0, 0, 0], 1) == pytest.approx(2.0)
    assert intersect_capsule(Ray([0, 0, big], [0, 0, -1]), [-big, 0, 0], [big, 0, 0], 1) == pytest.approx(big)
    assert intersect_capsule(Ray([3, 0, 5], [0, 0, -1e-150]), [0, 0, 0], [big, 0, 0], 0.5) == pytest.approx(4.5e150)
    assert intersect_capsule(Ray([big / 2, 0, 5], [0, 0, -big]), [0, 0, 0], [big, 0, 0], 0.5) == pytest.approx(4.5 / big)
    assert intersect_box(Ray([-big, 0.5, 0.5], [1, 0, 0]), [0, 0, 0], [1, 1, 1]) == pytest.approx(big)
    assert intersect_segment_2d(Ray([big, 0, 1], [0, 0, -1]), [-big, 0], [big, 0], 0.1) == pytest.approx(1.0)


def test_a_ray_through_a_camera_with_a_huge_depth_range():
    M, P = look_at([0, 0, 0], [0, 0, -1], [0, 1, 0]), ortho(-1, 1, -1, 1, 0, 1e300)  # the far plane 1e300 away
    r = ray_through_pixel(75, 50, M, P, (0, 0, 100, 100))
    assert r.direction.tolist() == [0.0, 0.0, -1.0]
    np.testing.assert_allclose(r.origin, [0.5, 0, 0], atol=1e-12)
    assert intersect_sphere(r, [0.5, 0, -1e150], 1) == pytest.approx(1e150)
