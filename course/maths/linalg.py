"""Linear algebra of the lecture: singular value decomposition, truncated pseudo-inverse, null space.

``svd`` is a readable teaching implementation (one-sided Jacobi rotations), the one the
chapter on the SVD shows and checks against :func:`numpy.linalg.svd`. ``pinv`` is the
lecture's truncated pseudo-inverse ``A+ = V S^-1 U^T`` where ``1/s_i`` is replaced by 0
when ``s_i < rcond * s_0``; ``null_space_projector`` is the lecture's ``J+ J - I``.

The solvers apply them without forming the matrices: :func:`pinv_solve` is ``A+ b`` and
:func:`null_space_step` is ``(J+ J - I) C``, both with the same truncation rule as
``pinv``. For the ``2 x n`` Jacobians of planar chains they use a closed form (the
eigen-decomposition of the symmetric ``2 x 2`` matrix ``J J^T``, :func:`sym2_eig`), which
runs on Python floats for one matrix and on arrays for a stack; otherwise numpy's SVD.

Scale: the public functions work at any magnitude a float has. A matrix (or vector) whose
largest entry is outside :data:`SAFE_RANGE` is first divided by a power of two near that
entry (exact, ``numpy.ldexp``), and the result scaled back; inside the range nothing is
done but one ``max``. (Unscaled, the Jacobi sweeps square entries: past about 1e154 the
squares overflow, below about 1e-160 they underflow, and the singular values came out 0.)
A result too large for a float (the pseudo-inverse of a matrix of ``1e-310``) is a
ValueError naming the argument.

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

from course._validate import as_finite, as_int, as_scalar, check_finite_result

__all__ = ["svd", "pinv", "pinv_solve", "null_space_projector", "null_space_step", "sym2_eig", "SAFE_RANGE"]

#: Largest magnitudes that need no scaling: squares and short sums of products of such entries are normal floats.
SAFE_RANGE = (1e-100, 1e100)


def _as_matrix(A, name: str = "A", *, batch: bool = False) -> np.ndarray:
    A = as_finite(A, name)
    if A.ndim != 2 and not (batch and A.ndim > 2):
        want = "(m, n)" + (" or a stack (..., m, n)" if batch else "")
        raise ValueError(f"{name} must be a matrix of shape {want}, got shape {A.shape}")
    return A


def _as_rows(b, name: str, A, A_name: str, what: str) -> np.ndarray:
    """``b`` as a finite float array with one entry per row (``what="row"``) or column of each matrix of ``A``."""
    b = as_finite(b, name)
    want = A.shape[:-2] + (A.shape[-1] if what == "column" else A.shape[-2],)
    if b.shape != want:
        raise ValueError(f"{name} must have shape {want} (one entry per {what} of {A_name}, of shape {A.shape}), "
                         f"got shape {b.shape}")
    return b


def _unit_scaled(X, axes: int):
    """``(X / 2**e, e)``: ``2**e`` near the largest magnitude of each matrix (``axes=2``) or vector (``axes=1``)
    of the stack ``X`` where that is outside :data:`SAFE_RANGE` (and not 0); ``e = 0`` elsewhere.

    Exact (a power of two). In the common case the cost is one ``max``; ``e`` is an int for one
    matrix (vector), an int array of the stack's shape otherwise.

    >>> X, e = _unit_scaled(np.array([[3e200, 0.0], [0.0, 1e200]]), 2)
    >>> X.round(3).tolist(), e
    ([[0.98, 0.0], [0.0, 0.327]], 666)
    """
    lo, hi = SAFE_RANGE
    if X.ndim == axes:
        big = float(np.max(np.abs(X), initial=0.0))
        if big == 0.0 or lo <= big <= hi:
            return X, 0
        e = math.frexp(big)[1]
        return np.ldexp(X, -e), e
    big = np.max(np.abs(X), axis=tuple(range(-axes, 0)), initial=0.0)
    e = np.where((big > 0.0) & ((big < lo) | (big > hi)), np.frexp(big)[1], 0)
    if not e.any():
        return X, 0
    return np.ldexp(X, -e.reshape(e.shape + (1,) * axes)), e


def _times_power_of_two(x, e, axes: int, what: str):
    """``x * 2**e`` (``e`` from :func:`_unit_scaled`, per matrix or vector of the stack), checked finite."""
    with np.errstate(over="ignore"):  # an overflow is the error below
        if np.ndim(e):
            x = np.ldexp(x, e.reshape(e.shape + (1,) * axes))
        elif e:
            x = np.ldexp(x, e)
    return check_finite_result(x, what)


# ---------------------------------------------------------------------------------------------
# Kernels for floats and arrays alike: one matrix runs on Python floats (the hot path of a
# single solve), a stack (..., m, n) on arrays, with the same lines of code and the same
# operations: products and sums go through BLAS (matmul of a stack gives the bits of
# ``ndarray.dot`` of each matrix, which costs half of ``@`` for one; einsum does not), and the functions
# that math and numpy compute differently (hypot, atan2) are numpy's in both. So one pose
# gives exactly what its row of a batch gives.
# ---------------------------------------------------------------------------------------------
def _pick(cond, a, b):
    """``np.where`` for arrays, a conditional expression for scalars."""
    if isinstance(cond, np.ndarray):
        return np.where(cond, a, b)
    return a if cond else b


def _col(w):
    """A per-matrix scalar ``(...)`` as a column ``(..., 1)`` that scales rows ``(..., n)``."""
    return w[..., None] if isinstance(w, np.ndarray) else w


def _matvec(A, x):
    """``A x`` for one matrix or a stack (batch first)."""
    return A.dot(x) if A.ndim == 2 else (A @ x[..., :, None])[..., 0]


def _rmatvec(A, y):
    """``A^T y`` for one matrix or a stack (batch first)."""
    return y.dot(A) if A.ndim == 2 else (y[..., None, :] @ A)[..., 0, :]


def _dot(a, b):
    """Dot products of the last axis: a float for two vectors, ``(...)`` for stacks."""
    return a.dot(b) if a.ndim == 1 else (a[..., None, :] @ b[..., :, None])[..., 0, 0]


def _gram2(J):
    """The entries ``a, b, c`` of ``J J^T = [[a, b], [b, c]]`` of a ``2 x n`` matrix (floats) or a stack (arrays)."""
    if J.ndim == 2:
        (a, b), (_, c) = J.dot(J.T).tolist()
        return a, b, c
    G = J @ np.swapaxes(J, -1, -2)  # the same products: a stack's matmul is each matrix's
    return G[..., 0, 0], G[..., 0, 1], G[..., 1, 1]


def _rows2(E):
    """The two components of ``E (..., 2)``: floats for one vector, arrays for a stack."""
    if E.ndim == 1:
        return E.tolist()
    return E[..., 0], E[..., 1]


def _combine_rows(J, y0, y1):
    """``J^T (y0, y1)`` for a ``2 x n`` matrix and two floats, or a stack and two arrays: the rows' combination."""
    if isinstance(y0, np.ndarray):
        return (np.stack([y0, y1], axis=-1)[..., None, :] @ J)[..., 0, :]
    return np.array([y0, y1]).dot(J)


