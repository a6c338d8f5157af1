"""Numerical inverse kinematics: one loop, one step per method.

The lecture's algorithm (``inverseKinematics()``), with every method supplying only its
step ``L`` and one loop owning everything else::

    E = target - f(Q)
    for k in range(max_iter) while |E| >= tol:
        J = jacobian(Q)
        L = step(J, E)                       # the method: J+ E, J^T E, DLS, CCD sweep, ...
        if max |L_i| > max_step: L *= max_step / max |L_i|      # "if (max(L)>2) L = 2L/max(L)"
        joint limits: zero the columns of the joints that would leave, re-solve (below)
        Q = Q + L;  E = target - f(Q)

There is one loop, :func:`_run`, for a batch of any size: :func:`solve_many` runs it on all
its targets at once, :func:`solve` on a batch of one, recording its history through a
callback. Speed lives in the kernels, not in a second loop: a single target's state is one
pose's (1-D arrays and floats), and each phase (the step, the clamp, the trust region, the
evaluation) runs the same lines on it as on a batch, the ``2 x n`` closed forms of
:mod:`course.linalg` then working on Python floats. Both forms do the same floating-point
operations, so each row of :func:`solve_many` is, to the bit, what :func:`solve` gives.

What the loop adds to the lecture, each documented where it is done:

* **Joint limits** (``limits=True``), as the lecture's modified algorithm: after computing
  (and clamping) ``L``, every joint ``i`` with ``q_i + l_i`` outside ``[q_min, q_max]`` has
  its Jacobian column zeroed, ``J+`` is recomputed and ``L`` re-solved without it; repeat
  until no joint is violated. The removed joint itself is moved *onto* its limit (its
  motion ``l_i = bound - q_i`` is subtracted from ``E`` before re-solving), so a limit can
  be reached; a joint already on its limit gets ``l_i = 0`` exactly. (When the re-solved
  step is then shortened by the clamp, the whole step is scaled, ``l_i`` included: the
  joint approaches its bound over the next iterations rather than landing on it at once.)
  Every ``q`` the loop produces is within the limits (a final ``clip`` removes rounding).
* **Monotone error**: a step that increases ``|E|`` is halved (at most ``max_halvings``
  times; with a preference, its null-space term is dropped first). The error of every
  record of the history is <= the one before.
* **No oscillation**: a step that reverses the previous one (cosine < -1/2) halves the
  step cap of that target, a trust region: the linear model overshot; other steps let the
  cap grow back (doubling) to ``max_step``.
* **Stalls**: a step that does not lower ``|E|`` by more than rounding (relative change
  below :data:`NOISE_RTOL`, even after halving), or less than ``progress_rtol`` relative
  progress over the last ``patience`` iterations, is a *stall*. Both are relative to the
  error itself, so they hold for a chain of any size. The stretched arm with the target
  inside reach along it is such a pose: ``E`` is orthogonal to the range of ``J``, so
  ``J+ E = J^T E = 0`` exactly.
  On a stall the loop *probes* the neighbourhood: the ``4n`` poses ``q +- delta e_i``
  (``delta`` = ``perturbation`` and ``perturbation / 10`` radians, times the joint's
  range or the chain's length for a prismatic joint, kept inside the limits), and the four
  poses ``q +- delta v`` along the direction ``v`` of most negative curvature of
  ``|E|^2 / 2`` (the eigenvector of its Hessian, from finite differences of ``J^T E``). A
  stretched arm with the target inward along it is a saddle, not a minimum: every single
  joint moved alone takes the end further away, but folding the elbow (several joints
  together, along ``v``) brings it closer, to second order. If one probe is better, the
  solve moves there (recorded in the history as an ordinary step) and goes on, at most
  ``max_perturbations`` times; this is deterministic (no random numbers) and keeps the
  error monotone. Otherwise the solve stops, at the best pose seen, with a reason.

Reasons (:data:`REASONS`):

* ``"converged"``: ``|E| < tol``, the target is reached.
* ``"max_iter"``: the iteration cap was hit while the error was still decreasing.
* ``"out_of_reach"``: the solve stopped (no progress, even after probing) and no pose can
  reach the target. Proved from the chain alone: the target (the point of ``link``) is
  further from the base than the sum of the link lengths, the tip and the largest
  extensions of the prismatic joints (their limits, with ``limits=True``), by at least
  ``tol``; or, for a chain of revolute joints only, closer to the base than the longest
  link can fold back. (Usually the pose is then the minimum of the error: stretched toward
  the target, or folded.)
* ``"local_minimum"``: a minimum of ``|E|`` above ``tol`` was found from this start (no
  probe is better, and the gradient ``J^T E``, restricted to the motions the limits allow,
  is below ``minimum_rtol * |J| |E|``), and the target is not provably out of reach.
  Another start may reach the target.
* ``"stalled"``: no progress, yet not a minimum of the error: the method got stuck (even
  after probing around), or the probes were used up.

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
import operator
from dataclasses import dataclass

import numpy as np

from ._validate import TOO_LARGE, as_finite, as_flag, as_int, as_q, as_scalar
from .chain import Chain, _as_chain
from .linalg import (
    _col,
    _combine_rows,
    _dot,
    _gram2,
    _gram_eig2,
    _matvec,
    _null_space_apply,
    _pick,
    _pinv_apply,
    _rmatvec,
    _rows2,
    _singular_values2,
    _svd2,
)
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
    "NOISE_RTOL",
    "MAX_DISTANCE",
    "MAX_CHAIN_SIZE",
]

#: The lecture's clamp: "garder pas < 2 degres", in radians.
DEFAULT_MAX_STEP = float(np.deg2rad(2.0))

#: A step that changes ``|E|`` by less than this fraction of ``|E|`` is rounding noise: no progress.
NOISE_RTOL = 1e-12

#: Targets further than this from the base are refused: the solver squares distances.
MAX_DISTANCE = 1e100

#: Chains larger than this (link lengths, tip and base offsets added up) are refused: the step rules
#: multiply squared lengths by distances (up to :data:`MAX_DISTANCE`), which must stay finite floats.
MAX_CHAIN_SIZE = 1e50


# ---------------------------------------------------------------------------------------
# Reasons
# ---------------------------------------------------------------------------------------
REASONS = {
    "converged": "|E| < tol: the target is reached",
    "max_iter": "the iteration cap was hit while the error was still decreasing",
    "out_of_reach": "no pose reaches the target (it is beyond the chain or its limits); the solve stopped",
    "local_minimum": "a minimum of the error above tol, found from this start: another start may reach the target",
    "stalled": "no progress, yet not a minimum of the error: the method got stuck (even after probing around)",
}
_CONVERGED, _MAX_ITER, _OUT_OF_REACH, _LOCAL_MINIMUM, _STALLED = range(5)
_REASON_OF_CODE = ("converged", "max_iter", "out_of_reach", "local_minimum", "stalled")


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
        One of :data:`REASONS` (a ``str``).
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
# Steps: (J, E) -> (L, singular values or None).  J (m, n) or (B, m, n), E (m,) or (B, m).
# One pose runs the same lines as a batch (the 2 x n closed forms then work on floats).
# Locked joints arrive as zero columns of J; a step must give them l_i = 0.
# ---------------------------------------------------------------------------------------
def _singular_values(J):
    """Singular values of ``J`` (or of each matrix of a stack): the 2 x n closed form, else numpy's SVD."""
    if J.shape[-2] == 2:
        return _svd2(J)[1]
    return np.linalg.svd(J, compute_uv=False)


