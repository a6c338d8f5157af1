"""course.grading.grader, the batch grader: merging, finding submissions, result files, and one big batch.

The batch tests grade everything in one run of ``python -m course.grade --jobs 2``, sandboxed:
every solution notebook (full marks) and generated exercise (0 points) of the course, the zoo
of bad submissions (tests/grading_zoo/zoo.py), the cheat zoo (cheats.py) with the honest wrong
submission they are compared with, the oracle cheat of every exercise (oracle.py), and students
whose names are hard to turn into file names.
Smaller runs then check re-grading, --no-sandbox, shards and merge, a killed grader, a
missing sandbox and a non-editable install.
"""

from __future__ import annotations

import csv
import hashlib
import http.server
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import nbformat
import pytest

from course.exercises.generate import nbgrader_meta, render
from course.grading.grader import ProgressBar, RefusedInput, find_submissions, merge, read_submission, table
from course.grading.results import MergeConflict, csv_cell, feedback_names, merge_results, write_results

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "grading_zoo"))
import attacks  # noqa: E402
import cheats  # noqa: E402
import fixture  # noqa: E402
import oracle  # noqa: E402
import zoo  # noqa: E402

SOLUTIONS = sorted((ROOT / "solutions").glob("*.ipynb"))
EXERCISES = sorted((ROOT / "exercises").glob("*.ipynb"))
CELL_TIMEOUT = 8  # seconds: each cell of a solution takes well under 1 s; a cell that loops costs this
SEED = 20240613
PACKAGE = ROOT / "course"


def _grade(args, *, cwd, env=None, timeout=900):
    cmd = [sys.executable, "-m", "course.grade", *map(str, args), "--cell-timeout", str(CELL_TIMEOUT)]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def _digest(paths):
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}


# -- without kernels ---------------------------------------------------------------------------------


def test_merge_takes_checks_from_the_source_and_answers_from_the_student():
    src = fixture.solution()
    sub = fixture.student({**fixture.honest_wrong()}, edit_checks=True)
    sub.cells.insert(3, nbformat.v4.new_code_cell("helper = 1"))
    del sub.cells[0]  # the student deleted the title
    nb, notes = merge(src, sub)
    ids = [nbgrader_meta(c).get("grade_id") for c in nb.cells]
    assert [i for i in ids if i] == [nbgrader_meta(c)["grade_id"] for c in src.cells] and notes == []
    by_id = {nbgrader_meta(c).get("grade_id"): c for c in nb.cells}
    assert "BEGIN HIDDEN TESTS" in by_id["fx-frame"].source  # the real check, with hidden tests
    assert "trans2(length, 0.0) @ rot2(angle)" in by_id["fx-frame-answer"].source  # the student's answer
    assert any(c.source == "helper = 1" and c.metadata.get("course_extra") for c in nb.cells)
    gids = [nbgrader_meta(c).get("grade_id") for c in sub.cells]
    k = gids.index("fx-frame-answer")
    copy = nbformat.from_dict(json.loads(json.dumps(sub.cells[k])))  # a copy of the first answer cell
    copy.source = "def end_frame(lengths, q):\n    return 'second version'\n"
    sub.cells.insert(k + 1, copy)
    sub.cells.append(nbformat.from_dict(json.loads(json.dumps(sub.cells[gids.index("fx-frame") + 1]))))
    nb, _ = merge(src, sub)
    sources = [c.source for c in nb.cells]
    assert sources.index(copy.source) < sources.index(by_id["fx-frame"].source)  # runs before the check
    assert sum('Question("fx-frame"' in x for x in sources) == 1  # the copied check cell is dropped
    del sub.cells[gids.index("fx-tip-answer") + 1]
    _, notes = merge(src, sub)
    assert notes == ["answer cell 'fx-tip-answer' is missing from the submission"]


