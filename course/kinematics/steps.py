"""The methods' steps: what each method computes from ``(J, E)``, as the chapters derive it.

A Jacobian method's step is ``step(J, E, *, rcond, want_sv, **options) -> (L, s)`` for
``J (m, n)`` or a batch ``(B, m, n)``: :func:`pinv_step` (the lecture's ``J+ E``),
:func:`transpose_step` (``alpha J^T E``), :func:`dls_step` (damped least squares) and
:func:`sdls_step` (selectively damped). A sweep method moves joint by joint or point by
point: :func:`ccd_sweep` and :func:`fabrik_sweep`, ``(problem, Q, rows) -> L``.
:data:`METHODS` registers them with their options; the loop that runs them is
:mod:`course.kinematics.loop`, the entry points :mod:`course.kinematics.solvers`.

>>> import numpy as np
>>> L, s = pinv_step(np.array([[1.0, 0.0], [0.0, 2.0]]), np.array([1.0, 1.0]), want_sv=True)
>>> L.tolist(), s.tolist()
([1.0, 0.5], [2.0, 1.0])
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from course.maths.linalg import (
    _col,
    _combine_rows,
    _dot,
    _gram2,
    _gram_eig2,
    _matvec,
    _pick,
    _pinv_apply,
    _rmatvec,
    _rows2,
    _singular_values2,
    _svd2,
)
from course.maths.transforms import wrap_angle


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

    The kernel of :func:`course.maths.linalg.pinv_solve` (the same truncation as :func:`course.maths.linalg.pinv`).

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

    The singular directions are the eigenvectors ``u`` of ``J J^T`` (:func:`course.maths.linalg.sym2_eig`),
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
    >>> from course import planar_chain, solve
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
    >>> from course import planar_chain, solve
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
