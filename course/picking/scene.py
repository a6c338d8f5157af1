"""The pickable scene: primitives (spheres, boxes, capsules, planar segments) in a hierarchy of nodes, and pick.

The lecture's "modèle hiérarchique" and "boîtes englobantes": a :class:`Node` has a frame, its
primitives and its children; :func:`pick` descends the hierarchy with the ray in each node's
local coordinates, skips subtrees whose bounding box the ray misses, and returns the NEAREST
:class:`Hit`. :func:`pick_descend` is the same descent written plainly, one node at a time,
:func:`pick_brute_force` the reference without boxes. :func:`chain_scene` turns a chain at ``q``
into a scene of capsules, :func:`hit_link` a hit on it into ``(link, fraction)``.

>>> scene = Node("scene", np.eye(4), [Sphere([0, 0, 0], 1.0)])
>>> hit = pick(scene, Ray([0, 0, 5], [0, 0, -1]))
>>> hit.path, hit.t, hit.point.tolist()
(('scene',), 4.0, [0.0, 0.0, 1.0])
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from course._validate import as_flag, as_q, as_sequence
from course.kinematics.chain import _as_chain
from course.maths.geometry import MAX_COORDINATE, as_bounded, as_length, as_point3, box_corners
from course.picking.rays import (
    Ray,  # noqa: F401  (the examples use it)
    _box_interval,
    _capsule_interval,
    _first_hit,
    _first_t,
    _ray_arrays,
    _segment2d_interval,
    _sphere_interval,
)

__all__ = [
    "Sphere", "Box", "Capsule", "Segment2D",
    "Node", "Hit", "PickStats", "pick", "pick_brute_force", "pick_descend", "chain_scene", "hit_link",
]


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
        return _first_hit(self._interval, ray)


class Sphere(_Primitive):
    """A ball: ``center`` (3,) (or (2,), lifted to z = 0), ``radius >= 0``.

    >>> Sphere([0, 0, 0], 2).bounds()[1].tolist()
    [2.0, 2.0, 2.0]
    """

    __slots__ = ("center", "radius")
    kind = "sphere"

    def __init__(self, center, radius):
        self._set(center=as_point3(center, "center"), radius=as_length(radius, "radius"))

    def bounds(self):
        return self.center - self.radius, self.center + self.radius

    def world_bounds(self, W, sigma=None):
        return _rounded_segment_bounds(W, self.center, self.center, self.radius, sigma)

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
        lo, hi = as_point3(lo, "lo"), as_point3(hi, "hi")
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
        self._set(a=as_point3(a, "a"), b=as_point3(b, "b"), radius=as_length(radius, "radius"))

    def bounds(self):
        return np.minimum(self.a, self.b) - self.radius, np.maximum(self.a, self.b) + self.radius

    def world_bounds(self, W, sigma=None):
        return _rounded_segment_bounds(W, self.a, self.b, self.radius, sigma)

    def _interval(self, Ro, D):
        return _capsule_interval(Ro, D, self.a, self.b, self.radius)

    def fraction(self, point) -> float:
        """Where the point closest to ``point`` on the axis lies: 0 at ``a``, 1 at ``b``."""
        ab = self.b - self.a
        L2 = float(ab @ ab)
        return 0.0 if L2 == 0 else float(np.clip((as_point3(point, "point") - self.a) @ ab / L2, 0.0, 1.0))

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
        a, b = as_point3(a, "a"), as_point3(b, "b")
        if a[2] != 0 or b[2] != 0:
            raise ValueError(f"a and b must lie in the plane z = 0, got a={a.tolist()}, b={b.tolist()}")
        self._set(a=a, b=b, tolerance=as_length(tolerance, "tolerance"))

    def bounds(self):
        pad = np.array([self.tolerance, self.tolerance, 0.0])
        return np.minimum(self.a, self.b) - pad, np.maximum(self.a, self.b) + pad

    def world_bounds(self, W, sigma=None):
        return _rounded_segment_bounds(W, self.a, self.b, self.tolerance, sigma)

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
    T = as_bounded(T, "transform")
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
    if scale == 0 or abs(np.linalg.det(T[:3, :3] / scale)) <= 1e-12:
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
    P = box_corners(lo, hi) @ T[:3, :3].T + T[:3, 3]
    return P.min(axis=0), P.max(axis=0)


def _rounded_segment_bounds(W, a, b, r, sigma=None):
    """Axis-aligned box around the points within ``r`` of segment ``ab`` (a sphere when a == b) moved by ``W``.

    ``sigma`` bounds W's largest stretch (computed when None): the radius grows by at most that much.
    """
    sigma = _stretch_bound(W[:3, :3]) if sigma is None else sigma
    a, b = W[:3, :3] @ a + W[:3, 3], W[:3, :3] @ b + W[:3, 3]
    return np.minimum(a, b) - r * sigma, np.maximum(a, b) + r * sigma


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
    >>> from course.maths.transforms import trans3
    >>> arm = Node("arm", trans3(1, 0, 0), [Sphere([0, 0, 0], 0.5)])
    >>> root = Node("root", None, [], [arm])
    >>> [b.round(6).tolist() for b in root.bounds]   # (lo, hi), padded by ~1e-9
    [[0.5, -0.5, -0.5], [1.5, 0.5, 0.5]]
    """

    __slots__ = ("name", "transform", "primitives", "children", "_inverse", "_flat")

    def __init__(self, name, transform=None, primitives=(), children=()):
        T = _node_transform(transform)
        T.setflags(write=False)
        primitives, children = as_sequence(primitives, "primitives"), as_sequence(children, "children")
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
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is checked below, with a message
            for i, (node, p) in enumerate(zip(nodes, parent, strict=True)):
                W = node.transform if p < 0 else worlds[p] @ node.transform
                worlds[i] = W
                inv[i] = node.inverse if p < 0 else node.inverse @ inv[p]  # world -> local
                if node.primitives and np.all(np.isfinite(W)):
                    sigma = _stretch_bound(W[:3, :3])
                    boxes = [prim.world_bounds(W, sigma) for prim in node.primitives]
                    own[i] = _pad(np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0))
                elif node.primitives:
                    own[i] = np.nan
        sub = own.copy()
        for i in range(N - 1, 0, -1):  # children after parents: accumulate upwards, no recursion
            p = parent[i]
            np.minimum(sub[p, 0], sub[i, 0], out=sub[p, 0])
            np.maximum(sub[p, 1], sub[i, 1], out=sub[p, 1])
        self.has_prims = np.array([bool(n.primitives) for n in nodes])
        if not (np.all(np.isfinite(inv)) and np.all(np.isfinite(own[self.has_prims]))):
            raise ValueError("the scene's transforms compose to values too large for float64: scale the scene down")
        self.inv_R, self.inv_p = inv[:, :3, :3].copy(), inv[:, :3, 3].copy()
        # how much the world -> local maps of the nodes with primitives can stretch a ray (infinity norms):
        # |inv_R x + inv_p| <= gain |x| + offset and |inv_R x| >= |x| / shrink, for a one-line range check per pick
        tested = np.flatnonzero(self.has_prims)
        world_R = np.array([worlds[i][:3, :3] for i in tested]).reshape(-1, 3, 3)
        self.ray_range = (float(np.abs(self.inv_R[tested]).sum(axis=2).max(initial=0.0)),
                          float(np.abs(self.inv_p[tested]).max(initial=0.0)),
                          float(np.abs(world_R).sum(axis=2).max(initial=0.0)))
        self.own, self.sub = own, sub
        self.own_T = (np.ascontiguousarray(own[:, 0].T), np.ascontiguousarray(own[:, 1].T))  # (3, N) rows
        self.sub_T = (np.ascontiguousarray(sub[:, 0].T), np.ascontiguousarray(sub[:, 1].T))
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


