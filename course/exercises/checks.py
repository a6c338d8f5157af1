"""Checks for the graded exercises: points per question, instant and specific feedback.

A check cell of an exercise notebook builds a :class:`Question`, registers its parts (each
worth some points) and reports::

    q = Question("fk-planar", points=3, answer="end_frame", forbid=["course.kinematics.chain.Chain.frames"])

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
- in the instructor's grader (:mod:`course.grading.grader`), which runs the check cells, hidden tests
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

>>> from course.exercises import expect_close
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

import contextlib
import inspect
import signal
import sys
import threading
import time
import warnings
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from course._validate import _short, as_scalar, as_text
from course.exercises.assertions import CheckFailed, _author_paths, _call_text, exception_names
from course.exercises.callwatch import verdict
from course.exercises.forbid import _is_private, forbidden_names
from course.exercises.outcomes import (
    RECORD_MIME,
    SELF_CHECK_NOTE,
    AnswerMissing,
    ForbiddenUse,
    NotImplementedByStudent,
    StudentCallFailed,
    StudentError,
)

__all__ = ["Question", "QuestionResult", "PartResult", "Points", "LocalBackend", "use_backend", "current_backend"]


def _judge_record(record, forbidden: dict[str, str]) -> None:
    """:class:`ForbiddenUse` when a call's run-time record (:mod:`course.exercises.callwatch`) shows that it ran a
    forbidden implementation ("forbidden"), or that the record is missing or was fought ("flagged")."""
    found = verdict(record, forbidden)
    if found is not None:
        path, reason, line = found
        raise ForbiddenUse(path, reason="flagged" if reason == "tampered" else reason, line=line)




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
    the result (:meth:`publish`). The grader's backend (:mod:`course.grading.grader`) answers them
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
        from course.exercises.callwatch import forbidden_code, graded_call, install, reached

        install()  # the record of what a call runs (course.exercises.callwatch), as in the official grader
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

    >>> from course.exercises import expect_close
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
        Dotted paths (``"course.kinematics.chain.Chain.jacobian"``, ``"numpy.linalg.pinv"``) of the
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
