"""Issue 27, "Nothing lost": the commands that write (the exercise generator, the release, the HTML build)
never destroy a file they did not write.

Each test runs the command as a user would (``python -m course.authoring ...``, ``python tools/build_html.py
...``) in a copy of the repository, with the copy's own package, and compares a hash of every file of the
copy before and after: a refused command changes nothing (and says why in one ``error:`` line, exit status
non-zero, no traceback); a command that succeeds changes only the files it is meant to write.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
IGNORE = shutil.ignore_patterns(".git", "_build", ".venv", "__pycache__", "*.egg-info", ".pytest_cache",
                                ".ipynb_checkpoints", ".hypothesis")
EXERCISE_NAMES = sorted(p.name for p in (ROOT / "solutions").glob("*.ipynb"))


@pytest.fixture
def repo(tmp_path):
    """A copy of the repository, to run the commands in."""
    copy = tmp_path / "course-copy"
    shutil.copytree(ROOT, copy, ignore=IGNORE)
    return copy


def run(repo: Path, *args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    """Run ``python ARGS`` in the copy, with the copy's package first on the path."""
    env = dict(os.environ, PYTHONPATH=str(repo), PYTHONDONTWRITEBYTECODE="1", MPLBACKEND="Agg")
    return subprocess.run([sys.executable, *args], cwd=repo, env=env, capture_output=True, text=True,
                          timeout=timeout)


def authoring(repo: Path, *args: str) -> subprocess.CompletedProcess:
    return run(repo, "-m", "course.authoring", *args)


def hashes(folder: Path) -> dict[str, str]:
    """Relative path -> sha256 of every file under ``folder``."""
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def differences(before: dict, after: dict) -> set[str]:
    """The files added, removed or changed."""
    return {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)}


def assert_refused(proc: subprocess.CompletedProcess, *words: str) -> None:
    """Refused the way a user should see it: exit status non-zero, one line ``error: ...`` naming ``words``."""
    assert proc.returncode != 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error: ")]
    assert errors, proc.stderr
    for word in words:
        assert word in errors[0], errors[0]


def marked_exercise(repo: Path, name: str, source: str) -> str:
    """The text of a generated exercise (of solution ``name``) whose mark names ``source``."""
    from course.exercises.generate import make_exercise, render

    return render(make_exercise(nbformat.read(repo / "solutions" / name, as_version=4), source))


def users_notebook(text: str = "my own notes") -> str:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(text)])
    return nbformat.writes(nb)


def test_the_commands_run_the_copys_own_package(repo):
    proc = run(repo, "-c", "import course.exercises.generate as a, course.exercises.release as r; print(a.ROOT); print(r.ROOT)")
    assert proc.stdout.split() == [str(repo), str(repo)], proc.stderr


# -- the generator: refused, nothing changed ----------------------------------------------------------------

@pytest.mark.parametrize("kind", ["missing", "empty"])
def test_a_missing_or_empty_solutions_folder_deletes_no_exercise(repo, kind):
    if kind == "empty":
        (repo / "nothing").mkdir()
    before = hashes(repo)
    proc = authoring(repo, "--solutions", "nothing")
    assert_refused(proc, "--solutions", "nothing")
    assert differences(before, hashes(repo)) == set()
    assert "written" not in proc.stdout


@pytest.mark.parametrize("args", [["--exercises", "solutions"], ["--solutions", "solutions", "--exercises", "solutions"],
                                  ["--exercises", "solutions/sub"], ["--solutions", "mine", "--exercises", "mine"]])
def test_the_solutions_folder_is_never_written(repo, args):
    shutil.copytree(repo / "solutions", repo / "mine")
    before = hashes(repo)
    assert_refused(authoring(repo, *args), "solutions folder")
    assert differences(before, hashes(repo)) == set()


def test_a_folder_holding_a_solution_notebook_is_never_written(repo):
    (repo / "mixed").mkdir()
    shutil.copy(repo / "solutions" / "05-iterative-solver.ipynb", repo / "mixed" / "my-draft.ipynb")
    before = hashes(repo)
    assert_refused(authoring(repo, "--exercises", "mixed"), "my-draft.ipynb", "solution")
    assert differences(before, hashes(repo)) == set()


@pytest.mark.parametrize("folder", ["notebooks", "notebooks/extra"])
def test_the_chapters_are_never_written(repo, folder):
    before = hashes(repo)
    assert_refused(authoring(repo, "--exercises", folder), "chapters")
    assert differences(before, hashes(repo)) == set()
    assert (repo / "notebooks" / "00-introduction.ipynb").is_file() and (repo / "notebooks" / "index.ipynb").is_file()


