"""Numerical inverse kinematics: one shared loop, one step per method.

The lecture's algorithm (``inverseKinematics()``), with every method supplying only its
step ``L`` and one loop owning everything else::

    E = target - f(Q)
    for k in range(max_iter) while |E| >= tol:
        J = jacobian(Q)
        L = step(J, E)                       # the method: J+ E, J^T E, DLS, CCD sweep, ...
        if max |L_i| > max_step: L *= max_step / max |L_i|      # "if (max(L)>2) L = 2L/max(L)"
        joint limits: zero the columns of the joints that would leave, re-solve (below)
        Q = Q + L;  E = target - f(Q)

What the loop adds to the lecture, each documented where it is done:

* **Joint limits** (``limits=True``), as the lecture's modified algorithm: after computing
  (and clamping) ``L``, every joint ``i`` with ``q_i + l_i`` outside ``[q_min, q_max]`` has
  its Jacobian column zeroed, ``J+`` is recomputed and ``L`` re-solved without it; repeat
  until no joint is violated. The removed joint itself is moved *onto* its limit (its
  motion ``l_i = bound - q_i`` is subtracted from ``E`` before re-solving), so a limit can
  be reached; a joint already on its limit gets ``l_i = 0`` exactly. (When the re-solved
  step is then shortened by the clamp, the whole step is scaled, ``l_i`` included: the
  joint approaches its bound over the next iterations rather than landing on it at once.) Every ``q`` the loop
  produces is within the limits (a final ``clip`` removes rounding).
* **Monotone error**: a step that increases ``|E|`` is halved (at most ``max_halvings``
  times; with a preference, its null-space term is dropped first); if even that fails,
  the solver has stalled. The error of every record of the history is <= the one before.
* **No oscillation**: a step that reverses the previous one (cosine < -1/2) halves the
  step cap of that target, a trust region: the linear model overshot; other steps let the
  cap grow back (doubling) to ``max_step``.
* **Stalls and singular starts**: a step that is (numerically) zero while ``|E| >= tol``,
  a failed halving, or less than ``progress_rtol`` relative progress over ``patience``
  iterations is a *stall*. The stretched arm with the target inside reach along it is
  such a pose: ``E`` is orthogonal to the range of ``J``, so ``J+ E = J^T E = 0`` exactly.
  (A step is numerically zero when ``max |L_i| <= 1e-14``.)
  On a stall the loop *probes* the neighbourhood: the ``4n`` poses ``q +- delta e_i``
  (``delta`` = ``perturbation`` and ``perturbation / 10``, kept inside the limits), and the
  four poses ``q +- delta v`` along the direction ``v`` of most negative curvature of
  ``|E|^2 / 2`` (the eigenvector of its Hessian, from finite differences of ``J^T E``). A
  stretched arm with the target inward along it is a saddle, not a minimum: every single
  joint moved alone takes the end further away, but folding the elbow (several joints
  together, along ``v``) brings it closer, to second order, so the error stays monotone. If one
  is better, the solve moves there (recorded in the history as an ordinary step) and goes
  on, at most ``max_perturbations`` times; this is deterministic (no random numbers) and
  keeps the error monotone. If no probe is better, the pose is a minimum of ``|E|``: the
  reason is ``"unreachable"`` when the gradient ``J^T E``, restricted to the motions the
  limits allow, is also below ``unreachable_rtol * |J| |E|`` (out of reach, of the chain
  or of its limits, from this start), ``"stalled"`` otherwise (or when the probes are
  used up). The best pose seen is returned.

Reasons (:data:`REASONS`): ``"converged"`` (``|E| < tol``), ``"max_iter"``,
``"unreachable"``, ``"stalled"``.

>>> import numpy as np
>>> from course import planar_chain
>>> arm = planar_chain([1.0, 1.0, 1.0])
>>> res = solve(arm, [1.5, 1.0], [0.3, 0.3, 0.3])
>>> res.success, res.reason, bool(res.error < 1e-6)
(True, 'converged', True)
>>> bool(np.allclose(arm.end_point(res.q), [1.5, 1.0], atol=1e-6))
True
"""

from __future__ import annotations

import cmath
import math
import weakref
from dataclasses import dataclass

import numpy as np

from ._validate import as_finite, as_q, as_scalar
from .chain import Chain
from .transforms import wrap_angle

__all__ = [
    "solve",
    "solve_many",
    "IKResult",
    "BatchResult",
    "Step",
    "Method",
    "METHODS",
    "REASONS",
    "pinv_step",
    "transpose_step",
    "dls_step",
    "sdls_step",
    "ccd_sweep",
    "fabrik_sweep",
    "DEFAULT_MAX_STEP",
]

#: The lecture's clamp: "garder pas < 2 degres", in radians.
DEFAULT_MAX_STEP = float(np.deg2rad(2.0))

REASONS = {
    "converged": "|E| < tol: the target is reached",
    "max_iter": "the iteration cap was hit while the error was still decreasing",
    "unreachable": "the error reached a minimum > tol: out of reach (of the chain, or of its limits) from this start",
    "stalled": "no progress, yet not a minimum of the error: the method got stuck (even after probing around)",
}
_REASON_CODES = tuple(REASONS)
_CONVERGED, _MAX_ITER, _UNREACHABLE, _STALLED = range(4)


# ---------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Step:
    """One record of the history: the state *after* a step.

    Attributes
    ----------
    q : (n,) ndarray
        Joint parameters after the step.
    error : float
        ``|E|`` after the step.
    step : (n,) ndarray
        The ``L`` applied (after the clamp and the limits); zeros for the starting pose.
    clamped : tuple of int
        Indices of the joints held at (or moved onto) a limit in this step.
    singular_values : (k,) ndarray or None
        Singular values of the Jacobian used, for the methods that compute them.
    """

    q: np.ndarray
    error: float
    step: np.ndarray
    clamped: tuple = ()
    singular_values: np.ndarray | None = None


@dataclass(frozen=True)
class IKResult:
    """What :func:`solve` returns.

    Attributes
    ----------
    q : (n,) ndarray
        The final joint parameters (the best pose seen when not converged).
    success : bool
        ``error < tol``.
    iterations : int
        Number of steps taken (moves to a probe after a stall included).
    error : float
        ``|target - f(q)|`` (with an orientation target, the norm of the position error
        stacked with the weighted orientation error).
    reason : str
        One of :data:`REASONS`.
    history : tuple of Step
        ``history[0]`` is the starting pose (step zeros), then one record per iteration;
        empty when ``record_history=False``.
    """

    q: np.ndarray
    success: bool
    iterations: int
    error: float
    reason: str
    history: tuple = ()

    @property
    def errors(self) -> np.ndarray:
        """``(len(history),)`` the error after each record, for convergence plots."""
        return np.array([h.error for h in self.history])


@dataclass(frozen=True)
class BatchResult:
    """What :func:`solve_many` returns: one row per target.

    Attributes
    ----------
    q : (B, n) ndarray
    success : (B,) bool ndarray
    iterations : (B,) int ndarray
    error : (B,) ndarray
    reason : (B,) ndarray of str, one of :data:`REASONS` per target
    """

    q: np.ndarray
    success: np.ndarray
    iterations: np.ndarray
    error: np.ndarray
    reason: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.error)


# ---------------------------------------------------------------------------------------
# Small closed forms: 2 x 2 symmetric eigen-decomposition and solve, batched
# ---------------------------------------------------------------------------------------
def _gram2(J):
    """The entries ``a, b, c`` of ``J J^T = [[a, b], [b, c]]`` for batched 2 x n Jacobians."""
    J0, J1 = J[..., 0, :], J[..., 1, :]
    return np.einsum("...n,...n->...", J0, J0), np.einsum("...n,...n->...", J0, J1), np.einsum("...n,...n->...", J1, J1)


def _sym2_eig(a, b, c):
    """Eigenvalues ``(l1 >= l2)`` and the unit eigenvector ``(x, y)`` of ``l1`` of batched ``[[a, b], [b, c]]``."""
    half_tr = 0.5 * (a + c)
    r = np.hypot(0.5 * (a - c), b)
    l1 = half_tr + r
    l2 = half_tr - r
    # eigenvector of l1: the larger of the two candidate forms, for accuracy
    x1, y1 = l1 - c, b
    x2, y2 = b, l1 - a
    use1 = np.abs(x1) + np.abs(y1) >= np.abs(x2) + np.abs(y2)
    x = np.where(use1, x1, x2)
    y = np.where(use1, y1, y2)
    nrm = np.hypot(x, y)
    iso = nrm == 0.0  # A is a multiple of I: any basis is an eigenbasis
    nrm = np.where(iso, 1.0, nrm)
    x = np.where(iso, 1.0, x / nrm)
    y = np.where(iso, 0.0, y / nrm)
    return l1, l2, x, y


def _JJt(J):
    return J @ np.swapaxes(J, -1, -2)


def _Jt_y(J, y):
    return np.einsum("...mn,...m->...n", J, y)


def _J_x(J, x):
    return np.einsum("...mn,...n->...m", J, x)


