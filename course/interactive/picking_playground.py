"""Selection you can click: pick in a hierarchical scene with the mouse, and see how the pick was made.

``PickingPlayground(scene, camera=camera)`` shows a :class:`course.picking.Node` scene (or
``PickingPlayground(chain)``: the links of an arm as capsules) on the geometry canvas of the
playgrounds. A click casts the ray through the pixel (``ray_through_pixel``) and picks:

- the primitive hit is drawn in red, the other nodes on its path in the hierarchy in orange,
  and the hierarchy is listed beside the canvas with the path marked;
- the bounding boxes are drawn as ``pick`` used them (:func:`course.interactive.pick_trace.trace_pick`):
  green where the ray went in, purple where it missed (the subtree below was skipped), grey
  where they were never tested, with the counts in the readout;
- in 3D the ray itself is drawn; drag empty space to turn the view and see it from the side;
- the "GL_SELECT" toggle shows the emulation of OpenGL's selection mode for the same click
  (:func:`course.picking.select`): the pick region (``gluPickMatrix``'s ``dx`` x ``dy`` pixels,
  a thin pyramid once the view is turned) and the hit records, name stack and zmin/zmax.

Without a live front end it shows a still picture of the last click (``click(x, y)``), like
the playgrounds. All the work is in Python (:class:`course.interactive.pick_controller.PickController`).

>>> from course.picking import Node, Sphere, look_at, perspective
>>> scene = Node("scene", None, [], [Node("ball", None, [Sphere([0, 0, 0], 1)])])
>>> camera = (look_at([0, -5, 2], [0, 0, 0], [0, 0, 1]), perspective(40, 4 / 3, 1, 10), (0, 0, 400, 300))
>>> pp = PickingPlayground(scene, camera=camera)
>>> pp.click(200, 150).trace.hit.path          # window pixels, y from the bottom (as OpenGL)
('scene', 'ball')
>>> pp.readout_text().split(" | ")[1]
'hit scene > ball (sphere 0) at t = 3.39'
"""

from __future__ import annotations

import html

import numpy as np

from course._validate import as_camera, as_flag, as_pixel, as_q
from course.interactive import display
from course.interactive.pick_controller import PickController
from course.interactive.views import OrbitView, PlaneView
from course.interactive.widgets import _CanvasApp, canvas_size
from course.kinematics.chain import Chain
from course.picking import Node, chain_scene, unproject

__all__ = ["PickingPlayground", "PICK_STYLES"]

#: The playgrounds' styles plus those of a pick.
PICK_STYLES = {
    **display.STYLES,
    "scene": {"stroke": "#6b6b6b", "width": 1},
    "path": {"stroke": "#ff7f0e", "width": 2},
    "hit": {"stroke": "#d62728", "width": 3},
    "selected": {"stroke": "#1f77b4", "width": 2.5},
    "box_hit": {"stroke": "#2ca02c", "width": 1, "dash": [5, 3]},
    "box_missed": {"stroke": "#9467bd", "width": 1, "dash": [5, 3]},  # purple: orange is the path
    "box_skipped": {"stroke": "#c8c8c8", "width": 1, "dash": [2, 3]},
    "ray": {"stroke": "#d62728", "width": 1.5},
    "eye": {"fill": "#111111"},
    "hit_point": {"fill": "#d62728"},
    "region": {"stroke": "#1f77b4", "width": 1.5, "dash": [4, 2]},
}
_BOX_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


def _box_corners(lo, hi):
    return np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(3, -1).T  # index = 4x + 2y + z


def _name(path) -> str:
    return " > ".join(map(str, path))


