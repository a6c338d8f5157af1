"""Input checks shared by the package: convert once, fail with a message that names the argument.

Numbers are real: complex values (whose imaginary part a float conversion would silently
drop) and text are a ``TypeError``, whatever the function.
"""

from __future__ import annotations

import numpy as np

#: dtype kinds accepted as real numbers: bool, signed and unsigned integers, floats, and
#: objects (converted one by one; a complex or non-numeric object then fails)
_REAL_KINDS = "biufO"


def _real_array(value, name: str, dtype=float) -> np.ndarray:
    """``value`` as a new array of ``dtype``; a TypeError naming ``name`` for anything that is not real numbers."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers, got {value!r}") from exc
    if raw.dtype.kind not in _REAL_KINDS:
        what = "complex values" if raw.dtype.kind == "c" else f"values of dtype {raw.dtype}"
        raise TypeError(f"{name} must be real numbers, got {what}: {value!r}")
    try:
        return np.array(raw, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers, got {value!r}") from exc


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
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf), got {arr.tolist()}")
    return arr


def as_scalar(value, name: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """Return ``value`` as a finite float, optionally checking its sign.

    >>> as_scalar(2, "length", positive=True)
    2.0
    """
    if isinstance(value, (str, bytes, complex, np.complexfloating)) or (
        isinstance(value, np.ndarray) and value.dtype.kind not in _REAL_KINDS
    ):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a number, got {value!r}") from exc
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    if positive and x <= 0:
        raise ValueError(f"{name} must be > 0, got {x}")
    if nonnegative and x < 0:
        raise ValueError(f"{name} must be >= 0, got {x}")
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


def check_finite_result(value, what: str) -> np.ndarray:
    """Return ``value`` as an array if every entry is finite; otherwise a ValueError saying ``what`` overflowed.

    For results computed from finite inputs that are too large (or too small) for float64.

    >>> check_finite_result([1e308 * 10], "ortho(left=-1e308, right=1e308, ...)")
    Traceback (most recent call last):
    ...
    ValueError: ortho(left=-1e308, right=1e308, ...) overflows float64 (the result has inf or NaN): use smaller values
    """
    arr = np.asarray(value)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} overflows float64 (the result has inf or NaN): use smaller values")
    return arr
