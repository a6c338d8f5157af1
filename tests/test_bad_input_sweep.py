"""Malformed input anywhere in the public API: a ValueError or TypeError that names the argument.

Issue 27 ("Numbers at the edges"). For every public callable listed in :data:`CASES` (the
names of ``course.__all__`` and DESIGN.md, the chain's methods, the figures of
``course.plots.plotting``, the playgrounds and the author API of ``course.exercises.checks``), each argument
in turn is replaced by every value of :data:`BAD` (None, NaN, inf, -1, 0, ``10**400``, 1e308,
complex, text, empty and ragged lists, wrong shapes, huge sizes, ...) while the others stay
valid. The call must then either

- raise ``ValueError`` or ``TypeError`` whose message contains the argument's name (a check
  of ``course.exercises.checks`` may also fail the *student's* value with ``CheckFailed``), or
- return a result in which no number is NaN or inf (the value was acceptable after all).

Any other exception (``OverflowError``, ``AttributeError``, ``IndexError``, ``MemoryError``,
``decimal.InvalidOperation``, ...) fails. A hypothesis test then throws generated malformed
values (nested lists of odd numbers, huge integers) at the same table.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from fractions import Fraction

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from matplotlib.collections import PathCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

import course  # noqa: E402
from course.exercises import CheckFailed, assertions, checks  # noqa: E402
from course.interactive import snapshot  # noqa: E402
from course.kinematics.chain import Chain, Joint  # noqa: E402
from course.picking.scene import Node  # noqa: E402
from course.plots import plotting  # noqa: E402

# extreme values go through numpy and matplotlib on their way to the error: their warnings are expected here
pytestmark = [pytest.mark.filterwarnings("ignore::RuntimeWarning"), pytest.mark.filterwarnings("ignore::UserWarning")]

#: the malformed values, by label
BAD = {
    "None": None,
    "nan": float("nan"),
    "inf": float("inf"),
    "-inf": -float("inf"),
    "-1": -1,
    "0": 0,
    "10**400": 10**400,
    "-10**400": -(10**400),
    "1e308": 1e308,
    "-1e308": -1e308,
    "1.7e308 x3": [1.7e308] * 3,
    "complex": 1 + 2j,
    "numeric string": "1",
    "string": "abc",
    "bytes": b"1",
    "empty list": [],
    "ragged": [[1.0, 2.0], [3.0]],
    "nan vector": [float("nan"), 0.0],
    "huge int vector": [10**400, 0],
    "(1, n)": np.ones((1, 3)),
    "(2, 2, 2)": np.ones((2, 2, 2)),
    "(0, 2)": np.zeros((0, 2)),
    "7 zeros": np.zeros(7),
    "10**12": 10**12,
    "2.5": 2.5,
    "True": True,
    "dict": {"a": 1},
    "object": object(),
    "Fraction": Fraction(1, 3),
}

ALLOWED = (ValueError, TypeError)


# -- the fixtures of the table: valid arguments, built once ------------------------------------------
ARM = course.planar_chain([1.0, 0.8, 0.5], limits=[(-2.5, 2.5)] * 3)
ARM3D = Chain([Joint.revolute(0.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0)),
               Joint.revolute(0.8, axis=(0, 1, 0)), Joint.prismatic(axis=(1, 0, 0), limits=(0, 0.5))], dim=3)
Q3 = np.array([0.3, 0.4, 0.5])
Q4 = np.array([0.3, 0.4, 0.5, 0.2])
RESULT = course.solve(ARM, [1.2, 0.8], [0.1, 0.2, 0.3])
SCENE = course.chain_scene(ARM, Q3, 0.1)
CAMERA = (course.look_at([0, -5, 2], [0, 0, 0], [0, 0, 1]), course.perspective(40, 4 / 3, 1, 10), (0, 0, 400, 300))
RAY = course.Ray([0.5, 0.0, 5.0], [0.0, 0.0, -1.0])
FIG, AX = plt.subplots()
FIG3 = plt.figure()
AX3 = FIG3.add_subplot(projection="3d")
FIG2, AXES2 = plt.subplots(1, 2)
ARTISTS = plotting.draw_chain(AX, ARM, Q3)
ARCS = plotting.draw_limits(AX, ARM, Q3)
ELLIPSE = plotting.draw_manipulability(AX, ARM, Q3)
TARGET_ARTIST = plotting.draw_target(AX, [1.0, 1.0])
KEPT = set(plt.get_fignums())  # the figures of the fixtures
TWO = course.two_link(1.0, 1.0, [1.0, 1.0])
INFINITE = course.two_link(1.0, 1.0, [0.0, 0.0])


def _question(**kwargs):
    args = dict(grade_id="demo", points=2, answer="f", namespace={"f": abs})
    args.update(kwargs)
    return checks.Question(**args)


def _part(points, title):
    q = _question()
    return q.part(points, title)(lambda f: None)


@dataclass
class Case:
    """A public callable, valid keyword arguments for it, and how its messages name them."""

    name: str
    call: object
    args: dict
    names: dict = field(default_factory=dict)  # argument -> the word its messages use (default: the argument)
    student: tuple = ()  # a check's arguments that the student's value is compared with: CheckFailed is right too
    fixed: tuple = ()  # arguments not swept (callables, ...)
    extra: dict = field(default_factory=dict)  # argument -> more malformed values {label: value} for it alone
    known: str = ""  # why this callable still misbehaves (an expected failure, strict: fix it, then drop this)
    of: object = None  # the public callable ``call`` wraps, when it is a wrapper

    def __repr__(self):
        return self.name


def _picking_playground_click(x, y):
    return course.PickingPlayground(ARM, q=Q3, interactive=False, figsize=(3, 3), dpi=50).click(x, y)


def _expect_raises(exception, func):
    """expect_raises on ``func`` wrapped as the self-check wraps the student's function."""
    return assertions.expect_raises(exception, checks.LocalBackend().wrap(_question(), func) if callable(func) else func, 0)