class PickingPlayground(_CanvasApp):
    """Click to pick in a scene (2D or 3D); see the ray, the hit, the path, the boxes and GL_SELECT.

    Parameters
    ----------
    scene_or_chain : Node or Chain
        A hierarchical scene, or a chain whose links become capsules (``chain_scene``).
    camera : (modelview, projection, viewport), optional
        The 3D camera to start with (a ``gluPerspective`` projection, viewport at (0, 0)); the
        canvas gets the viewport's size. Without it, 3D scenes are seen from an orbit around
        their bounding box and 2D ones (chains in the plane, or scenes flat in z) from above.
    q, radius
        For a chain: the pose (zeros by default) and the capsules' radius (0.06 * reach).
    region : (2,) floats
        ``dx, dy`` of GL_SELECT's pick region, pixels (as ``gluPickMatrix``).
    show_boxes, show_select : bool
        Draw the bounding boxes; show the GL_SELECT emulation (a toggle in the live version).
    figsize, dpi, interactive, title
        As for :class:`course.interactive.widgets.Playground`.
    """

    def __init__(self, scene_or_chain, *, camera=None, q=None, radius=None, region=(5.0, 5.0), show_boxes=True,
                 show_select=False, figsize=(5.0, 5.0), dpi=100, interactive=None, title=None):
        if camera is not None:
            as_camera(camera)  # checked; the view keeps the caller's matrices
        if isinstance(scene_or_chain, Chain):
            chain = scene_or_chain
            q = np.zeros(chain.n) if q is None else as_q(q, chain.n, batch=False)
            scene = chain_scene(chain, q, 0.06 * chain.reach if radius is None else radius)
            dim = chain.dim
        elif isinstance(scene_or_chain, Node):
            scene = scene_or_chain
            if scene.bounds is None:
                raise ValueError("scene_or_chain holds no primitive: there is nothing to pick")
            lo, hi = scene.bounds
            dim = 2 if camera is None and hi[2] - lo[2] < 1e-6 else 3
        else:
            raise TypeError(f"scene_or_chain must be a course.picking.Node or a course.Chain, "
                            f"got {type(scene_or_chain).__name__}")
        lo, hi = scene.bounds
        center, half = (lo + hi) / 2, (hi - lo) / 2
        self.scene, self.dim = scene, dim
        self.show_boxes, self.show_select = as_flag(show_boxes, "show_boxes"), as_flag(show_select, "show_select")
        if dim == 2:
            self.view = PlaneView(center[:2], 1.15 * float(np.max(half[:2])), size=canvas_size(figsize, dpi))
            orbit = None
        else:
            radius3 = 1.05 * float(np.linalg.norm(half))
            self.view = (OrbitView.from_camera(camera, center, radius3) if camera is not None
                         else OrbitView(center, radius3, size=canvas_size(figsize, dpi)))
            orbit = self.view.orbit
        self.controller = PickController(scene, camera=self.view.camera, orbit=orbit, region=region)
        self._outlines = self._scene_outlines()
        self._ground = float(lo[2])
        self._start(interactive, title)

    # -- the Python API ---------------------------------------------------------------------------------
    def click(self, x, y):
        """What a click at window pixel ``(x, y)`` does (y from the BOTTOM, as OpenGL); returns the Click."""
        return self.controller.click_px(as_pixel(x, "x"), as_pixel(y, "y"))

    @property
    def last(self):
        """The last :class:`course.interactive.pick_controller.Click` (ray, trace with hit and boxes), or None."""
        return self.controller.click

    def records(self) -> list:
        """GL_SELECT's hit records for the last click (:func:`course.picking.select`)."""
        return self.controller.records()

    # -- drawing ------------------------------------------------------------------------------------------
    def _scene_outlines(self):
        from course.plots.plotting import primitive_outline

        out = []
        for path, W, node in self.scene.walk():
            for k, prim in enumerate(node.primitives):
                for line in primitive_outline(prim):
                    out.append((path, k, line @ W[:3, :3].T + W[:3, 3]))
        return out

    def _styles(self) -> dict:
        return PICK_STYLES

    def _background_items(self) -> list:
        if self.dim == 2:
            return display.background_2d(self.view)
        return display.background_3d(self.view, ground_z=self._ground)

    def _styled_paths(self):
        """Node path -> style, for the primitives: the hit, its ancestors, GL_SELECT's records."""
        styles = {}
        click = self.controller.click
        if self.show_select and click is not None:
            styles.update({rec.names: "selected" for rec in self.controller.records()})
        hit = click.trace.hit if click is not None else None
        if hit is not None:
            styles.update({hit.path[:k]: "path" for k in range(1, len(hit.path))})
            styles[hit.path] = "hit"
        return styles

    def _chain_items(self) -> list:
        placer = display.Placer(self.view.camera())
        click = self.controller.click
        styles = self._styled_paths()
        hit = click.trace.hit if click is not None else None
        lines = [line for _, _, line in self._outlines]
        boxes = click.trace.boxes if (click is not None and self.show_boxes) else ()
        corners = [_box_corners(b.lo, b.hi) for b in boxes]
        extra = self._click_points(click)
        placed, _ = placer.place_all(*lines, *corners, *extra.values())
        lines_px, corners_px, extra_px = placed[:len(lines)], placed[len(lines):len(lines) + len(corners)], \
            dict(zip(extra, placed[len(lines) + len(corners):], strict=True))
        items = []
        for b, px in zip(boxes, corners_px, strict=True):
            items.append(["segs", f"box_{b.result}", 0, display._r(px[np.array(_BOX_EDGES)])])
        front, marked = [], []
        for (path, k, _), px in zip(self._outlines, lines_px, strict=True):
            style = styles.get(path, "scene")
            if style == "hit" and hit is not None and k != hit.primitive:
                style = "path"  # the node hit, but another of its primitives
            (front if style != "scene" else items).append(["line", style, 0, display._r(px)])
            if style == "hit":
                marked.append(front.pop())
        items += front + marked
        if "region" in extra_px:
            items.append(["segs", "region", 0, display._r(extra_px["region"][np.array(_BOX_EDGES)])])
        if "ray" in extra_px:
            items.append(["line", "ray", 0, display._r(extra_px["ray"])])
        if "eye" in extra_px:
            items.append(["dots", "eye", display._r([*extra_px["eye"][0], 4.0])])
        if "hit" in extra_px:
            items.append(["dots", "hit_point", display._r([*extra_px["hit"][0], 4.0])])
        if click is not None:
            items.append(["cross", "target", 2, display._r([*extra_px["click"][0], 5.0])])
        return items

    def _click_points(self, click) -> dict:
        """World points to draw for the last click, only those in front of the current eye."""
        if click is None:
            return {}
        M = self.view.camera()[0]
        lo, hi = self.scene.bounds
        reach = float(np.linalg.norm(hi - lo))
        t_end = float(np.linalg.norm(click.ray.origin - (lo + hi) / 2)) + reach / 2  # just past the scene
        points = {"click": click.ray.origin[None], "ray": np.array([click.ray.origin, click.ray.at(t_end)])}
        if abs(click.camera[1][3, 3]) < 0.5:  # a perspective: the eye is a point
            from course.picking import eye_position

            points["eye"] = eye_position(click.camera[0])[None]
        if click.trace.hit is not None:
            points["hit"] = click.trace.hit.point[None]
        if self.show_select:
            dx, dy = self.controller.region
            corners = [[click.x + sx * dx / 2, click.y + sy * dy / 2, z] for sx in (-1, 1) for sy in (-1, 1)
                       for z in (0.0, 1.0)]
            region = unproject(corners, *click.camera)  # index = 4x + 2y + z, as the boxes' corners
            points["region"] = click.ray.origin + np.minimum(1.0, t_end / np.maximum(
                np.linalg.norm(region - click.ray.origin, axis=1), 1e-12))[:, None] * (region - click.ray.origin)
        depth = {k: -(v @ M[2, :3] + M[2, 3]) for k, v in points.items()}  # in front of the eye: > 0
        return {k: v for k, v in points.items() if np.all(depth[k] > 1e-9) or self.dim == 2}

    # -- text -------------------------------------------------------------------------------------------------
    def readout_text(self) -> str:
        """One line: the click, what it hit, the box and primitive counts (and GL_SELECT's records)."""
        click = self.controller.click
        if click is None:
            return "click on the scene to pick" + ("; drag to turn the view" if self.dim == 3 else "")
        tr = click.trace
        parts = [f"click ({click.x:.0f}, {click.y:.0f})"]
        if tr.hit is None:
            parts.append("nothing hit")
        else:
            kind = tr.hit.node.primitives[tr.hit.primitive].kind if tr.hit.node is not None else "primitive"
            parts.append(f"hit {_name(tr.hit.path)} ({kind} {tr.hit.primitive}) at t = {tr.hit.t:.2f}")
        subtree = sum(1 for b in tr.boxes if b.kind == "subtree")
        parts.append(f"boxes: {tr.box_tests} tested ({tr.missed} missed), {tr.skipped} of {subtree} skipped")
        parts.append(f"primitive tests: {tr.primitive_tests}")
        if self.show_select:
            recs = self.controller.records()
            near = min(recs, key=lambda r: r.zmin) if recs else None
            parts.append(f"GL_SELECT: {len(recs)} records" + (f", nearest {_name(near.names)}" if near else ""))
        return " | ".join(parts)

    def hierarchy_text(self) -> str:
        """The scene's tree, each node with its box test, the hit's path marked (``*``, ``<- hit``)."""
        click = self.controller.click
        result, own = {}, {}
        prims = set()
        hit_path = ()
        if click is not None:
            result = {b.path: b.result for b in click.trace.boxes if b.kind == "subtree"}
            own = {b.path: b.result for b in click.trace.boxes if b.kind == "own"}
            prims = set(click.trace.primitives_tested)
            hit_path = click.trace.hit.path if click.trace.hit is not None else ()
        lines = []
        for path, _, node in self.scene.walk():
            mark = "<- hit" if path == hit_path else ("*" if path == hit_path[: len(path)] and hit_path else "")
            box = result.get(path, "-") + (f"; own box: {own[path]}" if path in own else "")
            tested = f", {len(node.primitives)} primitive tests" if path in prims else ""
            lines.append(f"{'  ' * (len(path) - 1)}{path[-1]}  [box: {box}{tested}] {mark}".rstrip())
        return "\n".join(lines)

    def records_text(self) -> str:
        """GL_SELECT's hit records for the last click: name stack, zmin and zmax (as stored and as depths)."""
        if self.controller.click is None:
            return ""
        recs = self.controller.records()
        dx, dy = self.controller.region
        c = self.controller.click
        lines = [f"gluPickMatrix({c.x:.0f}, {c.y:.0f}, {dx:g}, {dy:g}, viewport): {len(recs)} hit records"]
        for r in recs:
            lines.append(f"  names {r.names}  zmin {r.zmin} ({r.depth_min:.4f})  zmax {r.zmax} ({r.depth_max:.4f})")
        return "\n".join(lines)

    # -- controls -------------------------------------------------------------------------------------------
    def _build_controls(self):
        import ipywidgets as W

        select_button = W.ToggleButton(value=self.show_select, description="GL_SELECT emulation", icon="crosshairs")
        boxes = W.Checkbox(value=self.show_boxes, description="bounding boxes", indent=False)
        self._text = W.HTML()
        self._text.add_class("course-pick-text")

        def on_select(change):
            self.show_select = change["new"]
            self._redraw()
            self._after_change("option")

        def on_boxes(change):
            self.show_boxes = change["new"]
            self._redraw()

        select_button.observe(on_select, "value")
        boxes.observe(on_boxes, "value")
        self._controls = {"select": select_button, "boxes": boxes, "text": self._text}
        panel = W.VBox([W.HBox([select_button, boxes]), self._text], layout=W.Layout(min_width="320px"))
        hint = W.Label("Click to pick" + ("; drag to turn the view and see the ray." if self.dim == 3 else "."))
        self.controls = W.VBox([W.HBox([self.canvas, panel]), hint])
        self._after_change("start")

    def _after_change(self, what):
        if getattr(self, "_text", None) is not None and what != "view":
            text = self.hierarchy_text() + ("\n\n" + self.records_text() if self.show_select else "")
            self._text.value = f"<pre style='font-size: 11px; line-height: 1.25'>{html.escape(text)}</pre>"

    def close(self):
        super().close()
        self._text = None
