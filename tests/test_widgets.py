"""The playgrounds without a browser: views, display lists, the static figure, the canvas widget's messages.

Front-end messages are fed the way the kernel delivers them: a comm message (ipywidgets'
``{"method": "custom", "content": ...}``) handed to the widget's comm with ``comm.handle_msg``;
what the kernel sends is caught at ``comm.publish_msg``. No private API of ipywidgets is used.
"""

import gc
import importlib.util
import io
import json
import logging
import re
import weakref
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from course import Chain, Joint, planar_chain  # noqa: E402
from course.interactive import display as D  # noqa: E402
from course.interactive.views import OrbitView, PlaneView  # noqa: E402
from course.interactive.widgets import HINT, Playground, Playground3D, has_interactive_front_end  # noqa: E402
from course.kinematics.solvers import METHODS  # noqa: E402
from course.picking.camera import project, window_from_top_left  # noqa: E402

TOL = 1e-4
LIVE = importlib.util.find_spec("anywidget") is not None and importlib.util.find_spec("ipywidgets") is not None
needs_widgets = pytest.mark.skipif(not LIVE, reason="the live playground needs anywidget (pip install -e '.[lab]')")


@pytest.fixture
def arm():
    return planar_chain([1.0, 0.8, 0.5], limits=[(-2.5, 2.5)] * 3)


def _arm3d(limits=None):
    return Chain([Joint.revolute(0.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0), limits=limits),
                  Joint.revolute(0.8, axis=(0, 1, 0), limits=limits), Joint.revolute(0.5, axis=(0, 0, 1))], dim=3)


def _css(pg, world):
    """World point -> the canvas pixel (from the top-left) the browser reports for it."""
    win = project(np.append(world, 0.0) if len(world) == 2 else world, *pg.view.camera())
    return float(win[0]), float(pg.view.size[1] - win[1])


class Wire:
    """The comm of a live playground's canvas: send it what the front end sends, read what the kernel sent."""

    def __init__(self, pg):
        self.pg, self.sent, self.seq = pg, [], 0
        pg.canvas.comm.publish_msg = lambda msg_type, data=None, metadata=None, buffers=None, **k: \
            self.sent.append((msg_type, data))

    def send(self, content):
        self.pg.canvas.comm.handle_msg({"content": {"data": {"method": "custom", "content": content}}, "buffers": []})

    def pointer(self, event, xy, **extra):
        self.seq += 1
        self.send({"type": "pointer", "event": event, "x": xy[0], "y": xy[1], "button": 0, "seq": self.seq, **extra})
        return self.seq

    def frames(self):
        return [d["content"] for kind, d in self.sent if kind == "comm_msg" and d.get("method") == "custom"]

    def last_frame(self):
        return self.frames()[-1]


@pytest.fixture
def live(arm):
    pg = Playground(arm, q0=[0.4, 0.5, 0.3], interactive=True)
    pg.wire = Wire(pg)
    yield pg
    pg.close()


# -- views -----------------------------------------------------------------------------------------------
def test_plane_view_keeps_pixels_square_and_the_reach_in_view():
    arm = planar_chain([1.0, 1.0])
    view = PlaneView.around(arm, size=(600, 300))
    M, P, vp = view.camera()
    left, right, bottom, top = view.extent()
    assert (right - left) / 600 == pytest.approx((top - bottom) / 300)
    assert top - bottom == pytest.approx(2 * 2.0 * 1.15)  # the reach plus the margin fits the short side
    np.testing.assert_allclose(project([0, 0, 0], M, P, vp)[:2], [300, 150])
    with pytest.raises(ValueError, match="size"):
        PlaneView([0, 0], 1.0, size=(10, 300))