def _forbid_also(paths):
    return _question().forbid_also(paths)


FIGURE_BONES = [course.Bone("root", None, (0.0, 0.0), (Joint.revolute(0),)),
                course.Bone("hand", "root", (1.0, 0.0), (Joint.revolute(0),))]
FIGURE = course.Figure(FIGURE_BONES, dim=2)

HUGE_CHAIN = {"chain of 1e100": course.planar_chain([1e100] * 3)}


def _method(name):
    return lambda q, **kw: getattr(ARM, name)(q, **kw)


def _method3(name):
    return lambda q, **kw: getattr(ARM3D, name)(q, **kw)


CASES = [
    # transforms
    Case("rot2", course.rot2, {"theta": 0.5}),
    Case("trans2", course.trans2, {"x": 1.0, "y": 2.0}),
    Case("rot3", course.rot3, {"axis": [0, 0, 1], "theta": 0.5}),
    Case("trans3", course.trans3, {"x": 1.0, "y": 2.0, "z": 3.0}),
    Case("compose", lambda a, b: course.compose(a, b), {"a": np.eye(3), "b": course.rot2(0.3)},
         names={"a": "transforms[0]", "b": "transforms[1]"}, of=course.compose),
    Case("inverse", course.inverse, {"T": course.rot2(0.3)}),
    Case("apply", course.apply, {"T": course.trans2(1, 2), "points": [1.0, 2.0]}),
    Case("wrap_angle", course.wrap_angle, {"a": 4.0}),
    # chain
    Case("Joint", Joint, {"kind": "revolute", "axis": (0, 0, 1), "length": 1.0, "limits": (-1, 1), "name": "q1"}),
    Case("Joint.revolute", Joint.revolute, {"length": 1.0, "axis": (0, 0, 1), "limits": (-1, 1), "name": "q1"}),
    Case("Joint.prismatic", Joint.prismatic, {"axis": (1, 0, 0), "limits": (0, 1), "name": "t1", "length": 0.5}),
    Case("Chain", Chain, {"joints": [Joint.revolute(1.0)], "dim": 2, "base": np.eye(3), "tip": [0.5, 0.0]}),
    Case("planar_chain", course.planar_chain, {"lengths": [1.0, 1.0], "limits": (-1, 1), "base": np.eye(3),
                                               "tip": None}),
    Case("numerical_jacobian", course.numerical_jacobian, {"f": ARM.end_point, "q": Q3, "h": 1e-6}, fixed=("f",)),
    *[Case(f"Chain.{m}", _method(m), {"q": Q3}) for m in
      ("frames", "joint_positions", "end_point", "jacobian", "end_point_and_jacobian", "angular_jacobian",
       "end_angle")],
    *[Case(f"Chain3D.{m}", _method3(m), {"q": Q4}) for m in
      ("frames", "joint_positions", "end_point", "jacobian", "angular_jacobian")],
    Case("Chain.within_limits", ARM.within_limits, {"q": Q3, "tol": 0.0}),
    Case("Chain.with_limits", ARM.with_limits, {"limits": [(0, 1)] * 3}),
    *[Case(f"Chain.{m}", getattr(ARM, m), {"q": Q3, "i": 1, "s": 0.5}) for m in
      ("point_on_link", "jacobian_at", "point_and_jacobian_at")],
    # figures
    Case("Bone", course.Bone, {"name": "hand", "parent": "root", "offset": (1.0, 0.0), "dofs": (Joint.revolute(0),)}),
    Case("Figure", course.Figure, {"bones": FIGURE_BONES, "dim": 2, "base": np.eye(3)}),
    Case("Figure.from_chain", course.Figure.from_chain, {"chain": ARM}),
    *[Case(f"Figure.{m}", getattr(FIGURE, m), {"q": [0.1, 0.2], "name": "hand", "s": 0.5}) for m in
      ("point", "jacobian", "point_and_jacobian")],
    Case("Figure.frames", FIGURE.frames, {"q": [0.1, 0.2]}),
    Case("solve(figure)", lambda target, q0, **kw: course.solve(FIGURE, target, q0, **kw),
         {"target": {"hand": [1.0, 1.0]}, "q0": [0.1, 0.2], "pins": ["root"], "weights": {"hand": 2.0},
          "method": "dls", "tol": 1e-6, "max_step": 0.05, "max_iter": 50}, names={"target": "targets"},
         of=course.solve),
    Case("Figure.path", FIGURE.path, {"name": "hand"}),
    Case("FigurePlayground", course.FigurePlayground, {"figure": FIGURE, "q0": [0.1, 0.2], "pins": ["root"],
                                                       "method": "dls", "iterations": 30, "interactive": False}),
    # analytic
    Case("two_link", course.two_link, {"l1": 1.0, "l2": 1.0, "target": [1.0, 1.0], "tol": 1e-9}),
    Case("three_link", course.three_link, {"l1": 1.0, "l2": 1.0, "l3": 0.5, "target": [1.0, 1.5], "phi": 1.0,
                                           "tol": 1e-9}),
    Case("closest_solution", course.closest_solution,
         {"solutions": TWO, "q_current": [0.1, 0.2], "limits": [(-3, 3), (-3, 3)], "periodic": True, "tol": 1e-12}),
    Case("TwoLink.family", INFINITE.family, {"q1": 0.5}),
    # linalg
    Case("svd", course.svd, {"A": [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]], "tol": 1e-15, "max_sweeps": 60}),
    Case("pinv", course.pinv, {"A": [[1.0, 2.0], [3.0, 4.0]], "rcond": 1e-3}),
    Case("pinv_solve", course.pinv_solve, {"A": [[1.0, 2.0, 0.5], [3.0, 4.0, 1.0]], "b": [1.0, 2.0],
                                           "rcond": 1e-3}),
    Case("null_space_projector", course.null_space_projector, {"J": [[1.0, 1.0]], "J_pinv": None, "rcond": 1e-3}),
    Case("null_space_step", course.null_space_step, {"J": [[1.0, 1.0, 0.0]], "C": [1.0, 2.0, 3.0], "rcond": 1e-3}),
    # solvers
    Case("solve", course.solve, extra={"chain": HUGE_CHAIN}, args={
        "chain": ARM, "target": [1.2, 0.8], "q0": [0.1, 0.2, 0.3], "method": "pinv", "tol": 1e-6, "max_iter": 50,
        "max_step": 0.05, "rcond": 1e-3, "limits": True, "q_pref": [0.0, 0.0, 0.0], "weights": [1.0, 1.0, 1.0],
        "link": None, "orientation": None, "orientation_weight": 1.0, "record_history": True,
        "perturbation": 0.2, "max_perturbations": 5, "patience": 20, "progress_rtol": 1e-6, "max_halvings": 10,
        "minimum_rtol": 1e-2}),
    Case("solve(link, orientation)", course.solve, {
        "chain": ARM, "target": [1.2, 0.8], "q0": [0.1, 0.2, 0.3], "method": "dls", "link": (1, 0.5),
        "damping": 0.1, "min_damping": 1e-3}),
    Case("solve(orientation)", course.solve, {
        "chain": ARM, "target": [1.2, 0.8], "q0": [0.1, 0.2, 0.3], "orientation": 0.5, "orientation_weight": 0.5}),
    Case("solve_many", course.solve_many, extra={"chain": HUGE_CHAIN}, args={
        "chain": ARM, "targets": [[1.2, 0.8], [0.5, 0.5]], "q0": [0.1, 0.2, 0.3], "method": "dls", "tol": 1e-6,
        "max_iter": 50, "max_step": 0.05, "rcond": 1e-3, "limits": True, "q_pref": [0.0, 0.0, 0.0],
        "weights": [1.0, 1.0, 1.0], "link": None, "orientation": None, "perturbation": 0.2,
        "max_perturbations": 5, "patience": 20, "progress_rtol": 1e-6, "max_halvings": 10, "minimum_rtol": 1e-2}),
    # an animation (chapter 12)
    Case("interpolate_keys", course.interpolate_keys, {"keys": [[1.2, 0.8], [0.5, 0.5]], "frames_per_key": 3,
                                                       "closed": False}),
    Case("follow_path", course.follow_path, {"chain": ARM, "targets": [[1.2, 0.8], [0.5, 0.5]], "q0": Q3,
                                             "start": "random", "method": "pinv", "seed": 0}),
    Case("follow_path(previous)", course.follow_path, {"chain": ARM, "targets": [[1.2, 0.8], [0.5, 0.5]],
                                                       "q0": Q3, "start": "previous", "max_step": 0.05}),
    Case("joint_jumps", course.joint_jumps, {"Q": [[0.0, 0.1], [0.2, 0.3]]}),
    # picking (the lecture's OpenGL, in numpy)
    Case("perspective", course.perspective, {"fovy_deg": 60, "aspect": 1.0, "near": 1.0, "far": 10.0}),
    Case("ortho", course.ortho, {"left": -1, "right": 1, "bottom": -1, "top": 1, "near": -1, "far": 1}),
    Case("look_at", course.look_at, {"eye": [0, -5, 2], "center": [0, 0, 0], "up": [0, 0, 1]}),
    Case("project", course.project, {"obj": [0.0, 0.0, 0.0], "modelview": CAMERA[0], "projection": CAMERA[1],
                                     "viewport": CAMERA[2]}),
    Case("unproject", course.unproject, {"win": [200.0, 150.0, 0.5], "modelview": CAMERA[0],
                                         "projection": CAMERA[1], "viewport": CAMERA[2]}),
    Case("pick_matrix", course.pick_matrix, {"x": 200, "y": 150, "dx": 5, "dy": 5, "viewport": CAMERA[2]}),
    Case("Ray", course.Ray, {"origin": [0, 0, 5], "direction": [0, 0, -1]}),
    Case("ray_through_pixel", course.ray_through_pixel, args={"x": 200, "y": 150, "modelview": CAMERA[0],
                                                         "projection": CAMERA[1], "viewport": CAMERA[2]}),
    Case("intersect_sphere", course.intersect_sphere, {"ray": RAY, "center": [0.5, 0, 0], "radius": 1.0}),
    Case("intersect_box", course.intersect_box, {"ray": RAY, "lo": [0, -1, -1], "hi": [1, 1, 1]}),
    Case("intersect_capsule", course.intersect_capsule, {"ray": RAY, "a": [0, 0, 0], "b": [1, 0, 0],
                                                         "radius": 0.5}),
    Case("intersect_segment_2d", course.intersect_segment_2d, {"ray": RAY, "a": [0, 0], "b": [1, 0],
                                                               "tolerance": 0.1}),
    Case("Sphere", course.Sphere, {"center": [0, 0, 0], "radius": 1.0}),
    Case("Box", course.Box, {"lo": [0, 0, 0], "hi": [1, 1, 1]}),
    Case("Capsule", course.Capsule, {"a": [0, 0, 0], "b": [1, 0, 0], "radius": 0.5}),
    Case("Segment2D", course.Segment2D, {"a": [0, 0], "b": [1, 0], "tolerance": 0.1}),
    Case("Node", course.Node, args={"name": "n", "transform": np.eye(4), "primitives": [course.Sphere([0, 0, 0], 1)],
                               "children": ()}),
    Case("pick", course.pick, args={"root": SCENE, "ray": RAY, "use_bounds": True}),
    Case("pick_brute_force", course.pick_brute_force, {"root": SCENE, "ray": RAY}),
    Case("chain_scene", course.chain_scene, args={"chain": ARM, "q": Q3, "radius": 0.1, "name": "arm"}),
    Case("select", course.select, {"root": SCENE, "x": 200, "y": 150, "dx": 5, "dy": 5, "modelview": CAMERA[0],
                                   "projection": CAMERA[1], "viewport": CAMERA[2], "resolution": 16}),
    Case("SelectMode", course.SelectMode, {"modelview": CAMERA[0], "projection": CAMERA[1],
                                           "viewport": CAMERA[2], "resolution": 16}),
    Case("pick_2d", course.pick_2d, {"points_or_segments": [[0, 0], [1, 0]], "xy": [0.9, 0.1], "tolerance": 0.2}),
    Case("pick_2d_on_axes", course.pick_2d_on_axes, args={"ax": AX, "points_or_segments": [[0, 0], [1, 0]],
                                                     "x_px": 10, "y_px": 10, "tolerance_px": 5.0}),
    Case("ray_from_axes3d", course.ray_from_axes3d, args={"ax": AX3, "x_px": 100, "y_px": 100}),
    Case("hit_link", course.hit_link, args={"hit": course.pick(SCENE, course.Ray([0.5, 0.0, 5.0], [0.0, 0.0, -1.0]))}),
    Case("drag_in_screen_plane", course.drag_in_screen_plane, {
        "anchor_world": [0, 0, 0], "from_px": [200, 150], "to_px": [210, 150], "modelview": CAMERA[0],
        "projection": CAMERA[1], "viewport": CAMERA[2]}),
    # plotting
    Case("setup_axes", plotting.setup_axes, {"ax": AX, "chain": ARM, "margin": 0.15, "grid": True}),
    Case("draw_chain", plotting.draw_chain, {"ax": AX, "chain": ARM, "q": Q3, "color": "red", "alpha": 0.5,
                                             "linewidth": 2.0, "joint_size": 10.0, "label": "arm",
                                             "show_end": True, "zorder": 2.0}),
    Case("draw_chain 3D", plotting.draw_chain, {"ax": AX3, "chain": ARM3D, "q": Q4}),
    Case("draw_target", plotting.draw_target, {"ax": AX, "target": [1.0, 1.0], "color": "red", "size": 100.0,
                                               "label": "target"}),
    Case("draw_limits", plotting.draw_limits, {"ax": AX, "chain": ARM, "q": Q3, "radius": 0.2, "tol": 1e-9}),
    Case("draw_workspace", plotting.draw_workspace, {"ax": AX, "chain": ARM, "samples": 50, "seed": 0,
                                                     "color": "gray"}),
    Case("draw_manipulability", plotting.draw_manipulability, {"ax": AX, "chain": ARM, "q": Q3, "scale": 0.3,
                                                               "color": "purple"}),
    Case("plot_convergence", plotting.plot_convergence, {"ax": AX, "results": [RESULT, RESULT],
                                                         "labels": ["a", "b"], "tol": 1e-6, "log": True}),
    Case("animate", plotting.animate, {"chain": ARM, "Q": [Q3, Q3 + 0.1], "targets": [[1, 1], [1, 1.1]],
                                       "interval": 40, "trail": True, "ax": AX, "title": "t"}),
    Case("update_chain", plotting.update_chain, {"artists": ARTISTS, "chain": ARM, "q": Q3,
                                                 "on_limit": [True, False, False], "joint_color": "black",
                                                 "limit_color": "red"}),
    Case("update_target", plotting.update_target, {"artist": TARGET_ARTIST, "target": [1.0, 2.0]}),
    Case("update_limits", plotting.update_limits, {"arcs": ARCS, "chain": ARM, "q": Q3, "tol": 1e-9}),
    Case("update_manipulability", plotting.update_manipulability, {"ellipse": ELLIPSE, "chain": ARM, "q": Q3,
                                                                   "scale": 0.3}),
    Case("draw_frames", plotting.draw_frames, {"ax": AX, "frames": ARM.frames(Q3), "scale": 0.25, "alpha": 1.0}),
    Case("primitive_outline", plotting.primitive_outline, {"primitive": course.Sphere([0, 0, 0], 1),
                                                           "segments": 24}),
    Case("draw_scene", plotting.draw_scene, {"ax": AX, "root": SCENE, "camera": CAMERA,
                                             "highlight": ("chain", "link0"), "subtree": True, "bounds": 1,
                                             "color": "gray", "highlight_color": "red", "linewidth": 1.0}),
    Case("plot_step_study", plotting.plot_step_study, {
        "axes": AXES2, "x": [1.0, 0.1], "jacobians": [np.eye(2), np.diag([1.0, 0.1])], "E": [0.0, 0.1],
        "steps": {"exact": [[0.0, 0.1], [0.0, 1.0]]}, "xlabel": "s", "mark": 0.5}),
    # playgrounds
    Case("Playground", course.Playground, {
        "chain": ARM, "method": "pinv", "q0": Q3, "target": [1.2, 0.8], "max_step": 0.05, "iterations": 5,
        "settle_iterations": 20, "limits": True, "q_pref": [0.0, 0.0, 0.0], "weights": [1.0, 1.0, 1.0],
        "tol": 1e-6, "rcond": 1e-3, "show_singular_values": True, "show_manipulability": True,
        "show_workspace": False, "show_limits": True, "figsize": (3, 3), "dpi": 50, "interactive": False,
        "title": "arm"}),
    Case("Playground3D", course.Playground3D, {
        "chain": ARM3D, "q0": Q4, "target": [1.0, 0.2, 0.5], "iterations": 5, "settle_iterations": 20,
        "figsize": (3, 3), "dpi": 50, "interactive": False}),
    Case("KeyframePlayground", course.KeyframePlayground, {
        "chain": ARM, "keys": [[1.2, 0.8], [0.5, 0.5]], "frames_per_key": 2, "closed": True, "q0": Q3,
        "method": "pinv", "compare": "random", "seed": 0, "live_frames": 10, "jump_threshold": 30.0,
        "figsize": (3, 3), "dpi": 50, "interactive": False, "title": "keys"}),
    Case("PickingPlayground", course.PickingPlayground, {
        "scene_or_chain": ARM, "camera": None, "q": Q3, "radius": 0.1, "region": (5.0, 5.0), "show_boxes": True,
        "show_select": True, "figsize": (3, 3), "dpi": 50, "interactive": False, "title": "pick"}),
    Case("PickingPlayground(scene)", course.PickingPlayground, {"scene_or_chain": SCENE, "camera": CAMERA,
                                                               "interactive": False}),
    Case("PickingPlayground.click", _picking_playground_click, {"x": 100, "y": 100}),
    Case("png_of", lambda size, dpi: snapshot.png_of([["line", "link", 0, [1, 1, 9, 5]]], size=size, dpi=dpi),
         {"size": (10, 6), "dpi": 100}),
    # the author API of the checks
    Case("Question", _question, {"grade_id": "demo", "points": 2, "answer": "f", "forbid": ["numpy.linalg.pinv"],
                                 "expects": "function", "namespace": {"f": abs}, "time_limit": 10.0}),
    Case("Question.part", _part, {"points": 1, "title": "abs(-2) is 2"}),
    Case("Question.forbid_also", _forbid_also, {"paths": ["numpy.linalg.svd"]}),
    Case("expect_raises", _expect_raises, {"exception": ZeroDivisionError, "func": lambda x: 1 / x},
         student=("exception",)),
    Case("Mistake", assertions.Mistake, {"value": [1.0, 2.0], "message": "a sign"}),
    Case("expect_close", assertions.expect_close, {"actual": [1.0, 2.0], "expected": [1.0, 2.0], "what": "f(q)",
                                               "atol": 1e-6, "rtol": 1e-6, "mistakes": ()},
         student=("actual", "expected")),
    Case("expect_shape", assertions.expect_shape, {"value": [1.0, 2.0], "shape": (2,), "what": "f(q)"},
         student=("value",)),
    Case("expect_number", assertions.expect_number, {"value": 0.5, "expected": 0.5, "what": "x", "atol": 0.01,
                                                 "rtol": 0.0, "mistakes": ()}, student=("value", "expected")),
    Case("expect_choice", assertions.expect_choice, {"value": "b", "options": ["a", "b"], "correct": "b",
                                                 "what": "choice", "why": "because"}, student=("value", "correct")),
    Case("expect_ranking", assertions.expect_ranking, {"value": ["a", "b"], "correct": ["a", "b"], "what": "ranking"},
         student=("value", "correct")),
    Case("diagnose", assertions.diagnose, {"actual": [-1.0, -2.0], "expected": [1.0, 2.0], "mistakes": (),
                                       "atol": 1e-6, "rtol": 1e-6}, student=("actual",)),
    Case("describe_convergence", assertions.describe_convergence, {"errors": [1.0, 0.5, 0.1], "tol": 1e-6}),
    Case("distinct_mistakes", assertions.distinct_mistakes, {"mistakes": (assertions.Mistake([1.0], "a sign"),),
                                                         "expected": [2.0], "atol": 1e-9, "rtol": 1e-9}),
]


