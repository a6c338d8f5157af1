"""Controllers that turn mouse presses, motions and releases into picks and solver calls.

They are plain classes: the widgets of :mod:`course.interactive.widgets` feed them the pointer events
of the browser canvas in window pixels (``press_px``, ``drag_px``, ``release_px``), the tests
drive them with synthesised events, and a notebook may drive them directly in world
coordinates (``press``, ``drag``, ``release``). Nothing here imports matplotlib or
ipywidgets. The pixel path is the lecture's: pixel -> ``ray_through_pixel`` -> pick ->
``drag_in_screen_plane`` -> ``solve`` from the previous pose, with the camera of a
:mod:`course.interactive.views` view. Adapters for matplotlib figures (``connect``) only read the
attributes a matplotlib ``MouseEvent`` has (``x``, ``y``, ``xdata``, ``ydata``, ``inaxes``,
``button``, ``buttons``).

A drag solves from the previous pose (continuity), a few iterations per event, so the arm
follows the mouse live; a release settles the solve with more iterations.

>>> import numpy as np
>>> from course import planar_chain
>>> ctl = DragController2D(planar_chain([1.0, 1.0]), q0=[0.3, 0.6])
>>> ctl.press(ctl.end_point, tolerance=0.1)            # press on the end: drag the target
'target'
>>> ctl.drag([1.2, 0.9]); ctl.release()
>>> bool(np.linalg.norm(ctl.end_point - [1.2, 0.9]) < 1e-3)
True
>>> ctl.press(ctl.chain.point_on_link(ctl.q, 0, 0.5), tolerance=0.05)   # middle of link 0
'link'
>>> ctl.grab.link
(0, 0.5)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from course._validate import as_finite, as_q, as_scalar
from course.kinematics.chain import Chain
from course.kinematics.solvers import DEFAULT_MAX_STEP, METHODS, solve
from course.picking import (
    axes3d_camera,
    chain_scene,
    closest_on_segments,
    drag_in_screen_plane,
    hit_link,
    intersect_sphere,
    pick,
    ray_through_pixel,
)

__all__ = ["Grab", "Readout", "DragController2D", "DragController3D", "plane_point_under_pixel"]

LEFT = 1  # matplotlib's MouseButton.LEFT == 1
#: Solver iterations per motion event for the Jacobian methods and for the sweeps (CCD, FABRIK).
JACOBIAN_ITERATIONS = 25
SWEEP_ITERATIONS = 5


@dataclass(frozen=True)
class Grab:
    """What a press picked: ``kind`` is ``"target"``, ``"link"`` or ``"view"`` (a 3D view being turned).

    ``link`` is ``(i, s)``: the point at fraction ``s`` of link ``i`` (for ``"link"``);
    ``offset`` is added to the mouse position to get the goal of the grabbed point, so
    the grabbed point does not jump to the cursor.
    """

    kind: str
    link: tuple | None = None
    offset: np.ndarray | None = None


@dataclass(frozen=True)
class Readout:
    """What the playground shows after each event.

    ``point`` is the point being solved for (the end point, or the pulled point of a
    link) and ``error`` its distance to its goal; ``singular_values`` are those of that point's
    Jacobian ``J``; ``manipulability`` is ``sqrt(det(J J^T))``; ``on_limit`` flags the
    joints sitting on a limit.
    """

    mode: str
    grabbed: str
    target: tuple
    end: tuple
    point: tuple
    error: float
    iterations: int
    reason: str
    success: bool
    singular_values: tuple
    manipulability: float
    on_limit: tuple

    def text(self, *, singular_values: bool = True) -> str:
        """One line for a label: positions, error, iterations, reason (and singular values).

        >>> r = Readout("ik", "target", (1.0, 0.5), (0.99, 0.5), (0.99, 0.5), 0.01, 3, "max_iter", False,
        ...             (1.2, 0.3), 0.36, (False, False))
        >>> r.text()
        'target (1.000, 0.500) | end (0.990, 0.500) | error 0.0100 | 3 it | max_iter | s = 1.2, 0.3'
        """
        def fmt(p):
            return "(" + ", ".join(f"{v:.3f}" for v in p) + ")"

        line = (f"target {fmt(self.target)} | end {fmt(self.end)} | error {self.error:.4f} | "
                f"{self.iterations} it | {self.reason}")
        if self.grabbed not in ("", "target"):
            line = f"{self.grabbed} {fmt(self.point)} | " + line
        if singular_values and self.singular_values:
            line += " | s = " + ", ".join(f"{v:.3g}" for v in self.singular_values)
        return line


class _Observable:
    """Listeners called after every change, until :meth:`close`."""

    def __init__(self):
        self.closed = False
        self._listeners: list[Callable] = []

    def observe(self, callback: Callable) -> None:
        """Call ``callback(controller, what)`` after every change (``what`` names it)."""
        self._listeners.append(callback)

    def _notify(self, what: str) -> None:
        if self.closed:
            return
        for cb in list(self._listeners):
            cb(self, what)

    def close(self) -> None:
        """Stop reacting: every later event is ignored (the figure was closed)."""
        self.closed = True
        self._listeners.clear()


class _Controller(_Observable):
    """State and solver calls shared by the 2D and 3D controllers (world coordinates)."""

    def __init__(self, chain, q0=None, target=None, *, method="pinv", max_step=DEFAULT_MAX_STEP, iterations=None,
                 settle_iterations=300, tol=1e-6, rcond=1e-3, limits=True, q_pref=None, weights=None,
                 pick_radius=None):
        if not isinstance(chain, Chain):
            raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
        super().__init__()
        self.chain = chain
        self._methods = METHODS
        q0 = np.zeros(chain.n) if q0 is None else as_q(q0, chain.n, "q0", batch=False)
        self._q0 = q0.copy()
        self.q = q0.copy()
        self._target0 = None if target is None else as_finite(target, "target", shape=(chain.dim,))
        self.target = self.end_point if self._target0 is None else self._target0.copy()
        self.method = method
        self.max_step = max_step
        self.iterations = iterations
        self.settle_iterations = int(settle_iterations)
        self.tol = as_scalar(tol, "tol", positive=True)
        self.rcond = as_scalar(rcond, "rcond", nonnegative=True)
        self.limits = bool(limits)
        self.q_pref = q_pref
        self.weights = weights
        self.pick_radius = (0.06 * chain.reach if pick_radius is None
                            else as_scalar(pick_radius, "pick_radius", positive=True))
        self.fk_mode = False
        self.grab: Grab | None = None
        self.goal = None  # where the grabbed point is being pulled, world coordinates
        self.result = None
        self.message = ""
        self._last = (None, None)  # the last finished drag: (grab, goal)
        self.events = 0
        if self.limits:
            self.q = self._clip(self.q)

    # -- options, checked when set ---------------------------------------------------------
    @property
    def method(self) -> str:
        """Name of the solver, a key of :data:`course.kinematics.solvers.METHODS`."""
        return self._method

    @method.setter
    def method(self, name):
        if name not in self._methods:
            raise ValueError(f"method must be one of {sorted(self._methods)}, got {name!r}")
        self._method = name

    @property
    def max_step(self) -> float:
        """Largest joint change per iteration, radians."""
        return self._max_step

    @max_step.setter
    def max_step(self, value):
        self._max_step = as_scalar(value, "max_step", positive=True)

    @property
    def iterations(self) -> int:
        """Solver iterations per motion event; None (the default) chooses per method.

        One iteration of a sweep method (CCD, FABRIK) moves every joint once, so those get
        :data:`SWEEP_ITERATIONS` per event and the Jacobian methods :data:`JACOBIAN_ITERATIONS`.
        """
        if self._iterations is not None:
            return self._iterations
        kind = getattr(self._methods[self.method], "kind", "jacobian")
        return SWEEP_ITERATIONS if kind == "sweep" else JACOBIAN_ITERATIONS

    @iterations.setter
    def iterations(self, value):
        if value is None:
            self._iterations = None
            return
        if isinstance(value, bool) or not isinstance(value, (int, np.integer, float)) or int(value) != value \
                or value < 1:
            raise ValueError(f"iterations must be an integer >= 1 or None, got {value!r}")
        self._iterations = int(value)

    @property
    def q_pref(self):
        """Preferred pose ``(n,)`` projected on the null space, or None."""
        return self._q_pref

    @q_pref.setter
    def q_pref(self, value):
        self._q_pref = None if value is None else as_q(value, self.chain.n, "q_pref", batch=False)

    @property
    def weights(self):
        """Per-joint weights ``(n,)`` of the preference (or of the step), or None."""
        return self._weights

    @weights.setter
    def weights(self, value):
        if value is None:
            self._weights = None
            return
        w = as_finite(value, "weights", shape=(self.chain.n,))
        if np.any(w < 0):
            raise ValueError(f"weights must be >= 0, got {w.tolist()}")
        self._weights = w

    def set_limits(self, on: bool) -> None:
        """Turn joint limits on or off; turning them on clips the pose into its limits."""
        self.limits = bool(on)
        if self.limits:
            self.q = self._clip(self.q)
        self._notify("limits")

    def close(self) -> None:
        """Stop reacting: every later event is ignored (the figure was closed)."""
        super().close()
        self.grab = None

    # -- geometry --------------------------------------------------------------------------
    @property
    def end_point(self) -> np.ndarray:
        """f(q), the end point of the current pose."""
        return self.chain.end_point(self.q)

    @property
    def joint_positions(self) -> np.ndarray:
        """``(n+1, d)`` joints and end point of the current pose."""
        return self.chain.joint_positions(self.q)

    def _clip(self, q):
        lim = self.chain.limits
        return np.clip(q, lim[:, 0], lim[:, 1])

    def on_limit(self, *, tol: float = 1e-9) -> np.ndarray:
        """``(n,)`` bool: joints sitting on (or beyond) one of their limits."""
        lim = self.chain.limits
        return (self.q <= lim[:, 0] + tol) | (self.q >= lim[:, 1] - tol)

    # -- actions in world coordinates --------------------------------------------------------
    def _solve(self, goal, max_iter: int) -> None:
        link = self.grab.link if self.grab is not None and self.grab.kind == "link" else None
        note = ""
        q_pref, weights = self.q_pref, self.weights
        if q_pref is not None and not getattr(self._methods[self.method], "preference", True):
            q_pref = weights = None
            note = f"({self.method} has no null-space preference)"
        if q_pref is None:
            weights = None  # weights weigh the pull toward q_pref: nothing without it
        try:
            res = solve(self.chain, goal, self.q, method=self.method, tol=self.tol, max_iter=max_iter,
                        max_step=self.max_step, rcond=self.rcond, limits=self.limits, q_pref=q_pref,
                        weights=weights, link=link, record_history=False)
        except (ValueError, NotImplementedError) as exc:  # e.g. fabrik on a chain with prismatic joints
            self.message = f"{self.method}: {exc}"
            return
        self.message = note
        self.result = res
        self.q = np.array(res.q, dtype=float)
        if link is not None:
            self.target = self.end_point  # the end rides along; the target stays on it

    def set_target(self, xy, *, settle: bool = True) -> None:
        """Move the target to ``xy`` and solve from the current pose."""
        xy = as_finite(xy, "target", shape=(self.chain.dim,))
        self.target = xy
        self._last = (None, None)
        if not self.fk_mode:
            self._solve(xy, self.settle_iterations if settle else self.iterations)
        self._notify("target")

    def drag(self, xy) -> None:
        """The mouse moved to ``xy`` (world) with a grab held: pull the grabbed point there."""
        if self.closed or self.grab is None:
            return
        xy = np.asarray(xy, dtype=float)
        if xy.shape != (self.chain.dim,) or not np.all(np.isfinite(xy)):
            return
        self._pull(xy + self.grab.offset)

    def _pull(self, goal) -> None:
        """Solve for the grabbed point at ``goal`` (world), a few iterations from the current pose."""
        self.events += 1
        self.goal = goal
        if self.grab.kind == "target":
            self.target = goal
        self._solve(goal, self.iterations)
        self._notify("drag")

    def release(self) -> None:
        """End the drag, settling the solve so the grabbed point reaches its goal if it can."""
        if self.closed or self.grab is None:
            return
        if self.grab.kind != "view":
            if self.goal is not None:
                self._solve(self.goal, self.settle_iterations)
            self._last = (self.grab, self.goal)  # the readout keeps reporting the finished drag
        self.grab = None
        self.goal = None
        self._notify("release")

    def release_px(self, x, y) -> None:
        """Release at window pixel ``(x, y)`` (the subclasses' ``drag_px`` pixels); it counts as a last motion."""
        if self.closed or self.grab is None:
            return
        last = getattr(self, "_last_px", None)
        if np.isfinite(x) and np.isfinite(y) and last is not None and (x, y) != tuple(last):
            self.drag_px(x, y)
        self.release()

    def reset(self) -> None:
        """Back to the initial pose and target; ends any drag and FK mode stays as it is."""
        self.q = self._clip(self._q0) if self.limits else self._q0.copy()
        self.target = self.end_point if self._target0 is None else self._target0.copy()
        self.grab = None
        self.goal = None
        self.result = None
        self.message = ""
        self._last = (None, None)
        self._notify("reset")

    def set_fk_mode(self, on: bool) -> None:
        """Forward-kinematics mode: the mouse does nothing, :meth:`set_joint` moves the joints."""
        self.fk_mode = bool(on)
        self.grab = None
        self._notify("mode")

    def set_joint(self, i: int, value: float) -> None:
        """Set joint ``i`` (radians or length), clipped to its limits when they are on; the target follows."""
        if not 0 <= int(i) < self.chain.n:
            raise ValueError(f"i must be a joint index in 0..{self.chain.n - 1}, got {i!r}")
        q = self.q.copy()
        q[int(i)] = as_scalar(value, "value")
        self.q = self._clip(q) if self.limits else q
        self.target = self.end_point
        self.result = None
        self._last = (None, None)
        self._notify("joint")

    def set_q(self, q) -> None:
        """Set the whole pose (clipped to the limits when they are on); the target follows."""
        q = as_q(q, self.chain.n, batch=False)
        self.q = self._clip(q) if self.limits else q
        self.target = self.end_point
        self.result = None
        self._last = (None, None)
        self._notify("joint")

    # -- readouts --------------------------------------------------------------------------
    def readout(self) -> Readout:
        """The current :class:`Readout`."""
        held = self.grab is not None and self.grab.kind != "view"  # turning the view reports the last drag
        grab, goal = (self.grab, self.goal) if held else self._last
        if grab is not None and grab.kind == "link":
            i, s = grab.link
            point, J = self.chain.point_and_jacobian_at(self.q, i, s)
            grabbed = f"link {i + 1} at {s:.2f}"
            goal = goal if goal is not None else point
        else:
            point, J = self.chain.end_point_and_jacobian(self.q)
            grabbed = "target" if grab is not None else ""
            goal = self.target
        sv = np.linalg.svd(J, compute_uv=False)
        manip = float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))
        res = self.result
        if self.fk_mode:
            mode, reason, its, ok = "fk", "forward kinematics", 0, True
        else:
            mode = "ik"
            reason = res.reason if res is not None else "ready"
            if self.message:
                reason = f"{reason} {self.message}" if res is not None else self.message
            its = int(res.iterations) if res is not None else 0
            ok = bool(res.success) if res is not None else True
        end = self.end_point
        return Readout(mode=mode, grabbed=grabbed, target=tuple(float(v) for v in self.target),
                       end=tuple(float(v) for v in end), point=tuple(float(v) for v in point),
                       error=float(np.linalg.norm(goal - point)),
                       iterations=its, reason=reason, success=ok,
                       singular_values=tuple(float(v) for v in sv), manipulability=manip,
                       on_limit=tuple(bool(b) for b in self.on_limit()) if self.limits else (False,) * self.chain.n)