def sym2_eig(a, b, c):
    """Eigenvalues ``l1 >= l2`` of the symmetric ``[[a, b], [b, c]]`` and the unit eigenvector ``(x, y)`` of ``l1``.

    The eigenvector of ``l2`` is ``(-y, x)``. ``a, b, c`` are floats (one matrix) or
    arrays of one shape (a stack); the results are of the same kind. The closed form
    behind the ``2 x n`` fast paths (``J J^T`` of a planar Jacobian); no input checks.

    >>> [float(v) for v in sym2_eig(2.0, 1.0, 2.0)]
    [3.0, 1.0, 0.7071067811865475, 0.7071067811865475]
    >>> l1, l2, x, y = sym2_eig(np.array([1.0, 4.0]), np.array([0.0, 0.0]), np.array([3.0, 4.0]))
    >>> l1, l2, x, y
    (array([3., 4.]), array([1., 4.]), array([0., 1.]), array([1., 0.]))
    """
    half = 0.5 * (a + c)
    r = _hypot(0.5 * (a - c), b)
    l1, l2 = half + r, half - r
    # two forms of the eigenvector of l1, (l1 - c, b) and (b, l1 - a): the larger one is accurate
    x1, y1, x2, y2 = l1 - c, b, b, l1 - a
    use1 = abs(x1) + abs(y1) >= abs(x2) + abs(y2)
    x, y = _pick(use1, x1, x2), _pick(use1, y1, y2)
    nrm = _hypot(x, y)
    iso = nrm == 0.0  # a multiple of I: any basis is an eigenbasis
    nrm = _pick(iso, 1.0, nrm)
    return l1, l2, _pick(iso, 1.0, x / nrm), _pick(iso, 0.0, y / nrm)


