"""Animation by inverse kinematics: keyframes interpolated into a target per frame, solved frame by frame.

The lecture's *animation d'un modèle*, as chapter 12 builds it: the animator places a few
keyframes, straight lines between them give one target per frame (:func:`interpolate_keys`),
and every frame is solved starting from the previous frame's pose (:func:`follow_path`, the
chapter's ``follow``). Starting each frame from a fixed pose or a random one instead finds a
correct pose for every frame and an animation that jumps between solution branches:
:func:`joint_jumps` measures it, as the largest joint change between two frames.

>>> from course import planar_chain
>>> arm = planar_chain([1.0, 0.8, 0.6])
>>> targets = interpolate_keys([[1.9, 0.6], [1.3, -0.9], [0.7, 0.2]], 4)
>>> targets.shape
(9, 2)
>>> run = follow_path(arm, targets, [0.0, 0.0, 0.0])          # start="previous"
>>> bool(run.success.all()), bool(joint_jumps(run.q).max() < 30)
(True, True)
"""

from __future__ import annotations

import numpy as np

from course._validate import _short, as_finite, as_flag, as_int, as_q, check_magnitude
from course.kinematics.chain import Chain
from course.kinematics.solvers import MAX_DISTANCE, BatchResult, solve, solve_many
from course.maths.transforms import wrap_angle

__all__ = ["STARTS", "MAX_PATH_FRAMES", "interpolate_keys", "random_starts", "follow_path", "joint_jumps"]

#: Where each frame's solve starts: the previous frame's pose, ``q0`` every frame, a random pose every frame.
STARTS = ("previous", "fixed", "random")
#: Most frames :func:`interpolate_keys` makes.
MAX_PATH_FRAMES = 1_000_000


def interpolate_keys(keys, frames_per_key: int, *, closed: bool = False) -> np.ndarray:
    """One target per frame: ``frames_per_key`` frames from each keyframe to the next, in straight lines.

    Parameters
    ----------
    keys : (K, d) array_like
        The keyframes, K >= 2 (K >= 1 when ``closed``), in world coordinates.
    frames_per_key : int
        Frames from one key to the next, >= 1; frame ``k * frames_per_key`` is key ``k``.
    closed : bool
        Go back from the last key to the first (a loop).

    Returns
    -------
    (F, d) ndarray
        ``F = frames_per_key * (K - 1) + 1`` frames (``K`` segments instead of ``K - 1`` when
        ``closed``); the last frame is the last key (the first one again when ``closed``).

    >>> interpolate_keys([[0.0, 0.0], [1.0, 2.0]], 2).tolist()
    [[0.0, 0.0], [0.5, 1.0], [1.0, 2.0]]
    >>> interpolate_keys([[0.0, 0.0], [1.0, 0.0]], 1, closed=True).tolist()
    [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]
    """
    keys = as_finite(keys, "keys", shape=(None, None))
    check_magnitude(keys, "keys", MAX_DISTANCE)
    n = as_int(frames_per_key, "frames_per_key", minimum=1)
    closed = as_flag(closed, "closed")
    if len(keys) < (1 if closed else 2):
        raise ValueError(f"keys must have at least {1 if closed else 2} rows (keyframes), got shape {keys.shape}")
    if closed:
        keys = np.vstack([keys, keys[:1]])
    if n * (len(keys) - 1) + 1 > MAX_PATH_FRAMES:
        raise ValueError(f"frames_per_key * (number of segments) + 1 must be at most {MAX_PATH_FRAMES} frames, got "
                         f"frames_per_key={n} for {len(keys) - 1} segments")
    t = np.arange(n * (len(keys) - 1) + 1) / n  # in keys: frame k * n is key k
    return np.column_stack([np.interp(t, np.arange(len(keys)), keys[:, k]) for k in range(keys.shape[1])])


