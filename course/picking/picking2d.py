"""2D selection: the joint or link nearest to a click, in world coordinates or on matplotlib axes.

The lecture's "sélection 2D": convert the click to world coordinates, then find the nearest
joint (a point) or link (a segment) within a tolerance. :func:`pick_2d` works in world
coordinates; :func:`pick_2d_on_axes` compares in display pixels, so the tolerance stays round
on screen whatever the axes' aspect (the pixel conversions are :mod:`course.picking.camera`'s).

>>> pick_2d([[0, 0], [1, 0], [2, 0]], [1.05, 0.02], 0.1)
1
"""

from __future__ import annotations

import numpy as np

from course._validate import as_axes, as_pixel
from course.maths.geometry import _closest_on_segments, as_bounded, as_length
from course.picking.camera import pixel_from_data

__all__ = ["pick_2d", "pick_2d_on_axes"]


def pick_2d(points_or_segments, xy, tolerance):
    """Index of the nearest joint (points ``(N, d)``) or link (segments ``(N, 2, d)``) within ``tolerance`` of ``xy``.

    The lecture's 2D selection, in world coordinates: convert the click to world coordinates
    first (:func:`~course.picking.camera.data_from_pixel`), and the tolerance too
    (:func:`~course.picking.camera.pixels_to_data`), or use
    :func:`pick_2d_on_axes`. Ties go to the lowest index; nothing within ``tolerance`` gives None.
    The segments of a chain are ``np.stack([P[:-1], P[1:]], axis=1)`` for ``P = chain.joint_positions(q)``.

    Examples
    --------
    >>> P = np.array([[0, 0], [1, 0], [2, 0]])
    >>> pick_2d(P, [1.05, 0.02], 0.1), pick_2d(P, [1.5, 0.5], 0.1)
    (1, None)
    >>> pick_2d(np.stack([P[:-1], P[1:]], axis=1), [1.5, 0.05], 0.1)
    1
    """
    tol = as_length(tolerance, "tolerance")
    X = as_bounded(points_or_segments, "points_or_segments")
    p = as_bounded(xy, "xy", shape=(None,))
    if X.ndim == 2 and X.shape[1] == p.size:
        dist = np.linalg.norm(X - p, axis=1)
    elif X.ndim == 3 and X.shape[1] == 2 and X.shape[2] == p.size:
        dist = _closest_on_segments(X[:, 0], X[:, 1], p)[0]
    else:
        raise ValueError(
            f"points_or_segments must be points (N, {p.size}) or segments (N, 2, {p.size}) like xy, got {X.shape}"
        )
    if dist.size == 0:
        return None
    i = int(np.argmin(dist))
    return i if dist[i] <= tol else None



def pick_2d_on_axes(ax, points_or_segments, x_px, y_px, *, tolerance_px=5.0):
    """:func:`pick_2d` for a click on matplotlib axes: data points and click compared in pixels.

    Working in display pixels keeps the tolerance round on screen whatever the axes' aspect.

    Parameters
    ----------
    ax : matplotlib Axes (2D)
    points_or_segments : (N, 2) or (N, 2, 2) array_like
        Data coordinates.
    x_px, y_px : float
        ``event.x, event.y`` (display pixels, origin bottom-left).
    tolerance_px : float

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 3); ax.set_ylim(-1, 1); fig.canvas.draw()
    (0.0, 3.0)
    (-1.0, 1.0)
    >>> P = np.array([[0, 0], [1, 0], [2, 0]])
    >>> x, y = ax.transData.transform((1, 0)) + 3
    >>> pick_2d_on_axes(ax, P, x, y, tolerance_px=5)
    1
    """
    as_axes(ax)
    X = as_bounded(points_or_segments, "points_or_segments")
    if X.ndim not in (2, 3) or X.shape[-1] != 2:
        raise ValueError(f"points_or_segments must have shape (N, 2) or (N, 2, 2), got {X.shape}")
    x, y, tol = as_pixel(x_px, "x_px"), as_pixel(y_px, "y_px"), as_pixel(tolerance_px, "tolerance_px", nonnegative=True)
    return pick_2d(pixel_from_data(ax, X), [x, y], tol)
