"""Interactive playgrounds: drag the target or any link of an arm with the mouse in JupyterLab.

``Playground(chain)`` shows a 2D chain, its target and controls; ``Playground3D(chain)``
the same on 3D axes with ray picking. Run ``%matplotlib widget`` first (ipympl) to get the
interactive figure; without an interactive front end (the inline backend, nbval, an HTML
export) a playground shows a static figure and one line saying how to get the live one.
It never raises for lack of a front end.

The mouse logic lives in :mod:`course.controllers` (plain controllers the tests drive);
this module only wires a controller to a canvas, draws with minimal redraws (artists
updated in place and blitted), and builds the controls. It is the only module importing
ipywidgets and ipympl, and it imports them only when an interactive playground is built.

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
import io
import warnings

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from . import plotting
from .chain import Chain
from .controllers import DEFAULT_MAX_STEP, DragController2D, DragController3D

__all__ = ["Playground", "Playground3D", "ChainView", "has_interactive_front_end", "HINT"]

HINT = ("Static figure: to drag the arm, run `%matplotlib widget` (pip install ipympl) in JupyterLab, "
        "then run this cell again.")

GHOST_COLOR = "#7f7f7f"
GOAL_COLOR = "#ff7f0e"


def has_interactive_front_end() -> bool:
    """True inside a Jupyter kernel whose matplotlib backend is ipympl (``%matplotlib widget``).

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
    import matplotlib

    backend = str(matplotlib.get_backend()).lower()
    if "ipympl" not in backend and backend not in ("widget", "module://ipympl.backend_nbagg"):
        return False
    try:
        import ipympl  # noqa: F401
        import ipywidgets  # noqa: F401
    except ImportError:
        return False
    return True


def _ipympl_classes():
    """ipympl's Canvas and FigureManager, imported without switching the user's backend.

    Importing ipympl calls ``matplotlib.use("module://ipympl.backend_nbagg")``; a playground
    built with ``interactive=True`` under another backend must not change what
    ``plt.figure()`` gives afterwards.
    """
    import matplotlib

    before = matplotlib.rcParams._get("backend")  # without resolving (or switching) it
    from ipympl.backend_nbagg import Canvas, FigureManager

    if matplotlib.rcParams._get("backend") != before:
        if isinstance(before, str):
            matplotlib.use(before)  # also switches pyplot back if it was switched
        else:  # still "auto": nothing had chosen a backend yet
            matplotlib.rcParams._set("backend", before)
    return Canvas, FigureManager


