"""What a playground draws: display lists in canvas pixels, the last step of the drag pipeline.

The state of a controller (pose, target, grabbed point) is placed on the screen with the
view's camera and :func:`course.picking.camera.project` (``gluProject``), then turned into a few
primitives in canvas pixels (CSS pixels from the TOP-left, as a browser canvas counts them).
The browser (``course/interactive/static/canvas.js``) only draws these lists; :mod:`course.interactive.canvas` draws
the same lists with matplotlib for the static figure. Nothing here imports matplotlib.

An item is a JSON-ready list; numbers are rounded to 0.1 pixel:

- ``["line", style, width, [x0, y0, x1, y1, ...]]``   a polyline (``width`` 0: the style's)
- ``["segs", style, width, [x0, y0, x1, y1, ...]]``   separate segments, two points each
- ``["poly", style, [x0, y0, ...]]``                  a filled polygon
- ``["dots", style, [x, y, r, ...]]``                 filled circles of radius ``r``
- ``["ring", style, width, [x, y, r, ...]]``          circles, outlined
- ``["cross", style, width, [x, y, half_size, ...]]`` an x-shaped mark (the target)
- ``["arc", style, width, [cx, cy, r, a0, a1]]``      a circular arc from angle a0 to a1 > a0
  (radians, measured as the canvas does: from +x towards +y, which points DOWN)
- ``["ellipse", style, width, [cx, cy, rx, ry, angle]]``
- ``["text", style, [x, y], "string"]``

``style`` names an entry of :data:`STYLES` (colour, width, alpha, dash, font).

>>> from course import planar_chain
>>> from course.interactive.controllers import DragController2D
>>> from course.interactive.views import PlaneView
>>> arm = planar_chain([1.0, 1.0])
>>> view = PlaneView.around(arm, size=(200, 200))
>>> ctl = DragController2D(arm, q0=[0.0, 0.0], camera=view.camera)
>>> items = chain_items_2d(ctl, view)
>>> [item[0] for item in items]
['line', 'dots', 'cross']
>>> items[0]                  # the links, from the base (centre of the canvas) to the end (x = 2)
['line', 'link', 0, [100.0, 100.0, 143.5, 100.0, 187.0, 100.0]]
"""

from __future__ import annotations

import numpy as np

from course.picking.camera import project

__all__ = ["STYLES", "Placer", "chain_items_2d", "chain_items_3d", "background_2d", "background_3d", "shifted",
           "nice_step", "workspace_points", "arc_points"]

LINK_COLOR = "#1f5fa8"  # the colours of course.plots.plotting, so the figures and the playgrounds agree
JOINT_COLOR = "#222222"
TARGET_COLOR = "#d62728"
LIMIT_COLOR = "#2ca02c"
GOAL_COLOR = "#ff7f0e"
GHOST_COLOR = "#7f7f7f"
ELLIPSE_COLOR = "#9467bd"

#: Drawing styles by name: ``stroke``/``fill`` colours, ``width`` (pixels), ``alpha``, ``dash``, ``font``.
STYLES = {
    "grid": {"stroke": "#e4e4e4", "width": 1},
    "grid_label": {"fill": "#777777", "font": "10px sans-serif"},
    "base": {"fill": "#555555"},
    "workspace": {"fill": "#b0b0b0", "alpha": 0.35},
    "ground": {"stroke": "#d0d0d0", "width": 1},
    "shadow": {"stroke": "#000000", "alpha": 0.12, "width": 5, "cap": "round"},
    "axis_x": {"stroke": "#d62728", "width": 2},
    "axis_y": {"stroke": "#2ca02c", "width": 2},
    "axis_z": {"stroke": "#1f77b4", "width": 2},
    "axis_label": {"fill": "#444444", "font": "11px sans-serif"},
    "link": {"stroke": LINK_COLOR, "width": 4, "cap": "round"},
    "joint": {"fill": JOINT_COLOR},
    "joint_on_limit": {"fill": TARGET_COLOR},
    "joint_axis": {"stroke": "#8c564b", "width": 2},
    "ghost": {"stroke": GHOST_COLOR, "alpha": 0.35, "width": 4, "cap": "round"},
    "ghost_joint": {"fill": GHOST_COLOR, "alpha": 0.35},
    "target": {"stroke": TARGET_COLOR, "width": 3},
    "goal": {"stroke": GOAL_COLOR, "width": 2},
    "limit": {"stroke": LIMIT_COLOR, "width": 1.5},
    "limit_on": {"stroke": TARGET_COLOR, "width": 2.5},
    "ellipse": {"stroke": ELLIPSE_COLOR, "width": 1.5},
}