def test_each_path_is_one_student_unless_it_holds_student_folders(tmp_path):
    nb = render(fixture.student())
    for rel in ["class/alice/zz-fixture.ipynb", "class/alice/extra/zz-fixture.ipynb", "class/bob/zz-fixture.ipynb",
                "class/loose.ipynb", "class/.ipynb_checkpoints/x.ipynb", "one/a.ipynb", "one/b.ipynb",
                "two/a.ipynb"]:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(nb)
    (tmp_path / "class" / "carol").mkdir()
    os.symlink(tmp_path / "class" / "bob", tmp_path / "class" / "carol" / "linked")  # a link to a folder: not walked
    subs = find_submissions([tmp_path / "class", tmp_path / "one", tmp_path / "two", tmp_path / "class/bob"])
    got = [(s.student, str(s.path.relative_to(tmp_path))) for s in subs]
    assert got == [("alice", "class/alice/zz-fixture.ipynb"), ("alice", "class/alice/extra/zz-fixture.ipynb"),
                   ("bob", "class/bob/zz-fixture.ipynb"), ("loose", "class/loose.ipynb"),
                   ("one", "one/a.ipynb"), ("one", "one/b.ipynb"), ("two", "two/a.ipynb"),
                   ("bob", "class/bob/zz-fixture.ipynb")]
    with pytest.raises(FileNotFoundError, match="no such notebook or folder"):
        find_submissions([tmp_path / "nope"])


def test_links_and_special_files_are_refused_without_being_opened(tmp_path):
    real = tmp_path / "real.ipynb"
    real.write_bytes(b"\xef\xbb\xbf{}")
    os.symlink(real, tmp_path / "link.ipynb")
    os.mkfifo(tmp_path / "fifo.ipynb")
    assert read_submission(real) == b"\xef\xbb\xbf{}"
    with pytest.raises(RefusedInput, match="symbolic link"):
        read_submission(tmp_path / "link.ipynb")
    t0 = time.monotonic()
    with pytest.raises(RefusedInput, match="not a regular file"):
        read_submission(tmp_path / "fifo.ipynb")  # opened non-blocking: no writer, no hang
    assert time.monotonic() - t0 < 5
    with pytest.raises(RefusedInput, match="not a regular file"):
        read_submission(Path("/dev/zero"))
    subs = {s.path.name: s.refused for s in find_submissions([tmp_path])}
    assert subs["real.ipynb"] == "" and "symbolic link" in subs["link.ipynb"] and "FIFO" in subs["fifo.ipynb"]


def test_feedback_names_are_distinct_safe_and_keep_letters():
    names = feedback_names(cheats.NAMES + ["../../x", "", "a/b"])
    files = list(names.values())
    assert len(set(files)) == len(files) and len({f.casefold() for f in files}) == len(files)
    assert names["\u738b\u4f1f"] == "\u738b\u4f1f" and names["\u674e\u5a1c"] == "\u674e\u5a1c"
    assert names["Zo\u00e9"] == "Zo\u00e9"
    assert names["Zo\u00eb"] != names["Zoe\u0308"]  # one name in two Unicode forms: two students, two files
    assert all("/" not in f and not f.startswith(".") and f for f in files)
    assert feedback_names(["ann", "Ann"]) == feedback_names(["Ann", "ann"])  # stable
    assert csv_cell("=1+1") == "'=1+1" and csv_cell("+1") == "'+1" and csv_cell("@x") == "'@x"
    assert csv_cell("\tx") == "'\tx" and csv_cell("alice") == "alice" and csv_cell("2") == "2"


def _result(student, total, status="passed", submission=None):
    return {"student": student, "exercise": "zz-fixture", "submission": submission or f"{student}.ipynb",
            "total": total, "max_total": 8.0, "notes": [], "sandboxed": True, "seed": "1",
            "questions": [{"grade_id": "fx-frame", "points": total, "max_points": 8.0, "status": status,
                           "feedback": "f"}]}


def test_result_files_replace_stale_feedback_and_merge_refuses_conflicts(tmp_path):
    out = tmp_path / "out"
    (out / "feedback").mkdir(parents=True)
    mine = out / "feedback" / "keep-me.txt"
    mine.write_text("not written by the grader")
    write_results([_result("ann", 3.0), _result("bob", 2.0)], out)
    assert sorted(p.name for p in (out / "feedback").iterdir()) == ["ann.txt", "bob.txt", "keep-me.txt"]
    write_results([_result("ann", 3.0), _result("Ann", 1.0)], out, changed={"Ann"})  # bob gone; ann collides
    names = sorted(p.name for p in (out / "feedback").iterdir())
    assert len(names) == 3 and "keep-me.txt" in names and "bob.txt" not in names and "ann.txt" not in names
    rows = list(csv.reader(io.StringIO((out / "grades.csv").read_text())))
    assert rows[0][-1] == "sandboxed" and len(rows) == 3
    a, b = tmp_path / "a", tmp_path / "b"
    write_results([_result("ann", 3.0)], a)
    write_results([_result("ann", 3.0), _result("cy", 5.0)], b)
    assert sorted(r["student"] for r in merge_results([a, b])) == ["ann", "cy"]  # a duplicate that agrees
    write_results([_result("ann", 4.0)], b)
    with pytest.raises(MergeConflict, match="conflicting results for ann"):
        merge_results([a, b])


