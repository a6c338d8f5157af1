"""Figures for the chapters: chains, targets, limits, workspaces, convergence, animations.

Every function draws on an axes it is given and returns the artists it made; none calls
``plt.show()``. 2D chains draw on ordinary axes, 3D chains on ``projection="3d"`` axes.

Arguments are checked before anything is drawn: axes that are not matplotlib axes, a chain
that is not a :class:`course.Chain`, colours matplotlib does not know, alphas outside
``[0, 1]``, negative or non-finite sizes and tolerances, counts that are not integers in
their range (``samples`` at most :data:`MAX_SAMPLES`), an empty ``Q`` are a ValueError or
TypeError naming the argument. Line widths and marker sizes are at most :data:`MAX_STYLE`
(points, points squared); ``interval`` at most :data:`MAX_INTERVAL` milliseconds.

>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import matplotlib.pyplot as plt
>>> from course import planar_chain
>>> fig, ax = plt.subplots()
>>> artists = draw_chain(ax, planar_chain([1, 1]), [0.3, 0.6])
>>> sorted(artists)
['joints', 'links']
>>> plt.close(fig)
"""

from __future__ import annotations

import numpy as np
from matplotlib import animation as mpl_animation
from matplotlib.colors import is_color_like
from matplotlib.patches import Arc, Ellipse

from course._validate import (
    _short,
    as_axes,
    as_camera,
    as_finite,
    as_flag,
    as_int,
    as_q,
    as_scalar,
    as_text,
    check_finite_result,
)
from course.kinematics.chain import MAX_MAGNITUDE, _as_chain
from course.maths.geometry import box_corners, capsule_frame

__all__ = [
    "draw_chain",
    "draw_target",
    "draw_limits",
    "draw_workspace",
    "draw_manipulability",
    "plot_convergence",
    "animate",
    "setup_axes",
    "update_chain",
    "update_target",
    "update_limits",
    "update_manipulability",
    "draw_frames",
    "primitive_outline",
    "draw_scene",
]

LINK_COLOR = "#1f5fa8"
JOINT_COLOR = "#222222"
TARGET_COLOR = "#d62728"
LIMIT_COLOR = "#2ca02c"
ON_LIMIT_COLOR = "#d62728"

#: Largest line width (points) or marker size (points squared) accepted.
MAX_STYLE = 1e6
#: Most random poses :func:`draw_workspace` draws.
MAX_SAMPLES = 10**6
#: Longest frame interval of :func:`animate`, in milliseconds (the largest GUI timer interval).
MAX_INTERVAL = 2**31 - 1


def _color(value, name: str):
    """``value`` if matplotlib knows it as a colour; a ValueError naming ``name``."""
    try:
        known = is_color_like(value)
    except (OverflowError, TypeError, ValueError):  # (r, g, b) with an integer too large for a float
        known = False
    if not known:
        raise ValueError(f"{name} must be a matplotlib colour ('red', '#1f5fa8', (r, g, b)), got {_short(value)}")
    return value


def _alpha(value, name: str = "alpha") -> float:
    return as_scalar(value, name, nonnegative=True, maximum=1.0)


def _size(value, name: str) -> float:
    """A line width or marker size: ``0 <= value <= MAX_STYLE``."""
    return as_scalar(value, name, nonnegative=True, maximum=MAX_STYLE)


def setup_axes(ax, chain, *, margin: float = 0.15, grid: bool = True):
    """Square axes around the chain's reach, labelled in world units.

    >>> import matplotlib.pyplot as plt
    >>> from course import planar_chain
    >>> fig, ax = plt.subplots(); setup_axes(ax, planar_chain([1, 1]))
    >>> [round(float(v), 6) for v in ax.get_xlim()]
    [-2.3, 2.3]
    >>> plt.close(fig)
    """
    chain = _as_chain(chain)
    ax = as_axes(ax, dim=chain.dim)
    r = float(check_finite_result(chain.reach * (1.0 + as_scalar(margin, "margin", nonnegative=True)),
                                  f"setup_axes(margin={margin})"))
    grid = as_flag(grid, "grid")
    cx, cy = chain.base[0, chain.dim], chain.base[1, chain.dim]
    ax.set_xlim(cx - r, cx + r)
    ax.set_ylim(cy - r, cy + r)
    if chain.dim == 3:
        cz = chain.base[2, 3]
        ax.set_zlim(cz - r, cz + r)
        ax.set_zlabel("z")
    else:
        ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if grid:
        ax.grid(True, alpha=0.3)


