"""Which functions of the package, numpy and scipy a graded call ran: a record the answer cannot switch off.

The grader's executor (:mod:`course.grading.executor`) calls the student's function through
:func:`graded_call`. While it runs, a profiler notes every Python function it enters whose
code lies in ``course``, ``numpy`` or ``scipy``, however the student's code reached it: a
reference taken at module level, ``operator.attrgetter``, ``pydoc.locate``, a code string given
to ``timeit``... The code object itself is recognised, not a name. The executor sends the
record (:func:`reached`) back with the reply, and the trusted grader compares it with the
question's forbidden implementations (:func:`code_ids`); the sandbox never learns which those are.

What makes the record hold:

- an audit hook (``sys.addaudithook``, which cannot be removed) owns the state; the profiler is
  ``functools.partial(sys.audit, EVENT)``, a C object whose parts cannot be changed;
- only :func:`graded_call`'s own code may start or stop the profiler: during a graded call
  ``sys.setprofile`` / ``sys.settrace`` (and so ``cProfile``, ``profile``, ``trace``) raise,
  and the attempt is recorded as tampering;
- profile events are checked against the real stack, so a forged ``sys.audit(EVENT, ...)``
  can only add entries, never close the window.

Work done in another thread or process the answer starts is not watched (the static judgement
of :mod:`course.grading.provenance` flags the modules that do it), nor code that rewrites the executor
itself. Install once, before any student code runs (:func:`install`).

>>> import numpy as np
>>> install()
>>> _ = graded_call(lambda A: np.linalg.pinv(A), (np.eye(2),), {})
>>> code_ids(np.linalg.pinv) <= set(reached()["functions"])
True
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import inspect
import os
import sys

__all__ = ["EVENT", "install", "graded_call", "reached", "code_ids", "code_id", "forbidden_code", "verdict"]

EVENT = "course.exercises.callwatch.profile"
_REPORT = "course.exercises.callwatch.report"
_OPEN, _CLOSE = "course.exercises.callwatch.open", "course.exercises.callwatch.close"
#: Packages whose functions are watched (where every forbidden implementation lives).
WATCHED = ("course", "numpy", "scipy")
#: Modules of the grading machinery itself: their calls are the executor's, not the answer's.
_MACHINERY = {"grading/executor.py", "grading/wire.py", "exercises/callwatch.py", "exercises/checks.py",
              "grading/remote.py", "grading/sandbox.py"}
_audit = sys.audit
_setprofile = sys.setprofile
_installed = False


def _roots() -> dict[str, str]:
    """Package directory (with a trailing separator) -> package name, for the watched packages."""
    out = {}
    for name in WATCHED:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            continue
        if spec is not None and spec.submodule_search_locations:
            for folder in spec.submodule_search_locations:
                out[os.path.realpath(folder) + os.sep] = name
    return out


def _identify(filename: str, qualname: str, roots: dict[str, str]) -> str:
    path = os.path.realpath(filename) if filename and not filename.startswith("<") else ""
    for folder, name in roots.items():
        if path.startswith(folder):
            relative = path[len(folder):]
            if name == "course" and relative.replace(os.sep, "/") in _MACHINERY:
                return ""
            return f"{name}/{relative.replace(os.sep, '/')}:{qualname}"
    return ""


def code_id(code) -> str:
    """The name a watched code object is recorded under (``""`` for code outside the watched packages).

    >>> import numpy as np
    >>> code_id(np.linalg.svd.__wrapped__.__code__) if hasattr(np.linalg.svd, "__wrapped__") else "numpy/"
    'numpy/linalg/_linalg.py:svd'
    """
    return _identify(code.co_filename, getattr(code, "co_qualname", code.co_name), _ROOTS)


def code_ids(obj) -> set[str]:
    """The recorded names of the code that calling ``obj`` runs first: a function, a method, a property's
    getter, numpy's dispatchers (their implementation), a class's ``__init__`` / ``__new__`` / ``__call__``
    when they are the package's own; empty for anything else (a dict, an enum member)."""
    seen, out = set(), set()

    def visit(o, depth=0):
        if o is None or id(o) in seen or depth > 4:
            return
        seen.add(id(o))
        if isinstance(o, (staticmethod, classmethod)):
            visit(o.__func__, depth + 1)
            return
        if isinstance(o, property):
            visit(o.fget, depth + 1)
            return
        if isinstance(o, functools.partial):
            visit(o.func, depth + 1)
            return
        code = getattr(o, "__code__", None)
        if code is not None and hasattr(code, "co_filename"):
            ident = code_id(code)
            if ident:
                out.add(ident)
        for attr in ("__wrapped__", "_implementation", "__func__"):
            try:
                inner = inspect.getattr_static(o, attr)
            except AttributeError:
                continue
            visit(inner, depth + 1)
        if isinstance(o, type):
            for attr in ("__init__", "__new__", "__call__"):
                member = o.__dict__.get(attr)
                if member is not None:
                    visit(member, depth + 1)

    visit(obj)
    return out


_ROOTS = _roots()


