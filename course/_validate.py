"""Input checks shared by the package: convert once, fail with a message that names the argument.

Numbers are real: complex values (whose imaginary part a float conversion would silently
drop) and text are a ``TypeError``, whatever the function. A Python integer too large for a
float (``10**400``) and a ragged nested list are a ``ValueError`` naming the argument, like NaN.
"""

from __future__ import annotations

import numpy as np

#: dtype kinds accepted as real numbers: bool, signed and unsigned integers, floats, and
#: objects (converted one by one; a complex or non-numeric object then fails)
_REAL_KINDS = "biufO"


TOO_LARGE = "an integer too large for a float"


def _short(value) -> str:
    """``repr(value)``, cut to 80 characters (a 400-digit integer is not a message)."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _real_array(value, name: str, dtype=float) -> np.ndarray:
    """``value`` as a new array of ``dtype``; a TypeError naming ``name`` for anything that is not real numbers.

    A ragged nested list, or an integer too large for a float, is a ValueError naming ``name``.
    """
    if value is None:  # (numpy would make it NaN)
        raise TypeError(f"{name} must be an array of real numbers, got None")
    try:
        raw = np.asarray(value)
    except ValueError as exc:  # numpy: "setting an array element with a sequence ... inhomogeneous shape"
        raise ValueError(f"{name} must be a rectangular array of numbers (rows of equal lengths), "
                         f"got {_short(value)}") from exc
    except TypeError as exc:
        raise TypeError(f"{name} must be an array of real numbers, got {_short(value)}") from exc
    if raw.dtype.kind not in _REAL_KINDS:
        what = "complex values" if raw.dtype.kind == "c" else f"values of dtype {raw.dtype}"
        raise TypeError(f"{name} must be real numbers, got {what}: {_short(value)}")
    try:
        return np.array(raw, dtype=dtype)
    except OverflowError as exc:
        raise ValueError(f"{name} must be finite numbers, got {TOO_LARGE}") from exc
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers, got {_short(value)}") from exc


def as_real(value, name: str) -> np.ndarray:
    """``value`` as a new float array of real numbers; NaN and inf are allowed (e.g. a diverging loop's errors).

    >>> as_real([1, float("nan")], "errors")
    array([ 1., nan])
    """
    return _real_array(value, name)


def as_finite(value, name: str, *, shape: tuple | None = None, dtype=float) -> np.ndarray:
    """Return ``value`` as a new finite float array, checking its shape.

    ``shape`` may contain ``None`` for a free dimension. The message names ``name``.

    >>> as_finite([1, 2], "target", shape=(2,))
    array([1., 2.])
    >>> as_finite([1 + 2j, 0], "target")
    Traceback (most recent call last):
    ...
    TypeError: target must be real numbers, got complex values: [(1+2j), 0]
    """
    arr = _real_array(value, name, dtype)
    if shape is not None:
        if arr.ndim != len(shape) or any(
            want is not None and got != want for got, want in zip(arr.shape, shape, strict=False)
        ):
            want = "(" + ", ".join("any" if s is None else str(s) for s in shape)
            want += ",)" if len(shape) == 1 else ")"
            raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite (no NaN or inf), got {arr.tolist()}")
    return arr


def as_scalar(value, name: str, *, positive: bool = False, nonnegative: bool = False,
              maximum: float | None = None) -> float:
    """Return ``value`` as a finite float, optionally checking its sign and an upper bound.

    >>> as_scalar(2, "length", positive=True)
    2.0
    >>> as_scalar(1.5, "alpha", nonnegative=True, maximum=1.0)
    Traceback (most recent call last):
    ...
    ValueError: alpha must be <= 1, got 1.5
    """
    if isinstance(value, (str, bytes, complex, np.complexfloating)) or (
        isinstance(value, np.ndarray) and value.dtype.kind not in _REAL_KINDS
    ):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        x = float(value)
    except OverflowError as exc:
        raise ValueError(f"{name} must be a finite number, got {TOO_LARGE}") from exc
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a number, got {_short(value)}") from exc
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    if positive and x <= 0:
        raise ValueError(f"{name} must be > 0, got {x}")
    if nonnegative and x < 0:
        raise ValueError(f"{name} must be >= 0, got {x}")
    if maximum is not None and x > maximum:
        raise ValueError(f"{name} must be <= {maximum:g}, got {x:g}")
    return x


def as_q(q, n: int, name: str = "q", *, batch: bool = True) -> np.ndarray:
    """Return joint parameters as a float array of shape ``(n,)`` or, if allowed, ``(B, n)``.

    >>> as_q([0, 1], 2).shape
    (2,)
    """
    arr = _real_array(q, name)
    ok = (arr.ndim == 1 and arr.shape[0] == n) or (batch and arr.ndim == 2 and arr.shape[1] == n)
    if not ok:
        want = f"({n},)" + (f" or (B, {n})" if batch else "")
        raise ValueError(f"{name} must have shape {want} for this chain of {n} joints, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf), got {arr.tolist()}")
    return arr


def check_finite_result(value, what) -> np.ndarray:
    """Return ``value`` as an array if every entry is finite; otherwise a ValueError saying ``what`` overflowed.

    For results computed from finite inputs that are too large (or too small) for float64.
    ``what`` is a string, or a function that makes it (called only on failure: a hot path
    does not format its inputs for a message it never shows).

    >>> check_finite_result([1e308 * 10], "ortho(left=-1e308, right=1e308, ...)")
    Traceback (most recent call last):
    ...
    ValueError: ortho(left=-1e308, right=1e308, ...) overflows float64 (the result has inf or NaN): use smaller values
    """
    arr = np.asarray(value)
    if not np.isfinite(arr).all():
        what = what() if callable(what) else what
        raise ValueError(f"{what} overflows float64 (the result has inf or NaN): use smaller values")
    return arr


def as_int(value, name: str, *, minimum: int = 0, maximum: int | None = None) -> int:
    """Return ``value`` as an ``int`` in ``[minimum, maximum]``; bools and floats are refused (ValueError).

    >>> as_int(3, "samples", minimum=1)
    3
    >>> as_int(2.5, "samples")
    Traceback (most recent call last):
    ...
    ValueError: samples must be an integer >= 0, got 2.5
    """
    if isinstance(value, (str, bytes, complex, np.complexfloating)):
        raise TypeError(f"{name} must be an integer, got {_short(value)}")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < minimum or \
            (maximum is not None and value > maximum):
        bounds = f">= {minimum}" if maximum is None else f"in {minimum}..{maximum}"
        raise ValueError(f"{name} must be an integer {bounds}, got {_short(value)}")
    return int(value)


def as_axes(ax, name: str = "ax", *, dim: int = 2, what: str = "to draw in 3D"):
    """``ax`` if it is matplotlib axes (``projection="3d"`` ones for ``dim=3``, needed ``what``); else a
    TypeError (ValueError) naming ``name``."""
    from matplotlib.axes import Axes

    if not isinstance(ax, Axes):
        raise TypeError(f"{name} must be matplotlib axes (fig, ax = plt.subplots()), got {_short(ax)}")
    if dim == 3 and not hasattr(ax, "set_zlim"):
        raise ValueError(f"{name} must be 3D axes (fig.add_subplot(projection='3d')) {what}")
    return ax


#: Largest pixel coordinate or pixel tolerance accepted: a screen is far smaller, and beyond it
#: unprojection and squared pixel distances lose all precision.
PIXEL_BOUND = 1e9


def as_pixel(value, name: str, *, nonnegative: bool = False) -> float:
    """A pixel coordinate (or tolerance) as a float of magnitude at most :data:`PIXEL_BOUND`.

    >>> as_pixel(1e308, "y")
    Traceback (most recent call last):
    ...
    ValueError: y must be a pixel coordinate of magnitude <= 1e+09, got 1e+308
    """
    x = as_scalar(value, name, nonnegative=nonnegative)
    if abs(x) > PIXEL_BOUND:
        raise ValueError(f"{name} must be a pixel coordinate of magnitude <= {PIXEL_BOUND:g}, got {x:g}")
    return x


def as_sequence(value, name: str, expected: str = "a list") -> tuple:
    """``value`` (a list, a tuple or another iterable that is not text or a dict) as a tuple; else a
    TypeError naming ``name`` and what was ``expected``.

    >>> as_sequence("abc", "joints", "a sequence of Joint")
    Traceback (most recent call last):
    ...
    TypeError: joints must be a sequence of Joint, got 'abc'
    """
    if isinstance(value, (str, bytes, dict)) or not np.iterable(value):
        raise TypeError(f"{name} must be {expected}, got {_short(value)}")
    return tuple(value)


def as_flag(value, name: str) -> bool:
    """Return ``value`` as a ``bool``: only True, False (and numpy's bools) are flags.

    >>> as_flag(True, "record_history")
    True
    """
    if value is True or value is False:  # the common case, at every solve
        return value
    if not isinstance(value, np.bool_):
        raise ValueError(f"{name} must be True or False, got {_short(value)}")
    return bool(value)


def check_magnitude(arr: np.ndarray, name: str, bound: float) -> np.ndarray:
    """``arr`` (finite floats) if no entry exceeds ``bound`` in magnitude; otherwise a ValueError naming ``name``.

    >>> check_magnitude(np.array([1e301]), "q", 1e300)
    Traceback (most recent call last):
    ...
    ValueError: q must have entries of magnitude <= 1e+300, got 1e+301
    """
    big = float(np.max(np.abs(arr), initial=0.0))
    if big > bound:
        raise ValueError(f"{name} must have entries of magnitude <= {bound:g}, got {big:.3g}")
    return arr


def as_camera(camera, name: str = "camera") -> tuple:
    """``(modelview (4, 4), projection (4, 4), viewport (4,))`` from a triple, each finite; messages name ``name``.

    >>> [a.shape for a in as_camera((np.eye(4), np.eye(4), (0, 0, 100, 100)))]
    [(4, 4), (4, 4), (4,)]
    """
    if not isinstance(camera, (tuple, list)) or len(camera) != 3:
        raise TypeError(f"{name} must be a triple (modelview, projection, viewport), got {_short(camera)}")
    return (as_finite(camera[0], f"{name}'s modelview", shape=(4, 4)),
            as_finite(camera[1], f"{name}'s projection", shape=(4, 4)),
            as_finite(camera[2], f"{name}'s viewport", shape=(4,)))


def as_text(value, name: str, *, optional: bool = False) -> str | None:
    """``value`` if it is a string (or None, when ``optional``); otherwise a TypeError naming ``name``.

    >>> as_text(None, "title", optional=True) is None
    True
    """
    if not (isinstance(value, str) or (optional and value is None)):
        raise TypeError(f"{name} must be a string{' or None' if optional else ''}, got {_short(value)}")
    return value
