"""Checks for the graded exercises: points per question, instant and specific feedback.

A check cell of an exercise notebook builds a :class:`Question`, registers its parts (each
worth some points) and reports::

    q = Question("fk-planar", points=3, answer="end_frame", forbid=["course.chain.Chain.frames"])

    @q.part(1, "one link of length 2 at q = [0] is a translation by (2, 0)")
    def _(end_frame):
        expect_close(end_frame([2.0], [0.0]), trans2(2, 0), "end_frame([2.0], [0.0])")

    q.report()

The part receives the student's function, wrapped so that:

- ``NotImplementedError`` stops the question: "not implemented", 0 points, never an error;
- any other exception is reported with the input that caused it ("your function raised
  ValueError(...) when called as end_frame([2.0], [0.0])") and costs that part only;
- a call, during the student's code, into the package's (or numpy's) implementation of the
  very thing asked - the ``forbid`` list - is flagged and the whole question earns 0.
  The function's code is also inspected statically (the names it loads, recursively through
  the helpers it calls), so a forbidden call on a path the checks do not reach is caught too.

:meth:`Question.report` displays a human-readable summary and a machine-readable record
(MIME type :data:`RECORD_MIME`) that ``python -m course.grade`` (:mod:`course.grader`) collects. A check cell never
raises because of the answer: an exception in a check's own code is reported as a check
error (tell the instructor), not blamed on the student.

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

import builtins
import dis
import importlib
import inspect
import sys
import time
import types
import warnings
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = [
    "RECORD_MIME",
    "Question",
    "QuestionResult",
    "PartResult",
    "Points",
    "CheckFailed",
    "fail",
    "expect",
    "expect_close",
    "expect_shape",
    "fmt",
    "forbidden_names",
]

#: MIME type of the record a check cell displays; :mod:`course.grader` reads it.
RECORD_MIME = "application/vnd.course.grade+json"

#: Statuses a question can end in.
STATUSES = ("passed", "partial", "failed", "not implemented", "missing", "forbidden", "check error")


class CheckFailed(AssertionError):
    """A property of the answer does not hold; the message says which, where, expected and got."""


class _StudentError(Exception):
    """An exception raised by the student's code (not by the checks)."""

    def __init__(self, exc: BaseException, call: str):
        super().__init__(f"{type(exc).__name__}: {exc}")
        self.exc = exc
        self.call = call


class _NotImplemented(Exception):
    pass


class _Forbidden(Exception):
    def __init__(self, path: str):
        super().__init__(path)
        self.path = path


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
    except (TypeError, ValueError):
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
    except (TypeError, ValueError):
        fail(f"{what} should return numbers, got {fmt(value)}")
    return arr


def expect_shape(value, shape: tuple, what: str) -> np.ndarray:
    """Convert ``value`` to a float array and check its shape; return the array.

    >>> expect_shape([[1, 2]], (2,), "f(q)")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: f(q) has shape (1, 2), expected shape (2,)
    """
    arr = _as_array(value, what)
    if arr.shape != tuple(shape):
        fail(f"{what} has shape {arr.shape}, expected shape {tuple(shape)}")
    return arr


def expect_close(actual, expected, what: str, *, atol: float = 1e-6, rtol: float = 1e-6) -> np.ndarray:
    """Check ``actual`` against ``expected`` (shape, then values); return ``actual`` as an array.

    The message names ``what``, the first entry that differs, the expected and the actual value.

    >>> expect_close([1.0, 2.0], [1.0, 2.5], "f(q)")
    Traceback (most recent call last):
    ...
    course.checks.CheckFailed: f(q) differs at index 1: expected [1.0, 2.5], got [1.0, 2.0]
    """
    expected = np.asarray(expected, dtype=float)
    arr = expect_shape(actual, expected.shape, what)
    if not np.all(np.isfinite(arr)):
        fail(f"{what} contains NaN or inf: got {fmt(arr)}")
    if not np.allclose(arr, expected, atol=atol, rtol=rtol):
        if arr.ndim == 0:
            fail(f"{what} differs: expected {fmt(expected)}, got {fmt(arr)}")
        bad = np.argwhere(~np.isclose(arr, expected, atol=atol, rtol=rtol))[0]
        where = ", ".join(str(int(i)) for i in bad)
        fail(f"{what} differs at index {where}: expected {fmt(expected)}, got {fmt(arr)}")
    return arr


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