def _hypot(x, y):
    """``sqrt(x^2 + y^2)`` without overflow, by the same operations on floats and on arrays.

    (math.hypot and numpy.hypot round differently; this is neither, and is the same bits for both.)
    """
    scale = abs(x) + abs(y)
    scale = _pick(scale > 0.0, scale, 1.0)
    x, y = x / scale, y / scale
    return scale * (np.sqrt(x * x + y * y) if isinstance(scale, np.ndarray) else math.sqrt(x * x + y * y))


#: eigenvalues of ``J J^T`` below this fraction of the largest are rounding (singular values
#: below 1e-7 of the largest cannot be told from 0 through the Gram matrix): they count as 0
GRAM_RTOL = 1e-14


def _gram_eig2(J):
    """``sym2_eig`` of ``J J^T`` for a ``2 x n`` matrix or a stack, with the rounding-level eigenvalue set to 0."""
    l1, l2, x, y = sym2_eig(*_gram2(J))
    return l1, _pick(l2 > GRAM_RTOL * l1, l2, 0.0), x, y


def _singular_values2(l1, l2):
    """Singular values ``(..., 2)`` of a ``2 x n`` matrix from the eigenvalues of ``J J^T`` (rounding clipped at 0)."""
    return np.sqrt(np.maximum(np.stack([l1, l2], axis=-1), 0.0))


def _svd2(J):
    """``U (..., 2, 2), s (..., 2), Vt (..., 2, n)`` of a ``2 x n`` matrix or a stack, like ``numpy.linalg.svd``.

    From :func:`sym2_eig` of ``J J^T``; ``Vt``'s rows are ``J^T u_i / s_i`` (0 where ``s_i = 0``).
    """
    l1, l2, x, y = _gram_eig2(J)
    U = np.empty(np.shape(l1) + (2, 2))
    U[..., 0, 0], U[..., 1, 0], U[..., 0, 1], U[..., 1, 1] = x, y, -y, x
    s = _singular_values2(l1, l2)
    inv = _kept_inverse(s, s[..., :1], 0.0)
    return U, s, (np.swapaxes(U, -1, -2) @ J) * inv[..., :, None]


def _kept_inverse(s, s0, rcond):
    """The truncation rule of the lecture: ``1 / s`` where ``s >= rcond * s0`` (and ``s > 0``), else 0."""
    keep = (s > 0.0) & (s >= rcond * s0)
    return _pick(keep, 1.0 / _pick(keep, s, 1.0), 0.0)


