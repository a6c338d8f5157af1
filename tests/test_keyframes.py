"""Chapter 12's playground without a browser: keyframes dragged with synthesised events, the frame slider,
the side-by-side replay, the static fallback, and the package's frame-by-frame solve it is built on."""

import importlib.util

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from course import (  # noqa: E402
    Chain,
    Joint,
    KeyframePlayground,
    follow_path,
    interpolate_keys,
    joint_jumps,
    planar_chain,
    solve,
    solve_many,
)
from course.interactive.widgets import HINT  # noqa: E402
from course.picking.camera import project  # noqa: E402

from .test_widgets import Wire, _png_pixels  # noqa: E402

LIVE = importlib.util.find_spec("anywidget") is not None and importlib.util.find_spec("ipywidgets") is not None
needs_widgets = pytest.mark.skipif(not LIVE, reason="the live playground needs anywidget (pip install -e '.[lab]')")

# chapter 12's arm and keyframes (its loop, without the repeated first key: closed=True goes back to it)
ARM = planar_chain([1.0, 0.8, 0.6])
KEYS = np.array([[1.9, 0.6], [1.3, -0.9], [0.7, 0.2], [1.2, 1.0]])
REST = np.zeros(3)
LINK_RGB = [0x1F, 0x5F, 0xA8]


def _css(pg, xy, panel=0):
    """World point -> the canvas pixel the browser reports for it (from the top-left), in panel 0 or 1."""
    win = project([*xy, 0.0], *pg.view.camera())
    return float(win[0]) + panel * pg.view.size[0], float(pg.view.size[1] - win[1])


def _window(pg, xy, panel=0):
    """World point -> window pixel (y from the bottom), as the controller's pixel methods take them."""
    x, y = _css(pg, xy, panel)
    return x, pg.view.size[1] - y


def _drag_px(ctl, start, end, moves=5):
    ctl.press_px(*start)
    for k in range(1, moves + 1):
        ctl.drag_px(start[0] + (end[0] - start[0]) * k / moves, start[1] + (end[1] - start[1]) * k / moves)
    ctl.release_px(*end)


def _arm_px(items, panel_width, panel=0):
    """The joints of the arm drawn in one panel, canvas pixels relative to that panel."""
    links = [np.reshape(it[3], (-1, 2)) for it in items if it[:2] == ["line", "link"]]
    assert len(links) == 2, [it[:2] for it in items]
    return links[panel] - [panel * panel_width, 0]


@pytest.fixture
def pg():
    p = KeyframePlayground(ARM, KEYS, closed=True, q0=REST, interactive=False)
    yield p
    p.close()


# -- the package's animation functions ------------------------------------------------------------------
def test_interpolate_keys_puts_key_k_at_frame_k_times_frames_per_key():
    t = interpolate_keys(KEYS, 12, closed=True)
    assert t.shape == (49, 2)
    np.testing.assert_array_equal(t[::12], np.vstack([KEYS, KEYS[:1]]))
    np.testing.assert_allclose(t[6], (KEYS[0] + KEYS[1]) / 2)
    assert interpolate_keys(KEYS, 3).shape == (10, 2)  # open: 3 segments


def test_follow_path_is_the_chapters_loop_and_solve_many():
    targets = interpolate_keys(KEYS, 6, closed=True)
    q, Q = REST, []
    for t in targets:  # chapter 12's follow(..., start="previous"), written out
        q = solve(ARM, t, q, record_history=False).q
        Q.append(q)
    np.testing.assert_array_equal(follow_path(ARM, targets, REST).q, Q)
    np.testing.assert_array_equal(follow_path(ARM, targets, REST, start="fixed").q, solve_many(ARM, targets, REST).q)
    starts = np.random.default_rng(3).uniform(-np.pi, np.pi, (len(targets), 3))
    np.testing.assert_array_equal(follow_path(ARM, targets, REST, start="random", seed=3).q,
                                  solve_many(ARM, targets, starts).q)
    assert follow_path(ARM, targets[:0], REST).q.shape == (0, 3)


def test_joint_jumps_wraps_angles_and_measures_degrees():
    Q = [[0.0, 0.0], [0.1, 0.0], [0.1 + 2 * np.pi, -0.5]]
    np.testing.assert_allclose(joint_jumps(Q), [np.degrees(0.1), np.degrees(0.5)])


def test_on_the_chapters_path_the_previous_pose_gives_the_smallest_jumps(pg):
    previous = pg.jumps().max()
    assert previous < 30  # continuous: a few degrees a frame
    assert pg.compare_jumps().max() > 90  # the rest pose every frame: a flip between branches
    pg.controller.set_compare("random")
    assert pg.compare_jumps().max() > 90 and (pg.compare_jumps() > 30).sum() > 10
    assert pg.jumps().max() == previous