#: the public names of ``course.__all__`` that the table does not sweep, and why
NOT_SWEPT = {
    "TwoLink": "a result the package builds", "ThreeLink": "a result the package builds",
    "IKResult": "a result the package builds", "BatchResult": "a result the package builds",
    "Hit": "a result the package builds", "PickStats": "a counter the package fills",
    "HitRecord": "a result the package builds", "METHODS": "a dict, not a callable", "REASONS": "a dict, not a callable",
}


def test_the_table_covers_every_public_callable():
    swept = {case.of or case.call for case in CASES}
    missing = [name for name in course.__all__ if name not in NOT_SWEPT and getattr(course, name) not in swept]
    assert not missing, f"public names neither in CASES nor in NOT_SWEPT: {missing}"


def _bad_numbers(value, depth=0) -> bool:
    """Whether a returned value presents a NaN or inf as a number (walks containers and result classes)."""
    if depth > 6 or isinstance(value, (Chain, Joint, course.Figure, course.Bone, Node, str, bytes)):
        return False
    if isinstance(value, (float, np.floating)):
        return not math.isfinite(value)
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "fc" and not bool(np.isfinite(value).all())
    if isinstance(value, Line2D):
        return _bad_numbers(np.asarray(value.get_xydata(), dtype=float))
    if isinstance(value, PathCollection):
        return _bad_numbers(np.asarray(value.get_offsets(), dtype=float))
    if hasattr(value, "snapshot") and hasattr(value, "controller"):  # a playground: what it draws
        return _bad_numbers(value.snapshot(), depth + 1)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return any(_bad_numbers(getattr(value, f.name), depth + 1) for f in dataclasses.fields(value))
    if isinstance(value, dict):
        return any(_bad_numbers(v, depth + 1) for v in value.values())
    if isinstance(value, (list, tuple)):
        return any(_bad_numbers(v, depth + 1) for v in value)
    return False


