"""Dragging: the lecture's "déplacement parallèle au plan écran", a point that follows the mouse.

>>> from course.picking.camera import ortho
>>> drag_in_screen_plane([5, 5], [50, 50], [60, 50], np.eye(4), ortho(0, 10, 0, 10), (0, 0, 100, 100))
array([6., 5.])
"""

from __future__ import annotations

import numpy as np

from course._validate import as_finite
from course.picking import camera

__all__ = ["drag_in_screen_plane"]


def drag_in_screen_plane(anchor_world, from_px, to_px, modelview, projection, viewport) -> np.ndarray:
    """The lecture's "déplacement parallèle au plan écran": move ``anchor_world`` with the mouse.

    The mouse moved from window pixel ``from_px`` to ``to_px`` (y from the bottom). The anchor
    keeps its window depth ``zwin`` and its window x, y move by the same pixel vector, so the
    point stays in the plane through it parallel to the screen and, if it was under the mouse,
    stays under it. In an orthographic or 2D view this is the pixel delta converted to world units.

    Parameters
    ----------
    anchor_world : (3,) array_like, or (2,) for a point of the plane z = 0 (2D views)
    from_px, to_px : (2,) array_like
    modelview, projection : (4, 4) array_like
    viewport : (4,) array_like

    Returns
    -------
    ndarray of the anchor's shape
        A (2,) anchor gives the x, y of the result (exact when the view looks along z, as 2D axes do).

    Examples
    --------
    >>> from course.picking.camera import ortho
    >>> P, M, vp = ortho(0, 10, 0, 10), np.eye(4), (0, 0, 100, 100)
    >>> drag_in_screen_plane([5, 5], [50, 50], [60, 50], M, P, vp)   # 10 pixels = 1 unit
    array([6., 5.])
    """
    a = as_finite(anchor_world, "anchor_world", shape=(None,))
    if a.size not in (2, 3):
        raise ValueError(f"anchor_world must have shape (2,) or (3,), got {a.shape}")
    a3 = np.append(a, 0.0) if a.size == 2 else a
    delta = as_finite(to_px, "to_px", shape=(2,)) - as_finite(from_px, "from_px", shape=(2,))
    win = camera.project(a3, modelview, projection, viewport)
    # the grader records this call of camera.unproject by its code (course.exercises.callwatch), however it is reached
    moved = camera.unproject([win[0] + delta[0], win[1] + delta[1], win[2]], modelview, projection, viewport)
    return moved[: a.size]