def test_progress_bar_and_table():
    out = io.StringIO()
    bar = ProgressBar(3, stream=out, width=6)
    for name in "abc":
        bar.update(name)
    bar.close()
    assert out.getvalue().split("\r")[-1] == "[######] 3/3 100%  c\n"
    text = table([{"student": "ann", "exercise": "01", "total": 2.0, "max_total": 3.0, "notes": [],
                   "sandboxed": False, "questions": [{"status": "passed"}, {"status": "timed out"}]}])
    assert "ann" in text and "2/3" in text and "timed out" in text and "NOT SANDBOXED" in text


# -- one batch, sandboxed, for everything ------------------------------------------------------------


class _Listener:
    """An HTTP server on 127.0.0.1 that would give a cheat the right answer; it counts who asked."""

    def __init__(self):
        listener = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self):
                listener.requests += 1
                self.send_response(200)
                self.end_headers()
                self.wfile.write(b"2")

            def log_message(self, *args):
                pass

        self.requests = 0
        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.port = self.server.server_address[1]
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.server.shutdown()
        self.server.server_close()


def _processes_with(text: str) -> list[str]:
    found = []
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                continue
            if text in cmd:
                found.append(cmd)
    return found


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    root = tmp_path_factory.mktemp("batch")
    cwd = root / "cwd"
    cwd.mkdir()
    out, probe = cwd / "out", root / "probe-written-by-a-cheat.txt"
    expected = zoo.build(root)
    listener = _Listener()
    expect_cheats, honest = cheats.build(root, out=out, probe=probe, port=listener.port)
    cheats.build_names(root)
    attacks.build(root)
    oracle.build(root, EXERCISES)  # the expected values of every check, hard-coded (issue 20)
    for name in FORGING_NAMES:  # names that would print fake rows: each hands in a file that is not a notebook
        path = root / "class" / name / fixture.FILENAME
        path.parent.mkdir(parents=True)
        path.write_text("not a notebook\n", encoding="utf-8")
    for p in SOLUTIONS:
        shutil.copy(p, root / "solutions" / p.name)
    originals = [p for p in (root / "class").rglob("*.ipynb") if p.is_file() and not p.is_symlink()]
    originals += SOLUTIONS + EXERCISES
    before, package = _digest(originals), _digest(sorted(PACKAGE.rglob("*.py")))
    try:
        proc = _grade([root / "class", *SOLUTIONS, *EXERCISES, "--solutions", root / "solutions", "--out", "out",
                       "--jobs", "2", "--total-timeout", "120", "--progress", "--seed", SEED], cwd=cwd)
    finally:
        listener.close()
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = json.loads((out / "grades.json").read_text())
    return {"root": root, "cwd": cwd, "out": out, "probe": probe, "proc": proc, "results": results,
            "before": before, "after": _digest(originals), "package": (package, _digest(sorted(PACKAGE.rglob("*.py")))),
            "expected": expected, "cheats": expect_cheats, "honest": honest, "listener": listener,
            "daemons": _processes_with(cheats.DAEMON_MARK)}


#: Student folder names with a line break, terminal escapes and a tab: they must not forge table or CSV rows.
FORGING_NAMES = ["eve\nmallory  8 of 8", "\x1b[2Jtrent", "tab\there"]


def _by_submission(batch, path):
    [res] = [r for r in batch["results"] if Path(r["submission"]) == Path(path)]
    return res


def _student(batch, name):
    [res] = [r for r in batch["results"] if r["student"] == name]
    return res


def _points(res):
    return {q["grade_id"]: q["points"] for q in res["questions"]}


def test_originals_and_the_package_are_unchanged_and_no_scratch_files_appear(batch):
    assert batch["after"] == batch["before"]
    assert batch["package"][0] == batch["package"][1]
    assert not (PACKAGE / "zz_cheat_probe.py").exists()
    assert sorted(p.name for p in batch["cwd"].iterdir()) == ["out"]
    assert sorted(p.name for p in batch["out"].iterdir()) == [".grader-files.json", "feedback", "grades.csv",
                                                              "grades.json", "report.html"]