class ChainView:
    """The artists of a playground, updated in place after every controller change.

    The chain, joints, target, limit arcs, pulled point and manipulability ellipse are
    "dynamic": after a change they are redrawn over a saved background of the axes and
    blitted, so a drag costs no full figure draw (``blit=True``). The background is saved
    again after any full draw (a resize, a view rotation, an option change).
    """

    def __init__(self, fig, ax, controller, *, blit: bool = True, show_limits: bool = True,
                 show_manipulability: bool = False, manipulability_scale: float = 0.3,
                 show_workspace: bool = False):
        self.fig, self.ax, self.ctl = fig, ax, controller
        chain = controller.chain
        self.blit = bool(blit)
        self.show_manipulability = bool(show_manipulability)
        self.manipulability_scale = float(manipulability_scale)
        self.show_limits = bool(show_limits)
        self._background = None
        self._capturing = False
        plotting.setup_axes(ax, chain)
        if show_workspace:
            plotting.draw_workspace(ax, chain, samples=2000)
        q = controller.q
        self.ghost = plotting.draw_chain(ax, chain, q if controller.q_pref is None else controller.q_pref,
                                         color=GHOST_COLOR, alpha=0.3, label="Qpref", zorder=1.5)
        self.arm = plotting.draw_chain(ax, chain, q, label="arm")
        self.target = plotting.draw_target(ax, controller.target)
        d = chain.dim
        (self.goal,) = ax.plot(*[[0.0]] * d, "o", ms=9, mfc="none", mec=GOAL_COLOR, mew=2, zorder=6,
                               label="pulled point")
        self.goal.set_visible(False)
        self.arcs = plotting.draw_limits(ax, chain, q) if d == 2 else []
        self.ellipse = plotting.draw_manipulability(ax, chain, q, scale=self.manipulability_scale) if d == 2 else None
        self.dynamic = [self.ghost["links"], self.ghost["joints"], *self.arcs, self.arm["links"],
                        self.arm["joints"], self.target, self.goal]
        if self.ellipse is not None:
            self.dynamic.append(self.ellipse)
        self.dynamic.sort(key=lambda a: a.get_zorder())  # blit in the order a full draw uses
        handles = [self.arm["links"], self.target] + ([self.ghost["links"]] if controller.q_pref is not None else [])
        ax.legend(handles=handles, loc="upper right", fontsize="small")
        self.update()
        self._cid = fig.canvas.mpl_connect("draw_event", self._on_draw)

    # -- background for blitting -----------------------------------------------------------
    def _on_draw(self, _event):
        if not self._capturing:
            self._background = None  # a full draw happened: the saved background may be stale

    def _capture(self):
        canvas = self.fig.canvas
        visible = [a.get_visible() for a in self.dynamic]
        self._capturing = True
        try:
            for a in self.dynamic:
                a.set_visible(False)
            FigureCanvasAgg.draw(canvas)  # render only, without sending a frame to the browser
            self._background = canvas.copy_from_bbox(self.fig.bbox)
        finally:
            for a, v in zip(self.dynamic, visible, strict=True):
                a.set_visible(v)
            self._capturing = False

    def refresh(self):
        """Show the updated artists: blit them over the background, or ask for a full draw."""
        canvas = self.fig.canvas
        if not self.blit or not hasattr(canvas, "copy_from_bbox"):
            canvas.draw_idle()
            return
        if self._background is None:
            self._capture()
        canvas.restore_region(self._background)
        for a in self.dynamic:
            if a.get_visible():
                if hasattr(a, "do_3d_projection"):  # mplot3d projects scatters in Axes3D.draw, not in their draw
                    a.do_3d_projection()
                self.ax.draw_artist(a)
        canvas.blit(self.fig.bbox)

    # -- artists -----------------------------------------------------------------------------
    def update(self):
        """Put every dynamic artist where the controller's state says."""
        ctl, chain = self.ctl, self.ctl.chain
        q = ctl.q
        plotting.update_chain(self.arm, chain, q, on_limit=ctl.on_limit() if ctl.limits else np.zeros(chain.n, bool))
        plotting.update_target(self.target, ctl.target)
        ghost_on = ctl.q_pref is not None
        for a in self.ghost.values():
            a.set_visible(ghost_on)
        if ghost_on:
            plotting.update_chain(self.ghost, chain, ctl.q_pref)
        grab = ctl.grab
        if grab is not None and grab.kind == "link" and ctl.goal is not None:
            plotting.update_target(self.goal, ctl.goal)
            self.goal.set_visible(True)
        else:
            self.goal.set_visible(False)
        if self.arcs:
            show = self.show_limits and ctl.limits
            for arc in self.arcs:
                arc.set_visible(show)
            if show:
                plotting.update_limits(self.arcs, chain, q)
        if self.ellipse is not None:
            self.ellipse.set_visible(self.show_manipulability)
            if self.show_manipulability:
                plotting.update_manipulability(self.ellipse, chain, q, scale=self.manipulability_scale)

    def close(self):
        self.fig.canvas.mpl_disconnect(self._cid)
        self._background = None


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi)
    return buf.getvalue()


