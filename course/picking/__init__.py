"""Selection and dragging: which part of the model is under the mouse, and where does it go.

This module gathers, under one name, the lecture's second half; each part lives in its own module:

1. :mod:`course.picking.camera`: the OpenGL/GLU camera (``perspective``, ``ortho``, ``look_at``,
   ``project``, ``unproject``, ``pick_matrix``; column vectors, window y from the bottom) and
   matplotlib axes seen as cameras (:func:`axes2d_camera`, :func:`axes3d_camera`,
   :func:`data_from_pixel`, :func:`pixels_to_data`).
2. :mod:`course.picking.picking2d`: 2D selection, the nearest joint or link (:func:`pick_2d`,
   :func:`pick_2d_on_axes` for a matplotlib figure).
3. :mod:`course.picking.rays`: the line from the eye through the pixel (:func:`ray_through_pixel`, from
   ``gluUnProject`` at ``zwin = 0`` and ``zwin = 1``; :func:`ray_from_axes3d` on mplot3d axes)
   and its first point on a primitive (:func:`intersect_sphere`, :func:`intersect_box`,
   :func:`intersect_capsule`, :func:`intersect_segment_2d`).
4. :mod:`course.picking.scene`: a hierarchical model (:class:`Node`) of primitives; :func:`pick`
   descends it with the ray in each node's local coordinates, skips subtrees whose bounding box
   the ray misses, and returns the NEAREST :class:`Hit`; :func:`chain_scene` for a chain.
5. :mod:`course.picking.selection`: OpenGL's selection mode (``gluPickMatrix``, the name stack, hit
   records): :class:`SelectMode` replays the lecture's code call by call, :func:`select` runs it
   on a scene.
6. :mod:`course.picking.dragging`: dragging parallel to the screen plane (:func:`drag_in_screen_plane`).

Everything is re-exported here, so ``from course.picking import pick, look_at`` keeps working.
Pure numpy: matplotlib axes are only duck-typed.

>>> scene = Node("scene", np.eye(4), [Sphere([0, 0, 0], 1.0)])
>>> hit = pick(scene, Ray([0, 0, 5], [0, 0, -1]))
>>> hit.path, hit.t, hit.point.tolist()
(('scene',), 4.0, [0.0, 0.0, 1.0])
"""

from __future__ import annotations

import numpy as np  # noqa: F401  (the doctest above uses it)

from course.maths.geometry import closest_on_segments
from course.picking.camera import (
    axes2d_camera,
    axes3d_camera,
    check_viewport,
    data_from_pixel,
    eye_position,
    frustum,
    look_at,
    ortho,
    perspective,
    pick_matrix,
    pixels_to_data,
    project,
    unproject,
    window_from_top_left,
)
from course.picking.dragging import drag_in_screen_plane
from course.picking.picking2d import pick_2d, pick_2d_on_axes
from course.picking.rays import (
    Ray,
    intersect_box,
    intersect_capsule,
    intersect_segment_2d,
    intersect_sphere,
    ray_from_axes3d,
    ray_through_pixel,
)
from course.picking.scene import (
    Box,
    Capsule,
    Hit,
    Node,
    PickStats,
    Segment2D,
    Sphere,
    chain_scene,
    hit_link,
    pick,
    pick_brute_force,
    pick_descend,
)
from course.picking.selection import DEPTH_MAX, HitRecord, SelectMode, select

__all__ = [
    # camera (course.picking.camera)
    "perspective", "frustum", "ortho", "look_at", "project", "unproject", "pick_matrix",
    "window_from_top_left", "check_viewport", "eye_position",
    # rays and primitives (course.picking.rays, course.picking.scene)
    "Ray", "ray_through_pixel",
    "intersect_sphere", "intersect_box", "intersect_capsule", "intersect_segment_2d",
    "Sphere", "Box", "Capsule", "Segment2D",
    # hierarchy (course.picking.scene)
    "Node", "Hit", "PickStats", "pick", "pick_brute_force", "pick_descend", "chain_scene", "hit_link",
    # selection mode (course.picking.selection)
    "SelectMode", "HitRecord", "select", "DEPTH_MAX",
    # 2D picking, matplotlib axes, dragging (picking2d, camera, rays, dragging)
    "pick_2d", "closest_on_segments", "data_from_pixel", "pixels_to_data", "pick_2d_on_axes",
    "axes2d_camera", "axes3d_camera", "ray_from_axes3d", "drag_in_screen_plane",
]

# Private kernels that the exercises' forbid lists name as course.picking.<name>: they must keep resolving here.
from course.picking.rays import _box_interval, _capsule_interval, _segment2d_interval, _sphere_interval  # noqa: E402, F401
from course.picking.scene import _flat_of  # noqa: E402, F401
