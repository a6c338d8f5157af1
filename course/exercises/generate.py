"""Generate the student notebooks ``exercises/`` from the single source ``solutions/``.

Usage::

    python -m course.authoring            # regenerate exercises/ from solutions/
    python -m course.authoring --check    # exit 1 if exercises/ is out of date
    python -m course.authoring --solutions DIR --exercises DIR   # other folders
    python -m course.authoring release DIR   # the student release (course.exercises.release)

The solution notebooks use nbgrader's markers and cell metadata, so the same files work
with nbgrader on a JupyterHub. In each generated exercise:

- every ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` region of a code cell becomes
  ``# YOUR CODE HERE`` and ``raise NotImplementedError()`` at the marker's indentation; a
  cell where that ``raise`` lands at top level gets the nbval tag ``raises-exception``;
- a markdown answer cell (``solution: true``) becomes a prompt, ``YOUR ANSWER HERE``;
- ``### BEGIN HIDDEN TESTS`` ... ``### END HIDDEN TESTS`` regions are removed;
- outputs and execution counts are cleared; cell metadata is kept;
- the notebook's metadata gets the generator's mark, ``course.generated_from``: the solution
  it comes from (``"generated_from": "solutions/05-iterative-solver.ipynb"``).

The generator replaces or deletes only notebooks it wrote: a notebook of the exercises
folder is its own when it carries the mark and is named after the solution the mark names
(a renamed copy is someone's work), or when it is exactly what the generator would write
today without the mark (exercises generated before the mark existed). Before writing
anything it checks every source (readable, valid) and the destination: never the solutions
folder or the chapters (``notebooks/``), nor any folder holding a notebook with solution or
hidden-test markers; no notebook of someone else's where an exercise would go. Then it
writes the changed exercises in a folder beside the destination and renames them in, and
deletes only its own exercises whose solution is gone. Other notebooks are left alone, and
said so. A problem is one ``error: ...`` line and exit status 1, with nothing written.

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
import json
import os
import re
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from course._files import CannotWrite, is_inside, publish_folder, stage_beside
from course.exercises.markers import (
    ANSWER_PROMPT,
    BEGIN_HIDDEN,
    BEGIN_SOLUTION,
    END_HIDDEN,
    END_SOLUTION,
    AuthoringError,
    marked_regions,
    nbgrader_meta,
    solution_regions,
)

__all__ = [
    "BEGIN_SOLUTION",
    "END_SOLUTION",
    "BEGIN_HIDDEN",
    "END_HIDDEN",
    "ANSWER_PROMPT",
    "GENERATED_FROM",
    "generated_from",
    "strip_solutions",
    "strip_hidden_tests",
    "make_exercise",
    "validate_source",
    "generate",
    "solution_regions",
    "nbgrader_meta",
    "main",
]

CODE_STUB = ("# YOUR CODE HERE", "raise NotImplementedError()")
RAISES_TAG = "raises-exception"
GENERATED_FROM = "generated_from"  # the generator's mark: metadata["course"]["generated_from"]

ROOT = Path(__file__).resolve().parents[2]


def strip_solutions(source: str, *, markdown: bool = False) -> tuple[str, bool]:
    """Replace every solution region; return ``(new source, a stub raises at top level)``.

    >>> strip_solutions("### BEGIN SOLUTION\\nx = 1\\n### END SOLUTION")
    ('# YOUR CODE HERE\\nraise NotImplementedError()', True)
    >>> strip_solutions("Because\\n### BEGIN SOLUTION\\nit is.\\n### END SOLUTION", markdown=True)
    ('Because\\nYOUR ANSWER HERE', False)
    """
    lines = source.splitlines()
    regions = marked_regions(source, BEGIN_SOLUTION, END_SOLUTION)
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
    regions = marked_regions(source, BEGIN_HIDDEN, END_HIDDEN)
    if not regions:
        return source
    keep = [line for i, line in enumerate(lines) if not any(a <= i <= b for a, b in regions)]
    return "\n".join(keep) + ("\n" if source.endswith("\n") else "")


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


def make_exercise(nb, source: str | None = None):
    """The student notebook generated from a solution notebook (a new notebook), with the generator's mark.

    ``source`` names the solution notebook in the mark (default ``solutions/<exercise id>.ipynb``).
    """
    out = copy.deepcopy(nb)
    out.cells = [exercise_cell(c) for c in nb.cells]
    out.metadata.pop("widgets", None)
    course = dict(out.metadata.get("course", {}))
    course[GENERATED_FROM] = source or f"solutions/{course.get('exercise', 'exercise')}.ipynb"
    out.metadata["course"] = course
    return out


def generated_from(nb) -> str | None:
    """The solution a notebook (or its JSON as a dict) says it was generated from; None without the mark."""
    course = nb.get("metadata", {}).get("course") if isinstance(nb, dict) else None
    value = course.get(GENERATED_FROM) if isinstance(course, dict) else None
    return value if isinstance(value, str) and value else None


def holds_solutions(nb) -> bool:
    """Whether a notebook (or its JSON as a dict) has a solution or hidden-test marker: a source, not an exercise.

    The exercises keep nbgrader's cell metadata (``solution: true`` included), so only the markers tell.
    """
    cells = nb.get("cells", []) if isinstance(nb, dict) else []
    for cell in cells if isinstance(cells, list) else []:
        source = cell.get("source", "") if isinstance(cell, dict) else ""
        source = "".join(source) if isinstance(source, list) else str(source)
        if any(line.strip() in (BEGIN_SOLUTION, BEGIN_HIDDEN) for line in source.splitlines()):
            return True
    return False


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
            sol = marked_regions(cell.source, BEGIN_SOLUTION, END_SOLUTION)
            hid = marked_regions(cell.source, BEGIN_HIDDEN, END_HIDDEN)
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
    """What :func:`generate` did or found: exercises written or removed (or, with ``check``, that would be),
    problems (then nothing was written), and notebooks of the destination left alone."""

    changed: list[str]
    problems: list[str]
    left_alone: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.changed and not self.problems


def render(nb) -> str:
    """The exact text written for a notebook (stable: sorted keys, one trailing newline)."""
    return nbformat.writes(nb) + "\n"


def _unmarked(text: str) -> str:
    """The same exercise as the generator wrote it before it marked its notebooks."""
    nb = nbformat.reads(text, as_version=4)
    nb.metadata["course"].pop(GENERATED_FROM, None)
    return render(nb)


def _read_sources(solutions: Path) -> tuple[dict[str, str], list[str]]:
    """Exercise file name -> the text to write, from every solution notebook; and the problems found."""
    if not solutions.is_dir():
        return {}, [f"--solutions {solutions}: no such folder"]
    sources = sorted(p for p in solutions.glob("*.ipynb") if p.is_file())
    if not sources:
        return {}, [f"--solutions {solutions}: no solution notebooks in it"]
    texts, problems = {}, []
    for src in sources:
        try:
            nb = nbformat.read(src, as_version=4)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is reported, not raised
            problems.append(f"{src}: not a readable notebook ({type(exc).__name__}: {exc})")
            continue
        found = validate_source(nb, src.name)
        problems.extend(found)
        if not found:
            texts[src.name] = render(make_exercise(nb, f"{solutions.name}/{src.name}"))
    return texts, problems


def _destination_problems(exercises: Path, solutions: Path) -> list[str]:
    """Why ``exercises`` cannot receive generated notebooks at all (not what is in it)."""
    where = exercises.resolve()
    if exercises.exists() and not exercises.is_dir():
        return [f"--exercises {exercises}: is a file, not a folder"]
    if is_inside(where, solutions.resolve()):
        return [f"--exercises {exercises}: is or lies in the solutions folder; the generator never writes there"]
    for chapters in {ROOT / "notebooks", solutions.parent / "notebooks"}:
        if is_inside(where, chapters.resolve()):
            return [f"--exercises {exercises}: is or lies in the chapters folder {chapters}; "
                    "the generator never writes there"]
    return []


def _read_json(path: Path):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _is_ours(path: Path, text: str | None) -> bool:
    """Whether the notebook at ``path`` is the generator's: its mark names ``path``'s own name, or it is
    exactly ``text`` (what the generator writes there now) without the mark."""
    nb = _read_json(path)
    mark = generated_from(nb)
    if mark is not None:
        return Path(mark).name == path.name
    return text is not None and path.read_text(encoding="utf-8", errors="replace") == _unmarked(text)


def _plan(texts: dict[str, str], exercises: Path) -> tuple[dict[str, str], list[Path], list[str], list[str]]:
    """(exercises to write, own stale exercises to delete, notebooks left alone, problems) for ``exercises``."""
    to_write = {name: text for name, text in texts.items()
                if not (exercises / name).is_file() or (exercises / name).read_text(encoding="utf-8") != text}
    stale, left_alone, problems = [], [], []
    existing = sorted(exercises.glob("*.ipynb")) if exercises.is_dir() else []
    for path in existing:
        nb = _read_json(path) if path.is_file() else None
        if holds_solutions(nb):
            return {}, [], [], [f"--exercises {exercises}: holds solution notebooks ({path.name} has solution "
                                "markers); the generator never writes into a folder of sources"]
        ours = path.is_file() and not path.is_symlink() and _is_ours(path, texts.get(path.name))
        if path.name in texts and not ours:
            problems.append(f"{path} was not written by the generator (no {GENERATED_FROM} mark naming it): "
                            "it would be replaced; move it away to regenerate it")
        elif path.name not in texts:
            (stale if ours else left_alone).append(path)
    return to_write, stale, [str(p) for p in left_alone], problems


def _write(exercises: Path, to_write: dict[str, str], stale: list[Path]) -> None:
    """Write the new exercises in a folder beside ``exercises``, rename them in, then delete ``stale``."""
    if not to_write and not stale:
        return
    stage = stage_beside(exercises)
    try:
        for name, text in to_write.items():
            (stage / name).write_text(text, encoding="utf-8", newline="")
        if not exercises.exists():
            publish_folder(stage, exercises)  # a new folder appears whole
            return
        for name in to_write:
            os.replace(stage / name, exercises / name)
        for path in stale:
            path.unlink()
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def generate(solutions: Path = ROOT / "solutions", exercises: Path = ROOT / "exercises", *,
             check: bool = False) -> Outcome:
    """Regenerate (or, with ``check``, compare) every exercise from its solution.

    Returns the exercise files that changed (or are stale, missing or orphaned), the problems
    found (in the sources or the destination: then nothing is written) and the notebooks of
    the destination that are not the generator's, left alone. With ``check`` nothing is written.
    """
    solutions, exercises = Path(solutions), Path(exercises)
    texts, problems = _read_sources(solutions)
    problems += _destination_problems(exercises, solutions)
    if problems:
        return Outcome([], problems)
    to_write, stale, left_alone, problems = _plan(texts, exercises)
    if problems:
        return Outcome([], problems, left_alone)
    changed = [str(exercises / name) for name in to_write]
    changed += [f"{path} (removed: its solution notebook is gone)" for path in stale]
    if not check:
        try:
            _write(exercises, to_write, stale)
        except CannotWrite as exc:
            return Outcome([], [f"--exercises {exercises} cannot be written: {exc}; nothing was written"], left_alone)
    return Outcome(changed, [], left_alone)


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog="python -m course.authoring",
                                     description="Generate exercises/ (student notebooks) from solutions/.")
    parser.add_argument("--check", action="store_true", help="exit 1 if exercises/ is out of date; write nothing")
    parser.add_argument("--solutions", type=Path, default=ROOT / "solutions", help="source folder")
    parser.add_argument("--exercises", type=Path, default=ROOT / "exercises", help="generated folder")
    args = parser.parse_args(argv)
    try:
        outcome = generate(args.solutions, args.exercises, check=args.check)
    except OSError as exc:  # the file system failed while writing (a disk full, a folder removed meanwhile)
        print(f"error: --exercises {args.exercises}: {exc}", file=sys.stderr)
        return 1
    for p in outcome.problems:
        print(f"error: {p}", file=sys.stderr)
    verb = "out of date" if args.check else "written"
    for c in outcome.changed:
        print(f"{verb}: {c}")
    for path in outcome.left_alone:
        print(f"left alone: {path} (not written by the generator)")
    if args.check and outcome.changed:
        print("exercises/ is out of date: run `python -m course.authoring`", file=sys.stderr)
    if outcome.problems or (args.check and outcome.changed):
        return 1
    if not outcome.changed:
        print("exercises/ is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