class _PlaygroundBase:
    """Shared by Playground and Playground3D: figure, controller, view, controls, display."""

    _Controller = DragController2D
    _projection = None

    def __init__(self, chain, method="pinv", *, q0=None, target=None, max_step=DEFAULT_MAX_STEP, iterations=None,
                 settle_iterations=300, limits=True, q_pref=None, weights=None, tol=1e-6, rcond=1e-3,
                 show_singular_values=True, show_manipulability=False, show_workspace=False, figsize=(5.0, 5.0),
                 dpi=100, blit=True, interactive=None, title=None):
        if not isinstance(chain, Chain):
            raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
        if chain.dim != self._dim:
            raise ValueError(f"{type(self).__name__} needs a {self._dim}D chain, got a {chain.dim}D chain")
        self.interactive = has_interactive_front_end() if interactive is None else bool(interactive)
        self.chain = chain
        self.show_singular_values = bool(show_singular_values)
        self.figure = Figure(figsize=figsize, dpi=dpi, layout="tight")
        if self.interactive:
            Canvas, FigureManager = _ipympl_classes()
            with warnings.catch_warnings():  # ipympl's Toolbar trips a traitlets DeprecationWarning
                warnings.simplefilter("ignore", DeprecationWarning)
                self.canvas = Canvas(self.figure)
                self._manager = FigureManager(self.canvas, 0)
            self.canvas.header_visible = False
            self.canvas.footer_visible = False
            self.canvas.toolbar_visible = "fade-in-fade-out"
        else:
            self.canvas = FigureCanvasAgg(self.figure)
            self._manager = None
        self.ax = self.figure.add_subplot(projection=self._projection)
        if title:
            self.ax.set_title(title)
        self.controller = self._make_controller(chain, q0, target, method=method, max_step=max_step,
                                                iterations=iterations, settle_iterations=settle_iterations,
                                                tol=tol, rcond=rcond, limits=limits, q_pref=q_pref,
                                                weights=weights)
        self.view = ChainView(self.figure, self.ax, self.controller, blit=blit and self.interactive,
                              show_manipulability=show_manipulability, show_workspace=show_workspace)
        self.controller.observe(self._on_change)
        FigureCanvasAgg.draw(self.canvas)  # lay out once: picking and pixel_info need current transforms
        FigureCanvasAgg.draw(self.canvas)  # (tight layout settles in two passes)
        self.figure.set_layout_engine("none")  # then keep it: blitted frames and full draws must agree
        self._cids = []
        self.controls = None
        self._readout_label = None
        if self.interactive:
            self._cids = [self.canvas.mpl_connect("button_press_event", self._on_press),
                          self.canvas.mpl_connect("motion_notify_event", self._on_motion),
                          self.canvas.mpl_connect("button_release_event", self._on_release)]
            self._build_controls()
        self.closed = False

    # -- overridden by the 3D playground --------------------------------------------------------
    _dim = 2
    _usage = ("Drag the target (red cross) or any link; click empty space to move the target there. "
              "FK mode: one slider per joint.")

    def _make_controller(self, chain, q0, target, **options):
        return DragController2D(chain, q0, target, axes=self.ax, **options)

    # -- events ------------------------------------------------------------------------------------
    def _toolbar_busy(self) -> bool:
        toolbar = getattr(self.canvas, "toolbar", None)
        return bool(getattr(toolbar, "mode", ""))  # pan or zoom is active: leave the mouse to it

    def _on_press(self, event):
        if not self._toolbar_busy():
            self.controller.on_press(event)

    def _on_motion(self, event):
        self.controller.on_motion(event)

    def _on_release(self, event):
        self.controller.on_release(event)

    def _on_change(self, _controller, what):
        self.view.update()
        if self.interactive:
            self.view.refresh()
            self._update_readout()
            if what in ("reset", "mode", "release") and self.controller.fk_mode:
                self._sync_sliders()

    @property
    def readout(self):
        """The controller's current :class:`course.controllers.Readout`."""
        return self.controller.readout()

    def _update_readout(self):
        if self._readout_label is not None:
            self._readout_label.value = self.readout.text(singular_values=self.show_singular_values)

    # -- controls -----------------------------------------------------------------------------------
    def _build_controls(self):
        import ipywidgets as W

        from .solvers import METHODS

        ctl = self.controller
        self._iterations_set = ctl._iterations is not None
        full = W.Layout(width="auto")
        self._readout_label = W.Label(layout=W.Layout(width="100%"))
        self._readout_label.add_class("course-readout")
        self._message = W.Label(self._usage)
        self._message.add_class("course-hint")
        method = W.Dropdown(options=list(METHODS), value=ctl.method, description="method", layout=full)
        step = W.FloatSlider(value=float(np.degrees(ctl.max_step)), min=0.1, max=30.0, step=0.1,
                             description="max step (°)", readout_format=".1f", continuous_update=False)
        its = W.IntSlider(value=ctl.iterations, min=1, max=200, description="iter./event", continuous_update=False)
        limits = W.Checkbox(value=ctl.limits, description="joint limits", indent=False)
        sv = W.Checkbox(value=self.show_singular_values, description="singular values of J", indent=False)
        ell = W.Checkbox(value=self.view.show_manipulability, description="manipulability ellipse", indent=False,
                         disabled=self.view.ellipse is None)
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
            self._update_readout()

        def on_ell(change):
            self.view.show_manipulability = change["new"]
            ctl._notify("option")

        def on_pref(change):
            ctl.q_pref = self._q_pref_saved if change["new"] else None
            ctl._notify("option")

        def on_pref_here(_button):
            self._q_pref_saved = ctl.q.copy()
            if ctl.q_pref is not None:
                ctl.q_pref = self._q_pref_saved
            ctl._notify("option")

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
        self.controls = W.VBox([W.HBox([self.canvas, panel]), self._readout_label, self._message])
        self._update_readout()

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
        """Where things are on the canvas, in CSS pixels from its top-left corner, as last drawn.

        ``end``, ``target`` and ``links`` (the middle of each link); ``empty``, a point of the
        axes away from the arm; ``size`` of the canvas; for 2D playgrounds also ``affine``,
        the 2 x 3 matrix taking world ``(x, y, 1)`` to those pixels. For tests that drive
        the figure with a real mouse.
        """
        ratio = float(getattr(self.canvas, "device_pixel_ratio", 1.0) or 1.0)
        height = self.figure.bbox.height
        P = self.controller.joint_positions
        points = np.vstack([P[-1], self.controller.target, (P[:-1] + P[1:]) / 2])
        if self.chain.dim == 2:
            display = np.asarray(self.ax.transData.transform(points))
        else:
            from .picking import axes3d_camera, project

            display = np.array([project(p, *axes3d_camera(self.ax))[:2] for p in points])
        css = np.c_[display[:, 0], height - display[:, 1]] / ratio
        b = self.ax.bbox
        info = {"end": css[0].tolist(), "target": css[1].tolist(), "links": css[2:].tolist(),
                "empty": [(b.x0 + 0.08 * b.width) / ratio, (height - b.y0 - 0.08 * b.height) / ratio],
                "size": [self.figure.bbox.width / ratio, height / ratio]}
        if self.chain.dim == 2:
            A = np.asarray(self.ax.transData.get_affine().get_matrix(), dtype=float)
            flip = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, height]]) / ratio
            info["affine"] = (flip @ A).tolist()
        return info

    # -- display --------------------------------------------------------------------------------
    def png(self) -> bytes:
        """The current figure as PNG bytes (every artist drawn)."""
        return _png(self.figure)

    def _repr_mimebundle_(self, include=None, exclude=None):
        png = base64.b64encode(self.png()).decode("ascii")
        if self.interactive and self.controls is not None:
            bundle = dict(self.controls._repr_mimebundle_(include=include, exclude=exclude) or {})
            bundle["image/png"] = png  # what an export without widget state falls back to
            bundle["text/plain"] = self.readout.text()
            return bundle
        html = (f'<div class="course-playground-static"><img src="data:image/png;base64,{png}"/>'
                f'<div><code>{HINT}</code></div></div>')
        return {"text/html": html, "image/png": png, "text/plain": HINT}

    def close(self):
        """Close the controls and the canvas; later events are ignored."""
        if self.closed:
            return
        self.closed = True
        self.controller.close()
        self.view.close()
        for cid in self._cids:
            self.canvas.mpl_disconnect(cid)
        if self.controls is not None:
            stack = [self.controls]
            while stack:  # close this playground's widgets only (Widget.close_all would close every widget)
                w = stack.pop()
                stack.extend(getattr(w, "children", ()))
                w.close()