def test_orbit_view_keeps_the_ball_in_view_and_turns_like_mplot3d():
    view = OrbitView([0.0, 0.0, 0.0], 1.0, size=(400, 300), azimuth_deg=30, elevation_deg=20)
    M, P, vp = view.camera()
    # points of the ball's silhouette-ish extremes stay inside the viewport
    pts = np.vstack([np.eye(3), -np.eye(3)])
    win = project(pts, M, P, vp)
    assert np.all((win[:, 0] > 0) & (win[:, 0] < 400) & (win[:, 1] > 0) & (win[:, 1] < 300))
    assert np.all((win[:, 2] > 0) & (win[:, 2] < 1))  # between the near and far planes
    view.orbit(10, 0)  # dragging right
    assert view.azimuth_deg == pytest.approx(30 - 10 * view.degrees_per_pixel)
    view.orbit(0, 1e6)  # elevation is clamped
    assert view.elevation_deg == OrbitView.ELEVATION_RANGE[0]
    assert not np.allclose(view.camera()[0], M)  # the camera follows


# -- display lists ----------------------------------------------------------------------------------------
def _item(items, kind, style):
    found = [it for it in items if it[0] == kind and it[1] == style]
    assert found, f"no {kind} {style} in {[it[:2] for it in items]}"
    return found


def test_2d_items_are_the_projected_arm_and_limits():
    arm = planar_chain([1.0, 0.8, 0.5], limits=[(-0.5, 0.5), (0.0, 1.0), (-3.0, 3.0)])
    from course.interactive.controllers import DragController2D

    view = PlaneView.around(arm, size=(300, 300))
    ctl = DragController2D(arm, q0=[0.5, 0.2, 0.1], camera=view.camera)  # joint 1 on its upper limit
    items = D.chain_items_2d(ctl, view, show_manipulability=True)
    M, P, vp = view.camera()
    win = project(np.c_[arm.joint_positions(ctl.q), np.zeros(4)], M, P, vp)
    want = np.c_[win[:, 0], 300 - win[:, 1]]
    np.testing.assert_allclose(np.reshape(_item(items, "line", "link")[0][3], (-1, 2)), want, atol=0.051)
    red = np.reshape(_item(items, "dots", "joint_on_limit")[0][2], (-1, 3))
    np.testing.assert_allclose(red[:, :2], want[:1], atol=0.051)  # only joint 1 is red
    arcs = [it for it in items if it[0] == "arc"]
    assert [it[1] for it in arcs] == ["limit_on", "limit", "limit"]
    spans = [it[3][4] - it[3][3] for it in arcs]
    np.testing.assert_allclose(spans, [1.0, 1.0, 6.0], atol=1e-3)  # each arc spans its joint's range
    cx, cy, rx, ry, _ = _item(items, "ellipse", "ellipse")[0][3]
    np.testing.assert_allclose([cx, cy], want[-1], atol=0.051)
    assert rx >= ry > 0


def test_3d_items_put_near_things_last_and_bigger():
    arm = _arm3d(limits=(-2.0, 2.0))
    from course.interactive.controllers import DragController3D

    view = OrbitView.around(arm, size=(400, 400), azimuth_deg=0.0, elevation_deg=0.0)  # the eye on +x
    ctl = DragController3D(arm, q0=[0.0, 0.0, 0.0, 0.0], camera=view.camera)  # stretched along +x, toward the eye
    items = D.chain_items_3d(ctl, view, show_manipulability=True)
    links = [it for it in items if it[:2] == ["line", "link"] and it[2] > 0]
    widths = [it[2] for it in links]
    assert widths == sorted(widths) and widths[0] < widths[-1]  # far (thin) first, near (thick) last
    assert [it[1] for it in items[:4]] == ["shadow", "ellipse", "ellipse", "ellipse"]  # underlays first
    assert not any(it[1] in ("shadow", "ellipse") for it in items[4:])
    assert len(_item(items, "line", "joint_axis")) == 4 and len(_item(items, "line", "limit")) == 2
    assert len(_item(items, "line", "ellipse")) == 3  # the ellipsoid's principal ellipses