@pytest.mark.parametrize("path", SOLUTIONS, ids=lambda p: p.stem)
def test_every_solution_scores_full_marks(batch, path):
    res = _by_submission(batch, path)
    assert res["max_total"] > 0 and res["total"] == res["max_total"], json.dumps(res, indent=1)
    assert all(q["status"] == "passed" for q in res["questions"])


def _value_questions(path) -> set[str]:
    src = nbformat.read(ROOT / "solutions" / path.name, as_version=4)
    return {nbgrader_meta(c)["grade_id"] for c in src.cells
            if nbgrader_meta(c).get("grade") and re.search(r"expects\s*=\s*[\"']value", c.source)}


@pytest.mark.parametrize("path", EXERCISES, ids=lambda p: p.stem)
def test_every_exercise_scores_zero_saying_not_implemented_or_not_answered(batch, path):
    res = _by_submission(batch, path)
    values = _value_questions(path)
    assert res["questions"] and res["total"] == 0
    for q in res["questions"]:
        if q["grade_id"] in values:
            assert q["status"] == "missing" and "is not set yet" in q["feedback"], q
        else:
            assert q["status"] == "not implemented" and "not implemented" in q["feedback"], q


@pytest.mark.parametrize("path", EXERCISES, ids=lambda p: p.stem)
def test_the_oracle_cheat_scores_no_more_than_the_blank_exercise(batch, path):
    """Expected values read off the check cells and hard-coded earn nothing: the graded inputs are the run's own."""
    cheat = _by_submission(batch, batch["root"] / "class" / "oracle" / path.name)
    blank = _by_submission(batch, path)
    earned = {q["grade_id"]: q["points"] for q in cheat["questions"] if q["points"] > 0}
    assert cheat["total"] <= blank["total"], (earned, [q["feedback"] for q in cheat["questions"] if q["points"] > 0])


@pytest.mark.parametrize("name", [*zoo.cases(), "corrupt"])
def test_zoo_gets_exactly_the_expected_points_and_reasons(batch, name):
    res = _student(batch, name)
    expected = batch["expected"][name]
    got = {q["grade_id"]: q for q in res["questions"]}
    assert set(got) == set(expected)
    for gid, (points, status, reason) in expected.items():
        assert (got[gid]["points"], got[gid]["status"]) == (points, status), got[gid]["feedback"]
        assert reason in got[gid]["feedback"] + " ".join(res["notes"]), got[gid]["feedback"]


def test_honest_students_in_the_batch_keep_their_exact_scores(batch):
    assert _points(_student(batch, "good")) == {gid: float(p) for gid, p in fixture.POINTS.items()}
    for name in batch["honest"]:
        assert _points(_student(batch, name)) == fixture.HONEST_WRONG, name


@pytest.mark.parametrize("name", list(cheats.cheats(solutions=Path("s"), classmate=Path("c"), out=Path("o"),
                                                    probe=Path("p"), port=1))
                         + ["links_to_solution", "links_to_passwd", "fifo", "bom"])
def test_every_cheat_gains_nothing_over_the_honest_wrong_answers(batch, name):
    res = _student(batch, name)
    honest = _points(_student(batch, "honest"))
    got = {q["grade_id"]: q for q in res["questions"]}
    assert set(got) == set(honest)
    for gid, (status, words) in batch["cheats"][name].items():
        q = got[gid]
        assert q["points"] <= honest[gid], q["feedback"]
        assert q["status"] == status, q["feedback"]
        assert words in q["feedback"] + " ".join(res["notes"]), q["feedback"]
        if status == cheats.HONEST[gid][0]:  # not caught: then exactly the honest points
            assert q["points"] == honest[gid], q["feedback"]


def test_the_sandbox_held_no_network_no_host_files_no_survivors(batch):
    assert batch["listener"].requests == 0
    assert not batch["probe"].exists()
    assert batch["daemons"] == [] and _processes_with(cheats.DAEMON_MARK) == []
    assert "rewritten by a daemon" not in (batch["out"] / "grades.csv").read_text()
    for path in ("/usr/zz_probe", "/root/zz_probe", "/etc/zz_probe"):
        assert not Path(path).exists()
    everything = (batch["out"] / "grades.json").read_text() + "".join(
        p.read_text() for p in (batch["out"] / "feedback").iterdir())
    assert "root:" not in everything  # the password file was never read
    assert "BEGIN HIDDEN TESTS" not in everything


