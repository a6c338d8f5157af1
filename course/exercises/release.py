"""The student release: what an instructor hands out, with no answer in it.

Usage::

    python -m course.authoring release DIR      # or: make release (into _build/release)

``DIR`` (new or empty) receives the package ``course/``, the chapters ``notebooks/``, the
exercises ``exercises/`` generated afresh from ``solutions/``, the tests that make sense
for a student (the package's unit tests and doctests, every chapter and exercise run under
nbval), ``conftest.py``, ``pyproject.toml`` (its test paths without ``solutions/``), a
student ``README.md`` with the two commands, and a ``.gitignore``. It never receives
``solutions/``, a hidden test, or the instructor's files (INSTRUCTORS.md, tools/,
benchmarks/, .ci/).

Then every file of the release is scanned for every secret line: each line of a solution
region (code or markdown answer) and of a hidden-test region of ``solutions/``, unless the
line is trivial (:func:`is_trivial`) or the course shows it to students anyway
(:func:`public_lines`: a line of a chapter, or of the visible part of an exercise). The
package is scanned like everything else. A test module
that repeats a secret line is left out, and said so; a secret line anywhere else stops the
build, names the file, and leaves ``DIR`` untouched. The release is built beside ``DIR``
and renamed into place only once it is clean. A ``DIR`` that cannot be written (under a
file, on a read-only file system) is refused at once, before any scan.

>>> [is_trivial(s) for s in ("return T", "else:", "rng = np.random.default_rng(3)", "for j in range(q.size):")]
[True, True, True, True]
>>> is_trivial("step = np.linalg.lstsq(J, E, rcond=None)[0]")
False
"""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from course._files import CannotWrite, publish_folder, stage_beside
from course.exercises import markers
from course.exercises.generate import ROOT, generate

__all__ = ["COURSE_COMMAND", "TEST_COMMAND", "ReleaseError", "Release", "Leak", "is_trivial", "secret_lines",
           "public_lines", "find_leaks", "student_tests", "build_release", "main"]

COURSE_COMMAND = 'pip install -e ".[lab]" && python -m course.lab'
TEST_COMMAND = 'pip install -e ".[test]" && python -m pytest'
STUDENT_TESTPATHS = ["tests", "course", "notebooks", "exercises"]

# Test modules that are the instructor's, whatever they contain (others are judged by what they read).
INSTRUCTOR_TESTS = {
    "test_lint.py": "lints the course's own sources; a student's answers are not held to its rules",
    "test_html.py": "builds the HTML course with tools/, which is not handed out",
}
TEST_SUPPORT = ("nbval_sanitize.cfg", "__init__.py")  # files in tests/ that shipped tests need
_RELATIVE_IMPORT = re.compile(r"^from \.(\w+) import", re.MULTILINE)  # a helper module of tests/ a test uses
_READS_SOLUTIONS = re.compile(r"""/\s*["']solutions["']|["']solutions/|\bgrading_zoo\b""")  # a path, not the word
MARKERS = {markers.BEGIN_SOLUTION, markers.END_SOLUTION, markers.BEGIN_HIDDEN, markers.END_HIDDEN}

_WORD = re.compile(r"[A-Za-z_]\w*|\d+")
# set-up lines that carry no answer: a loop over a range, a seeded generator, an argument converted,
# one call of a public function on plain names (``frames = chain.frames(q)``), a random input drawn
# (hidden tests' inputs are not secret: they are drawn afresh at each official grading)
_SCAFFOLD = re.compile(r"^(?:for \w+ in range\(.*\):|\w+ = np\.random\.default_rng\(\d*\)"
                       r"|(\w+) = np\.asarray\(\1(?:, dtype=float)?\)"
                       r"|\w+ = [a-z]\w*(?:\.[a-z]\w*)*\((?:\w+(?:, \w+)*)?\)"
                       r"|[\w, ]+ = rng\.\w+\([^;]*\))$")
MIN_CHARS = 14

IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", ".ipynb_checkpoints", ".pytest_cache", "*.egg-info")