def test_frames_are_a_few_hundred_bytes():
    arm7 = planar_chain([0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3])
    pg = Playground(arm7, q0=[0.5, 0.3, 0.25, 0.2, 0.2, 0.15, 0.1], interactive=False)
    size = len(json.dumps({"items": pg.items(), "readout": pg.readout_text()}, separators=(",", ":")))
    assert 200 < size < 600, size
    pg3 = Playground3D(_arm3d(), q0=[0.3, -0.6, 0.8, 0.2], interactive=False)
    size3 = len(json.dumps({"items": pg3.items(), "readout": pg3.readout_text()}, separators=(",", ":")))
    assert 300 < size3 < 1200, size3


def test_every_item_kind_is_drawn_by_both_renderers(arm):
    """The kinds documented in course.interactive.display, those the JS module draws, and those matplotlib draws agree."""
    documented = set(re.findall(r'``\["(\w+)"', D.__doc__))
    js = (Path(D.__file__).parent / "static" / "canvas.js").read_text()
    drawn_by_js = set(re.findall(r'kind === "(\w+)"', js))
    assert documented == drawn_by_js == {"line", "segs", "poly", "dots", "ring", "cross", "arc", "ellipse", "text"}
    pg = Playground(arm, q0=[2.5, 0.5, 0.3], show_manipulability=True, show_workspace=True, q_pref=[0, 0, 0],
                    interactive=False)
    pg.controller.press(pg.controller.chain.point_on_link(pg.controller.q, 1, 0.5), tolerance=0.05)
    produced = {it[0] for it in pg.background() + pg.items()}
    pg3 = Playground3D(_arm3d(), interactive=False)
    produced |= {it[0] for it in pg3.background() + pg3.items()}
    assert produced <= documented and {"line", "segs", "dots", "ring", "cross", "arc", "ellipse", "text",
                                        "poly"} <= produced


# -- the static figure -------------------------------------------------------------------------------------
def _png_pixels(png):
    import matplotlib.image as mpimg

    return (mpimg.imread(io.BytesIO(png)) * 255).astype(int)


def test_outside_a_kernel_there_is_no_interactive_front_end():
    assert has_interactive_front_end() is False


def test_static_fallback_shows_the_arm_and_one_line_hint(arm):
    pg = Playground(arm)  # no kernel here: the static version, never an exception
    assert pg.interactive is False and pg.controls is None and pg.canvas is None
    bundle = pg._repr_mimebundle_()
    assert set(bundle) == {"text/html", "image/png", "text/plain"}
    assert bundle["text/plain"] == HINT and "\n" not in HINT and "anywidget" in HINT
    assert HINT in bundle["text/html"] and bundle["text/html"].count("data:image/png;base64,") == 1
    rgba = _png_pixels(pg.png())
    assert rgba.shape[:2] == (500, 500)
    x, y = _css(pg, arm.point_on_link(pg.controller.q, 0, 0.5))
    patch = rgba[int(y) - 2:int(y) + 3, int(x) - 2:int(x) + 3, :3].reshape(-1, 3)
    assert np.any(np.all(np.abs(patch - [0x1F, 0x5F, 0xA8]) < 40, axis=1))  # the link colour on the first link
    pg.close()
    pg.close()  # twice is fine


def test_static_playground3d_fallback_and_dimensions():
    pg = Playground3D(_arm3d(), q0=[0.3, -0.6, 0.8, 0.2])
    rgba = _png_pixels(pg.png())
    x, y = _css(pg, pg.chain.point_on_link(pg.controller.q, 2, 0.5))
    patch = rgba[int(y) - 2:int(y) + 3, int(x) - 2:int(x) + 3, :3].reshape(-1, 3)
    assert np.any(np.all(np.abs(patch - [0x1F, 0x5F, 0xA8]) < 40, axis=1))
    with pytest.raises(ValueError, match="3D chain"):
        Playground3D(planar_chain([1, 1]))
    with pytest.raises(ValueError, match="2D chain"):
        Playground(_arm3d())
    with pytest.raises(ValueError, match="figsize"):
        Playground(planar_chain([1, 1]), figsize=(0.1, 5))