JOINT_RADIUS_PX = 4.0
TARGET_SIZE_PX = 7.0
GOAL_RADIUS_PX = 7.0


def _r(values) -> list:
    """Round to 0.1 pixel and flatten, for a compact JSON list."""
    return np.round(np.asarray(values, dtype=float), 1).ravel().tolist()


class Placer:
    """World points -> canvas pixels with one camera: :func:`course.picking.camera.project`, then y flipped.

    :meth:`place` gives ``(k, 2)`` canvas pixels; :meth:`place_all` places several arrays with
    one projection and also gives each point's window depth ``zwin`` (0 near .. 1 far);
    :meth:`scale` gives pixels per world unit at each point (larger when near the eye).

    >>> from course.interactive.views import PlaneView
    >>> p = Placer(PlaneView([0.0, 0.0], 1.0, size=(100, 100)).camera())
    >>> p.place([[1.0, 1.0, 0.0]]).tolist(), p.scale([[0.0, 0.0, 0.0]]).tolist()
    ([[100.0, 0.0]], [50.0])
    """

    def __init__(self, camera):
        self.modelview, self.projection, self.viewport = camera
        self.height = float(self.viewport[3])

    @staticmethod
    def _as3(points) -> np.ndarray:
        P = np.asarray(points, dtype=float)
        P = P.reshape(-1, P.shape[-1])
        return P if P.shape[1] == 3 else np.hstack([P, np.zeros((len(P), 1))])  # 2D: the plane z = 0

    def place_all(self, *arrays):
        """``(pixels, depths)``: a list with one ``(k_i, 2)`` array of canvas pixels per input, and their ``zwin``."""
        pts = [self._as3(a) for a in arrays]
        win = project(np.vstack(pts), self.modelview, self.projection, self.viewport)
        win[:, 1] = self.height - win[:, 1]  # canvas y counts from the top
        cuts = np.cumsum([len(p) for p in pts])[:-1]
        return np.split(win[:, :2], cuts), np.split(win[:, 2], cuts)

    def place(self, points) -> np.ndarray:
        return self.place_all(points)[0][0]

    def scale(self, points) -> np.ndarray:
        P = self._as3(points)
        M, Pr = self.modelview, self.projection
        if abs(Pr[3, 3]) > 0.5:  # orthographic: the same everywhere
            return np.full(len(P), 0.5 * self.height * Pr[1, 1] * np.linalg.norm(M[1, :3]))
        w = -(P @ M[2, :3] + M[2, 3])  # distance in front of the eye along the view axis
        return 0.5 * self.height * Pr[1, 1] / np.maximum(w, 1e-9)


def nice_step(span: float, lines: int = 8) -> float:
    """A round grid step (1, 2 or 5 times a power of ten) giving about ``lines`` lines over ``span``.

    >>> nice_step(4.6), nice_step(46.0)
    (0.5, 5.0)
    """
    raw = span / max(lines, 1)
    k = 10.0 ** np.floor(np.log10(raw))
    return float(min((m * k for m in (1.0, 2.0, 5.0, 10.0)), key=lambda s: abs(np.log(s / raw))))


def workspace_points(chain, *, samples: int = 2000, seed: int = 0) -> np.ndarray:
    """End points of random poses within the limits (unlimited joints: [-pi, pi) or [-1, 1]), ``(samples, d)``.

    >>> from course import planar_chain
    >>> bool(np.all(np.linalg.norm(workspace_points(planar_chain([1.0, 1.0]), samples=50), axis=1) <= 2.0))
    True
    """
    rng = np.random.default_rng(seed)
    lim = chain.limits
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], np.where(chain.revolute, -np.pi, -1.0))
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], np.where(chain.revolute, np.pi, 1.0))
    return chain.end_point(rng.uniform(lo, hi, size=(int(samples), chain.n)))


def arc_points(center, axis, start, lo, hi, radius, *, segments: int = 12) -> np.ndarray:
    """Points ``(segments + 1, 3)`` of the arc of ``radius`` about ``axis`` through ``center``, angles lo..hi.

    Angle 0 is the direction ``start`` (made perpendicular to ``axis``); positive angles turn
    about ``axis`` by the right-hand rule, as a revolute joint does.

    >>> arc_points([0, 0, 0], [0, 0, 1], [1, 0, 0], 0.0, np.pi / 2, 1.0, segments=2).round(6).tolist()
    [[1.0, 0.0, 0.0], [0.707107, 0.707107, 0.0], [0.0, 1.0, 0.0]]
    """
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    e1 = np.asarray(start, dtype=float) - np.dot(start, a) * a
    if np.linalg.norm(e1) < 1e-9:  # start along the axis: any perpendicular will do
        e1 = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    t = np.linspace(lo, hi, int(segments) + 1)[:, None]
    return np.asarray(center, dtype=float) + radius * (np.cos(t) * e1 + np.sin(t) * e2)


