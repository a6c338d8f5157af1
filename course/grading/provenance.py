"""Where an answer's code comes from: the grader's static judgement of a submission's source.

The official grader (trusted, never where student code runs) judges each function answer
from the source of the submission's code cells (after IPython's own transformation of
magics), not from objects in the sandbox:

- **forbidden**: code *reachable from the answer* names an implementation the question
  forbids (its ``forbid`` list) or a private name of the package
  (:func:`course.exercises.forbid.private_names`), through a name that *resolves to the package*.
  Reachable means: the answer's definition, and everything the names it uses are bound to at
  module level, followed through helper functions, classes, decorators, default arguments,
  module-level aliases and assignments (``f = Chain.frames``, ``tools["f"] = ...``,
  ``partial(helper, Chain.frames)``) and imports (``from course import planar_chain as pc``).
  A name that only looks like a forbidden one is the student's: ``np.linalg.solve`` where
  ``course.solve`` is forbidden, an own object's ``.frames``, a variable ``_q``. What a value
  calls (``chain.frames(q)`` on a chain the check passed) is not known from the source: the
  run-time record of :mod:`course.exercises.callwatch` sees it, by the code that ran.
- **flagged** (suspicious, for the instructor to review): constructs that build or find
  code at run time, so that no source shows what is called: ``exec``/``eval``/``compile``,
  ``__import__``, ``importlib``, ``getattr``/``setattr`` with a computed name, ``globals()``,
  ``vars()``, ``sys.modules``, ``__code__``/``__globals__``/``__closure__``/``__dict__``/
  ``__builtins__`` and frame attributes, ``inspect``, ``gc``, ``ctypes``, ``marshal``,
  ``pickle``, ``subprocess``/``os.system``, ``get_ipython()``, magics other than harmless ones,
  the grader's own modules, modules that are not part of the environment (a file written at
  run time), and module-level code that passes a forbidden implementation around as a value.
  Such a construct flags a question when it is reachable from the answer, or anywhere in
  code that runs at module level (which can rebind anything). Importing such a module at
  module level is not a use: ``import traceback`` for debugging flags nothing until code
  calls it.

Cells of the instructor (locked cells) give bindings but are not judged.

>>> cells = [Cell("setup", "import numpy as np\\nfrom course import planar_chain", trusted=True),
...          Cell("answer", "def end(l, q):\\n    return helper(l, q)\\n\\n"
...                         "def helper(l, q):\\n    return planar_chain(l).end_point(q)\\n")]
>>> use = Program(cells).judge("end", ["course.kinematics.chain.planar_chain"])
>>> use.path, use.reason, use.line
('course.kinematics.chain.planar_chain', 'forbidden', 'cell answer, line 5: return planar_chain(l).end_point(q)')
>>> Program([Cell("answer", "def end(l, q):\\n    return eval('l')\\n")]).judge("end", []).reason
'flagged'
"""

from __future__ import annotations

import ast
import builtins
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache

from course.exercises.forbid import _is_private, _resolve, private_names
from course.exercises.outcomes import ForbiddenUse

__all__ = ["Cell", "Program"]