# -- live: the canvas widget and its messages ---------------------------------------------------------------
@needs_widgets
def test_the_es_module_ships_in_the_package():
    from importlib.resources import files

    from course.interactive.canvas import GeometryCanvas

    esm = files("course").joinpath("interactive/static/canvas.js")
    assert esm.is_file()
    assert GeometryCanvas._esm == esm.read_text(encoding="utf-8")
    assert "export default" in GeometryCanvas._esm and "import " not in GeometryCanvas._esm  # nothing fetched


@needs_widgets
def test_interactive_bundle_has_the_widget_and_a_static_fallback(live):
    bundle = live._repr_mimebundle_()
    assert bundle["application/vnd.jupyter.widget-view+json"]["model_id"] == live.controls.model_id
    assert "image/png" in bundle  # what an export without widget state shows
    assert bundle["text/plain"].startswith("target (")
    snap = live.canvas.snapshot
    assert snap["items"] == live.items() and snap["readout"] == live.readout_text()


@needs_widgets
def test_front_end_messages_drag_the_target_and_a_link(live):
    wire, ctl = live.wire, live.controller
    start, goal = ctl.end_point, np.array([0.9, 1.3])
    wire.pointer("down", _css(live, start))
    assert ctl.grab is not None and ctl.grab.kind == "target"
    n0 = len(wire.frames())
    for k in range(1, 11):
        seq = wire.pointer("move", _css(live, start + (goal - start) * k / 10))
        frame = wire.last_frame()
        assert frame["ack"] == seq  # one frame per message, answering it
        assert "background" not in frame  # the grid did not change
        arm_px = np.reshape([it for it in frame["items"] if it[1] == "link"][0][3], (-1, 2))
        np.testing.assert_allclose(arm_px, [_css(live, p) for p in ctl.joint_positions], atol=0.051)
        assert frame["readout"] == live.readout_text()
    assert len(wire.frames()) - n0 == 10
    wire.pointer("up", _css(live, goal))
    np.testing.assert_allclose(ctl.target, goal, atol=1e-9)  # the pixel path puts the target under the mouse
    np.testing.assert_allclose(ctl.end_point, goal, atol=TOL)
    assert live.canvas.snapshot["readout"].startswith("target (0.900, 1.300)")
    # a link
    q = ctl.q.copy()
    p = ctl.chain.point_on_link(q, 1, 0.5)
    wire.pointer("down", _css(live, p))
    assert ctl.grab.kind == "link" and ctl.grab.link[0] == 1
    i, s = ctl.grab.link
    to = p + np.array([-0.25, 0.2])
    wire.pointer("move", _css(live, to))
    wire.pointer("up", _css(live, to))
    np.testing.assert_allclose(ctl.chain.point_on_link(ctl.q, i, s), to, atol=1e-3)  # within the pick's pixel
    assert ctl.q[2] == q[2]
    assert live.readout_text().startswith("link 2 at")
    # moves with no button held, and after close: ignored, never raised
    q = ctl.q.copy()
    wire.pointer("move", _css(live, [0.0, 1.0]))
    assert np.array_equal(ctl.q, q) and wire.last_frame() == {"type": "frame", "ack": wire.seq}


BAD_MESSAGES = [
    ["not", "an", "object"], "pointer", None, 3,
    {"type": "hello", "seq": 5},
    {"type": "pointer", "event": "hover", "x": 1, "y": 2, "seq": 5},
    {"type": "pointer", "event": None, "x": 1, "y": 2, "seq": 5},
    {"type": "pointer", "event": "move", "x": "12", "y": 2, "seq": 5},
    {"type": "pointer", "event": "move", "x": float("nan"), "y": 2, "seq": 5},
    {"type": "pointer", "event": "move", "x": 1, "y": float("inf"), "seq": 5},
    {"type": "pointer", "event": "move", "x": 1e12, "y": 2, "seq": 5},
    {"type": "pointer", "event": "move", "x": True, "y": 2, "seq": 5},
    {"type": "pointer", "event": "move", "x": [1], "y": 2, "seq": 5},
    {"type": "pointer", "event": "move", "y": 2, "seq": 5},
    {"type": "pointer", "event": "move", "x": 1, "y": 2, "seq": -1},
    {"type": "pointer", "event": "move", "x": 1, "y": 2, "seq": "7"},
    {"type": "pointer", "event": "down", "x": 1, "y": 2, "seq": 5, "button": "left"},
]


