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

from .chain import Chain, Joint, numerical_jacobian, planar_chain
from .transforms import apply, compose, inverse, rot2, rot3, trans2, trans3, wrap_angle

__version__ = "0.1.0"

# name -> module for the parts that are imported on first use
_LAZY = {
    # analytic
    "two_link": "analytic", "three_link": "analytic", "closest_solution": "analytic", "TwoLink": "analytic",
    "ThreeLink": "analytic",
    # linalg
    "svd": "linalg", "pinv": "linalg", "null_space_projector": "linalg", "pinv_solve": "linalg",
    "null_space_step": "linalg",
    # solvers
    "solve": "solvers", "solve_many": "solvers", "IKResult": "solvers", "BatchResult": "solvers",
    "METHODS": "solvers", "REASONS": "solvers",
    # picking: the camera, rays, the scene, 2D picking, selection mode, dragging (all re-exported by course.picking)
    "perspective": "camera", "ortho": "camera", "look_at": "camera", "project": "camera",
    "unproject": "camera", "pick_matrix": "camera",
    "Ray": "rays", "ray_through_pixel": "rays", "ray_from_axes3d": "rays",
    "intersect_sphere": "rays", "intersect_box": "rays", "intersect_capsule": "rays", "intersect_segment_2d": "rays",
    "Node": "scene", "pick": "scene", "Hit": "scene", "chain_scene": "scene", "PickStats": "scene",
    "Sphere": "scene", "Box": "scene", "Capsule": "scene", "Segment2D": "scene", "pick_brute_force": "scene",
    "hit_link": "scene",
    "select": "selection", "HitRecord": "selection", "SelectMode": "selection",
    "pick_2d": "picking2d", "pick_2d_on_axes": "picking2d",
    "drag_in_screen_plane": "dragging",
    # plotting (matplotlib)
    "draw_chain": "plotting", "draw_target": "plotting", "draw_limits": "plotting",
    "draw_workspace": "plotting", "plot_convergence": "plotting", "animate": "plotting",
    # widgets (ipywidgets + anywidget)
    "Playground": "widgets", "Playground3D": "widgets", "PickingPlayground": "picking_playground",
}

__all__ = [
    "Chain", "Joint", "planar_chain", "numerical_jacobian",
    "rot2", "trans2", "rot3", "trans3", "compose", "inverse", "apply", "wrap_angle",
    *_LAZY,
]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'course' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