def _limited(chain):
    """Indices of the revolute joints with both limits finite."""
    return [i for i, (lo, hi) in enumerate(chain.limits)
            if chain.joints[i].is_revolute and np.isfinite(lo) and np.isfinite(hi)]


def _limit_radius(chain) -> float:
    lengths = chain.lengths[chain.lengths > 0]
    return 0.25 * float(np.min(lengths, initial=1.0)) if lengths.size else 0.25


def _readout_state(ctl):
    """Joints on a limit (only when limits are on) and whether the grabbed point's goal is to be marked."""
    on_limit = ctl.on_limit() if ctl.limits else np.zeros(ctl.chain.n, dtype=bool)
    goal = ctl.goal if (ctl.grab is not None and ctl.grab.kind == "link" and ctl.goal is not None) else None
    return on_limit, goal


# --------------------------------------------------------------------------------------------- 2D
def background_2d(view, *, workspace=None) -> list:
    """The still part of a 2D playground: grid lines every :func:`nice_step`, their labels, the workspace."""
    left, right, bottom, top = view.extent()
    place = Placer(view.camera()).place
    step = nice_step(max(right - left, top - bottom))
    xs = np.arange(np.ceil(left / step), np.floor(right / step) + 1) * step
    ys = np.arange(np.ceil(bottom / step), np.floor(top / step) + 1) * step
    ends = [[[x, bottom], [x, top]] for x in xs] + [[[left, y], [right, y]] for y in ys]
    items = [["segs", "grid", 0, _r(place(np.reshape(ends, (-1, 2))))]]
    if workspace is not None and len(workspace):
        px = place(workspace)
        items.append(["dots", "workspace", _r(np.c_[px, np.full(len(px), 1.2)])])
    w, h = view.size
    for x in xs:
        items.append(["text", "grid_label", _r([place([[x, 0.0]])[0, 0] + 2, h - 3]), f"{x:g}"])
    for y in ys:
        items.append(["text", "grid_label", _r([2, place([[0.0, y]])[0, 1] - 2]), f"{y:g}"])
    return items


def _chain_2d(items, px, line_style, joint_style, on_limit=None):
    items.append(["line", line_style, 0, _r(px)])
    dots = np.hstack([px, np.full((len(px), 1), JOINT_RADIUS_PX)])
    if on_limit is None or not on_limit.any():
        items.append(["dots", joint_style, _r(dots)])
        return
    red = np.r_[on_limit, False]  # the end point has no limit
    items.append(["dots", joint_style, _r(dots[~red])])
    items.append(["dots", "joint_on_limit", _r(dots[red])])


def chain_items_2d(ctl, view, *, show_limits: bool = True, show_manipulability: bool = False,
                   manipulability_scale: float = 0.3) -> list:
    """The moving part of a 2D playground: Qpref ghost, limit arcs, ellipse, arm, target, pulled point.

    Every point is placed by one :func:`course.picking.camera.project` call.
    """
    chain, q = ctl.chain, ctl.q
    placer = Placer(view.camera())
    ppu = float(placer.scale([[0.0, 0.0]])[0])
    on_limit, goal = _readout_state(ctl)
    ghost = chain.joint_positions(ctl.q_pref) if ctl.q_pref is not None else np.zeros((0, 2))
    arcs = _limited(chain) if (show_limits and ctl.limits) else []
    frames = chain.frames(q) if arcs else None
    centers = frames[arcs, :2, 2] if arcs else np.zeros((0, 2))
    if show_manipulability:
        p_end, J = chain.end_point_and_jacobian(q)
    marks = [ctl.target, goal if goal is not None else ctl.target, p_end if show_manipulability else ctl.target]
    (arm_px, ghost_px, centers_px, marks_px), _ = placer.place_all(chain.joint_positions(q), ghost, centers, marks)
    items = []
    if len(ghost_px):
        _chain_2d(items, ghost_px, "ghost", "ghost_joint")
    r = _limit_radius(chain) * ppu
    for k, i in enumerate(arcs):
        lo, hi = chain.limits[i]
        F = frames[i]
        sign = np.sign(chain.joints[i].axis[2]) or 1.0
        parent = np.arctan2(F[1, 0], F[0, 0])
        a0, a1 = sorted((parent + sign * lo, parent + sign * hi))
        c = centers_px[k]
        # the canvas counts angles towards +y, which points down: world angle a is canvas angle -a
        items.append(["arc", "limit_on" if on_limit[i] else "limit", 0, _r([c[0], c[1], r, -a1, -a0])])
    if show_manipulability:
        U, s, _ = np.linalg.svd(J)
        s1 = s[1] if s.size > 1 else 0.0
        c = marks_px[2]
        items.append(["ellipse", "ellipse", 0, _r([c[0], c[1], manipulability_scale * s[0] * ppu,
                                                   manipulability_scale * s1 * ppu, -np.arctan2(U[1, 0], U[0, 0])])])
    _chain_2d(items, arm_px, "link", "joint", on_limit)
    items.append(["cross", "target", 0, _r([*marks_px[0], TARGET_SIZE_PX])])
    if goal is not None:
        items.append(["ring", "goal", 0, _r([*marks_px[1], GOAL_RADIUS_PX])])
    return items


