"""Interactive playgrounds: drag the target or any link of an arm with the mouse, in any notebook front end.

``Playground(chain)`` shows a 2D chain, its target and controls; ``Playground3D(chain)`` the
same for a 3D chain, with ray picking and a view that turns when you drag empty space. In a
Jupyter kernel with ``anywidget`` installed (JupyterLab, Notebook 7, VS Code, hosted notebooks
with standard widgets) the canvas is live; elsewhere (nbconvert, the HTML course, a plain
Python session) a playground shows a static picture and one line saying how to get the live
one. It never raises for lack of a front end.

The whole pipeline runs here, in Python, for every mouse event: the browser's pixel is
turned into window coordinates (:func:`course.picking.camera.window_from_top_left`), the controller
(:mod:`course.interactive.controllers`) casts the ray through it (``ray_through_pixel``), picks, moves the
grabbed point parallel to the screen (``drag_in_screen_plane``) and solves from the previous
pose; then :mod:`course.interactive.display` projects the arm with the view's camera (:mod:`course.interactive.views`)
into a display list of a few hundred bytes, which :mod:`course.interactive.canvas` sends to the browser
to draw. The browser never solves, picks or projects.

>>> from course import planar_chain
>>> pg = Playground(planar_chain([1.0, 0.8, 0.5]), interactive=False)
>>> pg.interactive
False
>>> pg.controller.press(pg.controller.end_point, tolerance=0.1)
'target'
>>> pg.controller.drag([1.0, 1.2]); pg.controller.release()
>>> pg.readout.text().startswith("target (1.000, 1.200)")
True
>>> "image/png" in pg._repr_mimebundle_()
True
>>> pg.close()
"""

from __future__ import annotations

import base64
import html

import numpy as np

from course._validate import _short, as_finite, as_flag, as_int, as_q, as_scalar, as_text, check_magnitude
from course.interactive import display
from course.interactive.controllers import DEFAULT_MAX_STEP, DragController2D, DragController3D
from course.interactive.views import OrbitView, PlaneView
from course.kinematics.chain import MAX_MAGNITUDE, Chain
from course.picking.camera import window_from_top_left

__all__ = ["Playground", "Playground3D", "has_interactive_front_end", "HINT", "MAX_ITERATIONS"]

#: Most solver iterations a playground runs for one mouse event (``iterations``) or on release
#: (``settle_iterations``): more would freeze the kernel during a drag.
MAX_ITERATIONS = 10_000

HINT = ("Static figure: to drag the arm, open this notebook in JupyterLab, Notebook 7 or VS Code with "
        "`pip install -e '.[lab]'` (anywidget) and run this cell again.")


def has_interactive_front_end() -> bool:
    """True inside a Jupyter kernel where ipywidgets and anywidget can be imported.

    >>> has_interactive_front_end()   # doctests run outside a kernel
    False
    """
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    ip = get_ipython()
    if ip is None or getattr(ip, "kernel", None) is None:
        return False
    try:
        import anywidget  # noqa: F401
        import ipywidgets  # noqa: F401
    except ImportError:
        return False
    return True


def _close_tree(widget) -> None:
    """Close ``widget`` and its children only (``Widget.close_all`` would close every widget)."""
    stack = [widget]
    while stack:
        w = stack.pop()
        stack.extend(getattr(w, "children", ()))
        w.close()


def canvas_size(figsize, dpi) -> tuple:
    """``figsize * dpi`` as whole pixels ``(width, height)``, each 100..4000.

    >>> canvas_size((5.0, 4.0), 100)
    (500, 400)
    """
    with np.errstate(over="ignore"):  # an overflow is refused below
        size = as_finite(figsize, "figsize", shape=(2,)) * as_scalar(dpi, "dpi", positive=True)
    if not np.all(np.isfinite(size)) or np.any(size < 100) or np.any(size > 4000):
        raise ValueError(f"figsize * dpi must be a canvas of 100..4000 pixels a side, got figsize={figsize!r}, "
                         f"dpi={dpi!r}")
    return tuple(int(round(v)) for v in size)


