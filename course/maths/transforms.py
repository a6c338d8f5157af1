"""Homogeneous transforms in 2D (3x3) and 3D (4x4).

Column-vector convention, as in OpenGL and the lecture: a point ``p`` is moved by
``T @ [p, 1]``, and ``A @ B`` applies ``B`` first, then ``A``. Angles are in radians.

>>> import numpy as np
>>> T = compose(trans2(1, 0), rot2(np.pi / 2))
>>> np.round(apply(T, [1, 0]), 12)
array([1., 1.])
"""

from __future__ import annotations

import math

import numpy as np

from course._validate import as_finite, as_scalar

__all__ = [
    "rot2",
    "trans2",
    "rot3",
    "trans3",
    "compose",
    "inverse",
    "apply",
    "rotation_part",
    "translation_part",
    "skew",
    "unit",
    "wrap_angle",
]


def wrap_angle(a):
    """Wrap angles (radians) into ``(-pi, pi]``; arrays stay arrays.

    ``a`` must be finite real numbers: None, NaN, inf, complex values and text are an error
    naming ``a`` (a NaN angle has no wrapped value).

    >>> wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi / 2])).round(12)
    array([ 3.14159265,  3.14159265, -1.57079633])
    """
    if type(a) is float:
        if not math.isfinite(a):
            raise ValueError(f"a must be a finite angle, got {a}")
    elif not (type(a) is np.ndarray and a.dtype == np.float64):
        a = as_finite(a, "a")  # (float arrays, the solvers' case, are checked after the work: one dot product)
    w = np.remainder(np.asarray(a) + np.pi, 2.0 * np.pi) - np.pi  # [-pi, pi), NaN where a is NaN or inf
    flat = w.ravel()
    if not math.isfinite(flat.dot(flat)):
        raise ValueError(f"a must be finite angles (no NaN or inf), got {np.asarray(a).tolist()}")
    w = np.where(w == -np.pi, np.pi, w)
    return w if w.ndim else float(w)


def rot2(theta) -> np.ndarray:
    """Rotation by ``theta`` radians about the origin of the plane, as a (3, 3) matrix.

    >>> np.round(rot2(np.pi / 2) @ [1, 0, 1], 12)
    array([0., 1., 1.])
    """
    theta = as_scalar(theta, "theta")
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def trans2(x, y) -> np.ndarray:
    """Translation by ``(x, y)`` as a (3, 3) matrix.

    >>> trans2(2, 3) @ [0, 0, 1]
    array([2., 3., 1.])
    """
    T = np.eye(3)
    T[0, 2] = as_scalar(x, "x")
    T[1, 2] = as_scalar(y, "y")
    return T


def unit(v, name: str = "axis") -> np.ndarray:
    """Return ``v`` divided by its length; a zero vector is a ValueError.

    The length is taken after scaling by the largest component, so huge or tiny vectors normalise too.

    >>> unit([0, 0, 2])
    array([0., 0., 1.])
    >>> unit([1e300, 1e300, 0]).round(12).tolist()
    [0.707106781187, 0.707106781187, 0.0]
    """
    v = as_finite(v, name, shape=(None,))
    scale = np.abs(v).max(initial=0.0)
    if scale == 0:
        raise ValueError(f"{name} must be a non-zero vector, got {v.tolist()}")
    v = v / scale
    return v / np.linalg.norm(v)


def skew(v) -> np.ndarray:
    """The (3, 3) matrix ``K`` with ``K @ w == cross(v, w)``.

    >>> skew([0, 0, 1]) @ [1, 0, 0]
    array([0., 1., 0.])
    """
    x, y, z = as_finite(v, "v", shape=(3,))
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rot3(axis, theta) -> np.ndarray:
    """Rotation by ``theta`` radians about the unit vector along ``axis`` (Rodrigues), (4, 4).

    >>> np.round(rot3([0, 0, 1], np.pi / 2) @ [1, 0, 0, 1], 12)
    array([0., 1., 0., 1.])
    """
    k = unit(as_finite(axis, "axis", shape=(3,)))
    theta = as_scalar(theta, "theta")
    K = skew(k)
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * (K @ K)
    return T


