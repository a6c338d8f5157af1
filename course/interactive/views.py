"""The cameras a playground looks through, as OpenGL matrices from :mod:`course.picking.camera`.

A view knows its canvas size in pixels and gives ``camera() -> (modelview, projection,
viewport)``, the three things ``gluProject``, ``gluUnProject`` and ``ray_through_pixel``
take. :class:`PlaneView` looks straight down on the plane z = 0 with ``glOrtho`` (2D chains);
:class:`OrbitView` looks at a centre from a point on a sphere around it with ``gluLookAt`` and
``gluPerspective`` (3D chains), and :meth:`OrbitView.orbit` turns it by a mouse motion, as
dragging empty space does in :class:`course.interactive.widgets.Playground3D`.

Window pixels count y from the BOTTOM (OpenGL); the browser's count from the top
(:func:`course.picking.camera.window_from_top_left` converts).

>>> from course import planar_chain
>>> view = PlaneView.around(planar_chain([1.0, 1.0]), size=(400, 400))
>>> from course.picking.camera import project
>>> project([0.0, 0.0, 0.0], *view.camera())[:2].tolist()     # the base is in the middle
[200.0, 200.0]
"""

from __future__ import annotations

import numpy as np

from course._validate import as_finite, as_scalar
from course.picking.camera import look_at, ortho, perspective

__all__ = ["PlaneView", "OrbitView", "view_radius"]


def view_radius(chain, *, margin: float = 0.15) -> float:
    """Radius of the ball around the base that every pose of ``chain`` stays in, plus ``margin`` (a fraction).

    Prismatic joints add their largest finite extension (or 1 where they are unlimited).

    >>> from course import planar_chain
    >>> round(view_radius(planar_chain([1.0, 1.0])), 6)
    2.3
    """
    extra = 0.0
    for (lo, hi), joint in zip(chain.limits, chain.joints, strict=True):
        if not joint.is_revolute:
            ext = max(abs(lo), abs(hi))
            extra += ext if np.isfinite(ext) else 1.0
    return (chain.reach + extra) * (1.0 + as_scalar(margin, "margin", nonnegative=True)) or 1.0


def _size(size):
    s = as_finite(size, "size", shape=(2,))
    if np.any(s < 16):
        raise ValueError(f"size must be (width, height) in pixels, each >= 16, got {s.tolist()}")
    return int(round(s[0])), int(round(s[1]))


class PlaneView:
    """``glOrtho`` over a square of half-side ``half_extent`` around ``center`` (world units), square pixels.

    The larger side of a non-square canvas shows more of the plane, so a world unit has the
    same number of pixels along x and y: a circle stays round.

    >>> v = PlaneView([0.0, 0.0], 2.0, size=(400, 200))
    >>> round(v.pixels_per_unit, 6), v.extent()
    (50.0, (-4.0, 4.0, -2.0, 2.0))
    """

    dim = 2

    def __init__(self, center, half_extent, *, size=(500, 500)):
        self.center = as_finite(center, "center", shape=(2,))
        self.half_extent = as_scalar(half_extent, "half_extent", positive=True)
        self.size = _size(size)
        w, h = self.size
        self.pixels_per_unit = min(w, h) / (2.0 * self.half_extent)
        self._camera = None

    @classmethod
    def around(cls, chain, *, size=(500, 500), margin: float = 0.15) -> PlaneView:
        """The view of a 2D chain's whole reach (plus ``margin``) centred on its base."""
        return cls(chain.base[:2, 2], view_radius(chain, margin=margin), size=size)

    def extent(self) -> tuple:
        """``(left, right, bottom, top)`` in world units, as passed to ``glOrtho``."""
        w, h = self.size
        hx, hy = w / (2.0 * self.pixels_per_unit), h / (2.0 * self.pixels_per_unit)
        cx, cy = (float(v) for v in self.center)
        return (cx - hx, cx + hx, cy - hy, cy + hy)

    def camera(self):
        """``(modelview, projection, viewport)``: identity, ``glOrtho(extent, -1, 1)``, the canvas."""
        if self._camera is None:
            w, h = self.size
            self._camera = (np.eye(4), ortho(*self.extent(), -1.0, 1.0), np.array([0.0, 0.0, w, h]))
        return self._camera


