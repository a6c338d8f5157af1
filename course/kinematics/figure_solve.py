"""Several targets at once on a figure: the stacked Jacobian, and pins held first (task priority).

``solve(figure, {name: target, ...}, q0, pins=(...), weights={...})`` (:func:`course.solve` hands a
figure here) moves points of bones to their targets while the pins stay where they are at ``q0``.

- **The stacked task.** Each target is a point of a bone (a name, or ``(name, s)``); its error
  ``w (t - p)`` and its Jacobian ``w J`` are stacked, one block of rows a point. With weights
  alone, every point is a compromise: a pull out of reach drags the others along.
- **Priorities** (Siciliano & Slotine 1991; Baerlocher & Boulic 2004). The pins' block comes
  first: ``L1 = J1+ E1``. The pull acts only in the null space of the pins,
  ``N1 = I - J1+ J1``: ``L = L1 + (J2 N1)+ (E2 - J2 L1)``. It is the lecture's null-space
  preference one level up: there the secondary task is a preferred pose, here it is the pull.
  ``+`` is the method's own inverse (pinv's truncated one, DLS's damped one, SDLS per effector,
  the transpose's scaled ``J^T``); the projector is always the truncated ``J1+``.

It is the chain's loop (:func:`course.kinematics.loop._run`) with its joint limits, its 2-degree
clamp, its trust region and its history. Two things differ when there are pins: each new pose is
moved back onto them (a few Gauss-Newton steps on the pins alone: a step keeps them only to first
order), and the probes after a stall are off (a probe may trade a pin for the pull). CCD and
FABRIK are not extended to trees here.

>>> import course
>>> figure = course.Figure.from_chain(course.planar_chain([1.0, 1.0, 1.0]))
>>> res = course.solve(figure, {"end": [1.0, 1.5]}, [0.3, 0.3, 0.3], method="dls", pins=["j1"])
>>> res.success, sorted(res.point_errors), bool(res.point_errors["j1"] < 1e-6)
(True, ['end', 'j1'], True)
>>> far = course.solve(figure, {"end": [1.0, 1.5]}, [0.3, 0.3, 0.3], method="dls", pins=["j2"])
>>> far.success, far.reason, round(far.point_errors["end"], 4), bool(far.point_errors["j2"] < 1e-6)
(False, 'stalled', 0.0094, True)
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from course._validate import _short, as_finite, as_flag, as_q, as_scalar, as_sequence
from course.kinematics.loop import _CONVERGED, _REASON_OF_CODE, _run, _Settings
from course.kinematics.solvers import (
    DEFAULT_MAX_STEP,
    LOOP_DEFAULTS,
    MAX_DISTANCE,
    BatchResult,
    IKResult,
    _get_method,
    _loop_options,
    _recorder,
)

__all__ = ["solve_figure", "solve_many_figure", "FIGURE_METHODS"]

#: The methods that work on a figure's stacked tasks.
FIGURE_METHODS = ("pinv", "dls", "sdls", "transpose")


class _FigureProblem:
    """The stacked task of one figure: the pins' rows first, then the weighted targets' (what the loop reads)."""

    plain, link, orientation = False, None, None

    def __init__(self, figure, where, goals, row_weights, pins: int, limits: bool, tol: float, rcond: float):
        self.chain = figure
        self.pin_tol, self.rcond = 1e-3 * tol, rcond
        self.figure, self.where, self.pins = figure, where, pins
        self.n, self.dim = figure.n, figure.dim
        self.goal = goals  # (B, k, d): the pins' places and the targets, one row of the batch each
        self.w = row_weights  # (k,)
        self.target = goals
        self.use_limits = limits
        self.lo, self.hi = figure.limits.T
        self.has_limits = limits and bool(np.isfinite(figure.limits).any())
        size = sum(float(np.linalg.norm(b.offset)) for b in figure.bones) or 1.0
        span = self.hi - self.lo
        self.joint_scale = np.where(figure._c["revolute"], 1.0, np.where(np.isfinite(span) & (span > 0), span, size))

    def _goal(self, Q, rows):
        """The goals of the poses ``Q``: of the first row for one pose, else of ``rows`` (None: all, in order)."""
        return self.goal[0] if Q.ndim == 1 else (self.goal if rows is None else self.goal[rows])

    def project(self, Q, rows=None, iterations: int = 5):
        """``Q`` moved back onto the pins (Gauss-Newton on the pins' rows alone): a step of the pull keeps
        them only to first order, and its curvature would let them creep."""
        if not self.pins:
            return Q
        where, goal = self.where[: self.pins], self._goal(Q, rows)[..., : self.pins, :]
        for _ in range(iterations):
            P, J = self.figure._points_and_jacobians(Q, where)
            E = (goal - P).reshape(Q.shape[:-1] + (-1,))
            if np.abs(E).max() <= self.pin_tol:
                break
            J = J.reshape(Q.shape[:-1] + (E.shape[-1], self.n))
            Q = Q + np.einsum("...nm,...m->...n", np.linalg.pinv(J, rcond=self.rcond), E)
            if self.has_limits:
                Q = np.minimum(np.maximum(Q, self.lo), self.hi)
        return Q

    def beyond(self, rows, tol):
        return np.zeros(len(rows), dtype=bool)  # a tree's reach is not worked out: never "out_of_reach"

    def evaluate(self, Q, rows=None):
        P, J = self.figure._points_and_jacobians(Q, self.where)
        E = (self._goal(Q, rows) - P) * self.w[:, None]
        J = J * self.w[:, None, None]
        m = len(self.where) * self.dim
        return E.reshape(Q.shape[:-1] + (m,)), J.reshape(Q.shape[:-1] + (m, self.n))

    def misses(self, Q, rows=None) -> np.ndarray:
        """``(..., k)`` each point's distance from its goal (unweighted)."""
        P, _ = self.figure._points_and_jacobians(Q, self.where)
        return np.linalg.norm(self._goal(Q, rows) - P, axis=-1)


def _prioritised(method, pin_rows: int, blocks):
    """``method`` whose step serves the first ``pin_rows`` rows first and the others in their null space."""
    base = method.step

    def step(J, E, *, rcond, want_sv=False, **options):
        if method.name == "sdls":
            options = dict(options, blocks=blocks)
        if not pin_rows:
            return base(J, E, rcond=rcond, want_sv=want_sv, **options)
        J1, E1, J2, E2 = J[..., :pin_rows, :], E[..., :pin_rows], J[..., pin_rows:, :], E[..., pin_rows:]
        opts = dict(options, blocks=[slice(0, pin_rows)]) if method.name == "sdls" else options
        L1, s = base(J1, E1, rcond=rcond, want_sv=want_sv, **opts)
        N1 = np.eye(J.shape[-1]) - np.linalg.pinv(J1, rcond=rcond) @ J1
        rest = E2 - np.einsum("...mn,...n->...m", J2, L1)
        JN = _without_noise(J2 @ N1, J2)
        if method.name == "sdls":
            opts = dict(options, blocks=[slice(b.start - pin_rows, b.stop - pin_rows) for b in blocks[1:]])
        L2, _ = base(JN, rest, rcond=rcond, want_sv=False, **opts)
        return L1 + L2, s

    return replace(method, step=step)


def _without_noise(JN, J2, floor: float = 1e-10):
    """``J2 N1`` without its directions below ``floor |J2|``: where the pins fix every motion the pull needs,
    ``J2 N1`` is rounding noise, which an inverse relative to its own largest value would amplify to a huge step."""
    U, s, Vt = np.linalg.svd(JN, full_matrices=False)
    scale = np.linalg.norm(J2, axis=(-2, -1))[..., None]
    s = np.where(s > floor * scale, s, 0.0)
    return np.einsum("...ik,...k,...kj->...ij", U, s, Vt)


def _point(figure, key, what):
    """``((bone index, s), name)`` of a point named ``name`` or ``(name, s)``."""
    if isinstance(key, str):
        name, s = key, 1.0
    elif isinstance(key, (tuple, list)) and len(key) == 2:
        name, s = key
    else:
        raise ValueError(f"each of {what} must be a bone's name or a pair (name, s), got {_short(key)}")
    try:
        return figure._where(name, s), name
    except ValueError as exc:
        raise ValueError(f"{what}: {exc}") from None


def _setup(figure, targets, q0, method, pins, weights, tol, max_iter, max_step, rcond, limits, options, batch):
    """Check a figure solve's arguments; returns ``(stepper, problem, settings, q0 (B, n), names)``."""
    method = _get_method(method)
    if method.name not in FIGURE_METHODS:
        raise ValueError(f"method must be one of {list(FIGURE_METHODS)} for a figure, got {method.name!r}")
    loop = _loop_options(options, *(options.pop(k, LOOP_DEFAULTS[k]) for k in LOOP_DEFAULTS))
    options.pop("orientation_weight", None)  # solve passes it always; it weighs nothing without orientation
    for unsupported in ("q_pref", "link", "orientation"):
        if options.pop(unsupported, None) is not None:
            raise ValueError(f"{unsupported} is not supported for a figure (one target per point of a bone)")
    options = method.check_options(options) if options else {}
    limits = as_flag(limits, "limits")
    if not isinstance(targets, dict) or not targets:
        raise ValueError(f"targets must be a dict of bone name (or (name, s)) -> target, got {_short(targets)}")
    d = figure.dim
    goals = {key: as_finite(goal, f"targets[{key!r}]", shape=(None, d) if batch else (d,)).reshape(-1, d)
             for key, goal in targets.items()}
    B = len(next(iter(goals.values())))
    if any(len(g) != B for g in goals.values()):
        raise ValueError(f"targets must all have the same number of rows, got {[len(g) for g in goals.values()]}")
    q0 = as_q(q0, figure.n, "q0", batch=batch)
    if q0.ndim == 1:
        q0 = np.broadcast_to(q0, (B, figure.n)).copy()
    elif len(q0) != B:
        raise ValueError(f"q0 must have shape ({figure.n},) or ({B}, {figure.n}) for {B} targets, got {q0.shape}")
    pins = (pins,) if isinstance(pins, str) else as_sequence(pins, "pins", "a sequence of bone names")
    where, names = [], []
    for key in pins:
        (i, s), name = _point(figure, key, "pins")
        where.append((i, s))
        names.append(name)
    weights = {} if weights is None else weights
    if not isinstance(weights, dict):
        raise ValueError(f"weights must be a dict of target name -> weight > 0, got {_short(weights)}")
    unknown = [k for k in weights if k not in targets]
    if unknown:
        raise ValueError(f"weights names {unknown}, which are not targets ({list(targets)})")
    row_weights = [1.0] * len(where)
    for key in targets:
        (i, s), name = _point(figure, key, "targets")
        where.append((i, s))
        names.append(name)
        row_weights.append(as_scalar(weights.get(key, 1.0), f"weights[{name!r}]", positive=True, maximum=MAX_DISTANCE))
    if len(set(names)) < len(names):
        raise ValueError(f"a point is both pinned and pulled, or named twice: {names}")
    pinned = figure._points_and_jacobians(q0, where[: len(pins)])[0]  # (B, pins, d): held where they are
    goal = np.concatenate([pinned, np.stack(list(goals.values()), axis=1)], axis=1)
    if goal.size and np.abs(goal).max() > MAX_DISTANCE:
        raise ValueError(f"targets must be within {MAX_DISTANCE:g} of the origin")
    tol = as_scalar(tol, "tol", positive=True)
    rcond = as_scalar(rcond, "rcond", nonnegative=True)
    problem = _FigureProblem(figure, where, goal, np.array(row_weights), len(pins), limits, tol, rcond)
    if problem.has_limits and not (np.all(q0 >= problem.lo) and np.all(q0 <= problem.hi)):
        raise ValueError("q0 must be within the joint limits (limits=True)")
    max_iter = method.max_iter if max_iter is None else int(as_scalar(max_iter, "max_iter", nonnegative=True))
    max_step = math.inf if max_step is None else as_scalar(max_step, "max_step", positive=True)
    if pins:  # a probe may trade a pin for the pull
        loop = loop[:1] + (0,) + loop[2:]
    cfg = _Settings(tol, max_iter, max_step, rcond, None, None, options, loop)
    blocks = [slice(0, d * len(pins))] + [slice(d * k, d * (k + 1)) for k in range(len(pins), len(where))]
    return _prioritised(method, d * len(pins), blocks), problem, cfg, q0, names


def solve_figure(figure, targets, q0, method="pinv", *, pins=(), weights=None, tol=1e-6, max_iter=None,
                 max_step=DEFAULT_MAX_STEP, rcond=1e-3, limits=True, record_history=True, **options) -> IKResult:
    """Inverse kinematics of a figure: points of bones to their targets, ``pins`` held where they are at ``q0``.

    ``targets`` maps a bone's name (or ``(name, s)``) to its target ``(d,)``; ``weights`` maps some of
    them to a weight > 0 (default 1). The other arguments are :func:`course.solve`'s. The result's
    ``point_errors`` maps every target's and pin's name to its distance from where it should be.
    """
    record_history = as_flag(record_history, "record_history")
    stepper, problem, cfg, Q0, names = _setup(figure, targets, q0, method, pins, weights, tol, max_iter, max_step,
                                              rcond, limits, options, batch=False)
    q0 = Q0[0]
    history, on_step = [], None
    if record_history:
        history, on_step = _recorder(q0, problem.evaluate(q0)[0], None)
    ((_, q, err, iterations, code),) = _run(stepper, problem, Q0, cfg, on_step)
    code = code if isinstance(code, int) else int(code[0])
    misses = dict(zip(names, problem.misses(q).tolist(), strict=True))
    return IKResult(q if iterations else q.copy(), code == _CONVERGED, iterations, err, _REASON_OF_CODE[code],
                    tuple(history), misses)


def solve_many_figure(figure, targets, q0, method="pinv", *, pins=(), weights=None, tol=1e-6, max_iter=None,
                      max_step=DEFAULT_MAX_STEP, rcond=1e-3, limits=True, **options) -> BatchResult:
    """:func:`solve_figure` for many rows at once: ``targets`` maps each point to ``(B, d)`` targets, ``q0`` is
    ``(n,)`` or ``(B, n)``, each row's pins are held where they are at its ``q0``. The same loop, batched.
    """
    stepper, problem, cfg, Q0, _ = _setup(figure, targets, q0, method, pins, weights, tol, max_iter, max_step, rcond,
                                          limits, options, batch=True)
    B = len(Q0)
    Q, err, iters, code = np.empty((B, figure.n)), np.empty(B), np.empty(B, dtype=int), np.empty(B, dtype=int)
    for pos, q, e, iterations, codes in _run(stepper, problem, Q0, cfg) if B else ():
        Q[pos], err[pos], iters[pos], code[pos] = q, e, iterations, codes
    return BatchResult(q=Q, success=code == _CONVERGED, iterations=iters, error=err,
                       reason=np.array(_REASON_OF_CODE, dtype=object)[code])
