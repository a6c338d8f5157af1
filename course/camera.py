"""The OpenGL/GLU camera, in numpy: gluPerspective, glOrtho, gluLookAt, gluProject, gluUnProject, gluPickMatrix.

Conventions are OpenGL's, so that the lecture's C code translates line by line:

- **Column vectors.** A point ``p`` goes to clip coordinates as
  ``clip = projection @ modelview @ [p, 1]`` (OpenGL stores the same matrices column-major;
  ``glGetDoublev(GL_MODELVIEW_MATRIX, m)`` gives ``m`` = the transpose of our array read row by row).
- **Eye space** looks down ``-z`` with ``+y`` up; normalised device coordinates (NDC) are
  ``clip[:3] / clip[3]`` in the cube ``[-1, 1]^3``.
- **Window coordinates** ``(xwin, ywin, zwin)``: ``xwin, ywin`` in pixels with the origin at
  the BOTTOM-left of the window, ``zwin`` the depth in ``[0, 1]`` (0 on the near plane, 1 on the
  far plane). A viewport is ``(x, y, width, height)`` as ``glGetIntegerv(GL_VIEWPORT)`` returns it.
  Mouse events of browsers and most toolkits count y from the TOP: convert with
  :func:`window_from_top_left`. (matplotlib's ``event.x, event.y`` already count from the bottom.)

Functions mirroring a GLU call keep GLU's arguments, degrees included (``perspective(fovy_deg, ...)``).

>>> P = perspective(60, 4 / 3, 0.1, 100)
>>> M = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
>>> win = project([0, 0, 0], M, P, (0, 0, 640, 480))
>>> win[:2].tolist()
[320.0, 240.0]
>>> np.allclose(unproject(win, M, P, (0, 0, 640, 480)), [0, 0, 0])
True
"""

from __future__ import annotations

import numpy as np

from ._validate import as_finite, as_scalar

__all__ = [
    "perspective",
    "frustum",
    "ortho",
    "look_at",
    "check_viewport",
    "project",
    "unproject",
    "pick_matrix",
    "window_from_top_left",
]

#: Condition number above which ``projection @ modelview`` counts as singular in :func:`unproject`.
SINGULAR_COND = 1e13


def perspective(fovy_deg, aspect, near, far) -> np.ndarray:
    """The matrix of ``gluPerspective(fovy, aspect, zNear, zFar)``, (4, 4).

    Parameters
    ----------
    fovy_deg : float
        Vertical field of view, in DEGREES as in GLU, in ``(0, 180)``.
    aspect : float
        Width / height of the viewport, > 0.
    near, far : float
        Distances to the near and far clipping planes, ``0 < near < far``.

    Examples
    --------
    >>> P = perspective(90, 1, 1, 3)
    >>> P.round(6)
    array([[ 1.,  0.,  0.,  0.],
           [ 0.,  1.,  0.,  0.],
           [ 0.,  0., -2., -3.],
           [ 0.,  0., -1.,  0.]])
    """
    fovy = as_scalar(fovy_deg, "fovy_deg")
    if not 0.0 < fovy < 180.0:
        raise ValueError(f"fovy_deg must be an angle in degrees in (0, 180), got {fovy}")
    aspect = as_scalar(aspect, "aspect", positive=True)
    near = as_scalar(near, "near", positive=True)
    far = as_scalar(far, "far", positive=True)
    if far <= near:
        raise ValueError(f"far must be > near, got near={near}, far={far}")
    f = 1.0 / np.tan(np.deg2rad(fovy) / 2.0)
    return np.array(
        [
            [f / aspect, 0.0, 0.0, 0.0],
            [0.0, f, 0.0, 0.0],
            [0.0, 0.0, (far + near) / (near - far), 2.0 * far * near / (near - far)],
            [0.0, 0.0, -1.0, 0.0],
        ]
    )


def _box_args(left, right, bottom, top, near, far):
    vals = [as_scalar(v, k) for v, k in zip((left, right, bottom, top, near, far),
                                             ("left", "right", "bottom", "top", "near", "far"), strict=True)]
    for a, b, name in ((0, 1, "left == right"), (2, 3, "bottom == top"), (4, 5, "near == far")):
        if vals[a] == vals[b]:
            raise ValueError(f"the view volume is empty: {name} (got {vals[a]})")
    return vals


def frustum(left, right, bottom, top, near, far) -> np.ndarray:
    """The matrix of ``glFrustum(left, right, bottom, top, near, far)``, (4, 4); ``0 < near < far``.

    Examples
    --------
    >>> np.allclose(frustum(-1, 1, -1, 1, 1, 3), perspective(90, 1, 1, 3))
    True
    """
    lf, r, b, t, n, f = _box_args(left, right, bottom, top, near, far)
    if not 0.0 < n < f:
        raise ValueError(f"near and far must satisfy 0 < near < far, got near={n}, far={f}")
    return np.array(
        [
            [2 * n / (r - lf), 0.0, (r + lf) / (r - lf), 0.0],
            [0.0, 2 * n / (t - b), (t + b) / (t - b), 0.0],
            [0.0, 0.0, -(f + n) / (f - n), -2 * f * n / (f - n)],
            [0.0, 0.0, -1.0, 0.0],
        ]
    )


