"""The drag controllers, driven by synthesised matplotlib mouse events on an Agg canvas (no browser)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backend_bases import MouseButton, MouseEvent  # noqa: E402

from course import Chain, Joint, planar_chain  # noqa: E402
from course.interactive.controllers import DragController2D, DragController3D  # noqa: E402
from course.kinematics.solvers import METHODS  # noqa: E402
from course.picking import axes3d_camera, drag_in_screen_plane, project  # noqa: E402
from course.plots.plotting import setup_axes  # noqa: E402

TOL = 1e-4  # the solver stops at |E| < 1e-6; the settle on release has 300 iterations


def _figure(chain, dim=2):
    fig = plt.figure(figsize=(5, 5), dpi=100)
    ax = fig.add_subplot(projection="3d" if dim == 3 else None)
    setup_axes(ax, chain)
    fig.canvas.draw()
    return fig, ax


def _event(fig, name, x, y, *, held=True):
    if name == "motion_notify_event":
        e = MouseEvent(name, fig.canvas, x, y, buttons={MouseButton.LEFT} if held else set())
    else:
        e = MouseEvent(name, fig.canvas, x, y, button=MouseButton.LEFT)
    fig.canvas.callbacks.process(name, e)
    return e


def _drag(fig, path_px, *, release=True):
    """Press at path_px[0], move through the rest, release at the last point."""
    _event(fig, "button_press_event", *path_px[0])
    for p in path_px[1:]:
        _event(fig, "motion_notify_event", *p)
    if release:
        _event(fig, "button_release_event", *path_px[-1])


def _px(ax, xy):
    return tuple(ax.transData.transform(xy))


@pytest.fixture
def arm():
    return planar_chain([1.0, 0.8, 0.5])


@pytest.fixture
def setup2d(arm):
    fig, ax = _figure(arm)
    ctl = DragController2D(arm, q0=[0.4, 0.5, 0.3], axes=ax)
    ctl.connect(fig.canvas)
    yield fig, ax, ctl
    plt.close(fig)


def test_drag_target_follows_the_mouse(setup2d):
    fig, ax, ctl = setup2d
    start = ctl.end_point
    goal = np.array([0.6, 1.5])
    before = ctl.readout()
    path = [_px(ax, start + (goal - start) * k / 12) for k in range(13)]
    errors = []
    ctl.observe(lambda c, what: errors.append(c.readout().error) if what == "drag" else None)
    _drag(fig, path)
    assert ctl.grab is None
    assert len(errors) == 12  # one solve per motion event
    np.testing.assert_allclose(ctl.end_point, goal, atol=TOL)
    np.testing.assert_allclose(ctl.target, goal, atol=1e-9)  # the target sits under the mouse
    after = ctl.readout()
    assert after.target != before.target and after.end != before.end
    assert after.reason == "converged" and after.error < TOL
    assert after.text().startswith("target (0.600, 1.500)")


def test_pull_a_link_moves_that_point_and_the_rest_rides_along(setup2d):
    fig, ax, ctl = setup2d
    q0 = ctl.q.copy()
    grabbed = ctl.chain.point_on_link(ctl.q, 1, 0.5)
    goal = grabbed + np.array([-0.35, 0.25])
    path = [_px(ax, grabbed + (goal - grabbed) * k / 10) for k in range(11)]
    _drag(fig, path[:-1], release=False)
    assert ctl.grab.kind == "link" and ctl.grab.link[0] == 1
    assert abs(ctl.grab.link[1] - 0.5) < 0.02
    r = ctl.readout()
    assert r.grabbed.startswith("link 2 at")
    i, s = ctl.grab.link
    offset = ctl.grab.offset
    _event(fig, "motion_notify_event", *path[-1])
    _event(fig, "button_release_event", *path[-1])
    mouse = ax.transData.inverted().transform(path[-1])
    np.testing.assert_allclose(ctl.chain.point_on_link(ctl.q, i, s), mouse + offset, atol=TOL)
    assert np.linalg.norm(mouse + offset - goal) < 1e-9  # the grabbed point did not jump to the cursor
    assert ctl.q[2] == q0[2]  # the joint after the pulled link did not move
    np.testing.assert_allclose(ctl.target, ctl.end_point)  # the target rides along with the end


def test_pull_a_link_reaches_the_mouse_exactly():
    arm = planar_chain([1.0, 1.0, 1.0])
    ctl = DragController2D(arm, q0=[0.2, 0.4, 0.3])
    p = arm.point_on_link(ctl.q, 1, 0.5)
    assert ctl.press(p, tolerance=0.05) == "link"
    assert ctl.grab.link == (1, 0.5)
    goal = p + [-0.3, 0.4]
    for k in range(1, 11):
        ctl.drag(p + (goal - p) * k / 10)
    ctl.release()
    np.testing.assert_allclose(arm.point_on_link(ctl.q, 1, 0.5), goal, atol=TOL)
    assert ctl.q[2] == 0.3


@pytest.mark.parametrize("method", sorted(METHODS))
def test_every_method_drags_target_and_link(method):
    arm = planar_chain([1.0, 0.8, 0.5])
    ctl = DragController2D(arm, q0=[0.4, 0.5, 0.3], method=method)
    ctl.press(ctl.end_point, tolerance=0.05)
    for xy in np.linspace(ctl.end_point, [1.0, 1.2], 8)[1:]:
        ctl.drag(xy)
    ctl.release()
    np.testing.assert_allclose(ctl.end_point, [1.0, 1.2], atol=TOL)
    p = arm.point_on_link(ctl.q, 1, 0.5)
    ctl.press(p, tolerance=0.02)
    assert ctl.grab.link == (1, 0.5)
    goal = p + [-0.2, 0.1]
    ctl.drag(goal)
    ctl.release()
    np.testing.assert_allclose(arm.point_on_link(ctl.q, 1, 0.5), goal, atol=TOL)


def test_limits_hold_at_every_event():
    arm = planar_chain([1.0, 0.8, 0.5], limits=[(-0.5, 0.5), (0.0, 1.0), (-0.3, 0.3)])
    fig, ax = _figure(arm)
    ctl = DragController2D(arm, q0=[0.0, 0.5, 0.0], axes=ax)
    ctl.connect(fig.canvas)
    poses = []
    ctl.observe(lambda c, what: poses.append(c.q.copy()))
    start = ctl.end_point
    goal = np.array([-1.5, 1.0])  # far outside what the limits allow
    _drag(fig, [_px(ax, start + (goal - start) * k / 15) for k in range(16)])
    Q = np.array(poses)
    assert len(Q) >= 16
    assert np.all(arm.within_limits(Q))
    assert ctl.on_limit().any()  # it pushed against at least one limit
    r = ctl.readout()
    assert r.on_limit == tuple(ctl.on_limit()) and any(r.on_limit)
    assert not r.success and r.error > 0.1
    plt.close(fig)


def test_click_on_empty_space_moves_the_target_there(setup2d):
    fig, ax, ctl = setup2d
    spot = np.array([-1.0, -1.2])
    _event(fig, "button_press_event", *_px(ax, spot))
    _event(fig, "button_release_event", *_px(ax, spot))
    np.testing.assert_allclose(ctl.target, spot, atol=1e-9)
    np.testing.assert_allclose(ctl.end_point, spot, atol=TOL)


def test_press_on_the_base_grabs_nothing(arm):
    ctl = DragController2D(arm, q0=[0.4, 0.5, 0.3])
    assert ctl.pick([0.0, 0.0], tolerance=0.05) is None


def test_what_a_mouse_does(setup2d):
    """Press outside the axes, motion with no press, release outside, very fast moves, events after close."""
    fig, ax, ctl = setup2d
    q0, t0 = ctl.q.copy(), ctl.target.copy()
    # a press in the figure margin, outside the axes: nothing happens
    x0, y0 = ax.bbox.x0 - 20, ax.bbox.y0 - 20
    e = _event(fig, "button_press_event", x0, y0)
    assert e.inaxes is None and ctl.grab is None
    # motion and release with no press
    _event(fig, "motion_notify_event", *_px(ax, [0.5, 0.5]))
    _event(fig, "button_release_event", *_px(ax, [0.5, 0.5]))
    assert np.array_equal(ctl.q, q0) and np.array_equal(ctl.target, t0)
    # a very fast move: one jump across the axes and on past the border, then release outside
    _event(fig, "button_press_event", *_px(ax, ctl.end_point))
    offset = ctl.grab.offset  # matplotlib rounds event pixels to integers: the target keeps its offset
    assert np.linalg.norm(offset) < 0.02
    _event(fig, "motion_notify_event", *_px(ax, [-1.4, -1.0]))
    outside = (int(ax.bbox.x1) + 30, int(ax.bbox.y1) + 30)
    _event(fig, "motion_notify_event", *outside)
    world_outside = ax.transData.inverted().transform(outside)
    np.testing.assert_allclose(ctl.target, world_outside + offset)  # the drag continued past the border
    _event(fig, "button_release_event", *outside)
    assert ctl.grab is None
    assert np.isfinite(ctl.q).all()
    r = ctl.readout()
    assert r.reason in ("out_of_reach", "stalled") and not r.success  # out of reach, stretched toward it
    # a release missed outside the figure: the next motion with no button held ends the drag
    _event(fig, "button_press_event", *_px(ax, ctl.end_point))
    assert ctl.grab is not None
    _event(fig, "motion_notify_event", *_px(ax, [0.3, 0.3]), held=False)
    assert ctl.grab is None
    # other buttons are not drags
    e = MouseEvent("button_press_event", fig.canvas, *_px(ax, ctl.end_point), button=MouseButton.RIGHT)
    fig.canvas.callbacks.process("button_press_event", e)
    assert ctl.grab is None
    # after close: ignored
    q1 = ctl.q.copy()
    plt.close(fig)
    ctl.close()
    _drag(fig, [_px(ax, ctl.end_point), _px(ax, [0.1, 0.1])])
    assert np.array_equal(ctl.q, q1) and ctl.grab is None


def test_close_event_closes_the_controller(setup2d):
    fig, ax, ctl = setup2d
    fig.canvas.callbacks.process("close_event", None)
    assert ctl.closed
    assert ctl.press(ctl.end_point) is None


def test_fk_mode_sliders_and_reset(arm):
    ctl = DragController2D(arm, q0=[0.4, 0.5, 0.3])
    ctl.set_fk_mode(True)
    assert ctl.press(ctl.end_point, tolerance=0.1) is None  # the mouse does nothing in FK mode
    ctl.set_joint(1, 1.0)
    assert ctl.q.tolist() == [0.4, 1.0, 0.3]
    np.testing.assert_allclose(ctl.target, arm.end_point([0.4, 1.0, 0.3]))
    assert ctl.readout().mode == "fk"
    with pytest.raises(ValueError, match="joint index"):
        ctl.set_joint(3, 0.0)
    ctl.reset()
    assert ctl.q.tolist() == [0.4, 0.5, 0.3]


def test_limits_clip_the_pose_when_turned_on():
    arm = planar_chain([1.0, 1.0], limits=[(-1.0, 1.0), (-1.0, 1.0)])
    ctl = DragController2D(arm, q0=[0.0, 0.0], limits=False)
    ctl.set_q([2.0, -3.0])
    assert ctl.q.tolist() == [2.0, -3.0]
    ctl.set_limits(True)
    assert ctl.q.tolist() == [1.0, -1.0]
    assert ctl.on_limit().tolist() == [True, True]


def test_preference_is_passed_and_ignored_with_a_note_by_methods_without_it():
    arm = planar_chain([1.0, 1.0, 1.0])
    with_pref = DragController2D(arm, q0=[0.3, 0.3, 0.3], q_pref=[0.0, 1.5, 0.0], weights=[1, 1, 1])
    without = DragController2D(arm, q0=[0.3, 0.3, 0.3])
    for c in (with_pref, without):
        c.set_target([1.5, 1.2])
    np.testing.assert_allclose(with_pref.end_point, [1.5, 1.2], atol=TOL)
    # the preference pulls joint 2 toward 1.5 rad while the end point stays on the target
    assert abs(with_pref.q[1] - 1.5) < abs(without.q[1] - 1.5)
    with_pref.method = "ccd"
    with_pref.set_target([1.4, 1.3])
    assert "no null-space preference" in with_pref.readout().reason
    np.testing.assert_allclose(with_pref.end_point, [1.4, 1.3], atol=TOL)


def test_bad_options_name_the_argument(arm):
    with pytest.raises(ValueError, match="method must be one of"):
        DragController2D(arm, method="newton")
    with pytest.raises(ValueError, match="iterations"):
        DragController2D(arm, iterations=0)
    with pytest.raises(ValueError, match="q0 must have shape"):
        DragController2D(arm, q0=[0, 0])
    with pytest.raises(ValueError, match="2D chain"):
        DragController2D(_arm3d())
    with pytest.raises(TypeError, match="course.Chain"):
        DragController2D([1.0, 1.0])


# ----------------------------------------------------------------------------------------- 3D
def _arm3d():
    return Chain([Joint.revolute(0.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0)),
                  Joint.revolute(0.8, axis=(0, 1, 0)), Joint.revolute(0.5, axis=(0, 0, 1))], dim=3)


def _win(ax, point):
    return project(point, *axes3d_camera(ax))[:2]


def _int_px(xy):
    return np.floor(np.asarray(xy, dtype=float))  # what a MouseEvent keeps of a pixel position


def test_3d_pull_a_link_under_the_mouse_parallel_to_the_screen():
    arm = _arm3d()
    fig, ax = _figure(arm, dim=3)
    ax.view_init(elev=25, azim=-60)
    fig.canvas.draw()
    ctl = DragController3D(arm, q0=[0.3, -0.6, 0.8, 0.2], axes=ax)
    ctl.connect(fig.canvas)
    q0 = ctl.q.copy()
    p = arm.point_on_link(ctl.q, 2, 0.5)
    start = _int_px(_win(ax, p))
    _event(fig, "button_press_event", *start)
    assert ctl.grab is not None and ctl.grab.kind == "link" and ctl.grab.link[0] == 2
    i, s = ctl.grab.link
    anchor = arm.point_on_link(q0, i, s)
    end_px = start + np.array([-20.0, 16.0])
    for k in range(1, 9):
        _event(fig, "motion_notify_event", *(start + (end_px - start) * k / 8))
    assert (ax.elev, ax.azim) == (25, -60)  # the pick stopped mplot3d's rotation for this drag
    _event(fig, "button_release_event", *end_px)
    goal = drag_in_screen_plane(anchor, start, end_px, *axes3d_camera(ax))
    pulled = arm.point_on_link(ctl.q, i, s)
    np.testing.assert_allclose(pulled, goal, atol=TOL)
    np.testing.assert_allclose(_win(ax, pulled), _win(ax, anchor) + end_px - start, atol=0.01)  # moved with the mouse
    assert ctl.q[3] == q0[3]  # the joint after link 2 rode along
    assert ctl.readout().error < TOL
    plt.close(fig)


def test_3d_drag_target_and_picking_after_rotating_the_view():
    arm = _arm3d()
    fig, ax = _figure(arm, dim=3)
    ctl = DragController3D(arm, q0=[0.3, -0.6, 0.8, 0.2], axes=ax)
    ctl.connect(fig.canvas)
    for elev, azim in ((30, -60), (10, 40), (70, 150)):
        ax.view_init(elev=elev, azim=azim)
        fig.canvas.draw()
        start = _int_px(_win(ax, ctl.end_point))
        _event(fig, "button_press_event", *start)
        anchor_px = _win(ax, ctl.target)
        assert ctl.grab is not None and ctl.grab.kind == "target", (elev, azim)
        end_px = start + np.array([-15.0, -20.0])
        _event(fig, "motion_notify_event", *end_px)
        _event(fig, "button_release_event", *end_px)
        np.testing.assert_allclose(_win(ax, ctl.target), anchor_px + end_px - start, atol=0.01)
        np.testing.assert_allclose(ctl.end_point, ctl.target, atol=TOL)
    # a press on empty space grabs nothing and leaves the rotation to mplot3d (given back after the drags)
    corner = (ax.bbox.x0 + 5, ax.bbox.y0 + 5)
    view = (ax.elev, ax.azim)
    _drag(fig, [corner, (corner[0] + 30, corner[1] + 5), (corner[0] + 60, corner[1] + 10)])
    assert ctl.grab is None and (ax.elev, ax.azim) != view
    plt.close(fig)


def test_3d_controller_needs_a_view():
    with pytest.raises(ValueError, match="axes .* or camera"):
        DragController3D(_arm3d())


def test_release_position_counts_as_a_last_motion(setup2d):
    """A throttled front end may drop the final mousemove; the release still carries the position."""
    fig, ax, ctl = setup2d
    start = ctl.end_point
    _event(fig, "button_press_event", *_px(ax, start))
    offset = ctl.grab.offset
    _event(fig, "motion_notify_event", *_px(ax, start + [-0.1, 0.1]))
    final = (int(_px(ax, [0.5, 1.2])[0]), int(_px(ax, [0.5, 1.2])[1]))
    _event(fig, "button_release_event", *final)  # no motion there first
    want = ax.transData.inverted().transform(final) + offset
    np.testing.assert_allclose(ctl.target, want, atol=1e-9)
    np.testing.assert_allclose(ctl.end_point, want, atol=TOL)


# ------------------------------------------------------------------- window pixels (the browser canvas)
def test_2d_pixel_path_puts_the_grabbed_point_under_the_mouse():
    """pixel -> ray_through_pixel -> the plane z = 0 -> pick -> drag_in_screen_plane -> solve."""
    from course.interactive.views import PlaneView

    arm = planar_chain([1.0, 0.8, 0.5])
    view = PlaneView.around(arm, size=(400, 400))
    ctl = DragController2D(arm, q0=[0.4, 0.5, 0.3], camera=view.camera)
    cam = view.camera()

    def px(world):
        return project(np.append(world, 0.0), *cam)[:2]

    start = px(ctl.end_point)
    assert ctl.press_px(*start) == "target"
    np.testing.assert_allclose(ctl.world_from_px(*start), ctl.end_point, atol=1e-9)
    goal_px = start + [-35.0, -20.0]
    for k in range(1, 6):
        ctl.drag_px(*(start + (goal_px - start) * k / 5))
    ctl.release_px(*goal_px)
    np.testing.assert_allclose(px(ctl.target), goal_px, atol=1e-6)  # the target is under the mouse
    np.testing.assert_allclose(ctl.end_point, ctl.target, atol=TOL)
    # a link, pulled 10 pixels off its middle: the grabbed point keeps its offset to the mouse
    mid = arm.point_on_link(ctl.q, 1, 0.5)
    press = px(mid) + [2.0, -1.0]
    assert ctl.press_px(*press) == "link"
    i, s = ctl.grab.link
    grabbed_px = px(arm.point_on_link(ctl.q, i, s))
    ctl.drag_px(*(press + [-20.0, 25.0]))
    ctl.release_px(*(press + [-30.0, 30.0]))  # the release counts as a last motion
    np.testing.assert_allclose(px(arm.point_on_link(ctl.q, i, s)), grabbed_px + [-30.0, 30.0], atol=1e-3)
    # tolerance is in pixels: 9 px off the end point picks it, 30 px off is empty space (the target jumps)
    end_px = px(ctl.end_point)
    assert ctl.press_px(*(end_px + [0.0, 9.0])) == "target" and ctl.grab.offset is not None
    ctl.release()
    spot = end_px + [30.0, 30.0]
    assert ctl.press_px(*spot) == "target"
    ctl.release_px(*spot)
    np.testing.assert_allclose(px(ctl.target), spot, atol=1e-6)
    # NaN pixels and a controller without a camera
    assert ctl.press_px(float("nan"), 3.0) is None
    with pytest.raises(ValueError, match="no camera"):
        DragController2D(arm).press_px(1.0, 2.0)
    with pytest.raises(TypeError, match="camera must be a callable"):
        DragController2D(arm, camera=cam)


def test_3d_empty_space_turns_the_view_and_the_next_press_uses_it():
    from course.interactive.views import OrbitView

    arm = _arm3d()
    view = OrbitView.around(arm, size=(400, 400))
    ctl = DragController3D(arm, q0=[0.3, -0.6, 0.8, 0.2], camera=view.camera, orbit=view.orbit)
    readout, q = ctl.readout(), ctl.q.copy()
    changes = []
    ctl.observe(lambda c, what: changes.append(what))
    az = view.azimuth_deg
    assert ctl.press_px(3.0, 3.0) == "view"
    ctl.drag_px(23.0, 3.0)
    ctl.drag_px(43.0, 13.0)
    ctl.release_px(43.0, 13.0)
    assert view.azimuth_deg == pytest.approx(az - 40 * view.degrees_per_pixel)
    assert changes == ["press", "view", "view", "release"]
    assert np.array_equal(ctl.q, q) and ctl.readout() == readout  # turning the view solves nothing
    # a link under the mouse in the turned view
    p = arm.point_on_link(ctl.q, 2, 0.5)
    x, y = project(p, *view.camera())[:2]
    assert ctl.press_px(x, y) == "link" and ctl.grab.link[0] == 2
    ctl.drag_px(x + 12.0, y - 9.0)
    ctl.release_px(x + 12.0, y - 9.0)
    (grab, goal) = ctl._last
    i, s = grab.link
    # the goal moved with the mouse, parallel to the screen; the solver pulled the point there if it could
    np.testing.assert_allclose(project(goal, *view.camera())[:2],
                               project(arm.point_on_link(q, i, s), *view.camera())[:2] + [12.0, -9.0], atol=1e-6)
    assert ctl.readout().error == pytest.approx(np.linalg.norm(arm.point_on_link(ctl.q, i, s) - goal))
    with pytest.raises(TypeError, match="orbit must be a callable"):
        DragController3D(arm, camera=view.camera, orbit=1)