def pinv_step(J, E, *, rcond: float = 1e-3, want_sv: bool = False):
    """Lecture: L = J+ E with the truncated SVD pseudo-inverse (1/s_i -> 0 where s_i < rcond s_0).

    The kernel of :func:`course.linalg.pinv_solve` (the same truncation as :func:`course.linalg.pinv`).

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
    J = J if type(J) is np.ndarray and J.dtype == np.float64 else np.asarray(J, dtype=float)
    E = E if type(E) is np.ndarray and E.dtype == np.float64 else np.asarray(E, dtype=float)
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
    J = J if type(J) is np.ndarray and J.dtype == np.float64 else np.asarray(J, dtype=float)
    E = E if type(E) is np.ndarray and E.dtype == np.float64 else np.asarray(E, dtype=float)
    g = _rmatvec(J, E)
    Jg = _matvec(J, g)
    den = _dot(Jg, Jg)
    alpha = _pick(den > 0.0, _dot(g, g) / _pick(den > 0.0, den, 1.0), 0.0)
    return _col(alpha) * g, (_singular_values(J) if want_sv else None)


#: DLS damping rule: lambda^2 = damping * |E|^2 + min_damping^2 (Sugihara 2011's choice)
DLS_DAMPING = 0.5
DLS_MIN_DAMPING = 1e-3


def dls_step(J, E, *, rcond: float = 1e-3, want_sv: bool = False, damping: float = DLS_DAMPING,
             min_damping: float = DLS_MIN_DAMPING):
    """Damped least squares (Levenberg-Marquardt): L = J^T (J J^T + lambda^2 I)^-1 E.

    Damping rule: ``lambda^2 = damping |E|^2 + min_damping^2``.

    The damping rule (Sugihara 2011, "solvability-unconcerned" IK) is large far from the
    target or when it is out of reach (|E| large), which keeps the steps bounded near
    singular poses, and shrinks to ``min_damping`` (a length) near the solution, where the
    step becomes the Gauss-Newton one and converges fast. ``rcond`` is unused.

    Examples
    --------
    >>> J = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> dls_step(J, np.array([0.1, 0.0]), damping=0.0, min_damping=0.0)[0]
    array([0.1, 0. ])
    """
    J = J if type(J) is np.ndarray and J.dtype == np.float64 else np.asarray(J, dtype=float)
    E = E if type(E) is np.ndarray and E.dtype == np.float64 else np.asarray(E, dtype=float)
    if J.shape[-2] == 2:  # (J J^T + lambda^2 I) y = E solved in closed form: floats for one J
        e0, e1 = _rows2(E)
        lam2 = damping * (e0 * e0 + e1 * e1) + min_damping * min_damping
        a, b, c = _gram2(J)
        a, c = a + lam2, c + lam2
        det = a * c - b * b
        L = _combine_rows(J, (c * e0 - b * e1) / det, (a * e1 - b * e0) / det)
    else:
        lam2 = damping * np.einsum("...m,...m->...", E, E) + min_damping * min_damping
        A = J @ np.swapaxes(J, -1, -2) + _col(lam2)[..., None] * np.eye(J.shape[-2])
        L = _rmatvec(J, np.linalg.solve(A, E[..., None])[..., 0])
    return L, (_singular_values(J) if want_sv else None)


def sdls_step(J, E, *, rcond: float = 1e-3, want_sv: bool = False, gamma_max: float = np.pi / 4, blocks=None):
    """Selectively damped least squares (Buss & Kim 2005): each singular direction damped by the joint motion it needs.

    For each singular triple ``(s_i, u_i, v_i)`` of ``J``: ``alpha_i = u_i . E``;
    ``N_i = sum_l |u_i restricted to effector l|`` and ``M_i = (1/s_i) sum_l sum_j |v_ji| |J_lj|``
    (``J_lj``: the block of rows of effector ``l`` in column ``j``);
    ``gamma_i = gamma_max min(1, N_i / M_i)``; ``phi_i = clamp_max_abs(alpha_i / s_i v_i, gamma_i)``;
    ``L = clamp_max_abs(sum_i phi_i, gamma_max)``. Directions that would need large joint
    motion for little end motion (near a singularity) get small steps, without a
    global damping constant. ``blocks`` lists the row slices of the effectors (default: all
    rows one effector). ``rcond`` is unused: only exactly singular directions
    (``s_i <= 1e-12 s_0``) are dropped. The SVD of a ``2 x n`` Jacobian is the closed form.

    Examples
    --------
    >>> J = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> sdls_step(J, np.array([0.1, -0.2]))[0]
    array([ 0.1, -0.2])
    """
    J = J if type(J) is np.ndarray and J.dtype == np.float64 else np.asarray(J, dtype=float)
    E = E if type(E) is np.ndarray and E.dtype == np.float64 else np.asarray(E, dtype=float)
    m = J.shape[-2]
    if m == 2 and (blocks is None or len(blocks) == 1):
        return _sdls2(J, E, gamma_max, want_sv)
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    if blocks is None:
        blocks = (slice(0, m),)
    alpha = np.einsum("...mk,...m->...k", U, E)
    N = sum(_column_norms(U[..., b, :]) for b in blocks)  # (..., k)
    rho = np.stack([_column_norms(J[..., b, :]) for b in blocks], axis=0)  # (l, ..., n)
    keep = s > 1e-12 * s[..., :1]
    s_safe = np.where(keep, s, 1.0)
    M = np.einsum("...kn,l...n->...k", np.abs(Vt), rho) / s_safe
    gamma = gamma_max * np.minimum(1.0, np.where(M > 0, N / np.where(M > 0, M, 1.0), 1.0))
    phi = (np.where(keep, alpha / s_safe, 0.0))[..., :, None] * Vt  # (..., k, n)
    phi = _clamp(phi, gamma)
    return _clamp(np.add.reduce(phi, axis=-2), gamma_max), (s if want_sv else None)


def _sdls2(J, E, gamma_max, want_sv):
    """:func:`sdls_step` for ``2 x n`` Jacobians and one effector, in closed form (floats for one pose).

    The singular directions are the eigenvectors ``u`` of ``J J^T`` (:func:`course.linalg.sym2_eig`),
    ``v = J^T u / s``, and ``N = |u| = 1``: the same formula, direction by direction.
    """
    l1, l2, x, y = _gram_eig2(J)
    sqrt = np.sqrt if isinstance(l1, np.ndarray) else math.sqrt
    s1, s2 = sqrt(l1), sqrt(l2)
    e0, e1 = _rows2(E)
    rho = _column_norms(J)  # |J_j|, the end-point motion per unit of joint j
    L = 0.0
    for ux, uy, si in ((x, y, s1), (-y, x, s2)):
        keep = si > 1e-12 * s1
        inv = _pick(keep, 1.0 / _pick(keep, si, 1.0), 0.0)
        v = _combine_rows(J, ux * inv, uy * inv)  # v_i = J^T u_i / s_i
        M = np.add.reduce(np.abs(v) * rho, axis=-1) * inv
        gamma = gamma_max * _pick(M > 1.0, 1.0 / _pick(M > 1.0, M, 1.0), 1.0)
        L = L + _clamp(v * _col((ux * e0 + uy * e1) * inv), gamma)
    return _clamp(L, gamma_max), (_singular_values2(l1, l2) if want_sv else None)


def _column_norms(A):
    """The norms of the columns of ``A (..., m, n)``: ``(..., n)``."""
    return np.sqrt(np.add.reduce(A * A, axis=-2))


def _anywhere(mask):
    """``mask.any()`` for a mask or a numpy bool (the scalar's ``any`` is a slow Python call)."""
    return bool(mask.any()) if isinstance(mask, np.ndarray) else bool(mask)


def _clamp(L, cap):
    """The lecture's 'if (max(L) > 2) L = 2 L / max(L)' on the last axis (``cap`` a number, or one per row).

    >>> _clamp(np.array([0.5, -2.0]), 1.0)
    array([ 0.25, -1.  ])
    """
    mx = np.maximum.reduce(np.abs(L), axis=-1)
    if not isinstance(mx, np.ndarray):  # one step: a float test (rows below compute the same product)
        return L * (cap / mx) if mx > cap else L
    over = mx > cap
    if not over.any():
        return L
    return L * np.where(over, cap / np.where(over, mx, 1.0), 1.0)[..., None]


# ---------------------------------------------------------------------------------------
# The problem: residual and Jacobian of one or many targets, and what the chain can reach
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


def _reach(chain: Chain, link, limits: bool):
    """``(r_min, r_max)``: every pose puts the end (or the point of ``link``) at a distance in that range of the base.

    Each segment (joint ``j`` to joint ``j + 1``, the last one with the tip, the pulled link
    cut at ``s``) is at most its link length plus the largest extension of a prismatic joint
    (infinite without limits), which bounds the distance by the triangle inequality. When
    every moving joint is revolute the segments have fixed lengths, and the end cannot come
    closer to the base than the longest one folded back over all the others.

    >>> from course import planar_chain
    >>> _reach(planar_chain([1.0, 0.25]), None, True)
    (0.75, 1.25)
    """
    d = chain.dim
    last = chain.n - 1 if link is None else link[0]
    lengths = chain.lengths[: last + 1]
    seg = lengths.copy()
    if last == chain.n - 1:  # the tip rides on the last link: the last segment is that link plus M0
        seg[-1] = np.hypot(lengths[-1] + chain.tip[0, d], np.linalg.norm(chain.tip[1:d, d]))
    revolute = chain.revolute[: last + 1]
    lo, hi = chain.limits[: last + 1].T
    ext = np.where(revolute, 0.0, np.maximum(np.abs(lo), np.abs(hi)) if limits else np.inf)
    bound = np.where(revolute, seg, seg + ext)
    if link is not None:
        bound[-1] *= link[1]
        seg[-1] *= link[1]
    r_max = float(bound.sum())
    r_min = max(0.0, 2.0 * float(seg.max()) - float(seg.sum())) if revolute.all() else 0.0
    return r_min, r_max


class _Problem:
    """Targets (B, d) of one chain, with the optional link point and orientation, and the loop's scales."""

    def __init__(self, chain: Chain, target, link, orientation, orientation_weight, limits: bool):
        self.chain = chain
        self.n = chain.n
        self.dim = chain.dim
        self.target = target  # (B, d)
        self.target0 = target[0] if len(target) else None
        self.link = link
        self.orientation = orientation  # None, (B,) angles, or (B, 3, 3)
        self.ow = orientation_weight
        self.use_limits = limits
        self.has_limits = limits and chain.has_limits
        self.lo, self.hi = chain.limits.T
        self.plain = link is None and orientation is None
        if orientation is not None and chain.dim == 2:
            self._Jw = orientation_weight * chain.angular_jacobian(np.zeros(chain.n))  # (1, n), constant in 2D

    @property
    def joint_scale(self) -> np.ndarray:
        """``(n,)`` the size of a unit move of each joint: 1 radian, a prismatic joint's range (or the chain's size)."""
        chain = self.chain
        span = self.hi - self.lo
        size = float(chain.lengths.sum() + np.linalg.norm(chain.tip[: self.dim, self.dim])) or 1.0
        return np.where(chain.revolute, 1.0, np.where(np.isfinite(span) & (span > 0), span, size))

    def beyond(self, rows, tol):
        """``(k,)`` bool: no pose brings the target of each of ``rows`` within ``tol`` (see :func:`_reach`)."""
        r_min, r_max = _reach(self.chain, self.link, self.use_limits)
        dist = np.linalg.norm(self.target[rows] - self.chain.base[: self.dim, self.dim], axis=-1)
        return (dist - r_max >= tol) | (r_min - dist >= tol)

    def evaluate(self, Q, rows=None):
        """Residual ``E (b, m)`` and Jacobian ``J (b, m, n)`` at ``Q (b, n)`` for target rows ``rows``.

        One pose ``q (n,)`` (of the first target) gives ``E (m,)`` and ``J (m, n)``. The poses
        are the loop's own finite float arrays, so the chain's kernel is called without the
        input checks of its public methods (they would cost a quarter of an evaluation).
        A 3D pose goes through the batch kernel: the single-pose one computes its sines with
        math, not numpy, and one pose must give the bits its row of a batch gives.
        """
        if Q.ndim == 1:
            if self.plain and self.dim == 2:
                p, J = self.chain._jacobian_columns(Q)
                return self.target0 - p, J
            E, J = self.evaluate(Q[None], rows)
            return E[0], J[0]
        T = self.target if rows is None else self.target[rows]
        p, J = self._point_and_jacobian(Q)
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

    def _point_and_jacobian(self, Q):
        """The end point (or the point of ``link``) and its Jacobian: ``chain.point_and_jacobian_at`` unchecked."""
        if self.link is None:
            return self.chain._jacobian_columns(Q)
        return self.chain._jacobian_columns(Q, self.link[0], self.link[1])


# ---------------------------------------------------------------------------------------
# Sweeps: methods that move joint by joint or point by point; (problem, Q, rows) -> L
# ---------------------------------------------------------------------------------------
def _rotate_about(v, w, c, s):
    """Rotate vectors v (..., 3) about unit axes w (..., 3) by angles with cos c, sin s (Rodrigues)."""
    return v * c[..., None] + np.cross(w, v) * s[..., None] + w * np.sum(w * v, -1, keepdims=True) * (1 - c)[..., None]


def _ccd_planar_one(problem, q, t, last, max_step, limits):
    """:func:`ccd_sweep` for one pose of a planar revolute chain, on Python complex numbers (the hot path).

    The same update as the vector form of :func:`ccd_sweep` (tested against it).
    """
    chain = problem.chain
    xy = chain.joint_positions(q)  # (n+1, 2), the last one the end point
    if problem.link is None:
        e = complex(xy[-1, 0], xy[-1, 1])
    else:
        pt = chain.point_on_link(q, last, problem.link[1])
        e = complex(pt[0], pt[1])
    pos = (xy[:, 0] + 1j * xy[:, 1]).tolist()
    tc = complex(t[0], t[1])
    sign = chain.signs.tolist()
    lo, hi = problem.lo, problem.hi
    L = [0.0] * len(q)
    for i in range(last, -1, -1):
        p = pos[i]
        a = e - p
        b = tc - p
        c = b * a.conjugate()  # |a| |b| e^{i delta}; numpy's atan2, as the vector form uses
        delta = sign[i] * float(np.arctan2(c.imag, c.real)) if a != 0 and b != 0 else 0.0
        delta = min(max(delta, -max_step), max_step)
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
    last = problem.n - 1 if problem.link is None else problem.link[0]
    T = problem.target if rows is None else problem.target[rows]
    if problem.dim == 2 and len(Q) == 1 and chain.all_revolute:
        return _ccd_planar_one(problem, Q[0], T[0], last, max_step, limits)[None]
    F = chain.frames(Q)  # (b, n+1, d+1, d+1), frame of each joint before its motion
    d = problem.dim
    if problem.link is None:
        e = F[:, -1, :d, d].copy()
    else:
        e = chain.point_on_link(Q, problem.link[0], problem.link[1]).copy()
    L = np.zeros_like(Q)
    rev = chain.revolute
    axes = chain.axes
    sign = chain.signs if d == 2 else None
    lo, hi = problem.lo, problem.hi
    for i in range(last, -1, -1):
        p = F[:, i, :d, d]
        a = e - p
        b = T - p
        if rev[i] and d == 2:
            delta = sign[i] * np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])
        elif rev[i]:
            w = F[:, i, :3, :3] @ axes[i]
            a = a - w * np.sum(w * a, -1, keepdims=True)
            b = b - w * np.sum(w * b, -1, keepdims=True)
            delta = np.arctan2(np.sum(w * np.cross(a, b), -1), np.sum(a * b, -1))
        else:
            w = F[:, i, :d, :d] @ axes[i][:d]  # the prismatic axis in the world
            delta = np.sum(w * (T - e), -1)
            if problem.link is not None and i == last:
                delta = delta / problem.link[1] if problem.link[1] > 0 else 0.0 * delta
        delta = np.clip(delta, -max_step, max_step)
        if limits:
            delta = np.clip(Q[:, i] + delta, lo[i], hi[i]) - Q[:, i]
        L[:, i] = delta
        # move the end point by this joint's change
        if rev[i]:
            c, s = np.cos(delta), np.sin(delta)
            r = e - p
            if d == 2:
                e = p + np.stack([c * r[:, 0] - sign[i] * s * r[:, 1], sign[i] * s * r[:, 0] + c * r[:, 1]], -1)
            else:
                e = p + _rotate_about(r, w, c, s)
        else:
            scale = problem.link[1] if (problem.link is not None and i == last) else 1.0
            e = e + (scale * delta)[:, None] * w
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
    last = problem.n - 1 if problem.link is None else problem.link[0]
    T = problem.target if rows is None else problem.target[rows]
    t = T[:, 0] + 1j * T[:, 1]
    sign = chain.signs
    base_angle = chain.base_angle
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
    ``options`` maps each option's name to what it must be (``"positive"`` or
    ``"nonnegative"``, a finite number). Calling a method solves:
    ``METHODS["dls"](chain, target, q0)`` is ``solve(chain, target, q0, method="dls")``.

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
    options: dict | tuple = ()
    orientation: bool = True
    preference: bool = True
    clamped: bool = True

    def __post_init__(self):
        object.__setattr__(self, "__doc__", self.description)  # one line, for comparison tables
        if not isinstance(self.options, dict):
            object.__setattr__(self, "options", dict.fromkeys(self.options, "finite"))

    def __call__(self, chain, target, q0, **kwargs) -> IKResult:
        return solve(chain, target, q0, method=self.name, **kwargs)

    def check_options(self, options: dict) -> dict:
        """The options as floats, each checked; a TypeError names an unknown one."""
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            raise TypeError(f"unknown option(s) {unknown} for method {self.name!r}; "
                            f"its options are {list(self.options) or 'none'}")
        checked = {k: as_scalar(v, k, positive=self.options[k] == "positive",
                                nonnegative=self.options[k] == "nonnegative") for k, v in options.items()}
        for k, v in checked.items():
            if v > MAX_DISTANCE:  # (they are squared)
                raise ValueError(f"{k} must be <= {MAX_DISTANCE:g}, got {v:g}")
        return checked


