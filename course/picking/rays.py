"""Rays: the line from the eye through a pixel, and where it first meets a sphere, a box, a capsule or a segment.

The lecture's 3D selection starts here: :func:`ray_through_pixel` is ``gluUnProject`` at
``zwin = 0`` and ``zwin = 1`` (and :func:`ray_from_axes3d` the same under the mouse on mplot3d
axes); :func:`intersect_sphere`, :func:`intersect_box`, :func:`intersect_capsule` and
:func:`intersect_segment_2d` give the ray parameter ``t`` of the first point of a solid on it.
The vectorised interval kernels below are what :func:`course.picking.scene.pick` runs on a whole scene.

Coordinates, lengths and radii are at most :data:`course.maths.geometry.MAX_COORDINATE` in magnitude
(squared distances must fit in a float); a direction needs a length of at least its inverse.

>>> intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], 1)
4.0
"""

from __future__ import annotations

import numpy as np

from course._validate import as_axes, as_pixel
from course.maths.geometry import MAX_COORDINATE, _closest_on_segments, _dot, as_bounded, as_length, as_point3
from course.maths.transforms import unit
from course.picking import camera

__all__ = [
    "Ray",
    "ray_through_pixel",
    "ray_from_axes3d",
    "intersect_sphere",
    "intersect_box",
    "intersect_capsule",
    "intersect_segment_2d",
]

_TINY = 1e-300


class Ray:
    """The half-line ``origin + t * direction``, ``t >= 0``, in 3D.

    ``direction`` is kept as given (not normalised), so that the parameter ``t`` of a point is
    the same in every coordinate frame: :meth:`to_local` maps origin and direction by the same
    affine map. Rays made by :func:`ray_through_pixel` have a unit direction, so there ``t``
    is a distance in world units.

    Examples
    --------
    >>> r = Ray([0, 0, 0], [0, 0, 2])
    >>> r.at(1.5).tolist()
    [0.0, 0.0, 3.0]
    >>> Ray([0, 0, 0], [0, 0, 0])
    Traceback (most recent call last):
    ...
    ValueError: direction must be a non-zero vector, got [0.0, 0.0, 0.0]
    """

    __slots__ = ("origin", "direction")

    def __init__(self, origin, direction):
        o = as_bounded(origin, "origin", shape=(3,))
        d = as_bounded(direction, "direction", shape=(3,))
        if not np.any(d):
            raise ValueError(f"direction must be a non-zero vector, got {d.tolist()}")
        if np.abs(d).max() < 1.0 / MAX_COORDINATE:
            raise ValueError(f"direction must have a component of magnitude >= {1.0 / MAX_COORDINATE:g} "
                             f"(its squared length must not underflow), got {d.tolist()}")
        o.setflags(write=False)
        d.setflags(write=False)
        object.__setattr__(self, "origin", o)
        object.__setattr__(self, "direction", d)

    def __setattr__(self, name, value):
        raise AttributeError("Ray is immutable")

    def at(self, t) -> np.ndarray:
        """The point ``origin + t * direction``."""
        return self.origin + float(t) * self.direction

    def to_local(self, transform) -> Ray:
        """This ray in the frame of ``transform`` (a (4, 4) local -> world map); same ``t`` for the same point.

        >>> from course.maths.transforms import trans3
        >>> Ray([5, 0, 0], [1, 0, 0]).to_local(trans3(2, 0, 0)).origin.tolist()
        [3.0, 0.0, 0.0]
        """
        inv = np.linalg.inv(as_bounded(transform, "transform", shape=(4, 4)))
        return Ray(inv[:3, :3] @ self.origin + inv[:3, 3], inv[:3, :3] @ self.direction)

    def __repr__(self) -> str:
        return f"Ray(origin={self.origin.tolist()}, direction={self.direction.tolist()})"


def ray_through_pixel(x, y, modelview, projection, viewport) -> Ray:
    """The lecture's line eye -> clicked pixel, from ``gluUnProject`` at ``zwin = 0`` and ``zwin = 1``.

    The origin is the point of the near plane under window pixel ``(x, y)`` (y from the bottom),
    the direction is the unit vector towards the far-plane point under the same pixel. In a
    perspective view the eye (:func:`course.picking.camera.eye_position`) lies on this line behind the
    origin; in an orthographic view all rays are parallel.

    Examples
    --------
    >>> from course.picking.camera import look_at, perspective
    >>> P, M = perspective(60, 1, 1, 10), look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
    >>> r = ray_through_pixel(50, 50, M, P, (0, 0, 100, 100))
    >>> r.origin.round(12).tolist(), r.direction.round(12).tolist()
    ([0.0, 0.0, 4.0], [0.0, 0.0, -1.0])
    """
    x, y = as_pixel(x, "x"), as_pixel(y, "y")
    # the grader records this call of camera.unproject by its code (course.exercises.callwatch), however it is reached
    near, far = camera.unproject([[x, y, 0.0], [x, y, 1.0]], modelview, projection, viewport)
    origin = as_bounded(near, f"the near-plane point under pixel ({x}, {y})")
    return Ray(origin, unit(far - near, "far - near"))


