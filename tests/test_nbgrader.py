"""A real nbgrader round trip: generate, autograde, and the same points as ``course.grade``.

In the separate venv of ``tools/nbgrader_venv.py`` (created by ``.ci/run``):

1. ``nbgrader generate_assignment`` on ``solutions/`` gives exactly the student versions in
   ``exercises/`` (cell types, sources and nbgrader metadata; nbgrader adds checksums);
2. ``nbgrader autograde`` grades two students: one who submits the exercises with the
   solutions' answers put in, one who submits the blank exercises;
3. nbgrader's points per question (from its gradebook) equal ``python -m course.grade``'s.

Where the venv is missing the test skips and says how to create it, unless
``COURSE_REQUIRE_NBGRADER=1`` (set by ``.ci/run``), where that is a failure.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from course.exercises.generate import nbgrader_meta

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import nbgrader_venv  # noqa: E402

ASSIGNMENT = "ik"
GRADEBOOK_DUMP = """
import json, sys
from nbgrader.api import Gradebook
out = []
with Gradebook(sys.argv[1]) as gb:
    for sub in gb.assignment_submissions(sys.argv[2]):
        for nb in sub.notebooks:
            for g in nb.grades:
                out.append([sub.student.id, nb.name, g.name, g.score, g.max_score])
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def nbgrader_exe():
    exe = nbgrader_venv.default_venv() / "bin" / "nbgrader"
    if not exe.exists():
        reason = f"no nbgrader venv at {exe.parent.parent}: run `python tools/nbgrader_venv.py`"
        if os.environ.get("COURSE_REQUIRE_NBGRADER", "") not in ("", "0"):
            pytest.fail(f"COURSE_REQUIRE_NBGRADER=1 but {reason}", pytrace=False)
        pytest.skip(reason)
    return exe


def _run(cmd, cwd, env):
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, f"{cmd} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def _questions(nb):
    """grade id of each check cell -> the answer cells (indices) since the previous check cell."""
    out, pending = {}, []
    for k, cell in enumerate(nb.cells):
        meta = nbgrader_meta(cell)
        if meta.get("solution"):
            pending.append(k)
        elif meta.get("grade") and cell.cell_type == "code":
            out[meta["grade_id"]] = pending
            pending = []
    return out


def _submission(exercise, solution, answered: set[str]):
    """The exercise with the solution's answer cells put in for the questions in ``answered``."""
    nb = nbformat.from_dict(json.loads(json.dumps(exercise)))
    src = {nbgrader_meta(c)["grade_id"]: c for c in solution.cells if nbgrader_meta(c).get("grade_id")}
    for gid, cells in _questions(nb).items():
        if gid in answered:
            for k in cells:
                nb.cells[k].source = src[nbgrader_meta(nb.cells[k])["grade_id"]].source
    return nb


@pytest.fixture(scope="module")
def round_trip(nbgrader_exe, tmp_path_factory):
    course = tmp_path_factory.mktemp("nbgrader-course")
    env = dict(os.environ, PATH=f"{nbgrader_exe.parent}{os.pathsep}{os.environ.get('PATH', '')}",
               PYTHONPATH=str(ROOT), MPLBACKEND="Agg", JUPYTER_CONFIG_DIR=str(course / ".jupyter"),
               JUPYTER_DATA_DIR=str(course / ".jupyter-data"), IPYTHONDIR=str(course / ".ipython"))
    (course / "nbgrader_config.py").write_text(
        f"c = get_config()\nc.CourseDirectory.root = {str(course)!r}\nc.CourseDirectory.course_id = 'ik-course'\n")
    source = course / "source" / ASSIGNMENT
    source.mkdir(parents=True)
    names = [p.stem for p in sorted((ROOT / "solutions").glob("*.ipynb"))]
    for name in names:
        shutil.copy(ROOT / "solutions" / f"{name}.ipynb", source)
    _run([str(nbgrader_exe), "generate_assignment", ASSIGNMENT, "--force"], course, env)

    ours = course / "ours"
    for name in names:
        exercise = nbformat.read(ROOT / "exercises" / f"{name}.ipynb", as_version=4)
        solution = nbformat.read(ROOT / "solutions" / f"{name}.ipynb", as_version=4)
        gids = list(_questions(exercise))
        plan = {"solution": set(gids), "blank": set()}
        for student, answered in plan.items():
            nb = _submission(exercise, solution, answered)
            for folder in (course / "submitted" / student / ASSIGNMENT, ours / student):
                folder.mkdir(parents=True, exist_ok=True)
                nbformat.write(nb, folder / f"{name}.ipynb")
    _run([str(nbgrader_exe), "autograde", ASSIGNMENT, "--create", "--force"], course, env)
    dump = _run([str(nbgrader_exe.parent / "python"), "-c", GRADEBOOK_DUMP, f"sqlite:///{course / 'gradebook.db'}",
                 ASSIGNMENT], course, env)
    theirs = {(s, nb, g): (score, top) for s, nb, g, score, top in json.loads(dump.stdout)}

    _run([sys.executable, "-m", "course.grade", str(ours), "--out", str(course / "grades"), "--jobs", "2"], course,
         dict(os.environ, PYTHONPATH=str(ROOT)))
    results = json.loads((course / "grades" / "grades.json").read_text())
    mine = {(r["student"], Path(r["submission"]).stem, q["grade_id"]): (q["points"], q["max_points"])
            for r in results for q in r["questions"]}
    return {"course": course, "names": names, "theirs": theirs, "mine": mine}


def test_generate_assignment_gives_exactly_the_exercises(round_trip):
    for name in round_trip["names"]:
        theirs = nbformat.read(round_trip["course"] / "release" / ASSIGNMENT / f"{name}.ipynb", as_version=4)
        ours = nbformat.read(ROOT / "exercises" / f"{name}.ipynb", as_version=4)
        assert len(theirs.cells) == len(ours.cells), name
        for a, b in zip(theirs.cells, ours.cells, strict=True):
            assert (a.cell_type, a.source) == (b.cell_type, b.source), f"{name}: {nbgrader_meta(b).get('grade_id')}"
            meta = {k: v for k, v in nbgrader_meta(a).items() if k not in ("checksum", "cell_type")}
            assert meta == nbgrader_meta(b), f"{name}: {nbgrader_meta(b).get('grade_id')}"


def test_nbgrader_and_course_grade_give_the_same_points_per_question(round_trip):
    theirs, mine = round_trip["theirs"], round_trip["mine"]
    assert set(theirs) == set(mine), sorted(set(theirs) ^ set(mine))
    different = {key: (theirs[key], mine[key]) for key in theirs if theirs[key] != mine[key]}
    assert not different, different
    by_student = {}
    for (student, _, _), (score, top) in mine.items():
        got, most = by_student.get(student, (0.0, 0.0))
        by_student[student] = (got + score, most + top)
    assert by_student["solution"][0] == by_student["solution"][1] > 0  # full marks
    assert by_student["blank"][0] == 0
