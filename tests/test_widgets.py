"""The playground widgets without a browser: static fallback, controls, blitting, ipympl's JSON messages."""

import importlib.util

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402

from course import Chain, Joint, planar_chain  # noqa: E402
from course.solvers import METHODS  # noqa: E402
from course.widgets import HINT, Playground, Playground3D, has_interactive_front_end  # noqa: E402

if importlib.util.find_spec("ipympl") is None or importlib.util.find_spec("ipywidgets") is None:
    pytest.skip("the interactive widgets need ipympl and ipywidgets (pip install -e '.[lab]')",
                allow_module_level=True)

TOL = 1e-4


@pytest.fixture
def arm():
    return planar_chain([1.0, 0.8, 0.5], limits=[(-2.5, 2.5)] * 3)


def _arm3d():
    return Chain([Joint.revolute(0.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0)),
                  Joint.revolute(0.8, axis=(0, 1, 0)), Joint.revolute(0.5, axis=(0, 0, 1))], dim=3)


@pytest.fixture
def live(arm):
    """An interactive (ipympl) playground with no front end: messages to the browser are recorded."""
    pg = Playground(arm, q0=[0.4, 0.5, 0.3], interactive=True)
    sent = []
    pg.canvas.send = lambda content, buffers=None: sent.append((content, buffers))
    pg.sent = sent
    yield pg
    pg.close()


def _message(canvas, kind, x, y, buttons):
    # PRIVATE API: ipympl's Canvas._handle_message is what the front end's comm messages reach.
    # Kept to this helper so that a change in ipympl breaks one place.
    canvas._handle_message(canvas, {"type": kind, "x": float(x), "y": float(y), "button": 0, "buttons": buttons,
                                    "modifiers": [], "guiEvent": None}, [])


def _css(pg, world):
    """World point -> the CSS pixel (from the top-left) the front end reports."""
    x, y = pg.ax.transData.transform(world)
    return x, pg.figure.bbox.height - y


def test_outside_a_kernel_there_is_no_interactive_front_end():
    assert has_interactive_front_end() is False


def test_static_fallback_shows_a_figure_and_one_line_hint(arm):
    pg = Playground(arm)  # no kernel here: the static version, never an exception
    assert pg.interactive is False and pg.controls is None
    bundle = pg._repr_mimebundle_()
    assert set(bundle) == {"text/html", "image/png", "text/plain"}
    assert bundle["text/plain"] == HINT and "\n" not in HINT and "%matplotlib widget" in HINT
    assert HINT in bundle["text/html"] and bundle["text/html"].count("data:image/png;base64,") == 1
    assert pg.png().startswith(b"\x89PNG")
    # the static figure draws the arm: pixels of the link colour along the first link
    pg.figure.canvas.draw()
    rgba = np.asarray(pg.figure.canvas.buffer_rgba())
    x, y = pg.ax.transData.transform(arm.point_on_link(pg.controller.q, 0, 0.5))
    h = rgba.shape[0]
    patch = rgba[int(h - y) - 2:int(h - y) + 3, int(x) - 2:int(x) + 3, :3].reshape(-1, 3)
    assert np.any(np.all(np.abs(patch.astype(int) - [0x1F, 0x5F, 0xA8]) < 40, axis=1))
    pg.close()
    pg.close()  # twice is fine


def test_static_playground3d_fallback():
    pg = Playground3D(_arm3d(), q0=[0.3, -0.6, 0.8, 0.2])
    assert "image/png" in pg._repr_mimebundle_()
    with pytest.raises(ValueError, match="3D chain"):
        Playground3D(planar_chain([1, 1]))
    with pytest.raises(ValueError, match="2D chain"):
        Playground(_arm3d())


def test_interactive_bundle_has_the_widget_and_a_static_fallback(live):
    bundle = live._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    assert bundle["application/vnd.jupyter.widget-view+json"]["model_id"] == live.controls.model_id
    assert "image/png" in bundle  # what an export without widget state shows
    assert bundle["text/plain"].startswith("target (")