def test_someone_elses_notebook_where_an_exercise_would_go_is_refused_and_nothing_written(repo):
    (repo / "mine").mkdir()
    (repo / "mine" / "05-iterative-solver.ipynb").write_text(users_notebook("my answers"))
    before = hashes(repo)
    assert_refused(authoring(repo, "--exercises", "mine"), "05-iterative-solver.ipynb", "not written by the generator")
    assert differences(before, hashes(repo)) == set()
    assert [p.name for p in (repo / "mine").iterdir()] == ["05-iterative-solver.ipynb"]


def test_an_edited_exercise_without_the_mark_is_refused(repo):
    """An exercise from before the mark is the generator's only if it is exactly what it would write."""
    path = repo / "exercises" / "06-pseudo-inverse-svd.ipynb"
    nb = json.loads(path.read_text())
    del nb["metadata"]["course"]["generated_from"]
    nb["cells"][0]["source"] = "# my edit\n"
    path.write_text(json.dumps(nb))
    before = hashes(repo)
    assert_refused(authoring(repo), "06-pseudo-inverse-svd.ipynb")
    assert differences(before, hashes(repo)) == set()


@pytest.mark.parametrize("target", ["README.md", "README.md/x", "/proc/course-x"])
def test_an_exercises_path_that_is_or_lies_under_a_file_or_cannot_be_written_is_a_clear_error(repo, target):
    before = hashes(repo)
    assert_refused(authoring(repo, "--exercises", target), "--exercises")
    assert differences(before, hashes(repo)) == set()


# -- the generator: what it may change ----------------------------------------------------------------------

def test_in_another_folder_it_writes_the_exercises_and_leaves_the_users_notebooks_alone(repo):
    (repo / "mine").mkdir()
    (repo / "mine" / "notes.ipynb").write_text(users_notebook())
    (repo / "mine" / "broken.ipynb").write_text("{ not a notebook")
    # a renamed copy of an exercise carries the mark, but the mark names another file: someone's work
    shutil.copy(repo / "exercises" / "05-iterative-solver.ipynb", repo / "mine" / "05-my-attempt.ipynb")
    before = hashes(repo)
    proc = authoring(repo, "--exercises", "mine")
    assert proc.returncode == 0, proc.stderr
    assert differences(before, hashes(repo)) == {f"mine/{name}" for name in EXERCISE_NAMES}  # only added
    for name in ("notes.ipynb", "broken.ipynb", "05-my-attempt.ipynb"):
        assert f"left alone: mine/{name} (not written by the generator)" in proc.stdout
    for name in EXERCISE_NAMES:
        assert (repo / "mine" / name).read_bytes() == (repo / "exercises" / name).read_bytes()


def test_editing_one_solution_changes_only_its_exercise(repo):
    path = repo / "solutions" / "03-why-ik-is-hard.ipynb"
    nb = nbformat.read(path, as_version=4)
    nb.cells[0].source += "\n\nA sentence added by the instructor."
    nbformat.write(nb, path)
    before = hashes(repo)
    proc = authoring(repo)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [f"written: {repo / 'exercises' / '03-why-ik-is-hard.ipynb'}"]
    assert differences(before, hashes(repo)) == {"exercises/03-why-ik-is-hard.ipynb"}
    assert "A sentence added by the instructor." in (repo / "exercises" / "03-why-ik-is-hard.ipynb").read_text()
    assert authoring(repo, "--check").returncode == 0
    assert not [p for p in repo.iterdir() if p.name.startswith(".exercises")]  # the folder it built in is gone


def test_a_stale_generated_exercise_is_removed_and_the_users_notebooks_stay(repo):
    exercises = repo / "exercises"
    (exercises / "99-retired.ipynb").write_text(marked_exercise(repo, "02-analytic-solutions.ipynb",
                                                                "solutions/99-retired.ipynb"))
    (exercises / "my-notes.ipynb").write_text(users_notebook())
    shutil.copy(exercises / "05-iterative-solver.ipynb", exercises / "05-my-attempt.ipynb")
    before = hashes(repo)
    proc = authoring(repo, "--check")
    assert proc.returncode == 1 and "99-retired.ipynb (removed" in proc.stdout
    assert differences(before, hashes(repo)) == set()
    proc = authoring(repo)
    assert proc.returncode == 0, proc.stderr
    assert differences(before, hashes(repo)) == {"exercises/99-retired.ipynb"}
    assert not (exercises / "99-retired.ipynb").exists()
    assert f"left alone: {exercises / 'my-notes.ipynb'}" in proc.stdout
    assert f"left alone: {exercises / '05-my-attempt.ipynb'}" in proc.stdout


