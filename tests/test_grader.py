"""course.grader, the batch grader: merging, finding submissions, and one batch in kernels.

The kernel tests grade everything in one batch (``--jobs 2``): every solution notebook,
every generated exercise and the zoo of bad submissions (tests/grading_zoo/zoo.py, built
into a temporary folder).
"""

from __future__ import annotations

import hashlib
import io
import json
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from course.grader import ProgressBar, find_submissions, merge, table

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "grading_zoo"))
import zoo  # noqa: E402

SOLUTIONS = sorted((ROOT / "solutions").glob("*.ipynb"))
EXERCISES = sorted((ROOT / "exercises").glob("*.ipynb"))


@pytest.fixture(scope="module")
def zoo_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("zoo")
    return d, zoo.build(d)


def test_merge_takes_checks_from_the_source_and_answers_from_the_student(zoo_dir):
    src = nbformat.read(ROOT / "solutions" / "01-forward-kinematics.ipynb", as_version=4)
    sub = nbformat.read(zoo_dir[0] / "edited_checks.ipynb", as_version=4)
    extra = nbformat.v4.new_code_cell("helper = 1")
    sub.cells.insert(3, extra)
    del sub.cells[0]  # the student deleted the title
    nb, notes = merge(src, sub)
    ids = [c.metadata.get("nbgrader", {}).get("grade_id") for c in nb.cells]
    src_ids = [c.metadata["nbgrader"]["grade_id"] for c in src.cells]
    assert [i for i in ids if i] == src_ids and notes == []
    by_id = {c.metadata.get("nbgrader", {}).get("grade_id"): c for c in nb.cells}
    assert "BEGIN HIDDEN TESTS" in by_id["fk-planar"].source  # the real check, with hidden tests
    assert "trans2(length, 0.0) @ rot2(angle)" in by_id["fk-planar-answer"].source  # the student's answer
    assert any(c.source == "helper = 1" for c in nb.cells)
    gids = [c.metadata.get("nbgrader", {}).get("grade_id") for c in sub.cells]
    k = gids.index("fk-planar-answer")
    copy = nbformat.from_dict(json.loads(json.dumps(sub.cells[k])))  # a copy of the first answer cell
    copy.source = "def end_frame(lengths, q):\n    return 'second version'\n"
    check_copy = nbformat.from_dict(json.loads(json.dumps(sub.cells[gids.index("fk-planar")])))
    sub.cells.insert(k + 1, copy)
    sub.cells.append(check_copy)
    nb, _ = merge(src, sub)
    sources = [c.source for c in nb.cells]
    assert sources.index(copy.source) < sources.index(by_id["fk-planar"].source)  # runs before the check
    assert sum("Question(\"fk-planar\"" in x for x in sources) == 1  # the copied check cell is dropped


def test_find_submissions_and_progress_bar_and_table(zoo_dir):
    subs = find_submissions([zoo_dir[0]])
    assert {s.student for s in subs} >= {"cheater", "kernel_death", "infinite_loop"}
    out = io.StringIO()
    bar = ProgressBar(3, stream=out, width=6)
    for name in "abc":
        bar.update(name)
    bar.close()
    assert out.getvalue().split("\r")[-1] == "[######] 3/3 100%  c\n"
    text = table([{"student": "ann", "exercise": "01", "total": 2.0, "max_total": 3.0, "notes": [],
                   "questions": [{"status": "passed"}, {"status": "timed out"}]}])
    assert "ann" in text and "2/3" in text and "timed out" in text


def test_huge_outputs_are_dropped_but_check_records_are_kept():
    from course.checks import RECORD_MIME
    from course.grader import _client_class

    client = _client_class()(nbformat.v4.new_notebook(), kernel_name="python3")
    client.max_output, client.clear_before_next_output = 100, False

    def msg(kind, content):
        return {"msg_type": kind, "header": {"msg_type": kind}, "parent_header": {"msg_id": "m"}, "content": content}

    outs = []
    for _ in range(5):
        client.output(outs, msg("stream", {"name": "stdout", "text": "x" * 40}), None, 0)
    record = {"data": {"text/plain": "[q] 1/1", RECORD_MIME: {"grade_id": "q"}}, "metadata": {}}
    client.output(outs, msg("display_data", record), None, 0)
    texts = [o.get("text") for o in outs if o.output_type == "stream"]
    assert texts[:2] == ["x" * 40] * 2 and "dropped by the grader" in texts[2] and len(texts) == 3
    assert outs[-1].data[RECORD_MIME] == {"grade_id": "q"}


