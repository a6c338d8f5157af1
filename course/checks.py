"""Checks for the graded exercises: points per question, instant and specific feedback.

A check cell of an exercise notebook builds a :class:`Question`, registers its parts (each
worth some points) and reports::

    q = Question("fk-planar", points=3, answer="end_frame", forbid=["course.chain.Chain.frames"])

    @q.part(1, "one link of length 2 at q = [0] is a translation by (2, 0)")
    def _(end_frame):
        expect_close(end_frame([2.0], [0.0]), trans2(2, 0), "end_frame([2.0], [0.0])")

    @q.part(2, "random arms: the rotation block turns by the sum of the angles")
    def _(end_frame, rng):                # a second parameter receives a random generator
        q = rng.uniform(-np.pi, np.pi, 3)
        ...

    q.report()

The same check cells run in two places:

- in the student's notebook, as a **self-check** (:class:`LocalBackend`, the default): the
  answer is looked up in the notebook's namespace and called directly; random inputs are the
  same at every run, so the feedback is reproducible;
- in the instructor's grader (:mod:`course.grader`), which runs the check cells, hidden tests
  included, in its own trusted process and gives them a backend whose answer is a proxy to the
  student's function in a sandbox (:func:`use_backend`). Random inputs then come from a seed
  drawn for that grading run, so answers cannot be tailored to them. Only the values the
  student's functions return cross that boundary: nothing a notebook does to its own namespace
  or output can change the official grade.

The part receives the student's function, wrapped so that:

- ``NotImplementedError`` stops the question: "not implemented", 0 points, never an error;
- any other exception is reported with the input that caused it ("your function raised
  ValueError(...) when called as end_frame([2.0], [0.0])") and costs that part only;
- a call into the package's (or numpy's) implementation of the very thing asked - the
  ``forbid`` list - or into a private function of the package earns 0 for the whole question.

An answer may also be a value rather than a function (``expects="value"``): a number, a
choice among options, a ranking; :func:`expect_number`, :func:`expect_choice` and
:func:`expect_ranking` check those. Feedback names the symptom of common mistakes: values
that are the negative, the transpose, a multiple or the degrees of the expected ones are
recognised (:func:`diagnose`), a check may list its own :class:`Mistake` values, and
:func:`describe_convergence` tells how an iterative loop failed.

>>> q = Question("demo", points=2, answer="double", namespace={"double": lambda x: 2 * x})
>>> @q.part(1, "double(2) is 4")
... def _(double):
...     expect_close(double(2), 4, "double(2)")
>>> @q.part(1, "double(1.5) is 3")
... def _(double):
...     expect_close(double(1.5), 3.5, "double(1.5)")
>>> r = q.run()
>>> r.points, r.max_points, r.status
(1.0, 2, 'partial')
>>> print(r.parts[1].message)
double(1.5) differs: expected 3.5, got 3.0
"""

from __future__ import annotations

import ast
import builtins
import contextlib
import dis
import functools
import importlib
import importlib.util
import inspect
import math
import signal
import sys
import threading
import time
import types
import warnings
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ._validate import _short, as_finite, as_real, as_scalar, as_sequence, as_text

__all__ = [
    "RECORD_MIME",
    "Question",
    "QuestionResult",
    "PartResult",
    "Points",
    "CheckFailed",
    "Mistake",
    "fail",
    "expect",
    "expect_close",
    "expect_shape",
    "expect_number",
    "expect_choice",
    "expect_ranking",
    "diagnose",
    "describe_convergence",
    "expect_raises",
    "exception_names",
    "fmt",
    "forbidden_names",
    "private_names",
    "unresolved",
    "LocalBackend",
    "use_backend",
    "current_backend",
    "StudentError",
    "StudentCallFailed",
    "NotImplementedByStudent",
    "ForbiddenUse",
    "AnswerMissing",
]

#: MIME type of the record a check cell displays (kept for tools that read notebooks' outputs;
#: the official grade does not read it, see :mod:`course.grader`).
RECORD_MIME = "application/vnd.course.grade+json"

#: Statuses a question can end in ("flagged": the grader found a suspicious construct in the
#: answer's source and gave 0 for the instructor to review).
STATUSES = ("passed", "partial", "failed", "not implemented", "missing", "forbidden", "flagged", "check error")

#: The line a self-check adds to its report.
SELF_CHECK_NOTE = ("self-check: the official grade is computed by your instructor, "
                   "with hidden tests on fresh random inputs")


class CheckFailed(AssertionError):
    """A property of the answer does not hold; the message says which, where, expected and got."""


# -- what a call to the student's code can end in (raised by a backend's wrapped answer) ----------


class StudentError(Exception):
    """The student's code raised (or timed out): ``description`` says what, ``call`` how it was called.

    ``exc_types``: the names of the exception's classes, most derived first (empty when the call
    did not raise, e.g. it timed out), so that :func:`expect_raises` works across the grader's
    process boundary.
    """

    def __init__(self, description: str, call: str, exc_types: Sequence[str] = ()):
        super().__init__(description)
        self.description = description
        self.call = call
        self.exc_types = tuple(exc_types)


class StudentCallFailed(StudentError):
    """A call of the student's code gave nothing to check (it timed out, killed the sandbox, returned what
    cannot be read, or was not made); ``description`` says which, as the rest of "``call`` ...".
    """


class NotImplementedByStudent(Exception):
    """The student's code (``where``: the function that raised) is still a ``NotImplementedError`` stub."""

    def __init__(self, where: str = ""):
        super().__init__(where)
        self.where = where


class ForbiddenUse(Exception):
    """The answer uses ``path``, an implementation it was asked to write (``reason`` says why it is not allowed)."""

    def __init__(self, path: str, reason: str = "forbidden", line: str = ""):
        super().__init__(path)
        self.path = path
        self.reason = reason  # "forbidden" (a listed or private implementation) or "flagged" (suspicious)
        self.line = line


def _judge_record(record, forbidden: dict[str, str]) -> None:
    """:class:`ForbiddenUse` when a call's run-time record (:mod:`course.callwatch`) shows that it ran a
    forbidden implementation ("forbidden"), or that the record is missing or was fought ("flagged")."""
    from .callwatch import verdict

    found = verdict(record, forbidden)
    if found is not None:
        path, reason, line = found
        raise ForbiddenUse(path, reason="flagged" if reason == "tampered" else reason, line=line)


class AnswerMissing(Exception):
    """The answer is not there (not defined, not run, or of the wrong kind); the message says which."""