def _outcome(case: Case, arg: str, value) -> str | None:
    """None if ``case`` with ``arg=value`` behaves (a clear error naming it, or a finite result); else what went wrong."""
    kwargs = dict(case.args)
    kwargs[arg] = value
    try:
        out = case.call(**kwargs)
    except CheckFailed:
        return None if arg in case.student else "CheckFailed for an author's argument"
    except ALLOWED as exc:
        word = case.names.get(arg, arg)
        return None if word in str(exc) else f"{type(exc).__name__} not naming {word!r}: {exc}"
    except Exception as exc:  # noqa: BLE001 - what the sweep is looking for
        return f"{type(exc).__name__}: {exc}"
    finally:
        for number in set(plt.get_fignums()) - KEPT:  # figures a call made (animate without ax)
            plt.close(number)
    try:
        if arg not in case.student and _bad_numbers(out):  # (a check may hand the student's own value back)
            return f"returned NaN or inf: {_short(out)}"
    except Exception as exc:  # noqa: BLE001 - accepted, and then the result cannot be used
        return f"accepted, then {type(exc).__name__} when using the result: {exc}"
    finally:
        if hasattr(out, "close") and hasattr(out, "controller"):
            out.close()
    return None


def _short(value) -> str:
    text = repr(value)
    return text if len(text) < 200 else text[:197] + "..."