class _CanvasApp:
    """A controller shown on the geometry canvas: drawing, pointer events, snapshot, static fallback.

    Subclasses set ``view`` and ``controller`` (with ``press_px``, ``drag_px``, ``release_px`` and
    ``observe``), then call :meth:`_start`; they give ``_background_items``, ``_chain_items``,
    ``readout_text`` and, when live, ``_build_controls``.
    """

    def _start(self, interactive, title):
        self.interactive = has_interactive_front_end() if interactive is None else as_flag(interactive, "interactive")
        self.title = as_text(title, "title", optional=True)
        self._background = None
        self._in_pointer_event = False
        self._changed = False
        self.canvas = None
        self.controls = None
        self._controls = {}
        self.closed = False
        self.controller.observe(self._on_change)
        if self.interactive:
            self._build_canvas()
            self._build_controls()

    # -- what is drawn ------------------------------------------------------------------------------
    def background(self) -> list:
        """The display list of the still part (grid, base, ...), recomputed after the view changes."""
        if self._background is None:
            items = self._background_items()
            if self.title:
                items.append(["text", "axis_label", [6.0, 14.0], self.title])
            self._background = items
        return self._background

    def items(self) -> list:
        """The display list of the moving part for the current state."""
        return self._chain_items()

    def snapshot(self) -> dict:
        """Everything the canvas shows now: ``background``, ``items`` and ``readout``."""
        return {"background": self.background(), "items": self.items(), "readout": self.readout_text()}

    # -- events ---------------------------------------------------------------------------------------
    def _on_change(self, _controller, what):
        if what == "view":
            self._background = None
        if self._in_pointer_event:
            self._changed = True  # answered by one frame when the event is handled
            return
        self._redraw()
        self._after_change(what)

    def _after_change(self, what):
        """What else a change outside a pointer event updates (the controls)."""

    def _redraw(self):
        """Put the current picture in the canvas' synced snapshot (after code or a control changed things)."""
        if self.canvas is not None and not self.closed:
            self.canvas.snapshot = self.snapshot()

    def _on_pointer(self, event):
        """One pointer message from the browser: pixels -> controller -> one frame back (acknowledging it)."""
        if self.closed:
            return
        x, y = window_from_top_left(event.x, event.y, self.view.size[1])  # OpenGL counts y from the bottom
        background = self._background
        ctl = self.controller
        self._in_pointer_event, self._changed = True, False
        try:
            if event.event == "down":
                if event.button == 0:
                    ctl.press_px(x, y)
            elif event.event == "move":
                ctl.drag_px(x, y)
            else:
                ctl.release_px(x, y)
        finally:
            self._in_pointer_event = False
        if self._changed:
            bg = self.background()
            self.canvas.send_frame(ack=event.seq, items=self.items(), readout=self.readout_text(),
                                   background=bg if bg is not background else None)
        else:
            self.canvas.send_frame(ack=event.seq)
        if event.event == "up":
            self._redraw()
            self._after_change("release")

    def _build_canvas(self):
        from course.interactive.canvas import GeometryCanvas

        w, h = self._canvas_size()
        self.canvas = GeometryCanvas(width=w, height=h, styles=self._styles(), snapshot=self.snapshot())
        self.canvas.on_pointer(self._on_pointer)

    def _styles(self) -> dict:
        return display.STYLES

    def _canvas_size(self) -> tuple:
        """``(width, height)`` of the canvas, pixels: the view's (an app showing several panels makes it wider)."""
        return self.view.size

    # -- display ----------------------------------------------------------------------------------------
    def png(self) -> bytes:
        """The current picture as PNG bytes, drawn by matplotlib from the same display lists."""
        from course.interactive.snapshot import png_of

        return png_of(self.background(), self.items(), size=self._canvas_size(), styles=self._styles())

    def _repr_mimebundle_(self, include=None, exclude=None):
        png = base64.b64encode(self.png()).decode("ascii")
        if self.interactive and self.controls is not None and not self.closed:
            bundle = dict(self.controls._repr_mimebundle_(include=include, exclude=exclude) or {})
            bundle["image/png"] = png  # what an export without widget state falls back to
            bundle["text/plain"] = self.readout_text()
            return bundle
        html_ = (f'<div class="course-playground-static"><img src="data:image/png;base64,{png}"/>'
                 f'<div><code>{html.escape(self.readout_text())}</code></div><div><code>{HINT}</code></div></div>')
        return {"text/html": html_, "image/png": png, "text/plain": HINT}

    def close(self):
        """Close the canvas and the controls and drop every callback; later events are ignored."""
        if self.closed:
            return
        self.closed = True
        self.controller.close()
        if self.controls is not None:
            _close_tree(self.controls)
        if self.canvas is not None:
            self.canvas.close()
        self._controls = {}


