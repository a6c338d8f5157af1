"""course.camera and course.picking: GLU matrices, rays, primitives, hierarchical picking, dragging."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from course.chain import Chain, Joint, planar_chain
from course.picking import (
    Box,
    Capsule,
    Hit,
    Node,
    PickStats,
    Ray,
    Segment2D,
    Sphere,
    chain_scene,
    check_viewport,
    closest_on_segments,
    drag_in_screen_plane,
    eye_position,
    frustum,
    hit_link,
    intersect_box,
    intersect_capsule,
    intersect_segment_2d,
    intersect_sphere,
    look_at,
    ortho,
    perspective,
    pick,
    pick_2d,
    pick_brute_force,
    pick_descend,
    pick_matrix,
    project,
    ray_through_pixel,
    unproject,
    window_from_top_left,
)
from course.transforms import rot3, trans3

# ------------------------------------------------------------------ reference GLU formulas
# Written out from the GLU / OpenGL man pages, independently of course.camera.


def ref_perspective(fovy, aspect, zn, zf):
    f = np.cos(np.radians(fovy) / 2) / np.sin(np.radians(fovy) / 2)  # cotangent(fovy / 2)
    M = np.zeros((4, 4))
    M[0, 0] = f / aspect
    M[1, 1] = f
    M[2, 2] = (zf + zn) / (zn - zf)
    M[2, 3] = (2 * zf * zn) / (zn - zf)
    M[3, 2] = -1
    return M


def ref_frustum(lf, r, b, t, n, f):
    return np.array([[2 * n / (r - lf), 0, (r + lf) / (r - lf), 0],
                     [0, 2 * n / (t - b), (t + b) / (t - b), 0],
                     [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                     [0, 0, -1, 0]])


def ref_ortho(lf, r, b, t, n, f):
    return np.array([[2 / (r - lf), 0, 0, -(r + lf) / (r - lf)],
                     [0, 2 / (t - b), 0, -(t + b) / (t - b)],
                     [0, 0, -2 / (f - n), -(f + n) / (f - n)],
                     [0, 0, 0, 1]])


def ref_look_at(eye, center, up):
    F = np.subtract(center, eye)
    f = F / np.linalg.norm(F)
    upn = np.asarray(up) / np.linalg.norm(up)
    s = np.cross(f, upn)
    u = np.cross(s / np.linalg.norm(s), f)
    s = s / np.linalg.norm(s)
    M = np.array([[*s, 0], [*u, 0], [*(-f), 0], [0, 0, 0, 1]])
    T = np.eye(4)
    T[:3, 3] = -np.asarray(eye)  # glTranslated(-eye)
    return M @ T


def ref_pick_matrix(x, y, dx, dy, vp):
    T = np.eye(4)
    T[0, 3] = (vp[2] - 2 * (x - vp[0])) / dx
    T[1, 3] = (vp[3] - 2 * (y - vp[1])) / dy
    S = np.diag([vp[2] / dx, vp[3] / dy, 1.0, 1.0])
    return T @ S  # glTranslatef then glScalef


def ref_project(p, M, P, vp):
    v = P @ (M @ np.append(p, 1.0))
    v = v / v[3]
    return np.array([vp[0] + (1 + v[0]) * vp[2] / 2, vp[1] + (1 + v[1]) * vp[3] / 2, (1 + v[2]) / 2])


def random_camera(rng, kind=None):
    kind = kind or rng.choice(["persp", "ortho", "frustum"])
    eye = rng.uniform(-10, 10, 3)
    center = eye + rng.normal(size=3) * rng.uniform(0.5, 5)
    up = rng.normal(size=3)
    M = look_at(eye, center, up)
    near = rng.uniform(0.1, 2)
    far = near + rng.uniform(1, 50)
    if kind == "persp":
        P = perspective(rng.uniform(10, 120), rng.uniform(0.5, 2), near, far)
    elif kind == "ortho":
        w, h = rng.uniform(1, 10, 2)
        P = ortho(-w, w * rng.uniform(0.2, 1), -h, h, near, far)
    else:
        P = frustum(-near, near * rng.uniform(0.5, 1.5), -near, near, near, far)
    vp = (float(rng.integers(0, 50)), float(rng.integers(0, 50)), float(rng.integers(64, 1200)),
          float(rng.integers(64, 900)))
    return M, P, vp, near, far


# ------------------------------------------------------------------------- camera
@pytest.mark.parametrize("args", [(60, 4 / 3, 0.1, 100), (90, 1, 1, 3), (17.5, 0.5, 2, 2.5), (150, 2, 0.01, 1e4)])
def test_perspective_is_glu_perspective(args):
    np.testing.assert_allclose(perspective(*args), ref_perspective(*args), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("args", [(-1, 1, -1, 1, 1, 10), (-2, 0.5, -0.3, 1, 0.2, 7)])
def test_frustum_and_ortho_are_gl(args):
    np.testing.assert_allclose(frustum(*args), ref_frustum(*args), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(ortho(*args), ref_ortho(*args), rtol=1e-13, atol=1e-14)


def test_ortho_default_depth_is_glu_ortho2d():
    np.testing.assert_allclose(ortho(0, 4, 0, 2), ref_ortho(0, 4, 0, 2, -1, 1))


def test_look_at_is_glu_look_at():
    rng = np.random.default_rng(1)
    for _ in range(50):
        eye, center, up = rng.normal(size=(3, 3)) * 5
        np.testing.assert_allclose(look_at(eye, center, up), ref_look_at(eye, center, up), atol=1e-12)
        # the eye goes to the origin, the centre onto -z
        M = look_at(eye, center, up)
        np.testing.assert_allclose(M @ np.append(eye, 1), [0, 0, 0, 1], atol=1e-12)
        c = M @ np.append(center, 1)
        assert abs(c[0]) < 1e-10 and abs(c[1]) < 1e-10 and c[2] < 0
        assert np.allclose(eye_position(M), eye)


def test_pick_matrix_is_glu_pick_matrix_and_maps_the_box_onto_clip_space():
    vp = (10, 20, 640, 480)
    for x, y, dx, dy in [(100, 200, 5, 5), (10.5, 499, 3, 7), (649, 20, 20, 1)]:
        Pk = pick_matrix(x, y, dx, dy, vp)
        np.testing.assert_allclose(Pk, ref_pick_matrix(x, y, dx, dy, vp))
        # window corners of the pick box -> NDC corners
        for sx, sy in [(-1, -1), (1, 1), (-1, 1)]:
            ndc = np.array([(x + sx * dx / 2 - vp[0]) * 2 / vp[2] - 1, (y + sy * dy / 2 - vp[1]) * 2 / vp[3] - 1, 0.3, 1])
            np.testing.assert_allclose(Pk @ ndc, [sx, sy, 0.3, 1], atol=1e-12)


def test_project_is_glu_project_formula():
    rng = np.random.default_rng(2)
    for _ in range(30):
        M, P, vp, *_ = random_camera(rng)
        p = rng.normal(size=3) * 3
        if abs((P @ M @ np.append(p, 1))[3]) < 1e-6:
            continue
        np.testing.assert_allclose(project(p, M, P, vp), ref_project(p, M, P, vp), rtol=1e-10, atol=1e-8)


def test_round_trips_on_random_cameras():
    rng = np.random.default_rng(3)
    for _ in range(200):
        M, P, vp, near, far = random_camera(rng)
        win = np.column_stack([rng.uniform(vp[0], vp[0] + vp[2], 20), rng.uniform(vp[1], vp[1] + vp[3], 20),
                               rng.uniform(0, 1, 20)])
        obj = unproject(win, M, P, vp)
        np.testing.assert_allclose(project(obj, M, P, vp), win, rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(unproject(project(obj, M, P, vp), M, P, vp), obj, rtol=1e-7, atol=1e-7)
        # single points too
        np.testing.assert_allclose(project(unproject(win[0], M, P, vp), M, P, vp), win[0], rtol=1e-9, atol=1e-6)


def test_zwin_0_and_1_are_the_near_and_far_planes():
    rng = np.random.default_rng(4)
    for kind in ("persp", "ortho", "frustum"):
        for _ in range(30):
            M, P, vp, near, far = random_camera(rng, kind)
            xy = rng.uniform(vp[:2], np.add(vp[:2], vp[2:]))
            p0, p1 = unproject([[*xy, 0.0], [*xy, 1.0]], M, P, vp)
            z0, z1 = (M @ np.append(p0, 1))[2], (M @ np.append(p1, 1))[2]  # eye space looks down -z
            assert z0 == pytest.approx(-near, rel=1e-8)
            assert z1 == pytest.approx(-far, rel=1e-8)


def test_window_from_top_left():
    assert window_from_top_left(0, 0, 480).tolist() == [0.0, 480.0]
    assert window_from_top_left(12.5, 480, 480).tolist() == [12.5, 0.0]
    # applying it twice gives the input back
    assert window_from_top_left(*window_from_top_left(3, 7, 100), 100).tolist() == [3.0, 7.0]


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


# ---------------------------------------------------------------------- primitives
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


def test_primitive_methods_agree_with_functions():
    ray = Ray([0.3, -4, 0.2], [0, 1, 0.05])
    assert Sphere([0, 0, 0], 1).intersect(ray) == intersect_sphere(ray, [0, 0, 0], 1)
    assert Box([-1, -1, -1], [1, 1, 1]).intersect(ray) == intersect_box(ray, [-1, -1, -1], [1, 1, 1])
    assert Capsule([0, 0, 0], [0, 0, 1], 0.5).intersect(ray) == intersect_capsule(ray, [0, 0, 0], [0, 0, 1], 0.5)


# ----------------------------------------------------------------------- hierarchy
def _random_transform(rng, scale):
    T = trans3(*rng.uniform(-2, 2, 3)) @ rot3(rng.normal(size=3), rng.uniform(-np.pi, np.pi))
    if scale:
        T = T @ np.diag([*rng.uniform(0.5, 1.5, 3), 1.0])
    return T


def _random_primitive(rng):
    kind = rng.integers(4)
    if kind == 0:
        return Sphere(rng.uniform(-1, 1, 3), rng.uniform(0.05, 0.6))
    if kind == 1:
        lo = rng.uniform(-1, 1, 3)
        return Box(lo, lo + rng.uniform(0.05, 1, 3))
    if kind == 2:
        return Capsule(rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(0.05, 0.4))
    return Segment2D(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(0.05, 0.3))


def random_scene(seed, n_nodes, scale=False, empty_fraction=0.3):
    rng = np.random.default_rng(seed)
    parent = [-1] + [int(rng.integers(0, i)) for i in range(1, n_nodes)]
    children = [[] for _ in range(n_nodes)]
    built = [None] * n_nodes
    for i in range(n_nodes - 1, -1, -1):
        prims = [] if rng.random() < empty_fraction else [_random_primitive(rng) for _ in range(rng.integers(1, 3))]
        built[i] = Node(f"n{i}", _random_transform(rng, scale), prims, list(reversed(children[i])))
        if parent[i] >= 0:
            children[parent[i]].append(built[i])
    return built[0], rng


def _world_points(root):
    return np.array([W[:3, 3] for _, W, _ in root.walk()])


def _assert_same_hit(h1, h2, tol=1e-9):
    assert (h1 is None) == (h2 is None)
    if h1 is None:
        return
    assert h1.t == pytest.approx(h2.t, rel=tol, abs=tol)
    np.testing.assert_allclose(h1.point, h2.point, atol=1e-8)
    if h1.path != h2.path:  # only a tie may pick another object
        assert abs(h1.t - h2.t) <= 1e-9


@settings(deadline=None, max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), n_nodes=st.integers(1, 40), scale=st.booleans())
def test_hierarchical_pick_equals_brute_force(seed, n_nodes, scale):
    root, rng = random_scene(seed, n_nodes, scale)
    targets = _world_points(root)
    for k in range(8):
        if k % 4 == 3:  # some rays anywhere, most aimed at a node
            origin, direction = rng.normal(size=3) * 8, rng.normal(size=3)
        else:
            origin = rng.normal(size=3)
            origin = 10 * origin / np.linalg.norm(origin)
            direction = targets[rng.integers(len(targets))] + rng.normal(size=3) * 0.3 - origin
        ray = Ray(origin, direction)
        s_fast, s_brute, s_desc, s_desc_brute = PickStats(), PickStats(), PickStats(), PickStats()
        fast = pick(root, ray, stats=s_fast)
        brute = pick_brute_force(root, ray, stats=s_brute)
        desc = pick_descend(root, ray, stats=s_desc)
        desc_brute = pick_descend(root, ray, use_bounds=False, stats=s_desc_brute)
        _assert_same_hit(fast, brute, tol=0)
        if fast is not None:
            assert fast.path == brute.path
        _assert_same_hit(fast, desc)
        _assert_same_hit(fast, desc_brute)
        # the fast version makes (and counts) exactly the tests of the readable descent
        assert s_fast == s_desc
        assert s_brute.primitive_tests == s_desc_brute.primitive_tests == sum(len(n.primitives) for _, _, n in root.walk())
        assert s_brute.box_tests == 0
        assert s_fast.primitive_tests <= s_brute.primitive_tests
        if fast is not None:  # the hit point is on the reported primitive, in its node's coordinates
            prim = fast.node.primitives[fast.primitive]
            local_ray = ray.to_local(dict((p, W) for p, W, _ in root.walk())[fast.path])
            assert prim.intersect(local_ray) == pytest.approx(fast.t, rel=1e-9, abs=1e-9)


def test_bounding_boxes_save_primitive_tests():
    # a grid of 100 separate little arms: a ray hitting one arm tests few primitives
    arms = [Node(f"arm{i}", trans3(3 * (i % 10), 3 * (i // 10), 0),
                 [Capsule([0, 0, 0], [1, 0, 0], 0.2)],
                 [Node(f"hand{i}", trans3(1, 0, 0), [Sphere([0, 0, 0], 0.3), Box([0, 0, 0], [0.1, 0.1, 0.1])])])
            for i in range(100)]
    root = Node("world", None, [], arms)
    ray = Ray([3 * 4 + 0.5, 3 * 7, 10], [0, 0, -1])  # onto arm 74
    s_bounds, s_brute = PickStats(), {}
    hit = pick(root, ray, stats=s_bounds)
    brute = pick(root, ray, use_bounds=False, stats=s_brute)
    assert hit.path == brute.path == ("world", "arm74")
    assert hit.t == pytest.approx(10 - 0.2)
    assert s_brute == {"box_tests": 0, "primitive_tests": 300}
    assert s_bounds.primitive_tests <= 3 < 300
    assert s_bounds.box_tests < 110


def test_nearest_of_overlapping_objects_whatever_the_order():
    ray = Ray([0, 0, 10], [0, 0, -1])
    a = Node("a", None, [Sphere([0, 0, 0], 2)])  # front at z = 2
    b = Node("b", trans3(0, 0, 1), [Sphere([0, 0, 0], 1.5)])  # front at z = 2.5 (nearest)
    c = Node("c", None, [Box([-1, -1, -1], [1, 1, 1])], [Node("c1", trans3(0, 0, 0.5), [Capsule([0, 0, 0], [0, 0, 1.5], 0.5)])])
    # c1: capsule top at z = 0.5 + 1.5 + 0.5 = 2.5... put it slightly higher to be the nearest
    d = Node("d", trans3(0, 0, 0.6), [Capsule([0, 0, 0], [0, 0, 1.5], 0.5)])  # top at z = 2.6
    for order in ([a, b, c, d], [d, c, b, a], [b, d, a, c]):
        root = Node("root", None, [], order)
        hit = pick(root, ray)
        assert hit.path == ("root", "d")
        assert hit.t == pytest.approx(10 - 2.6)
        np.testing.assert_allclose(hit.point, [0, 0, 2.6], atol=1e-12)
        np.testing.assert_allclose(hit.local_point, [0, 0, 2.0], atol=1e-12)
    # nested: the nearest is a grandchild
    deep = Node("root", None, [Sphere([0, 0, 0], 1)], [Node("k", trans3(0, 0, 1), [], [Node("g", trans3(0, 0, 1), [Sphere([0, 0, 0], 0.5)])])])
    assert pick(deep, ray).path == ("root", "k", "g")
    assert pick(deep, ray).t == pytest.approx(7.5)


def test_a_miss_returns_none_and_tests_no_primitive():
    root, _ = random_scene(7, 30)
    stats = PickStats()
    far_away = Ray([1000, 1000, 1000], [1, 0, 0])
    assert pick(root, far_away, stats=stats) is None
    assert stats == PickStats(box_tests=1, primitive_tests=0)
    assert pick_brute_force(root, far_away) is None
    assert pick(Node("empty"), Ray([0, 0, 0], [1, 0, 0])) is None


def test_node_validation_and_2d_transforms():
    with pytest.raises(TypeError, match="primitives\\[0\\]"):
        Node("n", None, ["sphere"])
    with pytest.raises(TypeError, match="children\\[0\\]"):
        Node("n", None, [], [1])
    with pytest.raises(ValueError, match="last row"):
        Node("n", np.ones((4, 4)))
    with pytest.raises(ValueError, match="invertible"):
        Node("n", np.diag([1.0, 0.0, 1.0, 1.0]))
    T2 = np.array([[0, -1, 2], [1, 0, 0], [0, 0, 1.0]])  # 2D: rotate 90 degrees, then x += 2
    n = Node("n", T2, [Sphere([1, 0], 0.1)])
    hit = pick(Node("root", None, [], [n]), Ray([2, 1, 5], [0, 0, -1]))
    assert hit.path == ("root", "n") and hit.t == pytest.approx(4.9)


def test_deep_chains_need_no_recursion():
    chain = planar_chain(np.full(3000, 0.01))
    q = np.full(3000, 2 * np.pi / 3000)
    scene = chain_scene(chain, q, 0.002)
    P = chain.joint_positions(q)
    target = chain.point_on_link(q, 2000, 0.5)
    hit = pick(scene, Ray([*target, 1], [0, 0, -1]))
    assert hit.path[-1] == 2000 and len(hit.path) == 2002
    assert hit_link(hit) == (2000, pytest.approx(0.5, abs=1e-6))
    assert scene.bounds[0][0] == pytest.approx(P[:, 0].min() - 0.002, abs=1e-6)


# --------------------------------------------------------------------- chain scenes
def test_chain_scene_2d_hits_the_link_under_the_point():
    chain = planar_chain([1.0, 0.8, 0.5])
    q = np.array([0.3, -0.9, 1.2])
    scene = chain_scene(chain, q, 0.05)
    for i in range(3):
        for s in (0.2, 0.5, 0.9):
            p = chain.point_on_link(q, i, s)
            hit = pick(scene, Ray([*p, 3], [0, 0, -1]))
            assert hit.path == ("chain", *range(i + 1))
            link, frac = hit_link(hit)
            assert link == i and frac == pytest.approx(s, abs=1e-9)
            assert hit.t == pytest.approx(3 - 0.05)
    assert pick(scene, Ray([5, 5, 3], [0, 0, -1])) is None


def test_chain_scene_3d_and_nearest_link_where_links_overlap():
    joints = [Joint.revolute(1.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0)), Joint.revolute(1.0, axis=(0, 0, 1))]
    chain = Chain(joints, dim=3)
    q = np.array([0.4, -0.7, 0.9])
    scene = chain_scene(chain, q, 0.1)
    P = chain.joint_positions(q)
    for i in range(3):
        p = chain.point_on_link(q, i, 0.5)
        axis = P[i + 1] - P[i]
        side = np.cross(axis, [0.3, 0.2, 1.0])
        side /= np.linalg.norm(side)
        hit = pick(scene, Ray(p + 5 * side, -side))
        assert hit.path[-1] == i
        assert hit.t == pytest.approx(4.9, abs=1e-9)
        assert hit_link(hit) == (i, pytest.approx(0.5, abs=1e-9))
    # folded arm (joints about y): seen from above, the link on top is the one picked
    folded = Chain([Joint.revolute(1.0, axis=(0, 1, 0)), Joint.revolute(1.0, axis=(0, 1, 0))], dim=3)
    for q1, on_top in ((-(np.pi - 0.2), 1), (np.pi - 0.2, 0)):  # link 1 folds back above / below link 0
        scene_f = chain_scene(folded, [0.0, q1], 0.05)
        assert (folded.joint_positions([0.0, q1])[2][2] > 0) == (on_top == 1)
        hit = pick(scene_f, Ray([0.5, 0, 10], [0, 0, -1]))
        assert hit.path[-1] == on_top
        assert pick_brute_force(scene_f, Ray([0.5, 0, 10], [0, 0, -1])).path == hit.path


def test_chain_scene_rejects_negative_radius():
    with pytest.raises(ValueError, match="radius must be >= 0"):
        chain_scene(planar_chain([1]), [0], -0.1)


# ------------------------------------------------------------------------ 2D picking
def test_pick_2d_points_and_segments():
    P = np.array([[0, 0], [1, 0], [1, 1], [2, 1]], float)
    assert pick_2d(P, [1.02, 0.98], 0.05) == 2
    assert pick_2d(P, [0.5, 0.5], 0.05) is None
    assert pick_2d(P, [0.5, 0.0], 0.5) == 0  # tie: lowest index
    segs = np.stack([P[:-1], P[1:]], axis=1)
    assert pick_2d(segs, [0.5, 0.03], 0.05) == 0
    assert pick_2d(segs, [1.04, 0.5], 0.05) == 1
    assert pick_2d(segs, [1.5, 1.1], 0.05) is None
    assert pick_2d(np.zeros((0, 2)), [0, 0], 1) is None
    d, s = closest_on_segments(segs, [1.5, 1.5])
    np.testing.assert_allclose(d, [np.hypot(0.5, 1.5), np.sqrt(0.5), 0.5])
    np.testing.assert_allclose(s, [1.0, 1.0, 0.5])
    with pytest.raises(ValueError, match="points_or_segments must be points"):
        pick_2d(np.zeros((3, 3, 2)), [0, 0], 1)
    with pytest.raises(ValueError, match="tolerance must be >= 0"):
        pick_2d(P, [0, 0], -1)


# ------------------------------------------------------------------------ dragging
def test_drag_keeps_window_depth_and_follows_the_mouse():
    rng = np.random.default_rng(8)
    for kind in ("persp", "ortho", "frustum"):
        for _ in range(100):
            M, P, vp, near, far = random_camera(rng, kind)
            win = [rng.uniform(vp[0], vp[0] + vp[2]), rng.uniform(vp[1], vp[1] + vp[3]), rng.uniform(0.05, 0.95)]
            anchor = unproject(win, M, P, vp)
            from_px = project(anchor, M, P, vp)[:2]
            to_px = rng.uniform(vp[:2], np.add(vp[:2], vp[2:]))
            moved = drag_in_screen_plane(anchor, from_px, to_px, M, P, vp)
            w = project(moved, M, P, vp)
            assert abs(w[2] - win[2]) < 1e-9
            np.testing.assert_allclose(w[:2], to_px, atol=1e-6)
            # in eye space the motion is parallel to the screen: eye z unchanged
            ze = (M @ np.append(anchor, 1))[2], (M @ np.append(moved, 1))[2]
            assert ze[1] == pytest.approx(ze[0], rel=1e-7, abs=1e-9)


def test_drag_with_an_offset_grab_moves_by_the_pixel_delta():
    M, P, vp = look_at([0, 0, 10], [0, 0, 0], [0, 1, 0]), perspective(50, 1, 1, 100), (0, 0, 400, 400)
    anchor = np.array([0.5, -0.2, 1.0])
    w0 = project(anchor, M, P, vp)
    moved = drag_in_screen_plane(anchor, [100, 100], [130, 90], M, P, vp)  # grabbed 'near' the anchor
    np.testing.assert_allclose(project(moved, M, P, vp), w0 + [30, -10, 0], atol=1e-9)


def test_drag_in_orthographic_view_moves_by_pixels_in_world_units():
    P, M, vp = ortho(-2, 2, -1, 1), np.eye(4), (0, 0, 800, 400)  # 200 pixels per unit
    np.testing.assert_allclose(drag_in_screen_plane([0.3, 0.4], [10, 10], [110, -30], M, P, vp), [0.8, 0.2])
    np.testing.assert_allclose(drag_in_screen_plane([0.3, 0.4, 0.5], [0, 0], [200, 200], M, P, vp), [1.3, 1.4, 0.5])


# --------------------------------------------------------------------- bad input
def test_bad_input_messages():
    M, P = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), perspective(60, 1, 1, 10)
    for vp in [(0, 0, 0, 480), (0, 0, 640, 0), (0, 0, -1, 10)]:
        with pytest.raises(ValueError, match="viewport .* must have width > 0 and height > 0"):
            project([0, 0, 0], M, P, vp)
        with pytest.raises(ValueError, match="viewport"):
            unproject([0, 0, 0.5], M, P, vp)
        with pytest.raises(ValueError, match="viewport"):
            pick_matrix(1, 1, 5, 5, vp)
        with pytest.raises(ValueError, match="viewport"):
            ray_through_pixel(1, 1, M, P, vp)
    with pytest.raises(ValueError, match="viewport must have shape \\(4,\\)"):
        check_viewport((0, 0, 640))
    singular = np.diag([1.0, 1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="projection @ modelview is singular"):
        unproject([1, 1, 0.5], singular, P, (0, 0, 100, 100))
    with pytest.raises(ValueError, match="singular"):
        ray_through_pixel(1, 1, M, np.zeros((4, 4)), (0, 0, 100, 100))
    with pytest.raises(ValueError, match="direction must be a non-zero vector"):
        Ray([1, 2, 3], [0.0, 0.0, 0.0])
    for make in (lambda: Sphere([0, 0, 0], -1), lambda: Capsule([0, 0, 0], [1, 0, 0], -0.5),
                 lambda: intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], -1),
                 lambda: intersect_capsule(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], [1, 0, 0], -2)):
        with pytest.raises(ValueError, match="radius must be >= 0"):
            make()
    with pytest.raises(ValueError, match="dx must be > 0"):
        pick_matrix(1, 1, 0, 5, (0, 0, 100, 100))
    with pytest.raises(ValueError, match="far must be > near"):
        perspective(60, 1, 10, 1)
    with pytest.raises(ValueError, match="fovy_deg must be an angle in degrees"):
        perspective(np.pi / 3 * 0, 1, 1, 10)
    with pytest.raises(ValueError, match="up must not be zero or parallel"):
        look_at([0, 0, 5], [0, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="lo must be <= hi"):
        Box([1, 0, 0], [0, 1, 1])
    with pytest.raises(TypeError, match="ray must be a Ray"):
        intersect_sphere(([0, 0, 0], [1, 0, 0]), [0, 0, 0], 1)
    with pytest.raises(TypeError, match="stats must be"):
        pick(Node("n", None, [Sphere([0, 0, 0], 1)]), Ray([0, 0, 5], [0, 0, -1]), stats=[])
    with pytest.raises(ValueError, match="anchor_world must have shape"):
        drag_in_screen_plane([1, 2, 3, 4], [0, 0], [1, 1], M, P, (0, 0, 100, 100))


def test_hit_link_needs_a_chain_hit():
    hit = pick(Node("n", None, [Sphere([0, 0, 0], 1)]), Ray([0, 0, 5], [0, 0, -1]))
    assert isinstance(hit, Hit)
    with pytest.raises(ValueError, match="chain_scene"):
        hit_link(hit)


def test_contract_names_are_re_exported_from_course():
    import course
    import course.picking as picking

    for name in ("perspective", "ortho", "look_at", "project", "unproject", "pick_matrix", "Ray", "ray_through_pixel",
                 "intersect_sphere", "intersect_box", "intersect_capsule", "Node", "pick", "Hit", "select", "HitRecord",
                 "chain_scene", "pick_2d", "drag_in_screen_plane"):
        assert getattr(course, name) is getattr(picking, name), name
        assert name in picking.__all__
    assert all(hasattr(picking, name) for name in picking.__all__)
