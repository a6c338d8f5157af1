"""Selection and dragging: which part of the model is under the mouse, and where does it go.

The lecture's second half in numpy, in its order:

1. 2D: screen -> world coordinates, then the nearest joint or link (:func:`pick_2d`, and
   :func:`pick_2d_on_axes` for a matplotlib figure).
2. 3D: the line from the eye through the pixel (:func:`ray_through_pixel`, from
   ``gluUnProject`` at ``zwin = 0`` and ``zwin = 1``), intersected with the primitives
   (:func:`intersect_sphere`, :func:`intersect_box`, :func:`intersect_capsule`,
   :func:`intersect_segment_2d`) of a hierarchical model (:class:`Node`): :func:`pick`
   descends the hierarchy with the ray in each node's local coordinates, skips subtrees whose
   bounding box the ray misses, and returns the NEAREST :class:`Hit`.
3. OpenGL's selection mode (``gluPickMatrix``, the name stack, hit records):
   :class:`SelectMode` replays the lecture's code call by call, :func:`select` runs it on a
   :class:`Node` scene.
4. Dragging parallel to the screen plane (:func:`drag_in_screen_plane`).
5. The same on matplotlib figures: :func:`axes2d_camera` and :func:`axes3d_camera` give the
   ``(modelview, projection, viewport)`` of 2D axes and of mplot3d axes as last drawn (display
   pixels = window coordinates, ``event.x, event.y``), :func:`ray_from_axes3d` the ray under
   the mouse, :func:`data_from_pixel` and :func:`pixels_to_data` the 2D conversions.

The camera (``perspective``, ``ortho``, ``look_at``, ``project``, ``unproject``,
``pick_matrix``; column-vector convention, window y from the bottom) lives in
:mod:`course.camera` and is re-exported here. Pure numpy: matplotlib axes are only duck-typed.

>>> scene = Node("scene", np.eye(4), [Sphere([0, 0, 0], 1.0)])
>>> hit = pick(scene, Ray([0, 0, 5], [0, 0, -1]))
>>> hit.path, hit.t, hit.point.tolist()
(('scene',), 4.0, [0.0, 0.0, 1.0])
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._validate import as_finite, as_scalar
from .camera import (
    check_viewport,
    frustum,
    look_at,
    ortho,
    perspective,
    pick_matrix,
    project,
    unproject,
    window_from_top_left,
)

__all__ = [
    # camera (re-exported from course.camera)
    "perspective", "frustum", "ortho", "look_at", "project", "unproject", "pick_matrix",
    "window_from_top_left", "check_viewport",
    # rays and primitives
    "Ray", "ray_through_pixel", "eye_position",
    "intersect_sphere", "intersect_box", "intersect_capsule", "intersect_segment_2d",
    "Sphere", "Box", "Capsule", "Segment2D",
    # hierarchy
    "Node", "Hit", "PickStats", "pick", "pick_brute_force", "pick_descend", "chain_scene", "hit_link",
    # selection mode
    "SelectMode", "HitRecord", "select", "DEPTH_MAX",
    # 2D picking, matplotlib axes, dragging
    "pick_2d", "closest_on_segments", "data_from_pixel", "pixels_to_data", "pick_2d_on_axes",
    "axes2d_camera", "axes3d_camera", "ray_from_axes3d", "drag_in_screen_plane",
]

#: Largest depth of a hit record: window depths in [0, 1] are stored as ``round(z * DEPTH_MAX)``.
DEPTH_MAX = 2**32 - 1

_TINY = 1e-300


# ----------------------------------------------------------------------------------- rays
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
        o = as_finite(origin, "origin", shape=(3,))
        d = as_finite(direction, "direction", shape=(3,))
        if not np.any(d):
            raise ValueError(f"direction must be a non-zero vector, got {d.tolist()}")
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

        >>> from course.transforms import trans3
        >>> Ray([5, 0, 0], [1, 0, 0]).to_local(trans3(2, 0, 0)).origin.tolist()
        [3.0, 0.0, 0.0]
        """
        inv = np.linalg.inv(as_finite(transform, "transform", shape=(4, 4)))
        return Ray(inv[:3, :3] @ self.origin + inv[:3, 3], inv[:3, :3] @ self.direction)

    def __repr__(self) -> str:
        return f"Ray(origin={self.origin.tolist()}, direction={self.direction.tolist()})"


def ray_through_pixel(x, y, modelview, projection, viewport) -> Ray:
    """The lecture's line eye -> clicked pixel, from ``gluUnProject`` at ``zwin = 0`` and ``zwin = 1``.

    The origin is the point of the near plane under window pixel ``(x, y)`` (y from the bottom),
    the direction is the unit vector towards the far-plane point under the same pixel. In a
    perspective view the eye (:func:`eye_position`) lies on this line behind the origin; in an
    orthographic view all rays are parallel.

    Examples
    --------
    >>> P, M = perspective(60, 1, 1, 10), look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
    >>> r = ray_through_pixel(50, 50, M, P, (0, 0, 100, 100))
    >>> r.origin.round(12).tolist(), r.direction.round(12).tolist()
    ([0.0, 0.0, 4.0], [0.0, 0.0, -1.0])
    """
    x, y = as_scalar(x, "x"), as_scalar(y, "y")
    near, far = unproject([[x, y, 0.0], [x, y, 1.0]], modelview, projection, viewport)
    d = far - near
    return Ray(near, d / np.linalg.norm(d))


def eye_position(modelview) -> np.ndarray:
    """Where the eye (camera) is in world coordinates: the inverse modelview applied to the origin.

    >>> eye_position(look_at([1, 2, 3], [0, 0, 0], [0, 0, 1])).round(12).tolist()
    [1.0, 2.0, 3.0]
    """
    M = as_finite(modelview, "modelview", shape=(4, 4))
    e = np.linalg.solve(M, [0.0, 0.0, 0.0, 1.0])
    return e[:3] / e[3]


# ---------------------------------------------- intervals: vectorised ray/solid intersection
# Each returns (t0, t1): the ray is inside the solid for t0 <= t <= t1; a miss has t0 > t1.
# Ro, D: (..., 3) ray origins and directions (directions need not be unit vectors).
def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def _sphere_interval(Ro, D, C, R):
    oc = Ro - C
    a, b, c = _dot(D, D), _dot(oc, D), _dot(oc, oc) - R * R
    disc = b * b - a * c
    ok = disc >= 0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    return np.where(ok, (-b - sq) / a, np.inf), np.where(ok, (-b + sq) / a, -np.inf)


def _box_interval(Ro, D, lo, hi):
    flat = np.abs(D) < _TINY
    with np.errstate(divide="ignore", invalid="ignore"):
        ta, tb = (lo - Ro) / D, (hi - Ro) / D
    inside = (Ro >= lo) & (Ro <= hi)
    t_near = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
    t_far = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
    return t_near.max(axis=-1), t_far.min(axis=-1)


def _capsule_interval(Ro, D, A, B, R):
    ba, oa = B - A, Ro - A
    baba, bard, baoa = _dot(ba, ba), _dot(ba, D), _dot(ba, oa)
    dd, oad, oaoa = _dot(D, D), _dot(oa, D), _dot(oa, oa)
    # infinite cylinder around the axis: |P - axis projection|^2 <= r^2, times baba
    qa = baba * dd - bard * bard
    qb = baba * oad - baoa * bard
    qc = baba * oaoa - baoa * baoa - R * R * baba
    parallel = qa <= 1e-12 * baba * dd
    disc = qb * qb - qa * qc
    ok = ~parallel & (disc >= 0)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    qa_safe = np.where(parallel, 1.0, qa)
    c0 = np.where(parallel, np.where(qc <= 0, -np.inf, np.inf), np.where(ok, (-qb - sq) / qa_safe, np.inf))
    c1 = np.where(parallel, np.where(qc <= 0, np.inf, -np.inf), np.where(ok, (-qb + sq) / qa_safe, -np.inf))
    # between the two end discs: 0 <= (P - A).ba <= baba
    flat = np.abs(bard) < _TINY
    bard_safe = np.where(flat, 1.0, bard)
    sa, sb = -baoa / bard_safe, (baba - baoa) / bard_safe
    inside = (baoa >= 0) & (baoa <= baba)
    s0 = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(sa, sb))
    s1 = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(sa, sb))
    cyl0, cyl1 = np.maximum(c0, s0), np.minimum(c1, s1)
    empty = (baba <= 0) | (cyl0 > cyl1)
    cyl0, cyl1 = np.where(empty, np.inf, cyl0), np.where(empty, -np.inf, cyl1)
    a0, a1 = _sphere_interval(Ro, D, A, R)
    b0, b1 = _sphere_interval(Ro, D, B, R)
    # the capsule is convex: the line meets it in one interval, the union of the three pieces
    return np.minimum(np.minimum(a0, b0), cyl0), np.maximum(np.maximum(a1, b1), cyl1)