class OrbitView:
    """``gluLookAt`` from a point on a sphere around ``center``, then ``gluPerspective``; z is up.

    Parameters
    ----------
    center : (3,) array_like
        The point looked at (world).
    radius : float
        Radius of the ball that must stay in view; the eye starts where that ball just fills
        the canvas.
    size : (2,) ints
        Canvas width and height, pixels.
    azimuth_deg, elevation_deg : float
        Where the eye is: turned about z from the x axis, and raised above the plane z = 0,
        DEGREES (as mplot3d's ``view_init``).
    fovy_deg : float
        Vertical field of view, DEGREES as in ``gluPerspective``.

    >>> v = OrbitView([0, 0, 0], 1.0, size=(300, 300), azimuth_deg=0, elevation_deg=0)
    >>> v.eye().round(6).tolist()          # on the x axis, far enough to see the unit ball
    [3.32551, 0.0, 0.0]
    >>> v.orbit(-45 / v.degrees_per_pixel, 0); round(v.azimuth_deg, 6)
    45.0
    """

    dim = 3
    #: How far one pixel of mouse motion turns the view, degrees.
    degrees_per_pixel = 0.4
    ELEVATION_RANGE = (-89.0, 89.0)

    def __init__(self, center, radius, *, size=(500, 500), azimuth_deg=-60.0, elevation_deg=25.0,
                 fovy_deg=35.0, distance=None):
        self.center = as_finite(center, "center", shape=(3,))
        self.radius = as_scalar(radius, "radius", positive=True)
        self.size = _size(size)
        self.fovy_deg = as_scalar(fovy_deg, "fovy_deg")
        if not 1.0 <= self.fovy_deg <= 120.0:
            raise ValueError(f"fovy_deg must be in [1, 120] degrees, got {self.fovy_deg}")
        self.azimuth_deg = as_scalar(azimuth_deg, "azimuth_deg")
        self.elevation_deg = float(np.clip(as_scalar(elevation_deg, "elevation_deg"), *self.ELEVATION_RANGE))
        w, h = self.size
        half = np.deg2rad(self.fovy_deg) / 2.0
        half = min(half, np.arctan(np.tan(half) * w / h))  # the narrower direction decides
        self.distance = (self.radius / float(np.sin(half)) if distance is None
                         else as_scalar(distance, "distance", positive=True))
        self._camera = None

    @classmethod
    def from_camera(cls, camera, center, radius) -> OrbitView:
        """A view that starts as ``camera`` = ``(modelview, projection, viewport)`` exactly, and orbits ``center``.

        The eye, the field of view and the canvas size are read from the camera (a
        ``gluPerspective`` projection, a viewport at (0, 0)); after the first :meth:`orbit` the
        view is this class's own look-at with z up.

        >>> from course.picking.camera import look_at, perspective
        >>> cam = (look_at([3, 0, 0], [0, 0, 0], [0, 0, 1]), perspective(40, 4 / 3, 1, 10), (0, 0, 640, 480))
        >>> v = OrbitView.from_camera(cam, [0, 0, 0], 1.0)
        >>> v.camera()[0] is cam[0], v.size, round(v.fovy_deg, 6), round(v.distance, 6)
        (True, (640, 480), 40.0, 3.0)
        """
        from course.picking import eye_position

        M, P, vp = camera
        vp = np.asarray(vp, dtype=float)
        if vp.shape != (4,) or vp[0] != 0 or vp[1] != 0:
            raise ValueError(f"camera's viewport must be (0, 0, width, height), got {vp.tolist()}")
        if abs(P[3, 3]) > 0.5:
            raise ValueError("camera's projection must be a perspective (gluPerspective), not orthographic")
        offset = eye_position(M) - as_finite(center, "center", shape=(3,))
        distance = float(np.linalg.norm(offset))
        view = cls(center, radius, size=(vp[2], vp[3]), azimuth_deg=np.degrees(np.arctan2(offset[1], offset[0])),
                   elevation_deg=np.degrees(np.arcsin(offset[2] / distance)),
                   fovy_deg=np.degrees(2 * np.arctan(1.0 / P[1, 1])), distance=distance)
        view._camera = (M, P, vp)  # until the first orbit
        return view

    @classmethod
    def around(cls, chain, *, size=(500, 500), margin: float = 0.05, **angles) -> OrbitView:
        """The view of a 3D chain's whole reach (plus ``margin``) around its base."""
        return cls(chain.base[:3, 3], view_radius(chain, margin=margin), size=size, **angles)

    def eye(self) -> np.ndarray:
        """Where the eye is, world coordinates."""
        az, el = np.deg2rad(self.azimuth_deg), np.deg2rad(self.elevation_deg)
        return self.center + self.distance * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])

    def camera(self):
        """``(modelview, projection, viewport)`` of the current eye; near and far planes enclose the ball."""
        if self._camera is None:
            w, h = self.size
            near = max(self.distance - 1.5 * self.radius, 1e-3 * self.radius)
            far = self.distance + 1.5 * self.radius
            M = look_at(self.eye(), self.center, [0.0, 0.0, 1.0])
            self._camera = (M, perspective(self.fovy_deg, w / h, near, far), np.array([0.0, 0.0, w, h]))
        return self._camera

    def orbit(self, dx_px, dy_px) -> None:
        """Turn the view as a mouse motion of ``(dx_px, dy_px)`` window pixels drags it (y up).

        Dragging right turns the scene to the right (the eye to the left); dragging up tilts it
        towards the viewer (the eye goes down). Elevation stays within :attr:`ELEVATION_RANGE`.
        """
        dx, dy = as_scalar(dx_px, "dx_px"), as_scalar(dy_px, "dy_px")
        self.azimuth_deg = float((self.azimuth_deg - dx * self.degrees_per_pixel + 180.0) % 360.0 - 180.0)
        self.elevation_deg = float(np.clip(self.elevation_deg - dy * self.degrees_per_pixel, *self.ELEVATION_RANGE))
        self._camera = None
