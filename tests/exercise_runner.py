"""Run an exercise notebook's cells in this process, with the self-check backend (no kernel).

Used by tests/test_exercises.py: the solution earns every point, and each plausible wrong
answer of tests/mistakes/ loses visible points with feedback that names its symptom.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
from pathlib import Path

import nbformat

from course.exercises.generate import nbgrader_meta

ROOT = Path(__file__).resolve().parents[1]


def cells(path: Path) -> list:
    return nbformat.read(path, as_version=4).cells


def _python_only(source: str) -> str:
    """Drop IPython magics (``%matplotlib widget``): they need a shell, not the checks."""
    return "\n".join("pass" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines())


def run_checks(path: Path, answers: dict[str, str] | None = None, *, until: str | None = None) -> tuple[dict, dict]:
    """Execute the code cells of ``path`` in one namespace; ``answers``: answer grade_id -> source.

    ``until``: the grade id of a check cell; the cells after it are not run (its result cannot
    depend on them), so a test about one question does not wait for the later ones.

    Returns ``(results, questions)``: grade id -> QuestionResult and grade id -> Question.
    Errors in answer cells are swallowed as in a notebook (the checks then report them).
    """
    import matplotlib

    matplotlib.use("Agg")  # in this process only: kernels started later by other tests must keep their own
    ns: dict = {"__name__": "__main__"}
    results, questions = {}, {}
    cwd = os.getcwd()
    os.chdir(path.parent)  # as a kernel would
    try:
        for cell in cells(path):
            if cell.cell_type != "code":
                continue
            meta = nbgrader_meta(cell)
            source = (answers or {}).get(meta.get("grade_id"), cell.source)
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                try:
                    exec(compile(_python_only(source), f"<{meta.get('grade_id')}>", "exec"), ns)
                except Exception:  # noqa: BLE001 - an answer cell that fails, as in a notebook
                    if meta.get("grade") or meta.get("locked"):
                        raise
            if meta.get("grade"):
                questions[meta["grade_id"]] = ns["q"]
                results[meta["grade_id"]] = ns["q"].result
                if meta["grade_id"] == until:
                    break
        else:
            if until is not None:
                raise KeyError(f"{path.name} has no check cell {until!r}")
    finally:
        os.chdir(cwd)
        import matplotlib.pyplot as plt

        plt.close("all")
    return results, questions


def answer_sources(path: Path) -> dict[str, str]:
    """Answer grade_id -> the solution's source of that cell."""
    return {nbgrader_meta(c)["grade_id"]: c.source for c in cells(path) if nbgrader_meta(c).get("solution")}


def load_mistakes() -> dict[str, list[dict]]:
    """Notebook name -> the plausible one-mistake answers of tests/mistakes/ (each entry checked for its keys)."""
    out: dict[str, list[dict]] = {}
    for path in sorted((ROOT / "tests" / "mistakes").glob("[0-9][0-9]_*.py")):
        spec = importlib.util.spec_from_file_location(f"mistakes_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        for m in module.MISTAKES:
            missing = {"name", "cell", "old", "new", "question", "symptom"} - set(m)
            assert not missing, f"{path.name}: mistake {m.get('name')!r} lacks {sorted(missing)}"
        out[module.NOTEBOOK] = module.MISTAKES
    return out


def answers_with(solution: Path, mistake: dict | None = None) -> dict[str, str]:
    """The solution's answer sources (grade_id -> source), with ``mistake`` (an entry of tests/mistakes/) made."""
    answers = answer_sources(solution)
    if mistake is not None:
        source = answers[mistake["cell"]]
        if mistake["old"] is None:
            answers[mistake["cell"]] = mistake["new"]
        else:
            assert mistake["old"] in source, f"{mistake['name']}: {mistake['old']!r} is not in the solution any more"
            answers[mistake["cell"]] = source.replace(mistake["old"], mistake["new"])
    return answers