def _segment2d_interval(Ro, D, A, B, tol):
    """A planar segment in z = 0 with a tolerance: the ray's crossing of the plane, if near the segment."""
    flat = np.abs(D[..., 2]) < _TINY
    t = np.where(flat, 0.0, -Ro[..., 2] / np.where(flat, 1.0, D[..., 2]))
    P = Ro[..., :2] + t[..., None] * D[..., :2]
    dist, _ = _closest_on_segments(A[..., :2], B[..., :2], P)
    ok = ~flat & (dist <= tol)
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


def _point3(p, name):
    p = as_finite(p, name)
    if p.shape == (2,):
        return np.append(p, 0.0)
    if p.shape != (3,):
        raise ValueError(f"{name} must be a point of shape (3,) (or (2,), lifted to z = 0), got shape {p.shape}")
    return p


def intersect_sphere(ray, center, radius):
    """Ray parameter ``t`` of the first point of the ball ``|p - center| <= radius`` on the ray, or None.

    Solids are filled: a ray starting inside gives ``t = 0``; hits behind the origin do not count.

    >>> intersect_sphere(Ray([0, 0, 5], [0, 0, -1]), [0, 0, 0], 1)
    4.0
    >>> intersect_sphere(Ray([0, 3, 5], [0, 0, -1]), [0, 0, 0], 1) is None
    True
    """
    o, d = _ray_arrays(ray)
    c, r = _point3(center, "center"), as_scalar(radius, "radius", nonnegative=True)
    return _as_t(_first_t(*_sphere_interval(o, d, c, r)))


def intersect_box(ray, lo, hi):
    """Slab test: ``t`` of the first point of the axis-aligned box ``lo <= p <= hi`` on the ray, or None.

    >>> intersect_box(Ray([-5, 0.5, 0.5], [1, 0, 0]), [0, 0, 0], [1, 1, 1])
    5.0
    """
    o, d = _ray_arrays(ray)
    lo, hi = _point3(lo, "lo"), _point3(hi, "hi")
    if np.any(lo > hi):
        raise ValueError(f"lo must be <= hi componentwise, got lo={lo.tolist()}, hi={hi.tolist()}")
    return _as_t(_first_t(*_box_interval(o, d, lo, hi)))


def intersect_capsule(ray, a, b, radius):
    """``t`` of the first point of the capsule (points within ``radius`` of segment ``ab``: a link), or None.

    >>> intersect_capsule(Ray([1, 0, 5], [0, 0, -1]), [0, 0, 0], [2, 0, 0], 0.5)
    4.5
    >>> intersect_capsule(Ray([2.4, 0, 5], [0, 0, -1]), [0, 0, 0], [2, 0, 0], 0.5)   # the rounded end
    4.7
    """
    o, d = _ray_arrays(ray)
    a, b = _point3(a, "a"), _point3(b, "b")
    r = as_scalar(radius, "radius", nonnegative=True)
    return _as_t(_first_t(*_capsule_interval(o, d, a, b, r)))


def intersect_segment_2d(ray, a, b, tolerance):
    """Planar picking of a segment: ``t`` where the ray crosses the plane z = 0 within ``tolerance`` of ``ab``.

    ``a, b`` are (2,) points of the plane z = 0. A ray parallel to the plane gives None.

    >>> intersect_segment_2d(Ray([1, 0.05, 1], [0, 0, -1]), [0, 0], [2, 0], 0.1)
    1.0
    """
    o, d = _ray_arrays(ray)
    a, b = _point3(a, "a"), _point3(b, "b")
    tol = as_scalar(tolerance, "tolerance", nonnegative=True)
    return _as_t(_first_t(*_segment2d_interval(o, d, a, b, tol)))


# ----------------------------------------------------------------------------- primitives
class _Primitive:
    __slots__ = ()
    kind = ""

    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def _set(self, **values):
        for k, v in values.items():
            if isinstance(v, np.ndarray):
                v.setflags(write=False)
            object.__setattr__(self, k, v)

    def world_bounds(self, W, sigma=None):
        """Axis-aligned box around this primitive moved by the (4, 4) affine ``W`` (``sigma``: W's largest stretch)."""
        return _transformed_box(W, *self.bounds())

    def intersect(self, ray):
        """``t`` of the first hit of ``ray`` (in this primitive's coordinates), or None."""
        return _as_t(_first_t(*self._interval(*_ray_arrays(ray))))


class Sphere(_Primitive):
    """A ball: ``center`` (3,) (or (2,), lifted to z = 0), ``radius >= 0``.

    >>> Sphere([0, 0, 0], 2).bounds()[1].tolist()
    [2.0, 2.0, 2.0]
    """

    __slots__ = ("center", "radius")
    kind = "sphere"

    def __init__(self, center, radius):
        self._set(center=_point3(center, "center"), radius=as_scalar(radius, "radius", nonnegative=True))

    def bounds(self):
        return self.center - self.radius, self.center + self.radius

    def world_bounds(self, W, sigma=None):
        sigma = _stretch_bound(W[:3, :3]) if sigma is None else sigma
        c = W[:3, :3] @ self.center + W[:3, 3]
        return c - self.radius * sigma, c + self.radius * sigma

    def _interval(self, Ro, D):
        return _sphere_interval(Ro, D, self.center, self.radius)

    def __repr__(self):
        return f"Sphere({self.center.tolist()}, {self.radius})"


class Box(_Primitive):
    """An axis-aligned box ``lo <= p <= hi`` (in its node's coordinates).

    >>> Box([0, 0, 0], [1, 2, 3]).bounds()[1].tolist()
    [1.0, 2.0, 3.0]
    """

    __slots__ = ("lo", "hi")
    kind = "box"

    def __init__(self, lo, hi):
        lo, hi = _point3(lo, "lo"), _point3(hi, "hi")
        if np.any(lo > hi):
            raise ValueError(f"lo must be <= hi componentwise, got lo={lo.tolist()}, hi={hi.tolist()}")
        self._set(lo=lo, hi=hi)

    def bounds(self):
        return self.lo, self.hi

    def _interval(self, Ro, D):
        return _box_interval(Ro, D, self.lo, self.hi)

    def __repr__(self):
        return f"Box({self.lo.tolist()}, {self.hi.tolist()})"


class Capsule(_Primitive):
    """A link: the points within ``radius`` of the segment from ``a`` to ``b``.

    >>> Capsule([0, 0, 0], [2, 0, 0], 0.5).fraction([1, 0.5, 0])
    0.5
    """

    __slots__ = ("a", "b", "radius")
    kind = "capsule"

    def __init__(self, a, b, radius):
        self._set(a=_point3(a, "a"), b=_point3(b, "b"), radius=as_scalar(radius, "radius", nonnegative=True))

    def bounds(self):
        return np.minimum(self.a, self.b) - self.radius, np.maximum(self.a, self.b) + self.radius

    def world_bounds(self, W, sigma=None):
        sigma = _stretch_bound(W[:3, :3]) if sigma is None else sigma
        a, b = W[:3, :3] @ self.a + W[:3, 3], W[:3, :3] @ self.b + W[:3, 3]
        return np.minimum(a, b) - self.radius * sigma, np.maximum(a, b) + self.radius * sigma

    def _interval(self, Ro, D):
        return _capsule_interval(Ro, D, self.a, self.b, self.radius)

    def fraction(self, point) -> float:
        """Where the point closest to ``point`` on the axis lies: 0 at ``a``, 1 at ``b``."""
        ab = self.b - self.a
        L2 = float(ab @ ab)
        return 0.0 if L2 == 0 else float(np.clip((_point3(point, "point") - self.a) @ ab / L2, 0.0, 1.0))

    def __repr__(self):
        return f"Capsule({self.a.tolist()}, {self.b.tolist()}, {self.radius})"