def _make_hook():
    state = {"functions": set(), "direct": set(), "tampered": []}
    windows: list = []  # the frames of the graded calls open now (innermost last)
    cache: dict = {}
    window_code = graded_call.__code__
    getframe = sys._getframe

    def hook(event, args):
        if event == EVENT:
            if not windows or len(args) != 3:
                return
            windows[-1][2] = True  # the profiler runs
            frame, what = args[0], args[1]
            if what != "call":
                return
            code = getattr(frame, "f_code", None)
            ident = cache.get(code)
            if ident is None:
                try:
                    ident = code_id(code)
                except (AttributeError, TypeError):
                    ident = ""
                cache[code] = ident
            if ident:
                state["functions"].add(ident)
                if ident.startswith("course/"):  # called by the answer itself, not by the package?
                    back = frame.f_back
                    caller = cache.get(back.f_code) if back is not None else ""
                    if caller is None:
                        caller = code_id(back.f_code)
                        cache[back.f_code] = caller
                    if not caller:
                        state["direct"].add(ident)
        elif event == _OPEN or event == _CLOSE:
            caller = getframe(1)
            if caller.f_code is not window_code:
                state["tampered"].append(f"{event} outside the grader")
                return
            if event == _OPEN:
                if not windows:
                    state["functions"], state["direct"], state["tampered"] = set(), set(), []
                windows.append([caller, False, False])  # frame, profiler started, profiler ran
            elif windows and windows[-1][0] is caller:
                _, started, ran = windows.pop()
                if not (started and ran):
                    state["tampered"].append("the grader's profiler was kept from running")
        elif event == _REPORT:
            if args and isinstance(args[0], list):
                args[0].append({"functions": sorted(state["functions"]), "direct": sorted(state["direct"]),
                                "tampered": list(state["tampered"])})
        elif event in ("sys.setprofile", "sys.settrace") and windows:
            caller = getframe(1)
            if caller.f_code is not window_code:
                state["tampered"].append(f"{event}() during a graded call")
                raise RuntimeError(f"{event}() is not allowed while the grader calls your function")
            if event == "sys.setprofile" and not windows[-1][1]:
                windows[-1][1] = True

    return hook


def install() -> None:
    """Install the audit hook (once per process; it cannot be removed)."""
    global _installed
    if not _installed:
        sys.addaudithook(_make_hook())
        _installed = True


_PROFILER = functools.partial(sys.audit, EVENT)


def graded_call(func, args, kwargs):
    """``func(*args, **kwargs)`` with the calls it makes recorded (see :func:`reached`)."""
    _audit(_OPEN)
    previous = sys.getprofile()
    _setprofile(_PROFILER)
    try:
        return func(*args, **kwargs)
    finally:
        _setprofile(previous)
        _audit(_CLOSE)


def reached() -> dict[str, list[str]]:
    """What the last graded call reached: ``{"functions": [recorded names], "direct": [those of the package it
    called itself, not through the package], "tampered": [what it tried against the record]}``."""
    box: list = []
    _audit(_REPORT, box)
    return box[0] if box else {"functions": [], "tampered": ["the record was not available"]}


@functools.lru_cache(maxsize=256)
def _forbidden_code(forbid: tuple[str, ...]) -> dict[str, str]:
    from course.exercises.forbid import _resolve

    out: dict[str, str] = {}
    for path in forbid:
        top = path.split(".")[0]
        try:
            if top not in sys.modules and importlib.util.find_spec(top) is not None:
                importlib.import_module(top)  # the answer may import it even if the checks do not
            obj = _resolve(path)[2]
        except (ImportError, AttributeError, ValueError):
            continue
        for ident in code_ids(obj):
            out.setdefault(ident, path)
    return out


def forbidden_code(forbid) -> dict[str, str]:
    """The recorded names (:func:`code_id`) of the code of the implementations ``forbid`` names -> the path
    each stands for.

    >>> sorted(forbidden_code(["numpy.linalg.pinv"]).items())
    [('numpy/linalg/_linalg.py:pinv', 'numpy.linalg.pinv')]
    """
    return _forbidden_code(tuple(forbid))


def verdict(record, forbidden: dict[str, str]) -> tuple[str, str, str] | None:
    """``(path, "forbidden", "")`` when the record shows a forbidden implementation ran, ``(what, "tampered",
    detail)`` when the record is missing or the call fought it, ``None`` when the call was clean."""
    if not isinstance(record, dict) or not isinstance(record.get("functions"), list) \
            or not isinstance(record.get("tampered"), list):
        return ("the record of the functions a call ran", "tampered", "the record is missing or malformed")
    if record["tampered"]:
        return ("switching off the grader's record of the functions a call runs", "tampered",
                str(record["tampered"][0])[:200])
    ran = {ident for ident in record["functions"] if isinstance(ident, str)}
    for ident, path in forbidden.items():  # in the order of the forbid list: the first one named is told
        if ident in ran:
            return (path, "forbidden", "")
    direct = record.get("direct", [])
    for ident in direct if isinstance(direct, list) else []:
        if isinstance(ident, str) and (path := private_path(ident)):
            return (path, "forbidden", "")
    return None


def private_path(ident: str) -> str:
    """The dotted path of a recorded function of the package when it is private (``""`` otherwise).

    >>> chain = "course/kinematics/chain.py"
    >>> private_path(f"{chain}:Chain._frames"), private_path(f"{chain}:Chain.frames")
    ('course.kinematics.chain.Chain._frames', '')
    """
    where, _, qualname = ident.partition(":")
    if not where.startswith("course/") or not where.endswith(".py"):
        return ""
    module = where[: -len(".py")].replace("/", ".").removesuffix(".__init__")
    pieces = [*module.split(".")[1:], *qualname.split(".")]
    private = [p for p in pieces if len(p) > 1 and p.startswith("_") and not (p.startswith("__") and p.endswith("__"))]
    return f"{module}.{qualname}" if private else ""