def _pinv_apply(J, E, rcond, want_sv=False):
    """``(J+ E, singular values or None)`` with the truncated ``J+``; ``J (..., m, n)``, ``E (..., m)``; no checks."""
    if J.shape[-2] == 2:
        # J J^T = U diag(s^2) U^T, and J+ E = J^T U diag(1 / s^2) U^T E: the rule on s^2 is the rule on s
        l1, l2, x, y = _gram_eig2(J)
        i1 = _kept_inverse(l1, l1, rcond * rcond)
        i2 = _kept_inverse(l2, l1, rcond * rcond)
        e0, e1 = _rows2(E)
        a1 = (x * e0 + y * e1) * i1
        a2 = (x * e1 - y * e0) * i2
        L = _combine_rows(J, a1 * x - a2 * y, a1 * y + a2 * x)
        return L, (_singular_values2(l1, l2) if want_sv else None)
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    coef = _kept_inverse(s, s[..., :1], rcond) * np.einsum("...mk,...m->...k", U, E)
    return np.einsum("...kn,...k->...n", Vt, coef), (s if want_sv else None)


def _null_space_apply(J, C, rcond):
    """``(J+ J - I) C`` with the truncated ``J+``, without forming the projector; no checks."""
    return _pinv_apply(J, _matvec(J, C), rcond)[0] - C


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
        A pair of columns counts as orthogonal when ``|w_j . w_k| <= tol * |w_j| |w_k|``;
        ``0 < tol < 1`` (the singular values are accurate to about ``tol`` relative).
    max_sweeps : int, keyword-only
        Cap on the number of sweeps over all pairs, ``>= 1`` (a few suffice in practice).

    Returns
    -------
    U : (m, k) ndarray with orthonormal columns, ``k = min(m, n)``
    s : (k,) ndarray, the singular values, sorted in descending order (all >= 0)
    Vt : (k, n) ndarray with orthonormal rows

    Raises ``numpy.linalg.LinAlgError`` (a ``ValueError``) when the columns are still not
    orthogonal after ``max_sweeps`` sweeps: the values would be wrong.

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
    tol = as_scalar(tol, "tol", positive=True)
    if tol >= 1.0:
        raise ValueError(f"tol must be < 1 (a cosine between columns), got {tol}")
    max_sweeps = as_int(max_sweeps, "max_sweeps", minimum=1)
    A, e = _unit_scaled(A, 2)  # the sweeps square entries: keep them near 1 (exactly, by a power of two)
    U, s, Vt = _jacobi_svd(A.T if A.shape[0] < A.shape[1] else A, tol, max_sweeps)
    s = _times_power_of_two(s, e, 1, "svd(A)")  # (entries near 1.8e308 can have a larger singular value)
    # wide: A^T = U' S V'^T, so A = V' S U'^T
    return (Vt.T, s, U.T) if A.shape[0] < A.shape[1] else (U, s, Vt)


def _jacobi_svd(A, tol, max_sweeps):
    """The one-sided Jacobi sweeps of :func:`svd` on a checked tall ``(m, n)`` matrix, ``m >= n``."""
    m, n = A.shape
    W = A.copy()  # columns become U * s
    V = np.eye(n)
    # a column this small is zero at the precision of A: it counts as orthogonal to every other
    negligible = (max(m, n) * np.finfo(float).eps) ** 2 * float(np.sum(A * A))
    rotated = False
    for _ in range(max_sweeps):
        rotated = False
        for j in range(n - 1):
            for k in range(j + 1, n):
                alpha = float(W[:, j] @ W[:, j])
                beta = float(W[:, k] @ W[:, k])
                gamma = float(W[:, j] @ W[:, k])
                if gamma == 0.0 or min(alpha, beta) <= negligible or \
                        abs(gamma) <= tol * math.sqrt(alpha) * math.sqrt(beta):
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
    if rotated:
        raise np.linalg.LinAlgError(f"svd: the columns are not orthogonal (tol={tol:g}) after max_sweeps={max_sweeps}"
                                    " sweeps; allow more sweeps")
    s = np.sqrt(np.sum(W * W, axis=0))
    order = np.argsort(-s, kind="stable")
    s, W, V = s[order], W[:, order], V[:, order]
    U = np.zeros((m, n))
    # A column the sweeps treated as zero (norm^2 <= negligible: never rotated against the others, so its
    # direction is rounding noise) is a zero singular value; so is one below rounding relative to s_0.
    tiny = max((s[0] if n else 0.0) * max(m, n) * np.finfo(float).eps, math.sqrt(negligible))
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
    A, e = _unit_scaled(A, 2)  # (2**-e A)+ = 2**e A+
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    s_inv = _kept_inverse(s, s[..., :1], rcond)
    P = np.swapaxes(Vt, -1, -2) @ (s_inv[..., :, None] * np.swapaxes(U, -1, -2))
    return _times_power_of_two(P, -e, 2, "pinv(A)")