class Segment2D(_Primitive):
    """A segment of the plane z = 0 picked within ``tolerance`` (a flat, planar link).

    >>> Segment2D([0, 0], [1, 0], 0.1).bounds()[0].tolist()
    [-0.1, -0.1, 0.0]
    """

    __slots__ = ("a", "b", "tolerance")
    kind = "segment2d"

    def __init__(self, a, b, tolerance):
        a, b = _point3(a, "a"), _point3(b, "b")
        if a[2] != 0 or b[2] != 0:
            raise ValueError(f"a and b must lie in the plane z = 0, got a={a.tolist()}, b={b.tolist()}")
        self._set(a=a, b=b, tolerance=as_scalar(tolerance, "tolerance", nonnegative=True))

    def bounds(self):
        pad = np.array([self.tolerance, self.tolerance, 0.0])
        return np.minimum(self.a, self.b) - pad, np.maximum(self.a, self.b) + pad

    def world_bounds(self, W, sigma=None):
        sigma = _stretch_bound(W[:3, :3]) if sigma is None else sigma
        a, b = W[:3, :3] @ self.a + W[:3, 3], W[:3, :3] @ self.b + W[:3, 3]
        return np.minimum(a, b) - self.tolerance * sigma, np.maximum(a, b) + self.tolerance * sigma

    def _interval(self, Ro, D):
        return _segment2d_interval(Ro, D, self.a, self.b, self.tolerance)

    def __repr__(self):
        return f"Segment2D({self.a[:2].tolist()}, {self.b[:2].tolist()}, {self.tolerance})"


_KINDS = {"sphere": ("center", "radius"), "box": ("lo", "hi"), "capsule": ("a", "b", "radius"),
          "segment2d": ("a", "b", "tolerance")}
_INTERVALS = {"sphere": _sphere_interval, "box": _box_interval, "capsule": _capsule_interval,
              "segment2d": _segment2d_interval}


# ------------------------------------------------------------------------------ hierarchy
def _node_transform(T) -> np.ndarray:
    if T is None:
        return np.eye(4)
    T = as_finite(T, "transform")
    if T.shape == (3, 3):  # a 2D transform acts in the plane z = 0
        if not np.allclose(T[2], [0, 0, 1]):
            raise ValueError(f"transform (3, 3) must have last row [0, 0, 1], got {T[2].tolist()}")
        M = np.eye(4)
        M[:2, :2], M[:2, 3] = T[:2, :2], T[:2, 2]
        T = M
    if T.shape != (4, 4):
        raise ValueError(f"transform must be a (4, 4) (or 2D (3, 3)) homogeneous transform, got shape {T.shape}")
    if np.abs(T[3] - [0.0, 0.0, 0.0, 1.0]).max() > 1e-12:
        raise ValueError(f"transform must be affine with last row [0, 0, 0, 1], got {T[3].tolist()}")
    scale = np.abs(T[:3, :3]).max()
    if scale == 0 or abs(np.linalg.det(T[:3, :3])) <= 1e-12 * scale**3:
        raise ValueError("transform must be invertible (its 3x3 block is singular)")
    T = T.copy()
    T[3] = [0.0, 0.0, 0.0, 1.0]
    return T


def _stretch_bound(R):
    """An upper bound on the largest singular value of R, exact to rounding for rotations (cheap: no SVD)."""
    err = np.abs(R.T @ R - np.eye(3)).max()
    return np.sqrt(1.0 + 3.0 * err) if err < 1e-6 else np.linalg.norm(R, 2)


def _transformed_box(T, lo, hi):
    """Axis-aligned box (in the parent frame) around the box ``lo, hi`` moved by ``T``."""
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(3, -1).T
    P = corners @ T[:3, :3].T + T[:3, 3]
    return P.min(axis=0), P.max(axis=0)


def _pad(lo, hi):
    """Grow a box a hair so that rounding in the ray transforms never culls a true hit."""
    eps = 1e-9 * (1.0 + max(np.abs(lo).max(), np.abs(hi).max()))
    return lo - eps, hi + eps


class Node:
    """A node of a hierarchical model: a frame, its primitives, its children (the lecture's "modèle hiérarchique").

    Parameters
    ----------
    name : hashable
        The node's name; a hit reports the path of names from the root (as OpenGL's name stack).
    transform : (4, 4) array_like or None
        Local -> parent coordinates (``None``: identity). Any invertible affine map; a 2D (3, 3)
        transform acts in the plane z = 0.
    primitives : sequence of Sphere, Box, Capsule, Segment2D
        In this node's local coordinates.
    children : sequence of Node

    Nodes are immutable, so their bounding boxes are computed once and cached: :attr:`bounds`
    is the box around the whole subtree in the node's parent coordinates (the world, for the
    root of a scene). Each primitive's box is mapped once, straight from its own frame: boxes of
    boxes are not re-boxed level after level, which would blow up along a long chain.

    Examples
    --------
    >>> from course.transforms import trans3
    >>> arm = Node("arm", trans3(1, 0, 0), [Sphere([0, 0, 0], 0.5)])
    >>> root = Node("root", None, [], [arm])
    >>> [b.round(6).tolist() for b in root.bounds]   # (lo, hi), padded by ~1e-9
    [[0.5, -0.5, -0.5], [1.5, 0.5, 0.5]]
    """

    __slots__ = ("name", "transform", "primitives", "children", "_inverse", "_flat")

    def __init__(self, name, transform=None, primitives=(), children=()):
        T = _node_transform(transform)
        T.setflags(write=False)
        primitives, children = tuple(primitives), tuple(children)
        for i, p in enumerate(primitives):
            if not isinstance(p, _Primitive):
                raise TypeError(f"primitives[{i}] must be a Sphere, Box, Capsule or Segment2D, got {type(p).__name__}")
        for i, c in enumerate(children):
            if not isinstance(c, Node):
                raise TypeError(f"children[{i}] must be a Node, got {type(c).__name__}")
        inv = np.linalg.inv(T)
        inv.setflags(write=False)
        for k, v in (("name", name), ("transform", T), ("primitives", primitives), ("children", children),
                     ("_inverse", inv), ("_flat", None)):
            object.__setattr__(self, k, v)

    def __setattr__(self, name, value):
        raise AttributeError("Node is immutable")

    def __repr__(self):
        return f"Node({self.name!r}, {len(self.primitives)} primitives, {len(self.children)} children)"

    @property
    def inverse(self) -> np.ndarray:
        """Parent -> local coordinates: the inverse of :attr:`transform` (cached)."""
        return self._inverse

    @property
    def bounds(self):
        """``(lo, hi)``: box around the whole subtree in parent coordinates, or None if it holds nothing."""
        flat = _flat_of(self)
        return (flat.sub[0, 0].copy(), flat.sub[0, 1].copy()) if flat.has_sub[0] else None

    def walk(self):
        """Yield ``(path, world_transform, node)`` depth-first, parents before children (drawing order).

        >>> [p for p, _, _ in Node("a", None, [], [Node("b"), Node("c")]).walk()]
        [('a',), ('a', 'b'), ('a', 'c')]
        """
        stack = [(self, (), np.eye(4))]
        while stack:
            node, path, W = stack.pop()
            path, W = path + (node.name,), W @ node.transform
            yield path, W, node
            stack.extend((c, path, W) for c in reversed(node.children))


@dataclass(frozen=True, eq=False)
class Hit:
    """The nearest hit of a pick: the ``path`` of node names from the root, the ray parameter ``t``,
    the world ``point``; also which ``primitive`` of the node, the point in the node's coordinates
    (``local_point``) and the ``node`` itself.

    >>> Hit(("root",), 1.0, np.zeros(3)).path
    ('root',)
    """

    path: tuple
    t: float
    point: np.ndarray
    primitive: int = 0
    local_point: np.ndarray | None = None
    node: Node | None = field(default=None, repr=False)