def ortho(left, right, bottom, top, near=-1.0, far=1.0) -> np.ndarray:
    """The matrix of ``glOrtho(left, right, bottom, top, near, far)`` (``gluOrtho2D`` with the defaults), (4, 4).

    Examples
    --------
    >>> ortho(0, 2, 0, 4).round(6)
    array([[ 1. ,  0. ,  0. , -1. ],
           [ 0. ,  0.5,  0. , -1. ],
           [ 0. ,  0. , -1. , -0. ],
           [ 0. ,  0. ,  0. ,  1. ]])
    """
    lf, r, b, t, n, f = _box_args(left, right, bottom, top, near, far)
    return np.array(
        [
            [2.0 / (r - lf), 0.0, 0.0, -(r + lf) / (r - lf)],
            [0.0, 2.0 / (t - b), 0.0, -(t + b) / (t - b)],
            [0.0, 0.0, -2.0 / (f - n), -(f + n) / (f - n)],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def look_at(eye, center, up) -> np.ndarray:
    """The matrix of ``gluLookAt(eye, center, up)``: world -> eye coordinates, (4, 4).

    The eye goes to the origin, ``center`` onto the ``-z`` axis, ``up`` into the ``y >= 0`` half-plane.

    Examples
    --------
    >>> look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]) @ [0, 0, 0, 1]
    array([ 0.,  0., -5.,  1.])
    """
    eye = as_finite(eye, "eye", shape=(3,))
    center = as_finite(center, "center", shape=(3,))
    up = as_finite(up, "up", shape=(3,))
    f = center - eye
    if np.linalg.norm(f) < 1e-12:
        raise ValueError(f"center must differ from eye, both are {eye.tolist()}")
    f = f / np.linalg.norm(f)
    s = np.cross(f, up)
    if np.linalg.norm(s) < 1e-12 * max(1.0, np.linalg.norm(up)):
        raise ValueError(f"up must not be zero or parallel to the view direction, got up={up.tolist()}")
    s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    M = np.eye(4)
    M[0, :3], M[1, :3], M[2, :3] = s, u, -f
    M[:3, 3] = -M[:3, :3] @ eye
    return M


def check_viewport(viewport) -> np.ndarray:
    """Validate a viewport ``(x, y, width, height)`` in pixels; width and height must be > 0.

    Examples
    --------
    >>> check_viewport((0, 0, 640, 480)).tolist()
    [0.0, 0.0, 640.0, 480.0]
    """
    vp = as_finite(viewport, "viewport", shape=(4,))
    if vp[2] <= 0 or vp[3] <= 0:
        raise ValueError(f"viewport (x, y, width, height) must have width > 0 and height > 0, got {vp.tolist()}")
    return vp


def _matrix(M, name: str) -> np.ndarray:
    return as_finite(M, name, shape=(4, 4))


def project(obj, modelview, projection, viewport) -> np.ndarray:
    """``gluProject``: object coordinates -> window coordinates ``(xwin, ywin, zwin)``.

    Parameters
    ----------
    obj : (3,) or (B, 3) array_like
        Point(s) in object (world) coordinates.
    modelview, projection : (4, 4) array_like
        As ``glGetDoublev(GL_MODELVIEW_MATRIX / GL_PROJECTION_MATRIX)`` (column-vector convention).
    viewport : (4,) array_like
        ``(x, y, width, height)`` in pixels.

    Returns
    -------
    (3,) or (B, 3) ndarray
        Window x, y in pixels (y from the bottom) and depth ``zwin`` (0 = near plane, 1 = far plane).
        A point in the plane of the eye (clip w = 0) has no image: ValueError.

    Examples
    --------
    >>> project([1, 1, 0], np.eye(4), ortho(-2, 2, -2, 2), (0, 0, 100, 100))
    array([75. , 75. ,  0.5])
    """
    pts = as_finite(obj, "obj")
    if pts.shape[-1] != 3 or pts.ndim not in (1, 2):
        raise ValueError(f"obj must have shape (3,) or (B, 3), got {pts.shape}")
    A = _matrix(projection, "projection") @ _matrix(modelview, "modelview")
    vp = check_viewport(viewport)
    clip = pts @ A[:, :3].T + A[:, 3]
    w = clip[..., 3:]
    if np.any(np.abs(w) < 1e-300):
        raise ValueError("obj has a point in the plane of the eye (clip w = 0): it has no window coordinates")
    ndc = clip[..., :3] / w
    out = np.empty_like(ndc)
    out[..., 0] = vp[0] + vp[2] * (ndc[..., 0] + 1.0) / 2.0
    out[..., 1] = vp[1] + vp[3] * (ndc[..., 1] + 1.0) / 2.0
    out[..., 2] = (ndc[..., 2] + 1.0) / 2.0
    return out


def _inverse_of(modelview, projection) -> np.ndarray:
    A = _matrix(projection, "projection") @ _matrix(modelview, "modelview")
    if not np.isfinite(np.linalg.cond(A)) or np.linalg.cond(A) > SINGULAR_COND:
        raise ValueError(
            "projection @ modelview is singular (or nearly so): gluUnProject cannot invert it; "
            "check that modelview and projection are invertible (non-zero scale, near != far, ...)"
        )
    return np.linalg.inv(A)


def unproject(win, modelview, projection, viewport) -> np.ndarray:
    """``gluUnProject``: window coordinates ``(xwin, ywin, zwin)`` -> object coordinates.

    ``zwin = 0`` gives the point of the near plane under the pixel, ``zwin = 1`` the far plane.

    Parameters
    ----------
    win : (3,) or (B, 3) array_like
        Window x, y in pixels (y from the bottom, see :func:`window_from_top_left`) and depth.
    modelview, projection : (4, 4) array_like
    viewport : (4,) array_like

    Raises
    ------
    ValueError
        If ``projection @ modelview`` is singular (GLU returns GL_FALSE), or the viewport is empty.

    Examples
    --------
    >>> unproject([75, 75, 0.5], np.eye(4), ortho(-2, 2, -2, 2), (0, 0, 100, 100))
    array([1., 1., 0.])
    """
    w = as_finite(win, "win")
    if w.shape[-1] != 3 or w.ndim not in (1, 2):
        raise ValueError(f"win must have shape (3,) or (B, 3) as (xwin, ywin, zwin), got {w.shape}")
    vp = check_viewport(viewport)
    inv = _inverse_of(modelview, projection)
    ndc = np.empty(w.shape[:-1] + (4,))
    ndc[..., 0] = (w[..., 0] - vp[0]) * 2.0 / vp[2] - 1.0
    ndc[..., 1] = (w[..., 1] - vp[1]) * 2.0 / vp[3] - 1.0
    ndc[..., 2] = 2.0 * w[..., 2] - 1.0
    ndc[..., 3] = 1.0
    obj = ndc @ inv.T
    if np.any(np.abs(obj[..., 3]) < 1e-300):
        raise ValueError("win maps to a point at infinity (w = 0): no object coordinates")
    return obj[..., :3] / obj[..., 3:]


def pick_matrix(x, y, dx, dy, viewport) -> np.ndarray:
    """``gluPickMatrix(x, y, delX, delY, viewport)``: restrict drawing to a ``dx`` x ``dy`` pixel box.

    Multiply it BEFORE the projection (``pick_matrix(...) @ perspective(...)``, as the lecture
    calls gluPickMatrix before gluPerspective): the box centred on window pixel ``(x, y)``
    (y from the bottom) is then mapped onto the whole clip volume, so only what is drawn there
    survives clipping. Depth is unchanged.

    Examples
    --------
    >>> Pk = pick_matrix(75, 75, 10, 10, (0, 0, 100, 100))
    >>> (Pk @ [0.5, 0.5, 0, 1]).tolist()   # the centre of the box goes to the centre of clip space
    [0.0, 0.0, 0.0, 1.0]
    """
    x, y = as_scalar(x, "x"), as_scalar(y, "y")
    dx, dy = as_scalar(dx, "dx", positive=True), as_scalar(dy, "dy", positive=True)
    vp = check_viewport(viewport)
    M = np.eye(4)
    M[0, 0], M[1, 1] = vp[2] / dx, vp[3] / dy
    M[0, 3] = (vp[2] - 2.0 * (x - vp[0])) / dx
    M[1, 3] = (vp[3] - 2.0 * (y - vp[1])) / dy
    return M


def window_from_top_left(x, y, window_height) -> np.ndarray:
    """Convert a mouse position counted from the TOP-left (browsers, Qt, PIL) to OpenGL window x, y.

    OpenGL counts y from the bottom: ``ywin = window_height - y``. Continuous coordinates (an
    event at the top edge has y = 0) map to continuous window coordinates; for integer pixel
    indices ``(col, row)`` pass the pixel centre ``(col + 0.5, row + 0.5)``. The inverse is the
    same formula.

    Examples
    --------
    >>> window_from_top_left(10, 30, 480).tolist()
    [10.0, 450.0]
    """
    h = as_scalar(window_height, "window_height", positive=True)
    return np.array([as_scalar(x, "x"), h - as_scalar(y, "y")])