def test_controls_drive_the_controller(live):
    c, ctl = live._controls, live.controller
    assert list(c["method"].options) == list(METHODS)
    for name in METHODS:
        c["method"].value = name
        assert ctl.method == name
        # iterations per event follow the method until set: sweeps (ccd, fabrik) do fewer
        assert c["iterations"].value == ctl.iterations == (5 if METHODS[name].kind == "sweep" else 25)
    c["max_step"].value = 5.0  # degrees on the slider ...
    assert ctl.max_step == pytest.approx(np.radians(5.0))  # ... radians in the controller
    c["iterations"].value = 7
    assert ctl.iterations == 7
    c["method"].value = "pinv"
    assert ctl.iterations == 7 and c["iterations"].value == 7  # the user's choice sticks
    c["limits"].value = False
    assert ctl.limits is False and not any(a.get_visible() for a in live.view.arcs)
    c["limits"].value = True
    assert ctl.limits is True and all(a.get_visible() for a in live.view.arcs)
    c["manipulability"].value = True
    assert live.view.ellipse.get_visible()
    c["singular_values"].value = False
    assert "s = " not in live._readout_label.value
    # null-space preference: the ghost shows Qpref, weights reach the controller
    assert not live.view.ghost["links"].get_visible()
    c["preference_here"].click()
    c["preference"].value = True
    assert ctl.q_pref is not None and live.view.ghost["links"].get_visible()
    np.testing.assert_allclose(live.view.ghost["links"].get_xydata(), ctl.joint_positions)
    c["weights"][1].value = 0.25
    assert ctl.weights.tolist() == [1.0, 0.25, 1.0]
    c["preference"].value = False
    assert ctl.q_pref is None


def test_fk_mode_sliders_move_the_joints_and_reset(live):
    c, ctl = live._controls, live.controller
    c["fk"].value = True
    assert ctl.fk_mode
    assert [s.value for s in live._sliders] == pytest.approx(np.degrees([0.4, 0.5, 0.3]))
    live._sliders[1].value = 90.0
    assert ctl.q[1] == pytest.approx(np.pi / 2)
    np.testing.assert_allclose(live.view.arm["links"].get_xydata(), ctl.joint_positions)
    assert "forward kinematics" in live._readout_label.value
    c["fk"].value = False
    c["reset"].click()
    assert ctl.q.tolist() == [0.4, 0.5, 0.3]


def test_ipympl_json_messages_drag_the_target_and_a_link(live):
    """Feeds the canvas the JSON the front end sends (uses ipympl's PRIVATE Canvas._handle_message)."""
    canvas, ctl = live.canvas, live.controller
    canvas._handle_message(canvas, {"type": "initialized"}, [])
    canvas._handle_message(canvas, {"type": "draw"}, [])
    label0 = live._readout_label.value
    start = ctl.end_point
    goal = np.array([0.9, 1.3])
    _message(canvas, "button_press", *_css(live, start), 1)
    assert ctl.grab is not None and ctl.grab.kind == "target"
    offset = ctl.grab.offset
    frames = len([s for s in live.sent if s[1]])
    for k in range(1, 11):
        _message(canvas, "motion_notify", *_css(live, start + (goal - start) * k / 10), 1)
    assert len([s for s in live.sent if s[1]]) - frames == 10  # one blitted frame per motion, no draw round trip
    assert not any('"draw"' in str(s[0]) for s in live.sent[-10:])
    _message(canvas, "button_release", *_css(live, goal), 0)
    np.testing.assert_allclose(ctl.target, goal + offset, atol=1e-9)
    np.testing.assert_allclose(ctl.end_point, ctl.target, atol=TOL)
    assert live._readout_label.value != label0 and live._readout_label.value.startswith("target (0.9")
    # a link
    q = ctl.q.copy()
    p = ctl.chain.point_on_link(q, 1, 0.5)
    _message(canvas, "button_press", *_css(live, p), 1)
    assert ctl.grab.kind == "link" and ctl.grab.link[0] == 1
    i, s = ctl.grab.link
    off = ctl.grab.offset
    to = p + np.array([-0.25, 0.2])
    _message(canvas, "motion_notify", *_css(live, to), 1)
    _message(canvas, "button_release", *_css(live, to), 0)
    np.testing.assert_allclose(ctl.chain.point_on_link(ctl.q, i, s), to + off, atol=TOL)
    assert ctl.q[2] == q[2]
    assert live._readout_label.value.startswith("link 2 at")
    # press outside the figure's axes, then events after close: ignored, never raised
    _message(canvas, "button_press", 2, 2, 1)
    assert ctl.grab is None
    live.close()
    q = ctl.q.copy()
    _message(canvas, "button_press", *_css(live, ctl.end_point), 1)
    _message(canvas, "motion_notify", *_css(live, [0.0, 1.0]), 1)
    assert np.array_equal(ctl.q, q)