# --------------------------------------------------------------------------------------------- 3D
def background_3d(view, *, ground_z: float = 0.0) -> list:
    """The ground grid (plane z = ``ground_z``) around the view's centre, the base and the world axes."""
    placer = Placer(view.camera())
    c, R = view.center, view.radius
    half = R / np.sqrt(2.0)  # the grid's corners stay inside the ball the camera keeps in front of it
    step = nice_step(2 * half, lines=8)
    ticks = np.arange(np.ceil((-half) / step), np.floor(half / step) + 1) * step
    ends = []
    for t in ticks:
        ends += [[c[0] + t, c[1] - half, ground_z], [c[0] + t, c[1] + half, ground_z],
                 [c[0] - half, c[1] + t, ground_z], [c[0] + half, c[1] + t, ground_z]]
    items = [["segs", "ground", 0, _r(placer.place(ends))]]
    th = np.linspace(0.0, 2 * np.pi, 20, endpoint=False)
    disc = np.c_[c[0] + 0.06 * R * np.cos(th), c[1] + 0.06 * R * np.sin(th), np.full(th.size, ground_z)]
    items.append(["poly", "base", _r(placer.place(disc))])
    o = np.array([c[0], c[1], ground_z])
    for k, name in enumerate("xyz"):
        tip = o + 0.22 * R * np.eye(3)[k]
        items.append(["line", f"axis_{name}", 0, _r(placer.place([o, tip]))])
        items.append(["text", "axis_label", _r(placer.place([o + 0.27 * R * np.eye(3)[k]])[0]), name])
    return items


def _ellipsoid_rings(center, J, scale, segments=32):
    """The three principal ellipses of the manipulability ellipsoid ``{J u : |u| <= 1}`` (scaled)."""
    U, s, _ = np.linalg.svd(J)
    s = np.r_[s, np.zeros(3 - s.size)]
    t = np.linspace(0.0, 2 * np.pi, segments + 1)[:, None]
    axes = U * (scale * s)  # columns: the semi-axes
    return [center + np.cos(t) * axes[:, a] + np.sin(t) * axes[:, b] for a, b in ((0, 1), (1, 2), (0, 2))]