class _PlaygroundBase(_CanvasApp):
    """Shared by Playground and Playground3D: view, controller, drawing, canvas, controls, display."""

    _dim = 2
    _usage = ("Drag the target (red cross) or any link; click empty space to move the target there. "
              "FK mode: one slider per joint.")

    def __init__(self, chain, method="pinv", *, q0=None, target=None, max_step=DEFAULT_MAX_STEP, iterations=None,
                 settle_iterations=300, limits=True, q_pref=None, weights=None, tol=1e-6, rcond=1e-3,
                 show_singular_values=True, show_manipulability=False, show_workspace=False, show_limits=True,
                 figsize=(5.0, 5.0), dpi=100, interactive=None, title=None):
        if not isinstance(chain, Chain):
            raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
        if chain.dim != self._dim:
            raise ValueError(f"{type(self).__name__} needs a {self._dim}D chain, got a {chain.dim}D chain")
        _check_options(chain, method, q0, target, iterations, settle_iterations, limits, q_pref)
        self.chain = chain
        self.show_singular_values = as_flag(show_singular_values, "show_singular_values")
        self.show_manipulability = as_flag(show_manipulability, "show_manipulability")
        self.show_limits = as_flag(show_limits, "show_limits")
        show_workspace = as_flag(show_workspace, "show_workspace")
        self.manipulability_scale = 0.3
        self.view = self._make_view(chain, canvas_size(figsize, dpi))
        self._workspace = display.workspace_points(chain) if show_workspace else None
        self.controller = self._make_controller(chain, q0, target, method=method, max_step=max_step,
                                                iterations=iterations, settle_iterations=settle_iterations,
                                                tol=tol, rcond=rcond, limits=limits, q_pref=q_pref,
                                                weights=weights)
        self._sliders = []
        self._start(interactive, title)

    # -- overridden by the 3D playground --------------------------------------------------------------
    def _make_view(self, chain, size):
        return PlaneView.around(chain, size=size)

    def _make_controller(self, chain, q0, target, **options):
        return DragController2D(chain, q0, target, camera=self.view.camera, **options)

    def _background_items(self) -> list:
        return display.background_2d(self.view, workspace=self._workspace)

    def _chain_items(self) -> list:
        return display.chain_items_2d(self.controller, self.view, show_limits=self.show_limits,
                                      show_manipulability=self.show_manipulability,
                                      manipulability_scale=self.manipulability_scale)

    @property
    def readout(self):
        """The controller's current :class:`course.interactive.controllers.Readout`."""
        return self.controller.readout()

    def readout_text(self) -> str:
        """The readout line, with or without the singular values as the checkbox says."""
        return self.readout.text(singular_values=self.show_singular_values)

    def _after_change(self, what):
        if what in ("reset", "mode", "release") and self.controller.fk_mode:
            self._sync_sliders()

    def _build_controls(self):
        import ipywidgets as W

        from course.kinematics.solvers import METHODS

        ctl = self.controller
        self._iterations_set = ctl._iterations is not None
        full = W.Layout(width="auto")
        self._message = W.Label(self._usage)
        self._message.add_class("course-hint")
        method = W.Dropdown(options=list(METHODS), value=ctl.method, description="method", layout=full)
        step = W.FloatSlider(value=float(np.degrees(ctl.max_step)), min=0.1, max=30.0, step=0.1,
                             description="max step (°)", readout_format=".1f", continuous_update=False)
        its = W.IntSlider(value=ctl.iterations, min=1, max=200, description="iter./event", continuous_update=False)
        limits = W.Checkbox(value=ctl.limits, description="joint limits", indent=False)
        sv = W.Checkbox(value=self.show_singular_values, description="singular values of J", indent=False)
        ell = W.Checkbox(value=self.show_manipulability, description="manipulability ellipse", indent=False)
        pref = W.Checkbox(value=ctl.q_pref is not None, description="null-space preference (ghost = Qpref)",
                          indent=False)
        pref_here = W.Button(description="Qpref := this pose", layout=full)
        n = self.chain.n
        w0 = ctl.weights if ctl.weights is not None else np.ones(n)
        weights = [W.FloatSlider(value=float(w0[i]), min=0.0, max=1.0, step=0.05, description=f"w {name}",
                                 continuous_update=False) for i, name in enumerate(self.chain.names)]
        fk = W.ToggleButton(value=False, description="FK mode (sliders)", icon="sliders")
        reset = W.Button(description="reset", icon="undo")
        self._sliders = [self._joint_slider(W, i) for i in range(n)]
        sliders_box = W.VBox(self._sliders, layout=W.Layout(display="none"))
        self._q_pref_saved = ctl.q_pref if ctl.q_pref is not None else ctl.q.copy()

        def on_method(change):
            ctl.method = change["new"]
            if not self._iterations_set:  # follow the method's own default until the user sets it
                self._syncing = True
                its.value = ctl.iterations
                self._syncing = False

        def on_step(change):
            ctl.max_step = np.radians(change["new"])

        def on_its(change):
            if not getattr(self, "_syncing", False):
                self._iterations_set = True
                ctl.iterations = change["new"]

        def on_limits(change):
            ctl.set_limits(change["new"])

        def on_sv(change):
            self.show_singular_values = change["new"]
            self._redraw()

        def on_ell(change):
            self.show_manipulability = change["new"]
            self._redraw()

        def on_pref(change):
            ctl.q_pref = self._q_pref_saved if change["new"] else None
            self._redraw()

        def on_pref_here(_button):
            self._q_pref_saved = ctl.q.copy()
            if ctl.q_pref is not None:
                ctl.q_pref = self._q_pref_saved
            self._redraw()

        def on_weight(_change):
            ctl.weights = np.array([s.value for s in weights])

        def on_fk(change):
            ctl.set_fk_mode(change["new"])
            sliders_box.layout.display = "flex" if change["new"] else "none"
            self._sync_sliders()

        method.observe(on_method, "value")
        step.observe(on_step, "value")
        its.observe(on_its, "value")
        limits.observe(on_limits, "value")
        sv.observe(on_sv, "value")
        ell.observe(on_ell, "value")
        pref.observe(on_pref, "value")
        pref_here.on_click(on_pref_here)
        for s in weights:
            s.observe(on_weight, "value")
        fk.observe(on_fk, "value")
        reset.on_click(lambda _b: ctl.reset())
        self._controls = {"method": method, "max_step": step, "iterations": its, "limits": limits,
                          "singular_values": sv, "manipulability": ell, "preference": pref,
                          "preference_here": pref_here, "weights": weights, "fk": fk, "reset": reset}
        pref_box = W.Accordion(children=[W.VBox([pref, pref_here, *weights])], titles=("null-space preference",))
        pref_box.selected_index = None
        panel = W.VBox([method, step, its, limits, sv, ell, pref_box, W.HBox([fk, reset]), sliders_box],
                       layout=W.Layout(min_width="300px"))
        self.controls = W.VBox([W.HBox([self.canvas, panel]), self._message])

    def _joint_slider(self, W, i):
        chain, ctl = self.chain, self.controller
        lo, hi = chain.limits[i]
        if chain.joints[i].is_revolute:
            lo_d = np.degrees(lo) if np.isfinite(lo) else -180.0
            hi_d = np.degrees(hi) if np.isfinite(hi) else 180.0
            s = W.FloatSlider(value=float(np.clip(np.degrees(ctl.q[i]), lo_d, hi_d)), min=lo_d, max=hi_d, step=0.5,
                              description=f"{chain.names[i]} (°)", readout_format=".1f")
            to_q = np.radians
        else:
            r = chain.reach
            s = W.FloatSlider(value=float(ctl.q[i]), min=lo if np.isfinite(lo) else -r,
                              max=hi if np.isfinite(hi) else r, step=0.01, description=chain.names[i],
                              readout_format=".2f")
            to_q = float

        def on_change(change):
            if not getattr(self, "_syncing", False) and ctl.fk_mode:
                ctl.set_joint(i, to_q(change["new"]))

        s.observe(on_change, "value")
        return s

    def _sync_sliders(self):
        self._syncing = True
        try:
            for i, s in enumerate(self._sliders):
                v = self.controller.q[i]
                v = np.degrees(v) if self.chain.joints[i].is_revolute else v
                s.value = float(np.clip(v, s.min, s.max))
        finally:
            self._syncing = False

    def pixel_info(self) -> dict:
        """Where things are on the canvas, in CSS pixels from its top-left corner, as now drawn.

        ``end``, ``target`` and ``links`` (the middle of each link); ``empty``, a point of the
        canvas away from the arm; ``size`` of the canvas; for 2D playgrounds also ``affine``,
        the 2 x 3 matrix taking world ``(x, y, 1)`` to those pixels. For tests that drive the
        canvas with a real mouse.
        """
        place = display.Placer(self.view.camera()).place
        P = self.controller.joint_positions
        px = place(np.vstack([P[-1], self.controller.target, (P[:-1] + P[1:]) / 2]))
        w, h = self.view.size
        info = {"end": px[0].tolist(), "target": px[1].tolist(), "links": px[2:].tolist(),
                "empty": [0.06 * w, 0.06 * h], "size": [w, h]}
        if self.chain.dim == 2:
            o, ex, ey = place([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
            info["affine"] = np.c_[ex - o, ey - o, o].tolist()
        return info

    def close(self):
        super().close()
        self._sliders = []


def _check_options(chain, method, q0, target, iterations, settle_iterations, limits, q_pref):
    """What the controller does not check itself, or checks only when it first uses it."""
    from course.kinematics.solvers import MAX_DISTANCE, METHODS

    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {_short(method)}")
    if iterations is not None:
        as_int(iterations, "iterations", minimum=1, maximum=MAX_ITERATIONS)
    as_int(settle_iterations, "settle_iterations", maximum=MAX_ITERATIONS)
    as_flag(limits, "limits")
    for name, value, bound in (("q0", q0, MAX_MAGNITUDE), ("q_pref", q_pref, MAX_DISTANCE)):
        if value is not None:
            check_magnitude(as_q(value, chain.n, name, batch=False), name, bound)
    if target is not None:
        check_magnitude(as_finite(target, "target", shape=(chain.dim,)), "target", MAX_DISTANCE)


class Playground(_PlaygroundBase):
    """Drag the target or any link of a 2D chain; every solver of :data:`course.kinematics.solvers.METHODS`.

    Parameters
    ----------
    chain : Chain
        A 2D chain.
    method : str
        Initial solver, a key of METHODS (the dropdown offers all of them).
    q0, target
        Initial pose (radians, lengths) and target; ``reset`` returns to them.
    max_step : float
        Largest joint change per iteration, RADIANS (the slider shows degrees).
    iterations, settle_iterations : int
        Solver iterations per mouse motion (>= 1, None: the method's default), and on release
        (>= 0); at most :data:`MAX_ITERATIONS`.
    limits : bool
        Enforce the chain's joint limits (arcs drawn; a joint on a limit turns red).
    q_pref, weights
        Null-space preference and its per-joint weights (ghost drawn at ``q_pref``).
    show_singular_values, show_manipulability, show_workspace, show_limits : bool
        Readouts and overlays.
    figsize, dpi
        Canvas size: ``figsize * dpi`` pixels (inches and dots per inch, as matplotlib's).
    interactive : bool, optional
        Force the live (anywidget) or static version; by default live exactly when running
        in a Jupyter kernel where anywidget can be imported.
    title : str, optional

    Press on the target (or the end point) and drag: the arm follows, solving from its
    previous pose. Press on a link and drag: that point of the link follows the mouse.
    Click on empty space: the target moves there.
    """


class Playground3D(_PlaygroundBase):
    """The same on a 3D chain, picked with the ray under the mouse; drag empty space to turn the view.

    Links and the target are dragged parallel to the screen plane. The view (an
    :class:`course.interactive.views.OrbitView`: ``gluLookAt`` + ``gluPerspective``) shows the arm's whole
    reach, the ground grid (z = the base's height), the world axes at the base, each joint's
    axis, the arm's shadow, the limit arcs and, on demand, the manipulability ellipsoid; depth
    is shown by drawing far things first and near ones bigger. Parameters are those of
    :class:`Playground`.
    """

    _dim = 3
    _usage = ("Drag the target (red cross) or any link, parallel to the screen; drag empty space to turn "
              "the view. FK mode: one slider per joint.")

    def _make_view(self, chain, size):
        return OrbitView.around(chain, size=size)

    def _make_controller(self, chain, q0, target, **options):
        return DragController3D(chain, q0, target, camera=self.view.camera, orbit=self.view.orbit, **options)

    def _background_items(self) -> list:
        return display.background_3d(self.view, ground_z=float(self.chain.base[2, 3]))

    def _chain_items(self) -> list:
        return display.chain_items_3d(self.controller, self.view, show_limits=self.show_limits,
                                      show_manipulability=self.show_manipulability,
                                      manipulability_scale=self.manipulability_scale,
                                      ground_z=float(self.chain.base[2, 3]))
