"""The package's shape (ARCHITECTURE.md): one folder per layer, imports pointing one way, no circle,
no module too long to hold in one's head, and every public name still importable from ``course``."""

import ast
import importlib
from pathlib import Path

import pytest

import course

PACKAGE = Path(course.__file__).resolve().parent
#: The layers, each importing only the layers before it (and itself). Commands and ``course/__init__``
#: (the public names, imported lazily) stand outside.
LAYERS = (
    ("course._validate", "course._files", "course.config"),
    ("course.maths",),
    ("course.kinematics",),
    ("course.picking",),
    ("course.plots",),
    ("course.interactive",),
    ("course.exercises",),
    ("course.grading",),
    ("course.lab",),
)
COMMANDS = {"course", "course.grade", "course.authoring", "course.lab.__main__"}
MAX_LINES = 800


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _target(name: str) -> str | None:
    """The module of the package that importing ``name`` runs (a submodule, or the package holding a name)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module: str) -> set[str]:
    """Every module of the package ``module`` imports, at the top or inside a function."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {_target(a.name) for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            for a in node.names:
                if base == "course" and a.name == "__version__":
                    continue  # the package's version, not its public names
                out.add(_target(f"{base}.{a.name}") if f"{base}.{a.name}" in MODULES else _target(base))
    return {m for m in out if m is not None and m != module and m.startswith("course")}


GRAPH = {m: imports_of(m) for m in MODULES}


def _layer(module: str) -> int:
    for k, layer in enumerate(LAYERS):
        if any(module == top or module.startswith(top + ".") for top in layer):
            return k
    raise AssertionError(f"{module} belongs to no layer of ARCHITECTURE.md: add it to one")


def test_every_module_belongs_to_a_layer_folder():
    for module in MODULES:
        if module not in COMMANDS:
            _layer(module)


def test_imports_point_up_the_layers():
    wrong = []
    for module, imported in GRAPH.items():
        if module in COMMANDS:
            continue
        wrong += [f"{module} imports {other}" for other in sorted(imported)
                  if other not in COMMANDS and _layer(other) > _layer(module)]
        wrong += [f"{module} imports {other}, the public face: import the module that holds the name"
                  for other in sorted(imported) if other == "course"]
    assert not wrong, "\n".join(wrong)


def test_no_module_imports_a_module_that_imports_it_back():
    """No cycle of any length, function-level imports included (Tarjan's strongly connected components)."""
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in GRAPH:
        if v not in index:
            visit(v)
    assert not cycles, f"import circles: {cycles}"


def test_the_checker_sees_a_circle():
    """The cycle test is not vacuous: the graph has edges, and one planted circle is found."""
    assert "course.kinematics.steps" in GRAPH["course.kinematics.solvers"]
    assert "course.exercises.forbid" in GRAPH["course.exercises.callwatch"]
    GRAPH["course.maths.linalg"].add("course.kinematics.solvers")
    try:
        with pytest.raises(AssertionError, match="import circles"):
            test_no_module_imports_a_module_that_imports_it_back()
    finally:
        GRAPH["course.maths.linalg"].discard("course.kinematics.solvers")


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_fits_in_ones_head(module):
    lines = len(MODULES[module].read_text(encoding="utf-8").splitlines())
    assert lines < MAX_LINES, f"{module} has {lines} lines (at most {MAX_LINES - 1}): split it by concept"


def test_every_public_name_is_importable_from_course():
    for name in course.__all__:
        assert getattr(course, name) is not None, name
    for name, module in course._LAZY.items():  # the map names the module that defines (or holds) the object
        assert getattr(course, name) is getattr(importlib.import_module(f"course.{module}"), name), name


def test_no_deprecated_module_remains():
    for gone in ("course.interaction", "course.picking_playground", "course.solvers", "course.checks"):
        with pytest.raises(ModuleNotFoundError):
            importlib.import_module(gone)