METHODS = {
    "pinv": Method("pinv", "Lecture: L = J+ E, truncated SVD pseudo-inverse, 2-degree steps", pinv_step,
                   max_iter=1000),
    "transpose": Method("transpose", "Jacobian transpose: L = alpha J^T E (Buss's step size), steepest descent",
                        transpose_step, max_iter=5000, preference=False),
    "ccd": Method("ccd", "Cyclic coordinate descent: one joint at a time, analytic 1D optimum", ccd_sweep,
                  kind="sweep", max_iter=2000, orientation=False, preference=False),
    "dls": Method("dls", "Damped least squares (Levenberg-Marquardt), lambda^2 = |E|^2/2 + 1e-6", dls_step,
                  max_iter=1000, options={"damping": "nonnegative", "min_damping": "positive"}),
    "sdls": Method("sdls", "Selectively damped least squares (Buss & Kim 2005): damping per singular direction",
                   sdls_step, max_iter=1000, options={"gamma_max": "positive"}),
    "fabrik": Method("fabrik", "FABRIK (Aristidou & Lasenby 2011): forward and backward reaching on positions",
                     fabrik_sweep, kind="sweep", max_iter=1000, orientation=False, preference=False, clamped=False),
}


# ---------------------------------------------------------------------------------------
# The loop. Its state is batch first, (b, ...) for the b rows still running, or one pose's
# (1-D arrays and floats) for a single target: the phases run both on the same lines of
# code, and the few written for batches only (stalls, probes) lift one pose to a batch.
# ---------------------------------------------------------------------------------------
class _Settings:
    """The loop's settings, checked (a plain class: it is made at every solve)."""

    __slots__ = ("tol", "max_iter", "max_step", "rcond", "q_pref", "weights", "options", "perturbation",
                 "max_perturbations", "patience", "progress_rtol", "max_halvings", "minimum_rtol")

    def __init__(self, tol, max_iter, max_step, rcond, q_pref, weights, options, loop):
        self.tol, self.max_iter, self.max_step, self.rcond = tol, max_iter, max_step, rcond
        self.q_pref, self.weights, self.options = q_pref, weights, options
        self.perturbation, self.max_perturbations, self.patience, self.progress_rtol, self.max_halvings, \
            self.minimum_rtol = loop


