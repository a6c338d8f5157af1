"""The solver loop (:func:`_run`) and its policies: the trust region, backtracking, stall windows,
probes, and the honest reasons a solve stops (:data:`REASONS`).

One loop for a batch of any size; the module docstring of :mod:`course.kinematics.solvers`
describes what it adds to the lecture's algorithm, and ARCHITECTURE.md where each policy lives.

>>> sorted(REASONS)
['converged', 'local_minimum', 'max_iter', 'out_of_reach', 'stalled']
"""

from __future__ import annotations

import math

import numpy as np

from course.kinematics.chain import Chain
from course.kinematics.steps import _anywhere, _clamp
from course.maths.linalg import (
    _dot,
    _matvec,
    _null_space_apply,
    _pick,
)
from course.maths.transforms import wrap_angle

# ---------------------------------------------------------------------------------------
# Reasons
# ---------------------------------------------------------------------------------------
#: A step that changes ``|E|`` by less than this fraction of ``|E|`` is rounding noise: no progress.
NOISE_RTOL = 1e-12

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

    project = None  # a chain has no constraint to restore after a step (see figure_solve)

    def __init__(self, chain: Chain, target, link, orientation, orientation_weight, limits: bool):
        cached = chain._c  # the chain's read-only arrays, without a property call at every solve
        self.chain = chain
        self.n = len(cached["lengths"])
        self.dim = chain.dim
        self.target = target  # (B, d)
        self.target0 = target[0] if len(target) else None
        self.link = link
        self.orientation = orientation  # None, (B,) angles, or (B, 3, 3)
        self.ow = orientation_weight
        self.use_limits = limits
        self.has_limits = limits and cached["has_limits"]
        self.lo, self.hi = cached["lo"], cached["hi"]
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
        return math.sqrt(E.dot(E))
    return np.sqrt(_dot(E, E))


_FIRST_ROW = np.zeros(1, dtype=int)
_FIRST_ROW.setflags(write=False)
_NO_ROWS = _FIRST_ROW[:0]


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
    if problem.project is not None:  # a figure's pins: back onto them, where the step's curvature left them
        qn = problem.project(qn, targets)
    E, J = problem.evaluate(qn, targets)
    return qn, E, J, (math.sqrt(E.dot(E)) if E.ndim == 1 else _norms(E))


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
            rows.idx = _NO_ROWS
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