@dataclass
class PickStats:
    """Counters a pick adds to: bounding-box tests and primitive (ray/solid) tests.

    >>> s = PickStats(); _ = pick(Node("n", None, [Sphere([0, 0, 0], 1)]), Ray([0, 0, 5], [0, 0, -1]), stats=s)
    >>> s
    PickStats(box_tests=1, primitive_tests=1)
    """

    box_tests: int = 0
    primitive_tests: int = 0


def _count(stats, box, prim):
    if stats is None:
        return
    if isinstance(stats, dict):
        stats["box_tests"] = stats.get("box_tests", 0) + int(box)
        stats["primitive_tests"] = stats.get("primitive_tests", 0) + int(prim)
    elif isinstance(stats, PickStats):
        stats.box_tests += int(box)
        stats.primitive_tests += int(prim)
    else:
        raise TypeError(f"stats must be a PickStats, a dict or None, got {type(stats).__name__}")


class _Flat:
    """A scene flattened in drawing order (pre-order): per-node arrays for vectorised picking.

    ``sub[i]`` / ``own[i]``: world boxes (the root's parent coordinates) around node i's subtree /
    its own primitives; the subtree of node i is the index range ``[i, end[i])``.
    """

    def __init__(self, root: Node):
        nodes, parent, stack = [], [], [(root, -1)]
        while stack:
            node, p = stack.pop()
            parent.append(p)
            idx = len(nodes)
            nodes.append(node)
            stack.extend((c, idx) for c in reversed(node.children))
        N = len(nodes)
        self.nodes, self.parent = nodes, np.array(parent)
        size = np.ones(N, dtype=int)
        for i in range(N - 1, 0, -1):
            size[parent[i]] += size[i]
        self.end = np.arange(N) + size
        inv = np.empty((N, 4, 4))
        own = np.empty((N, 2, 3))
        own[:, 0], own[:, 1] = np.inf, -np.inf
        W = np.eye(4)
        worlds = [None] * N
        for i, (node, p) in enumerate(zip(nodes, parent, strict=True)):
            W = node.transform if p < 0 else worlds[p] @ node.transform
            worlds[i] = W
            inv[i] = node.inverse if p < 0 else node.inverse @ inv[p]  # world -> local
            if node.primitives:
                sigma = _stretch_bound(W[:3, :3])
                boxes = [prim.world_bounds(W, sigma) for prim in node.primitives]
                own[i] = _pad(np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0))
        sub = own.copy()
        for i in range(N - 1, 0, -1):  # children after parents: accumulate upwards, no recursion
            p = parent[i]
            np.minimum(sub[p, 0], sub[i, 0], out=sub[p, 0])
            np.maximum(sub[p, 1], sub[i, 1], out=sub[p, 1])
        self.inv_R, self.inv_p = inv[:, :3, :3].copy(), inv[:, :3, 3].copy()
        self.own, self.sub = own, sub
        self.own_T = (np.ascontiguousarray(own[:, 0].T), np.ascontiguousarray(own[:, 1].T))  # (3, N) rows
        self.sub_T = (np.ascontiguousarray(sub[:, 0].T), np.ascontiguousarray(sub[:, 1].T))
        self.has_prims = np.array([bool(n.primitives) for n in nodes])
        self.has_children = size > 1
        self.has_sub = np.all(sub[:, 0] <= sub[:, 1], axis=1)
        self.kinds = {}
        for kind, attrs in _KINDS.items():
            rows = [(i, k, p) for i, n in enumerate(nodes) for k, p in enumerate(n.primitives) if p.kind == kind]
            if rows:
                self.kinds[kind] = (np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                                    [np.array([getattr(r[2], a) for r in rows]) for a in attrs])

    def path(self, i):
        names = []
        while i >= 0:
            names.append(self.nodes[i].name)
            i = self.parent[i]
        return tuple(reversed(names))

    def children_of(self, i):
        c, out = i + 1, []
        while c < self.end[i]:
            out.append(c)
            c = self.end[c]
        return out


def _flat_of(root) -> _Flat:
    if not isinstance(root, Node):
        raise TypeError(f"root must be a Node, got {type(root).__name__}")
    if root._flat is None:
        object.__setattr__(root, "_flat", _Flat(root))
    return root._flat


def _inverse_direction(d):
    with np.errstate(divide="ignore"):
        return 1.0 / d


def _misses(o, inv_d, lo, hi):
    """Slab test of one ray against boxes stored as (3, N) rows ``lo``, ``hi``: True where it misses.

    ``inv_d = 1 / direction`` (inf for a zero component). A ray lying exactly on a slab boundary
    gives NaN, which counts as a hit: culling stays conservative.
    """
    t1 = (lo - o[:, None]) * inv_d[:, None]
    t2 = (hi - o[:, None]) * inv_d[:, None]
    near, far = np.minimum(t1, t2), np.maximum(t1, t2)
    t_near = np.maximum(np.maximum(near[0], near[1]), near[2])
    t_far = np.minimum(np.minimum(far[0], far[1]), far[2])
    return (t_far < t_near) | (t_far < 0)


def pick(root, ray, *, use_bounds=True, stats=None):
    """The NEAREST hit of ``ray`` (world coordinates) on the scene ``root``, or None for a miss.

    As the lecture says: descend the hierarchy, skip a subtree when the ray misses its bounding
    box, test the primitives with the ray transformed into each node's local coordinates (the
    parameter ``t`` is the same in every frame), keep the closest intersection. This is the fast
    version: the scene is flattened once (cached on ``root``, with world-space boxes) and the
    descent is done for all nodes at once with numpy; it makes, and counts, exactly the tests of
    :func:`pick_descend`, the readable version.

    Parameters
    ----------
    root : Node
    ray : Ray
    use_bounds : bool
        False tests every primitive (brute force, see :func:`pick_brute_force`).
    stats : PickStats or dict, optional
        Incremented by the number of box tests and primitive tests made.

    Returns
    -------
    Hit or None

    Examples
    --------
    >>> from course.transforms import trans3
    >>> near, far = Node("near", trans3(0, 0, 1), [Sphere([0, 0, 0], 0.5)]), Node("far", None, [Sphere([0, 0, 0], 1)])
    >>> hit = pick(Node("scene", None, [], [far, near]), Ray([0, 0, 5], [0, 0, -1]))
    >>> hit.path, hit.t
    (('scene', 'near'), 3.5)
    """
    flat = _flat_of(root)
    o, d = _ray_arrays(ray)
    if use_bounds:
        inv_d = _inverse_direction(d)
        missed = np.flatnonzero(_misses(o, inv_d, *flat.sub_T))  # one slab test per subtree box, all at once
        N = len(flat.nodes)
        mark = np.bincount(missed + 1, minlength=N + 1) - np.bincount(flat.end[missed], minlength=N + 1)
        tested = flat.has_sub & (np.cumsum(mark)[:-1] == 0)  # no ancestor's box was missed
        entered = tested.copy()
        entered[missed] = False
        own = np.flatnonzero(entered & flat.has_prims & flat.has_children)
        ok = entered & flat.has_prims
        ok[own] = ~_misses(o, inv_d, flat.own_T[0][:, own], flat.own_T[1][:, own])
        n_box = int(tested.sum()) + own.size
    else:
        ok, n_box = flat.has_prims, 0
    best, n_prim = (np.inf, -1, -1), 0
    for kind, (node_idx, prim_idx, params) in flat.kinds.items():
        sel = np.flatnonzero(ok[node_idx])
        n_prim += sel.size
        if sel.size == 0:
            continue
        ni = node_idx[sel]
        Ro = flat.inv_R[ni] @ o + flat.inv_p[ni]  # the ray in each node's local coordinates
        D = flat.inv_R[ni] @ d
        t = _first_t(*_INTERVALS[kind](Ro, D, *(p[sel] for p in params)))
        j = np.lexsort((prim_idx[sel], ni, t))[0]
        if (t[j], ni[j], prim_idx[sel][j]) < best:
            best = (t[j], ni[j], prim_idx[sel][j])
    _count(stats, n_box, n_prim)
    t, i, k = best
    if not np.isfinite(t):
        return None
    local = flat.inv_R[i] @ (o + t * d) + flat.inv_p[i]
    return Hit(flat.path(i), float(t), o + t * d, int(k), local, flat.nodes[i])