def _where_above(a, b, factor=1.0):
    """Where ``a > factor * b``: None when nowhere, else a mask (or True for one pose, where ``b`` is a float).

    ``b`` is the errors of the running rows, ``(k,)``, or one float; ``a`` alike, or a float.
    """
    if isinstance(b, float):
        return True if a > factor * b else None
    mask = a > factor * b
    return mask if mask.any() else None


def _lift(x):
    """One pose's value as a batch of one (floats become ``(1,)`` arrays); None stays None."""
    if x is None:
        return None
    return np.array([x]) if isinstance(x, (float, bool)) else x[None]


def _lower(x):
    """The inverse of :func:`_lift`: a batch of one as one pose's value."""
    if x is None:
        return None
    return float(x[0]) if x.ndim == 1 and x.dtype == float else x[0]


def _norms(E):
    """``|E|`` of each row of ``E (b, m)``, or of one pose's ``E (m,)`` (a float)."""
    if E.ndim == 1:
        return math.sqrt(E @ E)
    return np.sqrt(_dot(E, E))


_FIRST_ROW = np.zeros(1, dtype=int)
_FIRST_ROW.setflags(write=False)


class _Rows:
    """The rows still running: their indices among the targets and their state; finished rows leave.

    For a single target (``one``) the state is one pose's: ``q (n,)``, ``E (m,)``,
    ``J (m, n)``, ``err`` a float, ``cap`` a float: the hot phases run on it as fast as a
    loop written for one pose. For a batch, every field has the batch first. The trust
    region (``cap``, ``L_prev``), the probe counts and the progress windows are made when
    first needed.
    """

    _FIELDS = ("idx", "q", "E", "J", "err", "err0", "cap", "L_prev", "probes", "win_k", "win_err")

    def __init__(self, problem, Q0, cfg, clamps):
        B = len(Q0)
        self.one = B == 1
        self.idx = _FIRST_ROW if self.one else np.arange(B)
        self.whole = True  # idx is every target, in order
        self.q = Q0[0] if self.one else Q0  # never written: every step makes new arrays
        self.E, self.J = problem.evaluate(self.q)
        self.err = self.err0 = _norms(self.E)
        self.cap = self.L_prev = None  # the trust region: each row's step cap, and its last step
        if clamps:
            self.cap = cfg.max_step if self.one else np.full(B, cfg.max_step)
            self.L_prev = np.zeros_like(self.q)
        self.probes = self.win_k = self.win_err = None

    @property
    def targets(self):
        """The target rows of the running rows (None when they are all the targets, in order)."""
        return None if self.whole else self.idx

    def q_pref(self, cfg):
        if cfg.q_pref is None or len(cfg.q_pref) == 1:
            return cfg.q_pref
        return cfg.q_pref[self.idx]

    def windows(self):
        """The progress windows: the iteration each started at, and the error then (at first, the start's)."""
        if self.win_k is None:
            self.win_k, self.win_err = np.zeros(len(self.idx), dtype=int), np.array(self.err0, ndmin=1)
        return self.win_k, self.win_err

    def probe_counts(self):
        if self.probes is None:
            self.probes = np.zeros(len(self.idx), dtype=int)
        return self.probes

    def lifted(self):
        """These rows as a batch (a single pose lifted to a batch of one), for the phases written on batches.

        The probe counts and the windows are shared with ``self``.
        """
        if not self.one:
            return self
        view = object.__new__(_Rows)
        view.one, view.idx, view.whole = False, self.idx, True
        view.q, view.E, view.J, view.err, view.err0 = _lift(self.q), _lift(self.E), _lift(self.J), \
            _lift(self.err), _lift(self.err0)
        view.cap, view.L_prev = _lift(self.cap), _lift(self.L_prev)
        view.probes = self.probe_counts()
        view.win_k, view.win_err = self.windows()
        return view

    def keep(self, mask):
        """Keep the rows of ``mask`` (the others have finished)."""
        for name in self._FIELDS:
            value = getattr(self, name)
            if value is not None:
                setattr(self, name, value[mask])
        self.whole = False