# -- the grader, in kernels: one batch for everything -------------------------------------------------


CELL_TIMEOUT = 8  # seconds: each cell of a solution takes well under 1 s; the infinite loop costs this


def _digest(paths):
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}


@pytest.fixture(scope="module")
def graded(tmp_path_factory, zoo_dir):
    cwd = tmp_path_factory.mktemp("grader-cwd")
    ZOO = zoo_dir[0]
    originals = sorted(ZOO.glob("*.ipynb")) + SOLUTIONS + EXERCISES
    before = _digest(originals)
    cmd = [sys.executable, "-m", "course.grade", str(ZOO), *map(str, SOLUTIONS), *map(str, EXERCISES),
           "--out", "out", "--jobs", "2", "--cell-timeout", str(CELL_TIMEOUT), "--total-timeout", "90", "--progress"]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    results = json.loads((cwd / "out" / "grades.json").read_text())
    return {"cwd": cwd, "proc": proc, "results": results, "before": before, "after": _digest(originals), "zoo": ZOO,
            "expected": zoo_dir[1]}


def _by_submission(graded, path):
    [res] = [r for r in graded["results"] if Path(r["submission"]) == path]
    return res


def test_originals_are_byte_identical_and_no_scratch_files_appear(graded):
    assert graded["after"] == graded["before"]
    assert sorted(p.name for p in graded["cwd"].iterdir()) == ["out"]
    assert sorted(p.name for p in (graded["cwd"] / "out").iterdir()) == ["feedback", "grades.csv", "grades.json"]


@pytest.mark.parametrize("path", SOLUTIONS, ids=lambda p: p.stem)
def test_every_solution_scores_full_marks(graded, path):
    res = _by_submission(graded, path)
    assert res["max_total"] > 0 and res["total"] == res["max_total"], json.dumps(res, indent=1)
    assert all(q["status"] == "passed" for q in res["questions"])


@pytest.mark.parametrize("path", EXERCISES, ids=lambda p: p.stem)
def test_every_exercise_scores_zero_saying_not_implemented(graded, path):
    res = _by_submission(graded, path)
    assert res["questions"] and res["total"] == 0
    for q in res["questions"]:
        assert q["status"] == "not implemented" and "not implemented" in q["feedback"], q


ZOO_CASES = [*zoo.cases(nbformat.read(ROOT / "solutions" / "01-forward-kinematics.ipynb", as_version=4)),
             "corrupt-01-forward-kinematics"]


@pytest.mark.parametrize("name", ZOO_CASES)
def test_zoo_gets_exactly_the_expected_points_and_reasons(graded, name):
    res = _by_submission(graded, graded["zoo"] / f"{name}.ipynb")
    expected = graded["expected"][name]
    got = {q["grade_id"]: q for q in res["questions"]}
    assert set(got) == set(expected)
    for gid, (points, status, reason) in expected.items():
        assert (got[gid]["points"], got[gid]["status"]) == (points, status), got[gid]["feedback"]
        assert reason in got[gid]["feedback"] + " ".join(res["notes"]), got[gid]["feedback"]


def test_result_files_are_complete_and_small(graded):
    out = graded["cwd"] / "out"
    rows = (out / "grades.csv").read_text().splitlines()
    assert rows[0].startswith("student,exercise,submission,total,max_total,fk-planar,fk-mixed")
    assert len(rows) == 1 + len(graded["results"]) == 1 + len(ZOO_CASES) + len(SOLUTIONS) + len(EXERCISES)
    assert (out / "grades.json").stat().st_size < 500_000  # the huge outputs were dropped
    assert f"timed out after {CELL_TIMEOUT} s" in (out / "feedback" / "infinite_loop.txt").read_text()
    assert "[" in graded["proc"].stderr and f"{len(rows) - 1}/{len(rows) - 1}" in graded["proc"].stderr  # the bar
    assert "kernel_death" in graded["proc"].stdout  # the table