def pick_brute_force(root, ray, *, stats=None):
    """Every primitive of the scene against the ray, no bounding boxes: the reference :func:`pick` must equal.

    >>> pick_brute_force(Node("n", None, [Sphere([0, 0, 0], 1)]), Ray([0, 0, 5], [0, 0, -1])).t
    4.0
    """
    return pick(root, ray, use_bounds=False, stats=stats)


def pick_descend(root, ray, *, use_bounds=True, stats=None):
    """The lecture's hierarchical pick written out plainly, one node at a time (same result as :func:`pick`).

    >>> pick_descend(Node("n", None, [Sphere([0, 0, 0], 1)]), Ray([0, 0, 5], [0, 0, -1])).t
    4.0
    """
    flat = _flat_of(root)  # the nodes in drawing order, with their cached world bounding boxes
    o, d = _ray_arrays(ray)
    inv_d = _inverse_direction(d)
    best, n_box, n_prim = None, 0, 0
    stack = [(0, o, d)]  # node index, the ray in the node's PARENT coordinates
    while stack:
        i, o_up, d_up = stack.pop()
        node = flat.nodes[i]
        if use_bounds:
            if not flat.has_sub[i]:
                continue  # nothing to hit below
            n_box += 1
            if _misses(o, inv_d, flat.sub_T[0][:, i : i + 1], flat.sub_T[1][:, i : i + 1])[0]:
                continue  # the ray misses the box: skip the whole subtree
        o_loc = node.inverse[:3, :3] @ o_up + node.inverse[:3, 3]  # the ray in local coordinates
        d_loc = node.inverse[:3, :3] @ d_up
        test_primitives = bool(node.primitives)
        if use_bounds and node.primitives and node.children:
            n_box += 1
            test_primitives = not _misses(o, inv_d, flat.own_T[0][:, i : i + 1], flat.own_T[1][:, i : i + 1])[0]
        if test_primitives:
            for k, prim in enumerate(node.primitives):
                n_prim += 1
                t = float(_first_t(*prim._interval(o_loc, d_loc)))
                if t < np.inf and (best is None or t < best[0]):
                    best = (t, i, k, o_loc + t * d_loc)
        stack.extend((c, o_loc, d_loc) for c in reversed(flat.children_of(i)))
    _count(stats, n_box, n_prim)
    if best is None:
        return None
    t, i, k, local = best
    return Hit(flat.path(i), t, o + t * d, k, local, flat.nodes[i])


def _lift_frames(F):
    if F.shape[-1] == 4:
        return F
    out = np.zeros(F.shape[:-2] + (4, 4))
    out[..., :2, :2], out[..., :2, 3] = F[..., :2, :2], F[..., :2, 2]
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    return out


def chain_scene(chain, q, radius, *, name="chain") -> Node:
    """A chain at ``q`` as a pickable scene: one capsule of ``radius`` per link, nested like the chain.

    The root (``name``, identity) holds link 0, which holds link 1, ... Link node ``i`` is named
    by the integer ``i``, sits in joint ``i``'s frame (relative to link ``i - 1``'s) and holds the
    capsule from joint ``i`` to joint ``i + 1`` (the end point for the last link). So
    ``hit.path[-1]`` is the link index, and :func:`hit_link` gives ``(i, s)`` for
    ``chain.point_on_link(q, i, s)``. 2D chains lie in the plane z = 0.

    Examples
    --------
    >>> from course.chain import planar_chain
    >>> scene = chain_scene(planar_chain([1, 1]), [0, np.pi / 2], 0.1)
    >>> hit = pick(scene, Ray([1, 0.5, 5], [0, 0, -1]))
    >>> hit.path, hit_link(hit)
    (('chain', 0, 1), (1, 0.5))
    """
    radius = as_scalar(radius, "radius", nonnegative=True)
    F = _lift_frames(chain.frames(q))
    P = F[:, :3, 3]
    F_inv = np.linalg.inv(F)
    child = None
    for i in range(chain.n - 1, -1, -1):
        rel = F[0] if i == 0 else F_inv[i - 1] @ F[i]
        b = F_inv[i, :3, :3] @ P[i + 1] + F_inv[i, :3, 3]
        child = Node(i, rel, (Capsule(np.zeros(3), b, radius),), () if child is None else (child,))
    return Node(name, None, (), (child,))


def hit_link(hit) -> tuple[int, float]:
    """``(i, s)`` of a hit on a :func:`chain_scene`: link ``i``, fraction ``s`` in [0, 1] along it.

    >>> from course.chain import planar_chain
    >>> hit_link(pick(chain_scene(planar_chain([2]), [0], 0.1), Ray([0.5, 0, 1], [0, 0, -1])))
    (0, 0.25)
    """
    prim = hit.node.primitives[hit.primitive] if hit is not None and hit.node is not None else None
    if not isinstance(prim, Capsule) or isinstance(hit.path[-1], bool) or not isinstance(hit.path[-1], int):
        raise ValueError("hit must be a Hit on a link of a chain_scene (a capsule in a node named by its index)")
    return hit.path[-1], prim.fraction(hit.local_point)


