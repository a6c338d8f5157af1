"""course.checks (checks inside notebooks) and course.grader (the batch grader).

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
import numpy as np
import pytest

from course.checks import Question, expect_close, forbidden_names
from course.grader import ProgressBar, find_submissions, merge, table

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "grading_zoo"))
import zoo  # noqa: E402

SOLUTIONS = sorted((ROOT / "solutions").glob("*.ipynb"))
EXERCISES = sorted((ROOT / "exercises").glob("*.ipynb"))


# -- the check library, without a kernel ----------------------------------------------------------


def _question(func, forbid=(), **kw):
    q = Question("demo", points=3, answer="f", forbid=forbid, namespace={"f": func} if func else {}, **kw)

    @q.part(1, "f(2) is 4")
    def _(f):
        expect_close(f(2.0), 4.0, "f(2.0)")

    @q.part(2, "f of a vector doubles it")
    def _(f):
        expect_close(f(np.array([1.0, 2.0])), [2.0, 4.0], "f([1, 2])")

    return q


def test_points_are_earned_per_part_with_specific_messages(capsys):
    r = _question(lambda x: x * 2).run()
    assert (r.points, r.status) == (3, "passed")
    points = _question(lambda x: x * 2 if np.ndim(x) == 0 else x).report()  # outside IPython: printed
    assert repr(points) == "1.0" and "[demo] 1/3 points" in capsys.readouterr().out  # nbgrader's partial credit
    r = _question(lambda x: x * 2 if np.ndim(x) == 0 else x).run()
    assert (r.points, r.status) == (1, "partial")
    assert r.parts[1].message == "f([1, 2]) differs at index 0: expected [2.0, 4.0], got [1.0, 2.0]"


def test_not_implemented_and_missing_give_zero_without_raising():
    def stub(x):
        raise NotImplementedError()

    r = _question(stub).run()
    assert (r.points, r.status) == (0, "not implemented") and "not implemented" in r.message
    def helper(x):
        raise NotImplementedError

    r = _question(lambda x: helper(x)).run()
    assert r.status == "not implemented" and "calls `helper`, which is not implemented" in r.message
    r = _question(None).run()
    assert (r.points, r.status) == (0, "missing") and "`f` is not defined" in r.message


def test_student_exceptions_name_the_call_and_check_bugs_are_not_blamed_on_the_student():
    def bad(x):
        raise ValueError("no")

    r = _question(bad).run()
    assert r.points == 0 and "your function raised ValueError: no when called as f(2.0)" in r.parts[0].message
    r = _question(lambda x: sys.exit(3)).run()
    assert r.points == 0 and "your function raised SystemExit: 3" in r.parts[0].message

    def mutates(x):
        x *= 0
        return 2 * x

    q = Question("mut", points=1, answer="f", namespace={"f": mutates})

    @q.part(1, "leaves its argument alone")
    def _(f):
        v = np.ones(2)
        f(v)
        expect_close(v, [1, 1], "the argument after the call")

    assert "differs" in q.run().parts[0].message  # the checks see what the student's code did to the input
    q = Question("bug", points=1, answer="f", namespace={"f": abs})

    @q.part(1, "buggy check")
    def _(f):
        return 1 / 0

    r = q.run()
    assert r.status == "check error" and "tell your instructor" in r.parts[0].message


def test_calls_into_the_package_implementation_are_flagged_statically_and_at_run_time():
    from course import planar_chain

    def static_cheat(x):
        return planar_chain([1.0]).end_point([0.0]) * 0 + 2 * x

    assert forbidden_names(static_cheat, ["course.chain.Chain.end_point"]) == ["course.chain.Chain.end_point"]
    r = _question(static_cheat, forbid=["course.chain.Chain.end_point"]).run()
    assert (r.points, r.status) == (0, "forbidden") and "course.chain.Chain.end_point" in r.message

    def sneaky(x):
        arm = planar_chain([1.0])
        getattr(arm, "end" + "_point")([0.0])  # invisible to the static check
        return 2 * x

    assert forbidden_names(sneaky, ["course.chain.Chain.end_point"]) == []
    r = _question(sneaky, forbid=["course.chain.Chain.end_point"]).run()
    assert r.status == "forbidden"
    from course.chain import Chain

    assert Chain.end_point.__name__ == "end_point" and not hasattr(Chain.end_point, "__wrapped__")  # restored

    def helper(x):
        return np.linalg.pinv(np.atleast_2d(x))

    def through_a_helper(x):
        return 2 * x + 0 * helper(x).sum()

    assert forbidden_names(through_a_helper, ["numpy.linalg.pinv"]) == ["numpy.linalg.pinv"]
    assert forbidden_names(lambda x: 2 * x, ["numpy.linalg.pinv"]) == []
    import functools

    assert forbidden_names(np.linalg.pinv, ["numpy.linalg.pinv"]) == ["numpy.linalg.pinv"]  # truncated_pinv = np.linalg.pinv
    assert forbidden_names(functools.partial(np.linalg.pinv, rcond=1e-3), ["numpy.linalg.pinv"]) == ["numpy.linalg.pinv"]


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


# -- every check, in-process: the solution earns everything, wrong answers lose points ----------------


def _cells(path):
    return nbformat.read(path, as_version=4).cells


def _run_checks(path, replace=None):
    """Run a solution notebook's code cells in one namespace; ``replace``: answer grade_id -> source."""
    import contextlib

    from course.authoring import nbgrader_meta

    ns, results = {"__name__": "__main__"}, {}
    for cell in _cells(path):
        if cell.cell_type != "code":
            continue
        meta = nbgrader_meta(cell)
        source = (replace or {}).get(meta.get("grade_id"), cell.source)
        with contextlib.redirect_stdout(io.StringIO()):
            exec(compile(source, f"<{meta.get('grade_id')}>", "exec"), ns)
        if meta.get("grade"):
            results[meta["grade_id"]] = ns["q"].result
    return results


