"""Linear algebra of the lecture: singular value decomposition, truncated pseudo-inverse, null space.

``svd`` is a readable teaching implementation (one-sided Jacobi rotations), the one the
chapter on the SVD shows and checks against :func:`numpy.linalg.svd`. ``pinv`` is the
lecture's truncated pseudo-inverse ``A+ = V S^-1 U^T`` where ``1/s_i`` is replaced by 0
when ``s_i < rcond * s_0``; ``null_space_projector`` is the lecture's ``J+ J - I``.

The solvers use numpy's SVD (or closed forms for 2 x n Jacobians) for speed; the
results are the same.

>>> import numpy as np
>>> A = np.array([[3.0, 0.0], [0.0, 2.0], [0.0, 0.0]])
>>> U, s, Vt = svd(A)
>>> s
array([3., 2.])
>>> pinv(A)
array([[0.33333333, 0.        , 0.        ],
       [0.        , 0.5       , 0.        ]])
"""

from __future__ import annotations

import math

import numpy as np

from ._validate import as_finite, as_scalar

__all__ = ["svd", "pinv", "null_space_projector"]


def _as_matrix(A, name: str = "A", *, batch: bool = False) -> np.ndarray:
    A = as_finite(A, name)
    if A.ndim != 2 and not (batch and A.ndim > 2):
        want = "(m, n)" + (" or a stack (..., m, n)" if batch else "")
        raise ValueError(f"{name} must be a matrix of shape {want}, got shape {A.shape}")
    return A


def svd(A, *, tol: float = 1e-15, max_sweeps: int = 60):
    """Singular value decomposition ``A = U @ diag(s) @ Vt`` by one-sided Jacobi rotations.

    The algorithm (Hestenes, 1958) orthogonalises the columns of a working copy ``W`` of
    ``A``: for every pair of columns ``(j, k)`` it applies the plane rotation that makes
    them orthogonal, accumulating the same rotations in ``V`` so that ``W = A V`` stays
    true. When every pair is orthogonal, the column norms of ``W`` are the singular
    values and the normalised columns are ``U``. A wide matrix is handled through its
    transpose.

    Parameters
    ----------
    A : (m, n) array_like
        Any finite real matrix.
    tol : float, keyword-only
        A pair of columns counts as orthogonal when ``|w_j . w_k| <= tol * |w_j| |w_k|``.
    max_sweeps : int, keyword-only
        Cap on the number of sweeps over all pairs (a few suffice in practice).

    Returns
    -------
    U : (m, k) ndarray with orthonormal columns, ``k = min(m, n)``
    s : (k,) ndarray, the singular values, sorted in descending order (all >= 0)
    Vt : (k, n) ndarray with orthonormal rows

    The same shapes as ``numpy.linalg.svd(A, full_matrices=False)``. Singular vectors
    are unique only up to sign (and rotation within repeated singular values); where
    ``s_i = 0`` the column ``U[:, i]`` is completed to an orthonormal set.

    Examples
    --------
    >>> A = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    >>> U, s, Vt = svd(A)
    >>> s.round(6)
    array([9.525518, 0.514301])
    >>> bool(np.allclose(U @ np.diag(s) @ Vt, A))
    True
    >>> U.shape, Vt.shape
    ((3, 2), (2, 2))
    """
    A = _as_matrix(A)
    m, n = A.shape
    if m < n:  # wide: A^T = U' S V'^T, so A = V' S U'^T
        U, s, Vt = svd(A.T, tol=tol, max_sweeps=max_sweeps)
        return Vt.T, s, U.T
    W = A.copy()  # columns become U * s
    V = np.eye(n)
    for _ in range(max_sweeps):
        rotated = False
        for j in range(n - 1):
            for k in range(j + 1, n):
                alpha = float(W[:, j] @ W[:, j])
                beta = float(W[:, k] @ W[:, k])
                gamma = float(W[:, j] @ W[:, k])
                if gamma == 0.0 or abs(gamma) <= tol * math.sqrt(alpha * beta):
                    continue
                rotated = True
                # the rotation (c, s) = (cos t, sin t) that zeroes the off-diagonal entry of the
                # 2x2 Gram matrix [[alpha, gamma], [gamma, beta]] of the two columns:
                # tan(2t) = 2 gamma / (beta - alpha),
                # taking the smaller angle |t| <= pi/4 (Python floats: a huge zeta gives t = 0, not a warning)
                zeta = (beta - alpha) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                sn = c * t
                wj, wk = W[:, j].copy(), W[:, k]
                W[:, j] = c * wj - sn * wk
                W[:, k] = sn * wj + c * wk
                vj, vk = V[:, j].copy(), V[:, k]
                V[:, j] = c * vj - sn * vk
                V[:, k] = sn * vj + c * vk
        if not rotated:
            break
    s = np.sqrt(np.sum(W * W, axis=0))
    order = np.argsort(-s, kind="stable")
    s, W, V = s[order], W[:, order], V[:, order]
    U = np.zeros((m, n))
    tiny = (s[0] if n else 0.0) * max(m, n) * np.finfo(float).eps
    keep = s > tiny
    U[:, keep] = W[:, keep] / s[keep]
    s = np.where(keep, s, 0.0)
    # complete the columns of zero singular values to an orthonormal set (Gram-Schmidt on e_1, e_2, ...)
    for i in np.flatnonzero(~keep):
        for e in np.eye(m):
            u = e - U @ (U.T @ e)
            u = u - U @ (U.T @ u)  # twice is enough
            if np.linalg.norm(u) > 0.5:
                U[:, i] = u / np.linalg.norm(u)
                break
    return U, s, V.T