#: Names whose use builds or finds code at run time.
DYNAMIC_NAMES = {
    "exec": "exec() runs code built at run time", "eval": "eval() runs code built at run time",
    "compile": "compile() builds code at run time", "__import__": "__import__() imports a module chosen at run time",
    "globals": "globals() reaches names no source shows", "locals": "locals() reaches names no source shows",
    "vars": "vars() reaches names no source shows", "breakpoint": "breakpoint()",
    "get_ipython": "get_ipython() reaches the shell (namespaces, code run from strings)",
    "__builtins__": "__builtins__", "__loader__": "__loader__", "__spec__": "__spec__",
}
#: Attribute names that reach code, namespaces or frames.
DYNAMIC_ATTRS = {
    "__code__", "__globals__", "__closure__", "__dict__", "__builtins__", "__defaults__", "__kwdefaults__",
    "__wrapped__", "__func__", "__self__", "__subclasses__", "__mro__", "__bases__", "__base__",
    "__getattribute__", "__reduce__", "__reduce_ex__", "__loader__", "__spec__", "__import__", "__traceback__",
    "__objclass__", "__setattr__", "__delattr__", "f_globals", "f_locals", "f_back", "f_builtins", "f_code",
    "tb_frame", "tb_next", "gi_frame", "gi_code", "cr_frame", "cr_code", "ag_frame", "co_code", "co_consts",
    "co_names", "func_globals", "user_ns", "user_global_ns", "user_module", "mro",
}
#: Modules whose import is suspicious in an answer (prefix match on dotted names).
DYNAMIC_MODULES = {
    "importlib", "imp", "zipimport", "pkgutil", "runpy", "code", "codeop", "ctypes", "cffi", "marshal", "pickle",
    "_pickle", "cPickle", "dill", "cloudpickle", "shelve", "copyreg", "subprocess", "_posixsubprocess", "inspect",
    "gc", "builtins", "__builtin__", "__main__", "socket", "_socket", "multiprocessing", "concurrent", "mmap", "pty",
    "traceback", "faulthandler", "tracemalloc", "ipykernel", "jupyter_client", "IPython.core", "IPython.terminal",
    "IPython.utils", "IPython.lib", "IPython.extensions", "IPython.get_ipython",
    "course.grading", "course.grade", "course.exercises.callwatch",  # the grading machinery
}
#: Attributes of ``sys``, ``os`` and ``types`` that reach modules, frames, processes or file descriptors.
DYNAMIC_PATHS = {
    *(f"sys.{a}" for a in ("modules", "_getframe", "settrace", "setprofile", "meta_path", "path_hooks",
                           "path_importer_cache", "path", "addaudithook", "_current_frames", "last_traceback",
                           "last_value", "exc_info", "exception", "monitoring")),
    *(f"os.{a}" for a in ("system", "popen", "fork", "forkpty", "execv", "execve", "execl", "execle", "execlp",
                          "execlpe", "execvp", "execvpe", "spawnl", "spawnle", "spawnlp", "spawnlpe", "spawnv",
                          "spawnve", "spawnvp", "spawnvpe", "posix_spawn", "posix_spawnp", "kill", "killpg",
                          "setsid", "dup", "dup2", "fdopen", "open", "write", "read", "pipe", "openpty",
                          "register_at_fork")),
    *(f"types.{a}" for a in ("FunctionType", "CodeType", "LambdaType", "MethodType", "ModuleType", "FrameType",
                             "CellType", "TracebackType", "new_class")),
}
_ATTRIBUTE_FUNCTIONS = {"getattr", "setattr", "delattr", "hasattr"}
_ATTRIBUTE_MAKERS = {"operator.attrgetter", "operator.methodcaller"}
#: Magics that cannot reach code (``time``/``timeit``/``capture`` run their argument, which is judged too).
_HARMLESS_MAGICS = {"matplotlib", "precision", "pprint", "who", "whos", "pwd", "html", "HTML", "markdown", "latex",
                    "svg", "javascript", "js", "time", "timeit", "capture"}
_CODE_MAGICS = {"time", "timeit", "capture"}


@dataclass(frozen=True)
class Cell:
    """A code cell as the sandbox ran it: ``python`` is its source after IPython's transformation."""

    label: str
    python: str
    trusted: bool = False  # a locked cell of the instructor: bindings only, never judged
    source: str = ""  # the cell as written (for quoting lines); default ``python``


@dataclass
class _Facts:
    """What one piece of code refers to; each entry carries ``(cell, lineno)``."""

    names: list = field(default_factory=list)  # (name, where)
    chains: list = field(default_factory=list)  # ((base, attr, ...), where)
    attrs: list = field(default_factory=list)  # (attr, where)
    flags: list = field(default_factory=list)  # (description, where)
    imports: list = field(default_factory=list)  # (dotted module path, where)
    escapes: list = field(default_factory=list)  # ((base, attr, ...), where): passed as a call argument
    trusted: bool = False