def test_a_blitted_frame_equals_a_full_redraw(live):
    """Blitting (restore the background, draw the moving artists) gives the same pixels as a full draw."""
    ctl = live.controller
    live.controller.press(ctl.end_point, tolerance=0.1)
    ctl.drag([0.8, 1.4])  # blits
    blitted = np.asarray(live.canvas.buffer_rgba()).copy()
    FigureCanvasAgg.draw(live.canvas)
    full = np.asarray(live.canvas.buffer_rgba()).copy()
    differ = np.any(blitted != full, axis=2)
    assert differ.sum() == 0, f"{differ.sum()} pixels differ"
    # and the frame changed where the arm moved
    ctl.drag([-0.8, 1.4])
    moved = np.asarray(live.canvas.buffer_rgba())
    assert np.any(moved != full, axis=2).sum() > 500


def test_playground3d_drag_a_link_with_json_messages():
    from course.picking import axes3d_camera, project

    pg = Playground3D(_arm3d(), q0=[0.3, -0.6, 0.8, 0.2], interactive=True)
    pg.canvas.send = lambda content, buffers=None: None
    canvas, ctl = pg.canvas, pg.controller
    canvas._handle_message(canvas, {"type": "initialized"}, [])
    canvas._handle_message(canvas, {"type": "draw"}, [])
    x, y = project(ctl.chain.point_on_link(ctl.q, 2, 0.5), *axes3d_camera(pg.ax))[:2]
    H = pg.figure.bbox.height
    q0 = ctl.q.copy()
    _message(canvas, "button_press", x, H - y, 1)  # PRIVATE ipympl API, see _message
    assert ctl.grab is not None and ctl.grab.kind == "link" and ctl.grab.link[0] == 2
    view = (pg.ax.elev, pg.ax.azim)
    for k in range(1, 6):
        _message(canvas, "motion_notify", x - 3 * k, H - y - 3 * k, 1)
    assert (pg.ax.elev, pg.ax.azim) == view  # dragging a link does not rotate the view
    _message(canvas, "button_release", x - 15, H - y - 15, 0)
    assert not np.array_equal(ctl.q, q0) and ctl.q[3] == q0[3]
    assert ctl.readout().error < TOL
    pg.close()


def test_close_closes_only_this_playground(arm):
    import ipywidgets as W

    other = W.Label("another widget")
    pg = Playground(arm, interactive=True)
    pg.close()
    assert pg.canvas.comm is None and pg._controls["method"].comm is None
    assert other.comm is not None  # not Widget.close_all()
    other.close()


def test_joints_on_a_limit_turn_red_and_back(arm):
    pg = Playground(arm, q0=[0.4, 0.5, 0.3], interactive=True)
    pg.canvas.send = lambda content, buffers=None: None
    red = (0.8392156862745098, 0.15294117647058825, 0.1568627450980392, 1.0)
    pg.controller.set_q([2.5, 0.5, 0.3])  # joint 1 on its upper limit
    colors = [tuple(c) for c in pg.view.arm["joints"].get_facecolors()]
    assert colors[0] == red and colors[1] != red
    arcs = pg.view.arcs
    assert tuple(arcs[0].get_edgecolor()) == red and tuple(arcs[1].get_edgecolor()) != red
    pg._controls["limits"].value = False
    colors = [tuple(c) for c in pg.view.arm["joints"].get_facecolors()]
    assert red not in colors and not arcs[0].get_visible()
    pg.close()


def test_a_blitted_3d_frame_matches_a_full_redraw():
    """mplot3d projects scatters during Axes3D.draw: the blit must re-project them (joints, target)."""
    pg = Playground3D(_arm3d(), q0=[0.3, -0.6, 0.8, 0.2], interactive=True)
    pg.canvas.send = lambda content, buffers=None: None
    pg.controller.set_q([0.5, -0.8, 0.9, 0.3])  # blits
    blitted = np.asarray(pg.canvas.buffer_rgba()).copy()
    FigureCanvasAgg.draw(pg.canvas)
    full = np.asarray(pg.canvas.buffer_rgba()).copy()
    differ = np.any(blitted != full, axis=2).sum()
    assert differ < 300, f"{differ} pixels differ"  # only where depth sorting orders overlapping markers differently
    pg.close()


def test_an_interactive_playground_leaves_the_backend_alone(arm):
    """Importing ipympl switches matplotlib's backend; the playground puts the user's back."""
    before = matplotlib.get_backend()
    Playground(arm, interactive=True).close()
    assert matplotlib.get_backend() == before and before.lower() == "agg"