# ---------------------------------------------------------------------------------------
# Steps: (J, E) -> (L, singular values or None).  J (..., m, n), E (..., m), batch first.
# Locked joints arrive as zero columns of J; a step must give them l_i = 0.
# ---------------------------------------------------------------------------------------
def _pinv2(J, E, rcond, want_sv):
    """Truncated ``J+ E`` for one 2 x n Jacobian, in closed form on Python floats (the hot path)."""
    J0, J1 = J[0], J[1]
    a, b, c = float(J0 @ J0), float(J0 @ J1), float(J1 @ J1)
    half, r = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)
    l1, l2 = half + r, half - r
    x1, y1, x2, y2 = l1 - c, b, b, l1 - a
    if abs(x1) + abs(y1) >= abs(x2) + abs(y2):
        x, y = x1, y1
    else:
        x, y = x2, y2
    nrm = math.hypot(x, y)
    x, y = (1.0, 0.0) if nrm == 0.0 else (x / nrm, y / nrm)
    e0, e1 = float(E[0]), float(E[1])
    cut = rcond * rcond * l1
    a1 = (x * e0 + y * e1) / l1 if (l1 > 0.0 and l1 >= cut) else 0.0
    a2 = (-y * e0 + x * e1) / l2 if (l2 > 0.0 and l2 >= cut) else 0.0
    L = J0 * (a1 * x - a2 * y) + J1 * (a1 * y + a2 * x)
    s = np.array([math.sqrt(max(l1, 0.0)), math.sqrt(max(l2, 0.0))]) if want_sv else None
    return L, s


def _pinv_apply(J, E, rcond, want_sv=False):
    """Truncated ``J+ E`` (batched) and the singular values."""
    m = J.shape[-2]
    if J.ndim == 2 and m == 2:
        return _pinv2(J, E, rcond, want_sv)
    if m == 2:
        l1, l2, x, y = _sym2_eig(*_gram2(J))
        cut = rcond * rcond * l1
        k1 = (l1 > 0.0) & (l1 >= cut)
        k2 = (l2 > 0.0) & (l2 >= cut)
        a1 = np.where(k1, (x * E[..., 0] + y * E[..., 1]) / np.where(k1, l1, 1.0), 0.0)
        a2 = np.where(k2, (-y * E[..., 0] + x * E[..., 1]) / np.where(k2, l2, 1.0), 0.0)
        w0, w1 = a1 * x - a2 * y, a1 * y + a2 * x  # w = U S^-2 U^T E
        L = J[..., 0, :] * w0[..., None] + J[..., 1, :] * w1[..., None]  # J^T w = V S^-1 U^T E
        s = np.sqrt(np.stack([l1, np.maximum(l2, 0.0)], axis=-1)) if want_sv else None
        return L, s
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    keep = (s > 0) & (s >= rcond * s[..., :1])
    coef = np.where(keep, np.einsum("...mk,...m->...k", U, E) / np.where(keep, s, 1.0), 0.0)
    return np.einsum("...kn,...k->...n", Vt, coef), (s if want_sv else None)


def pinv_step(J, E, *, rcond: float = 1e-3, want_sv: bool = False):
    """Lecture: L = J+ E with the truncated SVD pseudo-inverse (1/s_i -> 0 where s_i < rcond s_0).

    Parameters
    ----------
    J : (m, n) or (B, m, n) array_like
        Jacobian (zero columns for locked joints).
    E : (m,) or (B, m) array_like
        Error ``target - f(Q)``.
    rcond : float
        Truncation of the pseudo-inverse.
    want_sv : bool
        Also return the singular values of ``J``.

    Returns
    -------
    L : (n,) or (B, n) ndarray
    s : (k,) ndarray or None

    Examples
    --------
    >>> J = np.array([[0.0, 0.0], [2.0, 1.0]])   # a stretched 2-link arm along x
    >>> pinv_step(J, np.array([0.0, 1.0]))[0]
    array([0.4, 0.2])
    >>> pinv_step(J, np.array([-0.5, 0.0]))[0]   # E along the arm: nothing to do
    array([0., 0.])
    """
    J = np.asarray(J, dtype=float)
    E = np.asarray(E, dtype=float)
    return _pinv_apply(J, E, rcond, want_sv)


def transpose_step(J, E, *, rcond: float = 1e-3, want_sv: bool = False):
    """Jacobian transpose: L = alpha J^T E, with Buss's alpha = <E, J J^T E> / |J J^T E|^2.

    ``alpha`` minimises ``|E - alpha J J^T E|`` (the best step along the gradient of
    ``|E|^2`` in the linear model). ``rcond`` is unused.

    Examples
    --------
    >>> J = np.array([[1.0, 0.0], [0.0, 2.0]])
    >>> transpose_step(J, np.array([1.0, 0.0]))[0]
    array([1., 0.])
    """
    J = np.asarray(J, dtype=float)
    E = np.asarray(E, dtype=float)
    if J.ndim == 2:
        g = J.T @ E
        Jg = J @ g
        den = float(Jg @ Jg)
        s = np.linalg.svd(J, compute_uv=False) if want_sv else None
        return (float(g @ g) / den if den > 0.0 else 0.0) * g, s
    g = _Jt_y(J, E)
    Jg = _J_x(J, g)
    den = np.sum(Jg * Jg, axis=-1)
    alpha = np.where(den > 0.0, np.sum(g * g, axis=-1) / np.where(den > 0.0, den, 1.0), 0.0)
    s = np.linalg.svd(J, compute_uv=False) if want_sv else None
    return alpha[..., None] * g, s


#: DLS damping rule: lambda^2 = damping * |E|^2 + min_damping^2 (Sugihara 2011's choice)
DLS_DAMPING = 0.5
DLS_MIN_DAMPING = 1e-3


def dls_step(J, E, *, rcond: float = 1e-3, want_sv: bool = False, damping: float = DLS_DAMPING,
             min_damping: float = DLS_MIN_DAMPING):
    """Damped least squares (Levenberg-Marquardt): L = J^T (J J^T + lambda^2 I)^-1 E.

    Damping rule: ``lambda^2 = damping |E|^2 + min_damping^2``.

    The damping rule (Sugihara 2011, "solvability-unconcerned" IK) is large far from the
    target or when it is out of reach (|E| large), which keeps the steps bounded near
    singular poses, and shrinks to ``min_damping`` near the solution, where the step
    becomes the Gauss-Newton one and converges fast. ``rcond`` is unused.

    Examples
    --------
    >>> J = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> dls_step(J, np.array([0.1, 0.0]), damping=0.0, min_damping=0.0)[0]
    array([0.1, 0. ])
    """
    J = np.asarray(J, dtype=float)
    E = np.asarray(E, dtype=float)
    if J.ndim == 2 and J.shape[0] == 2:  # one 2 x n Jacobian: closed form on Python floats (the hot path)
        J0, J1 = J[0], J[1]
        e0, e1 = float(E[0]), float(E[1])
        lam2 = damping * (e0 * e0 + e1 * e1) + min_damping * min_damping
        a, b, c = float(J0 @ J0), float(J0 @ J1), float(J1 @ J1)
        det = (a + lam2) * (c + lam2) - b * b
        y0, y1 = ((c + lam2) * e0 - b * e1) / det, ((a + lam2) * e1 - b * e0) / det
        s = None
        if want_sv:
            half, r = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)
            s = np.sqrt(np.maximum([half + r, half - r], 0.0))
        return J0 * y0 + J1 * y1, s
    lam2 = damping * np.einsum("...m,...m->...", E, E) + min_damping * min_damping
    m = J.shape[-2]
    s = None
    if m == 2:
        a, b, c = _gram2(J)
        a, c = a + lam2, c + lam2
        det = a * c - b * b
        e0, e1 = E[..., 0], E[..., 1]
        y0, y1 = (c * e0 - b * e1) / det, (a * e1 - b * e0) / det
        if want_sv:
            l1, l2, _, _ = _sym2_eig(a - lam2, b, c - lam2)
            s = np.sqrt(np.maximum(np.stack([l1, l2], axis=-1), 0.0))
        return J[..., 0, :] * y0[..., None] + J[..., 1, :] * y1[..., None], s
    else:
        A = _JJt(J) + lam2[..., None, None] * np.eye(m)
        y = np.linalg.solve(A, E[..., None])[..., 0]
        if want_sv:
            s = np.linalg.svd(J, compute_uv=False)
    return _Jt_y(J, y), s


