"""The student release (``python -m course.authoring release DIR``): complete, answer-free, and working.

The fast tests build the release into a temporary folder and check what it holds, that the
scan finds no answer in it, and that the scan does find a line planted where it must not
be. The slow ones (minutes; marked ``slow``) install the release in a venv of its own from the
package index (kept between runs while the release's dependencies stay the same, see
:func:`_release_venv`), run its course command as root and as a normal user (``setpriv``, a
temporary HOME), and run its test command. ``COURSE_SKIP_SLOW=1`` skips them, except under
CI (``COURSE_REQUIRE_BROWSER=1``), where they always run.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.request
import xml.etree.ElementTree as ET
from pathlib import Path

import nbformat
import pytest

from course import authoring as authoring_command
from course.exercises import generate as authoring
from course.exercises import release as rel
from course.lab import coursemap

from .frontdoor_support import REPO, click_through, free_port, jupyter_env, required, unavailable

SOLUTIONS = sorted((REPO / "solutions").glob("*.ipynb"))
NOBODY = 65534
TOP_LEVEL = {"course", "notebooks", "exercises", "tests", "conftest.py", "pyproject.toml", "README.md", ".gitignore"}


@pytest.fixture(scope="module")
def release(tmp_path_factory):
    said = []
    built = rel.build_release(tmp_path_factory.mktemp("release") / "ik-course", log=said.append)
    built.said = said
    return built


@pytest.fixture(scope="module")
def secrets():
    return rel.secret_lines(REPO / "solutions")


# -- what the release holds ---------------------------------------------------------------------------

def test_the_release_holds_the_course_and_nothing_of_the_instructors(release):
    root = release.path
    assert {p.name for p in root.iterdir()} == TOP_LEVEL
    assert sorted(p.name for p in (root / "notebooks").glob("*.ipynb")) == sorted(
        p.name for p in (REPO / "notebooks").glob("*.ipynb"))
    assert sorted(p.name for p in (root / "exercises").glob("*.ipynb")) == [p.name for p in SOLUTIONS]
    for path in root.rglob("*"):
        parts = set(path.relative_to(root).parts)
        assert not parts & {"solutions", "grading_zoo", "browser", "frontdoor", "tools", "benchmarks", ".ci"}, path
        assert path.name not in ("INSTRUCTORS.md", "Makefile"), path


def test_the_exercises_are_the_student_versions_of_the_solutions(release):
    for src in SOLUTIONS:
        expected = authoring.render(authoring.make_exercise(nbformat.read(src, as_version=4)))
        assert (release.path / "exercises" / src.name).read_text(encoding="utf-8") == expected, src.name
    for nb_path in [*(release.path / "exercises").glob("*.ipynb"), *(release.path / "notebooks").glob("*.ipynb")]:
        text = nb_path.read_text(encoding="utf-8")
        for marker in rel.MARKERS:
            assert marker not in text, f"{nb_path.name} still has {marker!r}"


def test_the_map_of_the_release_links_every_chapter_and_exercise(release):
    linked = set(coursemap.notebook_links(release.path / coursemap.INDEX))
    everything = coursemap.chapters(release.path) + coursemap.exercises(release.path)
    assert everything and set(everything) <= linked
    assert all(p.is_file() for p in linked)


def test_the_student_tests_leave_out_what_needs_the_answers(release):
    shipped = {p.name for p in (release.path / "tests").glob("test_*.py")}
    assert shipped, "no test module shipped"
    assert {"test_authoring.py", "test_exercises.py", "test_grader.py"} <= set(release.left_out)
    for name in shipped:  # the helper modules a shipped test imports are shipped with it
        for helper in rel._RELATIVE_IMPORT.findall((release.path / "tests" / name).read_text()):
            assert (release.path / "tests" / f"{helper}.py").exists(), f"{name} needs tests/{helper}.py"
    assert not shipped & set(release.left_out)
    for name in shipped:
        assert not rel._READS_SOLUTIONS.search((release.path / "tests" / name).read_text()), name
    for name, reason in release.left_out.items():
        assert any(name in line and reason in line for line in release.said), f"{name} left out silently"


def test_the_student_readme_gives_the_two_commands_and_the_chapters(release):
    readme = (release.path / "README.md").read_text(encoding="utf-8")
    course_readme = (REPO / "README.md").read_text(encoding="utf-8")
    for command in (rel.COURSE_COMMAND, rel.TEST_COMMAND):
        assert f"```bash\n{command}\n```" in readme
        assert f"```bash\n{command}\n```" in course_readme, f"README.md no longer says {command!r}"
    assert readme.index(rel.COURSE_COMMAND) < readme.index(rel.TEST_COMMAND)
    rows = [line for line in course_readme.split("\n## Chapters", 1)[1].splitlines() if line.startswith("| [")]
    assert rows and all(row in readme for row in rows)
    assert "solutions/" not in readme and "INSTRUCTORS" not in readme


def test_the_student_pyproject_tests_only_what_students_have(release):
    tomllib = pytest.importorskip("tomllib")
    mine = tomllib.loads((release.path / "pyproject.toml").read_text(encoding="utf-8"))
    course = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    assert mine["tool"]["pytest"]["ini_options"]["testpaths"] == rel.STUDENT_TESTPATHS
    assert all((release.path / p).is_dir() for p in rel.STUDENT_TESTPATHS)
    assert mine["project"] == course["project"]


# -- no answer anywhere, and the scan that says so can fail --------------------------------------------

def test_every_solution_notebook_has_secret_lines(secrets):
    sources = {where.split(" cell ")[0] for where in secrets.values()}
    assert sources == {f"solutions/{p.name}" for p in SOLUTIONS}
    assert not any(rel.is_trivial(s) for s in secrets)


def test_hidden_tests_and_markdown_answers_are_secret_too(secrets):
    kinds = {"hidden": False, "markdown": False}
    for src in SOLUTIONS:
        for cell in nbformat.read(src, as_version=4).cells:
            meta = authoring.nbgrader_meta(cell)
            inside = authoring.strip_hidden_tests(cell.source) != cell.source
            if inside or (cell.cell_type == "markdown" and meta.get("solution")):
                for line in cell.source.splitlines():
                    if " ".join(line.split()) in secrets:
                        kinds["hidden" if inside else "markdown"] = True
    assert kinds["hidden"], "no hidden-test line is scanned for"
    assert kinds["markdown"] or not any(
        c.cell_type == "markdown" and authoring.nbgrader_meta(c).get("solution")
        for src in SOLUTIONS for c in nbformat.read(src, as_version=4).cells)


def test_no_answer_line_anywhere_in_the_release(release, secrets):
    assert len(secrets) >= 50
    assert rel.find_leaks(release.path, secrets) == []


def test_trivial_lines_are_those_that_carry_no_answer():
    for line in ("", "    ", "# a comment", "### BEGIN SOLUTION", "return T", "else:", "break", "best = None",
                 "for _ in range(200):", "rng = np.random.default_rng(12)", "J = np.asarray(J, dtype=float)"):
        assert rel.is_trivial(line), line
    for line in ("keep = s > max(rcond * (s[0] if s.size else 0.0), 0.0)", "return T[:2, 2]",
                 "Because the Jacobian loses rank at the singular pose.", "J = np.asarray(K, dtype=float)"):
        assert not rel.is_trivial(line), line


def _source_copy(tmp_path: Path) -> Path:
    src = tmp_path / "src"
    for folder in ("course", "notebooks", "solutions", "tests"):
        shutil.copytree(REPO / folder, src / folder, ignore=rel.IGNORE)
    for name in ("README.md", "pyproject.toml", "conftest.py"):
        shutil.copy2(REPO / name, src / name)
    return src


def _a_secret(secrets, kind: str) -> str:
    """A secret line from a hidden-test region ("hidden") or from a solution region ("solution")."""
    for src in SOLUTIONS:
        for cell in nbformat.read(src, as_version=4).cells:
            if kind == "hidden":
                lines = [ln for ln in cell.source.splitlines() if ln not in authoring.strip_hidden_tests(cell.source)]
            else:
                lines = "\n".join(authoring.solution_regions(cell.source)).splitlines()
            for line in lines:
                if " ".join(line.split()) in secrets and len(line.strip()) > 25:
                    return line.strip()
    raise AssertionError(f"no {kind} line to plant")


@pytest.mark.parametrize("kind", ["solution", "hidden"])
def test_a_planted_answer_line_stops_the_build_and_writes_nothing(tmp_path, secrets, kind):
    line = _a_secret(secrets, kind)
    src = _source_copy(tmp_path)
    (src / "course" / "_planted.py").write_text(f"def helper(q):\n    {line}\n")
    dest = tmp_path / "out" / "release"
    with pytest.raises(rel.ReleaseError, match=r"course/_planted\.py line 2") as err:
        rel.build_release(dest, src, log=lambda *_: None)
    assert line in str(err.value)
    assert not dest.exists() and list((tmp_path / "out").iterdir()) == []  # nothing left behind


def test_a_planted_line_in_a_notebook_output_or_the_readme_is_found(tmp_path, secrets):
    line = _a_secret(secrets, "solution")
    folder = tmp_path / "scan"
    folder.mkdir()
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(
        "print(1)", outputs=[nbformat.v4.new_output("stream", name="stdout", text=f'x = "{line}"\n')])])
    nbformat.write(nb, folder / "nb.ipynb")  # the line's quotes are escaped in the file's JSON
    (folder / "README.md").write_text(f"intro\n\n```python\n{line}\n```\n")
    found = {(leak.file, leak.where) for leak in rel.find_leaks(folder, {" ".join(line.split()): "planted"})}
    assert ("nb.ipynb", "cell 0") in found and ("README.md", "line 4") in found


def test_a_test_module_repeating_a_hidden_line_is_left_out_and_said(tmp_path, secrets):
    line = _a_secret(secrets, "hidden")
    src = _source_copy(tmp_path)
    (src / "tests" / "test_planted.py").write_text(f"def test_x():\n    pass\n    # {line}\n")
    said = []
    built = rel.build_release(tmp_path / "release", src, log=said.append)
    assert "test_planted.py" in built.left_out and "line 3 repeats" in built.left_out["test_planted.py"]
    assert not (built.path / "tests" / "test_planted.py").exists()
    assert any("left out tests/test_planted.py" in s for s in said)


# -- where it may be written ------------------------------------------------------------------------

def test_a_folder_that_is_not_empty_is_refused_and_kept(tmp_path):
    dest = tmp_path / "mine"
    dest.mkdir()
    (dest / "notes.txt").write_text("keep me")
    with pytest.raises(rel.ReleaseError, match="dest: .* not an empty folder"):
        rel.build_release(dest, log=lambda *_: None)
    assert [p.name for p in dest.iterdir()] == ["notes.txt"] and (dest / "notes.txt").read_text() == "keep me"


@pytest.mark.parametrize("inside", ["", "notebooks/release", "release"])
def test_a_folder_inside_the_course_sources_is_refused(inside):
    with pytest.raises(rel.ReleaseError, match="inside the course sources"):
        rel.build_release(REPO / inside, log=lambda *_: None)


def test_the_authoring_command_dispatches_release(tmp_path, capsys):
    assert authoring_command.main(["release", str(tmp_path / "full")]) == 0
    assert (tmp_path / "full" / "README.md").is_file()
    assert authoring_command.main(["release", str(tmp_path / "full")]) == 1  # now not empty: refused, and said
    assert "not an empty folder" in capsys.readouterr().err


# -- slow: install the release in a fresh venv and run its two commands -----------------------------------

def _slow_allowed():
    if os.environ.get("COURSE_SKIP_SLOW", "") not in ("", "0") and not required():
        pytest.skip("COURSE_SKIP_SLOW=1: skipping the install of the student release in a fresh venv (minutes)")


def _as_nobody() -> list[str] | None:
    """The command prefix that runs a program as a normal user (uid 65534), or None where this cannot be done."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return []  # already a normal user
    setpriv = shutil.which("setpriv")
    return [setpriv, f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"] if setpriv else None


def _python_for_everyone() -> str | None:
    """An interpreter that a normal user can run too, to build the venv both runs share (or None)."""
    prefix = _as_nobody()
    if prefix == []:
        return sys.executable
    for candidate in (sys.executable, "/usr/bin/python3"):
        if prefix is None or not os.access(candidate, os.X_OK):
            continue
        # as the course command does: start, then exec the same interpreter again (a second exec is what fails
        # for an interpreter under a folder the user cannot enter, such as /root)
        check = ("import os, sys, venv, ensurepip; assert sys.version_info >= (3, 10); "
                 "os.execv(sys.executable, [sys.executable, '-c', 'import encodings'])")
        probe = subprocess.run([*prefix, candidate, "-c", check], capture_output=True, cwd="/",
                               env={"PATH": os.environ.get("PATH", ""), "HOME": "/"})
        if probe.returncode == 0:
            return candidate
    return None


def _open_tree(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    path.chmod(0o755)
    return path


#: Where the release's venv is kept between runs (the dependencies take a minute or more to install). One venv per
#: set of the release's dependencies and interpreter; ``COURSE_FRESH_VENV=1`` builds a new one anyway.
VENV_CACHE = Path(os.environ.get("COURSE_RELEASE_VENV_CACHE", "/var/tmp/ik-course-release-venvs"))


def _venv_key(course: Path, python: str) -> str:
    """The release's dependencies (its ``[project]`` table) and the interpreter, hashed."""
    text = (course / "pyproject.toml").read_text(encoding="utf-8")
    project = text[text.index("[project]"):text.index("\n[tool.")]
    version = subprocess.run([python, "-c", "import sys; print(sys.version)"], capture_output=True, text=True,
                             check=True).stdout
    return hashlib.sha256("\0".join((project, os.path.realpath(python), version)).encode()).hexdigest()[:16]


def _release_venv(course: Path, python: str) -> tuple[Path, bool]:
    """A venv for the release: the kept one when its dependencies are the same, else a new one (``True``)."""
    folder = VENV_CACHE / _venv_key(course, python)
    if (folder / "complete").is_file() and os.environ.get("COURSE_FRESH_VENV", "") in ("", "0"):
        return folder / "venv", False
    for old in VENV_CACHE.glob("*") if VENV_CACHE.is_dir() else ():
        shutil.rmtree(old, ignore_errors=True)  # another set of dependencies: no longer needed
    folder.mkdir(parents=True)
    for d in (VENV_CACHE, folder):
        d.chmod(0o755)  # the normal user runs the same venv
    subprocess.run([python, "-m", "venv", str(folder / "venv")], check=True, capture_output=True, timeout=300)
    return folder / "venv", True


@pytest.fixture(scope="module")
def installed(release):
    """The release copied to a world-readable folder and installed with its test extra in a venv of its own.

    The venv's dependencies come from the package index the first time; later runs with the same dependencies keep
    the venv and install the release into it again (``pip install -e .[test]``, which checks every requirement)."""
    _slow_allowed()
    base = Path(tempfile.mkdtemp(prefix="course-release-"))
    try:
        base.chmod(0o755)
        course = base / "ik-course"
        shutil.copytree(release.path, course)
        shared = _python_for_everyone()  # one venv for root and the normal user, where a Python allows it
        python = shared or sys.executable
        venv, fresh = _release_venv(course, python)
        vpy = str(venv / "bin" / "python")
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
        proc = subprocess.run([vpy, "-m", "pip", "install", "--quiet", "-e", f"{course}[test]"], cwd=course, env=env,
                              capture_output=True, text=True, timeout=1800)
        if proc.returncode != 0:
            shutil.rmtree(venv.parent, ignore_errors=True)
        assert proc.returncode == 0, f"pip install of the release failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
        (venv.parent / "complete").write_text("the release's dependencies are installed\n")
        yield {"base": base, "course": course, "python": vpy, "shared": shared is not None, "fresh_venv": fresh}
    finally:
        shutil.rmtree(base, ignore_errors=True)


def _start_course_command(vpy: str, course: Path, env: dict, log: Path, prefix: list[str]):
    """Run the release's course command in ``course``, as its README says (plus options to test it here)."""
    port, token = free_port(), os.urandom(16).hex()
    cmd = [*prefix, vpy, "-m", "course.lab", "--no-browser", "--ip", "127.0.0.1", "--port", str(port),
           f"--IdentityProvider.token={token}", "--ServerApp.port_retries=0"]
    with open(log, "wb") as out:
        proc = subprocess.Popen(cmd, cwd=course, env=env, stdout=out, stderr=subprocess.STDOUT)
    from course.lab.launch import LabServer

    server = LabServer(proc, f"http://127.0.0.1:{port}", token, course, log)
    try:
        server.wait_ready(120)
    except RuntimeError as exc:
        server.stop()
        pytest.fail(str(exc), pytrace=False)
    return server


def _get(url: str):
    class NoRedirect(urllib.request.HTTPRedirectHandler):
        def redirect_request(self, *args, **kwargs):
            return None

    try:
        with urllib.request.build_opener(NoRedirect).open(url, timeout=30) as r:
            return r.status, dict(r.headers), r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, dict(exc.headers), exc.read()


def _check_serves_the_course(server, course: Path):
    status, headers, _ = _get(f"{server.url}/?token={server.token}")
    assert status == 302 and headers["Location"].split("?")[0].endswith("/lab/tree/notebooks/index.ipynb")
    status, _, body = _get(f"{server.url}/lab/tree/notebooks/index.ipynb?token={server.token}")
    assert status == 200 and b"JupyterLab" in body
    for nb_path in [course / coursemap.INDEX, *coursemap.chapters(course), *coursemap.exercises(course)]:
        rel_path = nb_path.relative_to(course).as_posix()
        status, _, body = _get(f"{server.url}/api/contents/{rel_path}?token={server.token}")
        assert status == 200, f"{rel_path}: {status}"
        assert json.loads(body)["writable"], f"{rel_path} opens read-only"


@pytest.mark.slow
def test_the_release_course_command_serves_the_map_as_root_or_this_user(installed, tmp_path):
    server = _start_course_command(installed["python"], installed["course"], jupyter_env(tmp_path),
                                   tmp_path / "course-command.log", [])
    try:
        _check_serves_the_course(server, installed["course"])
    finally:
        server.stop()  # SIGTERM to the PID started: `python -m course.lab` became JupyterLab
    log = server.log.read_text(errors="replace")
    assert server.proc.returncode == 0, log[-2000:]
    is_root = hasattr(os, "geteuid") and os.geteuid() == 0
    assert ("Running as root: passing --allow-root" in log) == is_root
    assert "Running as root is not recommended" not in log


@pytest.fixture(scope="module")
def student_lab(installed, tmp_path_factory):
    """The release's course command run by a normal user on a copy of the course that user owns."""
    prefix = _as_nobody()
    if prefix is None or not installed["shared"]:
        why = ("no setpriv to switch to a normal user" if prefix is None
               else "no Python that a normal user can run (the venv's interpreter lives under /root)")
        unavailable(f"cannot run the course command as a normal user here: {why}")
    tmp = _open_tree(installed["base"] / "student")
    course, home = tmp / "ik-course", tmp / "home"
    shutil.copytree(installed["course"], course, ignore=rel.IGNORE)
    home.mkdir()
    env = jupyter_env(tmp / "jupyter", home=home)  # make the folders, then give all of it to the user
    if prefix:
        for path in [tmp, *tmp.rglob("*")]:
            os.chown(path, NOBODY, NOBODY, follow_symlinks=False)
    server = _start_course_command(installed["python"], course, env, tmp / "course-command.log", prefix)
    try:
        yield server
    finally:
        server.stop()


@pytest.mark.slow
def test_the_release_course_command_serves_the_map_as_a_normal_user(student_lab):
    assert os.stat(student_lab.root).st_uid == (NOBODY if os.geteuid() == 0 else os.geteuid())
    _check_serves_the_course(student_lab, student_lab.root)
    log = student_lab.log.read_text(errors="replace")
    assert "--allow-root" not in log and "Running as root" not in log


@pytest.mark.slow
@pytest.mark.browser
def test_a_normal_user_clicks_from_the_map_to_an_exercise(student_lab, browser, request):
    opened = browser.run(request.node.name, click_through, student_lab, student_lab.root)
    assert opened[0] == "notebooks/index.ipynb" and any(p.startswith("exercises/") for p in opened)


@pytest.mark.slow
def test_the_release_test_command_passes(installed, tmp_path):
    env = jupyter_env(tmp_path)  # no PYTHONPATH: the release's own package, from the venv
    env.setdefault("COURSE_FAST", "1")
    junit = tmp_path / "junit.xml"
    proc = subprocess.run([installed["python"], "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--junitxml={junit}"],
                          cwd=installed["course"], env=env, capture_output=True, text=True, timeout=3000)
    tail = (proc.stdout + proc.stderr)[-4000:]
    assert proc.returncode == 0, f"the release's test command failed:\n{tail}"
    classes = {c.get("classname", "") for c in ET.parse(junit).getroot().iter("testcase")}
    course = installed["course"]
    expected = ({f"tests.{p.stem}" for p in (course / "tests").glob("test_*.py")}
                | {f"notebooks.{p.name}" for p in (course / "notebooks").glob("*.ipynb")}
                | {f"exercises.{p.name}" for p in (course / "exercises").glob("*.ipynb")})
    assert expected <= classes, f"not run: {sorted(expected - classes)}"
    assert re.search(r"\d+ passed", tail) and " failed" not in tail, tail
