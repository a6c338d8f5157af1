"""course: the helper package of the inverse-kinematics workbook.

Glossary of the short mathematical names used inside, as the lecture writes them:
``q`` joint parameters (radians for revolute joints, lengths for prismatic ones), ``Q`` a
batch of them, ``f(Q)`` the end point, ``M`` or ``target`` the goal, ``E = M - f(Q)`` the
error, ``J`` the position Jacobian, ``L`` the step solving ``J L = E``, ``U, s, Vt`` a
singular value decomposition, ``C`` the change wanted in the null space.

Plotting and widget names are imported lazily, so ``import course`` needs only numpy.
"""

from __future__ import annotations

import importlib

from course.kinematics.chain import Chain, Joint, numerical_jacobian, planar_chain
from course.maths.transforms import apply, compose, inverse, rot2, rot3, trans2, trans3, wrap_angle

__version__ = "0.1.0"

# module (under course.) -> the public names it holds, imported on first use
_LAZY_MODULES = {
    # closed forms
    # figures: trees of bones (BVH in course.kinematics.bvh)
    "kinematics.figure": ("Figure", "Bone"),
    "kinematics.analytic": ("two_link", "three_link", "closest_solution", "TwoLink", "ThreeLink"),
    # the SVD and pseudo-inverse
    "maths.linalg": ("svd", "pinv", "null_space_projector", "pinv_solve", "null_space_step"),
    # iterative solvers
    "kinematics.solvers": ("solve", "solve_many", "IKResult", "BatchResult", "METHODS"),
    "kinematics.loop": ("REASONS",),
    # an animation: keyframes, a solve per frame
    "kinematics.animation": ("interpolate_keys", "follow_path", "joint_jumps"),
    # the lecture's OpenGL in numpy (all re-exported by course.picking)
    "picking.camera": ("perspective", "ortho", "look_at", "project", "unproject", "pick_matrix"),
    "picking.rays": ("Ray", "ray_through_pixel", "ray_from_axes3d", "intersect_sphere", "intersect_box",
        "intersect_capsule", "intersect_segment_2d"),
    "picking.scene": ("Node", "pick", "Hit", "chain_scene", "PickStats", "Sphere", "Box", "Capsule", "Segment2D",
        "pick_brute_force", "hit_link"),
    "picking.selection": ("select", "HitRecord", "SelectMode"),
    "picking.picking2d": ("pick_2d", "pick_2d_on_axes"),
    "picking.dragging": ("drag_in_screen_plane",),
    # figures (matplotlib)
    "plots.plotting": ("draw_chain", "draw_target", "draw_limits", "draw_workspace", "plot_convergence", "animate"),
    # playgrounds (ipywidgets + anywidget)
    "interactive.widgets": ("Playground", "Playground3D"),
    "interactive.keyframes": ("KeyframePlayground",),
    "interactive.figure_playground": ("FigurePlayground",),
    "interactive.picking_playground": ("PickingPlayground",),
}
_LAZY = {name: module for module, names in _LAZY_MODULES.items() for name in names}

__all__ = [
    "Chain", "Joint", "planar_chain", "numerical_jacobian",
    "rot2", "trans2", "rot3", "trans3", "compose", "inverse", "apply", "wrap_angle",
    *_LAZY,
]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'course' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"course.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