def _sdls2(J, E, gamma_max, want_sv):
    """:func:`sdls_step` for one 2 x n Jacobian and one effector, with the closed-form 2x2 eigen-decomposition."""
    J0, J1 = J[0], J[1]
    a, b, c = float(J0 @ J0), float(J0 @ J1), float(J1 @ J1)
    half, r = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)
    l1, l2 = half + r, max(half - r, 0.0)
    x1, y1, x2, y2 = l1 - c, b, b, l1 - a
    x, y = (x1, y1) if abs(x1) + abs(y1) >= abs(x2) + abs(y2) else (x2, y2)
    nrm = math.hypot(x, y)
    x, y = (1.0, 0.0) if nrm == 0.0 else (x / nrm, y / nrm)
    e0, e1 = float(E[0]), float(E[1])
    rho = np.sqrt(J0 * J0 + J1 * J1)  # |J_j|, the end-point motion per unit of joint j
    s1, s2 = math.sqrt(max(l1, 0.0)), math.sqrt(l2)
    L = np.zeros(J.shape[1])
    for (ux, uy), si in (((x, y), s1), ((-y, x), s2)):
        if si <= 1e-12 * s1 or si == 0.0:
            continue
        v = (ux * J0 + uy * J1) / si  # v_i = J^T u_i / s_i
        M = float(np.abs(v) @ rho) / si
        gamma = gamma_max * min(1.0, 1.0 / M) if M > 0 else gamma_max  # N_i = |u_i| = 1
        phi = ((ux * e0 + uy * e1) / si) * v
        mx = float(np.abs(phi).max())
        if mx > gamma:
            phi *= gamma / mx
        L += phi
    mx = float(np.abs(L).max())
    if mx > gamma_max:
        L *= gamma_max / mx
    return L, (np.array([s1, s2]) if want_sv else None)


def sdls_step(J, E, *, rcond: float = 1e-3, want_sv: bool = False, gamma_max: float = np.pi / 4, blocks=None):
    """Selectively damped least squares (Buss & Kim 2005): each singular direction damped by the joint motion it needs.

    For each singular triple ``(s_i, u_i, v_i)`` of ``J``: ``alpha_i = u_i . E``;
    ``N_i = sum_l |u_i restricted to effector l|`` and ``M_i = (1/s_i) sum_l sum_j |v_ji| |J_lj|``
    (``J_lj``: the block of rows of effector ``l`` in column ``j``);
    ``gamma_i = gamma_max min(1, N_i / M_i)``; ``phi_i = clamp_max_abs(alpha_i / s_i v_i, gamma_i)``;
    ``L = clamp_max_abs(sum_i phi_i, gamma_max)``. Directions that would need large joint
    motion for little end motion (near a singularity) get small steps, without a
    global damping constant. ``blocks`` lists the row slices of the effectors (default: all
    rows one effector). ``rcond`` only drops exactly singular directions (``s_i <= 1e-12 s_0``).

    Examples
    --------
    >>> J = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> sdls_step(J, np.array([0.1, -0.2]))[0]
    array([ 0.1, -0.2])
    """
    J = np.asarray(J, dtype=float)
    E = np.asarray(E, dtype=float)
    if J.ndim == 2 and J.shape[0] == 2 and (blocks is None or len(blocks) == 1):
        return _sdls2(J, E, gamma_max, want_sv)
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    m = J.shape[-2]
    if blocks is None:
        blocks = (slice(0, m),)
    alpha = np.einsum("...mk,...m->...k", U, E)
    N = sum(np.linalg.norm(U[..., b, :], axis=-2) for b in blocks)  # (..., k)
    rho = np.stack([np.linalg.norm(J[..., b, :], axis=-2) for b in blocks], axis=0)  # (l, ..., n)
    absV = np.abs(Vt)  # (..., k, n)
    keep = s > 1e-12 * s[..., :1]
    s_safe = np.where(keep, s, 1.0)
    M = np.einsum("...kn,l...n->...k", absV, rho) / s_safe
    gamma = gamma_max * np.minimum(1.0, np.where(M > 0, N / np.where(M > 0, M, 1.0), 1.0))
    phi = (np.where(keep, alpha / s_safe, 0.0))[..., :, None] * Vt  # (..., k, n)
    mx = np.max(np.abs(phi), axis=-1)
    phi = phi * np.minimum(1.0, gamma / np.where(mx > 0, mx, 1.0))[..., None]
    L = np.sum(phi, axis=-2)
    mx = np.max(np.abs(L), axis=-1, keepdims=True)
    L = L * np.minimum(1.0, gamma_max / np.where(mx > 0, mx, 1.0))
    return L, (s if want_sv else None)


# ---------------------------------------------------------------------------------------
# The problem: residual and Jacobian of one or many targets
# ---------------------------------------------------------------------------------------
def _rotation_vector(R):
    """Batched axis-angle vector ``w`` with ``exp([w]) = R`` (R (..., 3, 3) rotations)."""
    v = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    sin = np.linalg.norm(v, axis=-1)
    cos = np.clip(0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0), -1.0, 1.0)
    theta = np.arctan2(sin, cos)
    small = sin < 1e-12
    w = v * np.where(small, 1.0, theta / np.where(small, 1.0, sin))[..., None]
    # near pi, sin ~ 0 but theta ~ pi: take the axis from the symmetric part
    flip = small & (cos < 0)
    if np.any(flip):
        B = 0.5 * (R[flip] + np.eye(3))
        k = np.argmax(np.diagonal(B, axis1=-2, axis2=-1), axis=-1)
        col = B[np.arange(len(k)), :, k]
        axis = col / np.linalg.norm(col, axis=-1, keepdims=True)
        w[flip] = np.pi * axis
    return w


_FACTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _chain_facts(chain):
    """What the loop needs to know of a chain (chains are immutable: computed once per chain)."""
    facts = _FACTS.get(chain)
    if facts is None:
        lim = chain.limits
        facts = (
            lim[:, 0], lim[:, 1], bool(np.any(np.isfinite(lim))), all(j.is_revolute for j in chain.joints),
            [float(np.sign(j.axis[2])) for j in chain.joints],  # 2D: +1 about +z, -1 about -z
        )
        _FACTS[chain] = facts
    return facts


class _Problem:
    """Targets (B, d) of one chain, with the optional link point and orientation."""

    def __init__(self, chain: Chain, target, link, orientation, orientation_weight):
        self.chain = chain
        self.n = chain.n
        self.dim = chain.dim
        self.target = target  # (B, d)
        self.link = link
        self.orientation = orientation  # None, (B,) angles, or (B, 3, 3)
        self.ow = orientation_weight
        d = chain.dim
        self.m = d + (0 if orientation is None else (1 if d == 2 else 3))
        self.blocks = (slice(0, d),) if orientation is None else (slice(0, d), slice(d, self.m))
        self.lo, self.hi, self.has_limits, self.all_revolute, self.sign = _chain_facts(chain)
        if orientation is not None and d == 2:
            self._Jw = orientation_weight * chain.angular_jacobian(np.zeros(chain.n))  # (1, n), constant in 2D

    def point_and_jacobian(self, Q):
        if self.link is None:
            return self.chain.end_point_and_jacobian(Q)
        return self.chain.point_and_jacobian_at(Q, self.link[0], self.link[1])

    def evaluate1(self, q):
        """``evaluate`` for one pose ``q (n,)``: ``E (m,)``, ``J (m, n)``."""
        if self.link is None and self.orientation is None:
            p, J = self.chain.end_point_and_jacobian(q)
            return self.target[0] - p, J
        E, J = self.evaluate(q[None])
        return E[0], J[0]

    def evaluate(self, Q, rows=None):
        """Residual ``E (b, m)`` and Jacobian ``J (b, m, n)`` at ``Q (b, n)`` for target rows ``rows``."""
        p, J = self.point_and_jacobian(Q)
        T = self.target if rows is None else self.target[rows]
        E = T - p
        if self.orientation is None:
            return E, J
        goal = self.orientation if rows is None else self.orientation[rows]
        if self.dim == 2:
            Er = self.ow * wrap_angle(goal - self.chain.end_angle(Q))
            Jr = np.broadcast_to(self._Jw, (len(Q), 1, self.n))
            return np.concatenate([E, Er[:, None]], axis=1), np.concatenate([J, Jr], axis=1)
        R = self.chain.frames(Q)[:, -1, :3, :3]
        Er = self.ow * _rotation_vector(goal @ np.swapaxes(R, -1, -2))
        Jr = self.ow * self.chain.angular_jacobian(Q)
        return np.concatenate([E, Er], axis=1), np.concatenate([J, Jr], axis=1)


# ---------------------------------------------------------------------------------------
# Sweeps: methods that move joint by joint or point by point; (problem, Q, rows) -> L
# ---------------------------------------------------------------------------------------
def _rotate_about(v, w, c, s):
    """Rotate vectors v (..., 3) about unit axes w (..., 3) by angles with cos c, sin s (Rodrigues)."""
    return v * c[..., None] + np.cross(w, v) * s[..., None] + w * np.sum(w * v, -1, keepdims=True) * (1 - c)[..., None]


