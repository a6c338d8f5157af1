"""Keyframes you drag: an animation solved frame by frame from the previous pose, scrubbed with a slider.

``KeyframePlayground(chain, keys)`` is chapter 12 on the geometry canvas of the playgrounds.
The keyframes are handles (black rings); pressing near one and dragging moves it. The path
between the keys is interpolated again (:func:`course.kinematics.animation.interpolate_keys`) and
the animation solved again, each frame starting from the previous frame's pose
(:func:`course.kinematics.animation.follow_path`, the chapter's ``follow``). The canvas has two
panels showing the same path and frame: on the left the poses solved from the previous
pose, on the right the same path solved from ``q0`` every frame (``compare="fixed"``) or from
a random pose every frame (``compare="random"``). Each panel is labelled with its largest
joint jump between two frames (:func:`course.kinematics.animation.joint_jumps`) and with the jump into
the frame shown. A slider (and a play button) chooses the frame.

Everything runs in Python (:class:`KeyframeController`, framework-free: tests drive it with
synthesised presses, motions and releases in window pixels, or move keys in world
coordinates). Only the frames whose target changed are solved again: frames before the first
changed one keep their poses, which is what solving the whole path again would give. A drag
solves on every motion the canvas delivers (it keeps at most one in flight, so no queue builds
up) when the path has at most ``live_frames`` frames; a longer path is solved on release.
Without a live front end the playground shows a still picture of both panels.

>>> from course import planar_chain
>>> arm = planar_chain([1.0, 0.8, 0.6])
>>> pg = KeyframePlayground(arm, [[1.9, 0.6], [1.3, -0.9], [0.7, 0.2], [1.2, 1.0]], closed=True, interactive=False)
>>> pg.poses.shape, pg.frame
((49, 3), 0)
>>> pg.move_key(1, [1.4, -0.6])
>>> bool(np.allclose(arm.end_point(pg.poses[12]), [1.4, -0.6], atol=1e-5))   # frame 12 is key 1
True
>>> bool(pg.jumps().max() < pg.compare_jumps().max())
True
>>> pg.close()
"""

from __future__ import annotations

import numpy as np

from course._validate import _short, as_finite, as_flag, as_int, as_q, as_scalar, check_magnitude
from course.interactive import display
from course.interactive.controllers import _Observable, plane_point_under_pixel
from course.interactive.views import PlaneView
from course.interactive.widgets import _CanvasApp, canvas_size
from course.kinematics.animation import follow_path, interpolate_keys, joint_jumps, random_starts
from course.kinematics.chain import MAX_MAGNITUDE, Chain
from course.kinematics.solvers import MAX_DISTANCE, METHODS, solve_many

__all__ = ["KeyframeController", "KeyframePlayground", "COMPARE", "MAX_FRAMES", "KEY_STYLES"]

#: The starts the right panel can compare with (:data:`course.kinematics.animation.STARTS` but "previous").
COMPARE = ("fixed", "random")
#: Most frames a playground solves (each is a solve; a drag solves them again).
MAX_FRAMES = 2000

#: The playgrounds' styles plus the path, the keyframes and the panels' labels.
KEY_STYLES = {
    **display.STYLES,
    "path": {"stroke": display.GOAL_COLOR, "width": 1.5},
    "path_dot": {"fill": display.GOAL_COLOR, "alpha": 0.7},
    "key": {"stroke": "#111111", "width": 2},
    "key_grabbed": {"stroke": display.TARGET_COLOR, "width": 3},
    "key_label": {"fill": "#111111", "font": "11px sans-serif"},
    "panel_title": {"fill": "#222222", "font": "12px sans-serif"},
    "panel_note": {"fill": "#555555", "font": "11px sans-serif"},
    "panel_jump": {"fill": display.TARGET_COLOR, "font": "11px sans-serif"},
    "divider": {"stroke": "#999999", "width": 1},
    "label_back": {"fill": "#ffffff", "alpha": 0.85},
}
KEY_RADIUS_PX = 7.0
_TITLES = {"previous": "from the previous pose", "fixed": "from q0 every frame",
           "random": "from a random pose every frame"}