def sweep(cases=CASES, values=BAD) -> list:
    """Every misbehaviour of the table: ``[(case, arg, label, what)]``."""
    found = []
    for case in cases:
        for arg in case.args:
            if arg in case.fixed:
                continue
            for label, value in {**values, **case.extra.get(arg, {})}.items():
                what = _outcome(case, arg, value)
                if what is not None:
                    found.append((case.name, arg, label, what))
    return found


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.xfail(reason=c.known, strict=True)) if c.known
                                  else c for c in CASES], ids=[c.name for c in CASES])
def test_malformed_arguments_are_a_clear_error(case):
    found = sweep([case])
    assert not found, "\n".join(f"{c}({a}={label}): {what}" for c, a, label, what in found)


# generated malformed values: numbers at the edges, in lists nested and ragged
EDGE_NUMBERS = st.sampled_from([float("nan"), float("inf"), -float("inf"), 10**400, -(10**400), 1e308, -1e308,
                                5e-324, 1 + 1j, "2", None, True, 0, -1])
MALFORMED = st.recursive(EDGE_NUMBERS | st.floats(allow_nan=True, allow_infinity=True),
                         lambda inner: st.lists(inner, max_size=4), max_leaves=8)
SWEPT = [(case, arg) for case in CASES for arg in case.args if arg not in case.fixed and not case.known]


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.sampled_from(SWEPT), MALFORMED)
def test_generated_malformed_arguments_are_a_clear_error(target, value):
    case, arg = target
    what = _outcome(case, arg, value)
    assert what is None, f"{case.name}({arg}={_short(value)}): {what}"