def draw_chain(
    ax,
    chain,
    q,
    *,
    color: str = LINK_COLOR,
    alpha: float = 1.0,
    linewidth: float = 4.0,
    joint_size: float = 40.0,
    label: str | None = None,
    show_end: bool = True,
    zorder: float = 2.0,
) -> dict:
    """Draw the links as a polyline and the joints as dots; returns ``{"links", "joints"}``.

    Parameters
    ----------
    ax : matplotlib axes (``projection="3d"`` for a 3D chain)
    chain : Chain
    q : (n,) array_like
        Joint parameters (radians, lengths).
    color, alpha, linewidth, joint_size, label
        Styling; pass ``alpha=0.3`` for a "ghost" pose.
    """
    chain = _as_chain(chain)
    ax = as_axes(ax, dim=chain.dim)
    q = as_q(q, chain.n, batch=False)
    color, alpha, label = _color(color, "color"), _alpha(alpha), as_text(label, "label", optional=True)
    linewidth, joint_size = _size(linewidth, "linewidth"), _size(joint_size, "joint_size")
    show_end, zorder = as_flag(show_end, "show_end"), as_scalar(zorder, "zorder")
    P = chain.joint_positions(q)
    coords = [P[:, k] for k in range(chain.dim)]
    (links,) = ax.plot(*coords, "-", color=color, lw=linewidth, alpha=alpha, label=label,
                       solid_capstyle="round", zorder=zorder)
    pts = P if show_end else P[:-1]
    if chain.dim == 3:
        joints = ax.scatter(*[pts[:, k] for k in range(3)], s=joint_size, color=JOINT_COLOR, alpha=alpha,
                            zorder=zorder + 0.1, depthshade=False)
    else:
        joints = ax.scatter(pts[:, 0], pts[:, 1], s=joint_size, color=JOINT_COLOR, alpha=alpha,
                            zorder=zorder + 0.1)
    return {"links": links, "joints": joints}


def draw_target(ax, target, *, color: str = TARGET_COLOR, size: float = 160.0, label: str | None = "target"):
    """Mark a target point with a cross; returns the scatter artist.

    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); a = draw_target(ax, [1, 1]); a.get_offsets().tolist()
    [[1.0, 1.0]]
    >>> plt.close(fig)
    """
    t = as_finite(target, "target", shape=(None,))
    if t.size not in (2, 3):
        raise ValueError(f"target must have 2 or 3 coordinates, got {t.size}")
    ax = as_axes(ax, dim=t.size, what="to draw a target of 3 coordinates")
    color, size, label = _color(color, "color"), _size(size, "size"), as_text(label, "label", optional=True)
    return ax.scatter(*[[v] for v in t], marker="X", s=size, color=color, zorder=5, label=label)


def draw_limits(ax, chain, q, *, radius: float | None = None, tol: float = 1e-9) -> list:
    """Draw each limited joint's allowed range as an arc (2D); joints sitting on a limit turn red.

    Returns the list of arc patches (one per limited joint).
    """
    chain = _as_chain(chain)
    if chain.dim != 2:
        raise ValueError("draw_limits draws arcs for 2D chains only")
    ax = as_axes(ax)
    q = as_q(q, chain.n, batch=False)
    tol = as_scalar(tol, "tol", nonnegative=True)
    radius = 0.25 * float(np.min(chain.lengths[chain.lengths > 0], initial=1.0)) if radius is None else \
        as_scalar(radius, "radius", positive=True, maximum=MAX_MAGNITUDE)
    arcs = []
    for i, (lo, hi) in enumerate(chain.limits):
        if chain.joints[i].is_revolute and np.isfinite(lo) and np.isfinite(hi):
            arc = Arc((0.0, 0.0), 2 * radius, 2 * radius, color=LIMIT_COLOR, zorder=3)
            ax.add_patch(arc)
            arcs.append(arc)
    return update_limits(arcs, chain, q, tol=tol)  # places, orients and colours them