def plane_point_under_pixel(x, y, camera) -> np.ndarray:
    """``(2,)`` the point of the plane z = 0 under window pixel ``(x, y)`` of ``camera = (modelview, projection,
    viewport)``: where the ray through the pixel meets the plane.

    >>> from course.interactive.views import PlaneView
    >>> plane_point_under_pixel(50.0, 50.0, PlaneView([0.0, 0.0], 1.0, size=(100, 100)).camera()).tolist()
    [0.0, 0.0]
    """
    ray = ray_through_pixel(x, y, *camera)
    dz = ray.direction[2]
    if abs(dz) < 1e-12:
        raise ValueError("the view looks along the plane z = 0: a pixel has no point on it")
    return (ray.origin - ray.origin[2] / dz * ray.direction)[:2]


class DragController2D(_Controller):
    """Drag the target or any point of a planar chain's links with the mouse.

    Parameters
    ----------
    chain : Chain
        A 2D chain.
    q0 : (n,) array_like, optional
        Initial pose (radians, lengths); zeros by default. :meth:`reset` returns to it.
    target : (2,) array_like, optional
        Initial target; the end point of ``q0`` by default.
    method : str
        A key of :data:`course.kinematics.solvers.METHODS`.
    max_step : float
        Largest joint change per solver iteration, radians.
    iterations : int, optional
        Solver iterations per motion event (None: 25 for the Jacobian methods, 5 sweeps for
        CCD and FABRIK); ``settle_iterations`` are run on release.
    tol, rcond, limits, q_pref, weights
        Passed to :func:`course.kinematics.solvers.solve`.
    pick_radius : float, optional
        How near (world units) a press must be to pick, when no axes are attached;
        with ``axes`` the radius is ``pixel_tolerance`` pixels.
    camera : callable, optional
        ``camera() -> (modelview, projection, viewport)`` of the view that window pixels come
        from (:meth:`course.interactive.views.PlaneView.camera`), for :meth:`press_px` and the other pixel methods.
    pixel_tolerance : float
        How near (pixels) a press must be to pick, with a camera or axes.
    axes : matplotlib axes, optional
        Events outside these axes are not presses; motions outside are mapped with its
        ``transData`` so a drag continues past the border.

    Presses: on the target or the end point drags the target; on a link pulls that point
    of the link (IK with ``link=(i, s)``, the links after it ride along); on empty space
    moves the target there (and drags it while the button is held).
    """

    def __init__(self, chain, q0=None, target=None, *, axes=None, camera=None, pixel_tolerance: float = 10.0,
                 **options):
        if isinstance(chain, Chain) and chain.dim != 2:
            raise ValueError(f"DragController2D needs a 2D chain, got a {chain.dim}D chain")
        if camera is not None and not callable(camera):
            raise TypeError(f"camera must be a callable returning (modelview, projection, viewport), got {camera!r}")
        super().__init__(chain, q0, target, **options)
        self.axes = axes
        self._camera = camera
        self.pixel_tolerance = as_scalar(pixel_tolerance, "pixel_tolerance", positive=True)
        self._press_px = self._last_px = self._anchor = None

    # -- window pixels (the browser canvas) ------------------------------------------------------
    def camera(self):
        """``(modelview, projection, viewport)`` of the view the window pixels come from."""
        if self._camera is None:
            raise ValueError("this DragController2D has no camera: pass camera=view.camera to use window pixels")
        return self._camera()

    def world_from_px(self, x, y) -> np.ndarray:
        """The point of the plane z = 0 under window pixel ``(x, y)``: where the ray through the pixel meets it."""
        return plane_point_under_pixel(x, y, self.camera())

    def press_px(self, x, y) -> str | None:
        """Press at window pixel ``(x, y)`` (y from the bottom): :meth:`press` at the world point under it."""
        if self.closed or self.fk_mode or not (np.isfinite(x) and np.isfinite(y)):
            return None
        xy = self.world_from_px(x, y)
        tolerance = float(np.linalg.norm(self.world_from_px(x + self.pixel_tolerance, y) - xy))
        kind = self.press(xy, tolerance=tolerance)
        if kind is not None:
            self._press_px, self._last_px, self._anchor = np.array([x, y], dtype=float), (x, y), self.goal.copy()
        return kind

    def drag_px(self, x, y) -> None:
        """The mouse moved to window pixel ``(x, y)``: the grabbed point moves with it (screen plane = z = 0)."""
        if self.closed or self.grab is None or self._anchor is None or not (np.isfinite(x) and np.isfinite(y)):
            return
        goal = drag_in_screen_plane(self._anchor, self._press_px, [x, y], *self.camera())
        self._last_px = (x, y)
        self._pull(goal)

    def release(self) -> None:
        super().release()
        self._press_px = self._last_px = self._anchor = None

    def pick(self, xy, *, tolerance=None) -> Grab | None:
        """What a press at ``xy`` (world) would grab, or None for empty space."""
        tol = self.pick_radius if tolerance is None else float(tolerance)
        xy = np.asarray(xy, dtype=float)
        zero = np.zeros(2)
        end = self.end_point
        d_target = np.linalg.norm(self.target - xy)
        d_end = np.linalg.norm(end - xy)
        if min(d_target, d_end) <= tol:
            if d_target <= d_end:
                return Grab("target", offset=self.target - xy)
            return Grab("target", offset=zero)  # the end point: the target jumps onto the mouse
        P = self.joint_positions
        dist, frac = closest_on_segments(np.stack([P[:-1], P[1:]], axis=1), xy)
        i = int(np.argmin(dist))
        s = round(float(frac[i]), 12)
        if dist[i] <= tol:
            if i == 0 and s * self.chain.lengths[0] <= 0.5 * tol:
                return None  # the base cannot be moved
            point = self.chain.point_on_link(self.q, i, s)
            return Grab("link", link=(i, s), offset=point - xy)
        return None

    def press(self, xy, *, tolerance=None) -> str | None:
        """Press at ``xy`` (world): pick, start a drag; returns the kind grabbed (``"target"`` for empty space)."""
        if self.closed or self.fk_mode:
            return None
        xy = np.asarray(xy, dtype=float)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            return None
        grab = self.pick(xy, tolerance=tolerance)
        if grab is None:  # empty space: the target jumps there
            grab = Grab("target", offset=np.zeros(2))
            self.grab = grab
            self.goal = xy.copy()
            self.target = xy.copy()
            self._solve(xy, self.iterations)
        else:
            self.grab = grab
            self.goal = xy + grab.offset
            if grab.kind == "target":
                self.target = self.goal
        self._notify("press")
        return grab.kind

    # -- matplotlib event adapters --------------------------------------------------------------
    def _tolerance(self):
        ax = self.axes
        if ax is None:
            return None
        x0, x1 = ax.get_xlim()
        width = ax.bbox.width
        return self.pixel_tolerance * abs(x1 - x0) / width if width > 0 else None

    def _event_xy(self, event):
        if event.xdata is not None and event.ydata is not None and (self.axes is None or event.inaxes is self.axes):
            return np.array([event.xdata, event.ydata], dtype=float)
        if self.axes is None or event.x is None or event.y is None:
            return None
        return np.asarray(self.axes.transData.inverted().transform((event.x, event.y)), dtype=float)

    def on_press(self, event) -> None:
        """matplotlib ``button_press_event`` handler; ignores other buttons and presses off the axes."""
        if self.closed or event.button != LEFT:
            return
        if self.axes is not None and event.inaxes is not self.axes:
            return
        if event.xdata is None or event.ydata is None:
            return
        self.press((event.xdata, event.ydata), tolerance=self._tolerance())

    def on_motion(self, event) -> None:
        """matplotlib ``motion_notify_event`` handler; a motion with no button held ends the drag."""
        if self.closed or self.grab is None:
            return
        buttons = getattr(event, "buttons", None)
        if buttons is not None and LEFT not in buttons:  # the release happened outside the figure
            self.release()
            return
        xy = self._event_xy(event)
        if xy is not None:
            self.drag(xy)

    def on_release(self, event) -> None:
        """matplotlib ``button_release_event`` handler (anywhere, even outside the axes).

        The release's position counts as a last motion: browsers' throttled mousemoves
        (ipympl keeps one per 33 ms) may have dropped the final one.
        """
        if self.closed or self.grab is None or event.button != LEFT:
            return
        xy = self._event_xy(event)
        if xy is not None and self.goal is not None and np.all(np.isfinite(xy)) \
                and not np.allclose(xy + self.grab.offset, self.goal, rtol=0.0, atol=1e-12):
            self.drag(xy)
        self.release()

    def connect(self, canvas) -> list:
        """Connect the three handlers to a matplotlib canvas; returns the connection ids."""
        return [canvas.mpl_connect("button_press_event", self.on_press),
                canvas.mpl_connect("motion_notify_event", self.on_motion),
                canvas.mpl_connect("button_release_event", self.on_release),
                canvas.mpl_connect("close_event", lambda _event: self.close())]