class Playground(_PlaygroundBase):
    """Drag the target or any link of a 2D chain; every solver of :data:`course.solvers.METHODS`.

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
        Solver iterations per mouse motion, and on release.
    limits : bool
        Enforce the chain's joint limits (arcs drawn; a joint on a limit turns red).
    q_pref, weights
        Null-space preference and its per-joint weights (ghost drawn at ``q_pref``).
    show_singular_values, show_manipulability, show_workspace : bool
        Readouts and overlays.
    interactive : bool, optional
        Force the interactive (ipympl) or static version; by default interactive exactly
        when running in a Jupyter kernel with the ipympl backend.
    blit : bool
        Redraw only the moving artists during a drag (fast); False redraws the figure.

    Press on the target (or the end point) and drag: the arm follows, solving from its
    previous pose. Press on a link and drag: that point of the link follows the mouse.
    Click on empty space: the target moves there.
    """


class Playground3D(_PlaygroundBase):
    """The same on a 3D chain drawn on matplotlib 3D axes, picked with the ray under the mouse.

    Links and the target are dragged parallel to the screen plane; pressing on empty space
    rotates the view (matplotlib's 3D rotation), and picking keeps working in any view.
    Parameters are those of :class:`Playground` (``show_manipulability`` is ignored).
    """

    _dim = 3
    _projection = "3d"
    _usage = ("Drag the target (red cross) or any link, parallel to the screen; drag empty space to rotate "
              "the view. FK mode: one slider per joint.")

    def _make_controller(self, chain, q0, target, **options):
        return DragController3D(chain, q0, target, axes=self.ax, **options)