GITIGNORE = """__pycache__/
*.egg-info/
.ipynb_checkpoints/
.pytest_cache/
.hypothesis/
build/
"""

README = """# {title}

{intro}

## Run the course

```bash
{course_command}
```

This installs the package and JupyterLab, then opens JupyterLab on this folder at the
course map, `notebooks/index.ipynb`: its links open every chapter (`notebooks/`) and every
exercise (`exercises/`). Run it in this folder. As root (in a container) it adds
`--allow-root` by itself; `--port 8889`, `--ip 0.0.0.0` and `--no-browser` are passed to
JupyterLab. Stop it with Ctrl+C twice.

Each exercise has check cells: run them to see your points and what is still wrong.

## Run the tests

```bash
{test_command}
```

The package's unit tests and doctests, and every chapter and exercise run top to bottom
(nbval; an exercise whose answers are still blank passes as long as it runs).

## Chapters

{chapters}

## What is in this folder

| folder | what it holds |
|---|---|
| `notebooks/` | the chapters, and the course map `index.ipynb` |
| `exercises/` | the graded exercises, to fill in |
| `course/` | the helper package the notebooks import |
| `tests/` | the tests run by the test command |
"""


class ReleaseError(ValueError):
    """The release cannot be built as asked (a bad folder, a broken source, or an answer that would leak)."""


@dataclass(frozen=True)
class Leak:
    """A secret line found in a file: where (file and line or cell), the line, and its source."""

    file: str
    where: str
    line: str
    source: str

    def __str__(self) -> str:
        return f"{self.file} {self.where}: {self.line!r} (from {self.source})"


@dataclass
class Release:
    """A built release: its folder, the files written, and the test modules left out with the reason."""

    path: Path
    files: list[str] = field(default_factory=list)
    left_out: dict[str, str] = field(default_factory=dict)


def _norm(line: str) -> str:
    return " ".join(line.split())


def is_trivial(line: str) -> bool:
    """A line too common to betray an answer: blank, a comment or marker, under 14 characters or three
    words, or set-up (a loop over a range, a seeded generator, ``x = np.asarray(x)``)."""
    s = _norm(line)
    return (not s or s.startswith("#") or s in MARKERS or len(s) < MIN_CHARS or len(_WORD.findall(s)) < 3
            or _SCAFFOLD.match(s) is not None)


def _secret_spans(cell) -> list[tuple[int, int]]:
    """Line ranges (first, last, inclusive, markers excluded) of a solution cell that a student must not see."""
    n = len(cell.source.splitlines())
    meta = markers.nbgrader_meta(cell)
    solution = markers.marked_regions(cell.source, markers.BEGIN_SOLUTION, markers.END_SOLUTION)
    if cell.cell_type == "markdown" and meta.get("solution") and not solution:
        return [(0, n - 1)]  # a markdown answer cell without markers is replaced whole
    hidden = markers.marked_regions(cell.source, markers.BEGIN_HIDDEN, markers.END_HIDDEN)
    return [(a + 1, b - 1) for a, b in solution + hidden]


def _solution_cells(solutions: Path):
    for path in sorted(Path(solutions).glob("*.ipynb")):
        for i, cell in enumerate(nbformat.read(path, as_version=4).cells):
            yield path, i, cell


def secret_lines(solutions: Path = ROOT / "solutions", public: set[str] | None = None) -> dict[str, str]:
    """Every non-trivial, non-public line of the solution and hidden-test regions -> where it comes from."""
    public = public_lines(Path(solutions).parent) if public is None else public
    secrets: dict[str, str] = {}
    for path, i, cell in _solution_cells(solutions):
        lines = cell.source.splitlines()
        for a, b in _secret_spans(cell):
            for line in lines[a : b + 1]:
                s = _norm(line)
                if not is_trivial(s) and s not in public:
                    secrets.setdefault(s, f"{path.parent.name}/{path.name} cell {i}")
    return secrets


def _public_forms(line: str) -> set[str]:
    s = _norm(line)
    code = _norm(line.split("  #", 1)[0])  # the same code with its trailing comment
    return {s, code} - {""}