def test_exercises_written_before_the_mark_are_recognised_and_marked(repo):
    path = repo / "exercises" / "05-iterative-solver.ipynb"
    marked = path.read_text()
    nb = nbformat.reads(marked, as_version=4)
    del nb.metadata["course"]["generated_from"]
    path.write_text(nbformat.writes(nb) + "\n")  # what the generator wrote before the mark
    before = hashes(repo)
    proc = authoring(repo)
    assert proc.returncode == 0, proc.stderr
    assert differences(before, hashes(repo)) == {"exercises/05-iterative-solver.ipynb"}
    assert path.read_text() == marked


def test_into_a_new_folder_the_exercises_appear_whole(repo):
    proc = authoring(repo, "--exercises", "_build/new/exercises")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in (repo / "_build" / "new").iterdir()) == ["exercises"]
    assert sorted(p.name for p in (repo / "_build" / "new" / "exercises").iterdir()) == EXERCISE_NAMES


# -- the release ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("where", ["a file", "under a file", "/proc", "non-empty", "solutions"])
def test_the_release_refuses_a_destination_it_cannot_or_may_not_write_at_once(repo, tmp_path, where):
    (tmp_path / "afile").write_text("kept\n")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("kept\n")
    dest = {"a file": tmp_path / "afile", "under a file": tmp_path / "afile" / "release", "/proc": "/proc/release",
            "non-empty": tmp_path / "full", "solutions": "solutions"}[where]
    before, around = hashes(repo), hashes(tmp_path)
    start = time.perf_counter()
    assert_refused(authoring(repo, "release", str(dest)), "dest")
    assert time.perf_counter() - start < 60  # said before the scans
    assert differences(before, hashes(repo)) == set() and differences(around, hashes(tmp_path)) == set()


# -- the HTML build --------------------------------------------------------------------------------------------

@pytest.fixture
def tiny(tmp_path):
    """A one-cell chapter that leaves a trace (:func:`ran`) when it runs: the refusals must come before it does."""
    trace = tmp_path / "it-ran"
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Tiny"),
                                         nbformat.v4.new_code_cell(f"open({str(trace)!r}, 'w').write('ran')")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    path = tmp_path / "99-tiny.ipynb"
    nbformat.write(nb, path)
    return path


def ran(tiny: Path) -> bool:
    return (tiny.parent / "it-ran").exists()


def build_html(repo: Path, out, tiny: Path) -> subprocess.CompletedProcess:
    return run(repo, "tools/build_html.py", "--out", str(out), "--jobs", "1", "--no-exercises", str(tiny))


@pytest.mark.parametrize("out", [".", "exercises", "notebooks", "course", "tests/html", "..", "README.md",
                                 "README.md/x", "/proc/course-html"])
def test_the_html_build_refuses_the_sources_and_unwritable_folders_before_running_anything(repo, tiny, out):
    before = hashes(repo)
    start = time.perf_counter()
    assert_refused(build_html(repo, out, tiny), "--out")
    assert time.perf_counter() - start < 60
    assert not ran(tiny), "a notebook ran before the refusal"
    assert differences(before, hashes(repo)) == set()


def test_the_html_build_refuses_a_folder_it_did_not_write(repo, tiny, tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "index.html").write_text("my own site\n")
    before = hashes(tmp_path)
    assert_refused(build_html(repo, site, tiny), "--out", "not written by tools/build_html.py")
    assert not ran(tiny)
    (site / ".course-html").write_text("# written by tools/build_html.py\nold.html\n")  # a build, and a file added
    before = hashes(tmp_path)
    assert_refused(build_html(repo, site, tiny), "--out", "index.html")
    assert not ran(tiny)
    assert differences(before, hashes(tmp_path)) == set()


def test_the_html_build_replaces_its_own_previous_build_whole(repo, tiny, tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "old.html").write_text("a page of the previous build\n")
    (site / ".course-html").write_text("# written by tools/build_html.py\nold.html\n")
    before = hashes(repo)
    proc = build_html(repo, site, tiny)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert ran(tiny)
    assert not (site / "old.html").exists() and (site / "99-tiny.html").is_file()
    listed = set((site / ".course-html").read_text().splitlines())
    assert {"99-tiny.html", "index.html", "mathjax/MathJax.js"} <= listed
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".site")]  # the folders it built in are gone
    assert differences(before, hashes(repo)) == set()
