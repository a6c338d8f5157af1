"""course.exercises.generate: exercises/ is generated from solutions/, is up to date, and leaks no answer."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from course.exercises.generate import (
    ANSWER_PROMPT,
    AuthoringError,
    generate,
    generated_from,
    holds_solutions,
    make_exercise,
    nbgrader_meta,
    render,
    solution_regions,
    strip_hidden_tests,
    strip_solutions,
    validate_source,
)

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = sorted((ROOT / "solutions").glob("*.ipynb"))


def _meta(gid, **kw):
    m = {"grade": False, "grade_id": gid, "locked": False, "schema_version": 3, "solution": False, "task": False}
    m.update(kw)
    return {"nbgrader": m}


def tiny_notebook():
    answer = nbformat.v4.new_code_cell(
        "def f(x):\n    \"\"\"Twice x.\"\"\"\n    ### BEGIN SOLUTION\n    return 2 * x\n    ### END SOLUTION\n")
    answer.metadata = _meta("f-answer", solution=True)
    top = nbformat.v4.new_code_cell("### BEGIN SOLUTION\nK = 42\n### END SOLUTION")
    top.metadata = _meta("k-answer", solution=True)
    check = nbformat.v4.new_code_cell(
        'q = Question("f", points=2, answer="f")\nvisible = 1\n'
        '### BEGIN HIDDEN TESTS\nsecret_check = 2\n### END HIDDEN TESTS\nq.report()')
    check.metadata = _meta("f", grade=True, locked=True, points=2)
    prose = nbformat.v4.new_markdown_cell("### BEGIN SOLUTION\nBecause the Jacobian is singular.\n### END SOLUTION")
    prose.metadata = _meta("why", solution=True)
    check.outputs = [nbformat.v4.new_output("stream", name="stdout", text="2/2\n")]
    check.execution_count = 3
    nb = nbformat.v4.new_notebook(cells=[answer, top, check, prose])
    nb.metadata["course"] = {"exercise": "99-tiny"}
    return nb


def test_code_region_becomes_a_stub_at_its_indentation():
    out, top = strip_solutions("def f(x):\n    ### BEGIN SOLUTION\n    return 2 * x\n    ### END SOLUTION\n")
    assert out == "def f(x):\n    # YOUR CODE HERE\n    raise NotImplementedError()\n"
    assert top is False
    out, top = strip_solutions("a = 1\n### BEGIN SOLUTION\nb = 2\n### END SOLUTION\nc = 3")
    assert out == "a = 1\n# YOUR CODE HERE\nraise NotImplementedError()\nc = 3" and top is True


def test_unbalanced_markers_are_errors():
    with pytest.raises(AuthoringError, match="never closed"):
        strip_solutions("### BEGIN SOLUTION\nx = 1\n")
    with pytest.raises(AuthoringError, match="without"):
        strip_hidden_tests("x\n### END HIDDEN TESTS\n")


def test_make_exercise_strips_everything_and_tags_top_level_stubs():
    ex = make_exercise(tiny_notebook())
    answer, top, check, prose = ex.cells
    assert "return 2 * x" not in answer.source and "raise NotImplementedError()" in answer.source
    assert "raises-exception" not in answer.metadata.get("tags", [])  # the def runs; calling it raises
    assert top.metadata["tags"] == ["raises-exception"] and "42" not in top.source
    assert "secret_check" not in check.source and "HIDDEN" not in check.source and "visible = 1" in check.source
    assert check.outputs == [] and check.execution_count is None
    assert prose.source == ANSWER_PROMPT
    assert nbgrader_meta(check) == nbgrader_meta(tiny_notebook().cells[2])  # metadata kept for nbgrader


def test_validate_source_finds_broken_metadata():
    nb = tiny_notebook()
    assert validate_source(nb) == []
    nb.cells[1].metadata["nbgrader"]["grade_id"] = "f-answer"  # duplicate id
    nb.cells[2].metadata["nbgrader"]["points"] = 0
    nb.cells[0].metadata["nbgrader"]["solution"] = False
    del nb.metadata["course"]
    nb.cells[2].source = nb.cells[2].source.replace("points=2", "points=5")
    problems = "\n".join(validate_source(nb, "tiny"))
    assert "already used" in problems and "points > 0" in problems and "metadata says points=0" in problems
    assert "nbgrader.solution is not true" in problems and "course.exercise" in problems


def test_check_detects_out_of_date_missing_and_orphan_exercises(tmp_path):
    sol, ex = tmp_path / "solutions", tmp_path / "exercises"
    sol.mkdir()
    nbformat.write(tiny_notebook(), sol / "99-tiny.ipynb")
    assert generate(sol, ex, check=True).changed == [str(ex / "99-tiny.ipynb")]  # missing
    assert not (ex / "99-tiny.ipynb").exists()  # --check writes nothing
    assert generate(sol, ex).changed and generate(sol, ex, check=True).ok
    nb = tiny_notebook()
    nb.cells[2].source = nb.cells[2].source.replace("visible = 1", "visible = 2")
    nbformat.write(nb, sol / "99-tiny.ipynb")
    assert generate(sol, ex, check=True).changed == [str(ex / "99-tiny.ipynb")]  # stale
    generate(sol, ex)
    orphan = make_exercise(tiny_notebook(), "solutions/98-orphan.ipynb")  # generated once, its solution gone
    (ex / "98-orphan.ipynb").write_text(render(orphan))
    (ex / "97-mine.ipynb").write_text("{}")  # someone's notebook: never the generator's to delete
    outcome = generate(sol, ex, check=True)
    assert outcome.changed == [f"{ex / '98-orphan.ipynb'} (removed: its solution notebook is gone)"]
    assert outcome.left_alone == [str(ex / "97-mine.ipynb")]
    proc = subprocess.run([sys.executable, "-m", "course.authoring", "--check", "--solutions", str(sol),
                           "--exercises", str(ex)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 1 and "out of date" in proc.stdout + proc.stderr


def test_every_exercise_carries_the_generators_mark_naming_its_solution(tmp_path):
    ex = make_exercise(tiny_notebook())
    assert generated_from(ex) == "solutions/99-tiny.ipynb" and generated_from(tiny_notebook()) is None
    assert ex.metadata["course"]["exercise"] == "99-tiny"  # the grader's id is kept
    assert holds_solutions(tiny_notebook()) and not holds_solutions(ex)
    for path in sorted((ROOT / "exercises").glob("*.ipynb")):
        assert generated_from(nbformat.read(path, as_version=4)) == f"solutions/{path.name}", path.name


def test_generate_validates_everything_before_writing(tmp_path):
    sol, ex = tmp_path / "solutions", tmp_path / "exercises"
    sol.mkdir()
    nbformat.write(tiny_notebook(), sol / "99-tiny.ipynb")
    (sol / "98-broken.ipynb").write_text("{ not json")
    outcome = generate(sol, ex)
    assert outcome.changed == [] and "98-broken.ipynb: not a readable notebook" in outcome.problems[0]
    assert not ex.exists()
    (sol / "98-broken.ipynb").unlink()
    ex.mkdir()
    (ex / "99-tiny.ipynb").write_text("{}")  # someone's notebook where the exercise would go
    outcome = generate(sol, ex)
    assert outcome.changed == [] and "was not written by the generator" in outcome.problems[0]
    assert (ex / "99-tiny.ipynb").read_text() == "{}"
    for bad in (sol, ex / "99-tiny.ipynb"):
        assert generate(sol, bad).problems and (ex / "99-tiny.ipynb").read_text() == "{}"


def test_the_committed_exercises_are_up_to_date():
    proc = subprocess.run([sys.executable, "-m", "course.authoring", "--check"], capture_output=True, text=True,
                          cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_regenerating_into_a_fresh_folder_gives_the_same_files(tmp_path):
    shutil.copytree(ROOT / "solutions", tmp_path / "solutions")
    outcome = generate(tmp_path / "solutions", tmp_path / "exercises")
    assert outcome.problems == []
    for path in SOLUTIONS:
        assert (tmp_path / "exercises" / path.name).read_text() == (ROOT / "exercises" / path.name).read_text()


def test_there_are_at_least_ten_graded_questions_with_points():
    questions = [nbgrader_meta(c) for p in SOLUTIONS for c in nbformat.read(p, as_version=4).cells]
    graded = [m for m in questions if m.get("grade")]
    assert len(graded) >= 10
    assert all(m["points"] > 0 and m["locked"] for m in graded)


@pytest.mark.parametrize("path", SOLUTIONS, ids=lambda p: p.stem)
def test_no_solution_text_survives_in_the_exercise(path):
    src = nbformat.read(path, as_version=4)
    ex = nbformat.read(ROOT / "exercises" / path.name, as_version=4)
    assert validate_source(src, path.name) == []
    text = render(ex)
    # a line of an answer or a hidden test that appears nowhere else in the source must not be in the exercise
    secret, public = set(), set()
    for cell in src.cells:
        regions = "\n".join(solution_regions(cell.source))
        hidden = cell.source[cell.source.find("### BEGIN HIDDEN TESTS"):] if "### BEGIN HIDDEN TESTS" in cell.source else ""
        hidden = hidden[: hidden.find("### END HIDDEN TESTS")]
        secret.update(line.strip() for line in (regions + "\n" + hidden).splitlines() if len(line.strip()) > 8)
        public.update(line.strip() for line in strip_hidden_tests(strip_solutions(cell.source)[0]).splitlines())
    leaked = [line for line in secret - public if line in text]
    assert secret, "a solution notebook with nothing to hide"
    assert leaked == []
    assert "BEGIN SOLUTION" not in text and "BEGIN HIDDEN TESTS" not in text
    for cell in ex.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None