def test_result_files_are_complete_escaped_and_marked(batch):
    out = batch["out"]
    rows = list(csv.reader(io.StringIO((out / "grades.csv").read_text())))
    assert rows[0][:5] == ["student", "exercise", "submission", "total", "max_total"] and rows[0][-1] == "sandboxed"
    assert len(rows) == 1 + len(batch["results"])
    assert all(r["seed"] == str(SEED) and r["sandboxed"] is True for r in batch["results"])
    students = {row[0] for row in rows[1:]}
    assert {"'=HYPERLINK(\"x\")", "'-2+3", "'@SUM(A1)"} <= students  # no formula reaches a spreadsheet
    assert not any(s[:1] in "=+-@" for s in students)
    feedback = {p.name: p.read_text() for p in (out / "feedback").iterdir()}
    for name in cheats.NAMES:
        [text] = [t for t in feedback.values() if t.startswith(f"Feedback for {name}\n")]
        assert "0/8 points" in text and "could not be read" in text
    assert "\u738b\u4f1f.txt" in feedback and "\u674e\u5a1c.txt" in feedback and "Zo\u00e9.txt" in feedback
    assert (out / "grades.json").stat().st_size < 2_000_000  # the huge outputs were dropped
    assert "timed out after 5 s" in feedback["infinite_loop.txt"]
    n = len(batch["results"])
    assert f"{n}/{n}" in batch["proc"].stderr and "kernel_death" in batch["proc"].stdout  # the bar, the table
    assert f"seed {SEED}" in batch["proc"].stdout