def random_starts(chain, frames: int, seed=0) -> np.ndarray:
    """``(frames, n)`` random poses, drawn as chapter 12 draws them: uniform in [-pi, pi) for each joint.

    A joint with finite limits is drawn within them instead (a prismatic joint without limits
    in [-1, 1]), so a solve that honours the limits can start there. ``seed`` is an integer
    or a ``numpy.random.Generator``.

    >>> from course import planar_chain
    >>> a = random_starts(planar_chain([1.0, 1.0]), 3, seed=0)
    >>> bool(np.array_equal(a, np.random.default_rng(0).uniform(-np.pi, np.pi, (3, 2))))
    True
    """
    if not isinstance(chain, Chain):
        raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
    frames = as_int(frames, "frames")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(as_int(seed, "seed"))
    lim = chain.limits
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], np.where(chain.revolute, -np.pi, -1.0))
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], np.where(chain.revolute, np.pi, 1.0))
    return rng.uniform(lo, hi, size=(frames, chain.n))


def follow_path(chain, targets, q0, *, start: str = "previous", method: str = "pinv", seed=0,
                **solve_options) -> BatchResult:
    """Solve every frame of an animation, each frame starting from the previous frame's pose (or not).

    Parameters
    ----------
    chain : Chain
    targets : (F, d) array_like
        One target per frame (:func:`interpolate_keys`).
    q0 : (n,) array_like
        The pose before the first frame (radians, lengths): the first frame starts there.
    start : str
        ``"previous"``: each frame starts from the pose found for the previous frame (the
        lecture's *start with previous Q*; a loop, frame k needs frame k - 1); ``"fixed"``: every
        frame starts from ``q0``; ``"random"``: every frame from a pose of :func:`random_starts`
        (``seed``). The last two are independent solves, done at once by :func:`solve_many`.
    method : str
        A key of :data:`course.kinematics.solvers.METHODS`.
    seed : int or numpy.random.Generator
        For ``start="random"``.
    **solve_options
        Passed to :func:`solve` / :func:`solve_many` (``tol``, ``max_step``, ``limits``, ...).

    Returns
    -------
    BatchResult
        One row per frame: ``q (F, n)``, ``success``, ``iterations``, ``error``, ``reason``.

    >>> from course import planar_chain
    >>> arm = planar_chain([1.0, 1.0])
    >>> run = follow_path(arm, [[1.5, 0.2], [1.5, 0.3]], [0.3, 0.3], start="fixed")
    >>> run.q.shape, run.success.tolist()
    ((2, 2), [True, True])
    """
    if not isinstance(chain, Chain):
        raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
    if not isinstance(start, str) or start not in STARTS:
        raise ValueError(f"start must be one of {list(STARTS)}, got {_short(start)}")
    targets = as_finite(targets, "targets", shape=(None, chain.dim))
    q0 = as_q(q0, chain.n, "q0", batch=False)
    if start == "fixed":
        return solve_many(chain, targets, q0, method=method, **solve_options)
    if start == "random":
        return solve_many(chain, targets, random_starts(chain, len(targets), seed), method=method, **solve_options)
    F = len(targets)
    Q, success, iterations, error = np.empty((F, chain.n)), np.zeros(F, bool), np.zeros(F, int), np.zeros(F)
    reason = np.empty(F, dtype=object)
    q = q0
    for k in range(F):
        res = solve(chain, targets[k], q, method=method, record_history=False, **solve_options)
        q = Q[k] = res.q
        success[k], iterations[k], error[k], reason[k] = res.success, res.iterations, res.error, res.reason
    if F == 0:  # the options are still checked, as solve_many checks them on an empty batch
        solve_many(chain, targets, q0, method=method, **solve_options)
    return BatchResult(q=Q, success=success, iterations=iterations, error=error, reason=reason)


def joint_jumps(Q) -> np.ndarray:
    """The largest joint change between consecutive frames, DEGREES, angle differences wrapped to [-180, 180].

    Chapter 12's ``jumps``: ``Q`` is ``(F, n)`` joint angles (radians); give only the columns of
    revolute joints (``Q[:, chain.revolute]``) for a chain with prismatic ones. Returns ``(F - 1,)``
    (zeros where ``Q`` has no column).

    >>> joint_jumps([[0.0, 0.0], [0.1, -0.2], [2 * np.pi + 0.1, -0.2]]).round(3).tolist()
    [11.459, 0.0]
    """
    Q = as_finite(Q, "Q", shape=(None, None))
    if Q.shape[1] == 0 or len(Q) < 2:
        return np.zeros(max(len(Q) - 1, 0))
    return np.degrees(np.abs(wrap_angle(np.diff(Q, axis=0))).max(axis=1))