@needs_widgets
@pytest.mark.parametrize("message", BAD_MESSAGES, ids=range(len(BAD_MESSAGES)))
def test_a_malformed_message_is_ignored_with_a_warning(live, message, caplog):
    wire, ctl = live.wire, live.controller
    wire.pointer("down", _css(live, ctl.end_point))  # in the middle of a drag
    wire.pointer("move", _css(live, ctl.end_point + [0.05, 0.05]))
    q, target, grab = ctl.q.copy(), ctl.target.copy(), ctl.grab
    n = len(wire.frames())
    with caplog.at_level(logging.WARNING, logger="course.interactive.canvas"):
        wire.send(message)
    assert any("malformed" in r.getMessage() for r in caplog.records), caplog.text
    assert np.array_equal(ctl.q, q) and np.array_equal(ctl.target, target) and ctl.grab is grab
    seq = message.get("seq") if isinstance(message, dict) else None
    if isinstance(seq, int) and seq >= 0:  # answered, so the front end does not wait for it
        assert wire.frames()[n:] == [{"type": "frame", "ack": seq}]
    else:
        assert len(wire.frames()) == n
    # the drag goes on as if nothing had happened
    goal = ctl.end_point + np.array([0.1, -0.1])
    wire.pointer("move", _css(live, goal))
    wire.pointer("up", _css(live, goal))
    np.testing.assert_allclose(ctl.end_point, goal, atol=1e-3)


@needs_widgets
def test_a_failing_handler_is_logged_and_the_message_still_answered(live, caplog, monkeypatch):
    wire, ctl = live.wire, live.controller
    q = ctl.q.copy()

    def broken(x, y):
        raise RuntimeError("a bug in the pick")

    monkeypatch.setattr(ctl, "press_px", broken)
    with caplog.at_level(logging.WARNING, logger="course.interactive.canvas"):
        seq = wire.pointer("down", _css(live, ctl.end_point))
    assert "pointer handler failed" in caplog.text
    assert wire.last_frame()["ack"] == seq and np.array_equal(ctl.q, q)


@needs_widgets
def test_code_and_controls_update_the_snapshot(live):
    c, ctl = live._controls, live.controller
    assert list(c["method"].options) == list(METHODS)
    for name in METHODS:
        c["method"].value = name
        assert ctl.method == name
        assert c["iterations"].value == ctl.iterations == (5 if METHODS[name].kind == "sweep" else 25)
    c["max_step"].value = 5.0  # degrees on the slider ...
    assert ctl.max_step == pytest.approx(np.radians(5.0))  # ... radians in the controller
    c["iterations"].value = 7
    c["method"].value = "pinv"
    assert ctl.iterations == 7 and c["iterations"].value == 7  # the user's choice sticks

    def kinds():
        return {(it[0], it[1]) for it in live.canvas.snapshot["items"]}

    assert ("arc", "limit") in kinds()
    c["limits"].value = False
    assert ctl.limits is False and not any(k[0] == "arc" for k in kinds())
    c["limits"].value = True
    c["manipulability"].value = True
    assert ("ellipse", "ellipse") in kinds()
    c["singular_values"].value = False
    assert "s = " not in live.canvas.snapshot["readout"]
    assert ("line", "ghost") not in kinds()
    c["preference_here"].click()
    c["preference"].value = True
    assert ctl.q_pref is not None and ("line", "ghost") in kinds()
    c["weights"][1].value = 0.25
    assert ctl.weights.tolist() == [1.0, 0.25, 1.0]
    # driving the controller from code (as chapter 11 does) redraws the canvas too
    ctl.set_target([0.5, 1.5])
    arm_px = np.reshape([it for it in live.canvas.snapshot["items"] if it[1] == "link"][0][3], (-1, 2))
    np.testing.assert_allclose(arm_px, [_css(live, p) for p in ctl.joint_positions], atol=0.051)