def _propose(method, problem, cfg, rows, record, clamps):
    """The step of every running row: the method's, with the preference, the limits, the clamp and the trust region.

    Returns ``(L, new caps or None, locked joints or None, singular values or None, L without the preference or None)``.
    """
    q = rows.q
    cap = rows.cap if clamps else math.inf
    has_limits = problem.has_limits
    L_task = locked = s = None
    if method.kind == "sweep":  # sweeps work on batches
        L = method.step(problem, _lift(q) if rows.one else q, rows.targets, max_step=cfg.max_step, limits=has_limits)
        L = L[0] if rows.one else L
        if clamps:
            L = _clamp(L, cap)
        if has_limits and record:  # for the history: which joints sit on a limit
            locked = (q + L <= problem.lo) | (q + L >= problem.hi)
    elif cfg.q_pref is None and not has_limits:  # the first pass of _jacobian_step is its last
        L, s = method.step(rows.J, rows.E, rcond=cfg.rcond, want_sv=record, **cfg.options)
        if clamps:
            L = _clamp(L, cap)
    else:
        L, locked, s, L_task = _jacobian_step(method, problem, cfg, q, rows.E, rows.J, cap, rows.q_pref(cfg),
                                              record, clamps)
    if not clamps:
        return L, None, locked, s, L_task
    L, cap = _trust_region(L, rows.L_prev, cap, cfg.max_step)
    return L, cap, locked, s, (None if L_task is None else _clamp(L_task, cap))


def _jacobian_step(method, problem, cfg, q, E, J, cap, q_pref, record, clamps):
    """``L`` of a Jacobian method for one pose (1-D) or a batch, with the preference, the limits and the clamp."""
    has_limits = problem.has_limits
    C = None
    if q_pref is not None:
        C = cfg.weights * (q - (q_pref[0] if len(q_pref) == 1 else q_pref))  # lecture: C_i = w_i (Q_i - Qpref_i)
    free = Lfix = L_task = None
    Ef, Jf = E, J
    for _ in range(problem.n + 1):
        L, s = method.step(Jf, Ef, rcond=cfg.rcond, want_sv=record, **cfg.options)
        if C is not None:
            L_task = L if free is None else np.where(free, L, Lfix)
            # lecture: L = J+ E + (J+ J - I) C, the change C projected on the null space of J
            L = L + _null_space_apply(Jf, C if free is None else np.where(free, C, 0.0), cfg.rcond)
        if free is not None:
            L = np.where(free, L, Lfix)
        if clamps:
            L = _clamp(L, cap)
        if not has_limits:
            break
        qn = q + L
        over = qn > problem.hi
        under = qn < problem.lo
        viol = over | under
        if free is not None:
            viol &= free
        if not _anywhere(viol):
            break
        # lecture: zero the columns of the joints that would leave, recompute J+, force l_i = 0 for them;
        # here each such joint is moved onto its bound (l_i = bound - q_i, subtracted from E first)
        if free is None:
            free = np.ones_like(viol)
            Lfix = np.zeros_like(L)
        Lfix = np.where(over, problem.hi - q, np.where(under, problem.lo - q, Lfix))
        free = free & ~viol
        Jf = J * free[..., None, :]
        Ef = E - _matvec(J, Lfix)
    return L, (None if free is None else ~free), s, L_task


def _trust_region(L, L_prev, cap, max_step):
    """No oscillation: a step reversing the previous one (cosine < -1/2) halves the row's cap; others let it double.

    >>> _trust_region(np.array([-0.02, 0.0]), np.array([0.03, 0.0]), 0.03, 0.03)
    (array([-0.01,  0.  ]), np.float64(0.01))
    """
    dot = _dot(L, L_prev)
    rev = dot < 0.0
    if _anywhere(rev):
        rev = rev & (dot * dot > 0.25 * _dot(L, L) * _dot(L_prev, L_prev))
    if not _anywhere(rev):
        return L, (min(max_step, 2.0 * cap) if isinstance(cap, float) else np.minimum(max_step, 2.0 * cap))
    cap = _pick(rev, 0.5 * np.minimum(cap, np.maximum.reduce(np.abs(L), axis=-1)), np.minimum(max_step, 2.0 * cap))
    return _clamp(L, _pick(rev, cap, math.inf)), cap  # only the reversing rows: a row is what it is alone


def _try(problem, q, L, targets):
    """The pose ``q + L`` (inside the limits), its residual, Jacobian and error."""
    qn = q + L
    if problem.has_limits:
        qn = np.minimum(np.maximum(qn, problem.lo), problem.hi)
    E, J = problem.evaluate(qn, targets)
    return qn, E, J, (math.sqrt(E @ E) if E.ndim == 1 else _norms(E))


def _backtrack(problem, cfg, rows, L, L_task, qn, En, Jn, errn):
    """Monotone error: halve the steps that increase ``|E|`` (the preference term goes first), in place."""
    worse = errn > rows.err
    dropped = np.zeros(len(L), dtype=bool)
    for _ in range(cfg.max_halvings):
        w = np.flatnonzero(worse)
        if not w.size:
            break
        if L_task is not None:
            L[w] = np.where(dropped[w, None], 0.5 * L[w], L_task[w])
            dropped[w] = True
        else:
            L[w] *= 0.5
        qn[w], En[w], Jn[w], errn[w] = _try(problem, rows.q[w], L[w], rows.idx[w])
        worse[w] = errn[w] > rows.err[w]


def _check_windows(rows, k, cfg):
    """Slow progress: rows whose error fell by less than ``progress_rtol`` over the last ``patience`` iterations.

    The windows that are due and made progress start again at ``k``. Returns the slow rows
    (a mask, or None) and the next iteration at which a window is due.
    """
    win_k, win_err = rows.windows()
    due = k - win_k >= cfg.patience
    slow = due & (rows.err > (1.0 - cfg.progress_rtol) * win_err)
    fresh = due & ~slow
    win_k[fresh] = k
    win_err[:] = np.where(fresh, rows.err, win_err)
    return (slow if slow.any() else None), int(win_k.min()) + cfg.patience


def _projected_gradient_small(problem, cfg, Q, E, J, err):
    """True where ``J^T E``, restricted to the motions the limits allow, is below ``minimum_rtol |J| |E|``."""
    g = np.einsum("bmn,bm->bn", J, E)  # descent direction of |E|^2 / 2
    if problem.has_limits:
        blocked = ((Q <= problem.lo) & (g < 0)) | ((Q >= problem.hi) & (g > 0))
        g = np.where(blocked, 0.0, g)
    return np.linalg.norm(g, axis=-1) <= cfg.minimum_rtol * np.linalg.norm(J, axis=(-2, -1)) * err