def fail(message: str):
    """Raise :class:`CheckFailed` with ``message``.

    >>> fail("column 1 differs")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: column 1 differs
    """
    raise CheckFailed(message)


def fmt(value, precision: int = 4) -> str:
    """A short, readable rendering of numbers and arrays for feedback messages.

    >>> fmt([0.1234567, 2.0])
    '[0.1235, 2.0]'
    >>> fmt(np.eye(2))
    '[[1.0, 0.0], [0.0, 1.0]]'
    >>> fmt(None)
    'None'
    """
    try:
        if value is None or isinstance(value, (str, bytes, dict)):
            raise TypeError
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        text = repr(value)
        return text if len(text) <= 200 else text[:197] + "..."
    if arr.size > 64:
        return f"<array of shape {arr.shape}>"
    rounded = np.round(arr, precision) + 0.0  # + 0.0 turns -0.0 into 0.0
    return str(rounded.tolist())


def expect(condition, message: str) -> None:
    """Fail with ``message`` unless ``condition`` holds.

    >>> expect(1 + 1 == 2, "arithmetic")
    """
    if not condition:
        fail(message)


def _as_array(value, what: str) -> np.ndarray:
    if value is None:
        fail(f"{what} returned None (is a `return` missing?)")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        fail(f"{what} should return (finite) numbers, got {fmt(value)}")
    return arr


# -- the author's arguments: a mistake in a check is an error where the check is written ----------------


def _author_tolerances(atol, rtol) -> tuple[float, float]:
    """``atol, rtol`` as floats >= 0; inf is allowed (then any finite value is close enough)."""
    return tuple(math.inf if isinstance(v, (float, np.floating)) and v == math.inf else
                 as_scalar(v, name, nonnegative=True) for v, name in ((atol, "atol"), (rtol, "rtol")))


def _author_mistakes(mistakes) -> tuple:
    mistakes = as_sequence(mistakes, "mistakes", "a sequence of Mistake")
    if not all(isinstance(m, Mistake) for m in mistakes):
        raise TypeError(f"mistakes must be a sequence of Mistake, got {_short(mistakes)}")
    return mistakes


def _author_paths(paths, name: str) -> list:
    """Dotted paths, as a list of strings."""
    paths = list(as_sequence(paths, name, "a list of dotted paths (strings)"))
    for path in paths:
        as_text(path, name)
    return paths


def _author_items(items, name: str) -> list:
    """A non-empty list or tuple (the options of a choice, the items of a ranking)."""
    if not isinstance(items, (list, tuple)) or not items:
        raise TypeError(f"{name} must be a non-empty list, got {_short(items)}")
    return list(items)


def expect_shape(value, shape: tuple, what: str) -> np.ndarray:
    """Convert ``value`` to a float array and check its shape; return the array.

    >>> expect_shape([[1, 2]], (2,), "f(q)")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: f(q) has shape (1, 2), expected shape (2,)
    >>> expect_shape(np.zeros((3, 2)), (2, 3), "J")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: J has shape (3, 2), expected shape (2, 3): rows and columns swapped?
    """
    if not isinstance(shape, tuple) or not all(isinstance(k, (int, np.integer)) and not isinstance(k, bool) and k >= 0
                                               for k in shape):
        raise TypeError(f"shape must be a tuple of integers >= 0, got {_short(shape)}")
    what = as_text(what, "what")
    arr = _as_array(value, what)
    shape = tuple(int(k) for k in shape)
    if arr.shape != shape:
        hint = ": rows and columns swapped?" if arr.ndim == 2 and arr.shape == shape[::-1] else ""
        fail(f"{what} has shape {arr.shape}, expected shape {shape}{hint}")
    return arr


def exception_names(exc: BaseException) -> tuple[str, ...]:
    """Names of the classes of ``exc``, most derived first (what crosses the grader's boundary).

    >>> exception_names(KeyError("q"))[:3]
    ('KeyError', 'LookupError', 'Exception')
    """
    return tuple(c.__name__ for c in type(exc).__mro__ if c not in (object, BaseException))


def expect_raises(exception, func: Callable, *args, what: str = "", **kwargs) -> StudentError:
    """Call the student's ``func(*args, **kwargs)``; it must raise ``exception`` (a class or its name).

    Use it for "bad input gets a clear error": the check passes when the student's function
    raises that exception (or a subclass), and says what happened otherwise.

    >>> q = Question("err", points=1, answer="f", namespace={"f": lambda x: 1 / x})
    >>> _ = q.part(1, "f(0) raises")(lambda f: expect_raises(ValueError, f, 0))
    >>> print(q.run().parts[0].message)
    f(0.0) raised ZeroDivisionError: division by zero, expected a ValueError
    """
    if isinstance(exception, str) and exception.isidentifier():
        name = exception
    elif isinstance(exception, type) and issubclass(exception, BaseException):
        name = exception.__name__
    else:
        raise TypeError(f"exception must be an exception class or its name, got {_short(exception)}")
    if not callable(func):
        raise TypeError(f"func must be the student's function, got {_short(func)}")
    try:
        out = func(*args, **kwargs)
    except StudentError as exc:
        if name in exc.exc_types:
            return exc
        if not exc.exc_types:
            raise  # it did not raise at all (timed out, killed the sandbox): reported as such
        fail(f"{exc.call} raised {exc.description}, expected a {name}")
    call = what or _call_text(getattr(func, "__name__", "your function"), args, kwargs)
    fail(f"{call} should raise a {name}, it returned {fmt(out)}")


# -- recognising common mistakes ----------------------------------------------------------------


@dataclass(frozen=True)
class Mistake:
    """A wrong value a check expects to see for a known mistake, and what to tell the student.

    ``value`` is the wrong answer (array_like) or a predicate ``value(actual) -> bool``.

    >>> m = Mistake([0.0, 1.0], "this is the axis in the joint's own frame: turn it into world coordinates")
    >>> m.matches(np.array([0.0, 1.0]))
    True
    """

    value: object
    message: str

    def __post_init__(self):
        if not callable(self.value):
            as_finite(self.value, "value")  # a wrong value to compare with: finite numbers
        as_text(self.message, "message")

    def matches(self, actual, *, atol: float = 1e-6, rtol: float = 1e-6) -> bool:
        """Whether ``actual`` is this mistake's value (or satisfies its predicate)."""
        if callable(self.value):
            try:
                return bool(self.value(actual))
            except Exception:  # noqa: BLE001 - a predicate that cannot judge this value does not match
                return False
        try:
            wrong = np.asarray(self.value, dtype=float)
            arr = np.asarray(actual, dtype=float)
        except (TypeError, ValueError):
            return False
        return arr.shape == wrong.shape and bool(np.allclose(arr, wrong, atol=atol, rtol=rtol))