@needs_widgets
def test_fk_mode_sliders_move_the_joints_and_reset(live):
    c, ctl = live._controls, live.controller
    c["fk"].value = True
    assert ctl.fk_mode
    assert [s.value for s in live._sliders] == pytest.approx(np.degrees([0.4, 0.5, 0.3]))
    live._sliders[1].value = 90.0
    assert ctl.q[1] == pytest.approx(np.pi / 2)
    assert "forward kinematics" in live.canvas.snapshot["readout"]
    assert live.wire.pointer("down", _css(live, ctl.end_point)) and ctl.grab is None  # the mouse does nothing
    c["fk"].value = False
    c["reset"].click()
    assert ctl.q.tolist() == [0.4, 0.5, 0.3]


@needs_widgets
def test_closing_frees_the_callbacks(arm):
    import ipywidgets as W

    other = W.Label("another widget")
    pg = Playground(arm, interactive=True)
    wire = Wire(pg)
    canvas, ctl, controls = pg.canvas, pg.controller, pg.controls
    pg.close()
    assert canvas.comm is None and controls.comm is None and pg.closed
    assert canvas._pointer_callbacks == [] and ctl._listeners == []
    assert other.comm is not None  # not Widget.close_all()
    other.close()
    q = ctl.q.copy()
    canvas.receive({"type": "pointer", "event": "down", "x": 1.0, "y": 2.0, "seq": 1})  # ignored, no error
    assert np.array_equal(ctl.q, q) and wire.frames() == []
    ref = weakref.ref(pg)
    del pg, wire, canvas, ctl, controls
    gc.collect()
    assert ref() is None, "something still holds the closed playground"


@needs_widgets
def test_playground3d_drag_a_link_turn_the_view_and_pick_again():
    pg = Playground3D(_arm3d(), q0=[0.3, -0.6, 0.8, 0.2], interactive=True)
    wire, ctl, view = Wire(pg), pg.controller, pg.view
    x, y = _css(pg, ctl.chain.point_on_link(ctl.q, 2, 0.5))
    q0 = ctl.q.copy()
    wire.pointer("down", (x, y))
    assert ctl.grab is not None and ctl.grab.kind == "link" and ctl.grab.link[0] == 2
    camera = (view.azimuth_deg, view.elevation_deg)
    for k in range(1, 6):
        wire.pointer("move", (x - 3 * k, y - 3 * k))
    assert (view.azimuth_deg, view.elevation_deg) == camera  # dragging a link does not turn the view
    wire.pointer("up", (x - 15, y - 15))
    assert not np.array_equal(ctl.q, q0) and ctl.q[3] == q0[3] and ctl.readout().error < TOL
    # the pulled point followed the mouse, parallel to the screen
    i, s = ctl._last[0].link
    np.testing.assert_allclose(_css(pg, ctl.chain.point_on_link(ctl.q, i, s)), (x - 15, y - 15), atol=1.5)
    # empty space: the view turns (in Python), the background is sent again, the pose stays
    readout, q1 = pg.readout_text(), ctl.q.copy()
    ex, ey = pg.pixel_info()["empty"]
    wire.pointer("down", (ex, ey))
    assert ctl.grab.kind == "view"
    wire.pointer("move", (ex + 40, ey + 10))
    frame = wire.last_frame()
    assert "background" in frame and view.azimuth_deg == pytest.approx(camera[0] - 40 * view.degrees_per_pixel)
    wire.pointer("up", (ex + 40, ey + 10))
    assert np.array_equal(ctl.q, q1) and pg.readout_text() == readout
    # and a press picks with the new camera
    x, y = _css(pg, ctl.chain.point_on_link(ctl.q, 3, 0.5))
    wire.pointer("down", (x, y))
    assert ctl.grab.kind == "link" and ctl.grab.link[0] == 3
    wire.pointer("up", (x, y))
    pg.close()