def _most_negative_curvature(problem, q, rows, scale, h: float = 1e-5):
    """Unit direction ``(k, n)`` (in units of ``scale``) of most negative curvature of ``|E|^2 / 2``, or 0 where none.

    The Hessian in the scaled coordinates ``u = q / scale`` is the central difference of the
    gradient ``-scale * J^T E`` (``2n`` evaluations a pose).
    """
    k, n = q.shape
    steps = np.concatenate([np.eye(n), -np.eye(n)]) * (h * scale)  # (2n, n)
    P = (q[:, None, :] + steps[None]).reshape(-1, n)
    E, J = problem.evaluate(P, np.repeat(rows, 2 * n))
    G = -(scale * np.einsum("bmn,bm->bn", J, E)).reshape(k, 2, n, n)  # gradient at q + h e_i and q - h e_i
    H = (G[:, 0] - G[:, 1]) / (2.0 * h)
    w, V = np.linalg.eigh(0.5 * (H + np.swapaxes(H, 1, 2)))
    top = np.maximum(np.abs(w).max(axis=1), np.finfo(float).tiny)
    has = w[:, 0] < -1e-6 * top
    return np.where(has[:, None], V[:, :, 0], 0.0)


def _probe(problem, cfg, q, err, rows):
    """Look around stalled poses: ``q +- delta e_i`` for every joint, and ``q +- delta v`` along the most
    negative curvature, for ``delta`` in (perturbation, perturbation/10) times the joint's scale.

    ``q (k, n)`` with errors ``err (k,)`` for target rows ``rows (k,)``. Returns the best
    probe of each row ``(q, E, J, err)`` and whether it is better than the row's pose.
    """
    k, n = q.shape
    scale = problem.joint_scale
    d = cfg.perturbation * scale
    axes = np.concatenate([np.diag(d), -np.diag(d), np.diag(0.1 * d), -np.diag(0.1 * d)])
    v = _most_negative_curvature(problem, q, rows, scale) * d  # (k, n), zero where there is none
    bent = np.stack([v, -v, 0.1 * v, -0.1 * v], axis=1)  # (k, 4, n)
    moves = np.concatenate([np.broadcast_to(axes, (k,) + axes.shape), bent], axis=1)  # (k, 4n + 4, n)
    P = (q[:, None, :] + moves).reshape(-1, n)
    if problem.has_limits:
        P = np.clip(P, problem.lo, problem.hi)
    Ep, Jp = problem.evaluate(P, np.repeat(rows, moves.shape[1]))
    ep = _norms(Ep).reshape(k, moves.shape[1])
    best = np.argmin(ep, axis=1)
    pick = np.arange(k) * moves.shape[1] + best
    be = ep[np.arange(k), best]
    return P[pick], Ep[pick], Jp[pick], be, be < err * (1.0 - NOISE_RTOL)


def _on_stall(problem, cfg, rows, stall, k, L, cap, qn, En, Jn, errn):
    """Probe around the stalled rows: move those with a better probe there (in place); the others give up.

    Returns the rows that give up (positions among the running rows) and their codes:
    ``_LOCAL_MINIMUM`` or ``_STALLED`` (the caller makes them ``_OUT_OF_REACH`` where the chain proves it).
    """
    st = np.flatnonzero(stall)
    qb, Eb, Jb, eb, better = _probe(problem, cfg, rows.q[st], rows.err[st], rows.idx[st])
    probes = rows.probe_counts()
    can = better & (probes[st] < cfg.max_perturbations)
    moved = st[can]
    if moved.size:
        qn[moved], En[moved], Jn[moved], errn[moved] = qb[can], Eb[can], Jb[can], eb[can]
        L[moved] = qn[moved] - rows.q[moved]
        probes[moved] += 1
        win_k, win_err = rows.windows()
        win_k[moved] = k + 1  # a fresh start: a new progress window, and the full step cap again
        win_err[moved] = errn[moved]
        if cap is not None:
            cap[moved] = cfg.max_step
    quit = st[~can]
    if not quit.size:
        return None, None
    small = _projected_gradient_small(problem, cfg, rows.q[quit], rows.E[quit], rows.J[quit], rows.err[quit])
    codes = np.where(small & ~better[~can], _LOCAL_MINIMUM, _STALLED)
    # they keep their pose: the failed step is not taken
    qn[quit], En[quit], Jn[quit], errn[quit] = rows.q[quit], rows.E[quit], rows.J[quit], rows.err[quit]
    L[quit] = 0.0
    return quit, codes


def _when_stalled(problem, cfg, rows, k, slow, L, L_task, cap, qn, En, Jn, errn):
    """The rows whose step made no progress: halve the steps that increased ``|E|``, then probe around the
    rows still stalled (or slow), moving them to a better probe or letting them give up.

    Works on batch arrays (a single pose is lifted to a batch of one and back). Returns the
    updated ``L, cap, qn, En, Jn, errn``, whether any row probed, and the rows that give up
    with their codes (or None).
    """
    one = rows.one
    batch = rows.lifted()
    if one:
        L, L_task, cap, qn, En, Jn, errn = (_lift(x) for x in (L, L_task, cap, qn, En, Jn, errn))
    if (errn > batch.err).any():  # the error went up: halve
        _backtrack(problem, cfg, batch, L, L_task, qn, En, Jn, errn)
    stall = errn > batch.err * (1.0 - NOISE_RTOL)  # no progress beyond rounding, even after halving
    if slow is not None:
        stall |= slow
    quit = codes = None
    probed = bool(stall.any())
    if probed:
        cap = None if cap is None else cap.copy()
        quit, codes = _on_stall(problem, cfg, batch, stall, k, L, cap, qn, En, Jn, errn)
        if quit is not None:  # where the chain proves that no pose reaches the target, that is the reason
            codes[problem.beyond(batch.idx[quit], cfg.tol)] = _OUT_OF_REACH
    if one:
        L, cap, qn, En, Jn, errn = (_lower(x) for x in (L, cap, qn, En, Jn, errn))
    return L, cap, qn, En, Jn, errn, probed, quit, codes


def _run(method, problem, Q0, cfg, on_step=None):
    """The loop, for a batch of any size.

    Every running row takes one step per iteration (so after ``k`` iterations each has taken
    ``k`` steps); rows leave the working arrays when they converge or give up.
    ``on_step(q, err, L, locked, singular_values)`` (one pose, B == 1) records the history.

    Returns the finished rows in the order they finished, as a list of
    ``(positions among the targets, q, err, iterations, reason codes)``.
    """
    tol = cfg.tol
    clamps = method.clamped and math.isfinite(cfg.max_step)
    record = on_step is not None
    rows = _Rows(problem, Q0, cfg, clamps)
    finished = []

    def finish(done, codes, iterations):
        if rows.one or done is True:  # every running row
            finished.append((rows.idx, rows.q, rows.err, iterations, codes))
            rows.idx = rows.idx[:0]
        else:
            finished.append((rows.idx[done], rows.q[done], rows.err[done], iterations, codes))
            rows.keep(~done)

    conv = _where_above(tol, rows.err)
    if conv is not None:
        finish(conv, _CONVERGED, 0)
    next_window = cfg.patience
    for k in range(cfg.max_iter):
        if not len(rows.idx):
            break
        slow = None
        if k >= next_window:
            slow, next_window = _check_windows(rows.lifted(), k, cfg)
        L, cap, locked, s, L_task = _propose(method, problem, cfg, rows, record, clamps)
        qn, En, Jn, errn = _try(problem, rows.q, L, rows.targets)
        quit = None
        if slow is not None or _where_above(errn, rows.err, 1.0 - NOISE_RTOL) is not None:
            L, cap, qn, En, Jn, errn, probed, quit, codes = _when_stalled(problem, cfg, rows, k, slow, L, L_task,
                                                                          cap, qn, En, Jn, errn)
            if probed:
                locked = s = None  # the step recorded is a move to a probe
        rows.q, rows.E, rows.J, rows.err = qn, En, Jn, errn
        if clamps:
            rows.cap, rows.L_prev = cap, L
        if quit is not None:
            gave_up = np.zeros(len(rows.idx), dtype=bool)
            gave_up[quit] = True
            finish(gave_up, codes, k)
            if not len(rows.idx):
                break
        if record:
            on_step(qn, errn, L, locked, s)
        conv = _where_above(tol, rows.err)
        if conv is not None:
            finish(conv, _CONVERGED, k + 1)
    if len(rows.idx):  # still running at max_iter
        finish(True, _MAX_ITER, cfg.max_iter)
    return finished


