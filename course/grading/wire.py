"""Values as data across the sandbox boundary: a tagged JSON encoding, and never pickle.

The grader's checks (trusted) call the student's functions (in the sandbox) with arguments,
and get results back, as data only. :func:`encode` turns a value into JSON-able data and
:func:`decode` rebuilds it, strictly: anything that is not one of these kinds is refused,
so no object of the student's (with a rigged ``__eq__``, ``__array__`` or ``__float__``) can
reach a check, and nothing the sandbox sends is ever executed.

=================  ==================================================================
kind               encoding
=================  ==================================================================
None, bool, str    themselves
int                itself (``{"t": "int", "v": "<digits>"}`` beyond 2**53)
float              itself; NaN and infinities as ``{"t": "float", "v": "nan"}``
complex            ``{"t": "complex", "v": [re, im]}``
list               a JSON array
tuple              ``{"t": "tuple", "v": [...]}``
dict (str keys)    ``{"t": "dict", "v": {...}}``
numpy array        ``{"t": "ndarray", "dtype": "<f8", "shape": [..], "data": base64}``
                   (numeric and boolean dtypes only)
numpy scalar       ``{"t": "scalar", "dtype": "<f8", "data": base64}``
package object     ``{"t": "object", "type": "course.kinematics.chain.Chain", "fields": {...}}``,
                   rebuilt with its public constructor (``Chain``, ``Ray``, ``Node``...)
a check's function ``{"t": "callback", "id": k}`` (grader to student only: see :func:`encode`)
=================  ==================================================================

>>> import numpy as np
>>> value = {"q": np.array([0.5, -1.0]), "ok": (True, None), "n": np.int64(3), "x": float("nan")}
>>> back = decode(encode(value))
>>> back["q"], back["ok"], back["n"], type(back["n"]).__name__
(array([ 0.5, -1. ]), (True, None), np.int64(3), 'int64')
>>> decode({"t": "ndarray", "dtype": "|O", "shape": [1], "data": ""})
Traceback (most recent call last):
...
course.grading.wire.WireError: an array of dtype object cannot cross: only numbers and booleans
"""

from __future__ import annotations

import base64
import importlib
import inspect
import json
import math

import numpy as np

__all__ = ["WireError", "encode", "decode", "dumps", "loads", "MAX_DEPTH", "MAX_ITEMS"]

#: Nesting depth and number of values (array elements count once per array) one message may hold.
MAX_DEPTH = 32
MAX_ITEMS = 100_000
#: Bytes of array data one message may hold.
MAX_ARRAY_BYTES = 64 * 2**20
MAX_STR = 1_000_000
_SAFE_INT = 2**53
_NUMERIC_KINDS = "biufc"
#: Modules of the package whose public classes cross as data (the geometry and the results).
PACKAGE_MODULES = ("kinematics.chain", "kinematics.figure", "kinematics.analytic", "kinematics.solvers", "maths.linalg",
                   "maths.transforms", "maths.geometry", "picking.camera", "picking.rays", "picking.scene",
                   "picking.picking2d", "picking.selection", "picking.dragging")


class WireError(ValueError):
    """A value that cannot cross the boundary, or data that does not describe one."""


class _Context:
    """What one message may still hold, and how functions cross (see :func:`encode`, :func:`decode`)."""

    def __init__(self, callbacks: list | None = None, callback=None):
        self.items = 0
        self.array_bytes = 0
        self.callbacks, self.callback = callbacks, callback

    def item(self, depth: int):
        self.items += 1
        if self.items > MAX_ITEMS:
            raise WireError(f"more than {MAX_ITEMS} values in one message")
        if depth > MAX_DEPTH:
            raise WireError(f"values nested more than {MAX_DEPTH} deep")

    def array(self, nbytes: int):
        self.array_bytes += nbytes
        if self.array_bytes > MAX_ARRAY_BYTES:
            raise WireError(f"more than {MAX_ARRAY_BYTES // 2**20} MB of array data in one message")


def _dtype(text) -> np.dtype:
    if not isinstance(text, str) or len(text) > 8:
        raise WireError(f"bad dtype {text!r}")
    try:
        dt = np.dtype(text)
    except TypeError as exc:
        raise WireError(f"bad dtype {text!r}") from exc
    if dt.kind not in _NUMERIC_KINDS or dt.fields is not None or dt.subdtype is not None:
        name = "object" if dt.kind == "O" else str(dt)
        raise WireError(f"an array of dtype {name} cannot cross: only numbers and booleans")
    return dt


def _float(x: float):
    return x if math.isfinite(x) else {"t": "float", "v": repr(x)}


def _package_class(value) -> type | None:
    """The class of ``value`` if it is a public class of a data module of the package, else None."""
    cls = type(value)
    module = getattr(cls, "__module__", "")
    if module.startswith("course.") and module[7:] in PACKAGE_MODULES and not cls.__name__.startswith("_"):
        return cls
    return None


