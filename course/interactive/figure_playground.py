"""Pull a figure by any point of any bone while the pinned points stay put (2D, on the geometry canvas).

``FigurePlayground(figure)`` draws a 2D :class:`~course.kinematics.figure.Figure` (bones, joints, pins).
Pressing on a bone selects it (the readout shows its hierarchy path, as chapter 10 does) and
grabs the point under the mouse; dragging pulls that point, each motion one
``solve(figure, {(bone, s): target}, q, pins=...)`` from the pose before (chapter 15). A click
(a press and a release without motion) pins the point there, or unpins a pin; pins are the
black squares. Everything runs in Python (:class:`FigureController`: tests drive it with
synthesised presses in window pixels or with world points); without a live front end the
playground is a still picture.

>>> import numpy as np
>>> from course import Figure
>>> figure = Figure.from_chain(__import__("course").planar_chain([1.0, 1.0, 1.0]))
>>> pg = FigurePlayground(figure, pins=["j1"], interactive=False)
>>> pg.controller.press([2.9, 0.0], tolerance=0.2)
'end'
>>> name, s = pg.controller.grab; name, round(s, 9)
('end', 0.9)
>>> for xy in np.linspace([2.9, 0.0], [2.2, 1.0], 10):  # the mouse's motions
...     pg.controller.drag(xy)
>>> pg.controller.release()
>>> figure.point(pg.q, "end", s).round(6).tolist(), figure.point(pg.q, "j1").round(6).tolist()
([2.2, 1.0], [1.0, 0.0])
>>> pg.close()
"""

from __future__ import annotations

import numpy as np

from course._validate import _short, as_finite, as_int, as_q, as_scalar, as_sequence
from course.interactive import display
from course.interactive.controllers import _Observable, plane_point_under_pixel
from course.interactive.views import PlaneView
from course.interactive.widgets import _CanvasApp, canvas_size
from course.kinematics.figure import Figure
from course.kinematics.figure_solve import FIGURE_METHODS, _point

__all__ = ["FigureController", "FigurePlayground", "FIGURE_STYLES"]

FIGURE_STYLES = {
    **display.STYLES,
    "bone_selected": {"stroke": display.TARGET_COLOR, "width": 5, "cap": "round"},
    "pin": {"stroke": "#111111", "width": 2},
    "grabbed": {"fill": display.TARGET_COLOR},
}
PIN_SIZE_PX = 6.0


