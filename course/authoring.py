"""Generate the student notebooks ``exercises/`` from the single source ``solutions/``.

Usage::

    python -m course.authoring            # regenerate exercises/ from solutions/
    python -m course.authoring --check    # exit 1 if exercises/ is out of date
    python -m course.authoring release DIR   # the student release (course.release)

The solution notebooks use nbgrader's markers and cell metadata, so the same files work
with nbgrader on a JupyterHub. In each generated exercise:

- every ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` region of a code cell becomes
  ``# YOUR CODE HERE`` and ``raise NotImplementedError()`` at the marker's indentation; a
  cell where that ``raise`` lands at top level gets the nbval tag ``raises-exception``;
- a markdown answer cell (``solution: true``) becomes a prompt, ``YOUR ANSWER HERE``;
- ``### BEGIN HIDDEN TESTS`` ... ``### END HIDDEN TESTS`` regions are removed;
- outputs and execution counts are cleared; cell metadata is kept.

>>> src = "def f(x):\\n    ### BEGIN SOLUTION\\n    return 2 * x\\n    ### END SOLUTION\\n"
>>> print(strip_solutions(src)[0])
def f(x):
    # YOUR CODE HERE
    raise NotImplementedError()
<BLANKLINE>
"""

from __future__ import annotations

import argparse
import copy
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import nbformat

from ._files import write_atomic

__all__ = [
    "BEGIN_SOLUTION",
    "END_SOLUTION",
    "BEGIN_HIDDEN",
    "END_HIDDEN",
    "ANSWER_PROMPT",
    "strip_solutions",
    "strip_hidden_tests",
    "make_exercise",
    "validate_source",
    "generate",
    "solution_regions",
    "nbgrader_meta",
    "main",
]

BEGIN_SOLUTION = "### BEGIN SOLUTION"
END_SOLUTION = "### END SOLUTION"
BEGIN_HIDDEN = "### BEGIN HIDDEN TESTS"
END_HIDDEN = "### END HIDDEN TESTS"
ANSWER_PROMPT = "YOUR ANSWER HERE"
CODE_STUB = ("# YOUR CODE HERE", "raise NotImplementedError()")
RAISES_TAG = "raises-exception"

ROOT = Path(__file__).resolve().parents[1]


class AuthoringError(ValueError):
    """A solution notebook breaks the authoring rules (unbalanced markers, bad metadata...)."""


def _marker(line: str, marker: str) -> bool:
    return line.strip() == marker


def _regions(source: str, begin: str, end: str) -> list[tuple[int, int]]:
    """Line index pairs ``(i_begin, i_end)`` of the marked regions; unbalanced markers raise."""
    out, start = [], None
    for i, line in enumerate(source.splitlines()):
        if _marker(line, begin):
            if start is not None:
                raise AuthoringError(f"line {i + 1}: {begin!r} inside another region")
            start = i
        elif _marker(line, end):
            if start is None:
                raise AuthoringError(f"line {i + 1}: {end!r} without {begin!r}")
            out.append((start, i))
            start = None
    if start is not None:
        raise AuthoringError(f"line {start + 1}: {begin!r} is never closed by {end!r}")
    return out


def solution_regions(source: str) -> list[str]:
    """The text inside each solution region (markers excluded).

    >>> solution_regions("a\\n### BEGIN SOLUTION\\nb = 1\\n### END SOLUTION\\n")
    ['b = 1']
    """
    lines = source.splitlines()
    return ["\n".join(lines[a + 1 : b]) for a, b in _regions(source, BEGIN_SOLUTION, END_SOLUTION)]


def strip_solutions(source: str, *, markdown: bool = False) -> tuple[str, bool]:
    """Replace every solution region; return ``(new source, a stub raises at top level)``.

    >>> strip_solutions("### BEGIN SOLUTION\\nx = 1\\n### END SOLUTION")
    ('# YOUR CODE HERE\\nraise NotImplementedError()', True)
    >>> strip_solutions("Because\\n### BEGIN SOLUTION\\nit is.\\n### END SOLUTION", markdown=True)
    ('Because\\nYOUR ANSWER HERE', False)
    """
    lines = source.splitlines()
    regions = _regions(source, BEGIN_SOLUTION, END_SOLUTION)
    out, top_level, pos = [], False, 0
    for a, b in regions:
        out.extend(lines[pos:a])
        indent = re.match(r"\s*", lines[a]).group(0)
        if markdown:
            out.append(indent + ANSWER_PROMPT)
        else:
            out.extend(indent + s for s in CODE_STUB)
            top_level = top_level or indent == ""
        pos = b + 1
    out.extend(lines[pos:])
    text = "\n".join(out)
    if source.endswith("\n") and regions:
        text += "\n"
    return (text if regions else source), top_level


def strip_hidden_tests(source: str) -> str:
    """Remove the hidden-test regions, markers included.

    >>> strip_hidden_tests("a\\n### BEGIN HIDDEN TESTS\\nsecret\\n### END HIDDEN TESTS\\nb")
    'a\\nb'
    """
    lines = source.splitlines()
    regions = _regions(source, BEGIN_HIDDEN, END_HIDDEN)
    if not regions:
        return source
    keep = [line for i, line in enumerate(lines) if not any(a <= i <= b for a, b in regions)]
    return "\n".join(keep) + ("\n" if source.endswith("\n") else "")


def nbgrader_meta(cell) -> dict:
    """The cell's nbgrader metadata (empty dict when it has none)."""
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return meta if isinstance(meta, dict) else {}


