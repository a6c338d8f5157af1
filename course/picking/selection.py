"""OpenGL's selection mode (GL_SELECT) in numpy: the name stack, ``gluPickMatrix`` and hit records.

:class:`SelectMode` replays the lecture's code call by call (``glInitNames``, ``glPushName``,
``glLoadName``, drawing, ``glRenderMode(GL_RENDER)``); :func:`select` runs it on a
:class:`course.picking.scene.Node` scene, pushing each node's name while its primitives are drawn.

>>> from course.picking.camera import look_at, perspective
>>> from course.picking.scene import Node, Sphere
>>> M, P, vp = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), perspective(60, 1, 1, 10), (0, 0, 100, 100)
>>> [r.names for r in select(Node("ball", None, [Sphere([0, 0, 0], 1)]), 50, 50, 5, 5, M, P, vp)]
[('ball',)]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course._validate import as_finite, as_scalar, check_finite_result
from course.maths.geometry import as_length, as_point3, box_corners, capsule_frame
from course.picking.camera import _clip_matrix, check_viewport, pick_matrix
from course.picking.scene import Box, Capsule, Node, Segment2D, Sphere, _node_transform

__all__ = ["SelectMode", "HitRecord", "select", "DEPTH_MAX"]

#: Largest depth of a hit record: window depths in [0, 1] are stored as ``round(z * DEPTH_MAX)``.
DEPTH_MAX = 2**32 - 1

#: The finest mesh :class:`SelectMode` draws spheres and capsules with (segments around).
MAX_RESOLUTION = 1024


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
    w, u, v = capsule_frame(a, b)
    res = resolution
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


def _check_resolution(resolution) -> int:
    r = as_scalar(resolution, "resolution")
    if r != int(r) or not 4 <= r <= MAX_RESOLUTION:
        raise ValueError(f"resolution must be an integer in [4, {MAX_RESOLUTION}] (segments around a sphere), got {r}")
    return int(r)


def _box_mesh(lo, hi):
    c = box_corners(lo, hi)  # corner index = 4x + 2y + z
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
    >>> from course.picking.camera import look_at, perspective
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
        self.resolution = _check_resolution(resolution)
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
    def _clip(self, points, transform, name, per=()):
        """Clip coordinates of ``points`` (N, *per, 3) in object coordinates (a flat list of points is accepted)."""
        P = as_finite(points, name)
        if P.size % (3 * int(np.prod(per))) or (P.ndim > 1 and P.shape[-1] != 3):
            raise ValueError(f"{name} must have shape (N, {', '.join(map(str, per + (3,)))}), got shape {P.shape}")
        P = P.reshape((-1, *per, 3))
        A = _clip_matrix(self.modelview, self.projection)
        if transform is not None:
            A = A @ _node_transform(transform)
        with np.errstate(over="ignore", invalid="ignore"):
            C = P @ A[:, :3].T + A[:, 3]
        return check_finite_result(C, f"the clip coordinates of {name} (projection @ modelview @ transform @ {name})")

    def _depths(self, C):
        z = (C[..., 2] / C[..., 3] + 1.0) / 2.0
        self._hit = True
        self._zmin, self._zmax = min(self._zmin, float(z.min())), max(self._zmax, float(z.max()))

    def draw_points(self, points, transform=None):
        """``glBegin(GL_POINTS)``: points (N, 3) in object coordinates (``transform``: object -> world)."""
        self._check_open()
        C = self._clip(points, transform, "points")
        inside = np.all(C @ _CLIP_PLANES.T >= 0, axis=1)
        if inside.any():
            self._depths(C[inside])

    def draw_lines(self, segments, transform=None):
        """``glBegin(GL_LINES)``: segments (N, 2, 3), clipped like OpenGL (Liang-Barsky in clip space)."""
        self._check_open()
        C = self._clip(segments, transform, "segments", (2,))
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
        C = self._clip(triangles, transform, "triangles", (3,))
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
        c = as_point3(center, "center")
        self.draw_triangles(_capsule_mesh(c, c, as_length(radius, "radius"), self.resolution), transform)

    def draw_capsule(self, a, b, radius, transform=None):
        """A capsule (a link) as a triangle mesh."""
        r = as_length(radius, "radius")
        self.draw_triangles(_capsule_mesh(as_point3(a, "a"), as_point3(b, "b"), r, self.resolution), transform)

    def draw_box(self, lo, hi, transform=None):
        """An axis-aligned box as 12 triangles."""
        self.draw_triangles(_box_mesh(as_point3(lo, "lo"), as_point3(hi, "hi")), transform)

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
    >>> from course.picking.camera import look_at, perspective
    >>> from course.maths.transforms import trans3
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