def _code_objects(code: types.CodeType) -> Iterable[types.CodeType]:
    yield code
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _code_objects(const)


def _loaded_names(code: types.CodeType) -> tuple[set[str], set[str]]:
    """Global names and attribute names loaded anywhere in ``code`` (and nested functions)."""
    globals_, attrs = set(), set()
    for co in _code_objects(code):
        for ins in dis.get_instructions(co):
            if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME"):
                globals_.add(str(ins.argval).removeprefix("NULL + ").removesuffix(" + NULL"))
            elif ins.opname in ("LOAD_ATTR", "LOAD_METHOD", "IMPORT_FROM", "IMPORT_NAME"):
                for piece in str(ins.argval).split("."):
                    attrs.add(piece.removeprefix("NULL|self + ").removesuffix(" + NULL|self"))
    return globals_, attrs


def forbidden_names(func: Callable, forbid: Iterable[str]) -> list[str]:
    """The entries of ``forbid`` (dotted paths) that ``func``'s code refers to, statically.

    Looks at the global names the code loads (resolving them in the function's globals,
    following helper functions defined by the student) and at the attribute names it loads
    (``chain.jacobian(q)``, ``np.linalg.pinv(A)``).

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
    found: set[str] = set()
    seen: set[int] = set()
    for path, target in targets.items():  # the answer IS the implementation (an alias, a partial)
        if target is not None and any(obj is target for obj in (func, getattr(func, "func", None),
                                                                  getattr(func, "__wrapped__", None))):
            found.add(path)

    def visit(f):
        f = inspect.unwrap(f) if callable(f) else f
        code = getattr(f, "__code__", None)
        if code is None or id(code) in seen:
            return
        seen.add(id(code))
        globs = getattr(f, "__globals__", {})
        names, attrs = _loaded_names(code)
        for name in names:
            obj = globs.get(name, getattr(builtins, name, None))
            for path, target in targets.items():
                if target is not None and obj is target:
                    found.add(path)
            if isinstance(obj, types.FunctionType) and not obj.__module__.startswith(("course", "numpy")):
                visit(obj)  # a helper the student wrote
        for cell in getattr(f, "__closure__", None) or ():
            try:
                obj = cell.cell_contents
            except ValueError:  # an empty cell
                continue
            for path, target in targets.items():
                if target is not None and obj is target:
                    found.add(path)
            if isinstance(obj, types.FunctionType):
                visit(obj)
        own = {n for n in names if isinstance(globs.get(n), types.FunctionType)}
        for path in targets:
            last = path.rsplit(".", 1)[-1]
            if last in attrs and last not in own:
                found.add(path)

    visit(func)
    return sorted(found)


class _Tripwire:
    """Replace the forbidden callables by wrappers that note a call, while the student's code runs."""

    def __init__(self, forbid: Iterable[str]):
        self.forbid = list(forbid)
        self.hit: str | None = None
        self._saved: list[tuple[object, str, object]] = []

    def __enter__(self):
        for path in self.forbid:
            try:
                owner, name, obj = _resolve(path)
            except (ImportError, AttributeError):
                continue
            if not callable(obj):
                continue
            raw = owner.__dict__.get(name, obj) if isinstance(owner, type) else obj
            self._saved.append((owner, name, raw))
            setattr(owner, name, self._wrap(path, raw, obj))
        return self

    def _wrap(self, path, raw, obj):
        trip = self

        if isinstance(raw, (staticmethod, classmethod)):
            return raw  # not used by the package for the things asked

        def wrapper(*args, **kwargs):
            if trip.hit is None:
                trip.hit = path
            return raw(*args, **kwargs)

        try:
            wrapper.__wrapped__ = raw
            wrapper.__name__ = getattr(raw, "__name__", "wrapper")
        except (AttributeError, TypeError):
            pass
        return wrapper

    def __exit__(self, *exc):
        while self._saved:
            owner, name, raw = self._saved.pop()
            setattr(owner, name, raw)
        return False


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
    """The result of a question; :meth:`Question.report` displays it and its record."""

    grade_id: str
    points: float
    max_points: float
    status: str
    message: str = ""
    parts: list[PartResult] = field(default_factory=list)
    seconds: float = 0.0

    def record(self) -> dict:
        """The JSON-able record :mod:`course.grader` collects."""
        return asdict(self)

    def text(self) -> str:
        """Human-readable feedback, one line per part."""
        head = f"[{self.grade_id}] {_num(self.points)}/{_num(self.max_points)} points"
        lines = [head + (f" - {self.message}" if self.message else "")]
        for p in self.parts:
            mark = "ok  " if p.passed else "FAIL"
            line = f"  {mark} ({_num(p.points)} pt) {p.title}"
            if p.message and not p.passed:
                line += f"\n         {p.message}"
            lines.append(line)
        hidden = self.max_points - sum(p.points for p in self.parts)
        if hidden > 1e-9 and self.status not in ("not implemented", "missing", "forbidden"):
            lines.append(f"  ({_num(hidden)} more point(s) are checked by hidden tests when graded)")
        return "\n".join(lines)