def test_window_pixels_count_y_from_the_bottom():
    """The widget's only conversion: the browser's y (from the top) -> OpenGL's (from the bottom)."""
    assert window_from_top_left(10.0, 30.0, 500).tolist() == [10.0, 470.0]


# -- selection you can click (course.interactive.pick_trace, PickController, PickingPlayground) --------------------------
def _room():
    """A scene like chapter 10's: a table, a shelf of jars, and a small arm."""
    from course.maths.transforms import trans3
    from course.picking import Box, Node, Sphere, chain_scene

    shelf = Node("shelf", trans3(0, 1.4, 0.5), [Box([-1.2, -0.2, -0.03], [1.2, 0.2, 0.0])],
                 [Node(f"jar {j}", trans3(-0.96 + 0.48 * j, 0, 0.13), [Sphere([0, 0, 0], 0.13)]) for j in range(5)])
    table = Node("table", None, [Box([-1.0, -0.6, 0.7], [1.0, 0.6, 0.75]), Box([-0.9, -0.5, 0], [-0.8, -0.4, 0.7])])
    arm = chain_scene(_arm3d(), [0.3, -0.6, 0.8, 0.2], 0.06, name="robot")
    return Node("room", None, [], [table, shelf, arm])


def _room_camera():
    from course.picking import look_at, perspective

    return look_at([3.0, -2.8, 2.5], [0.0, 0.6, 0.8], [0.0, 0.0, 1.0]), perspective(40, 4 / 3, 1.0, 10.0), \
        np.array([0.0, 0.0, 640.0, 480.0])


def test_trace_pick_replays_pick_box_by_box():
    from course.interactive.pick_trace import scene_boxes, trace_pick
    from course.picking import PickStats, pick, ray_through_pixel

    scene, cam = _room(), _room_camera()
    boxes = scene_boxes(scene)
    rng = np.random.default_rng(0)
    hits = 0
    for x, y in rng.uniform([0, 0], [640, 480], size=(150, 2)):
        ray = ray_through_pixel(x, y, *cam)
        trace = trace_pick(scene, ray, boxes=boxes)
        stats = PickStats()
        hit = pick(scene, ray, stats=stats)
        assert (trace.box_tests, trace.primitive_tests) == (stats.box_tests, stats.primitive_tests)
        assert (trace.hit is None) == (hit is None) and (hit is None or trace.hit.path == hit.path)
        results = {b.path: b.result for b in trace.boxes if b.kind == "subtree"}
        for path, result in results.items():  # skipped exactly below a missed box
            above = [results.get(path[:k]) for k in range(1, len(path))]
            assert (result == "skipped") == ("missed" in above or "skipped" in above)
        if hit is not None:
            hits += 1
            assert all(results[hit.path[:k]] == "hit" for k in range(1, len(hit.path) + 1))
    assert hits >= 10  # the clicks hit things, not only empty space (16 of these 150 do)


def test_pick_controller_clicks_and_drags():
    from course.interactive.pick_controller import PickController

    view = OrbitView([0.0, 0.6, 0.8], 2.5, size=(640, 480))
    ctl = PickController(_room(), camera=view.camera, orbit=view.orbit, region=(9, 9))
    events = []
    ctl.observe(lambda c, what: events.append(what))
    x, y = project([0.0, 1.4, 0.63], *view.camera())[:2]  # the middle jar
    ctl.press_px(x, y)
    ctl.drag_px(x + 2, y)  # within the click tolerance: still a click
    ctl.release_px(x + 2, y)
    assert events == ["click"] and ctl.click.trace.hit.path == ("room", "shelf", "jar 2")
    assert [r.names for r in ctl.records()][-1] == ("room", "shelf", "jar 2")
    az = view.azimuth_deg
    ctl.press_px(10, 10)
    ctl.drag_px(40, 10)
    ctl.release_px(40, 10)
    assert events[1:] == ["view", "view"] and view.azimuth_deg != az  # a drag turns the view, no click
    assert ctl.click.trace.hit.path == ("room", "shelf", "jar 2")
    with pytest.raises(ValueError, match="region"):
        PickController(_room(), camera=view.camera, region=(0, 5))
    with pytest.raises(TypeError, match="Node"):
        PickController([1, 2], camera=view.camera)