def _parameters(cls: type) -> list[str]:
    try:
        params = list(inspect.signature(cls).parameters.values())
    except (TypeError, ValueError) as exc:
        raise WireError(f"a {cls.__name__} cannot cross: its constructor cannot be read") from exc
    if any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in params):
        raise WireError(f"a {cls.__name__} cannot cross: its constructor takes *args or **kwargs")
    return [p.name for p in params]


def encode(value, *, callbacks: list | None = None, _depth: int = 0, _ctx: _Context | None = None):
    """JSON-able data for ``value``; :class:`WireError` names what cannot cross.

    Subclasses of the plain kinds cross as the plain kind (a named tuple as a tuple, a numpy
    matrix as an array): what crosses is the data, never the object. A public class of the
    package (``Chain``, ``Joint``, ``Ray``, ``Node``, ``IKResult``...) crosses as the values of
    its constructor's parameters, read from the attributes of the same names. With a list
    ``callbacks``, a function is appended to it and crosses as its index (the grader's checks
    hand their own functions to the student's this way: calls come back to the grader).
    """
    ctx = _Context(callbacks) if _ctx is None else _ctx
    ctx.item(_depth)
    deeper = {"_depth": _depth + 1, "_ctx": ctx}
    if value is None:
        return None
    if isinstance(value, np.generic):
        dt = _dtype(value.dtype.str)
        return {"t": "scalar", "dtype": dt.str, "data": base64.b64encode(np.asarray(value).tobytes()).decode()}
    if isinstance(value, bool):
        return bool(value)
    if isinstance(value, int):
        value = int(value)
        return value if abs(value) < _SAFE_INT else {"t": "int", "v": str(value)}
    if isinstance(value, float):
        return _float(float(value))
    if isinstance(value, complex):
        return {"t": "complex", "v": [_float(value.real), _float(value.imag)]}
    if isinstance(value, str):
        if len(value) > MAX_STR:
            raise WireError(f"a string longer than {MAX_STR} characters")
        return str(value)
    if isinstance(value, np.ndarray):
        arr = np.ascontiguousarray(np.asarray(value).view(np.ndarray))
        dt = _dtype(arr.dtype.str)
        ctx.array(arr.nbytes)
        return {"t": "ndarray", "dtype": dt.str, "shape": list(arr.shape),
                "data": base64.b64encode(arr.tobytes()).decode()}
    cls = _package_class(value)
    if cls is not None:
        fields = {}
        for name in _parameters(cls):
            try:
                fields[name] = encode(getattr(value, name), **deeper)
            except AttributeError as exc:
                raise WireError(f"a {cls.__name__} cannot cross: it has no attribute {name!r}") from exc
        return {"t": "object", "type": f"{cls.__module__}.{cls.__name__}", "fields": fields}
    if isinstance(value, tuple):
        return {"t": "tuple", "v": [encode(v, **deeper) for v in tuple(value)]}
    if isinstance(value, list):
        return [encode(v, **deeper) for v in list(value)]
    if isinstance(value, dict):
        items = dict(value)
        for k in items:
            if not isinstance(k, str):
                raise WireError(f"a dict with a key of type {type(k).__name__} (only str keys cross)")
        return {"t": "dict", "v": {str(k): encode(v, **deeper) for k, v in items.items()}}
    if ctx.callbacks is not None and callable(value) and not isinstance(value, type):
        if getattr(value, "crosses_the_boundary", False):
            raise WireError("a proxy to the student's code cannot be passed to the student's code")
        ctx.callbacks.append(value)
        return {"t": "callback", "id": len(ctx.callbacks) - 1}
    raise WireError(f"a value of type {type(value).__name__} cannot cross (numbers, strings, lists, tuples, "
                    "dicts, numpy arrays and the package's objects only)")