def public_lines(root: Path = ROOT) -> set[str]:
    """Lines the course shows students on purpose: the chapters and the visible part of the exercises."""
    root = Path(root)
    public: set[str] = set()
    for nb_path in sorted((root / "notebooks").glob("*.ipynb")):
        for cell in nbformat.read(nb_path, as_version=4).cells:
            for line in cell.source.splitlines():
                public |= _public_forms(line)
    for _, _, cell in _solution_cells(root / "solutions"):
        hidden = {k for a, b in _secret_spans(cell) for k in range(a - 1, b + 2)}  # markers too
        for k, line in enumerate(cell.source.splitlines()):
            if k not in hidden:
                public |= _public_forms(line)
    return public


def _texts(path: Path) -> list[tuple[str, str]]:
    """(where, text) pieces of a file to scan: the raw text, and for a notebook its cells' sources and outputs."""
    raw = path.read_bytes().decode("utf-8", errors="replace")
    pieces = [("line", raw)]
    if path.suffix == ".ipynb":
        try:
            nb = json.loads(raw)
        except ValueError:
            return pieces
        for i, cell in enumerate(nb.get("cells", [])):
            parts = [cell.get("source", "")]
            for out in cell.get("outputs", []):
                parts += [out.get("text", "")] + [v for v in out.get("data", {}).values() if isinstance(v, str | list)]
            text = "\n".join("".join(p) if isinstance(p, list) else str(p) for p in parts)
            pieces.append((f"cell {i}", text))
    return pieces


def _occurrences(text: str, secrets) -> list[tuple[str, int]]:
    """(secret, line number) for each secret line found in ``text`` (whitespace runs ignored)."""
    joined = "\n".join(_norm(line) for line in text.splitlines())
    found = []
    for secret in secrets:
        at = joined.find(secret)
        if at >= 0:
            found.append((secret, joined.count("\n", 0, at) + 1))
    return found


def find_leaks(folder: Path, secrets: dict[str, str]) -> list[Leak]:
    """Every place in every file under ``folder`` where a secret line appears."""
    folder = Path(folder)
    leaks = []
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        rel = path.relative_to(folder).as_posix()
        for kind, text in _texts(path):
            for secret, line_no in _occurrences(text, secrets):
                leaks.append(Leak(rel, f"line {line_no}" if kind == "line" else kind, secret, secrets[secret]))
    return leaks


def student_tests(root: Path = ROOT, secrets: dict[str, str] | None = None) -> tuple[list[Path], dict[str, str]]:
    """The test modules a student gets, and those left out with the reason."""
    root = Path(root)
    secrets = secret_lines(root / "solutions") if secrets is None else secrets
    shipped, left_out = [], {}
    for path in sorted((root / "tests").glob("test_*.py")):
        text = path.read_text(encoding="utf-8")
        leaks = _occurrences(text, secrets)
        if path.name in INSTRUCTOR_TESTS:
            left_out[path.name] = INSTRUCTOR_TESTS[path.name]
        elif _READS_SOLUTIONS.search(text):
            left_out[path.name] = "reads solutions/ or the grading zoo, which students do not get"
        elif leaks:
            secret, line_no = leaks[0]
            left_out[path.name] = f"line {line_no} repeats {secret!r} from {secrets[secret]}"
        else:
            shipped.append(path)
    return shipped, left_out


def _chapter_table(readme: str) -> str:
    """The chapter table of the course README (the lines of the first table after '## Chapters')."""
    section = readme.split("\n## Chapters", 1)
    if len(section) < 2:
        raise ReleaseError("README.md has no '## Chapters' section to copy the chapter table from")
    table = []
    for line in section[1].splitlines()[1:]:
        if line.startswith("|"):
            table.append(line)
        elif table or line.startswith("## "):
            break
    if not table:
        raise ReleaseError("README.md's '## Chapters' section has no table")
    return "\n".join(table)


def student_readme(root: Path = ROOT) -> str:
    """The release's README: what the course is, the two commands, the chapters."""
    text = (Path(root) / "README.md").read_text(encoding="utf-8")
    title = text.splitlines()[0].lstrip("# ").strip()
    intro = text.split("\n\n", 2)[1].strip()
    return README.format(title=title, intro=intro, course_command=COURSE_COMMAND, test_command=TEST_COMMAND,
                         chapters=_chapter_table(text))