# -- dragging a key ---------------------------------------------------------------------------------------
def test_dragging_a_key_moves_it_and_solves_from_the_previous_frame(pg):
    ctl = pg.controller
    new = np.array([1.5, -0.5])
    start, end = _window(pg, KEYS[1]), _window(pg, new)
    assert ctl.press_px(start[0] + 3, start[1] - 2) == 1  # within the pixel tolerance of key 1
    ctl.drag_px(end[0] + 3, end[1] - 2)
    ctl.release_px(end[0] + 3, end[1] - 2)
    np.testing.assert_allclose(pg.keys[1], new, atol=1e-9)  # the grabbed key keeps its offset to the mouse
    np.testing.assert_array_equal(np.delete(pg.keys, 1, axis=0), np.delete(KEYS, 1, axis=0))
    targets = interpolate_keys(pg.keys, 12, closed=True)
    np.testing.assert_array_equal(pg.targets, targets)
    np.testing.assert_array_equal(pg.poses, follow_path(ARM, targets, REST, start="previous").q)
    np.testing.assert_array_equal(pg.compare_poses, follow_path(ARM, targets, REST, start="fixed").q)
    np.testing.assert_allclose(ARM.end_point(pg.poses), targets, atol=1e-5)  # every frame reaches its target
    np.testing.assert_allclose(ARM.end_point(pg.poses[12]), new, atol=1e-5)  # frame 12 is key 1
    assert pg.readout_text().startswith("key 1 at (1.500, -0.500) | frame 0 of 48")
    assert "reached: previous 49/49, fixed 49/49" in pg.readout_text()


def test_each_motion_solves_and_a_key_can_be_grabbed_in_the_right_panel(pg):
    ctl = pg.controller
    before = pg.poses
    start = _window(pg, KEYS[2], panel=1)
    assert ctl.press_px(*start) == 2
    ctl.drag_px(*_window(pg, [0.6, 0.4], panel=1))  # during the drag, before any release
    np.testing.assert_allclose(pg.keys[2], [0.6, 0.4], atol=1e-9)
    np.testing.assert_allclose(ARM.end_point(pg.poses[24]), [0.6, 0.4], atol=1e-5)
    np.testing.assert_array_equal(pg.poses[:13], before[:13])  # frames before the first changed one keep their poses
    assert ctl.grab == 2 and any(it[:2] == ["ring", "key_grabbed"] for it in pg.items())
    ctl.release_px(*_window(pg, [0.6, 0.4], panel=1))
    assert ctl.grab is None and not any(it[:2] == ["ring", "key_grabbed"] for it in pg.items())


def test_a_drag_stays_in_the_panel_pressed_in_past_its_border(pg):
    ctl, w = pg.controller, pg.view.size[0]
    x, y = _window(pg, KEYS[0])  # key 0 is in the right half of the left panel
    assert ctl.press_px(x, y) == 0
    ctl.drag_px(w + 30.0, y)  # into the right panel's pixels: still the left panel's plane, beyond its edge
    right_edge = pg.view.extent()[1]
    assert pg.keys[0][0] > right_edge  # not wrapped back into the right panel's picture
    np.testing.assert_allclose(pg.keys[0], ctl.world_from_px(w + 30.0, y), atol=1e-9)
    ctl.release_px(w + 30.0, y)


def test_a_press_away_from_the_keys_grabs_nothing(pg):
    ctl = pg.controller
    assert ctl.press_px(*_window(pg, [-1.5, -1.5])) is None
    ctl.drag_px(*_window(pg, [1.0, 1.0]))
    ctl.release_px(*_window(pg, [1.0, 1.0]))
    np.testing.assert_array_equal(pg.keys, KEYS)
    assert ctl.last_key is None


def test_a_long_path_is_solved_on_release():
    pg = KeyframePlayground(ARM, KEYS, closed=True, frames_per_key=5, live_frames=10, interactive=False)
    ctl, before = pg.controller, pg.poses
    start, end = _window(pg, KEYS[3]), _window(pg, [1.0, 1.2])
    ctl.press_px(*start)
    ctl.drag_px(*end)
    assert ctl.stale and "release to solve" in pg.readout_text()
    np.testing.assert_array_equal(pg.poses, before)
    np.testing.assert_allclose(pg.keys[3], [1.0, 1.2], atol=1e-9)
    ctl.release_px(*end)
    assert not ctl.stale
    np.testing.assert_array_equal(pg.poses, follow_path(ARM, pg.targets, np.zeros(3)).q)
    pg.close()


def test_move_key_reset_and_compare_from_code(pg):
    pg.move_key(0, [1.8, 0.3])
    np.testing.assert_allclose(ARM.end_point(pg.poses[[0, 48]]), [[1.8, 0.3]] * 2, atol=1e-5)  # the loop closes
    pg.controller.set_compare("random")
    np.testing.assert_array_equal(pg.compare_poses, follow_path(ARM, pg.targets, REST, start="random", seed=0).q)
    pg.reset()
    np.testing.assert_array_equal(pg.keys, KEYS)
    np.testing.assert_array_equal(pg.poses, follow_path(ARM, interpolate_keys(KEYS, 12, closed=True), REST).q)