class KeyframeController(_Observable):
    """Keyframes of a 2D chain, the path through them, and its two solved animations; presses drag keys.

    Parameters
    ----------
    chain : Chain
        A 2D chain.
    keys : (K, 2) array_like
        The keyframes, world coordinates (K >= 2, or K >= 1 when ``closed``).
    frames_per_key : int
        Frames from one key to the next (>= 1); frame ``k * frames_per_key`` is key ``k``.
    closed : bool
        The path goes back from the last key to the first.
    q0 : (n,) array_like, optional
        The pose before the first frame (zeros by default); also the start of every frame
        for ``compare="fixed"``.
    method : str
        A key of :data:`course.kinematics.solvers.METHODS`.
    compare : str
        The right panel's start: ``"fixed"`` (``q0`` every frame) or ``"random"``.
    seed : int
        Of the random starts.
    camera : callable, optional
        ``camera() -> (modelview, projection, viewport)`` of one panel, for the pixel methods.
    panel_width : float, optional
        Width of one panel, pixels: a window x beyond it is in the next panel, showing the same plane.
    pixel_tolerance : float
        How near (pixels) a press must be to a key to grab it.
    live_frames : int
        Solve during a drag when the path has at most this many frames; otherwise on release.
    """

    def __init__(self, chain, keys, *, frames_per_key=12, closed=False, q0=None, method="pinv", compare="fixed",
                 seed=0, camera=None, panel_width=None, pixel_tolerance=10.0, live_frames=400):
        if not isinstance(chain, Chain):
            raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
        if chain.dim != 2:
            raise ValueError(f"KeyframeController needs a 2D chain, got a {chain.dim}D chain")
        if not isinstance(method, str) or method not in METHODS:
            raise ValueError(f"method must be one of {sorted(METHODS)}, got {_short(method)}")
        if camera is not None and not callable(camera):
            raise TypeError(f"camera must be a callable returning (modelview, projection, viewport), got {camera!r}")
        super().__init__()
        self.chain, self.method, self._camera = chain, method, camera
        keys = check_magnitude(as_finite(keys, "keys", shape=(None, 2)), "keys", MAX_DISTANCE)
        self.frames_per_key = as_int(frames_per_key, "frames_per_key", minimum=1, maximum=MAX_FRAMES)
        self.closed_path = as_flag(closed, "closed")  # (``closed`` says whether the controller was closed)
        self._keys0 = keys.copy()
        self.keys = keys.copy()
        self.targets = self._path()
        if len(self.targets) > MAX_FRAMES:
            raise ValueError(f"frames_per_key * (number of segments) must be at most {MAX_FRAMES} frames, got "
                             f"{len(self.targets)} (frames_per_key={self.frames_per_key}, {len(keys)} keys)")
        q0 = np.zeros(chain.n) if q0 is None else as_q(q0, chain.n, "q0", batch=False)
        self.q0 = check_magnitude(q0, "q0", MAX_MAGNITUDE)
        self._compare = self._check_compare(compare)
        self.seed = as_int(seed, "seed")
        self._starts = random_starts(chain, len(self.targets), self.seed)
        self.panel_width = None if panel_width is None else as_scalar(panel_width, "panel_width", positive=True)
        self.pixel_tolerance = as_scalar(pixel_tolerance, "pixel_tolerance", positive=True)
        self.live_frames = as_int(live_frames, "live_frames")
        F = len(self.targets)
        self.poses, self.reached = np.zeros((F, chain.n)), np.zeros(F, bool)
        self.compare_poses, self.compare_reached = np.zeros((F, chain.n)), np.zeros(F, bool)
        self._solved_for = np.full_like(self.targets, np.nan)  # the targets the poses were solved for (none yet)
        self._jumps = {False: None, True: None}  # joint_jumps of each panel's poses, from their last solve
        self._solve()
        self._frame = 0
        self.grab = None  # the index of the key being dragged
        self.last_key = None  # the last key moved
        self._offset = np.zeros(2)
        self._last_px = None
        self._shift = 0.0  # pixels from the canvas' left to the panel pressed in

    # -- options ----------------------------------------------------------------------------------
    @staticmethod
    def _check_compare(compare):
        if not isinstance(compare, str) or compare not in COMPARE:
            raise ValueError(f"compare must be one of {list(COMPARE)}, got {_short(compare)}")
        return compare

    @property
    def compare(self) -> str:
        """The right panel's start, one of :data:`COMPARE`."""
        return self._compare

    def set_compare(self, compare) -> None:
        """Solve the right panel again from another start (``"fixed"`` or ``"random"``)."""
        self._compare = self._check_compare(compare)
        self._solve_compare(np.arange(len(self.targets)))
        self._notify("compare")

    @property
    def frame(self) -> int:
        """The frame shown, 0 .. ``frames - 1``."""
        return self._frame

    def set_frame(self, k) -> None:
        """Show frame ``k`` (the slider)."""
        self._frame = as_int(k, "frame", maximum=len(self.targets) - 1)
        self._notify("frame")

    @property
    def frames(self) -> int:
        return len(self.targets)

    @property
    def stale(self) -> bool:
        """Whether the path changed since the poses were solved (a long path is solved on release)."""
        return not np.array_equal(self._solved_for, self.targets)

    # -- solving ----------------------------------------------------------------------------------
    def _path(self) -> np.ndarray:
        """The target of every frame, through the keys as they are now."""
        return interpolate_keys(self.keys, self.frames_per_key, closed=self.closed_path)

    def _solve(self) -> None:
        """Solve the frames whose target changed: the left panel from the first of them on, the right one only them."""
        changed = np.flatnonzero(np.any(self.targets != self._solved_for, axis=1))
        if changed.size == 0:
            return
        j = int(changed[0])
        run = follow_path(self.chain, self.targets[j:], self.q0 if j == 0 else self.poses[j - 1], start="previous",
                          method=self.method)
        self.poses[j:], self.reached[j:] = run.q, run.success
        self._jumps[False] = None
        self._solve_compare(changed)
        self._solved_for = self.targets.copy()

    def _solve_compare(self, rows) -> None:
        starts = self.q0 if self._compare == "fixed" else self._starts[rows]
        run = solve_many(self.chain, self.targets[rows], starts, method=self.method)
        self.compare_poses[rows], self.compare_reached[rows] = run.q, run.success
        self._jumps[True] = None

    def move_key(self, i, xy, *, solve: bool = True) -> None:
        """Put key ``i`` at ``xy`` (world), interpolate the path again and solve the frames that changed."""
        i = as_int(i, "i", maximum=len(self.keys) - 1)
        xy = check_magnitude(as_finite(xy, "xy", shape=(2,)), "xy", MAX_DISTANCE)
        self.keys[i] = xy
        self.last_key = i
        self.targets = self._path()
        if solve:
            self._solve()
        self._notify("keys")

    def reset(self) -> None:
        """The keys back where they started, solved again; ends any drag."""
        self.keys = self._keys0.copy()
        self.targets = self._path()
        self._solve()
        self.grab = self.last_key = self._last_px = None
        self._notify("reset")

    def jumps(self, compare: bool = False) -> np.ndarray:
        """``(frames - 1,)`` largest joint change (degrees) into each frame, of the left (or right) panel's poses."""
        compare = bool(compare)
        if self._jumps[compare] is None:  # once per solve: every redraw reads them twice (panels, readout)
            Q = self.compare_poses if compare else self.poses
            jumps = joint_jumps(Q[:, self.chain.revolute])
            jumps.setflags(write=False)
            self._jumps[compare] = jumps
        return self._jumps[compare]

    # -- presses, world coordinates ---------------------------------------------------------------
    def pick_key(self, xy, *, tolerance) -> int | None:
        """The key nearest ``xy`` (world) within ``tolerance`` (world units), or None."""
        d = np.linalg.norm(self.keys - np.asarray(xy, dtype=float), axis=1)
        i = int(np.argmin(d))
        return i if d[i] <= tolerance else None

    def press(self, xy, *, tolerance) -> int | None:
        """Press at ``xy`` (world): grab the key there (returns its index) or nothing (None)."""
        if self.closed or not np.all(np.isfinite(xy)):
            return None
        xy = np.asarray(xy, dtype=float)
        i = self.pick_key(xy, tolerance=tolerance)
        if i is not None:
            self.grab, self._offset = i, self.keys[i] - xy  # the key does not jump onto the mouse
            self._notify("press")
        return i

    def drag(self, xy) -> None:
        """The mouse moved to ``xy`` (world) with a key held: move the key (and solve, on a short path)."""
        if self.closed or self.grab is None or not np.all(np.isfinite(xy)):
            return
        self.move_key(self.grab, np.asarray(xy, dtype=float) + self._offset, solve=self.frames <= self.live_frames)

    def release(self) -> None:
        """End the drag; a path not solved during it is solved now."""
        if self.closed or self.grab is None:
            return
        self.grab = self._last_px = None
        self._solve()
        self._notify("release")

    # -- presses, window pixels (y from the bottom) -------------------------------------------------
    def camera(self):
        if self._camera is None:
            raise ValueError("this KeyframeController has no camera: pass camera=view.camera to use window pixels")
        return self._camera()

    def world_from_px(self, x, y) -> np.ndarray:
        """The point of the plane z = 0 under window pixel ``(x, y)`` of the first panel."""
        return plane_point_under_pixel(x, y, self.camera())

    def press_px(self, x, y) -> int | None:
        """Press at window pixel ``(x, y)`` of any panel: grab the key within ``pixel_tolerance`` pixels, if any.

        The drag then stays in the pixels of the panel pressed in, even past its border.
        """
        if self.closed or not (np.isfinite(x) and np.isfinite(y)):
            return None
        shift = 0.0 if self.panel_width is None else self.panel_width * max(0.0, float(np.floor(x / self.panel_width)))
        xy = self.world_from_px(x - shift, y)
        tolerance = float(np.linalg.norm(self.world_from_px(x - shift + self.pixel_tolerance, y) - xy))
        i = self.press(xy, tolerance=tolerance)
        if i is not None:
            self._last_px, self._shift = (x, y), shift
        return i

    def drag_px(self, x, y) -> None:
        """The mouse moved to window pixel ``(x, y)``: the grabbed key follows it."""
        if self.closed or self.grab is None or not (np.isfinite(x) and np.isfinite(y)):
            return
        self._last_px = (x, y)
        self.drag(self.world_from_px(x - self._shift, y))

    def release_px(self, x, y) -> None:
        """Release at window pixel ``(x, y)``; a position other than the last motion's counts as a last motion."""
        if self.closed or self.grab is None:
            return
        if np.isfinite(x) and np.isfinite(y) and self._last_px is not None and (x, y) != tuple(self._last_px):
            self.drag_px(x, y)
        self.release()