def student_pyproject(root: Path = ROOT) -> str:
    """The course's pyproject.toml with the test paths a student has (no solutions/)."""
    text = (Path(root) / "pyproject.toml").read_text(encoding="utf-8")
    new, n = re.subn(r"(?m)^testpaths = \[.*\]$", "testpaths = " + json.dumps(STUDENT_TESTPATHS), text)
    if n != 1:
        raise ReleaseError("pyproject.toml: expected one 'testpaths = [...]' line under [tool.pytest.ini_options]")
    return new


def _check_destination(dest: Path, root: Path) -> Path:
    dest = Path(dest).resolve()
    root = root.resolve()
    if dest == root or (root in dest.parents and (root / "_build") not in [dest, *dest.parents]):
        raise ReleaseError(f"dest: {dest} lies inside the course sources; use a folder outside it or under _build/")
    if dest.exists() and (not dest.is_dir() or any(dest.iterdir())):
        raise ReleaseError(f"dest: {dest} exists and is not an empty folder; nothing was written")
    return dest


def build_release(dest, root=ROOT, *, log=print) -> Release:
    """Build the student release into ``dest`` (new or empty); ``ReleaseError`` if anything would leak."""
    root = Path(root)
    dest = _check_destination(Path(dest), root)
    try:
        stage = stage_beside(dest)  # first, so that an unwritable DIR is said before the scans
    except CannotWrite as exc:
        raise ReleaseError(f"dest: {dest} cannot be written: {exc}; nothing was written") from None
    try:
        public = public_lines(root)
        secrets = secret_lines(root / "solutions", public)
        tests, left_out = student_tests(root, secrets)
        shutil.copytree(root / "course", stage / "course", ignore=IGNORE)
        shutil.copytree(root / "notebooks", stage / "notebooks", ignore=IGNORE)
        outcome = generate(root / "solutions", stage / "exercises")
        if outcome.problems:
            raise ReleaseError("solutions/ has problems:\n" + "\n".join(outcome.problems))
        (stage / "tests").mkdir()
        helpers = sorted({m for path in tests for m in _RELATIVE_IMPORT.findall(path.read_text(encoding="utf-8"))})
        support = [root / "tests" / name for name in TEST_SUPPORT] + [root / "tests" / f"{m}.py" for m in helpers]
        for path in [*tests, *(p for p in support if p.exists())]:
            shutil.copy2(path, stage / "tests" / path.name)
        shutil.copy2(root / "conftest.py", stage / "conftest.py")
        (stage / "pyproject.toml").write_text(student_pyproject(root), encoding="utf-8")
        (stage / "README.md").write_text(student_readme(root), encoding="utf-8")
        (stage / ".gitignore").write_text(GITIGNORE, encoding="utf-8")
        leaks = find_leaks(stage, secrets)
        if leaks:
            raise ReleaseError(f"the release would hold {len(leaks)} answer line(s); nothing was written:\n"
                               + "\n".join(map(str, leaks[:50])))
        publish_folder(stage, dest)  # dest is missing or empty (checked above)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    files = sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file())
    for name, reason in left_out.items():
        log(f"left out tests/{name}: {reason}")
    log(f"wrote the student release to {dest}: {len(files)} files, scanned for {len(secrets)} answer lines, none found")
    return Release(dest, files, left_out)


def main(argv: list[str]) -> int:
    """``python -m course.authoring release DIR``; returns the exit status."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog="python -m course.authoring release",
                                     description="Write the student release (no solutions, no hidden tests) to DIR.")
    parser.add_argument("dir", type=Path, help="a new or empty folder, outside the course sources or under _build/")
    args = parser.parse_args(argv)
    try:
        build_release(args.dir)
    except ReleaseError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # the file system failed while writing (a disk full, a folder removed meanwhile)
        print(f"error: DIR {args.dir}: {exc}; nothing was written", file=sys.stderr)
        return 1
    return 0
