"""The exercises' assertions: what a check part calls to compare an answer with the expected value.

``expect_close``, ``expect_shape``, ``expect_number``, ``expect_choice``, ``expect_ranking``,
``expect_raises`` and ``expect`` fail with :class:`CheckFailed` and a message that names what
differs; :class:`Mistake` and :func:`diagnose` name a known wrong answer; ``fmt`` formats
values for those messages. The questions that run them are :mod:`course.exercises.checks`.

>>> expect_close([1.0, 2.0], [1.0, 2.5], "f(q)")
Traceback (most recent call last):
...
course.exercises.assertions.CheckFailed: f(q) differs at index 1: expected [1.0, 2.5], got [1.0, 2.0]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from course._validate import _short, as_finite, as_real, as_scalar, as_sequence, as_text
from course.exercises.outcomes import StudentError

__all__ = ["CheckFailed", "fail", "fmt", "expect", "expect_close", "expect_shape", "expect_number", "expect_choice",
    "expect_ranking", "expect_raises", "exception_names", "Mistake", "diagnose", "describe_convergence"]


class CheckFailed(AssertionError):
    """A property of the answer does not hold; the message says which, where, expected and got."""


def fail(message: str):
    """Raise :class:`CheckFailed` with ``message``.

    >>> fail("column 1 differs")
    Traceback (most recent call last):
    ...
    course.exercises.assertions.CheckFailed: column 1 differs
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
    course.exercises.assertions.CheckFailed: f(q) has shape (1, 2), expected shape (2,)
    >>> expect_shape(np.zeros((3, 2)), (2, 3), "J")
    Traceback (most recent call last):
    ...
    course.exercises.assertions.CheckFailed: J has shape (3, 2), expected shape (2, 3): rows and columns swapped?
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

    >>> from course.exercises import Question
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


def distinct_mistakes(mistakes: Iterable[Mistake], expected, *, atol: float = 1e-9,
                      rtol: float = 1e-9) -> list[Mistake]:
    """The mistakes whose value is their own on this input: not the expected value, not another's value.

    Where two mistakes give the same wrong value (or a mistake gives the right one), that value
    does not tell which was made: naming one would send the student to change the wrong thing. A
    predicate mistake is kept unless the expected value satisfies it.

    >>> ms = [Mistake([1.0], "a"), Mistake([1.0], "b"), Mistake([2.0], "c"), Mistake([3.0], "d")]
    >>> [m.message for m in distinct_mistakes(ms, [3.0])]
    ['c']
    """
    expected = as_finite(expected, "expected")
    atol, rtol = _author_tolerances(atol, rtol)
    mistakes = list(_author_mistakes(mistakes))
    values = [m.value for m in mistakes if not callable(m.value)]
    return [m for m in mistakes if not m.matches(expected, atol=atol, rtol=rtol)
            and (callable(m.value) or sum(m.matches(v, atol=atol, rtol=rtol) for v in values) == 1)]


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
    course.exercises.assertions.CheckFailed: f(q) differs at index 1: expected [1.0, 2.5], got [1.0, 2.0]
    >>> expect_close([-1.0, -2.5], [1.0, 2.5], "f(q)")
    Traceback (most recent call last):
    ...
    course.exercises.assertions.CheckFailed: f(q) differs at index 0: expected [1.0, 2.5], got [-1.0, -2.5];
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
    course.exercises.assertions.CheckFailed: your estimate should be a number, got 'half'
    >>> expect_number(28.65, 0.5, "your angle", atol=0.02)
    Traceback (most recent call last):
    ...
    course.exercises.assertions.CheckFailed: your angle is 28.65, which is not within 0.02 of the expected value;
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
    course.exercises.assertions.CheckFailed: your choice should be one of 'a', 'b', 'c', got 'd'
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
    course.exercises.assertions.CheckFailed: your ranking is not the right order: 1 of 3 items in their place
    >>> expect_ranking(["dls", "ccd"], ["pinv", "dls", "ccd"], "your ranking")
    Traceback (most recent call last):
    ...
    course.exercises.assertions.CheckFailed: your ranking should order exactly 'ccd', 'dls', 'pinv', got ['dls', 'ccd']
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


def _call_text(name: str, args, kwargs) -> str:
    pieces = [fmt(a) for a in args] + [f"{k}={fmt(v)}" for k, v in kwargs.items()]
    return f"{name}({', '.join(pieces)})"
