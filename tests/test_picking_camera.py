"""course.picking.camera: the GLU matrices against their man-page formulas, round trips, and inputs too large for float64."""

import subprocess
import sys

import numpy as np
import pytest

from course.picking.camera import (
    check_viewport,
    eye_position,
    frustum,
    look_at,
    ortho,
    perspective,
    pick_matrix,
    project,
    unproject,
    window_from_top_left,
)

from .picking_cameras import random_camera

# ------------------------------------------------------------------ reference GLU formulas
# Written out from the GLU / OpenGL man pages, independently of course.picking.camera.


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
    with pytest.raises(ValueError, match="viewport must have shape \\(4,\\)"):
        check_viewport((0, 0, 640))
    singular = np.diag([1.0, 1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="projection @ modelview is singular"):
        unproject([1, 1, 0.5], singular, P, (0, 0, 100, 100))
    with pytest.raises(ValueError, match="dx must be > 0"):
        pick_matrix(1, 1, 0, 5, (0, 0, 100, 100))
    with pytest.raises(ValueError, match="far must be > near"):
        perspective(60, 1, 10, 1)
    with pytest.raises(ValueError, match="fovy_deg must be an angle in degrees"):
        perspective(np.pi / 3 * 0, 1, 1, 10)
    with pytest.raises(ValueError, match="up must not be zero or parallel"):
        look_at([0, 0, 5], [0, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="up must not be zero or parallel"):
        look_at([0, 0, 5], [0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="center must differ from eye"):
        look_at([1, 2, 3], [1, 2, 3], [0, 0, 1])
    with pytest.raises(ValueError, match="modelview must be invertible"):
        eye_position(np.zeros((4, 4)))


# ------------------------------------------------------ huge and tiny finite inputs
def test_huge_near_and_far_give_an_honest_perspective():
    # 2 * far * near overflows float64; the depth row is computed without forming it
    P = perspective(60, 1, 1e307, 1e308)
    assert np.all(np.isfinite(P))
    np.testing.assert_allclose(P[2, 2:], [-(1e308 + 1e307) / 9e307, -2e307 * (1e308 / 9e307)], rtol=1e-14)
    M = look_at([0, 0, 0], [0, 0, -1], [0, 1, 0])
    for z in (1e307, 5e307, 1e308):  # on the near plane, between, on the far plane
        assert project([0, 0, -z], M, P, (0, 0, 100, 100))[2] == pytest.approx((1e308 / 9e307) * (1 - 1e307 / z),
                                                                             abs=1e-12)


@pytest.mark.parametrize("call, match", [
    (lambda: perspective(60, 1e-309, 1, 10), r"perspective\(fovy_deg=60.0, aspect=1e-309, near=1.0, far=10.0\) "
                                               r"overflows float64"),
    (lambda: ortho(0, 1e-308, 0, 1), r"ortho\(left=0.0, right=1e-308, bottom=0.0, top=1.0, near=-1.0, far=1.0\) "
                                       r"overflows float64"),
    (lambda: frustum(-1e-300, 1e-300, -1, 1, 1e10, 1e20), r"frustum\(left=-1e-300, .*\) overflows float64"),
    (lambda: frustum(-1e300, 1e300, -1, 1, 1e-300, 1), r"frustum\(left=-1e\+300, .*\) is too large for float64"),
    (lambda: pick_matrix(5, 5, 1e-308, 1e-308, (0, 0, 100, 100)), r"pick_matrix\(x=5.0, y=5.0, dx=1e-308, .*\) "
                                                                  r"overflows float64"),
    (lambda: pick_matrix(1e308, 5, 1, 1, (-1e308, 0, 100, 100)), r"pick_matrix\(x=1e\+308, .*overflows float64"),
    (lambda: window_from_top_left(0, -1e308, 1e308), r"window_from_top_left\(x=0.0, y=-1e\+308, window_height=1e\+308\)"
                                                     r" overflows float64"),
    (lambda: look_at([1.5e308] * 3, [0, 0, 0], [0, 0, 1]), r"look_at\(eye=\[1.5e\+308, 1.5e\+308, 1.5e\+308\], "
                                                         r"...\) overflows float64"),
    (lambda: project([1e308, 1e308, -1], np.eye(4), perspective(60, 1, 1, 10), (0, 0, 100, 100)),
     r"project\(obj=\[1e\+308, 1e\+308, -1.0\], ...\) overflows float64"),
    (lambda: unproject([1e308, 0, 0.5], np.eye(4), ortho(-1e300, 1e300, -1, 1), (0, 0, 100, 100)),
     r"unproject\(win=\[1e\+308, 0.0, 0.5\], ...\) overflows float64"),
])
def test_results_too_large_for_float64_are_a_clear_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_huge_inputs_that_fit_give_exact_results():
    # huge but representable: the extent and the centre are computed without overflowing
    np.testing.assert_allclose(ortho(-1e308, 1e308, -1, 1)[0], [1e-308, 0, 0, 0], rtol=1e-12)
    np.testing.assert_allclose(ortho(1e308, 1.6e308, -1, 1)[0], [1 / 3e307, 0, 0, -1.3e308 / 3e307], rtol=1e-12)
    M = look_at([1e300, 2e300, 3e300], [0, 0, 0], [0, 0, 1])
    np.testing.assert_allclose(eye_position(M), [1e300, 2e300, 3e300], rtol=1e-12)
    np.testing.assert_allclose(look_at([0, 0, 5], [0, 0, 0], [0, 1e300, 0]), look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]))
    # a homogeneous scale of the matrices changes nothing, even when it would overflow their product
    P, vp = perspective(60, 1, 1, 10), (0, 0, 100, 100)
    M = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
    for s in (2.0**-1000, 2.0**1000):  # powers of two: exactly the same numbers, bit for bit
        np.testing.assert_array_equal(project([0.3, 0.2, 0], s * M, s * P, vp), project([0.3, 0.2, 0], M, P, vp))
    np.testing.assert_allclose(unproject([60, 40, 0.5], 1e300 * M, 1e300 * P, vp), unproject([60, 40, 0.5], M, P, vp),
                               rtol=1e-12)


def test_camera_does_not_import_matplotlib():
    code = "import sys, course.picking.camera; print('matplotlib' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout == "False\n"


def test_unproject_when_the_axes_have_very_different_units():
    # a 2D plot of x in [0, 1e14] against y in [0, 1]: badly scaled, but not singular
    P, M, vp = ortho(0, 1e14, 0, 1), np.eye(4), (0, 0, 800, 600)
    win = project([[2.5e13, 0.75, 0.0], [1e14, 0.0, 0.5]], M, P, vp)
    np.testing.assert_allclose(win, [[200, 450, 0.5], [800, 0, 0.25]], rtol=1e-12)
    np.testing.assert_allclose(unproject(win, M, P, vp), [[2.5e13, 0.75, 0.0], [1e14, 0.0, 0.5]], rtol=1e-12, atol=1e-12)