def _ccd_planar_one(problem, q, t, last, max_step, limits):
    """:func:`ccd_sweep` for one planar revolute chain, on Python complex numbers (the hot path)."""
    chain = problem.chain
    if problem.link is None:
        xy = chain.joint_positions(q)  # (n+1, 2), the last one the end point
        e = complex(xy[-1, 0], xy[-1, 1])
    else:
        xy = chain.joint_positions(q)
        pt = chain.point_on_link(q, last, problem.link[1])
        e = complex(pt[0], pt[1])
    pos = (xy[:, 0] + 1j * xy[:, 1]).tolist()
    tc = complex(t[0], t[1])
    sign = problem.sign
    lo, hi = problem.lo, problem.hi
    L = [0.0] * len(q)
    for i in range(last, -1, -1):
        p = pos[i]
        a = e - p
        b = tc - p
        delta = sign[i] * cmath.phase(b * a.conjugate()) if a != 0 and b != 0 else 0.0
        if delta > max_step:
            delta = max_step
        elif delta < -max_step:
            delta = -max_step
        if limits:
            qi = float(q[i])
            delta = min(max(qi + delta, lo[i]), hi[i]) - qi
        L[i] = delta
        e = p + a * cmath.exp(1j * sign[i] * delta)
    return np.array(L)


def ccd_sweep(problem, Q, rows, *, max_step, limits):
    """Cyclic coordinate descent: one sweep from the last moving joint to the base, each joint set by its 1D optimum.

    Revolute joint ``i`` (pivot ``p_i``, world axis ``w_i``): the angle between the
    projections of ``e - p_i`` and ``t - p_i`` on the plane normal to ``w_i``, the rotation
    that brings the end point ``e`` closest to the target ``t``. Prismatic joint: the
    displacement ``w_i . (t - e)``. Each change is clamped to ``max_step`` and to the
    limits (which keeps the update a decrease of the error), and the end point is moved
    accordingly before the next joint: the frames of the joints before ``i`` do not depend
    on ``q_i``, so one forward kinematics per sweep is exact. With ``link=(i, s)`` the swept
    point is that of link ``i`` and joints after ``i`` stay still.

    Examples
    --------
    >>> from course import planar_chain
    >>> arm = planar_chain([1.0, 1.0])
    >>> res = solve(arm, [0.0, 1.5], [0.3, 0.3], method="ccd")
    >>> res.success, bool(np.abs(res.history[1].step).max() <= np.deg2rad(2) + 1e-12)
    (True, True)
    """
    chain = problem.chain
    n = problem.n
    last = n - 1 if problem.link is None else problem.link[0]
    T = problem.target if rows is None else problem.target[rows]
    if problem.dim == 2 and len(Q) == 1 and problem.all_revolute:
        return _ccd_planar_one(problem, Q[0], T[0], last, max_step, limits)[None]
    F = chain.frames(Q)  # (b, n+1, d+1, d+1), frame of each joint before its motion
    d = problem.dim
    if problem.link is None:
        e = F[:, -1, :d, d].copy()
    else:
        e = problem.point_and_jacobian(Q)[0].copy()
    L = np.zeros_like(Q)
    rev = chain.revolute
    axes = np.array([j.axis for j in chain.joints])
    lo, hi = problem.lo, problem.hi
    for i in range(last, -1, -1):
        p = F[:, i, :d, d]
        Rw = F[:, i, :3, :3] if d == 3 else None
        if d == 2:
            w = np.broadcast_to(axes[i], (len(Q), 3)) if rev[i] else None
        else:
            w = Rw @ axes[i]
        if rev[i]:
            if d == 2:
                sgn = np.sign(axes[i][2])
                a = e - p
                b = T - p
                delta = sgn * np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])
            else:
                a = e - p
                b = T - p
                a = a - w * np.sum(w * a, -1, keepdims=True)
                b = b - w * np.sum(w * b, -1, keepdims=True)
                delta = np.arctan2(np.sum(w * np.cross(a, b), -1), np.sum(a * b, -1))
        else:
            if d == 2:
                ang = np.arctan2(F[:, i, 1, 0], F[:, i, 0, 0])
                c, s = np.cos(ang), np.sin(ang)
                w = np.stack([c * axes[i][0] - s * axes[i][1], s * axes[i][0] + c * axes[i][1]], -1)
            delta = np.sum(w[:, :d] * (T - e), -1)
            if problem.link is not None and i == last:
                delta = delta / max(problem.link[1], 1e-12) if problem.link[1] > 0 else 0.0 * delta
        delta = np.clip(delta, -max_step, max_step)
        if limits:
            delta = np.clip(Q[:, i] + delta, lo[i], hi[i]) - Q[:, i]
        L[:, i] = delta
        # move the end point by this joint's change
        if rev[i]:
            c, s = np.cos(delta), np.sin(delta)
            r = e - p
            if d == 2:
                sg = np.sign(axes[i][2])
                e = p + np.stack([c * r[:, 0] - sg * s * r[:, 1], sg * s * r[:, 0] + c * r[:, 1]], -1)
            else:
                e = p + _rotate_about(r, w, c, s)
        else:
            scale = problem.link[1] if (problem.link is not None and i == last) else 1.0
            e = e + (scale * delta)[:, None] * w[:, :d]
    return L


def fabrik_sweep(problem, Q, rows, *, max_step, limits):
    """FABRIK (Aristidou & Lasenby 2011): a forward and a backward reaching pass on the joint positions, then angles.

    Forward: put the end on the target and walk back to the base, placing each joint on
    the line to its old position at its link's distance; backward: put the base back and
    walk out again. The new joint angles are read off the new positions (the change is
    wrapped to (-pi, pi]). For planar chains of revolute joints; with limits on, the
    angles are clipped to the limits (FABRIK itself knows no limits). The lecture's
    ``max_step`` clamp is not applied to it: a FABRIK iteration is not a step along a
    direction of the linear model, and scaling it down is not a descent step.

    Examples
    --------
    >>> from course import planar_chain
    >>> arm = planar_chain([0.1] * 10)
    >>> res = solve(arm, [0.3, 0.5], np.zeros(10) + 0.1, method="fabrik")
    >>> res.success, res.iterations < 20
    (True, True)
    """
    chain = problem.chain
    n = problem.n
    last = n - 1 if problem.link is None else problem.link[0]
    T = problem.target if rows is None else problem.target[rows]
    t = T[:, 0] + 1j * T[:, 1]
    sign = np.array([j.axis[2] for j in chain.joints])
    base_angle = np.arctan2(chain.base[1, 0], chain.base[0, 0])
    theta = base_angle + np.cumsum(Q * sign, axis=1)  # orientation of each link
    xy = chain.joint_positions(Q)  # (b, n+1, 2), the last one the end point (with the tip)
    pts = xy[..., 0] + 1j * xy[..., 1]
    # segment k is exp(i theta_k) * seg[k]: the link, with the tip offset folded into the last one
    seg = chain.lengths.astype(complex)
    seg[-1] += chain.tip[0, 2] + 1j * chain.tip[1, 2]
    seg = seg[: last + 1].copy()
    pts = pts[:, : last + 2].copy()
    if problem.link is not None:
        p = chain.point_on_link(Q, last, problem.link[1])
        pts[:, -1] = p[:, 0] + 1j * p[:, 1]
        seg[-1] *= problem.link[1]
    dist = np.abs(seg)
    k = last + 1  # number of segments
    P = pts.copy()
    P[:, k] = t  # forward pass: the end on the target
    for i in range(k - 1, -1, -1):
        u = pts[:, i] - P[:, i + 1]
        r = np.abs(u)
        u = np.where(r > 0, u / np.where(r > 0, r, 1.0), -np.exp(1j * theta[:, i]))
        P[:, i] = P[:, i + 1] + dist[i] * u
    P[:, 0] = pts[:, 0]  # backward pass: the base back in place
    for i in range(k):
        u = P[:, i + 1] - P[:, i]
        r = np.abs(u)
        u = np.where(r > 0, u / np.where(r > 0, r, 1.0), np.exp(1j * theta[:, i]))
        P[:, i + 1] = P[:, i] + dist[i] * u
    # read the link orientations off the segments (a zero-length segment keeps its own)
    seg_dir = np.where(dist > 0, np.angle(seg), 0.0)
    new_theta = np.where(dist > 0, np.angle(P[:, 1:] - P[:, :-1]) - seg_dir, theta[:, :k])
    prev = np.concatenate([np.full((len(Q), 1), base_angle), new_theta[:, :-1]], axis=1)
    q_new = sign[:k] * wrap_angle(new_theta - prev)
    L = np.zeros_like(Q)
    L[:, :k] = wrap_angle(q_new - Q[:, :k])
    if limits:
        L = np.clip(Q + L, problem.lo, problem.hi) - Q
    return L