def trans3(x, y, z) -> np.ndarray:
    """Translation by ``(x, y, z)`` as a (4, 4) matrix.

    >>> trans3(1, 2, 3)[:3, 3]
    array([1., 2., 3.])
    """
    T = np.eye(4)
    T[:3, 3] = [as_scalar(x, "x"), as_scalar(y, "y"), as_scalar(z, "z")]
    return T


def _as_transform(T, name: str = "T") -> np.ndarray:
    T = as_finite(T, name)
    if T.ndim != 2 or T.shape[0] != T.shape[1] or T.shape[0] not in (3, 4):
        raise ValueError(f"{name} must be a (3, 3) or (4, 4) homogeneous transform, got shape {T.shape}")
    return T


def compose(*transforms) -> np.ndarray:
    """Product ``T1 @ T2 @ ...`` of transforms of the same size (the last is applied first).

    >>> compose(trans2(1, 0), trans2(0, 2))[:2, 2]
    array([1., 2.])
    """
    if not transforms:
        raise ValueError("compose needs at least one transform")
    out = _as_transform(transforms[0], "transforms[0]")
    for i, T in enumerate(transforms[1:], start=1):
        T = _as_transform(T, f"transforms[{i}]")
        if T.shape != out.shape:
            raise ValueError(f"transforms[{i}] has shape {T.shape}, expected {out.shape} like transforms[0]")
        out = out @ T
    return out


#: how far from orthonormal (entries of ``R^T R - I``) and from ``(0, ..., 0, 1)`` a rigid transform's blocks may be
RIGID_ATOL = 1e-9


def inverse(T) -> np.ndarray:
    """Inverse of a rigid transform (rotation and translation), without a general matrix inverse.

    ``(R, p)^-1 = (R^T, -R^T p)``, which is the inverse only when ``R`` is orthonormal. So
    ``T`` must be rigid: ``R^T R = I`` and last row ``(0, ..., 0, 1)``, to
    :data:`RIGID_ATOL`; anything else (a scaling, a shear, a projection) is a ValueError
    naming ``T`` rather than a wrong answer. Use ``numpy.linalg.inv`` for a general matrix.

    >>> T = compose(trans3(1, 2, 3), rot3([1, 1, 0], 0.7))
    >>> np.allclose(inverse(T) @ T, np.eye(4))
    True
    >>> inverse(np.diag([2.0, 1.0, 1.0]))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: T must be a rigid transform (orthonormal rotation block, last row (0, 0, 1)); use numpy.linalg.inv...
    """
    T = _as_transform(T)
    d = T.shape[0] - 1
    R, p = T[:d, :d], T[:d, d]
    bottom = np.eye(d + 1)[d]
    if not (np.allclose(R.T @ R, np.eye(d), rtol=0.0, atol=RIGID_ATOL)
            and np.allclose(T[d], bottom, rtol=0.0, atol=RIGID_ATOL)):
        raise ValueError(f"T must be a rigid transform (orthonormal rotation block, last row "
                         f"{tuple(int(v) for v in bottom)}); use numpy.linalg.inv for others")
    out = np.eye(d + 1)
    out[:d, :d] = R.T
    out[:d, d] = -R.T @ p
    return out


def apply(T, points) -> np.ndarray:
    """Apply transform ``T`` to a point ``(d,)`` or to points ``(B, d)``.

    >>> apply(trans3(1, 0, 0), [[0, 0, 0], [1, 1, 1]])
    array([[1., 0., 0.],
           [2., 1., 1.]])
    """
    T = _as_transform(T)
    d = T.shape[0] - 1
    P = as_finite(points, "points")
    if P.ndim not in (1, 2) or P.shape[-1] != d:
        raise ValueError(f"points must have shape ({d},) or (B, {d}) for a {T.shape} transform, got {P.shape}")
    return P @ T[:d, :d].T + T[:d, d]


def rotation_part(T) -> np.ndarray:
    """The (d, d) rotation block of a homogeneous transform.

    >>> rotation_part(trans2(1, 2))
    array([[1., 0.],
           [0., 1.]])
    """
    T = _as_transform(T)
    d = T.shape[0] - 1
    return T[:d, :d].copy()


def translation_part(T) -> np.ndarray:
    """The (d,) translation column of a homogeneous transform.

    >>> translation_part(trans2(4, 5))
    array([4., 5.])
    """
    T = _as_transform(T)
    d = T.shape[0] - 1
    return T[:d, d].copy()