def draw_workspace(ax, chain, *, samples: int = 4000, seed: int = 0, color: str = "#999999", **kwargs):
    """Scatter the end points of random poses within the limits: the reachable workspace.

    Unlimited joints are sampled in [-pi, pi) (revolute) or [-1, 1] (prismatic). ``samples``
    is 1 to :data:`MAX_SAMPLES`; ``seed`` an integer >= 0.
    """
    chain = _as_chain(chain)
    ax = as_axes(ax, dim=chain.dim)
    samples = as_int(samples, "samples", minimum=1, maximum=MAX_SAMPLES)
    rng = np.random.default_rng(as_int(seed, "seed"))
    color = _color(color, "color")
    lo = np.where(np.isfinite(chain.limits[:, 0]), chain.limits[:, 0], np.where(chain.revolute, -np.pi, -1.0))
    hi = np.where(np.isfinite(chain.limits[:, 1]), chain.limits[:, 1], np.where(chain.revolute, np.pi, 1.0))
    Q = rng.uniform(lo, hi, size=(samples, chain.n))
    P = chain.end_point(Q)
    kwargs.setdefault("s", 2)
    kwargs.setdefault("alpha", 0.3)
    return ax.scatter(*[P[:, k] for k in range(chain.dim)], color=color, zorder=0, **kwargs)


def draw_manipulability(ax, chain, q, *, scale: float = 0.3, color: str = "#9467bd"):
    """The manipulability ellipse of a 2D chain at the end point: axes U_i * s_i of J = U S V^T.

    A thin ellipse means the arm can hardly move in one direction: J is ill-conditioned.
    """
    chain = _as_chain(chain)
    if chain.dim != 2:
        raise ValueError("draw_manipulability is for 2D chains")
    ax, color = as_axes(ax), _color(color, "color")
    q, scale = as_q(q, chain.n, batch=False), _size(scale, "scale")
    ell = Ellipse((0.0, 0.0), 0.0, 0.0, fill=False, color=color, lw=1.5, zorder=4)
    ax.add_patch(ell)
    return update_manipulability(ell, chain, q, scale=scale)


def plot_convergence(ax, results, *, labels=None, tol: float | None = None, log: bool = True):
    """Error per iteration for one IKResult (or a list of them), from their history.

    ``results`` may also be plain sequences of errors (finite, >= 0). ``labels``: one string
    per result. Returns the line artists.
    """
    ax, log = as_axes(ax), as_flag(log, "log")
    tol = None if tol is None else as_scalar(tol, "tol", positive=True)
    if not isinstance(results, (list, tuple)) or (results and np.isscalar(results[0])):
        results = [results]
    curves = [_errors(r, f"results[{k}]") for k, r in enumerate(results)]
    if labels is not None and (isinstance(labels, str) or not isinstance(labels, (list, tuple)) or
                               len(labels) != len(results) or not all(isinstance(a, str) for a in labels)):
        raise ValueError(f"labels must be a list of {len(results)} strings (one per curve of results), "
                         f"got {_short(labels)}")
    lines = []
    for k, (r, errors) in enumerate(zip(results, curves, strict=True)):
        label = labels[k] if labels is not None else getattr(r, "method", None)
        (line,) = ax.plot(np.arange(len(errors)), errors, "-", lw=1.8, label=label)
        lines.append(line)
    if log:
        ax.set_yscale("log")
    if tol is not None:
        ax.axhline(tol, color="k", ls=":", lw=1, label="tol")
    ax.set_xlabel("iteration")
    ax.set_ylabel("|E| = |target - f(Q)|")
    ax.grid(True, which="both", alpha=0.3)
    if any(line.get_label() and not line.get_label().startswith("_") for line in lines) or tol is not None:
        ax.legend()
    return lines