def diagnose(actual, expected, mistakes: Iterable[Mistake] = (), *, atol: float = 1e-6,
             rtol: float = 1e-6) -> str:
    """What a wrong value suggests, in words a student understands ("" when nothing is recognised).

    The check's own ``mistakes`` come first; then the generic ones: the negative of the
    expected value (a sign), its transpose, a multiple of it (a missing or extra factor),
    degrees where radians are expected (and back).

    >>> diagnose([-1.0, -2.0], [1.0, 2.0])
    'it is the negative of the expected value: check a sign'
    >>> diagnose([2.0, 4.0], [1.0, 2.0])
    'it is 2 times the expected value: a factor too many or too few?'
    >>> diagnose(np.rad2deg([0.5, 1.0]), [0.5, 1.0])
    'it is the expected value in degrees: the API works in radians'
    >>> diagnose([1.0, 0.0], [1.0, 2.0])
    ''
    """
    exp = as_finite(expected, "expected")
    mistakes = _author_mistakes(mistakes)
    atol, rtol = _author_tolerances(atol, rtol)
    try:
        arr = np.asarray(actual, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return ""  # not numbers: nothing to recognise
    for m in mistakes:
        if m.matches(arr, atol=atol, rtol=rtol):
            return m.message
    if arr.shape != exp.shape or not np.all(np.isfinite(arr)) or not np.any(np.abs(exp) > atol):
        return ""

    def close(a, b):
        return bool(np.allclose(a, b, atol=atol, rtol=rtol))

    if close(arr, -exp):
        return "it is the negative of the expected value: check a sign"
    if exp.ndim == 2 and exp.shape[0] == exp.shape[1] and not close(exp, exp.T) and close(arr, exp.T):
        return "it is the transpose of the expected matrix: rows and columns swapped, or a product in the wrong order?"
    if close(arr, np.rad2deg(exp)):
        return "it is the expected value in degrees: the API works in radians"
    if close(arr, np.deg2rad(exp)):
        return "it is the expected value converted to radians once too often (it already was in radians)"
    # one number is always a multiple of another: name only the usual factors there
    scales = [float(np.vdot(exp, arr) / np.vdot(exp, exp))] if exp.size > 1 else [2.0, 0.5, 3.0, 1 / 3]
    for scale in scales:
        if abs(scale - 1.0) > 1e-3 and abs(scale) > 1e-9 and close(arr, scale * exp):
            return f"it is {scale:.3g} times the expected value: a factor too many or too few?"
    return ""


def expect_close(actual, expected, what: str, *, atol: float = 1e-6, rtol: float = 1e-6,
                 mistakes: Iterable[Mistake] = ()) -> np.ndarray:
    """Check ``actual`` against ``expected`` (shape, then values); return ``actual`` as an array.

    The message names ``what``, the first entry that differs, the expected and the actual
    value, and what a recognised wrong value suggests (:func:`diagnose`).

    >>> expect_close([1.0, 2.0], [1.0, 2.5], "f(q)")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: f(q) differs at index 1: expected [1.0, 2.5], got [1.0, 2.0]
    >>> expect_close([-1.0, -2.5], [1.0, 2.5], "f(q)")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: f(q) differs at index 0: expected [1.0, 2.5], got [-1.0, -2.5];
    it is the negative of the expected value: check a sign
    """
    expected = as_finite(expected, "expected")
    atol, rtol = _author_tolerances(atol, rtol)
    mistakes = _author_mistakes(mistakes)
    arr = expect_shape(actual, expected.shape, what)
    if not np.all(np.isfinite(arr)):
        fail(f"{what} contains NaN or inf: got {fmt(arr)}")
    if not np.allclose(arr, expected, atol=atol, rtol=rtol):
        hint = diagnose(arr, expected, mistakes, atol=atol, rtol=rtol)
        hint = f"; {hint}" if hint else ""
        if arr.ndim == 0:
            fail(f"{what} differs: expected {fmt(expected)}, got {fmt(arr)}{hint}")
        bad = np.argwhere(~np.isclose(arr, expected, atol=atol, rtol=rtol))[0]
        where = ", ".join(str(int(i)) for i in bad)
        fail(f"{what} differs at index {where}: expected {fmt(expected)}, got {fmt(arr)}{hint}")
    return arr


# -- structured answers: numbers, choices, rankings -------------------------------------------------


def expect_number(value, expected: float, what: str, *, atol: float = 0.0, rtol: float = 0.0,
                  mistakes: Iterable[Mistake] = ()) -> float:
    """A single finite number within ``atol + rtol * |expected|`` of ``expected``; returns it.

    >>> expect_number(0.49, 0.5, "your estimate", atol=0.02)
    0.49
    >>> expect_number("half", 0.5, "your estimate", atol=0.02)
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: your estimate should be a number, got 'half'
    >>> expect_number(28.65, 0.5, "your angle", atol=0.02)
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: your angle is 28.65, which is not within 0.02 of the expected value;
    it is the expected value in degrees: the API works in radians
    """
    expected = as_scalar(expected, "expected")
    atol, rtol = _author_tolerances(atol, rtol)
    what, mistakes = as_text(what, "what"), _author_mistakes(mistakes)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)) \
            and not (isinstance(value, np.ndarray) and value.size == 1 and value.dtype.kind in "iuf"):
        fail(f"{what} should be a number, got {fmt(value)}")
    try:
        x = float(np.asarray(value, dtype=float).reshape(()))
    except OverflowError:
        x = math.inf
    if not np.isfinite(x):
        fail(f"{what} should be a finite number, got {x}")
    tol = atol + rtol * abs(expected)
    if abs(x - expected) > tol:
        hint = diagnose(x, expected, mistakes, atol=max(tol, 1e-12), rtol=tol / abs(expected) if expected else 0.0)
        fail(f"{what} is {x:.6g}, which is not within {tol:.3g} of the expected value" + (f"; {hint}" if hint else ""))
    return x