def pinv_solve(A, b, rcond: float = 1e-3) -> np.ndarray:
    """``A+ b`` with the truncated pseudo-inverse of :func:`pinv`, without forming ``A+``.

    The least-squares solution of minimum norm of ``A x = b`` (for the truncated ``A``);
    the step ``L = J+ E`` of the lecture's solver. Accepts stacks, batch first. For two
    rows it works on ``A A^T`` in closed form (fast, but a kept singular value ``s_i`` is
    only good to about ``eps (s_0 / s_i)^2`` relative, and one below ``1e-7 s_0`` counts as
    0, see :data:`GRAM_RTOL`: fine for the lecture's ``rcond``).

    Parameters
    ----------
    A : (m, n) or (B, m, n) array_like
    b : (m,) or (B, m) array_like
    rcond : float
        Relative cut-off, ``>= 0``.

    Returns
    -------
    (n,) or (B, n) ndarray

    Examples
    --------
    >>> J = np.array([[0.0, 0.0], [2.0, 1.0]])   # a stretched 2-link arm along x
    >>> pinv_solve(J, [0.0, 1.0])
    array([0.4, 0.2])
    >>> bool(np.allclose(pinv_solve(J, [0.3, 1.0]), pinv(J) @ [0.3, 1.0]))
    True
    """
    A = _as_matrix(A, batch=True)
    b = _as_rows(b, "b", A, "A", "row")
    rcond = as_scalar(rcond, "rcond", nonnegative=True)
    if A.size == 0:
        return np.zeros(A.shape[:-2] + (A.shape[-1],))
    (A, e), (b, f) = _unit_scaled(A, 2), _unit_scaled(b, 1)  # A+ b = 2**(f - e) (2**-e A)+ (2**-f b)
    return _times_power_of_two(_pinv_apply(A, b, rcond)[0], f - e, 1, "pinv_solve(A, b)")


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
        J, _ = _unit_scaled(J, 2)  # J+ J does not change when J is scaled
        J_pinv = pinv(J, rcond)
    else:
        J_pinv = as_finite(J_pinv, "J_pinv")
        want = J.shape[:-2] + (J.shape[-1], J.shape[-2])
        if J_pinv.shape != want:
            raise ValueError(f"J_pinv must have shape {want} (the shape of J transposed), got {J_pinv.shape}")
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is the error
        P = J_pinv @ J - np.eye(J.shape[-1])
    return check_finite_result(P, "J_pinv @ J")


def null_space_step(J, C, rcond: float = 1e-3) -> np.ndarray:
    """``(J+ J - I) C``, the lecture's null-space term, without forming the ``(n, n)`` projector.

    ``null_space_step(J, C) == null_space_projector(J) @ C``: ``J`` times it is 0, and it
    points against ``C``. Accepts stacks, batch first.

    Parameters
    ----------
    J : (m, n) or (B, m, n) array_like
    C : (n,) or (B, n) array_like
    rcond : float
        Truncation of ``J+``, ``>= 0``.

    Examples
    --------
    >>> null_space_step([[1.0, 1.0]], [3.0, -7.0])
    array([-5.,  5.])
    """
    J = _as_matrix(J, "J", batch=True)
    C = _as_rows(C, "C", J, "J", "column")
    rcond = as_scalar(rcond, "rcond", nonnegative=True)
    (J, _), (C, f) = _unit_scaled(J, 2), _unit_scaled(C, 1)  # linear in C, unchanged by a scale of J
    return _times_power_of_two(_null_space_apply(J, C, rcond), f, 1, "null_space_step(J, C)")