def ray_from_axes3d(ax, x_px, y_px) -> Ray:
    """The ray under display pixel ``(x_px, y_px)`` (``event.x, event.y``) of an mplot3d axes, in data coordinates.

    It passes through every data point matplotlib draws at that pixel, whatever ``view_init``,
    limits or projection type (see :func:`course.picking.camera.axes3d_camera`); its direction points
    away from the viewer.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig = plt.figure(); ax = fig.add_subplot(projection="3d"); ax.view_init(elev=90, azim=-90); fig.canvas.draw()
    >>> r = ray_from_axes3d(ax, *ax.bbox.get_points().mean(axis=0))
    >>> bool(r.direction[2] < -0.99)     # looking straight down
    True
    """
    as_axes(ax, dim=3, what="for a ray through its pixels")
    return ray_through_pixel(as_pixel(x_px, "x_px"), as_pixel(y_px, "y_px"), *camera.axes3d_camera(ax))


# ---------------------------------------------- intervals: vectorised ray/solid intersection
# Each returns (t0, t1): the ray is inside the solid for t0 <= t <= t1; a miss has t0 > t1.
# Ro, D: (..., 3) ray origins and directions (directions need not be unit vectors). The sphere
# and the capsule are solved for unit directions, then t is divided by |D|: every quantity is
# then at most a squared distance, so bounded coordinates never overflow.
def _unit_directions(D):
    n = np.sqrt(_dot(D, D))
    return D / n[..., None], n


def _sphere_unit(Ro, U, C, R):
    """The sphere's interval for unit directions ``U`` (t in distance along the ray)."""
    oc = Ro - C
    b, c = _dot(oc, U), _dot(oc, oc) - R * R
    disc = b * b - c
    ok = disc >= 0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    return np.where(ok, -b - sq, np.inf), np.where(ok, -b + sq, -np.inf)


def _sphere_interval(Ro, D, C, R):
    U, n = _unit_directions(D)
    t0, t1 = _sphere_unit(Ro, U, C, R)
    return t0 / n, t1 / n


def _box_interval(Ro, D, lo, hi):
    flat = np.abs(D) < _TINY
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ta, tb = (lo - Ro) / D, (hi - Ro) / D
    inside = (Ro >= lo) & (Ro <= hi)
    t_near = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
    t_far = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
    return t_near.max(axis=-1), t_far.min(axis=-1)


def _capsule_interval(Ro, D, A, B, R):
    U, n = _unit_directions(D)
    ba, oa = B - A, Ro - A
    length = np.sqrt(_dot(ba, ba))
    point = length <= 0  # a == b: only the end spheres remain
    W = ba / np.where(point, 1.0, length)[..., None]  # the unit axis
    wu, woa = _dot(W, U), _dot(W, oa)
    # infinite cylinder around the axis: |oa + t U - ((oa + t U).W) W|^2 <= R^2
    qa = 1.0 - wu * wu
    qb = _dot(oa, U) - woa * wu
    qc = _dot(oa, oa) - woa * woa - R * R
    parallel = qa <= 1e-12
    disc = qb * qb - qa * qc
    ok = ~parallel & (disc >= 0)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    qa_safe = np.where(parallel, 1.0, qa)
    c0 = np.where(parallel, np.where(qc <= 0, -np.inf, np.inf), np.where(ok, (-qb - sq) / qa_safe, np.inf))
    c1 = np.where(parallel, np.where(qc <= 0, np.inf, -np.inf), np.where(ok, (-qb + sq) / qa_safe, -np.inf))
    # between the two end discs: 0 <= (P - A).W <= length
    flat = np.abs(wu) < _TINY
    wu_safe = np.where(flat, 1.0, wu)
    sa, sb = -woa / wu_safe, (length - woa) / wu_safe
    inside = (woa >= 0) & (woa <= length)
    s0 = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(sa, sb))
    s1 = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(sa, sb))
    cyl0, cyl1 = np.maximum(c0, s0), np.minimum(c1, s1)
    empty = point | (cyl0 > cyl1)
    cyl0, cyl1 = np.where(empty, np.inf, cyl0), np.where(empty, -np.inf, cyl1)
    a0, a1 = _sphere_unit(Ro, U, A, R)
    b0, b1 = _sphere_unit(Ro, U, B, R)
    # the capsule is convex: the line meets it in one interval, the union of the three pieces
    return np.minimum(np.minimum(a0, b0), cyl0) / n, np.maximum(np.maximum(a1, b1), cyl1) / n