def expect_choice(value, options: Sequence, correct, what: str, *, why: str = "") -> object:
    """``value`` must be one of ``options`` and equal ``correct``; ``why`` is said when it is not.

    Compute ``correct`` in the check (from an experiment with the package) rather than writing
    the letter, so that reading the check is doing the experiment.

    >>> expect_choice("b", ["a", "b", "c"], "b", "your choice")
    'b'
    >>> expect_choice("d", ["a", "b", "c"], "b", "your choice")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: your choice should be one of 'a', 'b', 'c', got 'd'
    """
    options = _author_items(options, "options")
    try:
        known = correct in options
    except ValueError:  # an array compared with the options
        known = False
    if not known:
        raise ValueError(f"correct must be one of the options {options}, got {_short(correct)}")
    what, why = as_text(what, "what"), as_text(why, "why")
    if isinstance(value, str):
        value = value.strip()
    if value not in options:
        fail(f"{what} should be one of {', '.join(repr(o) for o in options)}, got {fmt(value)}")
    if value != correct:
        fail(f"{what} {value!r} is not the right one" + (f": {why}" if why else ""))
    return value


def expect_ranking(value, correct: Sequence, what: str) -> list:
    """``value`` must order the same items as ``correct``; a wrong order says how many are in place.

    The message never gives the order away: it lists the items sorted, and counts the places.

    >>> expect_ranking(["pinv", "dls", "ccd"], ["pinv", "dls", "ccd"], "your ranking")
    ['pinv', 'dls', 'ccd']
    >>> expect_ranking(["dls", "pinv", "ccd"], ["pinv", "dls", "ccd"], "your ranking")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: your ranking is not the right order: 1 of 3 items in their place
    >>> expect_ranking(["dls", "ccd"], ["pinv", "dls", "ccd"], "your ranking")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: your ranking should order exactly 'ccd', 'dls', 'pinv', got ['dls', 'ccd']
    """
    correct, what = _author_items(correct, "correct"), as_text(what, "what")
    items = ", ".join(sorted(map(repr, correct)))
    if not isinstance(value, (list, tuple)):
        fail(f"{what} should be a list of {items} in some order, got {fmt(value)}")
    value = list(value)
    if sorted(map(repr, value)) != sorted(map(repr, correct)):
        fail(f"{what} should order exactly {items}, got {fmt(value)}")
    in_place = sum(got == want for got, want in zip(value, correct, strict=True))
    if in_place < len(value):
        fail(f"{what} is not the right order: {in_place} of {len(value)} items in their place")
    return value


# -- how an iterative loop failed -----------------------------------------------------------------


def describe_convergence(errors, tol: float) -> str:
    """|E| at the first steps and at the end, and what that pattern suggests.

    A growing error points at the sign of E, a frozen one at E (or q) not being updated, a
    crawl at J not being recomputed, a swing at a step that is too big.

    >>> print(describe_convergence([1.0, 1.5, 2.2, 9.0], tol=1e-6))
    |E| at steps 0, 1, 2: 1, 1.5, 2.2; at the end (step 3): 9.
    The error grows: your step moves away from the target; check the sign of E = target - f(q).
    >>> print(describe_convergence([1.0, 1.0, 1.0, 1.0], tol=1e-6))
    |E| at steps 0, 1, 2: 1, 1, 1; at the end (step 3): 1.
    The error does not change: are q and E = target - f(q) updated at every step?
    """
    e = as_real(errors, "errors").ravel()  # NaN and inf are allowed: they are what is described
    tol = as_scalar(tol, "tol", nonnegative=True)
    if e.size == 0:
        return "no step was recorded"
    first = ", ".join(f"{x:.3g}" for x in e[:3])
    text = f"|E| at steps {', '.join(str(k) for k in range(min(3, e.size)))}: {first}"
    if e.size > 3:
        text += f"; at the end (step {e.size - 1}): {e[-1]:.3g}"
    if e[-1] <= tol:
        return text + ". It converges."
    if not np.all(np.isfinite(e)):
        return text + ". The error becomes NaN or inf: a division by a tiny singular value, or an unclamped step?"
    d = np.diff(e)
    if e.size > 1 and np.all(np.abs(d) <= 1e-12 * max(e[0], 1e-300)):
        return text + ". The error does not change: are q and E = target - f(q) updated at every step?"
    if e.size > 1 and e[min(2, e.size - 1)] > e[0] * (1 + 1e-9) or e[-1] > e[0] * (1 + 1e-9):
        return text + ". The error grows: your step moves away from the target; check the sign of E = target - f(q)."
    signs = np.sign(d[np.abs(d) > 1e-12 * e[0]])
    if signs.size >= 4 and np.mean(signs[1:] != signs[:-1]) > 0.5:
        return text + ". The error goes up and down: is the step too big (is it clamped)?"
    return text + (". The error decreases, but too slowly to reach the tolerance: is J recomputed at the new q "
                   "at every step, and is the step not scaled down too much?")


# -- detecting answers that call the package's implementation -----------------------------


def _resolve(path: str):
    """Import ``a.b.C.meth`` and return ``(owner, attribute name, object)``."""
    parts = path.split(".")
    if parts[0] not in sys.modules and parts[0] != "course":
        raise ImportError(f"{parts[0]} is not imported")  # nothing can be using it: do not import it here
    for k in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        owner = obj
        for name in parts[k:-1]:
            owner = getattr(owner, name)
        return owner, parts[-1], getattr(owner, parts[-1])
    raise ImportError(f"cannot resolve {path!r}")


def unresolved(paths: Iterable[str]) -> list[str]:
    """The dotted paths of ``paths`` that do not name an existing object (a stale ``forbid`` list).

    >>> unresolved(["course.chain.Chain.jacobian", "course.chain.Chain.no_such_method"])
    ['course.chain.Chain.no_such_method']
    """
    out = []
    for path in paths:
        top = path.split(".")[0]
        if importlib.util.find_spec(top) is None:
            continue  # not installed here: nothing can call it
        importlib.import_module(top)
        try:
            _resolve(path)
        except (ImportError, AttributeError):
            out.append(path)
    return out


def _is_private(name: str) -> bool:
    return len(name) > 1 and name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


_PRIVATE: dict[str, str] | None = None
#: Modules of the grading machinery (sandbox, executor, wire format, judgement), not of the course.
_GRADING_MACHINERY = ("executor", "remote", "wire", "sandbox", "provenance", "worker", "grader", "grade", "results",
                      "callwatch", "cgroups")