def _chain(node) -> tuple[str, ...] | None:
    """``("np", "linalg", "pinv")`` for ``np.linalg.pinv``; None when the base is not a name."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        return (node.id, *reversed(parts))
    return None


def _constant_str(node) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


class _Collector(ast.NodeVisitor):
    """Collect the facts of a piece of code (nested functions included: they are reachable with it)."""

    def __init__(self, cell: Cell, facts: _Facts, program: Program, *, module_level: bool):
        self.cell, self.facts, self.program, self.module_level = cell, facts, program, module_level

    def where(self, node) -> tuple[Cell, int]:
        return self.cell, getattr(node, "lineno", 0)

    def visit_Name(self, node):
        self.facts.names.append((node.id, self.where(node)))
        if node.id in DYNAMIC_NAMES and node.id not in _ATTRIBUTE_FUNCTIONS:
            self.facts.flags.append((DYNAMIC_NAMES[node.id], self.where(node)))
        if node.id in _ATTRIBUTE_FUNCTIONS:
            self.facts.flags.append((f"{node.id} used as a value (names chosen at run time)", self.where(node)))

    def visit_Attribute(self, node):
        chain = _chain(node)
        if chain is not None:
            self.facts.chains.append((chain, self.where(node)))
        self.facts.attrs.append((node.attr, self.where(node)))
        if node.attr in DYNAMIC_ATTRS:
            self.facts.flags.append((f"the attribute {node.attr} (reaches code or namespaces)", self.where(node)))
        if isinstance(node.ctx, (ast.Store, ast.Del)) and chain is not None:
            self.program.mutations.append((chain[0], self.facts, True))
        self.generic_visit(node)

    def visit_Subscript(self, node):
        if isinstance(node.ctx, (ast.Store, ast.Del)):
            base = _chain(node.value)
            if base is not None:
                self.program.mutations.append((base[0], self.facts, True))
        self.generic_visit(node)

    def visit_Call(self, node):
        func = node.func
        name = func.id if isinstance(func, ast.Name) else None
        chain = _chain(func)
        if name in _ATTRIBUTE_FUNCTIONS:
            attr = _constant_str(node.args[1]) if len(node.args) >= 2 else None
            if attr is None:
                self.facts.flags.append((f"{name} with a computed name (names chosen at run time)", self.where(node)))
            else:
                self.facts.attrs.append((attr, self.where(node)))
                if attr in DYNAMIC_ATTRS:
                    self.facts.flags.append((f"the attribute {attr} (reaches code or namespaces)", self.where(node)))
            for arg in [*node.args, *(k.value for k in node.keywords)]:
                self.visit(arg)
            return
        if chain is not None and chain[-1] in ("attrgetter", "methodcaller"):
            for arg in node.args[:1] if chain[-1] == "methodcaller" else node.args:
                text = _constant_str(arg)
                if text is None:
                    self.facts.flags.append((f"{chain[-1]} with a computed name", self.where(node)))
                else:
                    self.facts.attrs.extend((piece, self.where(node)) for piece in text.split("."))
        if self._magic(node):
            return
        if self.module_level:
            for arg in [*node.args, *(k.value for k in node.keywords)]:
                target = arg.value if isinstance(arg, ast.Starred) else arg
                if (c := _chain(target)) is not None:
                    self.facts.escapes.append((c, self.where(arg)))
        if chain is not None and len(chain) > 1 and (node.args or node.keywords):
            part = _Facts(trusted=self.facts.trusted)  # name.append(v): what name holds may now hold v
            sub = _Collector(self.cell, part, self.program, module_level=False)
            for arg in [*node.args, *(k.value for k in node.keywords)]:
                sub.visit(arg)
            self.program.mutations.append((chain[0], part, False))
        self.generic_visit(node)

    def _magic(self, node) -> bool:
        """``get_ipython().run_line_magic(name, arg)`` as IPython writes a magic: harmless, judged, or flagged."""
        func = node.func
        if not (isinstance(func, ast.Attribute) and isinstance(func.value, ast.Call)
                and isinstance(func.value.func, ast.Name) and func.value.func.id == "get_ipython"
                and not func.value.args):
            return False
        kind = func.attr
        if kind not in ("run_line_magic", "run_cell_magic", "system", "getoutput"):
            return False  # another use of the shell: get_ipython() itself is flagged
        magic = _constant_str(node.args[0]) if node.args else None
        if kind in ("run_line_magic", "run_cell_magic") and magic in _HARMLESS_MAGICS and \
                all(_constant_str(a) is not None for a in node.args):
            if magic in _CODE_MAGICS:
                body = _constant_str(node.args[-1]) or ""
                if kind == "run_line_magic":
                    body = _strip_magic_options(body)
                try:
                    tree = ast.parse(body)
                except SyntaxError:
                    self.facts.flags.append((f"a %{magic} magic whose code cannot be read", self.where(node)))
                    return True
                offset = node.lineno - (1 if kind == "run_line_magic" else 0)
                for sub in ast.walk(tree):
                    if hasattr(sub, "lineno"):
                        sub.lineno += offset
                for stmt in tree.body:
                    self.visit(stmt)
            return True
        what = "a shell command (!...)" if kind in ("system", "getoutput") else f"the IPython command %{magic}"
        self.facts.flags.append((f"{what} (runs code or commands no source shows)",
                                 self.where(node)))
        return True

    def visit_Import(self, node):
        for alias in node.names:
            self._imported(alias.name, node)

    def visit_ImportFrom(self, node):
        module = node.module or ""
        if node.level:
            self.facts.flags.append(("a relative import", self.where(node)))
        for alias in node.names:
            self._imported(module if alias.name == "*" else f"{module}.{alias.name}", node, module=module)

    def _imported(self, path: str, node, module: str | None = None) -> None:
        self.facts.imports.append((path, self.where(node)))
        for dotted in (path, module) if module else (path,):
            if any(dotted == m or dotted.startswith(m + ".") for m in DYNAMIC_MODULES) or dotted in DYNAMIC_PATHS:
                if not self.module_level:  # at module level the import only binds a name: its uses are judged
                    self.facts.flags.append((f"imports {dotted}", self.where(node)))
                return
        top = path.split(".")[0]
        if top and top not in _known_modules():
            self.facts.flags.append((f"imports {top}, which is not part of the course's environment "
                                     "(a module written at run time?)", self.where(node)))

    def visit_Global(self, node):
        for name in node.names:  # a function that assigns a module-level name binds it
            self.program._bind(name, ("facts", self.facts))


def _strip_magic_options(text: str) -> str:
    words = text.split()
    while words and words[0].startswith("-"):
        option = words.pop(0)
        if option in ("-n", "-r", "-p") and words:
            words.pop(0)
    return " ".join(words)


@cache
def _known_modules() -> frozenset:
    from importlib.metadata import packages_distributions

    return frozenset({*sys.stdlib_module_names, *packages_distributions(), "course"})


class Program:
    """The module-level bindings of a submission's code cells, and the judgement of an answer.

    ``cells`` are the code cells that ran, in order (see :class:`Cell`); a cell that does not
    parse ran nothing and is skipped.
    """

    def __init__(self, cells: Iterable[Cell]):
        self.bindings: dict[str, list] = {}  # name -> [("import", (path, where)) | ("facts", _Facts)]
        self.mutations: list = []  # (name, facts, stored): name.x = v, name[k] = v, name.append(v)
        self.module: list[_Facts] = []  # code that runs at module level
        self.stars: list[str] = []  # modules imported with *
        self.own: set[str] = set()  # functions and classes the student defines
        for cell in cells:
            try:
                tree = ast.parse(cell.python)
            except SyntaxError:
                continue
            self._block(tree.body, cell)
        for name, facts, stored in self.mutations:  # once every binding is known, in any order
            if stored or any(kind == "facts" for kind, _ in self.bindings.get(name, [])):
                self._bind(name, ("facts", facts))

    # -- bindings --------------------------------------------------------------------------------

    def _bind(self, name: str, binding) -> None:
        self.bindings.setdefault(name, []).append(binding)

    def _facts(self, cell: Cell, nodes, *, module_level: bool) -> _Facts:
        facts = _Facts(trusted=cell.trusted)
        collector = _Collector(cell, facts, self, module_level=module_level)
        for node in nodes:
            collector.visit(node)
        return facts

    def _targets(self, target) -> list[str]:
        if isinstance(target, ast.Name):
            return [target.id]
        if isinstance(target, (ast.Tuple, ast.List)):
            return [n for t in target.elts for n in self._targets(t)]
        if isinstance(target, ast.Starred):
            return self._targets(target.value)
        return []

    def _block(self, body: list, cell: Cell) -> None:
        """Module-level statements: bind names, and record the code that runs now."""
        for stmt in body:
            if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef)):
                self._bind(stmt.name, ("facts", self._facts(cell, [stmt], module_level=False)))
                if not cell.trusted:
                    self.own.add(stmt.name)
                args = stmt.args
                runs_now = [*stmt.decorator_list, *args.defaults, *(d for d in args.kw_defaults if d is not None)]
                self.module.append(self._facts(cell, runs_now, module_level=True))
            elif isinstance(stmt, ast.ClassDef):
                self._bind(stmt.name, ("facts", self._facts(cell, [stmt], module_level=False)))
                if not cell.trusted:
                    self.own.add(stmt.name)
                self.module.append(self._facts(cell, [*stmt.decorator_list, *stmt.bases, *stmt.keywords],
                                               module_level=True))
                self._class_body(stmt.body, cell)
            elif isinstance(stmt, (ast.Import, ast.ImportFrom)):
                self.module.append(self._facts(cell, [stmt], module_level=True))
                where = (cell, stmt.lineno)
                for alias in stmt.names:
                    if isinstance(stmt, ast.Import):
                        bound = alias.asname or alias.name.split(".")[0]
                        path = alias.name if alias.asname else alias.name.split(".")[0]
                        self._bind(bound, ("import", (path, where)))
                    elif alias.name == "*":
                        self.stars.append(stmt.module or "")
                    else:
                        self._bind(alias.asname or alias.name, ("import", (f"{stmt.module}.{alias.name}", where)))
            else:
                facts = self._facts(cell, [stmt], module_level=True)
                self.module.append(facts)
                for name in self._bound_by(stmt):
                    self._bind(name, ("facts", facts))
                for child in ("body", "orelse", "finalbody", "handlers"):
                    nested = getattr(stmt, child, None)
                    if isinstance(nested, list):
                        self._nested(nested, cell)
                if isinstance(stmt, ast.Match):
                    for case in stmt.cases:
                        self._nested(case.body, cell)

    def _nested(self, body: list, cell: Cell) -> None:
        defs = [s for s in body if isinstance(s, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Import,
                                                  ast.ImportFrom))]
        inner = [s for s in body if isinstance(s, (ast.If, ast.For, ast.AsyncFor, ast.While, ast.With,
                                                   ast.AsyncWith, ast.Try, ast.ExceptHandler))]
        self._block(defs, cell)
        for stmt in inner:
            for child in ("body", "orelse", "finalbody", "handlers"):
                nested = getattr(stmt, child, None)
                if isinstance(nested, list):
                    self._nested(nested, cell)

    def _class_body(self, body: list, cell: Cell) -> None:
        for stmt in body:
            if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef)):
                args = stmt.args
                runs_now = [*stmt.decorator_list, *args.defaults, *(d for d in args.kw_defaults if d is not None)]
                self.module.append(self._facts(cell, runs_now, module_level=True))
            elif isinstance(stmt, ast.ClassDef):
                self.module.append(self._facts(cell, [*stmt.decorator_list, *stmt.bases, *stmt.keywords],
                                               module_level=True))
                self._class_body(stmt.body, cell)
            else:
                self.module.append(self._facts(cell, [stmt], module_level=True))

    def _bound_by(self, stmt) -> list[str]:
        """Names a module-level statement binds (assignments, loop and ``with`` targets, walrus, except)."""
        names = []
        for node in ast.walk(stmt):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
                continue
            if isinstance(node, ast.Assign):
                for t in node.targets:
                    names += self._targets(t)
            elif isinstance(node, (ast.AnnAssign, ast.AugAssign, ast.NamedExpr)):
                names += self._targets(node.target)
            elif isinstance(node, (ast.For, ast.AsyncFor, ast.comprehension)):
                names += self._targets(node.target)
            elif isinstance(node, ast.withitem) and node.optional_vars is not None:
                names += self._targets(node.optional_vars)
            elif isinstance(node, ast.ExceptHandler) and node.name:
                names.append(node.name)
        return names

    # -- judgement --------------------------------------------------------------------------------

    def reachable(self, name: str) -> list[_Facts]:
        """The facts of everything ``name`` is bound to, transitively (imports are leaves: see :meth:`_paths`)."""
        seen, todo, facts, ids = set(), [name], [], set()
        while todo:
            n = todo.pop()
            if n in seen:
                continue
            seen.add(n)
            for kind, value in self.bindings.get(n, []):
                if kind == "facts" and id(value) not in ids:
                    ids.add(id(value))
                    facts.append(value)
                    todo.extend(x for x, _ in value.names)
                    todo.extend(c[0] for c, _ in value.chains)
        return facts

    def _paths(self, chain: tuple[str, ...]) -> list[str]:
        """The dotted paths a chain of names may denote, through imports (and ``*`` imports, builtins)."""
        base, rest = chain[0], list(chain[1:])
        paths = [".".join([value[0], *rest]) for kind, value in self.bindings.get(base, []) if kind == "import"]
        if base not in self.bindings:
            paths += [".".join([m, base, *rest]) for m in self.stars]
            if hasattr(builtins, base):
                paths.append(".".join(["builtins", base, *rest]))
        return paths

    def judge(self, answer: str, forbid: Iterable[str]) -> ForbiddenUse | None:
        """A :class:`~course.exercises.outcomes.ForbiddenUse` ("forbidden" or "flagged") for ``answer``, or None."""
        forbid = list(forbid)
        imported = [value[1] for kind, value in self.bindings.get(answer, []) if kind == "import"]
        root = _Facts(names=[(answer, where) for where in imported])  # the answer IS an import: pc = planar_chain
        reached = [root, *self.reachable(answer)]
        found = self._forbidden(reached, forbid)
        if found is not None:
            return found
        return self._flagged(reached, forbid)

    def _forbidden(self, reached: list[_Facts], forbid: list[str]) -> ForbiddenUse | None:
        targets = {path: _target(path) for path in forbid}
        private = private_names()

        def verdict(dotted: str) -> str | None:
            for path, target in targets.items():
                if dotted == path or dotted.startswith(path + "."):
                    return path
                if target is not None and _target(dotted) is target:
                    return path
            pieces = dotted.split(".")
            if pieces[0] == "course" and any(_is_private(p) for p in pieces[1:]):
                return dotted
            return None

        # Only names that resolve to the package (through the submission's imports) count: an attribute
        # that merely shares a forbidden name (np.linalg.solve, an own object's .frames, self._matrix) is
        # the student's. A call of the package's code through a value (chain.frames(q)) is seen at run
        # time by course.exercises.callwatch, which recognises the code itself.
        for facts in reached:
            uses = [((n,), w) for n, w in facts.names] + list(facts.chains)
            for chain, where in uses:
                for dotted in self._paths(chain):
                    if (hit := verdict(dotted)) is not None:
                        return ForbiddenUse(hit, line=_line(where))
                if len(chain) == 1 and chain[0] in private and self._unbound(chain[0]):
                    return ForbiddenUse(private[chain[0]], line=_line(where))  # from course.x import *
        return None

    def _unbound(self, name: str) -> bool:
        """Whether ``name`` is bound by no code of the submission, only by a ``*`` import of the package."""
        return name not in self.bindings and any(m.split(".")[0] == "course" for m in self.stars)

    def _flagged(self, reached: list[_Facts], forbid: list[str]) -> ForbiddenUse | None:
        runs_now = [f for m in self.module for f in [m, *self.reachable_from(m)]]
        for facts in [*reached, *runs_now]:
            if facts.trusted:
                continue
            for what, where in facts.flags:
                return ForbiddenUse(what, reason="flagged", line=_line(where))
            for chain, where in facts.chains:
                for dotted in self._paths(chain):
                    if dotted in DYNAMIC_PATHS or any(dotted == m or dotted.startswith(m + ".")
                                                      for m in DYNAMIC_MODULES):
                        return ForbiddenUse(f"uses {dotted}", reason="flagged", line=_line(where))
            for name, where in facts.names:
                for dotted in self._paths((name,)):
                    imported = not dotted.startswith("builtins.") or name in self.bindings  # not plain zip()
                    if dotted in DYNAMIC_PATHS or imported and any(dotted == m or dotted.startswith(m + ".")
                                                                   for m in DYNAMIC_MODULES):
                        return ForbiddenUse(f"uses {dotted}", reason="flagged", line=_line(where))
        for facts in runs_now:
            if facts.trusted:
                continue
            for chain, where in facts.escapes:
                value = _Facts(chains=[(chain, where)], attrs=[(chain[-1], where)] if len(chain) > 1 else [],
                               names=[(chain[0], where)] if len(chain) == 1 else [])
                passed = self._forbidden([value], forbid)
                if passed is not None:
                    return ForbiddenUse(f"passes {passed.path} around as a value, where an answer could pick it up",
                                        reason="flagged", line=_line(where))
        return None

    def reachable_from(self, facts: _Facts) -> list[_Facts]:
        """The facts reachable from the names a piece of module-level code uses."""
        out, seen = [], set()
        for name in {n for n, _ in facts.names} | {c[0] for c, _ in facts.chains}:
            for f in self.reachable(name):
                if id(f) not in seen:
                    seen.add(id(f))
                    out.append(f)
        return out


@cache
def _target(path: str):
    """The object a dotted path names, for paths into the package or numpy (None otherwise)."""
    if path.split(".")[0] not in ("course", "numpy"):
        return None
    try:
        return _resolve(path)[2]
    except (ImportError, AttributeError, ValueError, TypeError):
        return None
    except Exception:  # noqa: BLE001 - importing a submodule may fail in any way: it names nothing then
        return None


def _line(where) -> str:
    cell, lineno = where
    lines = (cell.source or cell.python).splitlines()
    if not 1 <= lineno <= len(lines):
        lines = cell.python.splitlines()
    text = lines[lineno - 1].strip() if 1 <= lineno <= len(lines) else ""
    return f"cell {cell.label}, line {lineno}: {text}" if text else f"cell {cell.label}, line {lineno}"
