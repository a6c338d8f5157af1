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
Joint, Chain       ``{"t": "Joint", ...}``, rebuilt with the public constructors
=================  ==================================================================

>>> import numpy as np
>>> value = {"q": np.array([0.5, -1.0]), "ok": (True, None), "n": np.int64(3), "x": float("nan")}
>>> back = decode(encode(value))
>>> back["q"], back["ok"], back["n"], type(back["n"]).__name__
(array([ 0.5, -1. ]), (True, None), np.int64(3), 'int64')
>>> decode({"t": "ndarray", "dtype": "|O", "shape": [1], "data": ""})
Traceback (most recent call last):
...
course.wire.WireError: an array of dtype object cannot cross: only numbers and booleans
"""

from __future__ import annotations

import base64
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


class WireError(ValueError):
    """A value that cannot cross the boundary, or data that does not describe one."""


class _Budget:
    def __init__(self):
        self.items = 0
        self.array_bytes = 0

    def item(self):
        self.items += 1
        if self.items > MAX_ITEMS:
            raise WireError(f"more than {MAX_ITEMS} values in one message")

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


def encode(value, *, _depth: int = 0, _budget: _Budget | None = None):
    """JSON-able data for ``value``; :class:`WireError` names what cannot cross.

    Subclasses of the plain kinds cross as the plain kind (a named tuple as a tuple, a numpy
    matrix as an array): what crosses is the data, never the object.
    """
    budget = _Budget() if _budget is None else _budget
    budget.item()
    if _depth > MAX_DEPTH:
        raise WireError(f"values nested more than {MAX_DEPTH} deep")
    deeper = {"_depth": _depth + 1, "_budget": budget}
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
        budget.array(arr.nbytes)
        return {"t": "ndarray", "dtype": dt.str, "shape": list(arr.shape),
                "data": base64.b64encode(arr.tobytes()).decode()}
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
    from .chain import Chain, Joint

    if isinstance(value, Joint):
        return {"t": "Joint", "kind": value.kind, "axis": encode(tuple(value.axis), **deeper),
                "length": _float(float(value.length)), "limits": encode(tuple(value.limits), **deeper),
                "name": value.name if isinstance(value.name, str) else None}
    if isinstance(value, Chain):
        return {"t": "Chain", "joints": [encode(j, **deeper) for j in value.joints], "dim": int(value.dim),
                "base": encode(np.asarray(value.base), **deeper), "tip": encode(np.asarray(value.tip), **deeper)}
    raise WireError(f"a value of type {type(value).__name__} cannot cross (numbers, strings, lists, tuples, "
                    "dicts, numpy arrays and Chain/Joint only)")


def decode(data, *, _depth: int = 0, _budget: _Budget | None = None):
    """The value ``data`` describes (the inverse of :func:`encode`); :class:`WireError` if it is malformed."""
    budget = _Budget() if _budget is None else _budget
    budget.item()
    if _depth > MAX_DEPTH:
        raise WireError(f"values nested more than {MAX_DEPTH} deep")
    deeper = {"_depth": _depth + 1, "_budget": budget}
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
            budget.array(len(raw))
            return np.frombuffer(raw, dtype=dt).reshape(shape).copy()
        if tag in ("Joint", "Chain"):
            return _package_object(tag, data, deeper)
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


def _package_object(tag: str, data: dict, deeper: dict):
    from .chain import Chain, Joint

    try:
        if tag == "Joint":
            name = data.get("name")
            if name is not None and not isinstance(name, str):
                raise WireError("a Joint's name must be a string or null")
            return Joint(str(data["kind"]), decode(data["axis"], **deeper), decode(data["length"], **deeper),
                         decode(data["limits"], **deeper), name)
        joints = [decode(j, **deeper) for j in _list(data["joints"])]
        if not all(isinstance(j, Joint) for j in joints):
            raise WireError("a Chain's joints must be Joints")
        return Chain(joints, dim=decode(data["dim"], **deeper), base=decode(data["base"], **deeper),
                     tip=decode(data["tip"], **deeper))
    except WireError:
        raise
    except (ValueError, TypeError) as exc:  # the public constructors validate their data
        raise WireError(f"not a valid {tag}: {exc}") from exc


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