@pytest.mark.parametrize("path", SOLUTIONS, ids=lambda p: p.stem)
def test_in_process_the_solution_earns_every_point_and_garbage_earns_none(path):
    for r in _run_checks(path).values():
        assert r.status == "passed" and r.points == r.max_points, r.text()
    answers = {c.metadata["nbgrader"]["grade_id"]: c.source for c in _cells(path) if c.metadata["nbgrader"]["solution"]}
    garbage = {}
    for gid, source in answers.items():
        name = source.split("def ", 1)[1].split("(", 1)[0]
        garbage[gid] = f"{name} = lambda *args, **kwargs: np.full(1, 7.0)\n"
    for r in _run_checks(path, garbage).values():
        assert r.points == 0 and r.status == "failed", r.text()
        assert all(p.message for p in r.parts), r.text()  # every failed part says why


WRONG = {  # plausible mistakes: (notebook, answer cell, old text, new text, question, points at most)
    "jacobian-prismatic-sign": ("04-jacobian", "jacobian-answer", "J[:, i] = a[:d]", "J[:, i] = -a[:d]", "jacobian", 2,
                                "column 2 (prismatic) of your Jacobian differs from finite differences at q = ["),
    "jacobian-local-axis": ("04-jacobian", "jacobian-answer", "a = R @ np.array(joint.axis)",
                            "a = np.array(joint.axis)", "jacobian", 2),
    "pinv-untruncated": ("06-pseudo-inverse-svd", "pinv-answer", "keep = s > max(rcond * (s[0] if s.size else 0.0), 0.0)",
                         "keep = s > 0", "pinv", 3),
    "limits-clipped": ("07-joint-limits", "limits-answer", "        out |= leaving\n        J[:, leaving] = 0.0\n",
                       "        return np.clip(q + L, lo, hi) - q\n", "limits", 3),
    "ccd-first-to-last": ("09-transpose-and-ccd", "ccd-answer", "reversed(range(arm.n))", "range(arm.n)", "ccd", 3),
    "transpose-no-alpha": ("09-transpose-and-ccd", "transpose-answer", "(E @ JJtE / denom) * g", "g", "transpose", 1),
    "drag-depth-zero": ("11-dragging", "drag-answer", "[x + dx, y + dy, z]", "[x + dx, y + dy, 0.5]", "drag", 1),
    "solver-no-clamp": ("05-iterative-solver", "ik-loop-answer", "L = clamp_step(np.linalg.pinv(chain.jacobian(q)) @ E, max_step)",
                        "L = np.linalg.pinv(chain.jacobian(q)) @ E", "ik-loop", 3),
    "two-link-one-elbow": ("02-analytic-solutions", "two-link-answer", "[np.arccos(c2), -np.arccos(c2)]",
                           "[np.arccos(c2)]", "two-link", 2),
    "pick-first-not-nearest": ("10-selection", "pick-answer", "(best is None or t < best[1])", "best is None",
                               "pick", 2),
    "preference-sign": ("08-null-space-preference", "preference-answer", "(Jp @ J - np.eye(J.shape[1])) @ C",
                        "(np.eye(J.shape[1]) - Jp @ J) @ C", "preference", 2),
}


@pytest.mark.parametrize("case", sorted(WRONG))
def test_in_process_plausible_mistakes_lose_points(case):
    nb_name, gid, old, new, question, at_most, *message = WRONG[case]
    path = ROOT / "solutions" / f"{nb_name}.ipynb"
    [source] = [c.source for c in _cells(path) if c.metadata["nbgrader"]["grade_id"] == gid]
    assert old in source
    r = _run_checks(path, {gid: source.replace(old, new)})[question]
    assert r.points <= at_most and r.status in ("partial", "failed"), r.text()
    assert all(p.message for p in r.parts if not p.passed), r.text()
    assert not message or message[0] in r.text(), r.text()