# -- the decisions of issue 27, one by one --------------------------------------------------------------------------
def test_an_empty_batch_of_targets_gives_an_empty_result():
    out = course.solve_many(ARM, np.zeros((0, 2)), Q3)
    assert out.q.shape == (0, 3) and out.success.shape == out.iterations.shape == out.error.shape == (0,)
    with pytest.raises(ValueError, match="tol"):  # the other arguments are still checked
        course.solve_many(ARM, np.zeros((0, 2)), Q3, tol=-1.0)


@pytest.mark.parametrize("kwargs, match", [
    ({"record_history": 1}, "record_history must be True or False"),
    ({"limits": "yes"}, "limits must be True or False"),
    ({"q_pref": [0.0] * 3, "weights": [[1.0], [1.0, 2.0]]}, "weights must be a rectangular array"),
    ({"q_pref": [0.0] * 3, "weights": [1e200] * 3}, "weights must have coordinates within"),
    ({"q_pref": [1e200] * 3}, "q_pref must have coordinates within"),
    ({"max_step": 10**400}, "max_step must be a finite number"),
    ({"method": "dls", "min_damping": 1e308}, "min_damping must be <="),
])
def test_solver_arguments_at_the_edges(kwargs, match):
    with pytest.raises(ValueError, match=match):
        course.solve(ARM, [1.2, 0.8], Q3, **kwargs)


