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

matplotlib axes are cameras too: :func:`axes2d_camera` and :func:`axes3d_camera` give the
``(modelview, projection, viewport)`` of 2D axes and of mplot3d axes as last drawn (display
pixels = window coordinates, ``event.x, event.y``); :func:`data_from_pixel`,
:func:`pixel_from_data` and :func:`pixels_to_data` are the 2D conversions. This is the one
module that reads an Axes (its transforms, limits and scales, duck-typed: matplotlib is never
imported here).

A result too large for float64 (a huge ``far``, a viewport of 1e308 pixels) is a ValueError
that names the call, never a matrix of inf or NaN.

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

from course._validate import as_finite, as_scalar, check_finite_result
from course.maths.geometry import box_corners
from course.maths.transforms import unit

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
    "eye_position",
    "data_from_pixel",
    "pixel_from_data",
    "pixels_to_data",
    "axes2d_camera",
    "axes3d_camera",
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
    depth = far - near  # the depth row, written so that a huge near and far do not overflow
    with np.errstate(over="ignore"):
        P = np.array(
            [
                [f / aspect, 0.0, 0.0, 0.0],
                [0.0, f, 0.0, 0.0],
                [0.0, 0.0, -(far / depth + near / depth), -2.0 * near * (far / depth)],
                [0.0, 0.0, -1.0, 0.0],
            ]
        )
    return check_finite_result(P, f"perspective(fovy_deg={fovy}, aspect={aspect}, near={near}, far={far})")


def _box_args(left, right, bottom, top, near, far):
    vals = [as_scalar(v, k) for v, k in zip((left, right, bottom, top, near, far),
                                             ("left", "right", "bottom", "top", "near", "far"), strict=True)]
    for a, b, name in ((0, 1, "left == right"), (2, 3, "bottom == top"), (4, 5, "near == far")):
        if vals[a] == vals[b]:
            raise ValueError(f"the view volume is empty: {name} (got {vals[a]})")
    return vals


def _view_volume(M, name, vals):
    args = ", ".join(f"{k}={v}" for k, v in zip(("left", "right", "bottom", "top", "near", "far"), vals, strict=True))
    with np.errstate(over="ignore", invalid="ignore"):
        M = np.array(M)
    M = check_finite_result(M, f"{name}({args})")
    if not np.all(np.diag(M)[:3]):  # 2 / (right - left) underflowed: the volume is too large to map
        raise ValueError(f"{name}({args}) is too large for float64: its matrix maps the view volume to 0")
    return M