class KeyframePlayground(_CanvasApp):
    """Drag the keyframes of an animation; scrub its frames; see it solved with and without the previous pose.

    Parameters
    ----------
    chain : Chain
        A 2D chain.
    keys : (K, 2) array_like
        The keyframes (world coordinates); :meth:`reset` puts them back.
    frames_per_key, closed, q0, method, compare, seed, live_frames
        As for :class:`KeyframeController`: frames from one key to the next (>= 1), a loop back to
        the first key, the pose before the first frame, the solver, the right panel's start
        (``"fixed"``: ``q0`` every frame, or ``"random"``), the seed of the random starts, and the
        longest path solved during a drag rather than on release.
    jump_threshold : float
        A joint change into the frame shown above this many DEGREES is written in red.
    figsize, dpi
        Size of ONE panel: ``figsize * dpi`` pixels (the canvas is two panels wide).
    interactive : bool, optional
        Force the live (anywidget) or static version; by default live in a Jupyter kernel
        where anywidget can be imported.
    title : str, optional

    Press on a keyframe (black ring, in either panel) and drag it: the path and both
    animations follow. The slider (or the play button) picks the frame both panels show.
    """

    def __init__(self, chain, keys, *, frames_per_key=12, closed=False, q0=None, method="pinv", compare="fixed",
                 seed=0, live_frames=400, jump_threshold=30.0, figsize=(4.0, 4.0), dpi=100, interactive=None,
                 title=None):
        if not isinstance(chain, Chain):
            raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
        if chain.dim != 2:
            raise ValueError(f"KeyframePlayground needs a 2D chain, got a {chain.dim}D chain")
        self.chain = chain
        self.view = PlaneView.around(chain, size=canvas_size(figsize, dpi))
        self.jump_threshold = as_scalar(jump_threshold, "jump_threshold", positive=True)
        self.controller = KeyframeController(chain, keys, frames_per_key=frames_per_key, closed=closed, q0=q0,
                                             method=method, compare=compare, seed=seed, camera=self.view.camera,
                                             panel_width=self.view.size[0], live_frames=live_frames)
        self._slider = None
        self._syncing = False
        self._start(interactive, title)

    # -- the Python side, for notebooks and tests ---------------------------------------------------------
    @property
    def keys(self) -> np.ndarray:
        """``(K, 2)`` the keyframes now (a copy)."""
        return self.controller.keys.copy()

    @property
    def targets(self) -> np.ndarray:
        """``(F, 2)`` the target of every frame (a copy)."""
        return self.controller.targets.copy()

    @property
    def poses(self) -> np.ndarray:
        """``(F, n)`` the left panel's poses, each frame solved from the previous one (a copy)."""
        return self.controller.poses.copy()

    @property
    def compare_poses(self) -> np.ndarray:
        """``(F, n)`` the right panel's poses, each frame solved from :attr:`KeyframeController.compare`'s start."""
        return self.controller.compare_poses.copy()

    @property
    def frame(self) -> int:
        """The frame both panels show; setting it moves the slider."""
        return self.controller.frame

    @frame.setter
    def frame(self, k):
        self.controller.set_frame(k)

    def move_key(self, i, xy) -> None:
        """Put key ``i`` at ``xy`` (world) and solve the animation again."""
        self.controller.move_key(i, xy)

    def jumps(self) -> np.ndarray:
        """The left panel's largest joint change into each frame, degrees."""
        return self.controller.jumps()

    def compare_jumps(self) -> np.ndarray:
        """The right panel's, degrees."""
        return self.controller.jumps(compare=True)

    def reset(self) -> None:
        """The keys back where they started."""
        self.controller.reset()

    # -- what is drawn -------------------------------------------------------------------------------------
    def _styles(self) -> dict:
        return KEY_STYLES

    def _canvas_size(self) -> tuple:
        w, h = self.view.size
        return (2 * w, h)

    def _background_items(self) -> list:
        w, h = self.view.size
        grid = display.background_2d(self.view)
        return [*grid, *display.shifted(grid, w), ["segs", "divider", 0, [w, 0, w, h]]]

    def _chain_items(self) -> list:
        ctl = self.controller
        left = self._panel(ctl.poses, ctl.reached, ctl.jumps(), "previous")
        right = self._panel(ctl.compare_poses, ctl.compare_reached, ctl.jumps(compare=True), ctl.compare)
        return [*left, *display.shifted(right, self.view.size[0])]

    def _panel(self, Q, reached, jumps, start) -> list:
        """One panel: the path, its frames, the keys, the arm at the frame shown, the target, the labels."""
        ctl, k, r = self.controller, self.controller.frame, display._r
        (arm, path, keys, now), _ = display.Placer(self.view.camera()).place_all(
            self.chain.joint_positions(Q[k]), ctl.targets, ctl.keys, ctl.targets[k:k + 1])
        items = [["line", "path", 0, r(path)], ["dots", "path_dot", r(np.c_[path, np.full(len(path), 1.6)])]]
        ring = np.c_[keys, np.full(len(keys), KEY_RADIUS_PX)]
        held = np.arange(len(keys)) == ctl.grab
        items.append(["ring", "key", 0, r(ring[~held])])
        if held.any():
            items.append(["ring", "key_grabbed", 0, r(ring[held])])
        items += [["text", "key_label", r(p + [KEY_RADIUS_PX, -KEY_RADIUS_PX]), str(i)] for i, p in enumerate(keys)]
        items.append(["line", "link", 0, r(arm)])
        items.append(["dots", "joint", r(np.c_[arm, np.full(len(arm), display.JOINT_RADIUS_PX)])])
        items.append(["cross", "target", 0, r([*now[0], display.TARGET_SIZE_PX])])
        y = 16.0 + (18.0 if self.title else 0.0)
        w = float(self.view.size[0])
        items.append(["poly", "label_back", [0.0, 0.0, w, 0.0, w, y + 22.0, 0.0, y + 22.0]])  # over the grid's labels
        largest = float(jumps.max(initial=0.0))
        left = 34.0  # clear of the grid's y labels along the left edge
        items.append(["text", "panel_title", [left, y], f"{_TITLES[start]}: largest jump {largest:.0f}°"])
        if k == 0:
            note, style = "frame 0: the first pose", "panel_note"
        else:
            note = f"frame {k}: {jumps[k - 1]:.0f}° of joint change since frame {k - 1}"
            style = "panel_jump" if jumps[k - 1] > self.jump_threshold else "panel_note"
        missed = int((~reached).sum())
        if missed:
            note += f"; {missed} frames not reached"
        items.append(["text", style, [left, y + 16.0], note])
        return items

    def readout_text(self) -> str:
        """One line: the frame and its target, the key last moved, both largest jumps, the frames reached."""
        ctl = self.controller
        k, F, other = ctl.frame, ctl.frames, ctl.compare
        t = ctl.targets[k]
        parts = [f"frame {k} of {F - 1}", f"target ({t[0]:.3f}, {t[1]:.3f})"]
        if ctl.last_key is not None:
            p = ctl.keys[ctl.last_key]
            parts.insert(0, f"key {ctl.last_key} at ({p[0]:.3f}, {p[1]:.3f})")
        parts.append(f"largest jump: previous {ctl.jumps().max(initial=0.0):.0f}°, "
                     f"{other} {ctl.jumps(compare=True).max(initial=0.0):.0f}°")
        parts.append(f"reached: previous {int(ctl.reached.sum())}/{F}, {other} {int(ctl.compare_reached.sum())}/{F}")
        if ctl.stale:
            parts.append("release to solve")
        return " | ".join(parts)

    def pixel_info(self) -> dict:
        """Where things are on the canvas (CSS pixels from its top-left), as now drawn, for tests with a real mouse.

        ``keys`` (left panel; the right panel's are ``panel`` pixels further right), ``arm`` and
        ``compare_arm`` (the joints at the frame shown, each in its panel), ``size`` of the canvas,
        ``panel`` (one panel's width) and ``affine``, the 2 x 3 matrix taking world ``(x, y, 1)``
        to the left panel's pixels.
        """
        ctl, w = self.controller, self.view.size[0]
        place = display.Placer(self.view.camera()).place
        o, ex, ey = place([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
        k = ctl.frame
        return {"keys": place(ctl.keys).tolist(), "arm": place(self.chain.joint_positions(ctl.poses[k])).tolist(),
                "compare_arm": (place(self.chain.joint_positions(ctl.compare_poses[k])) + [w, 0]).tolist(),
                "size": list(self._canvas_size()), "panel": w, "affine": np.c_[ex - o, ey - o, o].tolist(),
                "frame": k}

    # -- controls ---------------------------------------------------------------------------------------------
    def _build_controls(self):
        import ipywidgets as W

        ctl = self.controller
        last = ctl.frames - 1
        slider = W.IntSlider(value=ctl.frame, min=0, max=last, description="frame", continuous_update=True)
        play = W.Play(value=ctl.frame, min=0, max=last, interval=80, description="play")
        W.jslink((play, "value"), (slider, "value"))
        compare = W.Dropdown(options=[(f"right: {_TITLES[c]}", c) for c in COMPARE], value=ctl.compare,
                             layout=W.Layout(width="auto"))
        reset = W.Button(description="reset keys", icon="undo")

        def on_frame(change):
            if not self._syncing:
                ctl.set_frame(change["new"])

        slider.observe(on_frame, "value")
        compare.observe(lambda change: ctl.set_compare(change["new"]), "value")
        reset.on_click(lambda _b: ctl.reset())
        self._slider = slider
        self._controls = {"frame": slider, "play": play, "compare": compare, "reset": reset}
        hint = W.Label("Drag a keyframe (black ring) in either panel: the path and both animations are solved "
                       "again. The slider picks the frame.")
        hint.add_class("course-hint")
        self.controls = W.VBox([self.canvas, W.HBox([play, slider, compare, reset]), hint])

    def _after_change(self, what):
        if self._slider is not None and self._slider.value != self.controller.frame:
            self._syncing = True
            try:
                self._slider.value = self.controller.frame
            finally:
                self._syncing = False

    def close(self):
        super().close()
        self._slider = None