# ---------------------------------------------------------------------------------------
# The methods
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Method:
    """A named IK method: its step, its kind, its default iteration cap and its options.

    ``kind`` is ``"jacobian"`` (``step(J, E, rcond=..., want_sv=..., **options) -> (L, s)``,
    limits by zeroed columns in the shared loop) or ``"sweep"``
    (``step(problem, Q, rows, max_step=..., limits=...) -> L``, limits inside the sweep).
    Calling a method solves: ``METHODS["dls"](chain, target, q0)`` is
    ``solve(chain, target, q0, method="dls")``.

    >>> METHODS["dls"].description
    'Damped least squares (Levenberg-Marquardt), lambda^2 = |E|^2/2 + 1e-6'
    >>> from course import planar_chain
    >>> METHODS["transpose"](planar_chain([1.0, 1.0]), [0.5, 1.2], [0.2, 0.3]).success
    True
    """

    name: str
    description: str
    step: object
    kind: str = "jacobian"
    max_iter: int = 500
    options: tuple = ()
    orientation: bool = True
    preference: bool = True
    clamped: bool = True

    def __post_init__(self):
        object.__setattr__(self, "__doc__", self.description)  # one line, for comparison tables

    def __call__(self, chain, target, q0, **kwargs) -> IKResult:
        return solve(chain, target, q0, method=self.name, **kwargs)


METHODS = {
    "pinv": Method("pinv", "Lecture: L = J+ E, truncated SVD pseudo-inverse, 2-degree steps", pinv_step,
                   max_iter=1000),
    "transpose": Method("transpose", "Jacobian transpose: L = alpha J^T E (Buss's step size), steepest descent",
                        transpose_step, max_iter=5000, preference=False),
    "ccd": Method("ccd", "Cyclic coordinate descent: one joint at a time, analytic 1D optimum", ccd_sweep,
                  kind="sweep", max_iter=2000, orientation=False, preference=False),
    "dls": Method("dls", "Damped least squares (Levenberg-Marquardt), lambda^2 = |E|^2/2 + 1e-6", dls_step,
                  max_iter=1000, options=("damping", "min_damping")),
    "sdls": Method("sdls", "Selectively damped least squares (Buss & Kim 2005): damping per singular direction",
                   sdls_step, max_iter=1000, options=("gamma_max",)),
    "fabrik": Method("fabrik", "FABRIK (Aristidou & Lasenby 2011): forward and backward reaching on positions",
                     fabrik_sweep, kind="sweep", max_iter=1000, orientation=False, preference=False, clamped=False),
}


# ---------------------------------------------------------------------------------------
# The shared loop (batched: every array has the batch first; solve() runs it with B = 1)
# ---------------------------------------------------------------------------------------
@dataclass
class _Settings:
    tol: float
    max_iter: int
    max_step: float
    rcond: float
    limits: bool
    q_pref: np.ndarray | None  # (B, n) or None
    weights: np.ndarray | None  # (n,)
    options: dict
    record: bool
    perturbation: float
    max_perturbations: int
    patience: int
    progress_rtol: float
    max_halvings: int
    unreachable_rtol: float
    step_atol: float


def _clamp(L, max_step):
    """The lecture's 'if (max(L) > 2) L = 2 L / max(L)', per row (``max_step`` a number or one per row)."""
    if np.ndim(max_step) == 0:
        if not np.isfinite(max_step):
            return L
        cap = max_step
    else:
        cap = max_step[:, None]
    mx = np.max(np.abs(L), axis=-1, keepdims=True)
    return L * np.minimum(1.0, cap / np.where(mx > 0, mx, 1.0))


def _propose(method, problem, cfg, Q, E, J, rows, want_sv, cap):
    """The step L of every row, clamped and honouring the limits.

    Returns ``(L, locked mask or None, singular values or None, L without the preference term or None)``.
    """
    has_limits = cfg.limits and problem.has_limits
    if method.kind == "sweep":
        L = method.step(problem, Q, rows, max_step=cfg.max_step, limits=has_limits)
        if method.clamped:
            L = _clamp(L, cap)
        locked = None
        if has_limits:
            qn = Q + L
            locked = (qn <= problem.lo) | (qn >= problem.hi)
        return L, locked, None, None
    n = problem.n
    step = method.step
    opts = cfg.options
    C = None
    if cfg.q_pref is not None:
        qp = cfg.q_pref if rows is None or cfg.q_pref.shape[0] == 1 else cfg.q_pref[rows]
        C = cfg.weights * (Q - qp)  # lecture: C_i = w_i (Q_i - Qpref_i)
    free = None
    Lfix = None
    Ef = E
    Jf = J
    s = None
    L_task = None
    for _ in range(n + 1):
        L, s = step(Jf, Ef, rcond=cfg.rcond, want_sv=want_sv, **opts)
        if C is not None:
            L_task = L if free is None else np.where(free, L, Lfix)
            Cf = C if free is None else np.where(free, C, 0.0)
            # lecture: L = J+ E + (J+ J - I) C, the change C projected on the null space of J
            L = L + _pinv_apply(Jf, _J_x(Jf, Cf), cfg.rcond)[0] - Cf
        if free is not None:
            L = np.where(free, L, Lfix)
        L = _clamp(L, cap)
        if not has_limits:
            break
        qn = Q + L
        over = qn > problem.hi
        under = qn < problem.lo
        viol = over | under
        if free is not None:
            viol &= free
        if not viol.any():
            break
        # lecture: zero the columns of the joints that would leave, recompute J+, force l_i = 0 for them;
        # here each such joint is moved onto its bound (l_i = bound - q_i, subtracted from E first)
        if free is None:
            free = np.ones_like(viol)
            Lfix = np.zeros_like(L)
        Lfix = np.where(over, problem.hi - Q, np.where(under, problem.lo - Q, Lfix))
        free = free & ~viol
        Jf = J * free[:, None, :]
        Ef = E - _J_x(J, Lfix)
    locked = None if free is None else ~free
    return L, locked, s, (None if L_task is None else _clamp(L_task, cap))


def _projected_gradient_small(problem, cfg, Q, E, J, err):
    """True where ``J^T E`` restricted to the motions the limits allow is below unreachable_rtol |J| |E|."""
    g = _Jt_y(J, E)  # descent direction of |E|^2 / 2
    if cfg.limits and problem.has_limits:
        blocked = ((Q <= problem.lo) & (g < 0)) | ((Q >= problem.hi) & (g > 0))
        g = np.where(blocked, 0.0, g)
    scale = np.linalg.norm(J, axis=(-2, -1)) * err
    return np.linalg.norm(g, axis=-1) <= cfg.unreachable_rtol * scale + 1e-300


def _most_negative_curvature(problem, q, rows, h: float = 1e-5):
    """Unit direction ``(k, n)`` of most negative curvature of ``|E|^2 / 2`` at each pose, or 0 where none.

    The Hessian is the central difference of the gradient ``-J^T E`` (``2n`` evaluations a pose).
    """
    k, n = q.shape
    steps = np.concatenate([np.eye(n) * h, -np.eye(n) * h])  # (2n, n)
    P = (q[:, None, :] + steps[None]).reshape(-1, n)
    E, J = problem.evaluate(P, np.repeat(rows, 2 * n))
    G = -np.einsum("bmn,bm->bn", J, E).reshape(k, 2, n, n)  # gradient at q + h e_i and q - h e_i
    H = (G[:, 0] - G[:, 1]) / (2.0 * h)
    w, V = np.linalg.eigh(0.5 * (H + np.swapaxes(H, 1, 2)))
    scale = np.maximum(np.abs(w).max(axis=1), 1e-300)
    has = w[:, 0] < -1e-6 * scale
    return np.where(has[:, None], V[:, :, 0], 0.0)


def _probe(problem, cfg, q, err, rows):
    """Look around stalled poses: ``q +- delta e_i`` for every joint, and ``q +- delta v`` along the most
    negative curvature, for ``delta`` in (perturbation, perturbation/10).

    ``q (k, n)`` with errors ``err (k,)`` for target rows ``rows (k,)``. Returns the best
    probe of each row ``(q, E, J, err)`` and whether it is better than the row's pose.
    """
    k, n = q.shape
    d = cfg.perturbation
    axes = np.concatenate([np.eye(n) * d, -np.eye(n) * d, np.eye(n) * (0.1 * d), -np.eye(n) * (0.1 * d)])
    v = _most_negative_curvature(problem, q, rows)  # (k, n), zero where there is none
    bent = np.stack([v * d, -v * d, v * (0.1 * d), -v * (0.1 * d)], axis=1)  # (k, 4, n)
    moves = np.concatenate([np.broadcast_to(axes, (k,) + axes.shape), bent], axis=1)  # (k, 4n + 4, n)
    P = (q[:, None, :] + moves).reshape(-1, n)
    if cfg.limits and problem.has_limits:
        P = np.clip(P, problem.lo, problem.hi)
    Ep, Jp = problem.evaluate(P, np.repeat(rows, moves.shape[1]))
    ep = np.sqrt(np.sum(Ep * Ep, axis=1)).reshape(k, moves.shape[1])
    best = np.argmin(ep, axis=1)
    pick = np.arange(k) * moves.shape[1] + best
    be = ep[np.arange(k), best]
    return P[pick], Ep[pick], Jp[pick], be, be < err * (1.0 - 1e-12)


