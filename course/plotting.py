"""Figures for the chapters: chains, targets, limits, workspaces, convergence, animations.

Every function draws on an axes it is given and returns the artists it made; none calls
``plt.show()``. 2D chains draw on ordinary axes, 3D chains on ``projection="3d"`` axes.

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
from matplotlib.patches import Arc, Ellipse

from ._validate import as_finite, as_q
from .geometry import box_corners, capsule_frame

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


def setup_axes(ax, chain, *, margin: float = 0.15, grid: bool = True):
    """Square axes around the chain's reach, labelled in world units.

    >>> import matplotlib.pyplot as plt
    >>> from course import planar_chain
    >>> fig, ax = plt.subplots(); setup_axes(ax, planar_chain([1, 1]))
    >>> [round(float(v), 6) for v in ax.get_xlim()]
    [-2.3, 2.3]
    >>> plt.close(fig)
    """
    r = chain.reach * (1.0 + margin)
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
    q = as_q(q, chain.n, batch=False)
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
    return ax.scatter(*[[v] for v in t], marker="X", s=size, color=color, zorder=5, label=label)


def draw_limits(ax, chain, q, *, radius: float | None = None, tol: float = 1e-9) -> list:
    """Draw each limited joint's allowed range as an arc (2D); joints sitting on a limit turn red.

    Returns the list of arc patches (one per limited joint).
    """
    if chain.dim != 2:
        raise ValueError("draw_limits draws arcs for 2D chains only")
    q = as_q(q, chain.n, batch=False)
    radius = radius if radius is not None else 0.25 * float(np.min(chain.lengths[chain.lengths > 0], initial=1.0))
    arcs = []
    for i, (lo, hi) in enumerate(chain.limits):
        if chain.joints[i].is_revolute and np.isfinite(lo) and np.isfinite(hi):
            arc = Arc((0.0, 0.0), 2 * radius, 2 * radius, color=LIMIT_COLOR, zorder=3)
            ax.add_patch(arc)
            arcs.append(arc)
    return update_limits(arcs, chain, q, tol=tol)  # places, orients and colours them


def draw_workspace(ax, chain, *, samples: int = 4000, seed: int = 0, color: str = "#999999", **kwargs):
    """Scatter the end points of random poses within the limits: the reachable workspace.

    Unlimited joints are sampled in [-pi, pi) (revolute) or [-1, 1] (prismatic).
    """
    rng = np.random.default_rng(seed)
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
    if chain.dim != 2:
        raise ValueError("draw_manipulability is for 2D chains")
    ell = Ellipse((0.0, 0.0), 0.0, 0.0, fill=False, color=color, lw=1.5, zorder=4)
    ax.add_patch(ell)
    return update_manipulability(ell, chain, q, scale=scale)


def plot_convergence(ax, results, *, labels=None, tol: float | None = None, log: bool = True):
    """Error per iteration for one IKResult (or a list of them), from their history.

    ``results`` may also be plain sequences of errors. Returns the line artists.
    """
    if not isinstance(results, (list, tuple)) or (results and np.isscalar(results[0])):
        results = [results]
    lines = []
    for k, r in enumerate(results):
        if hasattr(r, "history"):
            errors = [h.error for h in r.history] if r.history else [r.error]
        else:
            errors = list(np.asarray(r, dtype=float))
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


def animate(chain, Q, *, targets=None, interval: int = 40, trail: bool = True, ax=None, title=None):
    """A matplotlib animation of the chain through the poses ``Q`` (B, n), optionally with targets.

    Display it inline with ``HTML(anim.to_jshtml())``.
    """
    import matplotlib.pyplot as plt

    Q = as_q(Q, chain.n)
    if Q.ndim != 2:
        raise ValueError(f"Q must have shape (frames, {chain.n}), got {Q.shape}")
    if ax is None:
        fig = plt.figure(figsize=(5, 5))
        ax = fig.add_subplot(projection="3d" if chain.dim == 3 else None)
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
        T = as_finite(targets, "targets", shape=(Q.shape[0], chain.dim))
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


# -- in-place updates for interactive figures (course.widgets): set_data on existing artists ----------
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
    q = as_q(q, chain.n, batch=False)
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
        flags[: chain.n] = np.asarray(on_limit, dtype=bool)[: min(chain.n, npts)]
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
    t = as_finite(target, "target", shape=(None,))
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
    q = as_q(q, chain.n, batch=False)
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
    th = np.linspace(0.0, 2.0 * np.pi, int(segments) + 1)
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
        :func:`course.camera.project`; every drawn point must lie in front of the eye.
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
    from .camera import project

    if highlight and not isinstance(highlight[0], tuple):
        highlight = (tuple(highlight),)
    paths = [tuple(h) for h in highlight]
    if camera is not None:
        M, P, vp = camera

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
    E = np.asarray(E, dtype=float)
    out = {}
    for name, Ls in steps.items():
        Ls = np.asarray(Ls, dtype=float)
        sizes = np.degrees(np.linalg.norm(Ls, axis=1))
        residuals = np.array([np.linalg.norm(J @ L - E) for J, L in zip(jacobians, Ls, strict=True)])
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