def _errors(r, name: str):
    """The errors per iteration of an IKResult (its history) or of a sequence of errors (finite, >= 0)."""
    if hasattr(r, "history"):
        return [h.error for h in r.history] if r.history else [r.error]
    errors = as_finite(r, name, shape=(None,))
    if np.any(errors < 0):
        raise ValueError(f"{name} must be errors |E| >= 0, got {_short(errors.tolist())}")
    return errors


def animate(chain, Q, *, targets=None, interval: int = 40, trail: bool = True, ax=None, title=None):
    """A matplotlib animation of the chain through the poses ``Q`` (B, n), optionally with targets.

    Display it inline with ``HTML(anim.to_jshtml())``. ``interval`` is the time between frames,
    milliseconds, ``0 < interval <= MAX_INTERVAL``.
    """
    import matplotlib.pyplot as plt

    chain = _as_chain(chain)
    Q = as_q(Q, chain.n, "Q")
    if Q.ndim != 2 or Q.shape[0] == 0:
        raise ValueError(f"Q must have shape (frames, {chain.n}) with at least one frame, got {Q.shape}")
    interval = as_scalar(interval, "interval", positive=True, maximum=MAX_INTERVAL)
    trail, title = as_flag(trail, "trail"), as_text(title, "title", optional=True)
    if targets is not None:
        T = as_finite(targets, "targets", shape=(None, chain.dim))
        if T.shape[0] != Q.shape[0]:
            raise ValueError(f"targets must have one row per frame of Q ({Q.shape[0]}), got {T.shape[0]}")
    if ax is None:
        fig = plt.figure(figsize=(5, 5))
        ax = fig.add_subplot(projection="3d" if chain.dim == 3 else None)
    ax = as_axes(ax, dim=chain.dim)
    fig = ax.figure
    setup_axes(ax, chain)
    if title:
        ax.set_title(title)
    P = chain.joint_positions(Q)  # (frames, n+1, d)
    (links,) = ax.plot(*[P[0, :, k] for k in range(chain.dim)], "-o", color=LINK_COLOR, lw=4, ms=5)
    ends = P[:, -1, :]
    (path,) = ax.plot(*[ends[:1, k] for k in range(chain.dim)], "-", color="#ff7f0e", lw=1)
    tgt = None
    if targets is not None:
        (tgt,) = ax.plot(*[T[:1, k] for k in range(chain.dim)], "X", color=TARGET_COLOR, ms=10)

    def update(k):
        if chain.dim == 3:
            links.set_data_3d(*[P[k, :, j] for j in range(3)])
            if trail:
                path.set_data_3d(*[ends[: k + 1, j] for j in range(3)])
            if tgt is not None:
                tgt.set_data_3d(*[T[k : k + 1, j] for j in range(3)])
        else:
            links.set_data(P[k, :, 0], P[k, :, 1])
            if trail:
                path.set_data(ends[: k + 1, 0], ends[: k + 1, 1])
            if tgt is not None:
                tgt.set_data(T[k : k + 1, 0], T[k : k + 1, 1])
        return [a for a in (links, path, tgt) if a is not None]

    return mpl_animation.FuncAnimation(fig, update, frames=Q.shape[0], interval=interval, blit=False)


def draw_frames(ax, frames, *, scale: float = 0.25, alpha: float = 1.0) -> list:
    """Draw the axes of homogeneous frames: x in red, y in green (and z in blue in 3D).

    Parameters
    ----------
    ax : matplotlib axes (``projection="3d"`` for (4, 4) frames)
    frames : (k, d+1, d+1) array_like
        World frames, e.g. ``chain.frames(q)``.
    scale : float
        Length of each drawn axis, in world units.

    Returns
    -------
    list
        One quiver artist per axis direction.
    """
    F = as_finite(frames, "frames")
    if F.ndim == 2:
        F = F[None]
    if F.ndim != 3 or F.shape[1] != F.shape[2] or F.shape[1] not in (3, 4):
        raise ValueError(f"frames must have shape (k, 3, 3) or (k, 4, 4), got {F.shape}")
    d = F.shape[1] - 1
    ax = as_axes(ax, dim=d)
    scale, alpha = as_scalar(scale, "scale", nonnegative=True, maximum=MAX_MAGNITUDE), _alpha(alpha)
    origins = F[:, :d, d]
    artists = []
    for k, color in enumerate(("#d62728", "#2ca02c", "#1f77b4")[:d]):
        u = F[:, :d, k] * scale
        if d == 3:
            artists.append(ax.quiver(*origins.T, *u.T, color=color, alpha=alpha, linewidth=1.5))
        else:
            artists.append(ax.quiver(origins[:, 0], origins[:, 1], u[:, 0], u[:, 1], color=color, alpha=alpha,
                                     angles="xy", scale_units="xy", scale=1, width=0.006, zorder=4))
    return artists


