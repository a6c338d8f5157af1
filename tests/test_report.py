"""The class report (course.grading.report): a synthetic class graded by ``python -m course.grade``, and the report's
numbers recomputed here from ``grades.json``, independently of the report's code.

The class: for two exercises, three students who hand in the solution, one who hands in the blank exercise, and one
student per plausible one-mistake answer of ``tests/mistakes/`` (so each diagnosis is known in advance).
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys

import nbformat
import numpy as np
import pytest

from course.exercises.generate import nbgrader_meta
from course.grading import report

from .exercise_runner import ROOT, answers_with, load_mistakes

EXERCISES = ("01-forward-kinematics", "02-analytic-solutions")


MISTAKES = load_mistakes()


def _submission(notebook: str, mistake: dict | None, blank: bool = False):
    """The student version with the solution's answers (``mistake`` made in one of them), or blank."""
    exercise = nbformat.read(ROOT / "exercises" / f"{notebook}.ipynb", as_version=4)
    if blank:
        return exercise
    answers = answers_with(ROOT / "solutions" / f"{notebook}.ipynb", mistake)
    for cell in exercise.cells:
        gid = nbgrader_meta(cell).get("grade_id")
        if gid in answers:
            cell.source = answers[gid]
    return exercise


@pytest.fixture(scope="module")
def graded_class(tmp_path_factory):
    base = tmp_path_factory.mktemp("report-class")
    subs, plan = base / "submissions", {}
    for notebook in EXERCISES:
        students = [(f"{notebook[:2]}-solution-{k}", None, False) for k in range(3)]
        students.append((f"{notebook[:2]}-blank", None, True))
        students += [(f"{notebook[:2]}-{m['name']}", m, False) for m in MISTAKES[notebook]]
        for student, edit, blank in students:
            folder = subs / student
            folder.mkdir(parents=True)
            nbformat.write(_submission(notebook, edit, blank), folder / f"{notebook}.ipynb")
            plan[student] = (notebook, edit)
    out = base / "grades"
    proc = subprocess.run([sys.executable, "-m", "course.grade", str(subs), "--out", str(out), "--jobs", "2",
                           "--seed", "7"], capture_output=True, text=True, timeout=1200,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 0, proc.stderr[-3000:]
    records = json.loads((out / "grades.json").read_text())
    return {"out": out, "records": records, "plan": plan, "stdout": proc.stdout,
            "summary": report.summarize(records), "html": (out / report.REPORT).read_text(encoding="utf-8")}


def test_the_class_is_large_enough_and_every_run_wrote_its_report(graded_class):
    assert len(graded_class["records"]) >= 30
    assert (graded_class["out"] / "report.html").is_file()
    assert "hardest questions (mean score):" in graded_class["stdout"]  # the terminal's summary


def _by_question(records, exercise):
    rows = {}
    for r in records:
        if r["exercise"] != exercise:
            continue
        for q in r["questions"]:
            rows.setdefault(q["grade_id"], []).append((r, q))
    return rows


@pytest.mark.parametrize("exercise", EXERCISES)
def test_shares_difficulty_and_discrimination_match_the_records(graded_class, exercise):
    summary = graded_class["summary"]["exercises"][exercise]
    rows = _by_question(graded_class["records"], exercise)
    assert {q["grade_id"] for q in summary["questions"]} == set(rows)
    for item in summary["questions"]:
        pairs = rows[item["grade_id"]]
        item_score = np.array([q["points"] / q["max_points"] for _, q in pairs])
        rest = np.array([(r["total"] - q["points"]) / (r["max_total"] - q["max_points"]) for r, q in pairs])
        n = len(pairs)
        assert item["students"] == n
        assert item["full"] == pytest.approx(np.mean(item_score == 1.0))
        assert item["zero"] == pytest.approx(np.mean(item_score == 0.0))
        assert item["partial"] == pytest.approx(1.0 - np.mean(item_score == 1.0) - np.mean(item_score == 0.0))
        assert item["difficulty"] == pytest.approx(item_score.mean())
        if item_score.std() > 0 and rest.std() > 0:
            assert item["discrimination"] == pytest.approx(np.corrcoef(item_score, rest)[0, 1])
        else:
            assert item["discrimination"] is None and item["low_discrimination"]
    difficulties = [q["difficulty"] for q in summary["questions"]]
    assert difficulties == sorted(difficulties), "the hardest question comes first"


@pytest.mark.parametrize("exercise", EXERCISES)
def test_every_known_mistake_is_counted_under_its_symptom(graded_class, exercise):
    summary = {q["grade_id"]: q for q in graded_class["summary"]["exercises"][exercise]["questions"]}
    records = {r["student"]: r for r in graded_class["records"]}
    for student, (notebook, edit) in graded_class["plan"].items():
        if notebook != exercise or edit is None:
            continue
        question = records[student]["questions"]
        mine = next(q for q in question if q["grade_id"] == edit["question"])
        failed = [p for p in mine["parts"] if not p["passed"]]
        assert failed, f"{student}: no failed part"  # tests/test_exercises.py holds this for the visible checks
        groups = [m for m in summary[edit["question"]]["mistakes"] if student in m["who"]]
        assert groups, f"{student}: in no symptom group of {edit['question']}"
        # the symptom the mistake is known to show is named by one of this student's groups (or its message)
        named = [g for g in groups if edit["symptom"].lower() in g["symptom"].lower()]
        messages = " ".join(p["message"] for p in failed).lower()
        assert named or edit["symptom"].lower() in messages, (student, edit["symptom"], [g["symptom"] for g in groups])
    for gid, item in summary.items():  # every count is the number of distinct students with a failed part there
        for m in item["mistakes"]:
            assert m["students"] == len(m["who"]) == len(set(m["who"]))
            for who in m["who"]:
                q = next(q for q in records[who]["questions"] if q["grade_id"] == gid)
                assert any(not p["passed"] and report.symptom(p["message"]) == m["symptom"] for p in q["parts"])


def test_the_page_shows_the_numbers_and_needs_no_network(graded_class):
    page, summary = graded_class["html"], graded_class["summary"]
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page), "a remote asset"
    assert "<script" not in page
    for exercise in EXERCISES:
        for item in summary["exercises"][exercise]["questions"]:
            assert f"{item['difficulty']:.2f}" in page
            for m in item["mistakes"]:
                assert report.html.escape(m["symptom"]) in page
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert len(images) == 1 + 2 * len(EXERCISES)  # the course's histogram; per exercise, scores and shares
    for student in graded_class["plan"]:  # examples are anonymised: names appear only in the lists of problems
        if student not in {row["student_name"] for row in summary["did_not_run"] + summary["provenance"]}:
            assert student not in page