def _run_one(method, problem, q0, cfg):
    """The shared loop for one target, the one :func:`solve` runs; returns (q, err, iterations, reason, history).

    The same policy as the batched twin :func:`_run` (used by :func:`solve_many`), written on
    one pose with Python floats where it matters: this is the hot path of interactive use.
    """
    n = problem.n
    lo, hi = problem.lo, problem.hi
    has_limits = cfg.limits and problem.has_limits
    jacobian = method.kind == "jacobian"
    simple = jacobian and not has_limits and cfg.q_pref is None
    step, opts, rcond, want_sv = method.step, cfg.options, cfg.rcond, cfg.record
    max_step, tol, patience = cfg.max_step, cfg.tol, cfg.patience
    clamps = method.clamped and math.isfinite(max_step)
    evaluate = problem.evaluate1
    q = q0.copy()
    E, J = evaluate(q)
    err = math.sqrt(float(E @ E))
    history = None
    if cfg.record:
        s0 = np.linalg.svd(J, compute_uv=False) if jacobian else None
        history = [Step(q.copy(), err, np.zeros(n), (), s0)]
    if err < tol:
        return q, err, 0, _CONVERGED, history
    best_q, best_err = q, err
    win_err, win_k = err, 0
    n_perturb = 0
    cap = max_step
    L_prev = None
    reason = _MAX_ITER
    iterations = 0
    for k in range(cfg.max_iter):
        locked = None
        L_task = None
        if simple:
            L, s = step(J, E, rcond=rcond, want_sv=want_sv, **opts)
            mx = float(np.abs(L).max())
            if clamps and mx > cap:  # the lecture's 'if (max(L) > 2) L = 2 L / max(L)'
                L = L * (cap / mx)
                mx = cap
        elif not jacobian:  # a sweep honours the limits itself
            L = step(problem, q[None], None, max_step=max_step, limits=has_limits)[0]
            s = None
            mx = float(np.abs(L).max())
            if clamps and mx > cap:
                L = L * (cap / mx)
                mx = cap
            if has_limits and history is not None:
                qn = q + L
                locked = (qn <= lo) | (qn >= hi)
        else:
            L, lk, s, L_task = _propose(method, problem, cfg, q[None], E[None], J[None], None, want_sv,
                                        np.array([cap]))
            L = L[0]
            L_task = None if L_task is None else L_task[0]
            locked = None if lk is None else lk[0]
            s = None if s is None else s[0]
            mx = float(np.abs(L).max())
        # no oscillation: a step reversing the previous one halves the step cap (see _run)
        if clamps and L_prev is not None:
            dot = float(L @ L_prev)
            if dot < 0.0 and dot * dot > 0.25 * float(L @ L) * float(L_prev @ L_prev):
                cap = 0.5 * min(cap, mx)
                if mx > cap:
                    L = L * (cap / mx)
                    mx = cap
            else:
                cap = min(max_step, 2.0 * cap)
        tiny = mx <= cfg.step_atol
        slow = k - win_k >= patience and err > (1.0 - cfg.progress_rtol) * win_err
        qn = q + L
        if has_limits:
            qn = np.clip(qn, lo, hi)
        En, Jn = evaluate(qn)
        errn = math.sqrt(float(En @ En))
        worse = False
        if not tiny:  # backtracking: halve a step that increases the error (see _run)
            h = 0
            while errn > err:
                if h == cfg.max_halvings:
                    worse = True
                    break
                # the preference term (second order in |E|) goes first, then the step is halved
                L, L_task = (L_task, None) if L_task is not None else (L * 0.5, None)
                qn = q + L
                if has_limits:
                    qn = np.clip(qn, lo, hi)
                En, Jn = evaluate(qn)
                errn = math.sqrt(float(En @ En))
                h += 1
        if tiny or worse or slow:  # a stall: probe the neighbourhood (see the module docstring)
            qb, Eb, Jb, eb, better = _probe(problem, cfg, q[None], np.array([err]), np.zeros(1, dtype=int))
            if better[0] and n_perturb < cfg.max_perturbations:
                qn, En, Jn, errn = qb[0], Eb[0], Jb[0], float(eb[0])
                L = qn - q
                locked = None
                n_perturb += 1
                win_k, win_err = k + 1, errn
                cap = max_step
            else:
                small = _projected_gradient_small(problem, cfg, q[None], E[None], J[None], np.array([err]))[0]
                reason = _UNREACHABLE if (small and not better[0]) else _STALLED
                break
        q, E, J, err = qn, En, Jn, errn
        L_prev = L
        iterations = k + 1
        if history is not None:
            clamped = () if locked is None else tuple(int(i) for i in np.flatnonzero(locked))
            history.append(Step(q.copy(), err, L.copy(), clamped, None if s is None else np.array(s)))
        if err < best_err:
            best_q, best_err = q, err
        if k + 1 - win_k >= patience:
            win_k, win_err = k + 1, err
        if err < tol:
            reason = _CONVERGED
            break
    if reason != _CONVERGED and best_err < err:
        q, err = best_q, best_err
    return q, err, iterations, reason, history


def _run(method, problem, Q0, cfg):
    """The shared loop over a batch (for :func:`solve_many`): the rules of :func:`_run_one`, vectorised.

    Only the rows still running are kept in the working arrays (they are compacted when
    rows finish), so a finished row costs nothing. Returns (Q, err, iterations, reason codes).
    """
    B, n = Q0.shape
    lo, hi = problem.lo, problem.hi
    has_limits = cfg.limits and problem.has_limits
    clamps = method.clamped and math.isfinite(cfg.max_step)
    Q_out = Q0.copy()
    err_out = np.zeros(B)
    iters_out = np.zeros(B, dtype=int)
    reason_out = np.full(B, _MAX_ITER)
    q = Q0.copy()
    e, jj = problem.evaluate(q)
    er = np.sqrt(np.einsum("ij,ij->i", e, e))
    idx = np.arange(B)  # the rows still running
    whole = True  # idx is every row, in order
    best_q, best_err = q.copy(), er.copy()
    win_err, win_k = er.copy(), np.zeros(B, dtype=int)
    n_perturb = np.zeros(B, dtype=int)
    cap = np.full(B, cfg.max_step)
    L_prev = np.zeros((B, n))
    it = np.zeros(B, dtype=int)
    code = np.full(B, _MAX_ITER)  # reason of the running rows once they finish

    def settle(done):
        """Write the finished rows out; return the mask of rows to keep."""
        rows = idx[done]
        conv = code[done] == _CONVERGED
        use_best = ~conv & (best_err[done] < er[done])
        Q_out[rows] = np.where(use_best[:, None], best_q[done], q[done])
        err_out[rows] = np.where(use_best, best_err[done], er[done])
        iters_out[rows] = it[done]
        reason_out[rows] = code[done]
        return ~done

    conv0 = er < cfg.tol
    if conv0.any():
        code[conv0] = _CONVERGED
        keep = settle(conv0)
        idx, q, e, jj, er = idx[keep], q[keep], e[keep], jj[keep], er[keep]
        best_q, best_err, win_err, win_k = best_q[keep], best_err[keep], win_err[keep], win_k[keep]
        n_perturb, cap, L_prev, it, code = n_perturb[keep], cap[keep], L_prev[keep], it[keep], code[keep]
        whole = False
    for k in range(cfg.max_iter):
        if idx.size == 0:
            break
        rows = None if whole else idx
        L, _, _, L_task = _propose(method, problem, cfg, q, e, jj, rows, False, cap)
        # ---- no oscillation: a step reversing the previous one halves the row's step cap (see _run_one)
        mx = np.abs(L).max(axis=1)
        cp = cap
        if clamps:
            dot = np.einsum("ij,ij->i", L, L_prev)
            rev = dot < 0.0
            if rev.any():
                rev &= dot * dot > 0.25 * np.einsum("ij,ij->i", L, L) * np.einsum("ij,ij->i", L_prev, L_prev)
            if rev.any():
                cp = np.where(rev, 0.5 * np.minimum(cap, mx), cap)
                L[rev] = _clamp(L[rev], cp[rev])
                mx = np.where(rev, np.minimum(mx, cp), mx)
            cp = np.where(rev, cp, np.minimum(cfg.max_step, 2.0 * cp))
        # ---- stall detection: a zero step, or no progress over the window
        tiny = mx <= cfg.step_atol
        slow = (k - win_k >= cfg.patience) & (er > (1.0 - cfg.progress_rtol) * win_err)
        # ---- backtracking: halve steps that increase the error (the preference term goes first)
        qn = q + L
        if has_limits:
            qn = np.clip(qn, lo, hi)
        En, Jn = problem.evaluate(qn, rows)
        errn = np.sqrt(np.einsum("ij,ij->i", En, En))
        worse = (errn > er) & ~tiny
        if worse.any():
            dropped = np.zeros(len(L), dtype=bool)
            for _ in range(cfg.max_halvings):
                w = np.flatnonzero(worse)
                if L_task is not None:
                    L[w] = np.where(dropped[w, None], 0.5 * L[w], L_task[w])
                    dropped[w] = True
                else:
                    L[w] *= 0.5
                qw = q[w] + L[w]
                if has_limits:
                    qw = np.clip(qw, lo, hi)
                Ew, Jw = problem.evaluate(qw, idx[w])
                qn[w], En[w], Jn[w] = qw, Ew, Jw
                errn[w] = np.sqrt(np.einsum("ij,ij->i", Ew, Ew))
                worse[w] = errn[w] > er[w]
                if not worse.any():
                    break
        stall = tiny | worse | slow
        fin = None
        if stall.any():  # probe the neighbourhood of the stalled rows (see the module docstring)
            st = np.flatnonzero(stall)
            qb, Eb, Jb, eb, better = _probe(problem, cfg, q[st], er[st], idx[st])
            can = better & (n_perturb[st] < cfg.max_perturbations)
            pr = st[can]  # move these to their best probe
            if pr.size:
                qn[pr], En[pr], Jn[pr], errn[pr] = qb[can], Eb[can], Jb[can], eb[can]
                L[pr] = qn[pr] - q[pr]
                n_perturb[pr] += 1
                win_k[pr] = k + 1
                win_err[pr] = errn[pr]
                cp = cp.copy() if cp is cap else cp
                cp[pr] = cfg.max_step  # a fresh start: the full step cap again
            give_up = st[~can]  # keep their pose, do not apply the failed step
            if give_up.size:
                small = _projected_gradient_small(problem, cfg, q[give_up], e[give_up], jj[give_up], er[give_up])
                code[give_up] = np.where(small & ~better[~can], _UNREACHABLE, _STALLED)
                qn[give_up], En[give_up], Jn[give_up], errn[give_up] = q[give_up], e[give_up], jj[give_up], er[give_up]
                L[give_up] = 0.0
                it[give_up] -= 1  # the failed step is not taken
                fin = np.zeros(len(L), dtype=bool)
                fin[give_up] = True
        # ---- apply
        q, e, jj, er = qn, En, Jn, errn
        it += 1
        cap, L_prev = cp, L
        better = er < best_err
        if better.any():
            best_err = np.where(better, er, best_err)
            best_q[better] = q[better]
        reset = (k + 1 - win_k >= cfg.patience) & ~slow
        if reset.any():
            win_k = np.where(reset, k + 1, win_k)
            win_err = np.where(reset, er, win_err)
        conv = er < cfg.tol
        code[conv] = _CONVERGED
        done = conv if fin is None else (conv | fin)
        if done.any():
            keep = settle(done)
            idx, q, e, jj, er = idx[keep], q[keep], e[keep], jj[keep], er[keep]
            best_q, best_err, win_err, win_k = best_q[keep], best_err[keep], win_err[keep], win_k[keep]
            n_perturb, cap, L_prev, it, code = n_perturb[keep], cap[keep], L_prev[keep], it[keep], code[keep]
            whole = False
    if idx.size:  # still running at max_iter
        settle(np.ones(idx.size, dtype=bool))
    return Q_out, err_out, iters_out, reason_out