class DragController3D(_Controller):
    """Drag the target or any point of a 3D chain's links, picked with the ray under the mouse.

    Parameters are those of :class:`DragController2D`, plus:

    axes : mplot3d Axes3D, optional
        Where the chain is drawn; its camera (:func:`course.picking.axes3d_camera`) turns
        pixels into rays, and a successful pick stops its mouse rotation for this drag.
    camera : callable, optional
        ``camera() -> (modelview, projection, viewport)``, OpenGL-style, when there are no
        axes (:meth:`course.interactive.views.OrbitView.camera`, tests, other renderers).
    orbit : callable, optional
        ``orbit(dx_px, dy_px)`` turns the view (:meth:`course.interactive.views.OrbitView.orbit`): a press on
        empty space then grabs the view (``Grab("view")``) and motions turn it.
    pick_radius : float, optional
        Radius (world units) of the capsules around the links and of the sphere around the
        target used for picking; ``0.06 * chain.reach`` by default.

    A press casts the ray through the pixel and takes the nearest hit among the target,
    the end point and the links' capsules; the grabbed point is then moved parallel to the
    screen plane (:func:`course.picking.drag_in_screen_plane`), so it stays under the mouse.
    A press on empty space turns the view with ``orbit``, or else grabs nothing (on matplotlib
    axes, mplot3d rotates the view); the next press picks with the new camera.
    """

    def __init__(self, chain, q0=None, target=None, *, axes=None, camera=None, orbit=None, **options):
        if isinstance(chain, Chain) and chain.dim != 3:
            raise ValueError(f"DragController3D needs a 3D chain, got a {chain.dim}D chain")
        if axes is None and camera is None:
            raise ValueError("DragController3D needs axes (an Axes3D) or camera (a callable)")
        for name, f in (("camera", camera), ("orbit", orbit)):
            if f is not None and not callable(f):
                raise TypeError(f"{name} must be a callable, got {f!r}")
        super().__init__(chain, q0, target, **options)
        self.axes = axes
        self._camera = camera
        self._orbit = orbit
        self._rotation_disabled = False
        self._press_px = None
        self._last_px = None
        self._press_camera = None
        self._anchor = None

    def camera(self):
        """``(modelview, projection, viewport)`` of the current view."""
        return self._camera() if self._camera is not None else axes3d_camera(self.axes)

    def pick_px(self, x, y) -> Grab | None:
        """What a press at window pixel ``(x, y)`` (y from the bottom) would grab, or None."""
        ray = ray_through_pixel(x, y, *self.camera())
        r = self.pick_radius
        best, grab = np.inf, None
        for point in (self.target, self.end_point):
            t = intersect_sphere(ray, point, r)
            if t is not None and t < best:
                best, grab = t, Grab("target", offset=np.zeros(3))
        if grab is not None:
            return grab  # the target (or the end point) first, as in 2D
        hit = pick(chain_scene(self.chain, self.q, r), ray)
        if hit is not None:
            i, s = hit_link(hit)
            s = round(float(s), 12)
            if not (i == 0 and s * self.chain.lengths[0] <= 0.5 * r):  # the base cannot be moved
                grab = Grab("link", link=(i, s), offset=np.zeros(3))
        return grab

    def press_px(self, x, y) -> str | None:
        """Press at window pixel ``(x, y)``: pick and start a drag; returns the kind grabbed or None."""
        if self.closed or self.fk_mode:
            return None
        if not (np.isfinite(x) and np.isfinite(y)):
            return None
        grab = self.pick_px(x, y)
        if grab is None and self._orbit is None:
            return None
        self._last_px = (x, y)
        if grab is None:  # empty space: turn the view
            self.grab = Grab("view")
            self._notify("press")
            return "view"
        self.grab = grab
        self._press_px = np.array([x, y], dtype=float)
        self._press_camera = self.camera()
        if grab.kind == "target":
            dt = np.linalg.norm(self.target - self.end_point)
            # pressing on the end point with the target elsewhere: the target jumps onto the end
            ray = ray_through_pixel(x, y, *self._press_camera)
            t_target = intersect_sphere(ray, self.target, self.pick_radius)
            t_end = intersect_sphere(ray, self.end_point, self.pick_radius)
            if dt > 0 and (t_target is None or (t_end is not None and t_end < t_target)):
                self.target = self.end_point
            self._anchor = self.target.copy()
        else:
            self._anchor = self.chain.point_on_link(self.q, *grab.link)
        self.goal = self._anchor.copy()
        self._notify("press")
        return grab.kind

    def drag_px(self, x, y) -> None:
        """The mouse moved to pixel ``(x, y)``: the grabbed point moves parallel to the screen plane."""
        if self.closed or self.grab is None or not (np.isfinite(x) and np.isfinite(y)):
            return
        if self.grab.kind == "view":
            lx, ly = self._last_px
            self._last_px = (x, y)
            self._orbit(x - lx, y - ly)
            self._notify("view")
            return
        goal = drag_in_screen_plane(self._anchor, self._press_px, [x, y], *self._press_camera)
        self._last_px = (x, y)
        if np.all(np.isfinite(goal)):
            self.drag(goal)

    def release(self) -> None:
        super().release()
        self._press_px = self._press_camera = self._anchor = self._last_px = None
        if self._rotation_disabled:  # give the mouse back to mplot3d's rotation
            self._rotation_disabled = False
            self.axes.mouse_init()

    # -- matplotlib event adapters --------------------------------------------------------------
    def on_press(self, event) -> None:
        """``button_press_event``: a pick on the axes stops mplot3d's rotation for this drag."""
        if self.closed or event.button != LEFT or event.x is None or event.y is None:
            return
        if self.axes is not None and event.inaxes is not self.axes:
            return
        if self.press_px(event.x, event.y) is not None and self.axes is not None:
            self.axes.disable_mouse_rotation()  # Axes3D's own press handler ran first: stop it for this drag
            self._rotation_disabled = True

    def on_motion(self, event) -> None:
        """``motion_notify_event``: drag (anywhere on the canvas); no button held ends the drag."""
        if self.closed or self.grab is None:
            return
        buttons = getattr(event, "buttons", None)
        if buttons is not None and LEFT not in buttons:
            self.release()
            return
        if event.x is not None and event.y is not None:
            self.drag_px(event.x, event.y)

    def on_release(self, event) -> None:
        """``button_release_event`` (anywhere); its position counts as a last motion."""
        if self.closed or self.grab is None or event.button != LEFT:
            return
        if event.x is None or event.y is None:
            self.release()
        else:
            self.release_px(event.x, event.y)

    connect = DragController2D.connect