def chain_items_3d(ctl, view, *, show_limits: bool = True, show_manipulability: bool = False,
                   manipulability_scale: float = 0.3, ground_z: float = 0.0, link_width: float = 0.035) -> list:
    """The moving part of a 3D playground, far things first so near ones cover them (no depth buffer).

    Links get thicker and joints bigger when nearer the eye (``link_width`` is in units of the
    view's radius); each joint shows its axis; the arm's shadow on the ground, the limit arcs
    (in the plane each joint turns in) and the manipulability ellipsoid's principal ellipses.
    Every point is placed by one :func:`course.picking.camera.project` call.
    """
    chain, q = ctl.chain, ctl.q
    placer = Placer(view.camera())
    R = view.radius
    P = chain.joint_positions(q)
    frames = chain.frames(q)
    on_limit, goal = _readout_state(ctl)
    n = chain.n
    shadow = P.copy()
    shadow[:, 2] = ground_z
    ghost = chain.joint_positions(ctl.q_pref) if ctl.q_pref is not None else np.zeros((0, 3))
    rings = []
    if show_manipulability:
        p_end, J = chain.end_point_and_jacobian(q)
        rings = _ellipsoid_rings(p_end, J, manipulability_scale)
    world_axes = np.einsum("nij,nj->ni", frames[:n, :3, :3], np.array([j.axis for j in chain.joints]))
    revolute = np.array([j.is_revolute for j in chain.joints], dtype=bool)
    half = 0.09 * R
    axis_ends = np.hstack([P[:n] - half * world_axes, P[:n] + half * world_axes]).reshape(-1, 3)
    limited = _limited(chain) if (show_limits and ctl.limits) else []
    arc_radius = 0.5 * _limit_radius(chain) + 0.04 * R
    arcs = [arc_points(P[i], world_axes[i], frames[i, :3, 0], *chain.limits[i], arc_radius) for i in limited]
    marks = np.array([ctl.target, goal if goal is not None else ctl.target])
    (P_px, shadow_px, ghost_px, axes_px, marks_px, *rest_px), (P_z, _, _, axes_z, marks_z, *rest_z) = \
        placer.place_all(P, shadow, ghost, axis_ends, marks, *arcs, *rings)
    arcs_px, arcs_z, rings_px = rest_px[:len(arcs)], rest_z[:len(arcs)], rest_px[len(arcs):]
    scale = placer.scale(np.vstack([P, marks[:1], view.center[None]]))

    under = [["line", "shadow", 0, _r(shadow_px)]]  # drawn first, in this order
    if len(ghost_px):
        under.append(["line", "ghost", 0, _r(ghost_px)])
    under += [["line", "ellipse", 0, _r(px)] for px in rings_px]
    layered = []  # (depth, item), drawn far first
    for i in range(n):
        if np.linalg.norm(P[i + 1] - P[i]) < 1e-12:
            continue
        width = float(np.clip(link_width * R * 0.5 * (scale[i] + scale[i + 1]), 2.0, 16.0))
        layered.append((0.5 * (P_z[i] + P_z[i + 1]), ["line", "link", round(width, 1), _r(P_px[i:i + 2])]))
    for i in range(n + 1):
        r = float(np.clip(0.9 * link_width * R * scale[i], 3.0, 12.0))
        style = "joint_on_limit" if i < n and on_limit[i] else "joint"
        layered.append((P_z[i], ["dots", style, _r([P_px[i, 0], P_px[i, 1], r])]))
    for i in np.flatnonzero(revolute):
        layered.append((0.5 * (axes_z[2 * i] + axes_z[2 * i + 1]), ["line", "joint_axis", 0,
                                                                   _r(axes_px[2 * i:2 * i + 2])]))
    for k, i in enumerate(limited):
        layered.append((float(np.mean(arcs_z[k])), ["line", "limit_on" if on_limit[i] else "limit", 0,
                                                    _r(arcs_px[k])]))
    size = float(np.clip(TARGET_SIZE_PX * scale[n + 1] / scale[n + 2], 4.0, 12.0))
    layered.append((marks_z[0], ["cross", "target", 0, _r([marks_px[0, 0], marks_px[0, 1], size])]))
    if goal is not None:
        layered.append((marks_z[1], ["ring", "goal", 0, _r([marks_px[1, 0], marks_px[1, 1], GOAL_RADIUS_PX])]))
    order = sorted(range(len(layered)), key=lambda k: -layered[k][0])  # far first; ties keep the order above
    return under + [layered[k][1] for k in order]


def shifted(items, dx: float, dy: float = 0.0) -> list:
    """The display list ``items`` moved by ``(dx, dy)`` canvas pixels (another panel of a wider canvas).

    >>> shifted([["line", "link", 0, [1, 2, 3, 4]], ["dots", "joint", [1, 2, 4]], ["text", "t", [5, 6], "a"]], 10)
    [['line', 'link', 0, [11.0, 2.0, 13.0, 4.0]], ['dots', 'joint', [11.0, 2.0, 4.0]], ['text', 't', [15.0, 6.0], 'a']]
    """
    out = []
    for item in items:
        kind = item[0]
        at = 2 if kind in ("poly", "dots", "text") else 3
        p = np.asarray(item[at], dtype=float).copy()
        stride = {"line": 2, "segs": 2, "poly": 2, "text": 2, "dots": 3, "ring": 3, "cross": 3}.get(kind)
        if stride is None:  # arc, ellipse: one centre first
            p[0] += dx
            p[1] += dy
        else:
            p[0::stride] += dx
            p[1::stride] += dy
        out.append([*item[:at], _r(p), *item[at + 1:]])
    return out