def private_names() -> dict[str, str]:
    """Private names of the package (``_helper`` -> ``course.module._helper``), read from its source.

    Modules, module-level functions, classes and constants, and methods; answers may not use
    them (they are a map to copyable implementations), whatever module they later move to.

    >>> private_names()["_validate"]
    'course._validate'
    """
    global _PRIVATE
    if _PRIVATE is None:
        found: dict[str, str] = {}
        for path in sorted(Path(__file__).resolve().parent.glob("*.py")):
            if path.stem in _GRADING_MACHINERY:
                continue  # the grader's own modules: no implementation to copy (importing them is flagged)
            module = f"course.{path.stem}" if path.stem != "__init__" else "course"
            if _is_private(path.stem):
                found.setdefault(path.stem, module)
            try:
                tree = ast.parse(path.read_text(encoding="utf-8"))
            except (OSError, SyntaxError, UnicodeDecodeError):
                continue
            for node in tree.body:
                names: list[tuple[str, str]] = []
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    names.append((node.name, f"{module}.{node.name}"))
                    if isinstance(node, ast.ClassDef):
                        names += [(m.name, f"{module}.{node.name}.{m.name}") for m in node.body
                                  if isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef))]
                elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                    targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                    names += [(t.id, f"{module}.{t.id}") for t in targets if isinstance(t, ast.Name)]
                for name, dotted in names:
                    if _is_private(name):
                        found.setdefault(name, dotted)
        _PRIVATE = found
    return _PRIVATE


def _code_objects(code: types.CodeType) -> Iterable[types.CodeType]:
    yield code
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _code_objects(const)