def frustum(left, right, bottom, top, near, far) -> np.ndarray:
    """The matrix of ``glFrustum(left, right, bottom, top, near, far)``, (4, 4); ``0 < near < far``.

    Examples
    --------
    >>> np.allclose(frustum(-1, 1, -1, 1, 1, 3), perspective(90, 1, 1, 3))
    True
    """
    vals = _box_args(left, right, bottom, top, near, far)
    lf, r, b, t, n, f = vals
    if not 0.0 < n < f:
        raise ValueError(f"near and far must satisfy 0 < near < far, got near={n}, far={f}")
    w, h, d = r / 2 - lf / 2, t / 2 - b / 2, f / 2 - n / 2  # half sizes: no overflow for |values| up to 1e308
    return _view_volume(
        [
            [n / w, 0.0, (r / 2 + lf / 2) / w, 0.0],
            [0.0, n / h, (t / 2 + b / 2) / h, 0.0],
            [0.0, 0.0, -(f / 2 + n / 2) / d, -n * (f / d)],
            [0.0, 0.0, -1.0, 0.0],
        ],
        "frustum", vals,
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
    vals = _box_args(left, right, bottom, top, near, far)
    lf, r, b, t, n, f = vals
    w, h, d = r / 2 - lf / 2, t / 2 - b / 2, f / 2 - n / 2  # half sizes: no overflow for |values| up to 1e308
    return _view_volume(
        [
            [1.0 / w, 0.0, 0.0, -(r / 2 + lf / 2) / w],
            [0.0, 1.0 / h, 0.0, -(t / 2 + b / 2) / h],
            [0.0, 0.0, -1.0 / d, -(f / 2 + n / 2) / d],
            [0.0, 0.0, 0.0, 1.0],
        ],
        "ortho", vals,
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
    if np.array_equal(center, eye):
        raise ValueError(f"center must differ from eye, both are {eye.tolist()}")
    f = unit(center / 2 - eye / 2, "center - eye")
    s = np.cross(f, unit(up, "up")) if np.any(up) else up
    if np.linalg.norm(s) < 1e-12:
        raise ValueError(f"up must not be zero or parallel to the view direction, got up={up.tolist()}")
    s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    M = np.eye(4)
    M[0, :3], M[1, :3], M[2, :3] = s, u, -f
    with np.errstate(over="ignore", invalid="ignore"):
        M[:3, 3] = -M[:3, :3] @ eye
    return check_finite_result(M, f"look_at(eye={eye.tolist()}, ...)")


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


def _points(value, name: str, meaning: str = "") -> np.ndarray:
    """A point (3,) or a batch (B, 3) of them, as a float array."""
    P = as_finite(value, name)
    if P.shape[-1:] != (3,) or P.ndim not in (1, 2):
        raise ValueError(f"{name} must have shape (3,) or (B, 3){meaning}, got {P.shape}")
    return P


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
    pts = _points(obj, "obj")
    A = _clip_matrix(modelview, projection)
    vp = check_viewport(viewport)
    with np.errstate(over="ignore", invalid="ignore"):
        clip = pts @ A[:, :3].T + A[:, 3]
        w = clip[..., 3:]
        if np.any(w == 0):
            raise ValueError("obj has a point in the plane of the eye (clip w = 0): it has no window coordinates")
        ndc = clip[..., :3] / w
        out = np.empty_like(ndc)
        out[..., 0] = vp[0] + vp[2] * ((ndc[..., 0] + 1.0) / 2.0)
        out[..., 1] = vp[1] + vp[3] * ((ndc[..., 1] + 1.0) / 2.0)
        out[..., 2] = (ndc[..., 2] + 1.0) / 2.0
    return check_finite_result(out, lambda: f"project(obj={pts.tolist()}, ...)")


def _power_of_two_scaled(A) -> np.ndarray:
    """``A`` times the power of two that brings its largest entry into [0.5, 1): exact, no rounding."""
    m = np.abs(A).max()
    return A if m == 0 else np.ldexp(A, -np.frexp(m)[1])


#: The last camera's clip matrix and its inverse, by the bytes of (projection, modelview): a drag projects
#: and unprojects with one camera at every event, and the inverse (a condition number, an inverse) is
#: most of an unproject. Read-only arrays; a new camera replaces them.
_last_camera: tuple = (None, None, None)


def _clip_matrix(modelview, projection) -> np.ndarray:
    """``projection @ modelview`` up to an exact power-of-two factor (read only).

    Homogeneous coordinates ignore a common factor (``ndc = clip[:3] / clip[3]``), so scaling the
    matrices changes no result, while huge or tiny (finite) matrices neither overflow nor underflow.
    """
    global _last_camera
    P, M = _matrix(projection, "projection"), _matrix(modelview, "modelview")
    key = P.tobytes() + M.tobytes()
    last_key, last_clip, _ = _last_camera
    if key == last_key:
        return last_clip
    A = _power_of_two_scaled(_power_of_two_scaled(P) @ _power_of_two_scaled(M))
    A.setflags(write=False)
    _last_camera = (key, A, None)
    return A


def _inverse_of(modelview, projection) -> np.ndarray:
    """The inverse of ``projection @ modelview`` (up to a power of two), or a ValueError if it is singular.

    Rows and columns are first scaled by powers of two (exactly), so that a camera whose axes have
    very different units (a 2D plot of x in [0, 1e14] against y in [0, 1]) is not taken for singular.
    """
    global _last_camera
    A = _clip_matrix(modelview, projection)
    key, clip, inverse = _last_camera
    if inverse is not None and clip is A:
        return inverse
    rows = -np.frexp(np.abs(A).max(axis=1))[1]
    B = np.ldexp(A, rows[:, None])
    cols = -np.frexp(np.abs(B).max(axis=0))[1]
    B = np.ldexp(B, cols[None, :])  # B = diag(2**rows) @ A @ diag(2**cols)
    cond = np.linalg.cond(B)
    if not np.isfinite(cond) or cond > SINGULAR_COND:
        raise ValueError(
            "projection @ modelview is singular (or nearly so): gluUnProject cannot invert it; "
            "check that modelview and projection are invertible (non-zero scale, near != far, ...)"
        )
    inverse = np.ldexp(np.ldexp(np.linalg.inv(B), cols[:, None]), rows[None, :])
    inverse.setflags(write=False)
    if clip is A:
        _last_camera = (key, A, inverse)
    return inverse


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
    w = _points(win, "win", " as (xwin, ywin, zwin)")
    vp = check_viewport(viewport)
    inv = _inverse_of(modelview, projection)
    with np.errstate(over="ignore", invalid="ignore"):
        ndc = np.empty(w.shape[:-1] + (4,))
        ndc[..., 0] = (w[..., 0] / 2 - vp[0] / 2) / (vp[2] / 4) - 1.0
        ndc[..., 1] = (w[..., 1] / 2 - vp[1] / 2) / (vp[3] / 4) - 1.0
        ndc[..., 2] = 2.0 * w[..., 2] - 1.0
        ndc[..., 3] = 1.0
        obj = ndc @ inv.T
        if np.any(obj[..., 3] == 0):
            raise ValueError("win maps to a point at infinity (w = 0): no object coordinates")
        out = obj[..., :3] / obj[..., 3:]
    return check_finite_result(out, lambda: f"unproject(win={w.tolist()}, ...)")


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
    with np.errstate(over="ignore", invalid="ignore"):
        M[0, 0], M[1, 1] = vp[2] / dx, vp[3] / dy
        M[0, 3] = (vp[2] / 2 - (x - vp[0])) / (dx / 2)
        M[1, 3] = (vp[3] / 2 - (y - vp[1])) / (dy / 2)
    return check_finite_result(M, f"pick_matrix(x={x}, y={y}, dx={dx}, dy={dy}, viewport={vp.tolist()})")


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
    x, y = as_scalar(x, "x"), as_scalar(y, "y")
    with np.errstate(over="ignore"):
        return check_finite_result(np.array([x, h - y]), f"window_from_top_left(x={x}, y={y}, window_height={h})")


def eye_position(modelview) -> np.ndarray:
    """Where the eye (camera) is in world coordinates: the inverse modelview applied to the origin.

    >>> eye_position(look_at([1, 2, 3], [0, 0, 0], [0, 0, 1])).round(12).tolist()
    [1.0, 2.0, 3.0]
    """
    M = _matrix(modelview, "modelview")
    try:
        e = np.linalg.solve(M, [0.0, 0.0, 0.0, 1.0])
    except np.linalg.LinAlgError as exc:
        raise ValueError("modelview must be invertible (the eye of a singular modelview is undefined)") from exc
    if e[3] == 0:
        raise ValueError("modelview sends the eye to infinity (w = 0): it has no eye position")
    with np.errstate(over="ignore", invalid="ignore"):
        return check_finite_result(e[:3] / e[3], "eye_position(modelview)")


# ------------------------------------------------------------------ matplotlib axes (duck-typed)
def _linear_only(ax, axes=("x", "y")):
    for a in axes:
        scale = getattr(ax, f"get_{a}scale")()
        if scale != "linear":
            raise ValueError(f"ax must have linear scales for picking, got {a}scale={scale!r}")


def data_from_pixel(ax, x_px, y_px) -> np.ndarray:
    """Display pixel (matplotlib's ``event.x, event.y``, origin bottom-left) -> data coordinates of ``ax``.

    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 10); ax.set_ylim(0, 5); fig.canvas.draw()
    (0.0, 10.0)
    (0.0, 5.0)
    >>> data_from_pixel(ax, *ax.transData.transform((4, 2))).round(9).tolist()
    [4.0, 2.0]
    """
    return np.asarray(ax.transData.inverted().transform((as_scalar(x_px, "x_px"), as_scalar(y_px, "y_px"))))


def pixel_from_data(ax, points) -> np.ndarray:
    """Data coordinates ``(..., 2)`` of 2D axes -> display pixels (origin bottom-left), the same shape.

    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 10); ax.set_ylim(0, 5); fig.canvas.draw()
    (0.0, 10.0)
    (0.0, 5.0)
    >>> bool(np.allclose(data_from_pixel(ax, *pixel_from_data(ax, [4, 2])), [4, 2]))
    True
    """
    _linear_only(ax)
    X = as_finite(points, "points")
    if X.ndim == 0 or X.shape[-1] != 2:
        raise ValueError(f"points must have shape (..., 2), got {X.shape}")
    return np.asarray(ax.transData.transform(X.reshape(-1, 2))).reshape(X.shape)


def pixels_to_data(ax, tolerance_px) -> float:
    """A pixel distance in data units of ``ax``: the larger of its x and y extents (exact for an equal aspect).

    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 10); ax.set_ylim(0, 10); ax.set_aspect("equal"); fig.canvas.draw()
    (0.0, 10.0)
    (0.0, 10.0)
    >>> round(float(pixels_to_data(ax, 5) / (10 / ax.bbox.height * 5)), 9)
    1.0
    """
    tol = as_scalar(tolerance_px, "tolerance_px", nonnegative=True)
    _linear_only(ax)
    inv = ax.transData.inverted()
    p0, px, py = inv.transform([(0.0, 0.0), (tol, 0.0), (0.0, tol)])
    return float(max(np.linalg.norm(px - p0), np.linalg.norm(py - p0)))


def _pixels_to_ndc(A2, viewport):
    """(4, 4) map from clip coordinates whose x, y are the axes' 2D data coordinates to OpenGL clip coordinates.

    ``A2`` is the (3, 3) affine 2D data -> display pixels; the result sends pixels to NDC over ``viewport``.
    """
    x0, y0, w, h = viewport
    N = np.array([[2 / w, 0, 0, -2 * x0 / w - 1], [0, 2 / h, 0, -2 * y0 / h - 1], [0, 0, 1, 0], [0, 0, 0, 1]])
    G = np.eye(4)
    G[:2, :2], G[:2, 3] = A2[:2, :2], A2[:2, 2]
    return N @ G


def _axes_viewport(ax):
    b = ax.bbox
    return check_viewport((b.x0, b.y0, b.width, b.height))


def axes2d_camera(ax):
    """``(modelview, projection, viewport)`` equivalent to 2D matplotlib axes, for the OpenGL-style functions.

    World = data coordinates (z = 0 is the plane of the axes), window = display pixels
    (``event.x, event.y``), viewport = the axes' pixel box. The projection is orthographic
    (depth ``z`` in ``[-1, 1]``), so :func:`course.picking.dragging.drag_in_screen_plane` moves a point by
    the pixel delta converted to data units. Draw the figure first: the transforms follow the last draw.

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(); ax.set_xlim(0, 4); ax.set_ylim(0, 2); fig.canvas.draw()
    (0.0, 4.0)
    (0.0, 2.0)
    >>> M, P, vp = axes2d_camera(ax)
    >>> np.allclose(project([1, 1, 0], M, P, vp)[:2], ax.transData.transform((1, 1)))
    True
    """
    _linear_only(ax)
    vp = _axes_viewport(ax)
    A2 = np.asarray(ax.transData.get_affine().get_matrix())
    depth = np.diag([1.0, 1.0, -1.0, 1.0])  # glOrtho with near = -1, far = 1 along z
    return np.eye(4), _pixels_to_ndc(A2, vp) @ depth, vp


def axes3d_camera(ax):
    """``(modelview, projection, viewport)`` of an mplot3d ``Axes3D`` as it was last drawn, OpenGL-style.

    How mplot3d relates to OpenGL: ``ax.get_proj()`` returns one matrix
    ``M = projM @ viewM @ worldM`` (column vectors, like OpenGL): ``worldM`` scales the data
    limits to the box of ``ax.get_box_aspect()``, ``viewM`` is a look-at from the eye set by
    ``elev``/``azim``/``roll`` (the modelview's job), ``projM`` a perspective (or, with
    ``proj_type="ortho"``, orthographic) projection. ``proj3d.proj_transform`` divides by w and
    the result is not NDC but the 2D data coordinates of the axes, which ``ax.transData``
    maps to display pixels; and mplot3d's depth row is not OpenGL's (in perspective its clip z
    is constant). So here: modelview = identity (world = data coordinates); projection =
    (pixels -> NDC over the viewport) @ (the 2D ``transData``) @ ``M``, with ``M``'s depth row
    replaced by an OpenGL one whose near and far planes enclose the data box (near in front
    of the eye); viewport = the axes' pixel box. Then :func:`project` gives exactly the pixel
    where matplotlib draws a point, and ``zwin`` grows away from the eye.

    Linear scales only. Call ``fig.canvas.draw()`` after ``view_init``/``set_xlim`` so that the
    axes' pixel box is current (the widgets' redraws do this).

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> from mpl_toolkits.mplot3d import proj3d
    >>> fig = plt.figure(); ax = fig.add_subplot(projection="3d"); ax.view_init(30, 40); fig.canvas.draw()
    >>> M, P, vp = axes3d_camera(ax)
    >>> x, y, _ = proj3d.proj_transform(0.2, 0.3, 0.4, ax.get_proj())
    >>> np.allclose(project([0.2, 0.3, 0.4], M, P, vp)[:2], ax.transData.transform((x, y)))
    True
    """
    _linear_only(ax, ("x", "y", "z"))
    vp = _axes_viewport(ax)
    Mm = np.array(ax.get_proj(), dtype=float)
    (x0, x1), (y0, y1), (z0, z1) = ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()
    corners = box_corners([x0, y0, z0], [x1, y1, z1])
    Ch = np.c_[corners, np.ones(len(corners))]
    w = Ch @ Mm[3]
    G = Mm.copy()
    if np.allclose(Mm[3, :3], 0.0):  # orthographic: w is constant, depth is mplot3d's z / w
        s = (Ch @ Mm[2]) / w
        lo, hi = s.min(), s.max()
        pad = 0.5 * (hi - lo) + 1e-9
        lo, hi = lo - pad, hi + pad
        G[2] = (2.0 * Mm[2] - (hi + lo) * Mm[3]) / (hi - lo)
    else:  # perspective: w = -z_eye, the distance in front of the eye along the view axis
        n = 0.5 * w.min() if w.min() > 0 else 1e-3 * abs(w).max()  # the eye may sit inside a zoomed-in box
        f = 2.0 * abs(w).max()
        G[2] = (f + n) / (f - n) * Mm[3] - 2.0 * f * n / (f - n) * np.array([0.0, 0.0, 0.0, 1.0])
    A2 = np.asarray(ax.transData.get_affine().get_matrix())
    return np.eye(4), _pixels_to_ndc(A2, vp) @ G, vp