def test_a_chain_too_large_for_the_solver_is_refused_before_it_gives_nan():
    big = course.planar_chain([1e60] * 3)  # its kinematics are fine; the solver's squares are not
    assert np.isfinite(big.end_point(Q3)).all()
    with pytest.raises(ValueError, match=r"chain must be at most 1e\+50 in size"):
        course.solve(big, [1e60, 0.0], Q3, method="transpose")
    with pytest.raises(ValueError, match="chain must be at most"):
        course.solve_many(big, [[1e60, 0.0]], Q3)


@pytest.mark.parametrize("kwargs, kind, match", [
    ({"iterations": np.inf}, ValueError, "iterations"),
    ({"iterations": 10**12}, ValueError, "iterations must be an integer in 1..10000"),
    ({"settle_iterations": None}, ValueError, "settle_iterations"),
    ({"method": ["pinv"]}, ValueError, "method"),
    ({"figsize": (10**400, 3)}, ValueError, "figsize"),
    ({"dpi": "high"}, TypeError, "dpi"),
    ({"show_limits": np.ones(3)}, ValueError, "show_limits"),
    ({"q_pref": [1.7e308] * 3}, ValueError, "q_pref"),
    ({"title": 3}, TypeError, "title"),
])
def test_playground_arguments_at_the_edges(kwargs, kind, match):
    with pytest.raises(kind, match=match):
        course.Playground(ARM, interactive=False, **kwargs)


