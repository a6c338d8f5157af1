"""course.picking.dragging: moving a point parallel to the screen, so that it stays under the mouse."""

import numpy as np
import pytest

from course.picking.camera import look_at, ortho, perspective, project, unproject
from course.picking.dragging import drag_in_screen_plane

from .picking_cameras import random_camera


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


def test_bad_input_messages():
    M, P = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), perspective(60, 1, 1, 10)
    with pytest.raises(ValueError, match="anchor_world must have shape"):
        drag_in_screen_plane([1, 2, 3, 4], [0, 0], [1, 1], M, P, (0, 0, 100, 100))
    with pytest.raises(ValueError, match=r"to_px must have shape \(2,\)"):
        drag_in_screen_plane([1, 2, 3], [0, 0], [1, 1, 1], M, P, (0, 0, 100, 100))
    with pytest.raises(ValueError, match=r"project\(obj=\[1e\+308, 0.0, 0.0\], ...\) overflows float64"):
        drag_in_screen_plane([1e308, 0, 0], [0, 0], [1, 1], M, P, (0, 0, 100, 100))
    with pytest.raises(ValueError, match=r"to_px must be finite"):
        drag_in_screen_plane([0, 0, 0], [0, 0], [np.inf, 1], M, P, (0, 0, 100, 100))