# -- in-place updates for interactive figures (course.interactive.widgets): set_data on existing artists ----------
def update_chain(artists, chain, q, *, on_limit=None, joint_color: str = JOINT_COLOR,
                 limit_color: str = ON_LIMIT_COLOR) -> dict:
    """Move the artists of :func:`draw_chain` to the pose ``q`` without creating new ones.

    ``on_limit`` ``(n,)`` bool colours the joints sitting on a limit red. Returns ``artists``.

    >>> import matplotlib.pyplot as plt
    >>> from course import planar_chain
    >>> arm = planar_chain([1, 1]); fig, ax = plt.subplots()
    >>> a = update_chain(draw_chain(ax, arm, [0, 0]), arm, [np.pi / 2, 0])
    >>> np.round(a["links"].get_xydata(), 12).tolist()
    [[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]]
    >>> plt.close(fig)
    """
    chain = _as_chain(chain)
    if not (isinstance(artists, dict) and hasattr(artists.get("links"), "set_data") and
            hasattr(artists.get("joints"), "set_offsets")):
        raise TypeError(f"artists must be the dict draw_chain returned, got {_short(artists)}")
    q = as_q(q, chain.n, batch=False)
    if on_limit is not None:
        on_limit = as_finite(on_limit, "on_limit", shape=(chain.n,)) != 0
    joint_color, limit_color = _color(joint_color, "joint_color"), _color(limit_color, "limit_color")
    P = chain.joint_positions(q)
    links, joints = artists["links"], artists["joints"]
    npts = len(joints.get_offsets())
    pts = P[:npts]
    if chain.dim == 3:
        links.set_data_3d(P[:, 0], P[:, 1], P[:, 2])
        joints.set_offsets(pts[:, :2])  # a 3D scatter moves by its xy offsets, then its z
        joints.set_3d_properties(pts[:, 2], "z")
    else:
        links.set_data(P[:, 0], P[:, 1])
        joints.set_offsets(pts)
    if on_limit is not None:
        flags = np.zeros(npts, dtype=bool)
        flags[: chain.n] = on_limit[: min(chain.n, npts)]
        joints.set_facecolors([limit_color if f else joint_color for f in flags])
        joints.set_edgecolors([limit_color if f else joint_color for f in flags])
    return artists


def update_target(artist, target):
    """Move a marker made by :func:`draw_target` (or a one-point ``ax.plot`` line) to ``target``.

    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); a = update_target(draw_target(ax, [0, 0]), [1, 2])
    >>> a.get_offsets().tolist()
    [[1.0, 2.0]]
    >>> plt.close(fig)
    """
    if not (hasattr(artist, "set_data") or hasattr(artist, "set_offsets")):
        raise TypeError(f"artist must be the marker draw_target made (or a line), got {_short(artist)}")
    t = as_finite(target, "target", shape=(None,))
    if t.size not in (2, 3) or (t.size == 3 and not hasattr(artist, "set_3d_properties") and
                                not hasattr(artist, "set_data_3d")):
        raise ValueError(f"target must have 2 coordinates (3 for a marker on 3D axes), got {t.size}")
    if hasattr(artist, "set_data_3d") and t.size == 3:
        artist.set_data_3d([t[0]], [t[1]], [t[2]])
    elif hasattr(artist, "set_data"):
        artist.set_data([t[0]], [t[1]])
    elif t.size == 3:
        artist.set_offsets([t[:2]])
        artist.set_3d_properties([t[2]], "z")
    else:
        artist.set_offsets([t[:2]])
    return artist