# --------------------------------------------------------------------------- 2D picking
def _closest_on_segments(A, B, P):
    """Distance from P to segments AB and the fraction s of the closest point, broadcasting."""
    ab, ap = B - A, P - A
    L2 = _dot(ab, ab)
    s = np.clip(_dot(ap, ab) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    s = np.where(L2 > 0, s, 0.0)
    return np.linalg.norm(ap - s[..., None] * ab, axis=-1), s


def closest_on_segments(segments, xy):
    """Distance from ``xy`` to each segment and the fraction ``s`` (0 at the start, 1 at the end) of the closest point.

    Parameters
    ----------
    segments : (N, 2, d) array_like
        ``segments[i] = (start, end)``.
    xy : (d,) array_like

    Returns
    -------
    distances : (N,) ndarray
    s : (N,) ndarray

    Examples
    --------
    >>> d, s = closest_on_segments([[[0, 0], [2, 0]]], [1.5, 1])
    >>> d.tolist(), s.tolist()
    ([1.0], [0.75])
    """
    S = as_finite(segments, "segments")
    p = as_finite(xy, "xy", shape=(None,))
    if S.ndim != 3 or S.shape[1] != 2 or S.shape[2] != p.size:
        raise ValueError(f"segments must have shape (N, 2, {p.size}) like xy, got {S.shape}")
    return _closest_on_segments(S[:, 0], S[:, 1], p)


def pick_2d(points_or_segments, xy, tolerance):
    """Index of the nearest joint (points ``(N, d)``) or link (segments ``(N, 2, d)``) within ``tolerance`` of ``xy``.

    The lecture's 2D selection, in world coordinates: convert the click to world coordinates
    first (:func:`data_from_pixel`), and the tolerance too (:func:`pixels_to_data`), or use
    :func:`pick_2d_on_axes`. Ties go to the lowest index; nothing within ``tolerance`` gives None.
    The segments of a chain are ``np.stack([P[:-1], P[1:]], axis=1)`` for ``P = chain.joint_positions(q)``.

    Examples
    --------
    >>> P = np.array([[0, 0], [1, 0], [2, 0]])
    >>> pick_2d(P, [1.05, 0.02], 0.1), pick_2d(P, [1.5, 0.5], 0.1)
    (1, None)
    >>> pick_2d(np.stack([P[:-1], P[1:]], axis=1), [1.5, 0.05], 0.1)
    1
    """
    tol = as_scalar(tolerance, "tolerance", nonnegative=True)
    X = as_finite(points_or_segments, "points_or_segments")
    p = as_finite(xy, "xy", shape=(None,))
    if X.ndim == 2 and X.shape[1] == p.size:
        dist = np.linalg.norm(X - p, axis=1)
    elif X.ndim == 3 and X.shape[1] == 2 and X.shape[2] == p.size:
        dist = _closest_on_segments(X[:, 0], X[:, 1], p)[0]
    else:
        raise ValueError(
            f"points_or_segments must be points (N, {p.size}) or segments (N, 2, {p.size}) like xy, got {X.shape}"
        )
    if dist.size == 0:
        return None
    i = int(np.argmin(dist))
    return i if dist[i] <= tol else None


# ------------------------------------------------------------------ matplotlib axes (duck-typed)
def _linear_only(ax, axes=("x", "y")):
    for a in axes:
        scale = getattr(ax, f"get_{a}scale")()
        if scale != "linear":
            raise ValueError(f"ax must have linear scales for picking, got {a}scale={scale!r}")


def data_from_pixel(ax, x_px, y_px) -> np.ndarray:
    """Display pixel (matplotlib's ``event.x, event.y``, origin bottom-left) -> data coordinates of ``ax``.

    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 10); ax.set_ylim(0, 5); fig.canvas.draw()
    (0.0, 10.0)
    (0.0, 5.0)
    >>> data_from_pixel(ax, *ax.transData.transform((4, 2))).round(9).tolist()
    [4.0, 2.0]
    """
    return np.asarray(ax.transData.inverted().transform((as_scalar(x_px, "x_px"), as_scalar(y_px, "y_px"))))


def pixels_to_data(ax, tolerance_px) -> float:
    """A pixel distance in data units of ``ax``: the larger of its x and y extents (exact for an equal aspect).

    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 10); ax.set_ylim(0, 10); ax.set_aspect("equal"); fig.canvas.draw()
    (0.0, 10.0)
    (0.0, 10.0)
    >>> round(float(pixels_to_data(ax, 5) / (10 / ax.bbox.height * 5)), 9)
    1.0
    """
    tol = as_scalar(tolerance_px, "tolerance_px", nonnegative=True)
    _linear_only(ax)
    inv = ax.transData.inverted()
    p0, px, py = inv.transform([(0.0, 0.0), (tol, 0.0), (0.0, tol)])
    return float(max(np.linalg.norm(px - p0), np.linalg.norm(py - p0)))


def pick_2d_on_axes(ax, points_or_segments, x_px, y_px, *, tolerance_px=5.0):
    """:func:`pick_2d` for a click on matplotlib axes: data points and click compared in pixels.

    Working in display pixels keeps the tolerance round on screen whatever the axes' aspect.

    Parameters
    ----------
    ax : matplotlib Axes (2D)
    points_or_segments : (N, 2) or (N, 2, 2) array_like
        Data coordinates.
    x_px, y_px : float
        ``event.x, event.y`` (display pixels, origin bottom-left).
    tolerance_px : float

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 3); ax.set_ylim(-1, 1); fig.canvas.draw()
    (0.0, 3.0)
    (-1.0, 1.0)
    >>> P = np.array([[0, 0], [1, 0], [2, 0]])
    >>> x, y = ax.transData.transform((1, 0)) + 3
    >>> pick_2d_on_axes(ax, P, x, y, tolerance_px=5)
    1
    """
    _linear_only(ax)
    X = as_finite(points_or_segments, "points_or_segments")
    if X.shape[-1] != 2 or X.ndim not in (2, 3):
        raise ValueError(f"points_or_segments must have shape (N, 2) or (N, 2, 2), got {X.shape}")
    pix = np.asarray(ax.transData.transform(X.reshape(-1, 2))).reshape(X.shape)
    return pick_2d(pix, [as_scalar(x_px, "x_px"), as_scalar(y_px, "y_px")], tolerance_px)


def _pixels_to_ndc(A2, viewport):
    """(4, 4) map from clip coordinates whose x, y are the axes' 2D data coordinates to OpenGL clip coordinates.

    ``A2`` is the (3, 3) affine 2D data -> display pixels; the result sends pixels to NDC over ``viewport``.
    """
    x0, y0, w, h = viewport
    N = np.array([[2 / w, 0, 0, -2 * x0 / w - 1], [0, 2 / h, 0, -2 * y0 / h - 1], [0, 0, 1, 0], [0, 0, 0, 1]])
    G = np.eye(4)
    G[:2, :2], G[:2, 3] = A2[:2, :2], A2[:2, 2]
    return N @ G


def _axes_viewport(ax):
    b = ax.bbox
    return check_viewport((b.x0, b.y0, b.width, b.height))


def axes2d_camera(ax):
    """``(modelview, projection, viewport)`` equivalent to 2D matplotlib axes, for the OpenGL-style functions.

    World = data coordinates (z = 0 is the plane of the axes), window = display pixels
    (``event.x, event.y``), viewport = the axes' pixel box. The projection is orthographic
    (depth ``z`` in ``[-1, 1]``), so :func:`drag_in_screen_plane` moves a point by the pixel
    delta converted to data units. Draw the figure first: the transforms follow the last draw.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 4); ax.set_ylim(0, 2); fig.canvas.draw()
    (0.0, 4.0)
    (0.0, 2.0)
    >>> M, P, vp = axes2d_camera(ax)
    >>> np.allclose(project([1, 1, 0], M, P, vp)[:2], ax.transData.transform((1, 1)))
    True
    """
    _linear_only(ax)
    vp = _axes_viewport(ax)
    A2 = np.asarray(ax.transData.get_affine().get_matrix())
    depth = np.diag([1.0, 1.0, -1.0, 1.0])  # glOrtho with near = -1, far = 1 along z
    return np.eye(4), _pixels_to_ndc(A2, vp) @ depth, vp


def axes3d_camera(ax):
    """``(modelview, projection, viewport)`` of an mplot3d ``Axes3D`` as it was last drawn, OpenGL-style.

    How mplot3d relates to OpenGL: ``ax.get_proj()`` returns one matrix
    ``M = projM @ viewM @ worldM`` (column vectors, like OpenGL): ``worldM`` scales the data
    limits to the box of ``ax.get_box_aspect()``, ``viewM`` is a look-at from the eye set by
    ``elev``/``azim``/``roll`` (the modelview's job), ``projM`` a perspective (or, with
    ``proj_type="ortho"``, orthographic) projection. ``proj3d.proj_transform`` divides by w and
    the result is not NDC but the 2D data coordinates of the axes, which ``ax.transData``
    maps to display pixels; and mplot3d's depth row is not OpenGL's (in perspective its clip z
    is constant). So here: modelview = identity (world = data coordinates); projection =
    (pixels -> NDC over the viewport) @ (the 2D ``transData``) @ ``M``, with ``M``'s depth row
    replaced by an OpenGL one whose near and far planes enclose the data box (near in front
    of the eye); viewport = the axes' pixel box. Then :func:`project` gives exactly the pixel
    where matplotlib draws a point, and ``zwin`` grows away from the eye.

    Linear scales only. Call ``fig.canvas.draw()`` after ``view_init``/``set_xlim`` so that the
    axes' pixel box is current (the widgets' redraws do this).

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> from mpl_toolkits.mplot3d import proj3d
    >>> fig = plt.figure(); ax = fig.add_subplot(projection="3d"); ax.view_init(30, 40); fig.canvas.draw()
    >>> M, P, vp = axes3d_camera(ax)
    >>> x, y, _ = proj3d.proj_transform(0.2, 0.3, 0.4, ax.get_proj())
    >>> np.allclose(project([0.2, 0.3, 0.4], M, P, vp)[:2], ax.transData.transform((x, y)))
    True
    """
    _linear_only(ax, ("x", "y", "z"))
    vp = _axes_viewport(ax)
    Mm = np.array(ax.get_proj(), dtype=float)
    lims = [ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()]
    corners = np.array(np.meshgrid(*lims, indexing="ij")).reshape(3, -1).T
    Ch = np.c_[corners, np.ones(len(corners))]
    w = Ch @ Mm[3]
    G = Mm.copy()
    if np.allclose(Mm[3, :3], 0.0):  # orthographic: w is constant, depth is mplot3d's z / w
        s = (Ch @ Mm[2]) / w
        lo, hi = s.min(), s.max()
        pad = 0.5 * (hi - lo) + 1e-9
        lo, hi = lo - pad, hi + pad
        G[2] = (2.0 * Mm[2] - (hi + lo) * Mm[3]) / (hi - lo)
    else:  # perspective: w = -z_eye, the distance in front of the eye along the view axis
        n = 0.5 * w.min() if w.min() > 0 else 1e-3 * abs(w).max()  # the eye may sit inside a zoomed-in box
        f = 2.0 * abs(w).max()
        G[2] = (f + n) / (f - n) * Mm[3] - 2.0 * f * n / (f - n) * np.array([0.0, 0.0, 0.0, 1.0])
    A2 = np.asarray(ax.transData.get_affine().get_matrix())
    return np.eye(4), _pixels_to_ndc(A2, vp) @ G, vp


def ray_from_axes3d(ax, x_px, y_px) -> Ray:
    """The ray under display pixel ``(x_px, y_px)`` (``event.x, event.y``) of an mplot3d axes, in data coordinates.

    It passes through every data point matplotlib draws at that pixel, whatever ``view_init``,
    limits or projection type (see :func:`axes3d_camera`); its direction points away from the viewer.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig = plt.figure(); ax = fig.add_subplot(projection="3d"); ax.view_init(elev=90, azim=-90); fig.canvas.draw()
    >>> r = ray_from_axes3d(ax, *ax.bbox.get_points().mean(axis=0))
    >>> bool(r.direction[2] < -0.99)     # looking straight down
    True
    """
    return ray_through_pixel(x_px, y_px, *axes3d_camera(ax))


# ------------------------------------------------------------------------------- dragging
def drag_in_screen_plane(anchor_world, from_px, to_px, modelview, projection, viewport) -> np.ndarray:
    """The lecture's "déplacement parallèle au plan écran": move ``anchor_world`` with the mouse.

    The mouse moved from window pixel ``from_px`` to ``to_px`` (y from the bottom). The anchor
    keeps its window depth ``zwin`` and its window x, y move by the same pixel vector, so the
    point stays in the plane through it parallel to the screen and, if it was under the mouse,
    stays under it. In an orthographic or 2D view this is the pixel delta converted to world units.

    Parameters
    ----------
    anchor_world : (3,) array_like, or (2,) for a point of the plane z = 0 (2D views)
    from_px, to_px : (2,) array_like
    modelview, projection : (4, 4) array_like
    viewport : (4,) array_like

    Returns
    -------
    ndarray of the anchor's shape
        A (2,) anchor gives the x, y of the result (exact when the view looks along z, as 2D axes do).

    Examples
    --------
    >>> P, M, vp = ortho(0, 10, 0, 10), np.eye(4), (0, 0, 100, 100)
    >>> drag_in_screen_plane([5, 5], [50, 50], [60, 50], M, P, vp)   # 10 pixels = 1 unit
    array([6., 5.])
    """
    a = as_finite(anchor_world, "anchor_world", shape=(None,))
    if a.size not in (2, 3):
        raise ValueError(f"anchor_world must have shape (2,) or (3,), got {a.shape}")
    a3 = np.append(a, 0.0) if a.size == 2 else a
    delta = as_finite(to_px, "to_px", shape=(2,)) - as_finite(from_px, "from_px", shape=(2,))
    win = project(a3, modelview, projection, viewport)
    moved = unproject([win[0] + delta[0], win[1] + delta[1], win[2]], modelview, projection, viewport)
    return moved[: a.size]


# -------------------------------------------------------- OpenGL's selection mode (GL_SELECT)
@dataclass(frozen=True)
class HitRecord:
    """One hit record of OpenGL's selection buffer: the name stack at the time, and the depth range.

    ``zmin`` and ``zmax`` are window depths in [0, 1] stored like OpenGL as unsigned 32-bit
    integers, ``round(depth * DEPTH_MAX)``; :attr:`depth_min` and :attr:`depth_max` give them back.
    The buffer holds, per record: ``len(names), zmin, zmax, *names``.

    >>> r = HitRecord((1, 2), 0, DEPTH_MAX)
    >>> r.depth_max, r.buffer()
    (1.0, [2, 0, 4294967295, 1, 2])
    """

    names: tuple
    zmin: int
    zmax: int

    @property
    def depth_min(self) -> float:
        return self.zmin / DEPTH_MAX

    @property
    def depth_max(self) -> float:
        return self.zmax / DEPTH_MAX

    def buffer(self) -> list:
        return [len(self.names), self.zmin, self.zmax, *self.names]


_CLIP_PLANES = np.array([[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]], float)


def _clip_polygon(V):
    """Sutherland-Hodgman in homogeneous clip space against -w <= x, y, z <= w; V (k, 4)."""
    poly = list(V)
    for plane in _CLIP_PLANES:
        if not poly:
            break
        out = []
        for i, cur in enumerate(poly):
            prev = poly[i - 1]
            dc, dp = plane @ cur, plane @ prev
            if dc >= 0:
                if dp < 0:
                    out.append(prev + (cur - prev) * (dp / (dp - dc)))
                out.append(cur)
            elif dp >= 0:
                out.append(prev + (cur - prev) * (dp / (dp - dc)))
        poly = out
    return np.array(poly).reshape(-1, 4)


def _capsule_mesh(a, b, r, resolution):
    """Triangles (M, 3, 3) of a capsule (a sphere when a == b): two hemispheres and the cylinder between."""
    w = b - a
    L = np.linalg.norm(w)
    w = w / L if L > 0 else np.array([0.0, 0.0, 1.0])
    u = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    res = max(int(resolution), 4)
    m = max(res // 4, 2)
    phis = np.concatenate([np.linspace(-np.pi / 2, 0, m + 1), np.linspace(0, np.pi / 2, m + 1)])
    centers = np.concatenate([np.repeat(a[None], m + 1, 0), np.repeat(b[None], m + 1, 0)])
    th = np.linspace(0, 2 * np.pi, res, endpoint=False)
    ring = np.cos(th)[:, None] * u + np.sin(th)[:, None] * v  # (res, 3)
    V = centers[:, None] + r * (np.cos(phis)[:, None, None] * ring + np.sin(phis)[:, None, None] * w)
    j, j1 = np.arange(res), (np.arange(res) + 1) % res
    lo, hi = V[:-1], V[1:]
    t1 = np.stack([lo[:, j], lo[:, j1], hi[:, j1]], axis=2)
    t2 = np.stack([lo[:, j], hi[:, j1], hi[:, j]], axis=2)
    return np.concatenate([t1.reshape(-1, 3, 3), t2.reshape(-1, 3, 3)])


def _box_mesh(lo, hi):
    c = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(3, -1).T  # corner index = 4x + 2y + z
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return np.array([[c[f[0]], c[f[k]], c[f[k + 1]]] for f in faces for k in (1, 2)])


class SelectMode:
    """An emulation of OpenGL's selection mode, to replay the lecture's code call by call.

    ``SelectMode(modelview, projection, viewport)`` is ``glSelectBuffer`` + ``glRenderMode(GL_SELECT)``
    with those matrices current (``projection`` already multiplied by :func:`pick_matrix`, as
    ``gluPickMatrix`` is called before ``gluPerspective``). Then, as in OpenGL:

    - :meth:`init_names`, :meth:`push_name`, :meth:`load_name`, :meth:`pop_name` edit the name stack;
    - ``draw_*`` "draw" primitives: one that meets the clip volume (the pick region) after
      ``projection @ modelview @ transform`` sets the hit flag and widens the depth range;
    - whenever the name stack changes after a hit, and at :meth:`end` (``glRenderMode(GL_RENDER)``),
      a :class:`HitRecord` (names, zmin, zmax) is written. :meth:`end` returns them in drawing order.

    OpenGL's rules are kept: ``load_name`` on an empty stack is an error (the lecture's
    ``glInitNames(); glLoadName(1);`` needs a ``glPushName(0)`` in between), so is ``pop_name``
    on an empty stack. Spheres and capsules are drawn as triangle meshes of ``resolution``
    segments around, like ``gluSphere``.

    Examples
    --------
    >>> vp = (0, 0, 100, 100)
    >>> P = pick_matrix(50, 50, 5, 5, vp) @ perspective(60, 1, 1, 10)
    >>> gl = SelectMode(look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), P, vp)
    >>> gl.init_names(); gl.push_name(0)
    >>> gl.load_name(1); gl.draw_sphere([0, 0, 0], 1)        # under the cursor
    >>> gl.load_name(2); gl.draw_sphere([3, 0, 0], 1)        # elsewhere: no hit
    >>> [r.names for r in gl.end()]
    [(1,)]
    """

    def __init__(self, modelview, projection, viewport, *, resolution=16):
        self.modelview = as_finite(modelview, "modelview", shape=(4, 4))
        self.projection = as_finite(projection, "projection", shape=(4, 4))
        self.viewport = check_viewport(viewport)
        self.resolution = int(resolution)
        self._names, self._records, self._ended = [], [], False
        self._reset_hit()

    def _reset_hit(self):
        self._hit, self._zmin, self._zmax = False, np.inf, -np.inf

    def _write_record(self):
        if self._hit:
            z = np.clip([self._zmin, self._zmax], 0.0, 1.0)
            self._records.append(HitRecord(tuple(self._names), *(int(round(v * DEPTH_MAX)) for v in z)))
        self._reset_hit()

    def _check_open(self):
        if self._ended:
            raise ValueError("this SelectMode has ended (glRenderMode(GL_RENDER) was called): make a new one")

    # -- the name stack
    def init_names(self):
        """``glInitNames()``: empty the name stack."""
        self._check_open()
        self._write_record()
        self._names.clear()

    def push_name(self, name):
        """``glPushName(name)``."""
        self._check_open()
        self._write_record()
        self._names.append(name)

    def load_name(self, name):
        """``glLoadName(name)``: replace the top of the name stack."""
        self._check_open()
        if not self._names:
            raise ValueError("load_name on an empty name stack is GL_INVALID_OPERATION: call push_name(0) first")
        self._write_record()
        self._names[-1] = name

    def pop_name(self):
        """``glPopName()``."""
        self._check_open()
        if not self._names:
            raise ValueError("pop_name on an empty name stack is GL_STACK_UNDERFLOW")
        self._write_record()
        self._names.pop()

    def end(self) -> list[HitRecord]:
        """``numHits = glRenderMode(GL_RENDER)``: write the pending record, return all records in drawing order."""
        self._check_open()
        self._write_record()
        self._ended = True
        return list(self._records)

    @property
    def buffer(self) -> list:
        """The select buffer as OpenGL fills it: ``[len(names), zmin, zmax, *names]`` per record."""
        return [v for r in self._records for v in r.buffer()]

    # -- drawing
    def _clip(self, points, transform):
        A = self.projection @ self.modelview
        if transform is not None:
            A = A @ _node_transform(transform)
        P = as_finite(points, "points")
        if P.shape[-1] != 3:
            raise ValueError(f"points must have 3 coordinates, got shape {P.shape}")
        return P @ A[:, :3].T + A[:, 3]

    def _depths(self, C):
        z = (C[..., 2] / C[..., 3] + 1.0) / 2.0
        self._hit = True
        self._zmin, self._zmax = min(self._zmin, float(z.min())), max(self._zmax, float(z.max()))

    def draw_points(self, points, transform=None):
        """``glBegin(GL_POINTS)``: points (N, 3) in object coordinates (``transform``: object -> world)."""
        self._check_open()
        C = self._clip(np.reshape(points, (-1, 3)), transform)
        inside = np.all(C @ _CLIP_PLANES.T >= 0, axis=1)
        if inside.any():
            self._depths(C[inside])

    def draw_lines(self, segments, transform=None):
        """``glBegin(GL_LINES)``: segments (N, 2, 3), clipped like OpenGL (Liang-Barsky in clip space)."""
        self._check_open()
        C = self._clip(np.reshape(segments, (-1, 2, 3)), transform)
        d0, d1 = C[:, 0] @ _CLIP_PLANES.T, C[:, 1] @ _CLIP_PLANES.T  # (N, 6)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = d0 / (d0 - d1)
        enter = np.where((d0 < 0) & (d1 >= 0), u, 0.0).max(axis=1)
        leave = np.where((d0 >= 0) & (d1 < 0), u, 1.0).min(axis=1)
        ok = ~np.any((d0 < 0) & (d1 < 0), axis=1) & (enter <= leave)
        if ok.any():
            c0, c1 = C[ok, 0], C[ok, 1]
            ends = np.concatenate([c0 + enter[ok, None] * (c1 - c0), c0 + leave[ok, None] * (c1 - c0)])
            self._depths(ends)

    def draw_triangles(self, triangles, transform=None):
        """``glBegin(GL_TRIANGLES)``: triangles (N, 3, 3), clipped against the view volume."""
        self._check_open()
        C = self._clip(np.reshape(triangles, (-1, 3, 3)), transform)
        dist = C @ _CLIP_PLANES.T  # (N, 3, 6)
        out = np.any(np.all(dist < 0, axis=1), axis=1)
        inside = np.all(dist >= 0, axis=(1, 2))
        kept = [C[inside].reshape(-1, 4)] if inside.any() else []
        for i in np.flatnonzero(~out & ~inside):
            poly = _clip_polygon(C[i])
            if len(poly):
                kept.append(poly)
        if kept:
            self._depths(np.concatenate(kept))

    def draw_sphere(self, center, radius, transform=None):
        """A sphere as a triangle mesh (``gluSphere``)."""
        c = _point3(center, "center")
        self.draw_triangles(_capsule_mesh(c, c, as_scalar(radius, "radius", nonnegative=True), self.resolution),
                            transform)

    def draw_capsule(self, a, b, radius, transform=None):
        """A capsule (a link) as a triangle mesh."""
        r = as_scalar(radius, "radius", nonnegative=True)
        self.draw_triangles(_capsule_mesh(_point3(a, "a"), _point3(b, "b"), r, self.resolution), transform)

    def draw_box(self, lo, hi, transform=None):
        """An axis-aligned box as 12 triangles."""
        self.draw_triangles(_box_mesh(_point3(lo, "lo"), _point3(hi, "hi")), transform)

    def draw(self, primitive, transform=None):
        """Draw a :class:`Sphere`, :class:`Box`, :class:`Capsule` or :class:`Segment2D` (as a line)."""
        if isinstance(primitive, Sphere):
            self.draw_sphere(primitive.center, primitive.radius, transform)
        elif isinstance(primitive, Box):
            self.draw_box(primitive.lo, primitive.hi, transform)
        elif isinstance(primitive, Capsule):
            self.draw_capsule(primitive.a, primitive.b, primitive.radius, transform)
        elif isinstance(primitive, Segment2D):
            self.draw_lines([[primitive.a, primitive.b]], transform)
        else:
            raise TypeError(f"primitive must be a Sphere, Box, Capsule or Segment2D, got {type(primitive).__name__}")


def select(root, x, y, dx, dy, modelview, projection, viewport, *, resolution=16) -> list[HitRecord]:
    """OpenGL-style selection of the scene ``root`` in the ``dx`` x ``dy`` pixel box around window pixel ``(x, y)``.

    What the lecture's code does: ``gluPickMatrix(x, y, dx, dy, viewport)`` before the
    projection, ``glRenderMode(GL_SELECT)``, ``glInitNames()``, then each node is drawn between
    ``glPushName(node.name)`` and ``glPopName()`` with its world transform, so a record's names are
    the node's path. Returns the hit records in drawing order: every node with a primitive in the
    region (not only the nearest: sort by ``zmin`` for that, or follow up with :func:`pick`).

    Examples
    --------
    >>> from course.transforms import trans3
    >>> scene = Node("scene", None, [], [Node("a", None, [Sphere([0, 0, 0], 1)]),
    ...                                  Node("b", trans3(3, 0, 0), [Sphere([0, 0, 0], 1)])])
    >>> M, P, vp = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), perspective(60, 1, 1, 10), (0, 0, 100, 100)
    >>> [r.names for r in select(scene, 50, 50, 5, 5, M, P, vp)]
    [('scene', 'a')]
    """
    if not isinstance(root, Node):
        raise TypeError(f"root must be a Node, got {type(root).__name__}")
    P = pick_matrix(x, y, dx, dy, viewport) @ as_finite(projection, "projection", shape=(4, 4))
    gl = SelectMode(modelview, P, viewport, resolution=resolution)
    gl.init_names()
    stack = [(root, np.eye(4))]
    while stack:
        item = stack.pop()
        if item is None:
            gl.pop_name()
            continue
        node, W = item
        W = W @ node.transform
        gl.push_name(node.name)
        for prim in node.primitives:
            gl.draw(prim, W)
        stack.append(None)
        stack.extend((c, W) for c in reversed(node.children))
    return gl.end()