def test_an_authors_points_that_do_not_add_up_are_an_error_where_the_question_is_written():
    q = _question(points=2)
    q.part(1, "one")(lambda f: None)
    with pytest.raises(ValueError, match="points: the parts of 'demo' add up to 6, more than the question's points=2"):
        q.part(5, "five")
    assert q.parts == [(1, "one")]  # the refused part is not registered


@pytest.mark.parametrize("kwargs, kind, match", [
    ({"points": -1}, ValueError, "points"), ({"points": np.nan}, ValueError, "points"),
    ({"time_limit": 0}, ValueError, "time_limit"), ({"time_limit": np.inf}, ValueError, "time_limit"),
    ({"time_limit": -5}, ValueError, "time_limit"), ({"forbid": "numpy.linalg.pinv"}, TypeError, "forbid"),
    ({"answer": None}, TypeError, "answer"), ({"namespace": [1]}, TypeError, "namespace"),
])
def test_question_arguments(kwargs, kind, match):
    with pytest.raises(kind, match=match):
        _question(**kwargs)


def test_describe_convergence_takes_real_errors_and_a_real_tolerance():
    from decimal import Decimal

    assert "NaN or inf" in assertions.describe_convergence([1.0, float("nan")], tol=1e-6)  # what it describes
    with pytest.raises(ValueError, match="tol"):
        assertions.describe_convergence([1.0, 0.5], tol=Decimal("NaN"))
    with pytest.raises(TypeError, match="errors"):
        assertions.describe_convergence(["fast", "slow"], tol=1e-6)


def teardown_module():
    plt.close("all")


if __name__ == "__main__":  # python tests/test_bad_input_sweep.py: the whole list of what misbehaves
    import collections
    import time

    t0 = time.perf_counter()
    found = sweep()
    known = {case.name for case in CASES if case.known}
    for c, a, label, what in found:
        print(("(known) " if c in known else "") + f"{c}({a}={label}): {what}"[:300])
    print(len(found), "misbehaviours;", collections.Counter(w.split(":")[0] for *_, w in found).most_common(12))
    print(f"{time.perf_counter() - t0:.1f} s")