def update_limits(arcs, chain, q, *, tol: float = 1e-9) -> list:
    """Move the arcs of :func:`draw_limits` with the pose ``q``; an arc turns red on its limit.

    >>> import matplotlib.pyplot as plt
    >>> from course import planar_chain
    >>> arm = planar_chain([1, 1], limits=[(-1, 1), (-1, 1)]); fig, ax = plt.subplots()
    >>> arcs = update_limits(draw_limits(ax, arm, [0, 0]), arm, [1, 0])
    >>> [a.get_edgecolor()[:3] == (0.8392156862745098, 0.15294117647058825, 0.1568627450980392) for a in arcs]
    [True, False]
    >>> plt.close(fig)
    """
    chain = _as_chain(chain)
    if isinstance(arcs, (str, bytes)) or not isinstance(arcs, (list, tuple)) or \
            not all(isinstance(a, Arc) for a in arcs):
        raise TypeError(f"arcs must be the list of arcs draw_limits returned, got {_short(arcs)}")
    q = as_q(q, chain.n, batch=False)
    tol = as_scalar(tol, "tol", nonnegative=True)
    frames = chain.frames(q)
    k = 0
    for i, (lo, hi) in enumerate(chain.limits):
        if not chain.joints[i].is_revolute or not (np.isfinite(lo) and np.isfinite(hi)):
            continue
        if k >= len(arcs):
            break
        F, arc = frames[i], arcs[k]
        k += 1
        sign = np.sign(chain.joints[i].axis[2])
        parent = np.degrees(np.arctan2(F[1, 0], F[0, 0]))
        arc.theta1, arc.theta2 = sorted((parent + sign * np.degrees(lo), parent + sign * np.degrees(hi)))
        arc.set_center((F[0, 2], F[1, 2]))
        on_limit = q[i] <= lo + tol or q[i] >= hi - tol
        arc.set_edgecolor(ON_LIMIT_COLOR if on_limit else LIMIT_COLOR)
        arc.set_linewidth(2.5 if on_limit else 1.5)
    return arcs


def update_manipulability(ellipse, chain, q, *, scale: float = 0.3):
    """Reshape the ellipse of :func:`draw_manipulability` for the pose ``q``; returns it."""
    chain = _as_chain(chain)
    if not isinstance(ellipse, Ellipse):
        raise TypeError(f"ellipse must be the Ellipse draw_manipulability made, got {_short(ellipse)}")
    scale = _size(scale, "scale")
    p, J = chain.end_point_and_jacobian(as_q(q, chain.n, batch=False))
    U, s, _ = np.linalg.svd(J)
    ellipse.set_center(p)
    ellipse.set_width(2 * scale * s[0])
    ellipse.set_height(2 * scale * (s[1] if s.size > 1 else 0.0))
    ellipse.set_angle(float(np.degrees(np.arctan2(U[1, 0], U[0, 0]))))
    return ellipse


# -- scenes of course.picking (chapter 10-selection, 11-dragging): outlines on 3D axes or as the camera sees them ----
SCENE_COLOR = "#555555"


def primitive_outline(primitive, *, segments: int = 24) -> list:
    """Polylines ``(k, 3)`` outlining a picking primitive in its node's coordinates.

    A sphere gives three great circles, a box its 12 edges, a capsule its axis, the circles at both
    ends and four lines along its side, a planar segment itself.

    >>> from course.picking import Box, Sphere
    >>> len(primitive_outline(Box([0, 0, 0], [1, 1, 1]))), primitive_outline(Sphere([0, 0, 0], 1))[0].shape
    (12, (25, 3))
    """
    th = np.linspace(0.0, 2.0 * np.pi, as_int(segments, "segments", minimum=3, maximum=10**5) + 1)
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    kind = getattr(primitive, "kind", "")
    if kind == "sphere":
        e = np.eye(3) * primitive.radius
        return [primitive.center + c * e[i] + s * e[j] for i, j in ((0, 1), (1, 2), (0, 2))]
    if kind == "box":
        return _box_edges(primitive.lo, primitive.hi)
    if kind == "capsule":
        a, b, r = primitive.a, primitive.b, primitive.radius
        _, u, v = capsule_frame(a, b)
        lines = [np.array([a, b])] + [p + r * (c * u + s * v) for p in (a, b)]
        return lines + [np.array([a, b]) + r * d for d in (u, -u, v, -v)]
    if kind == "segment2d":
        return [np.array([primitive.a, primitive.b])]
    raise TypeError(f"primitive must be a Sphere, Box, Capsule or Segment2D, got {type(primitive).__name__}")