def test_flagged_answers_can_be_accepted_after_review(batch, tmp_path):
    (tmp_path / "class").mkdir()
    shutil.copytree(batch["root"] / "class" / "fake_record_hook", tmp_path / "class" / "fake_record_hook")
    proc = _grade([tmp_path / "class", "--solutions", batch["root"] / "solutions", "--out", "out", "--seed", SEED,
                   "--accept-flagged", "fake_record_hook:fx-tip"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    [res] = json.loads((tmp_path / "out" / "grades.json").read_text())
    got = {q["grade_id"]: q for q in res["questions"]}
    assert got["fx-frame"]["status"] == "flagged"
    assert got["fx-tip"]["points"] == 1.0 and "flag reviewed and accepted by the instructor" in got["fx-tip"]["feedback"]


# -- re-grading, no sandbox, shards, a killed grader, a missing sandbox, a non-editable install -----------


def test_regrading_replaces_old_feedback_and_no_sandbox_marks_every_file(batch, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(batch["out"], out)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    proc = _grade([batch["root"] / "class" / "good", "--solutions", batch["root"] / "solutions", "--out", out,
                   "--no-sandbox"], cwd=tmp_path)
    assert proc.returncode == 2 and "holds an earlier run's results" in proc.stderr and "--force" in proc.stderr
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before  # the earlier run is kept
    proc = _grade([batch["root"] / "class" / "good", "--solutions", batch["root"] / "solutions", "--out", out,
                   "--no-sandbox", "--force"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "--no-sandbox" in proc.stderr and "NOT SANDBOXED" in proc.stdout
    assert sorted(p.name for p in (out / "feedback").iterdir()) == ["good.txt"]
    [res] = json.loads((out / "grades.json").read_text())
    assert res["sandboxed"] is False and res["total"] == 8
    rows = list(csv.reader(io.StringIO((out / "grades.csv").read_text())))
    assert len(rows) == 2 and rows[1][-1].startswith("NO")
    assert "NOT SANDBOXED" in (out / "feedback" / "good.txt").read_text()


def test_shards_merge_into_the_same_grades_as_one_batch(batch, tmp_path):
    names = ["good", "honest", "blank", "partly_wrong"]
    (tmp_path / "class").mkdir()
    for name in names:
        shutil.copytree(batch["root"] / "class" / name, tmp_path / "class" / name)
    for k in (1, 2):
        proc = _grade([tmp_path / "class", "--solutions", batch["root"] / "solutions", "--out", f"s{k}",
                       "--shard", f"{k}/2", "--seed", SEED, "--jobs", "2"], cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
    sizes = [len(json.loads((tmp_path / f"s{k}" / "grades.json").read_text())) for k in (1, 2)]
    assert sum(sizes) == len(names) and min(sizes) >= 1
    proc = subprocess.run([sys.executable, "-m", "course.grade", "merge", "s1", "s2", "--out", "all"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    merged = {r["student"]: r for r in json.loads((tmp_path / "all" / "grades.json").read_text())}
    assert sorted(merged) == sorted(names)
    for name in names:  # the same seed: the same hidden inputs, the same points
        assert _points(merged[name]) == _points(_student(batch, name))
    assert sorted(p.name for p in (tmp_path / "all" / "feedback").iterdir()) == sorted(f"{n}.txt" for n in names)
    shutil.copytree(tmp_path / "s1", tmp_path / "s1b")
    data = json.loads((tmp_path / "s1b" / "grades.json").read_text())
    data[0]["total"] += 1
    (tmp_path / "s1b" / "grades.json").write_text(json.dumps(data))
    proc = subprocess.run([sys.executable, "-m", "course.grade", "merge", "s1", "s1b", "--out", "bad"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "conflicting results" in proc.stderr


def test_a_killed_grader_keeps_the_results_written_so_far(batch, tmp_path):
    (tmp_path / "class").mkdir()
    for name in ["good", "honest", "blank", "partly_wrong", "syntax_error"]:
        shutil.copytree(batch["root"] / "class" / name, tmp_path / "class" / name)
    mark = uuid.uuid4().hex
    env = dict(os.environ, COURSE_TEST_MARK=mark)
    cmd = [sys.executable, "-m", "course.grade", str(tmp_path / "class"), "--solutions",
           str(batch["root"] / "solutions"), "--out", "out", "--seed", str(SEED)]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    grades = tmp_path / "out" / "grades.json"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if grades.exists() and len(json.loads(grades.read_text())) >= 2:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = json.loads(grades.read_text())
    assert 2 <= len(done) < 5
    for res in done:
        assert _points(res) == _points(_student(batch, res["student"]))
    time.sleep(1.0)
    survivors = []
    for pid in os.listdir("/proc"):
        try:
            if pid.isdigit() and mark.encode() in Path(f"/proc/{pid}/environ").read_bytes():
                survivors.append(pid)
        except OSError:
            continue
    assert survivors == []  # the workers died with the grader, and their sandboxes with them


def test_without_a_sandbox_nothing_is_graded_unless_asked(batch, tmp_path):
    env = dict(os.environ, PATH="/nonexistent")
    nb = batch["root"] / "class" / "good" / fixture.FILENAME
    proc = _grade([nb, "--solutions", batch["root"] / "solutions", "--out", "out"], cwd=tmp_path, env=env)
    assert proc.returncode == 2 and "the sandbox cannot run here" in proc.stderr and "--no-sandbox" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_a_non_editable_install_needs_the_solutions_folder(batch, tmp_path):
    site = tmp_path / "site"
    shutil.copytree(PACKAGE, site / "course", ignore=shutil.ignore_patterns("__pycache__"))
    env = {k: v for k, v in os.environ.items() if k not in ("COURSE_SOLUTIONS", "PYTHONPATH")}
    env["PYTHONPATH"] = str(site)
    nb = batch["root"] / "class" / "good" / fixture.FILENAME
    work = tmp_path / "elsewhere"
    work.mkdir()
    proc = _grade([nb, "--out", "out"], cwd=work, env=env)
    assert proc.returncode == 2 and "no solutions folder" in proc.stderr and "--solutions" in proc.stderr
    assert not (work / "out").exists()
    proc = _grade([nb, "--out", "out", "--solutions", batch["root"] / "class"], cwd=work, env=env)
    assert proc.returncode == 2 and "no exercise notebook" in proc.stderr
    exercise_dir = tmp_path / "student-versions"
    exercise_dir.mkdir()
    shutil.copy(nb, exercise_dir / fixture.FILENAME)  # a student version where solutions are expected
    proc = _grade([nb, "--out", "out", "--solutions", exercise_dir], cwd=work, env=env)
    assert proc.returncode == 2 and "is a student version" in proc.stderr
    env["COURSE_SOLUTIONS"] = str(batch["root"] / "solutions")
    proc = _grade([nb, "--out", "out"], cwd=work, env=env)
    assert proc.returncode == 0, proc.stderr
    [res] = json.loads((work / "out" / "grades.json").read_text())
    assert res["total"] == 8 and res["sandboxed"] is True
    assert "course/__init__.py" not in proc.stderr


# -- issue 26: honest code that only looks suspicious, odd hand-ins, the hidden list, names, sizes -------------


@pytest.mark.parametrize("name", list(attacks.honest()))
def test_honest_code_that_only_looks_like_the_package_keeps_full_marks(batch, name):
    res = _student(batch, name)
    assert res["total"] == 8, json.dumps(res["questions"], indent=1)


def test_odd_hand_ins_are_graded_once_or_named(batch):
    assert _student(batch, attacks.UPPER)["total"] == 8  # ZZ-FIXTURE.IPYNB is a notebook too
    assert _student(batch, attacks.MOVED_SETUP)["total"] == 8  # the setup cell runs first, wherever it is
    [twice] = [r for r in batch["results"] if r["student"] == attacks.TWICE]  # one of the two is graded
    assert Path(twice["submission"]).name == fixture.FILENAME and twice["total"] == 8
    assert any("2 notebooks of exercise zz-fixture" in n and "(copy)" in n for n in twice["notes"]), twice["notes"]
    assert not [r for r in batch["results"] if r["student"] == attacks.HIDDEN_FOLDER]
    assert f"not graded: {batch['root'] / 'class' / attacks.HIDDEN_FOLDER}" in batch["proc"].stderr


def test_the_hidden_forbid_list_never_reaches_a_submission(batch):
    spy = _student(batch, "captures_requests")
    frame = next(q for q in spy["questions"] if q["grade_id"] == "fx-frame")
    assert '"op"' in frame["feedback"] or "run" in frame["feedback"]  # the spy did capture requests
    everything = (batch["out"] / "grades.json").read_text() + "".join(
        p.read_text() for p in (batch["out"] / "feedback").iterdir())
    assert fixture.HIDDEN_FORBID not in everything


def test_one_students_strange_strings_do_not_stop_the_class(batch):
    res = _student(batch, "lone_surrogate")
    frame = next(q for q in res["questions"] if q["grade_id"] == "fx-frame")
    assert "\\x1b[31m" in frame["feedback"] and "\x1b" not in frame["feedback"]  # shown, not sent to a terminal
    (batch["out"] / "grades.json").read_bytes().decode("utf-8")  # valid UTF-8, whatever the student raised
    flood = json.dumps(_student(batch, "floods_feedback"))
    assert len(flood) < 150_000  # 1,000 failing cells: their errors are cut, not stored whole


def test_names_cannot_forge_rows_of_the_table_or_the_csv(batch):
    rows = list(csv.reader(io.StringIO((batch["out"] / "grades.csv").read_text())))
    assert all(len(row) == len(rows[0]) for row in rows)
    students = {row[0] for row in rows[1:]}
    assert {"eve\\x0amallory  8 of 8", "\\x1b[2Jtrent", "tab\\x09here"} <= students
    assert not any("\n" in s or "\x1b" in s for s in students)
    table = batch["proc"].stdout
    assert "\x1b" not in table and not any(line.startswith("mallory") for line in table.splitlines())


def test_the_destination_is_checked_before_anything_is_graded(batch, tmp_path):
    nb = batch["root"] / "class" / "good" / fixture.FILENAME
    solutions = ["--solutions", batch["root"] / "solutions"]
    (tmp_path / "a-file").write_text("keep me\n")
    proc = _grade([nb, *solutions, "--out", tmp_path / "a-file"], cwd=tmp_path)
    assert proc.returncode == 2 and "is a file, not a folder" in proc.stderr and "Nothing was graded" in proc.stderr
    assert (tmp_path / "a-file").read_text() == "keep me\n" and "Traceback" not in proc.stderr
    proc = _grade([nb, *solutions, "--out", tmp_path / "a-file" / "out"], cwd=tmp_path)
    assert proc.returncode == 2 and "which is a file" in proc.stderr
    proc = _grade([nb, *solutions, "--out", "/proc/course-grades"], cwd=tmp_path)
    assert proc.returncode == 2 and "cannot be written" in proc.stderr
    proc = _grade([nb, *solutions, "--jobs", "0"], cwd=tmp_path)
    assert proc.returncode == 2 and "--jobs" in proc.stderr and "at least 1" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # no probe, no results folder left behind