# ---------------------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------------------
def _vector(value, n, name, bound=math.inf):
    """A finite float vector of length n with no coordinate beyond ``bound``.

    Arrays that already are one pass through without a copy (never written).
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,):
        lo, hi = np.minimum.reduce(value), np.maximum.reduce(value)
        if math.isfinite(hi - lo) and -bound <= lo and hi <= bound:
            return value
    value = as_finite(value, name, shape=(n,))
    _check_far(value, name, bound)
    return value


def _check_far(targets, name, bound=MAX_DISTANCE):
    """Refuse coordinates beyond ``bound`` (:data:`MAX_DISTANCE`: squared, they would overflow)."""
    far = float(np.maximum.reduce(np.abs(targets), axis=None)) if targets.size else 0.0
    if far > bound:
        raise ValueError(f"{name} must have coordinates within +-{bound:g} (the solver squares distances), "
                         f"got {far:.3g}")


def _get_method(method) -> Method:
    if isinstance(method, Method):
        return method
    if isinstance(method, str) and method in METHODS:
        return METHODS[method]
    raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")


def _check_chain(chain):
    """A :class:`Chain` no larger than :data:`MAX_CHAIN_SIZE`."""
    if _as_chain(chain).size > MAX_CHAIN_SIZE:
        raise ValueError(f"chain must be at most {MAX_CHAIN_SIZE:g} in size (its link lengths, tip and base offsets "
                         f"add up to {chain.size:.3g}): the solver multiplies squared lengths by distances")


#: loop options shared by solve and solve_many (keyword-only, with these defaults)
LOOP_DEFAULTS = dict(
    perturbation=float(np.deg2rad(10.0)), max_perturbations=5, patience=20, progress_rtol=1e-6,
    max_halvings=10, minimum_rtol=1e-2,
)


def _prepare(chain, method, targets, batch, options, tol, max_iter, max_step, rcond, limits, q_pref, weights, link,
             orientation, orientation_weight, loop):
    """Check the arguments of solve and solve_many but the chain (checked by the caller) and the starts.

    ``loop`` is the loop's keywords in the order of :data:`LOOP_DEFAULTS`. Returns the
    method, the settings and the problem.
    """
    loop = _loop_options(options, *loop)
    m = _get_method(method)
    options = m.check_options(options) if options else {}
    B = len(targets)
    if not (type(tol) is float and 0.0 < tol < math.inf):  # the common case is checked cheaply
        tol = as_scalar(tol, "tol", positive=True)
    max_iter = m.max_iter if max_iter is None else as_int(max_iter, "max_iter")
    if max_step is None:
        max_step = math.inf
    elif not (type(max_step) is float and 0.0 < max_step < math.inf):
        if isinstance(max_step, (str, bytes, complex, np.complexfloating)):
            raise TypeError(f"max_step must be a number or None, got {max_step!r}")
        try:
            max_step = float(max_step)
        except OverflowError as exc:
            raise ValueError(f"max_step must be a finite number or None, got {TOO_LARGE}") from exc
        except (TypeError, ValueError) as exc:
            raise TypeError(f"max_step must be a number or None, got {max_step!r}") from exc
        if np.isnan(max_step) or max_step <= 0:
            raise ValueError(f"max_step must be > 0 (radians, or None for no clamp), got {max_step}")
    if not (type(rcond) is float and 0.0 <= rcond < math.inf):
        rcond = as_scalar(rcond, "rcond", nonnegative=True)
    limits = as_flag(limits, "limits")
    n = chain.n
    if q_pref is not None:
        if not m.preference:
            raise ValueError(f"q_pref is supported by methods {[k for k, v in METHODS.items() if v.preference]}, "
                             f"not {m.name!r}")
        q_pref = as_q(q_pref, n, "q_pref", batch=batch).reshape(-1, n)
        if batch and q_pref.shape[0] not in (1, B):
            raise ValueError(f"q_pref must have shape ({n},) or ({B}, {n}), got {q_pref.shape}")
        _check_far(q_pref, "q_pref")
        if weights is None:
            weights = np.ones(n)
        else:
            weights = as_finite(weights, "weights")
            weights = np.broadcast_to(weights, (n,)).copy() if weights.ndim == 0 else \
                as_finite(weights, "weights", shape=(n,))
            if np.any(weights < 0):
                raise ValueError(f"weights must be >= 0, got {weights.tolist()}")
            _check_far(weights, "weights")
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
    ow = orientation_weight
    if orientation is not None:
        if not m.orientation:
            raise ValueError(f"orientation is supported by methods {[k for k, v in METHODS.items() if v.orientation]}, "
                             f"not {m.name!r}")
        ow = as_scalar(orientation_weight, "orientation_weight", positive=True)
        if ow > MAX_DISTANCE:
            raise ValueError(f"orientation_weight must be <= {MAX_DISTANCE:g} (a length per radian), got {ow:g}")
        if chain.dim == 2:
            orientation = as_finite(orientation, "orientation", shape=(B,) if batch else ()).reshape(B)
        else:
            orientation = as_finite(orientation, "orientation", shape=(B, 3, 3) if batch else (3, 3))
            orientation = orientation.reshape(B, 3, 3)
            RtR = np.swapaxes(orientation, -1, -2) @ orientation
            if not np.allclose(RtR, np.eye(3), atol=1e-8) or np.any(np.linalg.det(orientation) < 0):
                raise ValueError("orientation must be a rotation matrix (orthonormal, det +1)")
    if m.name == "fabrik" and (chain.dim != 2 or not chain.all_revolute):
        raise ValueError("method 'fabrik' needs a planar chain of revolute joints")
    if batch:  # (solve checks its target as it converts it)
        _check_far(targets, "targets")
    cfg = _Settings(tol, max_iter, max_step, rcond, q_pref, weights, options, loop)
    return m, cfg, _Problem(chain, targets, link, orientation, ow, bool(limits))


def _fraction(value, name):
    x = as_scalar(value, name, nonnegative=True)
    if x > 1.0:
        raise ValueError(f"{name} must be a fraction in [0, 1], got {x}")
    return x


_LOOP_DEFAULT_VALUES = tuple(LOOP_DEFAULTS.values())
_LOOP_CHECKS = {
    "perturbation": lambda v, k: as_scalar(v, k, positive=True), "max_perturbations": as_int,
    "patience": lambda v, k: as_int(v, k, minimum=1), "progress_rtol": _fraction, "max_halvings": as_int,
    "minimum_rtol": lambda v, k: as_scalar(v, k, nonnegative=True),
}


def _loop_options(options, *values):
    """The loop's keywords (in the order of :data:`LOOP_DEFAULTS`), checked where they are not the defaults."""
    if all(map(operator.is_, values, _LOOP_DEFAULT_VALUES)):  # the defaults are known good
        return values
    return tuple(v if v is d else _LOOP_CHECKS[k](v, k) for (k, d), v in zip(LOOP_DEFAULTS.items(), values,
                                                                                strict=True))