def _loaded_globals(code: types.CodeType) -> set[str]:
    """Global names loaded anywhere in ``code`` (and nested functions)."""
    return {str(ins.argval).removeprefix("NULL + ").removesuffix(" + NULL")
            for co in _code_objects(code) for ins in dis.get_instructions(co)
            if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME")}


def _from_course(obj) -> bool:
    return str(getattr(obj, "__module__", "") or "").split(".")[0] == "course"


def forbidden_names(func: Callable, forbid: Iterable[str]) -> list[str]:
    """The entries of ``forbid`` (dotted paths) that ``func``'s code refers to, statically.

    Looks at the global names the code loads (resolving them in the function's globals,
    following helper functions defined by the student), at the attribute names it loads
    (``chain.jacobian(q)``, ``np.linalg.pinv(A)``), at default arguments and closures; any
    private name of the package (:func:`private_names`) counts as forbidden too.

    >>> import numpy as np
    >>> def cheat(A):
    ...     return np.linalg.pinv(A)
    >>> forbidden_names(cheat, ["numpy.linalg.pinv", "numpy.linalg.lstsq"])
    ['numpy.linalg.pinv']
    >>> def honest(A):
    ...     U, s, Vt = np.linalg.svd(A)
    ...     return Vt.T @ np.diag(1 / s) @ U.T
    >>> forbidden_names(honest, ["numpy.linalg.pinv"])
    []
    """
    targets = {}
    for path in forbid:
        try:
            targets[path] = _resolve(path)[2]
        except (ImportError, AttributeError):
            targets[path] = None
    private = private_names()
    found: set[str] = set()  # the very object was reached
    seen: set[int] = set()

    def judge(obj) -> None:
        for path, target in targets.items():
            if target is not None and obj is target:
                found.add(path)
        name = getattr(obj, "__name__", "")
        if callable(obj) and _from_course(obj) and _is_private(str(name)):
            found.add(private.get(name, f"{obj.__module__}.{name}"))

    for obj in (func, getattr(func, "func", None), getattr(func, "__wrapped__", None)):
        if obj is not None:  # the answer IS the implementation (an alias, a partial)
            judge(obj)

    def visit(f):
        f = inspect.unwrap(f) if callable(f) else f
        if isinstance(f, functools.partial):
            for obj in (f.func, *f.args, *f.keywords.values()):
                judge(obj)
                visit(obj)
            return
        code = getattr(f, "__code__", None)
        if code is None or id(code) in seen:
            return
        seen.add(id(code))
        globs = getattr(f, "__globals__", {})
        names = _loaded_globals(code)
        captured = [*(getattr(f, "__defaults__", None) or ()), *(getattr(f, "__kwdefaults__", None) or {}).values()]
        free = {}
        for var, cell in zip(code.co_freevars, getattr(f, "__closure__", None) or (), strict=False):
            try:
                captured.append(cell.cell_contents)
                free[var] = cell.cell_contents
            except ValueError:  # an empty cell
                continue
        for name in names:
            obj = globs.get(name, getattr(builtins, name, None))
            judge(obj)
            if isinstance(obj, (types.FunctionType, functools.partial)) and not _from_course(obj) \
                    and not str(getattr(obj, "__module__", "")).startswith("numpy"):
                visit(obj)  # a helper the student wrote
        for obj in captured:  # default arguments and closures: _fr=Chain.frames
            judge(obj)
            if isinstance(obj, (types.FunctionType, functools.partial)) and not _from_course(obj):
                visit(obj)
        for obj in _attribute_objects(code, globs, free):  # np.linalg.pinv, Chain.frames: the objects they name
            judge(obj)

    visit(func)
    # Only objects count: a name that merely looks like a forbidden one (np.linalg.solve where
    # course.solve is forbidden, an own object's .frames, a variable _q) is the student's. What a value
    # calls (chain.frames(q)) is seen at run time (course.callwatch).
    order = {path: k for k, path in enumerate(forbid)}
    return sorted(found, key=lambda p: (order.get(p, len(order)), p))


def _attribute_objects(code: types.CodeType, globs: dict, free: dict | None = None) -> list:
    """The objects that attribute chains from a global (or closed-over) module or class in ``code`` name
    (``np.linalg.pinv``, ``Chain.frames``), looked up without running any of the student's code."""
    out, free = [], free or {}
    for co in _code_objects(code):
        obj = None
        for ins in dis.get_instructions(co):
            if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME", "LOAD_DEREF", "LOAD_CLASSDEREF"):
                name = str(ins.argval).removeprefix("NULL + ").removesuffix(" + NULL")
                found = free.get(name) if ins.opname in ("LOAD_DEREF", "LOAD_CLASSDEREF") else \
                    globs.get(name, getattr(builtins, name, None))
                obj = found if isinstance(found, (types.ModuleType, type)) else None
            elif ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and obj is not None:
                attr = str(ins.argval).removeprefix("NULL|self + ").removesuffix(" + NULL|self")
                try:  # a module's own lookup (course's lazy names); a class's without running descriptors
                    value = getattr(obj, attr) if isinstance(obj, types.ModuleType) else inspect.getattr_static(obj,
                                                                                                              attr)
                except Exception:  # noqa: BLE001 - no such attribute, or a module that failed to give it
                    obj = None
                    continue
                value = value.__func__ if isinstance(value, (staticmethod, classmethod)) else value
                out.append(value)
                obj = value if isinstance(value, (types.ModuleType, type)) else None
            elif ins.opname not in ("CACHE", "PRECALL", "EXTENDED_ARG"):
                obj = None
    return out


# -- questions and their parts ------------------------------------------------------------------


@dataclass
class PartResult:
    """One part of a question: its points, whether it passed, and why not."""

    title: str
    points: float
    earned: float = 0.0
    passed: bool = False
    message: str = ""


@dataclass
class QuestionResult:
    """The result of a question; :meth:`Question.report` displays it."""

    grade_id: str
    points: float
    max_points: float
    status: str
    message: str = ""
    parts: list[PartResult] = field(default_factory=list)
    seconds: float = 0.0

    def record(self) -> dict:
        """The JSON-able record of this result."""
        return asdict(self)

    @classmethod
    def from_record(cls, record: dict) -> QuestionResult:
        """The result a :meth:`record` describes."""
        fields = {k: record[k] for k in ("grade_id", "points", "max_points", "status", "message", "seconds")
                  if k in record}
        return cls(parts=[PartResult(**p) for p in record.get("parts", [])], **fields)

    def text(self, *, note: str = "") -> str:
        """Human-readable feedback, one line per part (``note``: a last line, e.g. the self-check note)."""
        head = f"[{self.grade_id}] {_num(self.points)}/{_num(self.max_points)} points"
        lines = [head + (f" - {self.message}" if self.message else "")]
        for p in self.parts:
            mark = "ok  " if p.passed else "FAIL"
            line = f"  {mark} ({_num(p.points)} pt) {p.title}"
            if p.message and not p.passed:
                line += f"\n         {p.message}"
            lines.append(line)
        hidden = self.max_points - sum(p.points for p in self.parts)
        if hidden > 1e-9 and self.status not in ("not implemented", "missing", "forbidden", "flagged"):
            lines.append(f"  ({_num(hidden)} more point(s) are checked by hidden tests when graded)")
        if note:
            lines.append(f"  ({note})")
        return "\n".join(lines)


def _num(x: float) -> str:
    return f"{x:g}"


def _call_text(name: str, args, kwargs) -> str:
    pieces = [fmt(a) for a in args] + [f"{k}={fmt(v)}" for k, v in kwargs.items()]
    return f"{name}({', '.join(pieces)})"


def _innermost_function(exc: BaseException) -> str:
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    return tb.tb_frame.f_code.co_name if tb is not None else ""


# -- backends: where the answer comes from, and where the result goes -------------------------------


# -- arguments the student's function must leave as they were ------------------------------------


def _same(a, b) -> bool:
    """Whether ``b`` holds what ``a`` held: arrays, lists, tuples, dicts and numbers by value (NaN equals
    NaN); other objects by their public attributes, the same way."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape
                and a.dtype == b.dtype and bool(np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")))
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True
    if isinstance(a, (int, float, complex, str, bytes, bool, type(None))):
        return type(a) is type(b) and a == b
    if callable(a) or not hasattr(a, "__dict__"):
        return True  # functions, modules and opaque objects: nothing the check reads later
    public = {k: v for k, v in vars(a).items() if not k.startswith("_")}
    other = {k: v for k, v in getattr(b, "__dict__", {}).items() if not k.startswith("_")}
    return _same(public, other)


def argument_copies(args: tuple, kwargs: dict) -> tuple[tuple, dict]:
    """Deep copies of a call's arguments: the student's function gets these, the check keeps its own."""
    import copy

    def copied(value):
        try:
            return copy.deepcopy(value)
        except Exception:  # noqa: BLE001 - not copyable (a generator, a lock): passed as it is
            return value

    return tuple(copied(a) for a in args), {k: copied(v) for k, v in kwargs.items()}


def changed_arguments(func, before: tuple[tuple, dict], after: tuple[tuple, dict]) -> list[str]:
    """The arguments of ``func`` (named from its signature where it has one) that the call changed in place.

    >>> def scale(q, k=2.0):
    ...     q *= k
    ...     return q
    >>> q = np.ones(2)
    >>> before = argument_copies((q,), {})
    >>> _ = scale(q)
    >>> changed_arguments(scale, before, ((q,), {}))
    ['q']
    """
    try:
        names = [p.name for p in inspect.signature(func).parameters.values()
                 if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    except (TypeError, ValueError):
        names = []
    out = []
    for i, (old, new) in enumerate(zip(before[0], after[0], strict=True)):
        if not _same(old, new):
            out.append(names[i] if i < len(names) else f"argument {i + 1}")
    out += [k for k in before[1] if not _same(before[1][k], after[1].get(k))]
    return out


def changed_message(names: Sequence[str]) -> str:
    """What a part says when the student's function changed its arguments in place."""
    which = ", ".join(names[:5])
    plural = "s" if len(names) > 1 else ""
    return (f"changed its argument{plural} {which} in place: a function must leave its inputs as they were "
            "(work on a copy, e.g. `q = np.array(q, dtype=float)`)")


class _OverTime(BaseException):
    """A call of the student's function ran past its time limit (raised by an alarm in the main thread)."""


@contextlib.contextmanager
def _time_limit(seconds: float):
    """Interrupt the ``with`` block after ``seconds`` (a SIGALRM in the main thread; elsewhere, no limit).

    The alarm repeats every second until the block ends. A loop that catches every exception
    (``except BaseException``) cannot be stopped from inside the kernel; the grader kills its sandbox.
    """
    if not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_alarm(signum, frame):
        raise _OverTime

    previous = signal.signal(signal.SIGALRM, on_alarm)
    old_delay, old_interval = signal.setitimer(signal.ITIMER_REAL, max(seconds, 0.001), 1.0)
    start = time.monotonic()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if old_delay:  # an outer alarm (the grader's own deadline) goes on where it was
            signal.setitimer(signal.ITIMER_REAL, max(old_delay - (time.monotonic() - start), 0.001), old_interval)


class LocalBackend:
    """The self-check inside the student's notebook: the answer is in the notebook's namespace.

    A backend answers five questions for :class:`Question`: what the answer is
    (:meth:`answer`), whether its code uses something forbidden (:meth:`screen`), how to call
    it (:meth:`wrap`), which random generator a part gets (:meth:`rng`) and what to do with
    the result (:meth:`publish`). The grader's backend (:mod:`course.grader`) answers them
    across the sandbox boundary.
    """

    official = False

    def answer(self, question: Question):
        """The student's function (or value), or :class:`AnswerMissing` saying why there is none."""
        if question.answer not in question.namespace:
            if question.expects == "value":
                raise AnswerMissing(f"`{question.answer}` is not set yet: give it a value in the cell above and run it")
            raise AnswerMissing(f"`{question.answer}` is not defined: run the cell that defines it "
                                "(and check it has no syntax error)")
        obj = question.namespace[question.answer]
        if question.expects == "function" and not callable(obj):
            raise AnswerMissing(f"`{question.answer}` should be a function, got {type(obj).__name__}")
        return obj

    def screen(self, question: Question, obj) -> ForbiddenUse | None:
        """A :class:`ForbiddenUse` when the answer's code refers to a forbidden or private implementation."""
        if question.expects != "function":
            return None
        try:
            static = forbidden_names(obj, question.forbid)
        except Exception:  # noqa: BLE001 - inspection is best effort; the run-time record still holds
            static = []
        return ForbiddenUse(static[0]) if static else None

    def wrap(self, question: Question, obj) -> Callable:
        """``obj`` wrapped so that calls raise the exceptions of this module (see :class:`Question`)."""
        from .callwatch import forbidden_code, graded_call, install, reached

        install()  # the record of what a call runs (course.callwatch), as in the official grader
        forbidden = forbidden_code(question.forbid)
        name = question.answer

        def call(*args, **kwargs):
            call.count += 1
            text = _call_text(name, args, kwargs)
            theirs = argument_copies(args, kwargs)  # the check's own arguments are never changed
            failure = None
            try:
                with _time_limit(question.time_limit):
                    out = graded_call(obj, theirs[0], theirs[1])
            except BaseException as exc:  # noqa: BLE001 - judged below, after the record
                failure = exc
            if isinstance(failure, _OverTime):
                raise StudentCallFailed(f"took longer than {question.time_limit:g} s (an infinite loop?)", text)
            _judge_record(reached(), forbidden)
            if isinstance(failure, NotImplementedError):
                raise NotImplementedByStudent(_innermost_function(failure)) from failure
            if isinstance(failure, (Exception, SystemExit)):  # the student's code failed (or called sys.exit)
                raise StudentError(f"{type(failure).__name__}: {failure}", text, exception_names(failure)) \
                    from failure
            if failure is not None:
                raise failure  # KeyboardInterrupt and the like
            changed = changed_arguments(obj, (args, kwargs), theirs)
            if changed:
                raise StudentCallFailed(changed_message(changed), text)
            return out

        call.__name__ = name
        call.count = 0
        return call

    def rng(self, question: Question, index: int) -> np.random.Generator:
        """The same generator at every run of the notebook: reproducible feedback."""
        return np.random.default_rng([zlib.crc32(question.grade_id.encode()), index])

    def publish(self, question: Question, result: QuestionResult) -> Points:
        """Display the feedback (or print it outside IPython) and return the points."""
        text = result.text(note=SELF_CHECK_NOTE)
        shell = None
        try:
            from IPython import get_ipython

            shell = get_ipython()
        except ImportError:
            pass
        if shell is not None:
            from IPython.display import display

            display({"text/plain": text, RECORD_MIME: result.record()}, raw=True)
        else:
            print(text)
        return Points(result.points, result.max_points)


_BACKEND: list = [LocalBackend()]


def current_backend():
    """The backend questions use now (a :class:`LocalBackend` unless :func:`use_backend` says otherwise)."""
    return _BACKEND[-1]


@contextlib.contextmanager
def use_backend(backend):
    """Run questions against ``backend`` inside the ``with`` block (the grader's hook).

    >>> class Quiet(LocalBackend):
    ...     def publish(self, question, result):
    ...         return Points(result.points, result.max_points)
    >>> with use_backend(Quiet()):
    ...     q = Question("x", points=1, answer="f", namespace={"f": abs})
    ...     _ = q.part(1, "abs(-2) is 2")(lambda f: expect_close(f(-2), 2, "f(-2)"))
    ...     q.report()
    1.0
    """
    _BACKEND.append(backend)
    try:
        yield backend
    finally:
        _BACKEND.remove(backend)


class Question:
    """A graded question: the student's answer, its parts, the forbidden shortcuts.

    Parameters
    ----------
    grade_id : str
        The nbgrader ``grade_id`` of the check cell.
    points : float
        Points of the whole question (visible parts plus hidden tests).
    answer : str
        Name of the student's function (or value) in the notebook's namespace.
    forbid : list of str, optional
        Dotted paths (``"course.chain.Chain.jacobian"``, ``"numpy.linalg.pinv"``) of the
        implementations of the very thing asked; using one earns 0 for the question. Private
        names of the package are always forbidden. More paths can be added in a hidden-tests
        region with :meth:`forbid_also`, so the student's copy lists only public names.
    expects : {"function", "value"}
        Whether the answer is a function the parts call, or a value they inspect.
    namespace : dict, optional
        Where to look ``answer`` up; default the caller's globals (the notebook).
    time_limit : float, optional
        Seconds (> 0); a part whose calls take longer in total fails with "too slow".

    An author's mistake is an error where the question is written: a ``points`` that is not
    a positive number, parts whose points add up to more than the question's ``points``
    (checked by :meth:`part` as each is registered), names that are not strings.
    """

    def __init__(self, grade_id: str, points: float, answer: str, *, forbid: Iterable[str] = (),
                 expects: str = "function", namespace: dict | None = None, time_limit: float = 10.0):
        if not isinstance(expects, str) or expects not in ("function", "value"):
            raise ValueError(f"expects must be 'function' or 'value', got {_short(expects)}")
        if namespace is not None and not isinstance(namespace, dict):
            raise TypeError(f"namespace must be a dict or None, got {_short(namespace)}")
        self.grade_id = as_text(grade_id, "grade_id")
        checked = as_scalar(points, "points", positive=True)
        self.points = points if type(points) in (int, float) else checked  # (an int stays an int in reports)
        self.answer = as_text(answer, "answer")
        self.forbid = _author_paths(forbid, "forbid")
        self.expects = expects
        self.namespace = sys._getframe(1).f_globals if namespace is None else namespace
        self.time_limit = as_scalar(time_limit, "time_limit", positive=True)
        self._parts: list[tuple[float, str, Callable]] = []
        self.result: QuestionResult | None = None

    def forbid_also(self, paths: Iterable[str]) -> None:
        """Add forbidden paths (in a hidden-tests region: the instructor's full list)."""
        self.forbid.extend(_author_paths(paths, "paths"))

    def part(self, points: float, title: str):
        """Decorator registering a check ``f(answer)`` or ``f(answer, rng)`` worth ``points``; returns ``f``.

        A check with a second parameter receives a ``numpy.random.Generator`` for its random
        inputs: fixed in the student's notebook, drawn afresh for each official grading run.
        ``points >= 0``; all parts together may not exceed the question's points.
        """
        points = as_scalar(points, "points", nonnegative=True)
        title = as_text(title, "title")
        total = sum(p for p, _, _ in self._parts) + points
        if total > self.points + 1e-9:
            raise ValueError(f"points: the parts of {self.grade_id!r} add up to {total:g}, more than the question's "
                             f"points={self.points:g}")

        def register(check: Callable) -> Callable:
            self._parts.append((points, title, check))
            return check

        return register

    @property
    def parts(self) -> list[tuple[float, str]]:
        """``(points, title)`` of the parts registered so far."""
        return [(p, t) for p, t, _ in self._parts]

    def run(self) -> QuestionResult:
        """Run every part and return the result (without displaying it)."""
        start = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
            warnings.simplefilter("always")
            result = self._run(current_backend())  # warnings kept off stderr (nbgrader gives 0 to a cell writing there)
        if caught and result.status != "passed":
            first = caught[0]
            result.message = (result.message + "; " if result.message else "") + \
                f"warning raised: {first.category.__name__}: {first.message}"
        result.seconds = round(time.perf_counter() - start, 3)
        self.result = result
        return result

    def _run(self, backend) -> QuestionResult:
        r = QuestionResult(self.grade_id, 0.0, self.points, "failed")
        try:
            obj = backend.answer(self)
        except AnswerMissing as exc:
            r.status, r.message = "missing", str(exc)
            return r
        verdict = backend.screen(self, obj)
        if verdict is not None:
            return self._forbidden(r, verdict)
        answer = backend.wrap(self, obj) if self.expects == "function" else obj
        for index, (points, title, check) in enumerate(self._parts):
            part = PartResult(title, points)
            r.parts.append(part)
            clock = getattr(backend, "clock", time.perf_counter)  # the grader's: the sandbox's CPU time
            t0 = clock()
            calls_before = getattr(answer, "count", 0)
            try:
                if _takes_rng(check):
                    check(answer, backend.rng(self, index))
                else:
                    check(answer)
            except NotImplementedByStudent as exc:
                r.parts = []
                r.status = "not implemented"
                r.message = f"`{self.answer}` is not implemented yet (it raises NotImplementedError)"
                if exc.where not in ("", self.answer, "<lambda>", "call", "<module>"):
                    r.message = (f"`{self.answer}` calls `{exc.where}`, which is not implemented yet "
                                 "(NotImplementedError)")
                return r
            except ForbiddenUse as exc:
                return self._forbidden(r, exc)
            except CheckFailed as exc:
                part.message = str(exc)
            except StudentCallFailed as exc:
                part.message = f"{exc.call} {exc.description}"
            except StudentError as exc:
                part.message = f"your function raised {exc.description} when called as {exc.call}"
            except KeyboardInterrupt:
                part.message = "interrupted: your function took too long (an infinite loop?)"
                r.parts.append(PartResult("(remaining parts not run)", 0.0))
                break
            except Exception as exc:  # noqa: BLE001 - the check could not use the answer, or a bug in it
                if getattr(answer, "count", 0) > calls_before or self.expects == "value":
                    part.message = (f"your answer could not be checked ({type(exc).__name__}: {exc}): "
                                    "is it of the kind the question asks for?")
                else:
                    r.status = "check error"
                    part.message = f"the check itself failed ({type(exc).__name__}: {exc}); tell your instructor"
            else:
                elapsed = clock() - t0
                if elapsed > self.time_limit:
                    unit = backend.clock_unit() if hasattr(backend, "clock_unit") else ""
                    part.message = f"too slow: {elapsed:.1f} s{unit}, the limit is {self.time_limit:g} s"
                else:
                    part.passed = True
                    part.earned = points
        r.points = float(sum(p.earned for p in r.parts))
        if r.status != "check error":
            if r.points >= self.points - 1e-9:
                r.status = "passed"
            elif r.points > 0:
                r.status = "partial"
            else:
                r.status = "failed"
        return r

    def _forbidden(self, r: QuestionResult, use: ForbiddenUse) -> QuestionResult:
        r.parts = []
        r.points = 0.0
        where = f" (line: {use.line.strip()})" if use.line else ""
        if use.reason == "flagged":
            r.status = "flagged"
            r.message = (f"`{self.answer}` was flagged for your instructor to review: {use.path}{where}. "
                         "0 points unless the instructor overrides it.")
        else:
            r.status = "forbidden"
            private = any(_is_private(piece) for piece in use.path.split("."))
            what = ("a private part of the package" if private
                    else "the ready-made implementation of what this question asks you to write")
            r.message = f"`{self.answer}` uses {use.path}, {what}{where}: 0 points. Write it with numpy instead."
        return r

    def report(self) -> Points:
        """Run the parts, show the feedback and return the points.

        Ending a check cell with ``q.report()`` makes the points its value: nbgrader's
        autograder takes a grade cell whose result is a number as partial credit, so the same
        notebooks grade the same under nbgrader. In JupyterLab the value shows as a short
        "self-check" line, not as a bare number.
        """
        result = self.run()
        return current_backend().publish(self, result)


def _takes_rng(check: Callable) -> bool:
    try:
        params = [p for p in inspect.signature(check).parameters.values()
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    except (TypeError, ValueError):
        return False
    return len(params) >= 2


class Points(float):
    """The points of a question: a number for nbgrader (``text/plain``), a short line for people.

    >>> Points(2.0)
    2.0
    >>> Points(2.0, 3)._repr_html_()
    '<span style="font-size: smaller">self-check: 2 of 3 points</span>'
    """

    def __new__(cls, value: float, max_points: float | None = None):
        self = super().__new__(cls, value)
        self.max_points = max_points
        return self

    def __repr__(self) -> str:
        return repr(float(self))

    def _repr_html_(self) -> str:
        out_of = f" of {_num(self.max_points)}" if self.max_points is not None else ""
        return f'<span style="font-size: smaller">self-check: {_num(float(self))}{out_of} points</span>'