class FigureController(_Observable):
    """A 2D figure's pose, its pins and the point being pulled; presses and drags in world or window pixels.

    ``pins``: bone names (their joints) or ``(name, s)`` points held while another point is pulled;
    ``iterations``: the solver's iterations per motion (a drag solves on every motion).
    """

    def __init__(self, figure, *, q0=None, pins=(), method="dls", iterations=30, camera=None,
                 pixel_tolerance=10.0):
        if not isinstance(figure, Figure):
            raise TypeError(f"figure must be a course.Figure, got {type(figure).__name__}")
        if figure.dim != 2:
            raise ValueError(f"FigureController needs a 2D figure, got a {figure.dim}D figure")
        if not isinstance(method, str) or method not in FIGURE_METHODS:
            raise ValueError(f"method must be one of {list(FIGURE_METHODS)}, got {_short(method)}")
        if camera is not None and not callable(camera):
            raise TypeError(f"camera must be a callable returning (modelview, projection, viewport), got {camera!r}")
        super().__init__()
        self.figure, self.method, self._camera = figure, method, camera
        self.q = np.zeros(figure.n) if q0 is None else as_q(q0, figure.n, "q0", batch=False).copy()
        self.iterations = as_int(iterations, "iterations", minimum=1)
        self.pixel_tolerance = as_scalar(pixel_tolerance, "pixel_tolerance", positive=True)
        pins = (pins,) if isinstance(pins, str) else as_sequence(pins, "pins", "a sequence of bone names")
        self.pins = [self._checked(p, "pins") for p in pins]
        self.grab = None  # (name, s) being pulled
        self.selected = None  # the bone last pressed
        self.result = None  # the last solve's IKResult
        self._offset = np.zeros(2)
        self._moved = False
        self._was_pin = None

    def _checked(self, point, what):
        (i, s), name = _point(self.figure, point, what)  # a clear error for an unknown bone or a bad s
        return (name, s)

    # -- what is where --------------------------------------------------------------------------------
    def segments(self, q=None) -> tuple[list[str], np.ndarray]:
        """The bones drawn as segments (every bone but the root): names, and ``(k, 2, 2)`` parent joint -> joint."""
        q = self.q if q is None else q
        names = [b.name for b in self.figure.bones if b.parent is not None]
        P = self.figure._joints(q)
        index = {n: i for i, n in enumerate(self.figure.names)}
        seg = np.array([[P[index[self.figure.parent(n)]], P[index[n]]] for n in names]).reshape(-1, 2, 2)
        return names, seg

    def pick(self, xy, *, tolerance):
        """The point ``(bone, s)`` of the bone nearest ``xy`` (world) within ``tolerance``, or None."""
        names, seg = self.segments()
        if not names:
            return None
        a, b = seg[:, 0], seg[:, 1]
        ab = b - a
        length2 = np.einsum("ij,ij->i", ab, ab)
        s = np.clip(np.einsum("ij,ij->i", np.asarray(xy) - a, ab) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
        d = np.linalg.norm(a + s[:, None] * ab - xy, axis=1)
        k = int(np.argmin(d))
        return (names[k], float(s[k])) if d[k] <= tolerance else None

    def _pin_near(self, xy, tolerance):
        for i, (name, s) in enumerate(self.pins):
            if np.linalg.norm(self.figure.point(self.q, name, s) - xy) <= tolerance:
                return i
        return None

    # -- presses, world coordinates -------------------------------------------------------------------
    def press(self, xy, *, tolerance):
        """Press at ``xy`` (world): grab a pin or the bone's point there; returns the bone's name or None."""
        if self.closed or not np.all(np.isfinite(xy)):
            return None
        xy = np.asarray(xy, dtype=float)
        i = self._pin_near(xy, tolerance)
        point = self.pins[i] if i is not None else self.pick(xy, tolerance=tolerance)
        if point is None:
            return None
        self._was_pin = i
        self.grab, self.selected, self._moved = point, point[0], False
        self._offset = self.figure.point(self.q, *point) - xy
        self._notify("press")
        return point[0]

    def drag(self, xy) -> None:
        """The mouse moved to ``xy`` (world) with a point held: pull it there, the other pins held."""
        if self.closed or self.grab is None or not np.all(np.isfinite(xy)):
            return
        from course.kinematics.solvers import solve

        self._moved = True
        pins = [p for p in self.pins if p != self.grab]
        target = np.asarray(xy, dtype=float) + self._offset
        self.result = solve(self.figure, {self.grab: target}, self.q, method=self.method, pins=pins,
                            max_iter=self.iterations, record_history=False)
        self.q = self.result.q
        self._notify("drag")

    def release(self) -> None:
        """End the drag; a press released without motion pins its point (or unpins a pin)."""
        if self.closed or self.grab is None:
            return
        if not self._moved:
            if self._was_pin is not None:
                del self.pins[self._was_pin]
            else:
                self.pins.append(self.grab)
        self.grab = self._was_pin = None
        self._notify("release")

    def toggle_pin(self, point) -> None:
        """Pin ``point`` (a bone's name or ``(name, s)``), or unpin it if it is pinned."""
        point = self._checked(point, "point")
        if point in self.pins:
            self.pins.remove(point)
        else:
            self.pins.append(point)
        self._notify("pins")

    # -- presses, window pixels (y from the bottom) ---------------------------------------------------
    def camera(self):
        if self._camera is None:
            raise ValueError("this FigureController has no camera: pass camera=view.camera to use window pixels")
        return self._camera()

    def press_px(self, x, y):
        if self.closed or not (np.isfinite(x) and np.isfinite(y)):
            return None
        xy = plane_point_under_pixel(x, y, self.camera())
        tolerance = float(np.linalg.norm(plane_point_under_pixel(x + self.pixel_tolerance, y, self.camera()) - xy))
        return self.press(xy, tolerance=tolerance)

    def drag_px(self, x, y) -> None:
        if self.grab is not None and np.isfinite(x) and np.isfinite(y):
            self.drag(plane_point_under_pixel(x, y, self.camera()))

    def release_px(self, x, y) -> None:
        self.release()


class FigurePlayground(_CanvasApp):
    """Drag any point of a 2D figure; click to pin or unpin; the readout names the bone and its path.

    ``figure`` (2D), ``q0``, ``pins``, ``method`` (pinv, dls, sdls, transpose), ``iterations`` (per
    motion) as for :class:`FigureController`; ``figsize``, ``dpi``, ``interactive``, ``title`` as for
    the other playgrounds.
    """

    def __init__(self, figure, *, q0=None, pins=(), method="dls", iterations=30, figsize=(5.0, 5.0), dpi=100,
                 interactive=None, title=None):
        if not isinstance(figure, Figure):
            raise TypeError(f"figure must be a course.Figure, got {type(figure).__name__}")
        if figure.dim != 2:
            raise ValueError(f"FigurePlayground needs a 2D figure, got a {figure.dim}D figure")
        q = np.zeros(figure.n) if q0 is None else as_finite(q0, "q0", shape=(figure.n,))
        P = figure._joints(q)
        reach = sum(float(np.linalg.norm(b.offset)) for b in figure.bones[1:]) or 1.0
        center = P.mean(axis=0)
        self.view = PlaneView(center, 1.1 * max(float(np.abs(P - center).max()), 0.6 * reach),
                              size=canvas_size(figsize, dpi))
        self.figure = figure
        self.controller = FigureController(figure, q0=q0, pins=pins, method=method, iterations=iterations,
                                           camera=self.view.camera)
        self._start(interactive, title)

    @property
    def q(self) -> np.ndarray:
        """The pose now (a copy)."""
        return self.controller.q.copy()

    @property
    def pins(self) -> list:
        """The pinned points, ``(name, s)``."""
        return list(self.controller.pins)

    def _styles(self) -> dict:
        return FIGURE_STYLES

    def _background_items(self) -> list:
        return display.background_2d(self.view)

    def _chain_items(self) -> list:
        ctl, r = self.controller, display._r
        names, seg = ctl.segments()
        place = display.Placer(self.view.camera()).place
        px = place(seg.reshape(-1, 2)).reshape(-1, 4) if names else np.zeros((0, 4))
        chosen = np.array([n == ctl.selected for n in names], dtype=bool)
        items = [["segs", "link", 0, r(px[~chosen])]]
        if chosen.any():
            items.append(["segs", "bone_selected", 0, r(px[chosen])])
        joints = place(seg[:, 1]) if names else np.zeros((0, 2))
        items.append(["dots", "joint", r(np.c_[joints, np.full(len(joints), display.JOINT_RADIUS_PX)])])
        if ctl.pins:
            at = place([self.figure.point(ctl.q, n, s) for n, s in ctl.pins])
            box = [[x - PIN_SIZE_PX, y - PIN_SIZE_PX, x + PIN_SIZE_PX, y - PIN_SIZE_PX, x + PIN_SIZE_PX,
                    y + PIN_SIZE_PX, x - PIN_SIZE_PX, y + PIN_SIZE_PX, x - PIN_SIZE_PX, y - PIN_SIZE_PX]
                   for x, y in at]
            items += [["line", "pin", 0, r(b)] for b in box]
        if ctl.grab is not None:
            g = place([self.figure.point(ctl.q, *ctl.grab)])
            items.append(["dots", "grabbed", r(np.c_[g, [display.JOINT_RADIUS_PX + 2]])])
        return items

    def readout_text(self) -> str:
        """One line: the bone selected and its hierarchy path, the pins, the last pull's miss and reason."""
        ctl = self.controller
        parts = []
        if ctl.selected is not None:
            parts.append(f"bone {ctl.selected}: " + " > ".join(self.figure.path(ctl.selected)))
        parts.append("pins: " + (", ".join(n if s == 1.0 else f"{n}@{s:.2f}" for n, s in ctl.pins) or "none"))
        if ctl.result is not None:
            pull = max((e for n, e in ctl.result.point_errors.items() if ctl.grab is None or n == ctl.grab[0]),
                       default=0.0)
            parts.append(f"pull missed by {pull:.4f} ({ctl.result.reason})")
        return " | ".join(parts)

    def pixel_info(self) -> dict:
        """Canvas pixels (CSS, from the top-left) of every bone's joint by name, and the canvas size."""
        place = display.Placer(self.view.camera()).place
        names = self.figure.names
        P = place([self.figure.point(self.controller.q, n) for n in names])
        return {"joints": dict(zip(names, P.tolist(), strict=True)), "size": list(self._canvas_size())}

    def _build_controls(self):
        import ipywidgets as W

        reset = W.Button(description="unpin all", icon="thumb-tack")

        def unpin(_b):
            self.controller.pins.clear()
            self.controller._notify("pins")

        reset.on_click(unpin)
        self._controls = {"unpin": reset}
        hint = W.Label("Drag any bone: the point under the mouse follows, the pins (black squares) stay. "
                       "Click a point to pin or unpin it.")
        hint.add_class("course-hint")
        self.controls = W.VBox([self.canvas, W.HBox([reset]), hint])