def solve(chain, target, q0, method="pinv", *, tol=1e-6, max_iter=None, max_step=DEFAULT_MAX_STEP, rcond=1e-3,
          limits=True, q_pref=None, weights=None, link=None, orientation=None, orientation_weight=1.0,
          record_history=True, perturbation=LOOP_DEFAULTS["perturbation"],
          max_perturbations=LOOP_DEFAULTS["max_perturbations"], patience=LOOP_DEFAULTS["patience"],
          progress_rtol=LOOP_DEFAULTS["progress_rtol"], max_halvings=LOOP_DEFAULTS["max_halvings"],
          minimum_rtol=LOOP_DEFAULTS["minimum_rtol"], **method_options) -> IKResult:
    """Inverse kinematics: joint parameters ``q`` with ``f(q) = target``, starting from ``q0``.

    The loop of :func:`solve_many` on a batch of one, with its history.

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
    perturbation : float
        The probe size after a stall, in radians (a prismatic joint moves that fraction of
        its range, or of the chain's length).
    max_perturbations : int
        How many times a stalled solve may move to a better probe.
    patience, progress_rtol : int, float
        The slow-progress rule: a stall when ``|E|`` fell by less than the fraction
        ``progress_rtol`` of itself over the last ``patience`` iterations.
    max_halvings : int
        How many times a step that increases ``|E|`` is halved before it counts as a stall.
    minimum_rtol : float
        A stalled pose is a minimum when ``|J^T E|`` (what the limits allow of it) is below
        ``minimum_rtol |J| |E|`` and no probe is better.
    **method_options
        Options of the method: dls ``damping`` (>= 0), ``min_damping`` (> 0, a length);
        sdls ``gamma_max`` (> 0, radians).

    Returns
    -------
    IKResult
        Its ``reason`` is one of :data:`REASONS`: ``"converged"``; ``"max_iter"`` (the cap
        was hit while the error still decreased); ``"out_of_reach"`` (the solve stopped and
        the target is provably beyond the chain or its limits: further from the base than
        the links and prismatic extensions can stretch, or closer than a revolute chain can
        fold); ``"local_minimum"`` (a minimum of ``|E|`` above ``tol`` from this start:
        another start may do better); ``"stalled"`` (no progress, yet not a minimum).

    Raises
    ------
    ValueError
        Non-finite or wrongly shaped ``target``/``q0``, a target further than
        :data:`MAX_DISTANCE` from the base, ``q0`` outside the limits (with
        ``limits=True``), unknown method, ``tol <= 0``, ``max_step <= 0``, bad ``link``,
        a bad option value (options, ``q_pref`` and ``weights`` at most :data:`MAX_DISTANCE`),
        a chain larger than :data:`MAX_CHAIN_SIZE` (``chain.size``), ``limits`` or
        ``record_history`` other than True or False.
    TypeError
        Complex or non-numeric arrays, an unknown option, a ``chain`` that is not a Chain.

    Examples
    --------
    >>> from course import planar_chain
    >>> arm = planar_chain([1.0, 1.0])
    >>> res = solve(arm, [0.0, 1.5], [0.1, 0.2], method="dls")
    >>> res.reason, res.iterations < 200
    ('converged', True)
    >>> res.history[0].error > res.history[-1].error
    True
    >>> far = solve(arm, [3.0, 0.0], [0.1, 0.2])   # beyond the reach 2: stretched toward it
    >>> far.success, far.reason, round(far.error, 4)
    (False, 'out_of_reach', 1.0)
    """
    _check_chain(chain)
    record_history = as_flag(record_history, "record_history")
    target = _vector(target, chain.dim, "target", MAX_DISTANCE)[None]
    q0 = _vector(q0, chain.n, "q0") if type(q0) is np.ndarray else as_q(q0, chain.n, "q0", batch=False)
    m, cfg, problem = _prepare(chain, method, target, False, method_options, tol, max_iter, max_step, rcond, limits,
                               q_pref, weights, link, orientation, orientation_weight, (perturbation, max_perturbations,
                               patience, progress_rtol, max_halvings, minimum_rtol))
    if problem.has_limits and not chain.within_limits(q0):
        bad = [i for i in range(chain.n) if not chain.limits[i, 0] <= q0[i] <= chain.limits[i, 1]]
        raise ValueError(f"q0 must be within the joint limits (limits=True); joints {bad} are outside: "
                         f"q0={q0.tolist()}, limits={chain.limits.tolist()}")
    history = []
    on_step = None
    if record_history:
        def on_step(q, err, L, locked, s):
            clamped = () if locked is None else tuple(np.flatnonzero(locked).tolist())
            history.append(Step(q.copy(), err, L.copy(), clamped, None if s is None else np.array(s)))

        E, J = problem.evaluate(q0)
        s0 = _singular_values(J) if m.kind == "jacobian" else None
        history.append(Step(q0.copy(), _norms(E), np.zeros(chain.n), (), s0))
    ((_, q, err, iterations, code),) = _run(m, problem, q0[None], cfg, on_step)
    code = code if isinstance(code, int) else int(code[0])
    return IKResult(q=q if iterations else q.copy(),  # (without a step, q is still the caller's q0)
                    success=code == _CONVERGED, iterations=iterations, error=err, reason=_REASON_OF_CODE[code],
                    history=tuple(history))


def solve_many(chain, targets, q0, method="pinv", *, tol=1e-6, max_iter=None, max_step=DEFAULT_MAX_STEP,
               rcond=1e-3, limits=True, q_pref=None, weights=None, link=None, orientation=None,
               orientation_weight=1.0, perturbation=LOOP_DEFAULTS["perturbation"],
               max_perturbations=LOOP_DEFAULTS["max_perturbations"], patience=LOOP_DEFAULTS["patience"],
               progress_rtol=LOOP_DEFAULTS["progress_rtol"], max_halvings=LOOP_DEFAULTS["max_halvings"],
               minimum_rtol=LOOP_DEFAULTS["minimum_rtol"], **method_options) -> BatchResult:
    """:func:`solve` for many targets at once: the same loop, vectorised over the batch.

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
        An empty batch of targets, ``(0, d)``, is no error: it gives an empty result, ``q`` of
        shape ``(0, n)`` and ``success``, ``iterations``, ``error``, ``reason`` of shape ``(0,)``
        (as for any ``B``; the other arguments are still checked).

    Examples
    --------
    >>> from course import planar_chain
    >>> arm = planar_chain([1.0, 1.0])
    >>> out = solve_many(arm, [[0.0, 1.5], [1.0, 1.0], [3.0, 0.0]], [0.1, 0.2], method="dls")
    >>> out.success.tolist(), out.reason.tolist()
    ([True, True, False], ['converged', 'converged', 'out_of_reach'])
    """
    _check_chain(chain)
    targets = as_finite(targets, "targets", shape=(None, chain.dim))
    B = targets.shape[0]
    q0 = as_q(q0, chain.n, "q0")
    if q0.ndim == 1:
        q0 = np.broadcast_to(q0, (B, chain.n)).copy()
    elif q0.shape[0] != B:
        raise ValueError(f"q0 must have shape ({chain.n},) or ({B}, {chain.n}) for {B} targets, got {q0.shape}")
    m, cfg, problem = _prepare(chain, method, targets, True, method_options, tol, max_iter, max_step, rcond, limits,
                               q_pref, weights, link, orientation, orientation_weight, (perturbation, max_perturbations,
                               patience, progress_rtol, max_halvings, minimum_rtol))
    if problem.has_limits and B and not np.all(chain.within_limits(q0)):
        bad = np.flatnonzero(~chain.within_limits(q0)).tolist()
        raise ValueError(f"q0 must be within the joint limits (limits=True); rows {bad[:10]} are outside")
    if B == 0:
        z = np.zeros((0, chain.n))
        return BatchResult(z, np.zeros(0, bool), np.zeros(0, int), np.zeros(0), np.zeros(0, dtype=object))
    Q, err, iters, code = np.empty((B, chain.n)), np.empty(B), np.empty(B, dtype=int), np.empty(B, dtype=int)
    for pos, q, e, iterations, codes in _run(m, problem, q0, cfg):
        Q[pos], err[pos], iters[pos], code[pos] = q, e, iterations, codes
    return BatchResult(q=Q, success=code == _CONVERGED, iterations=iters, error=err,
                       reason=np.array(_REASON_OF_CODE, dtype=object)[code])