# ---------------------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------------------
def _vector(value, n, name):
    """A finite float vector of length n: arrays that already are one pass through without a copy (never written)."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,) and math.isfinite(value.sum()):
        return value
    return as_finite(value, name, shape=(n,))


def _get_method(method) -> Method:
    if isinstance(method, Method):
        return method
    if isinstance(method, str) and method in METHODS:
        return METHODS[method]
    raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")


def _check_int(value, name, minimum=0):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _prepare(chain, method, *, tol, max_iter, max_step, rcond, limits, q_pref, weights, link, orientation,
             orientation_weight, record, perturbation, max_perturbations, patience, progress_rtol,
             max_halvings, unreachable_rtol, options, B, batch):
    if not isinstance(chain, Chain):
        raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
    m = _get_method(method)
    unknown = sorted(set(options) - set(m.options)) if options else None
    if unknown:
        raise TypeError(
            f"unknown option(s) {unknown} for method {m.name!r}; its options are {list(m.options) or 'none'}"
        )
    if not (type(tol) is float and 0.0 < tol < math.inf):  # the common case is checked cheaply
        tol = as_scalar(tol, "tol", positive=True)
    max_iter = m.max_iter if max_iter is None else _check_int(max_iter, "max_iter")
    if type(max_step) is float and 0.0 < max_step < math.inf:
        pass
    elif max_step is None:
        max_step = np.inf
    else:
        try:
            max_step = float(max_step)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"max_step must be a number or None, got {max_step!r}") from exc
        if np.isnan(max_step) or max_step <= 0:
            raise ValueError(f"max_step must be > 0 (radians, or None for no clamp), got {max_step}")
    if not (type(rcond) is float and 0.0 <= rcond < math.inf):
        rcond = as_scalar(rcond, "rcond", nonnegative=True)
    if not isinstance(limits, (bool, np.bool_)):
        raise ValueError(f"limits must be True or False, got {limits!r}")
    n = chain.n
    if q_pref is not None:
        if not m.preference:
            raise ValueError(f"q_pref is supported by methods {[k for k, v in METHODS.items() if v.preference]}, "
                             f"not {m.name!r}")
        q_pref = as_q(q_pref, n, "q_pref", batch=batch)
        q_pref = q_pref.reshape(-1, n)
        if batch and q_pref.shape[0] not in (1, B):
            raise ValueError(f"q_pref must have shape ({n},) or ({B}, {n}), got {q_pref.shape}")
        if weights is None:
            weights = np.ones(n)
        else:
            weights = np.broadcast_to(as_finite(weights, "weights"), (n,)).copy() if np.ndim(weights) == 0 else \
                as_finite(weights, "weights", shape=(n,))
            if np.any(weights < 0):
                raise ValueError(f"weights must be >= 0, got {weights.tolist()}")
    elif weights is not None:
        raise ValueError("weights need q_pref: they weigh the pull toward the preferred pose")
    if link is not None:
        try:
            i, s = link
        except (TypeError, ValueError) as exc:
            raise ValueError(f"link must be a pair (i, s), got {link!r}") from exc
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n:
            raise ValueError(f"link: i must be a link index in 0..{n - 1}, got {i!r}")
        s = as_scalar(s, "link s")
        if not 0.0 <= s <= 1.0:
            raise ValueError(f"link: s must be a fraction of the link in [0, 1], got {s}")
        link = (int(i), s)
        if orientation is not None:
            raise ValueError("orientation applies to the end frame; it cannot be combined with link")
    ow = orientation_weight if orientation is None else as_scalar(orientation_weight, "orientation_weight",
                                                                  positive=True)
    if orientation is not None:
        if not m.orientation:
            raise ValueError(f"orientation is supported by methods {[k for k, v in METHODS.items() if v.orientation]}, "
                             f"not {m.name!r}")
        if chain.dim == 2:
            orientation = as_finite(orientation, "orientation", shape=(B,) if batch else ())
            orientation = orientation.reshape(B)
        else:
            orientation = as_finite(orientation, "orientation", shape=(B, 3, 3) if batch else (3, 3))
            orientation = orientation.reshape(B, 3, 3)
            RtR = np.swapaxes(orientation, -1, -2) @ orientation
            if not np.allclose(RtR, np.eye(3), atol=1e-8) or np.any(np.linalg.det(orientation) < 0):
                raise ValueError("orientation must be a rotation matrix (orthonormal, det +1)")
    if m.name == "fabrik" and (chain.dim != 2 or not np.all(chain.revolute)):
        raise ValueError("method 'fabrik' needs a planar chain of revolute joints")
    d = LOOP_DEFAULTS  # defaults are known good: check only what the caller changed
    cfg = _Settings(
        tol=tol, max_iter=max_iter, max_step=max_step, rcond=rcond, limits=bool(limits), q_pref=q_pref,
        weights=weights, options=dict(options), record=record,
        perturbation=perturbation if perturbation is d["perturbation"]
        else as_scalar(perturbation, "perturbation", positive=True),
        max_perturbations=max_perturbations if max_perturbations is d["max_perturbations"]
        else _check_int(max_perturbations, "max_perturbations"),
        patience=patience if patience is d["patience"] else _check_int(patience, "patience", 1),
        progress_rtol=progress_rtol if progress_rtol is d["progress_rtol"]
        else as_scalar(progress_rtol, "progress_rtol", nonnegative=True),
        max_halvings=max_halvings if max_halvings is d["max_halvings"] else _check_int(max_halvings, "max_halvings"),
        unreachable_rtol=unreachable_rtol if unreachable_rtol is d["unreachable_rtol"]
        else as_scalar(unreachable_rtol, "unreachable_rtol", nonnegative=True),
        step_atol=1e-14,
    )
    return m, cfg, link, orientation, ow


def _make_problem(chain, target, link, orientation, ow):
    return _Problem(chain, target, link, orientation, ow)


#: loop options shared by solve and solve_many (keyword-only, with these defaults)
LOOP_DEFAULTS = dict(
    perturbation=float(np.deg2rad(10.0)), max_perturbations=5, patience=20, progress_rtol=1e-6,
    max_halvings=10, unreachable_rtol=1e-2,
)


def solve(chain, target, q0, method="pinv", *, tol=1e-6, max_iter=None, max_step=DEFAULT_MAX_STEP, rcond=1e-3,
          limits=True, q_pref=None, weights=None, link=None, orientation=None, orientation_weight=1.0,
          record_history=True, perturbation=LOOP_DEFAULTS["perturbation"],
          max_perturbations=LOOP_DEFAULTS["max_perturbations"], patience=LOOP_DEFAULTS["patience"],
          progress_rtol=LOOP_DEFAULTS["progress_rtol"], max_halvings=LOOP_DEFAULTS["max_halvings"],
          unreachable_rtol=LOOP_DEFAULTS["unreachable_rtol"], **method_options) -> IKResult:
    """Inverse kinematics: joint parameters ``q`` with ``f(q) = target``, starting from ``q0``.

    Parameters
    ----------
    chain : Chain
    target : (d,) array_like
        Where the end point (or the point ``link``) should go, in world coordinates.
    q0 : (n,) array_like
        The start ("start with previous Q"); within the limits when ``limits`` is True.
    method : str or Method
        A key of :data:`METHODS`: ``"pinv"`` (lecture), ``"transpose"``, ``"ccd"``,
        ``"dls"``, ``"sdls"``, ``"fabrik"``.
    tol : float
        Stop when ``|E| < tol`` (same unit as lengths), ``> 0``.
    max_iter : int or None
        Iteration cap; None uses the method's own, ``METHODS[method].max_iter``
        (pinv 1000, dls 1000, sdls 1000, transpose 5000, ccd 2000, fabrik 1000).
    max_step : float or None
        The clamp on ``max |L_i|`` per step, in radians (lengths for prismatic joints);
        default 2 degrees as in the lecture. None: no clamp.
    rcond : float
        Truncation of the pseudo-inverse: ``1/s_i -> 0`` where ``s_i < rcond * s_0``.
    limits : bool
        Honour the joint limits of the chain (see the module docstring).
    q_pref, weights : (n,) array_like, optional
        Preferred pose and weights: ``L = J+ E + (J+ J - I) C`` with
        ``C_i = w_i (Q_i - Qpref_i)``; since ``J+ J - I`` is minus the null-space
        projector, the pose leans *toward* ``q_pref`` without disturbing the end point.
        ``weights`` default to 1. For pinv, dls and sdls (the projector is always the
        truncated ``J+``).
    link : (i, s), optional
        Pull the point at fraction ``s`` in [0, 1] of link ``i`` instead of the end point
        ("tirer une partie du modele"); joints after ``i`` do not move.
    orientation : float (2D) or (3, 3) array_like (3D), optional
        The end frame's wanted orientation (an angle in radians, or a rotation matrix);
        its error (wrapped angle, or axis-angle vector) times ``orientation_weight`` is
        stacked under the position error. For pinv, transpose, dls, sdls.
    orientation_weight : float
        Length that one radian of orientation error counts as.
    record_history : bool
        Keep a :class:`Step` per iteration in ``history`` (switch off for speed).
    perturbation, max_perturbations, patience, progress_rtol, max_halvings, unreachable_rtol
        The stall handling of the shared loop (module docstring); ``perturbation`` (the probe
        size) in radians.
    **method_options
        Options of the method: dls ``damping``, ``min_damping``; sdls ``gamma_max``.

    Returns
    -------
    IKResult

    Raises
    ------
    ValueError
        Non-finite or wrongly shaped ``target``/``q0``, ``q0`` outside the limits (with
        ``limits=True``), unknown method, ``tol <= 0``, ``max_step <= 0``, bad ``link``.

    Examples
    --------
    >>> from course import planar_chain
    >>> arm = planar_chain([1.0, 1.0])
    >>> res = solve(arm, [0.0, 1.5], [0.1, 0.2], method="dls")
    >>> res.reason, res.iterations < 200
    ('converged', True)
    >>> res.history[0].error > res.history[-1].error
    True
    >>> far = solve(arm, [3.0, 0.0], [0.1, 0.2])   # out of reach: stretched toward it
    >>> far.success, far.reason, round(far.error, 4)
    (False, 'unreachable', 1.0)
    """
    if not isinstance(chain, Chain):
        raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
    target = _vector(target, chain.dim, "target").reshape(1, chain.dim)
    q0 = _vector(q0, chain.n, "q0") if type(q0) is np.ndarray else as_q(q0, chain.n, "q0", batch=False)
    m, cfg, link, orientation, ow = _prepare(
        chain, method, tol=tol, max_iter=max_iter, max_step=max_step, rcond=rcond, limits=limits, q_pref=q_pref,
        weights=weights, link=link, orientation=orientation, orientation_weight=orientation_weight,
        record=bool(record_history), perturbation=perturbation, max_perturbations=max_perturbations,
        patience=patience, progress_rtol=progress_rtol, max_halvings=max_halvings, unreachable_rtol=unreachable_rtol,
        options=method_options, B=1, batch=False,
    )
    problem = _make_problem(chain, target, link, orientation, ow)
    if cfg.limits and problem.has_limits and not chain.within_limits(q0):
        bad = [i for i in range(chain.n) if not chain.limits[i, 0] <= q0[i] <= chain.limits[i, 1]]
        raise ValueError(f"q0 must be within the joint limits (limits=True); joints {bad} are outside: "
                         f"q0={q0.tolist()}, limits={chain.limits.tolist()}")
    q, err, iters, reason, history = _run_one(m, problem, q0, cfg)
    return IKResult(
        q=q.copy(), success=reason == _CONVERGED, iterations=int(iters), error=float(err),
        reason=_REASON_CODES[reason], history=tuple(history) if history is not None else (),
    )


def solve_many(chain, targets, q0, method="pinv", *, tol=1e-6, max_iter=None, max_step=DEFAULT_MAX_STEP,
               rcond=1e-3, limits=True, q_pref=None, weights=None, link=None, orientation=None,
               orientation_weight=1.0, perturbation=LOOP_DEFAULTS["perturbation"],
               max_perturbations=LOOP_DEFAULTS["max_perturbations"], patience=LOOP_DEFAULTS["patience"],
               progress_rtol=LOOP_DEFAULTS["progress_rtol"], max_halvings=LOOP_DEFAULTS["max_halvings"],
               unreachable_rtol=LOOP_DEFAULTS["unreachable_rtol"], **method_options) -> BatchResult:
    """:func:`solve` for many targets at once, vectorised over the batch (one loop, all rows together).

    Every method runs batched. Rows stop independently (a row that has converged or
    given up is no longer updated) and follow exactly the rules of :func:`solve`, so each
    row gets what :func:`solve` gives it (up to rounding).

    Parameters
    ----------
    targets : (B, d) array_like
    q0 : (B, n) or (n,) array_like
        One start per target, or one for all.
    orientation : (B,) (2D) or (B, 3, 3) (3D) array_like, optional
    q_pref : (n,) or (B, n) array_like, optional
    others
        As in :func:`solve` (no history).

    Returns
    -------
    BatchResult

    Examples
    --------
    >>> from course import planar_chain
    >>> arm = planar_chain([1.0, 1.0])
    >>> out = solve_many(arm, [[0.0, 1.5], [1.0, 1.0], [3.0, 0.0]], [0.1, 0.2], method="dls")
    >>> out.success.tolist(), out.reason.tolist()
    ([True, True, False], ['converged', 'converged', 'unreachable'])
    """
    if not isinstance(chain, Chain):
        raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
    targets = as_finite(targets, "targets", shape=(None, chain.dim))
    B = targets.shape[0]
    q0 = as_q(q0, chain.n, "q0")
    if q0.ndim == 1:
        q0 = np.broadcast_to(q0, (B, chain.n)).copy()
    elif q0.shape[0] != B:
        raise ValueError(f"q0 must have shape ({chain.n},) or ({B}, {chain.n}) for {B} targets, got {q0.shape}")
    m, cfg, link, orientation, ow = _prepare(
        chain, method, tol=tol, max_iter=max_iter, max_step=max_step, rcond=rcond, limits=limits, q_pref=q_pref,
        weights=weights, link=link, orientation=orientation, orientation_weight=orientation_weight,
        record=False, perturbation=perturbation, max_perturbations=max_perturbations,
        patience=patience, progress_rtol=progress_rtol, max_halvings=max_halvings, unreachable_rtol=unreachable_rtol,
        options=method_options, B=B, batch=True,
    )
    if cfg.limits and B and not np.all(chain.within_limits(q0)):
        bad = np.flatnonzero(~chain.within_limits(q0)).tolist()
        raise ValueError(f"q0 must be within the joint limits (limits=True); rows {bad[:10]} are outside")
    if B == 0:
        z = np.zeros((0, chain.n))
        return BatchResult(z, np.zeros(0, bool), np.zeros(0, int), np.zeros(0), np.zeros(0, dtype=object))
    problem = _make_problem(chain, targets, link, orientation, ow)
    Q, err, iters, reason = _run(m, problem, q0, cfg)
    return BatchResult(q=Q, success=reason == _CONVERGED, iterations=iters, error=err,
                       reason=np.array(_REASON_CODES, dtype=object)[reason])