def decode(data, *, callback=None, _depth: int = 0, _ctx: _Context | None = None):
    """The value ``data`` describes (the inverse of :func:`encode`); :class:`WireError` if it is malformed.

    ``callback(index)`` makes the function a callback index stands for; without it, a
    callback is refused (the student's code can send none to the grader).

    >>> decode({"t": "int", "v": "--5"})
    Traceback (most recent call last):
    ...
    course.grading.wire.WireError: malformed data (ValueError: invalid literal for int() with base 10: '--5')
    """
    if _ctx is None:  # the top: whatever a forged message makes the decoding raise is a WireError
        try:
            return decode(data, callback=callback, _depth=_depth, _ctx=_Context(callback=callback))
        except WireError:
            raise
        except (ValueError, TypeError, OverflowError, KeyError, IndexError, AttributeError, MemoryError,
                RecursionError) as exc:
            raise WireError(f"malformed data ({type(exc).__name__}: {str(exc)[:200]})") from exc
    ctx = _ctx
    ctx.item(_depth)
    deeper = {"_depth": _depth + 1, "_ctx": ctx}
    if data is None or isinstance(data, bool):
        return data
    if isinstance(data, int):
        return int(data)
    if isinstance(data, float):
        if not math.isfinite(data):
            raise WireError("a bare NaN or infinity (they are tagged)")
        return float(data)
    if isinstance(data, str):
        if len(data) > MAX_STR:
            raise WireError(f"a string longer than {MAX_STR} characters")
        return data
    if isinstance(data, list):
        return [decode(v, **deeper) for v in data]
    if not isinstance(data, dict):
        raise WireError(f"unexpected JSON value of type {type(data).__name__}")
    tag = data.get("t")
    try:
        if tag == "tuple":
            return tuple(decode(v, **deeper) for v in _list(data["v"]))
        if tag == "dict":
            items = data["v"]
            if not isinstance(items, dict):
                raise WireError("a dict's items must be an object")
            return {str(k): decode(v, **deeper) for k, v in items.items()}
        if tag == "float":
            text = data["v"]
            if text not in ("nan", "inf", "-inf"):
                raise WireError(f"bad float {text!r}")
            return float(text)
        if tag == "int":
            text = data["v"]
            if not isinstance(text, str) or len(text) > 400 or not text.lstrip("-").isdigit():
                raise WireError("bad int")
            return int(text)
        if tag == "complex":
            re_, im = _list(data["v"])
            return complex(_number(decode(re_, **deeper)), _number(decode(im, **deeper)))
        if tag in ("ndarray", "scalar"):
            dt = _dtype(data["dtype"])
            raw = _bytes(data["data"])
            if tag == "scalar":
                if len(raw) != dt.itemsize:
                    raise WireError("a scalar's data does not match its dtype")
                return np.frombuffer(raw, dtype=dt)[0].copy()
            shape = data["shape"]
            if not isinstance(shape, list) or len(shape) > 32 or \
                    not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s for s in shape):
                raise WireError(f"bad shape {shape!r}")
            count = math.prod(shape)
            if count * dt.itemsize != len(raw):
                raise WireError(f"array data of {len(raw)} bytes does not fit shape {shape} and dtype {dt}")
            ctx.array(len(raw))
            return np.frombuffer(raw, dtype=dt).reshape(shape).copy()
        if tag == "object":
            return _package_object(data, deeper)
        if tag == "callback":
            index = data["id"]
            if ctx.callback is None:
                raise WireError("a function cannot cross in this direction")
            if not isinstance(index, int) or isinstance(index, bool) or index < 0:
                raise WireError("bad callback")
            return ctx.callback(index)
    except (KeyError, TypeError) as exc:
        raise WireError(f"malformed {tag!r} value: {type(exc).__name__}: {exc}") from exc
    raise WireError(f"unknown kind {tag!r}")


def _list(value) -> list:
    if not isinstance(value, list):
        raise WireError("expected a list")
    return value


def _number(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WireError("expected a number")
    return float(value)


def _bytes(text) -> bytes:
    if not isinstance(text, str) or len(text) > MAX_ARRAY_BYTES * 4 // 3 + 8:
        raise WireError("bad array data")
    try:
        return base64.b64decode(text.encode("ascii"), validate=True)
    except (ValueError, UnicodeEncodeError) as exc:
        raise WireError("array data is not base64") from exc


def _package_object(data: dict, deeper: dict):
    """A package object rebuilt with its public constructor (which validates the data)."""
    name = data["type"]
    module, _, cls_name = name.rpartition(".") if isinstance(name, str) else ("", "", "")
    if not module.startswith("course.") or module[7:] not in PACKAGE_MODULES or not cls_name.isidentifier() \
            or cls_name.startswith("_"):
        raise WireError(f"not a class of the package: {str(name)[:80]!r}")
    cls = getattr(importlib.import_module(module), cls_name, None)
    if not isinstance(cls, type) or cls.__module__ != module:
        raise WireError(f"not a class of the package: {name!r}")
    fields = data["fields"]
    names = _parameters(cls)
    if not isinstance(fields, dict) or set(fields) != set(names):
        raise WireError(f"a {cls_name} needs exactly the fields {names}")
    values = {k: decode(fields[k], **deeper) for k in names}
    try:
        return cls(**values)
    except (ValueError, TypeError) as exc:  # the public constructors validate their data
        raise WireError(f"not a valid {cls_name}: {exc}") from exc


def _no_constant(name: str):
    raise WireError(f"a bare {name} in JSON (they are tagged)")


def dumps(value) -> bytes:
    """``value`` encoded as UTF-8 JSON bytes."""
    return json.dumps(encode(value), allow_nan=False, separators=(",", ":")).encode("utf-8")


def loads(raw: bytes):
    """The value that :func:`dumps` bytes describe (strict: :class:`WireError` on anything else)."""
    return decode(parse(raw))


def parse(raw: bytes):
    """Strict JSON (no NaN literals) from untrusted bytes; :class:`WireError` when it is not."""
    try:
        return json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError, ValueError) as exc:
        if isinstance(exc, WireError):
            raise
        raise WireError(f"not valid JSON: {type(exc).__name__}") from exc
