"""Elementary geometry shared by picking and plotting: box corners, the frame of a capsule, closest points on segments.

Written once here so that what :mod:`course.picking.scene` tests, what :mod:`course.picking.selection` rasterises,
what :mod:`course.picking.camera` encloses and what :mod:`course.plots.plotting` draws are the same shapes.

>>> box_corners([0, 0, 0], [1, 2, 3])[[0, 1, 7]].tolist()
[[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [1.0, 2.0, 3.0]]
"""

from __future__ import annotations

import numpy as np

from course._validate import as_finite, as_scalar
from course.maths.transforms import unit

__all__ = [
    "MAX_COORDINATE", "box_corners", "capsule_frame", "closest_on_segments", "as_bounded", "as_point3", "as_length",
]

#: Largest coordinate, length or radius picking accepts: squared distances stay below float64's 1.8e308.
MAX_COORDINATE = 1e150


def box_corners(lo, hi) -> np.ndarray:
    """The ``2**d`` corners ``(2**d, d)`` of the axis-aligned box ``lo, hi``; corner ``k`` takes ``hi`` where bit
    ``d - 1 - j`` of ``k`` is set (in 3D: ``k = 4 x + 2 y + z``), so two corners share an edge when their indices
    differ by one bit. ``lo > hi`` is allowed (an inverted axis range gives the same corners).

    >>> box_corners([0, 0], [1, 2]).tolist()
    [[0.0, 0.0], [0.0, 2.0], [1.0, 0.0], [1.0, 2.0]]
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(lo.size, -1).T


def capsule_frame(a, b):
    """An orthonormal frame ``(w, u, v)`` around the axis of the capsule (or segment) from ``a`` to ``b``.

    ``w`` is the unit axis (``+z`` when ``a == b``, a sphere), ``u`` and ``v`` span the plane across it.

    >>> [f.tolist() for f in capsule_frame([0, 0, 0], [0, 0, 2])]
    [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    """
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    w = unit(d) if np.any(d) else np.array([0.0, 0.0, 1.0])
    u = unit(np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0]))
    return w, u, np.cross(w, u)


def _dot(a, b):
    """Dot products over the last axis, broadcasting."""
    return np.einsum("...i,...i->...", a, b)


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
        ``segments[i] = (start, end)``; coordinates at most :data:`MAX_COORDINATE` in magnitude.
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
    S = as_bounded(segments, "segments")
    p = as_bounded(xy, "xy", shape=(None,))
    if S.ndim != 3 or S.shape[1] != 2 or S.shape[2] != p.size:
        raise ValueError(f"segments must have shape (N, 2, {p.size}) like xy, got {S.shape}")
    return _closest_on_segments(S[:, 0], S[:, 1], p)


def as_bounded(value, name: str, *, shape: tuple | None = None) -> np.ndarray:
    """``as_finite``, and every entry at most :data:`MAX_COORDINATE` in magnitude (the message names ``name``).

    >>> as_bounded([1e200], "c")
    Traceback (most recent call last):
    ...
    ValueError: c must have entries of magnitude <= 1e+150 (larger ones overflow squared distances), got [1e+200]
    """
    arr = as_finite(value, name, shape=shape)
    if arr.size and np.abs(arr).max() > MAX_COORDINATE:
        raise ValueError(f"{name} must have entries of magnitude <= {MAX_COORDINATE:g} "
                         f"(larger ones overflow squared distances), got {arr.tolist()}")
    return arr


def as_point3(p, name: str) -> np.ndarray:
    """A (3,) point of bounded coordinates; a (2,) point is lifted to the plane z = 0.

    >>> as_point3([1, 2], "center").tolist()
    [1.0, 2.0, 0.0]
    """
    p = as_bounded(p, name)
    if p.shape == (2,):
        return np.append(p, 0.0)
    if p.shape != (3,):
        raise ValueError(f"{name} must be a point of shape (3,) (or (2,), lifted to z = 0), got shape {p.shape}")
    return p


def as_length(value, name: str) -> float:
    """A length (radius, tolerance) ``0 <= value <= MAX_COORDINATE``, as a float.

    >>> as_length(0.5, "radius")
    0.5
    """
    x = as_scalar(value, name, nonnegative=True)
    if x > MAX_COORDINATE:
        raise ValueError(f"{name} must be <= {MAX_COORDINATE:g} (larger ones overflow squared distances), got {x}")
    return x