def _num(x: float) -> str:
    return f"{x:g}"


def _call_text(name: str, args, kwargs) -> str:
    pieces = [fmt(a) for a in args] + [f"{k}={fmt(v)}" for k, v in kwargs.items()]
    return f"{name}({', '.join(pieces)})"


class Question:
    """A graded question: the student's function, its parts, the forbidden shortcuts.

    Parameters
    ----------
    grade_id : str
        The nbgrader ``grade_id`` of the check cell.
    points : float
        Points of the whole question (visible parts plus hidden tests).
    answer : str
        Name of the student's function in the notebook's namespace.
    forbid : list of str, optional
        Dotted paths (``"course.chain.Chain.jacobian"``, ``"numpy.linalg.pinv"``) of the
        implementations of the very thing asked; using one earns 0 for the question.
    namespace : dict, optional
        Where to look ``answer`` up; default the caller's globals (the notebook).
    time_limit : float, optional
        Seconds; a part whose calls take longer in total fails with "too slow".
    """

    def __init__(self, grade_id: str, points: float, answer: str, *, forbid: Iterable[str] = (),
                 namespace: dict | None = None, time_limit: float = 10.0):
        self.grade_id = grade_id
        self.points = points
        self.answer = answer
        self.forbid = list(forbid)
        self.namespace = sys._getframe(1).f_globals if namespace is None else namespace
        self.time_limit = time_limit
        self._parts: list[tuple[float, str, Callable]] = []
        self.result: QuestionResult | None = None

    def part(self, points: float, title: str):
        """Decorator registering a check ``f(answer)`` worth ``points``; returns ``f`` unchanged."""

        def register(check: Callable) -> Callable:
            self._parts.append((points, title, check))
            return check

        return register

    def _wrapped(self, func: Callable, tripwire: _Tripwire) -> Callable:
        name = self.answer

        def call(*args, **kwargs):
            call.count += 1
            text = _call_text(name, args, kwargs)
            try:
                with tripwire:
                    out = func(*args, **kwargs)
            except NotImplementedError as exc:
                tb = exc.__traceback__
                while tb.tb_next is not None:
                    tb = tb.tb_next
                raise _NotImplemented(tb.tb_frame.f_code.co_name) from exc
            except KeyboardInterrupt:
                raise
            except (Exception, SystemExit) as exc:  # the student's code failed (or called sys.exit)
                raise _StudentError(exc, text) from exc
            if tripwire.hit:
                raise _Forbidden(tripwire.hit)
            return out

        call.__name__ = name
        call.count = 0
        return call

    def run(self) -> QuestionResult:
        """Run every part and return the result (without displaying it)."""
        start = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
            warnings.simplefilter("always")
            result = self._run()  # warnings kept off stderr (nbgrader gives 0 to a cell writing there)
        if caught and result.status != "passed":
            first = caught[0]
            result.message = (result.message + "; " if result.message else "") + \
                f"warning raised: {first.category.__name__}: {first.message}"
        result.seconds = round(time.perf_counter() - start, 3)
        self.result = result
        return result

    def _run(self) -> QuestionResult:
        r = QuestionResult(self.grade_id, 0.0, self.points, "failed")
        func = self.namespace.get(self.answer)
        if func is None:
            r.status = "missing"
            r.message = (f"`{self.answer}` is not defined: run the cell that defines it "
                         "(and check it has no syntax error)")
            return r
        if not callable(func):
            r.status = "missing"
            r.message = f"`{self.answer}` should be a function, got {type(func).__name__}"
            return r
        try:
            static = forbidden_names(func, self.forbid)
        except Exception:  # noqa: BLE001 - inspection is best effort
            static = []
        if static:
            return self._forbidden(r, static[0])
        tripwire = _Tripwire(self.forbid)
        wrapped = self._wrapped(func, tripwire)
        for points, title, check in self._parts:
            part = PartResult(title, points)
            r.parts.append(part)
            t0 = time.perf_counter()
            calls_before = wrapped.count
            try:
                check(wrapped)
            except _NotImplemented as exc:
                r.parts = []
                r.status = "not implemented"
                where = exc.args[0] if exc.args else self.answer
                r.message = f"`{self.answer}` is not implemented yet (it raises NotImplementedError)"
                if where not in (self.answer, "<lambda>", "call"):
                    r.message = f"`{self.answer}` calls `{where}`, which is not implemented yet (NotImplementedError)"
                return r
            except _Forbidden as exc:
                return self._forbidden(r, exc.path)
            except CheckFailed as exc:
                part.message = str(exc)
            except _StudentError as exc:
                part.message = f"your function raised {exc} when called as {exc.call}"
            except KeyboardInterrupt:
                part.message = "interrupted: your function took too long (an infinite loop?)"
                r.parts.append(PartResult("(remaining parts not run)", 0.0))
                break
            except Exception as exc:  # noqa: BLE001 - the check could not use the answer, or a bug in it
                if wrapped.count > calls_before:  # most likely an answer of the wrong kind or shape
                    part.message = (f"your answer could not be checked ({type(exc).__name__}: {exc}): "
                                    "does it return what the docstring says?")
                else:
                    r.status = "check error"
                    part.message = f"the check itself failed ({type(exc).__name__}: {exc}); tell your instructor"
            else:
                elapsed = time.perf_counter() - t0
                if elapsed > self.time_limit:
                    part.message = f"too slow: {elapsed:.1f} s, the limit is {self.time_limit:g} s"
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

    def _forbidden(self, r: QuestionResult, path: str) -> QuestionResult:
        r.parts = []
        r.points = 0.0
        r.status = "forbidden"
        r.message = (f"`{self.answer}` uses {path}, the ready-made implementation of what this "
                     "question asks you to write: 0 points. Write it with numpy instead.")
        return r

    def report(self) -> Points:
        """Run the parts, display the feedback and the record for the grader; return the points.

        Ending a check cell with ``q.report()`` makes the points its value: nbgrader's
        autograder takes a grade cell whose result is a number as partial credit, so the same
        notebooks grade the same under nbgrader (where the record is ignored).
        """
        result = self.run()
        data = {"text/plain": result.text(), RECORD_MIME: result.record()}
        shell = None
        try:
            from IPython import get_ipython

            shell = get_ipython()
        except ImportError:
            pass
        if shell is not None:
            from IPython.display import display

            display(data, raw=True)
        else:
            print(result.text())
        return Points(result.points)


class Points(float):
    """The points of a question, shown as a plain number (what nbgrader reads as partial credit).

    >>> Points(2.0)
    2.0
    """

    def __repr__(self) -> str:
        return repr(float(self))