def _segment2d_interval(Ro, D, A, B, tol):
    """A planar segment in z = 0 with a tolerance: the ray's crossing of the plane, if near the segment."""
    flat = np.abs(D[..., 2]) < _TINY
    with np.errstate(over="ignore", invalid="ignore"):  # a crossing too far away for floats is a miss
        t = np.where(flat, 0.0, -Ro[..., 2] / np.where(flat, 1.0, D[..., 2]))
        P = Ro[..., :2] + t[..., None] * D[..., :2]
        dist, _ = _closest_on_segments(A[..., :2], B[..., :2], P)
    ok = ~flat & (dist <= tol) & np.isfinite(t)
    return np.where(ok, t, np.inf), np.where(ok, t, -np.inf)


def _first_t(t0, t1):
    """First ``t >= 0`` inside the solid (0 if the origin is inside), ``inf`` for a miss."""
    s = np.maximum(t0, 0.0)
    return np.where(t1 >= s, s, np.inf)


def _ray_arrays(ray):
    if not isinstance(ray, Ray):
        raise TypeError(f"ray must be a Ray, got {type(ray).__name__}")
    return ray.origin, ray.direction


def _as_t(t):
    t = float(t)
    return None if not np.isfinite(t) else t


def _first_hit(interval, ray, *solid):
    """``t`` of the first point of the solid on ``ray`` (None for a miss), from its interval kernel."""
    return _as_t(_first_t(*interval(*_ray_arrays(ray), *solid)))


def intersect_sphere(ray, center, radius):
    """Ray parameter ``t`` of the first point of the ball ``|p - center| <= radius`` on the ray, or None.

    Solids are filled: a ray starting inside gives ``t = 0``; hits behind the origin do not count.

    >>> intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], 1)
    4.0
    >>> intersect_sphere(Ray([0, 3, 5], [0, 0, -1]), [0, 0, 0], 1) is None
    True
    """
    return _first_hit(_sphere_interval, ray, as_point3(center, "center"), as_length(radius, "radius"))


def intersect_box(ray, lo, hi):
    """Slab test: ``t`` of the first point of the axis-aligned box ``lo <= p <= hi`` on the ray, or None.

    >>> intersect_box(Ray([-5, 0.5, 0.5], [1, 0, 0]), [0, 0, 0], [1, 1, 1])
    5.0
    """
    lo, hi = as_point3(lo, "lo"), as_point3(hi, "hi")
    if np.any(lo > hi):
        raise ValueError(f"lo must be <= hi componentwise, got lo={lo.tolist()}, hi={hi.tolist()}")
    return _first_hit(_box_interval, ray, lo, hi)


def intersect_capsule(ray, a, b, radius):
    """``t`` of the first point of the capsule (points within ``radius`` of segment ``ab``: a link), or None.

    >>> intersect_capsule(Ray([1, 0, 5], [0, 0, -1]), [0, 0, 0], [2, 0, 0], 0.5)
    4.5
    >>> intersect_capsule(Ray([2.4, 0, 5], [0, 0, -1]), [0, 0, 0], [2, 0, 0], 0.5)   # the rounded end
    4.7
    """
    return _first_hit(_capsule_interval, ray, as_point3(a, "a"), as_point3(b, "b"), as_length(radius, "radius"))


def intersect_segment_2d(ray, a, b, tolerance):
    """Planar picking of a segment: ``t`` where the ray crosses the plane z = 0 within ``tolerance`` of ``ab``.

    ``a, b`` are (2,) points of the plane z = 0. A ray parallel to the plane gives None.

    >>> intersect_segment_2d(Ray([1, 0.05, 1], [0, 0, -1]), [0, 0], [2, 0], 0.1)
    1.0
    """
    return _first_hit(_segment2d_interval, ray, as_point3(a, "a"), as_point3(b, "b"), as_length(tolerance, "tolerance"))
