"""Analytic inverse kinematics of planar arms with two and three revolute joints: Q = g(M).

The lecture's "calcul direct": for two rotations, the law of cosines gives ``q2`` and then
``q1``; for three rotations, the end orientation ``phi`` (the extra parameter) fixes the
wrist point, which brings the problem back to two rotations.

The arm is the one of ``planar_chain([l1, l2])`` (or ``[l1, l2, l3]``): joint 1 at the
origin, angles in radians, ``q2`` relative to link 1, ``q3`` relative to link 2.

The results follow the lecture's "non-unicité" slide:

========== =====================================================================
kind       meaning
========== =====================================================================
"two"      two solutions (elbow one way, elbow the other way)
"one"      the target lies on the outer (``|t| = l1 + l2``) or inner (``|t| = |l1 - l2|``)
           boundary of the workspace: one solution
"infinite" ``l1 == l2`` and the target is the base: ``q2 = pi`` and any ``q1`` (an interval)
"none"     out of reach: no solution; ``closest`` is the reachable pose nearest the target
========== =====================================================================

Any finite lengths work, from ``1e-300`` to ``1e308``: when the largest of the lengths and
the target's coordinates is outside :data:`course.maths.linalg.SAFE_RANGE`, all of them (and
``tol``) are divided by a power of two near it (exactly), the angles found, and ``error`` and
``wrist`` scaled back; so ``error`` is never inf.

>>> import numpy as np
>>> r = two_link(1.0, 1.0, [1.0, 1.0])
>>> r.kind, len(r.solutions)
('two', 2)
>>> np.round(r.solutions[0], 12)
array([0.        , 1.57079633])
>>> closest_solution(r, q_current=[1.5, -1.5]).round(12)
array([ 1.57079633, -1.57079633])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from course._validate import _short, as_finite, as_scalar
from course.kinematics.chain import _limit_rows
from course.maths.linalg import _unit_scaled
from course.maths.transforms import wrap_angle

__all__ = ["TwoLink", "ThreeLink", "two_link", "three_link", "closest_solution", "wrap_angle", "DEFAULT_TOL"]

#: Tolerance (a length) under which a target counts as lying on a workspace boundary,
#: and under which ``l1 == l2`` with the target at the base is the "infinite" case.
DEFAULT_TOL = 1e-9

KINDS = ("two", "one", "infinite", "none")


@dataclass(frozen=True, eq=False)
class TwoLink:
    """The analytic answer for a planar two-joint arm (``three_link`` returns a :class:`ThreeLink`).

    Attributes
    ----------
    kind : {"two", "one", "infinite", "none"}
        The lecture's cases, see the module docstring.
    solutions : list of (n,) ndarray
        The exact solutions, the one with ``q2 >= 0`` first. Angles are wrapped into
        ``(-pi, pi]``. Empty for ``"none"``. For ``"infinite"`` it holds one representative,
        the member of the family with ``q1 = 0``; call :meth:`family` for the others.
    closest : (n,) ndarray
        The reachable pose nearest the target. For ``"none"`` the arm is stretched
        (``|t| > l1 + l2``) or folded (``|t| < |l1 - l2|``) along the line from the base to the
        target, pointing at it (at a target on the base itself, along +x). Otherwise it is
        ``solutions[0]``.
    error : float
        Distance from the end point of ``closest`` to the target (a length): 0 up to rounding
        when the target is reached, the gap to the workspace boundary for ``"none"``.
    interval : tuple of (int, float, float) or None
        For ``"infinite"`` only: ``(joint, lo, hi)``, i.e. ``q[joint]`` (``q1``, index 0) is free
        in ``[lo, hi)`` = ``[-pi, pi)``; the other joints follow from it (see :meth:`family`).

    >>> r = two_link(1.0, 1.0, [0.0, 0.0])
    >>> r.kind, r.interval
    ('infinite', (0, -3.141592653589793, 3.141592653589793))
    >>> r.family(0.5)
    array([0.5       , 3.14159265])
    """

    kind: str
    solutions: list
    closest: np.ndarray
    error: float
    interval: tuple | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def reachable(self) -> bool:
        """True unless ``kind == "none"``."""
        return self.kind != "none"

    def family(self, q1) -> np.ndarray:
        """For ``"infinite"``: the solution with the free joint ``q1`` (radians) set to ``q1``."""
        if self.kind != "infinite":
            raise ValueError(f"family(q1) exists only for kind 'infinite', this result is {self.kind!r}")
        q1 = as_scalar(q1, "q1")
        q = self.solutions[0].copy()
        q[0] = q1
        return q


@dataclass(frozen=True, eq=False)
class ThreeLink(TwoLink):
    """The analytic answer for a planar three-joint arm with end orientation ``phi``.

    Same fields as :class:`TwoLink`, with ``(q1, q2, q3)`` solutions, ``q3 = phi - q1 - q2``
    (wrapped into ``(-pi, pi]``), plus ``phi`` and ``wrist``: the point ``target - l3 (cos phi,
    sin phi)`` that joints 1 and 2 must reach. ``closest`` keeps the orientation ``phi`` and
    brings the wrist as near its point as possible, so ``error`` is also the wrist's gap.

    >>> r = three_link(1.0, 1.0, 1.0, [0.0, 1.0], np.pi)
    >>> r.wrist.round(12).tolist(), r.kind
    ([1.0, 1.0], 'two')
    """

    phi: float = 0.0
    wrist: np.ndarray | None = None

    def family(self, q1) -> np.ndarray:
        """For ``"infinite"``: the solution with ``q1`` set, ``q3 = phi - q1 - q2`` following it."""
        q = super().family(q1)
        q[2] = wrap_angle(self.phi - q[0] - q[1])
        return q


def _end2(l1, l2, q):
    """End point of the two-link arm at q (for the error fields)."""
    a1, a12 = q[0], q[0] + q[1]
    return np.array([l1 * np.cos(a1) + l2 * np.cos(a12), l1 * np.sin(a1) + l2 * np.sin(a12)])


def _two_link(l1, l2, t, tol):
    """The core of two_link on checked inputs: (kind, solutions, closest, interval)."""
    r = float(np.hypot(t[0], t[1]))
    a = float(np.arctan2(t[1], t[0])) if r > 0 else 0.0  # direction of the target (+x at the base)
    outer, inner = l1 + l2, abs(l1 - l2)
    if abs(l1 - l2) <= tol and r <= tol:
        q = np.array([0.0, np.pi])
        return "infinite", [q], q.copy(), (0, -np.pi, np.pi)
    stretched = np.array([wrap_angle(a), 0.0])
    # folded back on itself: the end at distance |l1 - l2| along the target's direction
    folded = np.array([wrap_angle(a if l1 >= l2 else a + np.pi), np.pi])
    if r > outer + tol:
        return "none", [], stretched, None
    if r >= outer - tol:
        return "one", [stretched], stretched.copy(), None
    if r < inner - tol:
        return "none", [], folded, None
    if r <= inner + tol:
        return "one", [folded], folded.copy(), None
    # two solutions; tan^2(q2 / 2) = ((l1 + l2)^2 - r^2) / (r^2 - (l1 - l2)^2), stable near both boundaries
    q2 = 2.0 * np.arctan2(np.sqrt((outer - r) * (outer + r)), np.sqrt((r - inner) * (r + inner)))
    sols = []
    for q2s in (q2, -q2):
        q1 = a - np.arctan2(l2 * np.sin(q2s), l1 + l2 * np.cos(q2s))
        sols.append(np.array([wrap_angle(q1), q2s]))
    return "two", sols, sols[0].copy(), None


def _check_tol(tol):
    return as_scalar(tol, "tol", nonnegative=True)


def _scaled(*values):
    """``values`` (lengths and coordinates) divided by the power of two ``2**e`` of :func:`_unit_scaled`, and ``e``."""
    scaled, e = _unit_scaled(np.array(values), 1)
    return scaled.tolist(), e


def two_link(l1, l2, target, *, tol: float = DEFAULT_TOL) -> TwoLink:
    """Every solution ``(q1, q2)`` putting the end of a planar two-link arm on ``target``.

    Parameters
    ----------
    l1, l2 : float
        Link lengths, > 0.
    target : (2,) array_like
        The point to reach, in the frame of the first joint.
    tol : float, optional
        A length: a target within ``tol`` of a workspace boundary counts as on it (kind
        ``"one"``), and ``|l1 - l2| <= tol`` with ``|target| <= tol`` is ``"infinite"``.

    Returns
    -------
    TwoLink
        ``kind``, ``solutions`` (the one with ``q2 >= 0`` first), ``closest``, ``error``, ``interval``.

    Raises
    ------
    ValueError
        If a length is not > 0, ``target`` is not a finite (2,) array or ``tol`` is negative.

    Examples
    --------
    >>> two_link(1.0, 1.0, [2.0, 0.0]).kind
    'one'
    >>> r = two_link(1.0, 1.0, [3.0, 0.0])
    >>> r.kind, r.closest.tolist(), round(r.error, 12)
    ('none', [0.0, 0.0], 1.0)
    >>> [q.round(6).tolist() for q in two_link(2.0, 1.0, [2.0, 1.0]).solutions]
    [[0.0, 1.570796], [0.927295, -1.570796]]
    """
    l1 = as_scalar(l1, "l1", positive=True)
    l2 = as_scalar(l2, "l2", positive=True)
    t = as_finite(target, "target", shape=(2,))
    tol = _check_tol(tol)
    (l1, l2, tol, *t), e = _scaled(l1, l2, tol, *t)  # angles do not change with the scale
    t = np.array(t)
    kind, sols, closest, interval = _two_link(l1, l2, t, tol)
    error = math.ldexp(float(np.linalg.norm(_end2(l1, l2, closest) - t)), e)
    return TwoLink(kind, sols, closest, error, interval)


def three_link(l1, l2, l3, target, phi, *, tol: float = DEFAULT_TOL) -> ThreeLink:
    """Every solution ``(q1, q2, q3)`` putting the end of a planar three-link arm on ``target``
    with end orientation ``phi``.

    ``phi`` is the lecture's extra parameter: the direction of the last link, in radians from
    the x axis. The wrist (joint 3) must then be at ``w = target - l3 (cos phi, sin phi)``;
    :func:`two_link` gives ``q1, q2`` for it and ``q3 = phi - q1 - q2``. Sweeping ``phi``
    sweeps the (otherwise infinite) set of solutions of the three-link arm.

    Parameters
    ----------
    l1, l2, l3 : float
        Link lengths, > 0.
    target : (2,) array_like
        The point to reach.
    phi : float
        End orientation, radians.
    tol : float, optional
        As in :func:`two_link`, applied to the wrist point.

    Returns
    -------
    ThreeLink
        As :class:`TwoLink` with 3-vectors, plus ``phi`` and ``wrist``.

    Raises
    ------
    ValueError
        If a length is not > 0, ``target`` is not a finite (2,) array, ``phi`` is not finite
        or ``tol`` is negative.

    Examples
    --------
    >>> r = three_link(1.0, 1.0, 0.5, [1.0, 1.5], np.pi / 2)
    >>> r.kind, [q.round(6).tolist() for q in r.solutions]
    ('two', [[0.0, 1.570796, 0.0], [1.570796, -1.570796, 1.570796]])
    """
    l1 = as_scalar(l1, "l1", positive=True)
    l2 = as_scalar(l2, "l2", positive=True)
    l3 = as_scalar(l3, "l3", positive=True)
    t = as_finite(target, "target", shape=(2,))
    phi = as_scalar(phi, "phi")
    tol = _check_tol(tol)
    (l1, l2, l3, tol, *t), e = _scaled(l1, l2, l3, tol, *t)  # angles do not change with the scale
    t = np.array(t)
    u = np.array([np.cos(phi), np.sin(phi)])
    w = t - l3 * u
    kind, sols, closest, interval = _two_link(l1, l2, w, tol)

    def with_q3(q):
        return np.array([q[0], q[1], wrap_angle(phi - q[0] - q[1])])

    sols = [with_q3(q) for q in sols]
    closest = with_q3(closest)
    end = _end2(l1, l2, closest) + l3 * np.array([np.cos(closest.sum()), np.sin(closest.sum())])
    error = math.ldexp(float(np.linalg.norm(end - t)), e)
    return ThreeLink(kind, sols, closest, error, interval, phi=phi, wrist=np.ldexp(w, e))


def closest_solution(solutions, q_current, limits=None, *, periodic=True, tol: float = 1e-12):
    """The lecture's choice of solution: the feasible one nearest the current pose.

    Angles are compared as angles: with ``periodic`` (the default, right for revolute
    joints), a solution ``q`` stands for every ``q + 2 pi k``, and for each joint the
    representative nearest ``q_current`` *within the limits* is taken (so the difference is
    wrapped into ``(-pi, pi]`` when the limits allow it). The returned ``q`` is that
    representative, i.e. the joint values to move to from ``q_current`` without a
    spurious turn; it may differ from the listed solution by multiples of ``2 pi``.
    Distance is the Euclidean norm of ``q - q_current``; ties go to the earlier solution.

    Parameters
    ----------
    solutions : sequence of (n,) array_like, (m, n) array_like, or a TwoLink / ThreeLink
        Candidate solutions. A result of kind ``"infinite"`` also offers the member of its
        family with the free joint at its current value.
    q_current : (n,) array_like
        The current pose.
    limits : (n, 2) array_like, optional
        ``(lo, hi)`` per joint (a row may be None for no limit); a chain's ``limits`` works.
    periodic : bool or (n,) array_like of bool, optional
        Which joints are angles (2 pi periodic). Use False for prismatic joints.
    tol : float, optional
        Slack allowed on the limits, in the joints' units: a value that far outside counts as
        on the limit and is returned clipped to it.

    Returns
    -------
    (n,) ndarray or None
        None if no solution is feasible (or there is none).

    Raises
    ------
    ValueError
        If shapes disagree, values are not finite, or limits have lo > hi.

    Examples
    --------
    >>> sols = [np.array([0.5, 1.0]), np.array([1.5, -1.0])]
    >>> closest_solution(sols, [1.4, -0.5]).tolist()
    [1.5, -1.0]
    >>> closest_solution(sols, [1.4, -0.5], limits=[(-3, 3), (0, 3)]).tolist()
    [0.5, 1.0]
    >>> closest_solution(sols, [0.0, 0.0], limits=[(2, 3), None]) is None
    True
    >>> closest_solution([[3.1, 0.0]], [-3.1, 0.0]).round(6).tolist()
    [-3.183185, 0.0]
    """
    q_current = as_finite(q_current, "q_current", shape=(None,))
    n = q_current.size
    if isinstance(solutions, (str, bytes, dict)) or not (isinstance(solutions, TwoLink) or np.iterable(solutions)):
        raise TypeError(f"solutions must be a TwoLink or a sequence of ({n},) arrays, got {_short(solutions)}")
    extra = []
    if isinstance(solutions, TwoLink):
        if solutions.kind == "infinite" and n == solutions.solutions[0].size:
            extra = [solutions.family(q_current[solutions.interval[0]])]
        solutions = list(solutions.solutions) + extra
    if isinstance(solutions, np.ndarray) and solutions.ndim == 2 and solutions.shape[0] == 0:
        solutions = []
    if len(solutions) == 0:
        return None
    S = as_finite(solutions, "solutions")
    if S.ndim == 1:
        S = S[None, :]
    if S.ndim != 2 or S.shape[1] != n:
        raise ValueError(
            f"solutions must be a list of ({n},) arrays like q_current (shape (m, {n})), got shape {S.shape}"
        )
    rows = _limit_rows(None if limits is None else _rows_of(limits), n)
    lim = np.array(rows, dtype=float)
    lo, hi = lim[:, 0], lim[:, 1]
    per = _periodic(periodic, n)
    tol = _check_tol(tol)

    two_pi = 2.0 * np.pi
    diff = S - q_current
    V = np.where(per, q_current + wrap_angle(diff), S)  # nearest representative, (m, n)
    lo_t, hi_t = lo - tol, hi + tol
    inside = (V >= lo_t) & (V <= hi_t)
    with np.errstate(invalid="ignore"):
        # the smallest representative >= lo and the largest <= hi (where those limits are finite)
        v_lo = S + two_pi * np.ceil((lo_t - S) / two_pi)
        v_hi = S + two_pi * np.floor((hi_t - S) / two_pi)
    ok_lo = np.isfinite(v_lo) & (v_lo <= hi_t)
    ok_hi = np.isfinite(v_hi) & (v_hi >= lo_t)
    d_lo = np.where(ok_lo, np.abs(v_lo - q_current), np.inf)
    d_hi = np.where(ok_hi, np.abs(v_hi - q_current), np.inf)
    shifted = np.where(d_lo <= d_hi, v_lo, v_hi)
    shifted_ok = ok_lo | ok_hi
    V = np.where(inside, V, np.where(per & shifted_ok, shifted, V))
    feasible = np.all(inside | (per & shifted_ok), axis=1)
    if not feasible.any():
        return None
    V = np.clip(V, lo, hi)  # within tol of a limit counts as on it: the answer never violates the limits
    dist = np.where(feasible, np.linalg.norm(V - q_current, axis=1), np.inf)
    return V[int(np.argmin(dist))].copy()


def _periodic(periodic, n):
    """``periodic`` as ``(n,)`` bools: one bool for every joint, or one per joint."""
    try:
        per = np.asarray(periodic)
    except ValueError:  # ragged
        per = np.asarray(None)
    if per.dtype != bool or per.shape not in ((), (n,)):
        raise ValueError(f"periodic must be True, False or ({n},) bools (one per joint), got {_short(periodic)}")
    return np.broadcast_to(per, (n,))


def _rows_of(limits):
    """Accept an (n, 2) array (e.g. ``chain.limits``) or a list of rows / None."""
    if isinstance(limits, np.ndarray):
        if limits.ndim != 2 or limits.shape[1] != 2:
            raise ValueError(f"limits must have shape (n, 2), got shape {limits.shape}")
        return [tuple(r) for r in limits]
    return limits
