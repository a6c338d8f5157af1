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

There is one loop, :func:`course.kinematics.loop._run`, for a batch of any size: :func:`solve_many` runs it on all
its targets at once, :func:`solve` on a batch of one, recording its history through a
callback. Speed lives in the kernels, not in a second loop: a single target's state is one
pose's (1-D arrays and floats), and each phase (the step, the clamp, the trust region, the
evaluation) runs the same lines on it as on a batch, the ``2 x n`` closed forms of
:mod:`course.maths.linalg` then working on Python floats. Both forms do the same floating-point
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

Reasons (:data:`course.kinematics.loop.REASONS`, also ``course.REASONS``):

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

import math
import operator
from dataclasses import dataclass

import numpy as np

from course._validate import TOO_LARGE, as_finite, as_flag, as_int, as_q, as_scalar
from course.kinematics.chain import Chain, _as_chain
from course.kinematics.loop import _CONVERGED, _REASON_OF_CODE, _norms, _Problem, _run, _Settings
from course.kinematics.steps import (
    _singular_values,
    ccd_sweep,
    dls_step,
    fabrik_sweep,
    pinv_step,
    sdls_step,
    transpose_step,
)

__all__ = ["solve", "solve_many", "IKResult", "BatchResult", "Step", "Method", "METHODS", "DEFAULT_MAX_STEP",
           "MAX_DISTANCE", "MAX_CHAIN_SIZE"]

#: The lecture's clamp: "garder pas < 2 degres", in radians.
DEFAULT_MAX_STEP = float(np.deg2rad(2.0))

#: Targets further than this from the base are refused: the solver squares distances.
MAX_DISTANCE = 1e100

#: Chains larger than this (link lengths, tip and base offsets added up) are refused: the step rules
#: multiply squared lengths by distances (up to :data:`MAX_DISTANCE`), which must stay finite floats.
MAX_CHAIN_SIZE = 1e50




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
    point_errors : dict or None
        For a figure: each target's and pin's name -> its distance from where it should be
        (which one is missed, and by how much). None for a chain.
    """

    q: np.ndarray
    success: bool
    iterations: int
    error: float
    reason: str
    history: tuple = ()
    point_errors: dict | None = None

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
# Public entry points
# ---------------------------------------------------------------------------------------
def _vector(value, n, name, bound=math.inf):
    """A finite float vector of length n with no coordinate beyond ``bound``.

    Arrays that already are one pass through without a copy (never written).
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,):
        # every |v_i| <= |v|: a finite |v|^2 within bound^2 clears them all in one product (the rest: one by one)
        squared = value.dot(value)
        if squared < math.inf and squared <= bound * bound:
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
    return m, cfg, _Problem(chain, targets, link, orientation, ow, limits)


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
          minimum_rtol=LOOP_DEFAULTS["minimum_rtol"], pins=None, **method_options) -> IKResult:
    """Inverse kinematics: joint parameters ``q`` with ``f(q) = target``, starting from ``q0``.

    For a :class:`~course.kinematics.figure.Figure`, ``target`` is a dict of points and targets,
    ``pins`` the points held where they are and ``weights`` the targets' weights: see
    :func:`course.kinematics.figure_solve.solve_figure`.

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
    if type(chain) is not Chain and hasattr(chain, "_solve"):  # a figure: it knows its solver (no import circle)
        return chain._solve(target, q0, method=method, pins=() if pins is None else pins, weights=weights, tol=tol,
                            max_iter=max_iter, max_step=max_step, rcond=rcond, limits=limits, q_pref=q_pref,
                            link=link, orientation=orientation, record_history=record_history,
                            perturbation=perturbation, max_perturbations=max_perturbations, patience=patience,
                            progress_rtol=progress_rtol, max_halvings=max_halvings, minimum_rtol=minimum_rtol,
                            **method_options)
    if pins is not None:
        raise ValueError("pins need a course.Figure: a chain has one end point")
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
    history, on_step = [], None
    if record_history:
        E, J = problem.evaluate(q0)
        history, on_step = _recorder(q0, E, _singular_values(J) if m.kind == "jacobian" else None)
    ((_, q, err, iterations, code),) = _run(m, problem, q0[None], cfg, on_step)
    code = code if isinstance(code, int) else int(code[0])
    # (without a step, q is still the caller's q0)
    return _result(q if iterations else q.copy(), code == _CONVERGED, iterations, err, _REASON_OF_CODE[code],
                   tuple(history))


def _recorder(q0, E, s0):
    """``(history, on_step)``: a history that starts at ``q0`` (error ``|E|``, singular values ``s0``), and the
    loop's callback that appends a :class:`Step` after each step."""
    history = [Step(q0.copy(), _norms(E), np.zeros(len(q0)), (), s0)]

    def on_step(q, err, L, locked, s):
        clamped = () if locked is None else tuple(np.flatnonzero(locked).tolist())
        history.append(Step(q.copy(), err, L.copy(), clamped, None if s is None else np.array(s)))

    return history, on_step


def _result(q, success, iterations, error, reason, history) -> IKResult:
    """The :class:`IKResult` of a solve, made without the frozen dataclass's six ``object.__setattr__`` calls
    (a tenth of a 0-iteration solve); the fields are the loop's own, already of the right types."""
    result = object.__new__(IKResult)
    result.__dict__.update(q=q, success=success, iterations=iterations, error=error, reason=reason, history=history)
    return result


def solve_many(chain, targets, q0, method="pinv", *, tol=1e-6, max_iter=None, max_step=DEFAULT_MAX_STEP,
               rcond=1e-3, limits=True, q_pref=None, weights=None, link=None, orientation=None,
               orientation_weight=1.0, perturbation=LOOP_DEFAULTS["perturbation"],
               max_perturbations=LOOP_DEFAULTS["max_perturbations"], patience=LOOP_DEFAULTS["patience"],
               progress_rtol=LOOP_DEFAULTS["progress_rtol"], max_halvings=LOOP_DEFAULTS["max_halvings"],
               minimum_rtol=LOOP_DEFAULTS["minimum_rtol"], pins=None, **method_options) -> BatchResult:
    """:func:`solve` for many targets at once: the same loop, vectorised over the batch.

    A :class:`~course.kinematics.figure.Figure` takes a dict of points and ``(B, d)`` targets, with
    ``pins`` and ``weights`` as for :func:`solve`.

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
    if type(chain) is not Chain and hasattr(chain, "_solve_many"):  # a figure (see solve)
        return chain._solve_many(targets, q0, method=method, pins=() if pins is None else pins, weights=weights,
                                 tol=tol, max_iter=max_iter, max_step=max_step, rcond=rcond, limits=limits,
                                 q_pref=q_pref, link=link, orientation=orientation, perturbation=perturbation,
                                 max_perturbations=max_perturbations, patience=patience, progress_rtol=progress_rtol,
                                 max_halvings=max_halvings, minimum_rtol=minimum_rtol, **method_options)
    if pins is not None:
        raise ValueError("pins need a course.Figure: a chain has one end point")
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