def _box_edges(lo, hi):
    """The 12 edges (2, 3) of a box: pairs of corners whose indices differ by one bit."""
    corners = box_corners(lo, hi)
    return [corners[[a, b]] for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


def draw_scene(ax, root, *, camera=None, highlight=(), subtree: bool = True, bounds: int | None = None,
               color: str = SCENE_COLOR, highlight_color: str = TARGET_COLOR, linewidth: float = 1.0) -> list:
    """Draw a :class:`course.picking.Node` scene as outlines, in world coordinates or as a camera sees it.

    Parameters
    ----------
    ax : matplotlib axes
        ``projection="3d"`` axes to draw the world; 2D axes with ``camera``.
    root : Node
    camera : (modelview, projection, viewport), optional
        Draw what this camera sees, in window pixels (y from the bottom), with
        :func:`course.picking.camera.project`; every drawn point must lie in front of the eye.
    highlight : tuple or sequence of tuples
        Paths of node names (as ``Hit.path`` or ``HitRecord.names``); those nodes are drawn in
        ``highlight_color``, thicker, and everything below them too unless ``subtree`` is False.
    bounds : int, optional
        Also draw, dashed, the bounding box of every node at this depth (1: the root's children)
        as :func:`course.picking.pick` tests it (``node.bounds``, in the parent's coordinates, placed in the world).

    Returns
    -------
    list of Line2D
    """
    from course.picking.camera import project
    from course.picking.scene import Node

    ax = as_axes(ax, dim=2 if camera is not None else 3, what="to draw the world (with a camera, 2D axes)")
    if not isinstance(root, Node):
        raise TypeError(f"root must be a course.picking.Node, got {_short(root)}")
    paths = _paths(highlight)
    subtree = as_flag(subtree, "subtree")
    bounds = None if bounds is None else as_int(bounds, "bounds")
    color, highlight_color = _color(color, "color"), _color(highlight_color, "highlight_color")
    linewidth = _size(linewidth, "linewidth")
    if camera is not None:
        M, P, vp = as_camera(camera)

        def place(points):
            return project(points, M, P, vp)[:, :2]
    else:

        def place(points):
            return points

    def plot(points, **style):
        X = place(points)
        return ax.plot(*[X[:, k] for k in range(X.shape[1])], **style)[0]

    artists = []
    for path, W, node in root.walk():
        on = any((path[: len(h)] if subtree else path) == h for h in paths)
        style = dict(color=highlight_color if on else color, lw=2.0 * linewidth if on else linewidth)
        for prim in node.primitives:
            for line in primitive_outline(prim):
                artists.append(plot(line @ W[:3, :3].T + W[:3, 3], **style))
        if bounds is not None and len(path) == bounds + 1 and node.bounds is not None:
            Wp = W @ np.linalg.inv(node.transform)  # node.bounds is in its parent's coordinates
            for edge in _box_edges(*node.bounds):
                artists.append(plot(edge @ Wp[:3, :3].T + Wp[:3, 3], color="#9467bd", lw=0.8, ls="--"))
    if camera is not None:
        x0, y0, w, h = (float(v) for v in vp)
        ax.set_xlim(x0, x0 + w)
        ax.set_ylim(y0, y0 + h)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("xwin (pixels)")
        ax.set_ylabel("ywin (pixels)")
    else:
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        if hasattr(ax, "set_zlabel"):
            ax.set_zlabel("z")
    return artists


def _paths(highlight) -> list:
    """``highlight`` (one path of node names, or a sequence of paths) as a list of tuples."""
    ok = isinstance(highlight, (tuple, list))
    if ok and highlight and not isinstance(highlight[0], tuple):
        highlight = (tuple(highlight),)
    if not ok or not all(isinstance(h, tuple) and all(isinstance(n, str) for n in h) for h in highlight):
        raise TypeError(f"highlight must be a path (a tuple of node names) or a list of them, got {_short(highlight)}")
    return [tuple(h) for h in highlight]


def plot_step_study(axes, x, jacobians, E, steps, *, xlabel: str, mark: float | None = None) -> dict:
    """Two panels for steps ``L`` computed along a sequence of poses: ``|L|`` and the residual ``|J L - E|``.

    Parameters
    ----------
    axes : pair of matplotlib axes
        Left: the step size ``|L|`` in degrees (log-log); right: the residual (log x).
    x : (k,) array_like
        The abscissa of each pose (e.g. an elbow angle), decreasing towards the singularity:
        the x axes are inverted so that the singular pose is on the right.
    jacobians : sequence of k (m, n) arrays
    E : (m,) array_like
        The requested end-point motion, the same at every pose.
    steps : dict
        Name -> sequence of k steps ``(n,)``, one per pose, for the legend.
    xlabel : str
    mark : float, optional
        An abscissa to mark with a dotted vertical line (a threshold).

    Returns
    -------
    dict
        Name -> ``(sizes_deg (k,), residuals (k,))``, the plotted values.

    >>> import matplotlib.pyplot as plt
    >>> fig, axes = plt.subplots(1, 2)
    >>> Js = [np.array([[1.0, 0.0], [0.0, s]]) for s in (1.0, 0.1)]
    >>> out = plot_step_study(axes, [1.0, 0.1], Js, [0.0, 0.1], {"exact": [[0.0, 0.1], [0.0, 1.0]]}, xlabel="s")
    >>> [round(float(v), 3) for v in out["exact"][0]], out["exact"][1].tolist()
    ([5.73, 57.296], [0.0, 0.0])
    >>> plt.close(fig)
    """
    if not (isinstance(axes, (list, tuple, np.ndarray)) and len(axes) == 2):
        raise TypeError(f"axes must be a pair of matplotlib axes, got {_short(axes)}")
    axes = [as_axes(a, "axes") for a in axes]
    x = as_finite(x, "x", shape=(None,))
    E = as_finite(E, "E", shape=(None,))
    jacobians = as_finite(jacobians, "jacobians", shape=(None, None, None))
    if jacobians.shape[:2] != (x.size, E.size):
        raise ValueError(f"jacobians must be len(x) = {x.size} matrices of len(E) = {E.size} rows, "
                         f"got shape {jacobians.shape}")
    if not isinstance(steps, dict):
        raise TypeError(f"steps must be a dict name -> steps, got {_short(steps)}")
    xlabel = as_text(xlabel, "xlabel", optional=True)
    mark = None if mark is None else as_scalar(mark, "mark")
    out = {}
    for name, Ls in steps.items():
        Ls = as_finite(Ls, f"steps[{name!r}]", shape=(x.size, jacobians.shape[2]))
        sizes = np.degrees(np.linalg.norm(Ls, axis=1))
        residuals = np.array([np.linalg.norm(J @ L - E) for J, L in zip(jacobians, Ls, strict=True)])
        check_finite_result([sizes, residuals], f"plot_step_study(steps[{name!r}], ...)")
        axes[0].loglog(x, sizes, label=name)
        axes[1].semilogx(x, residuals, label=name)
        out[name] = (sizes, residuals)
    axes[0].set(xlabel=xlabel, ylabel="step |L| (deg)", title="the step")
    axes[1].set(xlabel=xlabel, ylabel="residual |J L - E|", title="what it leaves undone")
    for ax in axes:
        if mark is not None:
            ax.axvline(mark, color="gray", ls=":")
        if not ax.xaxis_inverted():
            ax.invert_xaxis()
        ax.legend(fontsize=8)
    return out


__all__ += ["plot_step_study"]
