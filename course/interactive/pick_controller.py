"""The controller of the picking playground: a click picks, in 2D or 3D, and tells what was tested.

Framework-free like the drag controllers of :mod:`course.interactive.controllers` (the same
observers, the same pixel path); :class:`~course.interactive.picking_playground.PickingPlayground`
wires it to a canvas.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course._validate import as_finite, as_scalar
from course.interactive.controllers import _Observable
from course.interactive.pick_trace import PickTrace, scene_boxes, trace_pick
from course.picking import (
    Node,
    Ray,
    ray_through_pixel,
    select,
)

__all__ = ["Click", "PickController"]


@dataclass(frozen=True)
class Click:
    """What one click found: window pixel ``(x, y)``, the ``camera`` it was made with, the ``ray``
    through it and the :class:`course.interactive.pick_trace.PickTrace` of ``pick`` (hit and boxes)."""

    x: float
    y: float
    camera: tuple
    ray: Ray
    trace: PickTrace


class PickController(_Observable):
    """Click to pick in a scene; drag to turn the view. The lecture's selection, one click at a time.

    Parameters
    ----------
    scene : Node
        The hierarchical model (``chain_scene(chain, q, radius)`` for an arm).
    camera : callable
        ``camera() -> (modelview, projection, viewport)`` of the view the pixels come from.
    orbit : callable, optional
        ``orbit(dx_px, dy_px)`` turns the view; without it a drag does nothing.
    region : (2,) floats
        ``dx, dy`` of the pick region of the GL_SELECT emulation (``gluPickMatrix``), pixels.
    click_tolerance : float
        A press and release within this many pixels is a click; farther, a drag.

    A click casts ``ray_through_pixel``, replays the pick box by box (:func:`course.interactive.pick_trace.trace_pick`,
    whose hit is :func:`course.picking.pick`'s) and keeps the camera, so :meth:`records` can run
    :func:`course.picking.select` for the same click later.

    >>> from course.picking import Node, Sphere, look_at, perspective
    >>> scene = Node("scene", None, [], [Node("ball", None, [Sphere([0, 0, 0], 1)])])
    >>> cam = (look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), perspective(60, 1, 1, 10), (0, 0, 100, 100))
    >>> ctl = PickController(scene, camera=lambda: cam)
    >>> ctl.click_px(50, 50).trace.hit.path
    ('scene', 'ball')
    >>> [r.names for r in ctl.records()]
    [('scene', 'ball')]
    """

    def __init__(self, scene, *, camera, orbit=None, region=(5.0, 5.0), click_tolerance: float = 3.0):
        if not isinstance(scene, Node):
            raise TypeError(f"scene must be a course.picking.Node, got {type(scene).__name__}")
        for name, f in (("camera", camera), ("orbit", orbit)):
            if f is not None and not callable(f):
                raise TypeError(f"{name} must be a callable, got {f!r}")
        if camera is None:
            raise TypeError("camera must be a callable returning (modelview, projection, viewport)")
        region = as_finite(region, "region", shape=(2,))
        if np.any(region <= 0):
            raise ValueError(f"region must be two pixel sizes > 0, got {region.tolist()}")
        super().__init__()
        self.scene = scene
        self.boxes = scene_boxes(scene)
        self._camera, self._orbit = camera, orbit
        self.region = (float(region[0]), float(region[1]))
        self.click_tolerance = as_scalar(click_tolerance, "click_tolerance", nonnegative=True)
        self.click: Click | None = None
        self._records = None
        self._press = self._last_px = None
        self._dragging = False

    def camera(self):
        """``(modelview, projection, viewport)`` of the current view."""
        return self._camera()

    def click_px(self, x, y) -> Click:
        """A click at window pixel ``(x, y)`` (y from the bottom): the ray, the pick and its boxes."""
        if self.closed:
            return self.click
        x, y = as_scalar(x, "x"), as_scalar(y, "y")
        camera = tuple(self.camera())
        ray = ray_through_pixel(x, y, *camera)
        self.click = Click(x, y, camera, ray, trace_pick(self.scene, ray, boxes=self.boxes))
        self._records = None
        self._notify("click")
        return self.click

    def records(self) -> list:
        """The GL_SELECT hit records of the last click (computed once): :func:`course.picking.select`."""
        if self.click is None:
            return []
        if self._records is None:
            c = self.click
            self._records = select(self.scene, c.x, c.y, *self.region, *c.camera)
        return self._records

    # -- the mouse, in window pixels --------------------------------------------------------------
    def press_px(self, x, y) -> None:
        if self.closed or not (np.isfinite(x) and np.isfinite(y)):
            return
        self._press = self._last_px = (float(x), float(y))
        self._dragging = False

    def drag_px(self, x, y) -> None:
        if self.closed or self._press is None or not (np.isfinite(x) and np.isfinite(y)):
            return
        if not self._dragging and np.hypot(x - self._press[0], y - self._press[1]) <= self.click_tolerance:
            return
        self._dragging = True
        lx, ly = self._last_px
        self._last_px = (float(x), float(y))
        if self._orbit is not None:
            self._orbit(x - lx, y - ly)
            self._notify("view")

    def release_px(self, x, y) -> None:
        """A release: a click where the button went down, unless the mouse was dragged."""
        if self.closed or self._press is None:
            return
        if np.isfinite(x) and np.isfinite(y):
            self.drag_px(x, y)
        press, dragged = self._press, self._dragging
        self._press = self._last_px = None
        self._dragging = False
        if not dragged:
            self.click_px(*press)