def pinv(A, rcond: float = 1e-3) -> np.ndarray:
    """Truncated pseudo-inverse ``A+ = V S^-1 U^T``: ``1/s_i`` becomes 0 where ``s_i < rcond * s_0``.

    The lecture's rule for singular (``s_i = 0``) and badly conditioned (``s_i << s_0``)
    matrices. ``A+ @ b`` is then the least-squares solution of ``A x = b`` of minimum
    norm (for the truncated ``A``). Accepts a stack ``(..., m, n)`` of matrices.

    Parameters
    ----------
    A : (m, n) or (..., m, n) array_like
    rcond : float
        Relative cut-off, ``>= 0``; ``0`` keeps every non-zero singular value.

    Returns
    -------
    (n, m) or (..., n, m) ndarray

    Examples
    --------
    >>> J = np.array([[1.0, 0.0], [0.0, 1e-6]])
    >>> pinv(J)                     # 1e-6 < 1e-3 * 1: dropped, not 1e6
    array([[1., 0.],
           [0., 0.]])
    >>> float(pinv(J, rcond=0)[1, 1])
    1000000.0
    """
    A = _as_matrix(A, batch=True)
    rcond = as_scalar(rcond, "rcond", nonnegative=True)
    if A.size == 0:
        return np.zeros(A.shape[:-2] + (A.shape[-1], A.shape[-2]))
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    keep = (s > 0) & (s >= rcond * s[..., :1])
    s_inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    return np.swapaxes(Vt, -1, -2) @ (s_inv[..., :, None] * np.swapaxes(U, -1, -2))


def null_space_projector(J, J_pinv=None, *, rcond: float = 1e-3) -> np.ndarray:
    """The lecture's ``J+ J - I`` (n, n): ``J (J+ J - I) C = 0`` for every ``C``.

    Sign convention: this is *minus* the orthogonal projector onto the null space of
    ``J``. The lecture's preferred-pose step ``L = J+ E + (J+ J - I) C`` with
    ``C_i = w_i (Q_i - Qpref_i)`` therefore moves ``Q`` by ``-P C``, i.e. *toward*
    ``Qpref``, inside the null space where it does not disturb the end point.

    Parameters
    ----------
    J : (m, n) or (..., m, n) array_like
    J_pinv : (n, m) array_like, optional
        A pseudo-inverse already computed (e.g. truncated); default ``pinv(J, rcond)``.
    rcond : float, keyword-only
        Used only when ``J_pinv`` is not given.

    Examples
    --------
    >>> J = np.array([[1.0, 1.0]])
    >>> N = null_space_projector(J)
    >>> N
    array([[-0.5,  0.5],
           [ 0.5, -0.5]])
    >>> bool(np.allclose(J @ N @ np.array([3.0, -7.0]), 0.0))
    True
    """
    J = _as_matrix(J, "J", batch=True)
    if J_pinv is None:
        J_pinv = pinv(J, rcond)
    else:
        J_pinv = as_finite(J_pinv, "J_pinv")
        want = J.shape[:-2] + (J.shape[-1], J.shape[-2])
        if J_pinv.shape != want:
            raise ValueError(f"J_pinv must have shape {want} (the shape of J transposed), got {J_pinv.shape}")
    return J_pinv @ J - np.eye(J.shape[-1])