def exercise_cell(cell):
    """The student version of one solution cell (a new cell; the argument is not changed)."""
    cell = copy.deepcopy(cell)
    meta = nbgrader_meta(cell)
    if cell.cell_type == "code":
        source, top_level = strip_solutions(cell.source)
        cell.source = strip_hidden_tests(source)
        cell.outputs = []
        cell.execution_count = None
        tags = [t for t in cell.metadata.get("tags", []) if t != RAISES_TAG]
        if top_level:
            tags.append(RAISES_TAG)
        if tags:
            cell.metadata["tags"] = tags
        else:
            cell.metadata.pop("tags", None)
    elif cell.cell_type == "markdown":
        if meta.get("solution"):
            source, _ = strip_solutions(cell.source, markdown=True)
            cell.source = source if source != cell.source else ANSWER_PROMPT
        else:
            cell.source = strip_hidden_tests(cell.source)
    return cell


def make_exercise(nb):
    """The student notebook generated from a solution notebook (a new notebook)."""
    out = copy.deepcopy(nb)
    out.cells = [exercise_cell(c) for c in nb.cells]
    out.metadata.pop("widgets", None)
    return out


def validate_source(nb, name: str = "notebook") -> list[str]:
    """Problems with a solution notebook: markers, nbgrader metadata, the exercise id."""
    problems = []
    if not nb.metadata.get("course", {}).get("exercise"):
        problems.append(f"{name}: notebook metadata needs course.exercise (the exercise id)")
    seen = {}
    for i, cell in enumerate(nb.cells):
        where = f"{name} cell {i}"
        meta = nbgrader_meta(cell)
        try:
            sol = _regions(cell.source, BEGIN_SOLUTION, END_SOLUTION)
            hid = _regions(cell.source, BEGIN_HIDDEN, END_HIDDEN)
        except AuthoringError as exc:
            problems.append(f"{where}: {exc}")
            continue
        if sol and not meta.get("solution"):
            problems.append(f"{where}: has solution markers but nbgrader.solution is not true")
        if hid and not meta.get("grade"):
            problems.append(f"{where}: has hidden tests but nbgrader.grade is not true")
        if meta.get("solution") and cell.cell_type == "code" and not sol:
            problems.append(f"{where}: a code answer cell needs {BEGIN_SOLUTION!r} ... {END_SOLUTION!r}")
        if meta:
            gid = meta.get("grade_id")
            if not gid:
                problems.append(f"{where}: nbgrader metadata without grade_id")
            elif gid in seen:
                problems.append(f"{where}: grade_id {gid!r} already used by cell {seen[gid]}")
            else:
                seen[gid] = i
            if meta.get("grade") and not (isinstance(meta.get("points"), (int, float)) and meta["points"] > 0):
                problems.append(f"{where}: a grade cell needs points > 0")
            if meta.get("grade") and cell.cell_type == "code" and gid:
                m = re.search(rf'Question\(\s*"{re.escape(gid)}"\s*,\s*points\s*=\s*([0-9.]+)', cell.source)
                if m is None:
                    problems.append(f"{where}: the check cell should build Question({gid!r}, points=...)")
                elif float(m.group(1)) != float(meta.get("points", 0)):
                    problems.append(f"{where}: Question({gid!r}, points={m.group(1)}) but the cell metadata says "
                                    f"points={meta.get('points')}")
    return problems


@dataclass
class Outcome:
    """What :func:`generate` did or found: files written (or stale) and problems."""

    changed: list[str]
    problems: list[str]

    @property
    def ok(self) -> bool:
        return not self.changed and not self.problems


def render(nb) -> str:
    """The exact text written for a notebook (stable: sorted keys, one trailing newline)."""
    return nbformat.writes(nb) + "\n"


def generate(solutions: Path = ROOT / "solutions", exercises: Path = ROOT / "exercises", *,
             check: bool = False) -> Outcome:
    """Regenerate (or, with ``check``, compare) every exercise from its solution.

    Returns the exercise files that changed (or are stale, missing or orphaned) and the
    problems found in the sources. With ``check`` nothing is written.
    """
    solutions, exercises = Path(solutions), Path(exercises)
    changed, problems = [], []
    sources = sorted(solutions.glob("*.ipynb"))
    if not sources:
        problems.append(f"no solution notebooks in {solutions}")
    for src in sources:
        nb = nbformat.read(src, as_version=4)
        found = validate_source(nb, src.name)
        problems.extend(found)
        if found:
            continue
        text = render(make_exercise(nb))
        dst = exercises / src.name
        current = dst.read_text(encoding="utf-8") if dst.exists() else None
        if current != text:
            changed.append(str(dst))
            if not check:
                write_atomic(dst, text)
    names = {s.name for s in sources}
    for extra in sorted(exercises.glob("*.ipynb")):
        if extra.name not in names:
            changed.append(f"{extra} (no solution notebook of that name)")
            if not check:
                extra.unlink()
    return Outcome(changed, problems)


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["release"]:
        from .release import main as release_main

        return release_main(argv[1:])
    parser = argparse.ArgumentParser(prog="python -m course.authoring",
                                     description="Generate exercises/ (student notebooks) from solutions/.")
    parser.add_argument("--check", action="store_true", help="exit 1 if exercises/ is out of date; write nothing")
    parser.add_argument("--solutions", type=Path, default=ROOT / "solutions", help="source folder")
    parser.add_argument("--exercises", type=Path, default=ROOT / "exercises", help="generated folder")
    args = parser.parse_args(argv)
    outcome = generate(args.solutions, args.exercises, check=args.check)
    for p in outcome.problems:
        print(f"error: {p}", file=sys.stderr)
    verb = "out of date" if args.check else "written"
    for c in outcome.changed:
        print(f"{verb}: {c}")
    if args.check and outcome.changed:
        print("exercises/ is out of date: run `python -m course.authoring`", file=sys.stderr)
    if outcome.problems or (args.check and outcome.changed):
        return 1
    if not outcome.changed:
        print("exercises/ is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