def test_picking_playground_static_click_and_gl_select():
    from course.interactive.picking_playground import PickingPlayground

    cam = _room_camera()
    pp = PickingPlayground(_room(), camera=cam, show_select=True)
    assert pp.view.size == (640, 480) and pp.view.camera()[0] is cam[0]  # starts as the given camera exactly
    assert pp.readout_text().startswith("click on the scene")
    x, y = project([0.48, 1.4, 0.63], *cam)[:2]  # jar 3
    click = pp.click(x, y)
    assert click.trace.hit.path == ("room", "shelf", "jar 3")
    text = pp.readout_text()
    assert "hit room > shelf > jar 3 (sphere 0)" in text and f"{click.trace.box_tests} tested" in text
    tree = pp.hierarchy_text().splitlines()
    assert "  shelf  [box: hit; own box: " in tree[2] and tree[2].endswith("*")
    assert any(line.strip().startswith("jar 3") and line.endswith("<- hit") for line in tree)
    records = pp.records()
    assert ("room", "shelf", "jar 3") in [r.names for r in records]
    assert "names ('room', 'shelf', 'jar 3')  zmin" in pp.records_text()
    kinds = {(it[0], it[1]) for it in pp.items()}
    assert {("segs", "box_hit"), ("segs", "box_missed"), ("line", "hit"), ("segs", "region"),
            ("line", "ray")} <= kinds
    # the still picture shows the hit in red where the click was
    rgba = _png_pixels(pp.png())
    hx, hy = project(click.trace.hit.point, *cam)[:2]
    patch = rgba[int(480 - hy) - 4:int(480 - hy) + 5, int(hx) - 4:int(hx) + 5, :3].reshape(-1, 3)
    assert np.any(np.all(np.abs(patch - [0xD6, 0x27, 0x28]) < 40, axis=1))
    assert "image/png" in pp._repr_mimebundle_()
    with pytest.raises(TypeError, match="Node or a course.Chain"):
        PickingPlayground("a scene")


def test_picking_playground_on_a_2d_chain():
    from course.interactive.picking_playground import PickingPlayground

    arm = planar_chain([1.0, 0.8, 0.5])
    pp = PickingPlayground(arm, q=[0.3, 0.5, 0.4])
    assert pp.dim == 2
    x, y = project(np.append(arm.point_on_link([0.3, 0.5, 0.4], 1, 0.5), 0.0), *pp.view.camera())[:2]
    assert pp.click(x, y).trace.hit.path == ("chain", 0, 1)
    assert ("line", "hit") in {(it[0], it[1]) for it in pp.items()}


@needs_widgets
def test_picking_playground_live_messages_click_toggle_and_turn():
    from course.interactive.picking_playground import PickingPlayground

    cam = _room_camera()
    pp = PickingPlayground(_room(), camera=cam, interactive=True)
    wire = Wire(pp)
    x, y = project([0.0, 1.4, 0.63], *cam)[:2]
    css = (float(x), float(480 - y))
    wire.pointer("down", css)
    wire.pointer("up", css)
    frame = wire.last_frame()
    assert "hit room > shelf > jar 2" in frame["readout"] and pp.canvas.snapshot["readout"] == frame["readout"]
    assert "&lt;- hit" in pp._controls["text"].value
    pp._controls["select"].value = True
    assert "GL_SELECT: " in pp.canvas.snapshot["readout"] and "gluPickMatrix" in pp._controls["text"].value
    wire.pointer("down", (5.0, 5.0))
    wire.pointer("move", (45.0, 5.0))
    assert "background" in wire.last_frame() and pp.view.camera()[0] is not cam[0]  # the view turned
    wire.pointer("up", (45.0, 5.0))
    assert "jar 2" in pp.readout_text()  # turning did not click
    pp.close()
    assert pp.canvas._pointer_callbacks == [] and pp.controller._listeners == []