def test_report_only_rebuilds_the_same_page_without_grading(graded_class, tmp_path):
    out = tmp_path / "again"
    out.mkdir()
    (out / "grades.json").write_text((graded_class["out"] / "grades.json").read_text())
    proc = subprocess.run([sys.executable, "-m", "course.grade", "--report-only", str(out)], capture_output=True,
                          text=True, timeout=300, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 0, proc.stderr
    again = (out / "report.html").read_text(encoding="utf-8")
    strip = lambda text: re.sub(r'src="data:image/png;base64,[^"]+"', "", text)  # noqa: E731 (PNG bytes may differ)
    assert strip(again) == strip(graded_class["html"])
    assert "report:" in proc.stdout


@pytest.mark.parametrize("content, says", [(None, "does not exist"), ("{not json", "cannot be read"),
                                           ('{"a": 1}', "is not the grader's results")])
def test_report_only_on_a_folder_without_results_is_a_clear_error(tmp_path, content, says):
    if content is not None:
        (tmp_path / "grades.json").write_text(content)
    proc = subprocess.run([sys.executable, "-m", "course.grade", "--report-only", str(tmp_path)], capture_output=True,
                          text=True, timeout=300, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 2 and says in proc.stderr and "--report-only" in proc.stderr
    assert not (tmp_path / "report.html").exists()


def test_a_strange_string_from_a_student_is_escaped_and_cannot_break_the_page():
    q = {"grade_id": "q1", "points": 0.0, "max_points": 1.0, "status": "failed", "feedback": "",
         "parts": [{"title": "t", "points": 1.0, "earned": 0.0, "passed": False,
                    "message": "f differs; <script>alert(1)</script> \ud800 \x1b[31m"}]}
    records = [{"student": f"<b>s{k}</b>", "exercise": "ex", "total": 0.0, "max_total": 1.0, "notes": [],
                "questions": [q]} for k in range(3)]
    page = report.render_html(report.summarize(records))
    assert "<script>" not in page and "&lt;script&gt;" in page
    page.encode("utf-8")  # a lone surrogate would fail here


def test_correlation_is_undefined_when_nothing_varies():
    assert report._correlation([1.0, 1.0, 1.0], [0.0, 0.5, 1.0]) is None
    assert math.isclose(report._correlation([0.0, 1.0, 2.0], [0.0, 2.0, 4.0]), 1.0)