def _check_ray_in_range(flat, o, d):
    """The ray in each node's local coordinates must stay in range, as :class:`Ray` demands of world rays.

    A bound on the scene's stretch (:attr:`_Flat.ray_range`) settles it in one line for almost every
    scene; only when the bound fails are the local rays computed, to name the node that is out of range.
    """
    gain, offset, shrink = flat.ray_range
    o_max, d_max = float(np.abs(o).max()), float(np.abs(d).max())
    if o_max * gain + offset <= MAX_COORDINATE and d_max * gain <= MAX_COORDINATE and d_max >= shrink / MAX_COORDINATE:
        return
    with np.errstate(over="ignore", invalid="ignore"):
        for i in np.flatnonzero(flat.has_prims):
            r, v = flat.inv_R[i] @ o + flat.inv_p[i], np.abs(flat.inv_R[i] @ d).max()
            if not (np.abs(r).max() <= MAX_COORDINATE and 1.0 / MAX_COORDINATE <= v <= MAX_COORDINATE):
                raise ValueError(f"the ray in the coordinates of node {flat.path(i)} is out of range (coordinates "
                                 f"beyond {MAX_COORDINATE:g} or a direction shorter than {1.0 / MAX_COORDINATE:g}): "
                                 "scale the scene")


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
    >>> from course.maths.transforms import trans3
    >>> near, far = Node("near", trans3(0, 0, 1), [Sphere([0, 0, 0], 0.5)]), Node("far", None, [Sphere([0, 0, 0], 1)])
    >>> hit = pick(Node("scene", None, [], [far, near]), Ray([0, 0, 5], [0, 0, -1]))
    >>> hit.path, hit.t
    (('scene', 'near'), 3.5)
    """
    use_bounds = as_flag(use_bounds, "use_bounds")
    flat = _flat_of(root)
    o, d = _ray_arrays(ray)
    _check_ray_in_range(flat, o, d)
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
    use_bounds = as_flag(use_bounds, "use_bounds")
    flat = _flat_of(root)  # the nodes in drawing order, with their cached world bounding boxes
    o, d = _ray_arrays(ray)
    _check_ray_in_range(flat, o, d)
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
    >>> from course.kinematics.chain import planar_chain
    >>> scene = chain_scene(planar_chain([1, 1]), [0, np.pi / 2], 0.1)
    >>> hit = pick(scene, Ray([1, 0.5, 5], [0, 0, -1]))
    >>> hit.path, hit_link(hit)
    (('chain', 0, 1), (1, 0.5))
    """
    q = as_q(q, _as_chain(chain).n, batch=False)
    radius = as_length(radius, "radius")
    F = _lift_frames(chain.frames(q))
    P = as_bounded(F[:, :3, 3], "the chain's joint positions at q")
    F_inv = np.linalg.inv(F)
    child = None
    for i in range(chain.n - 1, -1, -1):
        rel = F[0] if i == 0 else F_inv[i - 1] @ F[i]
        b = F_inv[i, :3, :3] @ P[i + 1] + F_inv[i, :3, 3]
        child = Node(i, rel, (Capsule(np.zeros(3), b, radius),), () if child is None else (child,))
    return Node(name, None, (), (child,))


def hit_link(hit) -> tuple[int, float]:
    """``(i, s)`` of a hit on a :func:`chain_scene`: link ``i``, fraction ``s`` in [0, 1] along it.

    >>> from course.kinematics.chain import planar_chain
    >>> hit_link(pick(chain_scene(planar_chain([2]), [0], 0.1), Ray([0.5, 0, 1], [0, 0, -1])))
    (0, 0.25)
    """
    if not isinstance(hit, Hit):
        raise TypeError(f"hit must be a Hit (what pick returns), got {type(hit).__name__}")
    prim = hit.node.primitives[hit.primitive] if hit.node is not None else None
    if not isinstance(prim, Capsule) or isinstance(hit.path[-1], bool) or not isinstance(hit.path[-1], int):
        raise ValueError("hit must be a Hit on a link of a chain_scene (a capsule in a node named by its index)")
    return hit.path[-1], prim.fraction(hit.local_point)