# -- the frame, as drawn -------------------------------------------------------------------------------------
def test_the_frame_chooses_the_pose_drawn_in_both_panels(pg):
    w = pg.view.size[0]
    for k in (0, 20, 37):
        pg.frame = k
        items = pg.items()
        for panel, Q in ((0, pg.poses), (1, pg.compare_poses)):
            want = [_css(pg, p) for p in ARM.joint_positions(Q[k])]
            np.testing.assert_allclose(_arm_px(items, w, panel), want, atol=0.051)
        assert pg.readout_text().startswith(f"frame {k} of 48")
    with pytest.raises(ValueError, match="frame"):
        pg.frame = 49


# -- bad input ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    ({"keys": [1.0, 2.0]}, "keys must have shape"),
    ({"keys": [[1.0, 2.0, 3.0]] * 2}, "keys must have shape"),
    ({"keys": [[1.0, 2.0]], "closed": False}, "keys must have at least 2 rows"),
    ({"keys": [[np.nan, 2.0], [1.0, 1.0]]}, "keys must be finite"),
    ({"frames_per_key": 0}, "frames_per_key must be an integer in 1"),
    ({"frames_per_key": 2.5}, "frames_per_key"),
    ({"frames_per_key": 1000}, "frames_per_key"),
    ({"method": "newton"}, "method must be one of"),
    ({"compare": "previous"}, "compare must be one of"),
    ({"compare": "rest"}, "compare must be one of"),
    ({"q0": [0.0, 0.0]}, "q0 must have shape"),
    ({"closed": "yes"}, "closed must be True or False"),
    ({"figsize": (0.1, 4)}, "figsize"),
])
def test_bad_input_is_a_value_error_naming_the_argument(kwargs, match):
    args = {"keys": KEYS, "closed": True, "interactive": False, **kwargs}
    with pytest.raises(ValueError, match=match):
        KeyframePlayground(ARM, **args)


def test_bad_input_of_the_animation_functions():
    with pytest.raises(ValueError, match="start must be one of"):
        follow_path(ARM, KEYS, REST, start="rest")
    with pytest.raises(ValueError, match="targets must have shape"):
        follow_path(ARM, [1.0, 2.0], REST)
    with pytest.raises(ValueError, match="2D chain"):
        KeyframePlayground(Chain([Joint.revolute(1.0, axis=(0, 1, 0))], dim=3), KEYS, interactive=False)
    with pytest.raises(TypeError, match="chain"):
        KeyframePlayground("arm", KEYS, interactive=False)


# -- without a front end, and live -------------------------------------------------------------------------
def test_static_fallback_shows_both_panels_and_the_hint(pg):
    assert pg.interactive is False and pg.canvas is None and pg.controls is None
    bundle = pg._repr_mimebundle_()
    assert set(bundle) == {"text/html", "image/png", "text/plain"} and bundle["text/plain"] == HINT
    rgba = _png_pixels(pg.png())
    w, h = pg.view.size
    assert rgba.shape[:2] == (h, 2 * w)
    pg.frame = 20
    rgba = _png_pixels(pg.png())
    for panel, Q in ((0, pg.poses), (1, pg.compare_poses)):
        x, y = _css(pg, ARM.point_on_link(Q[20], 1, 0.5), panel)
        patch = rgba[int(y) - 2:int(y) + 3, int(x) - 2:int(x) + 3, :3].reshape(-1, 3)
        assert np.any(np.all(np.abs(patch - LINK_RGB) < 40, axis=1)), panel  # each panel's arm, at its pose


@pytest.fixture
def live():
    p = KeyframePlayground(ARM, KEYS, closed=True, q0=REST, interactive=True)
    p.wire = Wire(p)
    yield p
    p.close()


@needs_widgets
def test_live_slider_redraws_the_canvas(live):
    slider = live._controls["frame"]
    assert (slider.min, slider.max, slider.value) == (0, 48, 0)
    before = live.canvas.snapshot["items"]
    slider.value = 20
    assert live.frame == 20
    items = live.canvas.snapshot["items"]
    assert items != before and items == live.items()
    np.testing.assert_allclose(_arm_px(items, live.view.size[0]), [_css(live, p) for p in ARM.joint_positions(
        live.poses[20])], atol=0.051)
    assert live.canvas.snapshot["readout"].startswith("frame 20 of 48")
    live.frame = 5  # from code: the slider follows
    assert slider.value == 5
    live._controls["compare"].value = "random"
    np.testing.assert_array_equal(live.compare_poses, follow_path(ARM, live.targets, REST, start="random").q)


@needs_widgets
def test_live_front_end_messages_drag_a_key(live):
    wire = live.wire
    assert live.canvas.width == 2 * live.view.size[0]
    new = np.array([1.4, -0.7])
    wire.pointer("down", _css(live, KEYS[1], panel=1))
    for k in range(1, 6):
        seq = wire.pointer("move", _css(live, KEYS[1] + (new - KEYS[1]) * k / 5, panel=1))
        frame = wire.last_frame()
        assert frame["ack"] == seq and frame["readout"].startswith("key 1 at")
    wire.pointer("up", _css(live, new, panel=1))
    np.testing.assert_allclose(live.keys[1], new, atol=1e-6)
    np.testing.assert_array_equal(live.poses, follow_path(ARM, live.targets, REST).q)
    assert live.canvas.snapshot["readout"].startswith("key 1 at (1.400, -0.700)")
