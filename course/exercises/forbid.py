"""The static part of "do not call the package's implementation": forbid lists resolved to objects,
the package's private names, and the names a function's code reaches.

The run-time record (:mod:`course.exercises.callwatch`) is what the grade trusts; these are the
checks that give the message before running anything, and the resolution both use.

>>> unresolved(["course.kinematics.chain.Chain.jacobian", "course.kinematics.chain.Chain.no_such_method"])
['course.kinematics.chain.Chain.no_such_method']
"""

from __future__ import annotations

import ast
import builtins
import dis
import functools
import importlib
import importlib.util
import inspect
import sys
import types
from collections.abc import Callable, Iterable
from pathlib import Path

__all__ = ["forbidden_names", "private_names", "unresolved"]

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

    >>> unresolved(["course.kinematics.chain.Chain.jacobian", "course.kinematics.chain.Chain.no_such_method"])
    ['course.kinematics.chain.Chain.no_such_method']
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
_GRADING_MACHINERY = ("grading", "grade.py", "exercises/callwatch.py")  # folders and files under course/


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
        package = Path(__file__).resolve().parents[1]
        for path in sorted(package.rglob("*.py")):
            relative = path.relative_to(package)
            if relative.parts[0] in _GRADING_MACHINERY or relative.as_posix() in _GRADING_MACHINERY:
                continue  # the grader's own modules: no implementation to copy (importing them is flagged)
            module = ".".join(("course", *relative.with_suffix("").parts))
            module = module.removesuffix(".__init__")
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
    # calls (chain.frames(q)) is seen at run time (course.exercises.callwatch).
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


