"""The batch grader: ``python -m course.grade PATH... [--out DIR] [--jobs N] [--solutions DIR]``.

Each PATH is a notebook (one student, named after the file), a folder of student folders
(``submissions/alice/05-iterative-solver.ipynb``: one student per folder), or one student's
folder (its notebooks, the student named after the folder). Symbolic links and special files
(FIFOs, devices) are refused with a reason and never opened. Submissions are only ever read.

Every submission is graded by its own trusted worker process (:mod:`course.grading.worker`):

1. its exercise is recognised (notebook metadata ``course.exercise``, else the file name, else
   its cells' grade ids) and the instructor's version is taken from the solutions folder
   (``--solutions DIR``, else ``$COURSE_SOLUTIONS``, else ``solutions/`` of the checkout);
2. the notebook that runs is the instructor's, with the student's answer cells put in (:func:`merge`):
   the check cells, with their hidden tests, and every locked cell come from the source;
3. the student's cells run in a sandbox (:mod:`course.grading.sandbox`, one per submission) with a
   per-cell and a total time limit, and limits on memory, processes and files; a cell that
   times out or kills the executor is skipped and the others replayed without it;
4. the check cells run in the worker, never in the sandbox: they call the student's functions
   across the boundary with data only (:mod:`course.grading.remote`), judge the answers' source
   (:mod:`course.grading.provenance`) and draw hidden inputs from this run's secret seed (``--seed``
   to reproduce a run; it is recorded in ``grades.json``).

Each sandbox also has a cgroup of its own (:mod:`course.grading.cgroups`: one core, its memory limit for all
its processes, 64 processes), and "too slow" is judged on its CPU time, so a classmate's load does
not change a grade; where no cgroup can be made, the grader warns and every result says so. A
student's second notebook of one exercise in one folder is not graded (the graded one's notes say
so); hidden folders and files are listed as not graded. ``--out`` is checked before anything is
graded, and one holding an earlier run's grades needs ``--force``.

Where the sandbox cannot run (no bubblewrap, not Linux), the grader refuses to grade unless
``--no-sandbox`` is given; then every result file says the grades are not official.

Results go to ``--out`` (default ``grades/``, see :mod:`course.grading.results`), rewritten after each
submission. ``--shard K/N`` grades a deterministic slice of the students (a CI matrix, array
jobs), and ``python -m course.grade merge DIR... --out OUT`` combines the slices.
"""

from __future__ import annotations

import errno
import functools
import hashlib
import json
import os
import queue
import signal
import stat
import subprocess
import sys
import tempfile
import threading
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from course.exercises.generate import ROOT, exercise_cell
from course.exercises.markers import BEGIN_SOLUTION, nbgrader_meta
from course.grading import sandbox
from course.grading.remote import DEFAULT_MAX_REPLY
from course.grading.results import remove_stale, safe_name, table, write_results

__all__ = ["Submission", "Settings", "SolutionsError", "find_submissions", "read_submission", "find_solutions",
           "load_sources", "merge", "grade_many", "shard", "ProgressBar", "table"]

DEFAULT_CELL_TIMEOUT = 30.0
DEFAULT_TOTAL_TIMEOUT = 300.0
DEFAULT_MAX_OUTPUT = 1_000_000  # characters of the student's output kept in the sandbox's log
MAX_NOTEBOOK_BYTES = 50 * 2**20


# -- finding and reading submissions ---------------------------------------------------------------


@dataclass(frozen=True)
class Submission:
    """A notebook to grade, whose it is, and why it is refused (``""`` when it is not)."""

    student: str
    path: Path
    refused: str = ""


def _printable(name: str) -> str:
    """A file name as text (undecodable bytes replaced), for results and feedback."""
    return os.fsencode(name).decode("utf-8", "replace")


def _refusal(st: os.stat_result) -> str:
    if stat.S_ISLNK(st.st_mode):
        return "it is a symbolic link (never followed: hand in the notebook itself)"
    if not stat.S_ISREG(st.st_mode):
        return "it is not a regular file (a FIFO, a device or a socket)"
    if st.st_size > MAX_NOTEBOOK_BYTES:
        return f"it is larger than {MAX_NOTEBOOK_BYTES // 2**20} MB"
    return ""


#: Folders that hold copies, never submissions: skipped without a word.
TOOL_FOLDERS = (".ipynb_checkpoints", "__pycache__", ".git")
#: Notebooks found but not graded (hidden folders and files), with the reason; filled by find_submissions.
_skipped: list[tuple[Path, str]] = []


def is_notebook_name(name: str) -> bool:
    """A file name that is a notebook's, whatever its case (``05.ipynb``, ``05.IPYNB``)."""
    return name.lower().endswith(".ipynb")


def _notebooks(folder: Path) -> tuple[list[Path], list[Path]]:
    """Notebook entries of ``folder`` (not following links) and its visible subfolders.

    Hidden entries (a leading dot) are not graded; those that hold or are notebooks are listed
    in :func:`skipped`, so that nothing handed in vanishes without a word.
    """
    notebooks, folders = [], []
    with os.scandir(folder) as entries:
        for e in sorted(entries, key=lambda e: e.name):
            if e.name in TOOL_FOLDERS:
                continue
            is_dir = e.is_dir(follow_symlinks=False)
            if e.name.startswith("."):
                if (is_dir and _any_notebook(Path(e.path))) or (not is_dir and is_notebook_name(e.name)):
                    _skipped.append((Path(e.path), "its name starts with a dot (hidden): rename it to grade it"))
                continue
            if is_dir:
                folders.append(Path(e.path))
            elif is_notebook_name(e.name):
                notebooks.append(Path(e.path))
    return notebooks, folders


def _any_notebook(folder: Path) -> bool:
    try:
        return any(is_notebook_name(p.name) for p in folder.rglob("*"))
    except OSError:
        return False


def skipped() -> list[tuple[Path, str]]:
    """The notebooks the last :func:`find_submissions` found but does not grade, with the reason."""
    return list(_skipped)


def _all_notebooks(folder: Path) -> list[Path]:
    notebooks, folders = _notebooks(folder)
    for sub in folders:
        notebooks += _all_notebooks(sub)
    return notebooks


def _submission(student: str, path: Path) -> Submission:
    try:
        reason = _refusal(os.lstat(path))
    except OSError as exc:
        reason = f"it cannot be read ({exc.strerror})"
    return Submission(safe_name(_printable(student)), path, reason)


def find_submissions(paths: Iterable[str | Path]) -> list[Submission]:
    """The submissions under ``paths`` (see the module docstring for who is who).

    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     d = Path(tmp) / "class"
    ...     (d / "alice").mkdir(parents=True)
    ...     _ = (d / "alice" / "01-x.ipynb").write_text("{}")
    ...     _ = (d / "bob.ipynb").write_text("{}")
    ...     os.mkfifo(d / "alice" / "02-x.ipynb")
    ...     [(s.student, s.path.name, bool(s.refused)) for s in find_submissions([d, d / "alice"])]
    [('alice', '01-x.ipynb', False), ('alice', '02-x.ipynb', True), ('bob', 'bob.ipynb', False), \
('alice', '01-x.ipynb', False), ('alice', '02-x.ipynb', True)]
    """
    out = []
    _skipped.clear()
    for p in map(Path, paths):
        try:
            st = os.lstat(p)
        except OSError:
            raise FileNotFoundError(f"no such notebook or folder: {p}") from None
        if stat.S_ISDIR(st.st_mode):
            notebooks, folders = _notebooks(p)
            students = [f for f in folders if _all_notebooks(f)]
            if students:  # a class: one student per folder, loose notebooks named after themselves
                for folder in students:
                    out += [_submission(folder.name, nb) for nb in _all_notebooks(folder)]
                out += [_submission(nb.stem, nb) for nb in notebooks]
            else:  # one student's folder
                out += [_submission(p.resolve().name, nb) for nb in notebooks]
        else:
            out.append(_submission(p.stem, p))
    return out


class RefusedInput(Exception):
    """A submission that is not read (a link, a special file, too large); the message says why."""


def read_submission(path: Path) -> bytes:
    """The bytes of a submitted notebook, read without following links or blocking on FIFOs."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        if exc.errno == errno.ELOOP:  # O_NOFOLLOW: the last component is a link
            raise RefusedInput("it is a symbolic link (never followed: hand in the notebook itself)") from exc
        raise RefusedInput(f"it cannot be read ({exc.strerror})") from exc
    try:
        reason = _refusal(os.fstat(fd))  # the file opened, not the name: no race with a swap
        if reason:
            raise RefusedInput(reason)
        chunks, size = [], 0
        while chunk := os.read(fd, 1 << 20):
            size += len(chunk)
            if size > MAX_NOTEBOOK_BYTES:
                raise RefusedInput(f"it is larger than {MAX_NOTEBOOK_BYTES // 2**20} MB")
            chunks.append(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


# -- the instructor's notebooks -----------------------------------------------------------------------


class SolutionsError(ValueError):
    """The solutions folder is missing, empty, or holds student versions."""


def find_solutions(explicit: Path | None = None) -> Path:
    """``explicit``, else ``$COURSE_SOLUTIONS``, else ``solutions/`` of the checkout this package is in."""
    if explicit is not None:
        return Path(explicit)
    if os.environ.get("COURSE_SOLUTIONS"):
        return Path(os.environ["COURSE_SOLUTIONS"])
    return ROOT / "solutions"


def load_sources(folder: Path) -> dict[str, tuple[Path, nbformat.NotebookNode]]:
    """Exercise id -> (path, notebook) for the solution notebooks in ``folder``; :class:`SolutionsError` if none."""
    folder = Path(folder)
    hint = "pass the instructor's notebooks with --solutions DIR (or set COURSE_SOLUTIONS)"
    if not folder.is_dir():
        raise SolutionsError(f"no solutions folder at {folder}: {hint}")
    sources = {}
    for path in sorted(folder.glob("*.ipynb")):
        try:
            nb = nbformat.read(path, as_version=4)
        except Exception as exc:  # noqa: BLE001 - any unreadable file
            raise SolutionsError(f"{path}: not a readable notebook ({type(exc).__name__}: {exc})") from exc
        if not questions_of(nb):
            continue  # a notebook without graded questions is not an exercise
        answers = [c for c in nb.cells if nbgrader_meta(c).get("solution") and c.cell_type == "code"]
        if answers and not any(BEGIN_SOLUTION in c.source for c in answers):
            raise SolutionsError(f"{path} is a student version (its answer cells have no {BEGIN_SOLUTION!r}): {hint}")
        sources[nb.metadata.get("course", {}).get("exercise", path.stem)] = (path, nb)
    if not sources:
        raise SolutionsError(f"no exercise notebook (with graded cells) in {folder}: {hint}")
    return sources


def questions_of(nb) -> list[dict]:
    """The graded questions of a source notebook: grade id and points, in order."""
    return [
        {"grade_id": m["grade_id"], "max_points": float(m.get("points", 0))}
        for m in (nbgrader_meta(c) for c in nb.cells)
        if m.get("grade")
    ]


def identify(sub_nb, filename: str, sources: dict) -> str | None:
    """Which exercise a submission is: its metadata, else its file name, else its grade ids."""
    if sub_nb is not None:
        ex = sub_nb.metadata.get("course", {}).get("exercise")
        if ex in sources:
            return ex
    for ex in sorted(sources, key=len, reverse=True):
        if ex in filename:
            return ex
    if sub_nb is not None:
        ids = {nbgrader_meta(c).get("grade_id") for c in sub_nb.cells} - {None}
        best = max(sources, key=lambda e: len(ids & {nbgrader_meta(c).get("grade_id") for c in sources[e][1].cells}),
                   default=None)
        if best is not None and ids & {nbgrader_meta(c).get("grade_id") for c in sources[best][1].cells}:
            return best
    return None


def merge(source, submission):
    """The notebook to run: the source's locked and check cells, the student's answers and extra cells.

    Returns ``(notebook, notes)``; notes say which answer cells were missing.
    """
    src_cells = {nbgrader_meta(c).get("grade_id"): c for c in source.cells if nbgrader_meta(c).get("grade_id")}
    order = [nbgrader_meta(c).get("grade_id") for c in source.cells]
    cells, placed, notes = [], {}, []

    def from_source(gid, student_cell=None):
        src = src_cells[gid]
        meta = nbgrader_meta(src)
        if meta.get("solution") and student_cell is not None:
            cell = nbformat.v4.new_code_cell(student_cell.get("source", "")) if src.cell_type == "code" \
                else nbformat.v4.new_markdown_cell(student_cell.get("source", ""))
            cell.metadata = nbformat.from_dict(dict(src.metadata))
            return cell
        if meta.get("solution"):
            return exercise_cell(src)
        return nbformat.from_dict(json.loads(json.dumps(src)))

    for c in submission.cells:
        gid = nbgrader_meta(c).get("grade_id")
        if gid in src_cells and gid not in placed:
            placed[gid] = len(cells)
            cells.append(from_source(gid, c))
        elif gid in src_cells and not nbgrader_meta(src_cells[gid]).get("solution"):
            continue  # a copy of a locked or check cell: the source's one is already in
        elif c.get("cell_type") in ("code", "markdown"):  # an added cell, or a copy of an answer cell
            extra = nbformat.v4.new_code_cell(c.get("source", "")) if c.get("cell_type") == "code" \
                else nbformat.v4.new_markdown_cell(c.get("source", ""))
            extra.metadata["course_extra"] = True
            cells.append(extra)
    for k, gid in enumerate(order):
        if gid is None or gid in placed:
            continue
        if nbgrader_meta(src_cells[gid]).get("solution"):
            notes.append(f"answer cell {gid!r} is missing from the submission")
        before = [placed[g] for g in order[:k] if g in placed]
        at = max(before) + 1 if before else 0
        for g in placed:
            if placed[g] >= at:
                placed[g] += 1
        placed[gid] = at
        cells.insert(at, from_source(gid))
    nb = nbformat.v4.new_notebook(cells=cells, metadata=json.loads(json.dumps(source.metadata)))
    return nb, notes


# -- preparing a job for the worker ------------------------------------------------------------------


@dataclass(frozen=True)
class Settings:
    """How a batch is graded (the command line's options)."""

    cell_timeout: float = DEFAULT_CELL_TIMEOUT
    total_timeout: float = DEFAULT_TOTAL_TIMEOUT
    max_output: int = DEFAULT_MAX_OUTPUT
    max_reply: int = DEFAULT_MAX_REPLY
    limits: sandbox.Limits = field(default_factory=sandbox.Limits)
    sandboxed: bool = True
    seed: int = 0
    accepted: dict = field(default_factory=dict)  # student -> grade ids whose flag the instructor accepted
    mpl_cache: str | None = None
    cgroups: bool = True  # each sandbox in a cgroup of its own (course.grading.cgroups), where one can be made
    wall_slack: float = 2.0  # a call may wait this many times its CPU time limit on the wall clock


def _ipython_source(source: str) -> str:
    """A cell's source as IPython runs it (magics turned into calls), for the static judgement."""
    from IPython.core.inputtransformer2 import TransformerManager

    try:
        return TransformerManager().transform_cell(source)
    except Exception:  # noqa: BLE001 - IPython could not transform it: it will not run either
        return source


def job_cells(nb, source) -> list[dict]:
    """The code cells of a merged notebook, each with its role (setup, locked, answer, extra, check)."""
    first = next((c for c in source.cells if c.cell_type == "code"), None)
    setup_id = nbgrader_meta(first).get("grade_id") if first is not None else None
    cells = []
    for i, c in enumerate(nb.cells):
        if c.cell_type != "code":
            continue
        meta = nbgrader_meta(c)
        gid = meta.get("grade_id")
        if meta.get("grade"):
            role = "check"
        elif c.metadata.get("course_extra") or gid is None:
            role = "extra"
        elif meta.get("solution"):
            role = "answer"
        else:
            role = "setup" if gid == setup_id else "locked"
        cells.append({"index": i, "role": role, "label": gid or f"cell {i} (added by you)", "grade_id": gid,
                      "points": float(meta.get("points", 0)), "source": c.source,
                      "python": None if role == "check" else _ipython_source(c.source)})
    # The setup cell (the imports every check needs) runs first, wherever the student moved it.
    return sorted(cells, key=lambda cell: cell["role"] != "setup")


def _result(sub: Submission, settings: Settings, *, exercise=None, questions=(), notes=(), max_total=0.0) -> dict:
    return {"student": sub.student, "submission": _printable(str(sub.path)), "exercise": exercise, "total": 0.0,
            "max_total": max_total, "questions": list(questions), "notes": list(notes), "seconds": 0.0,
            "sandboxed": settings.sandboxed, "seed": str(settings.seed)}


def _zero(sub: Submission, settings: Settings, sources: dict, ex: str | None, status: str, why: str,
          notes=()) -> dict:
    qs = questions_of(sources[ex][1]) if ex is not None else []
    questions = [dict(q, points=0.0, status=status, feedback=f"[{q['grade_id']}] 0/{q['max_points']:g} points - {why}")
                 for q in qs]
    return _result(sub, settings, exercise=ex, questions=questions, notes=notes,
                   max_total=sum(q["max_points"] for q in qs))


def prepare(sub: Submission, sources: dict, settings: Settings) -> tuple[dict | None, dict | None]:
    """``(job, None)`` for the worker, or ``(None, result)`` when there is nothing to run."""
    if sub.refused:
        why = f"refused: {sub.refused}"
        return None, _zero(sub, settings, sources, identify(None, sub.path.name, sources), "refused", why, [why])
    try:
        raw = read_submission(sub.path)
    except RefusedInput as exc:
        why = f"refused: {exc}"
        return None, _zero(sub, settings, sources, identify(None, sub.path.name, sources), "refused", why, [why])
    try:
        sub_nb = nbformat.reads(raw.decode("utf-8-sig"), as_version=4)  # a byte order mark is fine
    except Exception as exc:  # noqa: BLE001 - any unreadable file
        sub_nb = None
        unreadable = f"the notebook could not be read ({type(exc).__name__}: {str(exc)[:200]}); no answer was graded"
    ex = identify(sub_nb, sub.path.name, sources)
    if ex is None:
        return None, _result(sub, settings, notes=["could not tell which exercise this notebook is"])
    if sub_nb is None:
        return None, _zero(sub, settings, sources, ex, "unreadable", "the notebook could not be read", [unreadable])
    source = sources[ex][1]
    nb, notes = merge(source, sub_nb)
    questions = questions_of(source)
    job = {"student": sub.student, "submission": _printable(str(sub.path)), "exercise": ex,
           "max_total": sum(q["max_points"] for q in questions), "notes": notes, "cells": job_cells(nb, source),
           "cell_timeout": settings.cell_timeout, "total_timeout": settings.total_timeout, "seed": settings.seed,
           "sandboxed": settings.sandboxed, "limits": settings.limits.__dict__, "max_reply": settings.max_reply,
           "max_log": settings.max_output, "mpl_cache": settings.mpl_cache, "cgroup": settings.cgroups,
           "wall_slack": settings.wall_slack,
           "accepted": sorted(settings.accepted.get(sub.student, ()))}
    return job, None


# -- the parent: many submissions, in parallel ------------------------------------------------------


def _kill_group(pid: int) -> None:
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError, OSError):
        pass


def grade_one(sub: Submission, sources: dict, settings: Settings, uid: int | None = None) -> dict:
    """Grade one submission in a worker subprocess; never raises."""
    job, res = prepare(sub, sources, settings)
    if res is not None:
        return res
    with tempfile.TemporaryDirectory(prefix="course-job-") as tmp:
        tmp = Path(tmp)
        job.update(uid=uid, pid_file=str(tmp / "executor.pid"), result=str(tmp / "result.json"))
        (tmp / "job.json").write_text(json.dumps(job), encoding="utf-8")
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [str(sandbox.PACKAGE_DIR.parent), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
        proc = subprocess.Popen([sys.executable, "-m", "course.grading.worker", str(tmp / "job.json")], cwd=tmp,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, start_new_session=True,
                                preexec_fn=functools.partial(sandbox.die_with_parent, os.getpid()))
        try:
            _, err = proc.communicate(timeout=settings.total_timeout + 60)
        except subprocess.TimeoutExpired:
            _kill_group(proc.pid)
            _, err = proc.communicate()
            err = (err or b"") + b"\nworker killed: over the total time limit"
        finally:
            pid_file = tmp / "executor.pid"
            if pid_file.exists():  # an executor outside the sandbox has no parent-death guard
                try:
                    _kill_group(int(pid_file.read_text()))
                except ValueError:
                    pass
        result_file = tmp / "result.json"
        if result_file.exists():
            res = json.loads(result_file.read_text(encoding="utf-8"))
            if "error" not in res:
                return cap_feedback(res)  # (its strings are made safe where they are written: course.grading.results)
            reason = f"grader error: {res['error']}"
        else:
            tail = (err or b"").decode("utf-8", "replace").strip().splitlines()[-3:]
            reason = "grader error: the worker stopped without a result" + (f" ({' | '.join(tail)})" if tail else "")
    return _zero(sub, settings, sources, job["exercise"], "grader error", reason, [reason])


#: The most feedback text kept for one submission, all questions together (characters).
MAX_SUBMISSION_FEEDBACK = 100_000
#: Characters of a part's message kept in its structured record (the feedback keeps the whole text).
MAX_PART_MESSAGE = 2_000


def cap_feedback(res: dict, limit: int = MAX_SUBMISSION_FEEDBACK) -> dict:
    """``res`` with its questions' feedback cut so that together they hold at most ``limit`` characters.

    >>> res = {"questions": [{"feedback": "x" * 80}, {"feedback": "y" * 80}], "notes": []}
    >>> [len(q["feedback"]) for q in cap_feedback(res, limit=100)["questions"]]
    [80, 20]
    """
    left = limit
    for q in res.get("questions", []):
        text = str(q.get("feedback", ""))
        if len(text) > left:
            q["feedback"] = text[:left]
            res.setdefault("notes", []).append(f"feedback of {q.get('grade_id', '?')} cut: the submission's feedback "
                                               f"is limited to {limit} characters")
        left = max(0, left - len(q["feedback"]))
        for part in q.get("parts", ()):  # the report's copy of each part's message: a few lines are enough
            part["message"] = str(part.get("message", ""))[:MAX_PART_MESSAGE]
    return res


class ProgressBar:
    """A small text progress bar: ``[#####.....] 5/10  50%  alice``.

    >>> import io
    >>> out = io.StringIO()
    >>> bar = ProgressBar(4, stream=out, width=8)
    >>> bar.update("alice"); bar.update("bob")
    >>> out.getvalue().split("\\r")[-1].rstrip()
    '[####....] 2/4  50%  bob'
    >>> bar.close()
    """

    def __init__(self, total: int, *, stream=None, width: int = 30, enabled: bool = True):
        self.total, self.done, self.width = max(total, 1), 0, width
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self._lock = threading.Lock()
        self._width = 0

    def update(self, label: str = "") -> None:
        with self._lock:
            self.done += 1
            if not self.enabled:
                return
            filled = round(self.width * self.done / self.total)
            pct = round(100 * self.done / self.total)
            line = f"[{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} {pct:3d}%  {label}"
            line = line[:100]
            self.stream.write("\r" + line.ljust(self._width))
            self._width = len(line)
            self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.done:
            self.stream.write("\n")
            self.stream.flush()


def font_cache() -> str | None:
    """A folder with matplotlib's font cache, built once for a batch (each fresh sandbox would rebuild it)."""
    folder = tempfile.mkdtemp(prefix="course-grade-mpl-")
    env = dict(os.environ, MPLCONFIGDIR=folder, MPLBACKEND="Agg")
    try:
        subprocess.run([sys.executable, "-c", "import matplotlib.font_manager"], env=env, timeout=120,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return folder if any(name.endswith(".json") for name in os.listdir(folder)) else None


def shard(subs: list[Submission], k: int, n: int) -> list[Submission]:
    """The submissions of slice ``k`` of ``n`` (1-based): by a hash of the student, so a student's notebooks
    stay together and the slices do not depend on who else is in the class.

    >>> subs = [Submission(s, Path(f"{s}.ipynb")) for s in ("ann", "bob", "cy", "dee", "eve")]
    >>> sorted(s.student for k in (1, 2, 3) for s in shard(subs, k, 3)) == sorted(s.student for s in subs)
    True
    """
    def slot(student: str) -> int:
        return int(hashlib.sha256(student.encode("utf-8", "surrogatepass")).hexdigest(), 16) % n

    return [s for s in subs if slot(s.student) == k - 1]


def _exercise_of(sub: Submission, sources: dict) -> str | None:
    """The exercise a submission is (``None`` when it cannot be read or told), without grading it."""
    if sub.refused:
        return None
    try:
        nb = nbformat.reads(read_submission(sub.path).decode("utf-8-sig"), as_version=4)
    except Exception:  # noqa: BLE001 - unreadable: graded (as unreadable) on its own
        return None
    return identify(nb, sub.path.name, sources)


def one_per_exercise(subs: list[Submission], sources: dict) -> tuple[list[Submission], dict[Path, str]]:
    """The submissions to grade, one notebook per student, exercise and folder, and a note for each one
    kept over others: the notebook named like the exercise, else the newest, is graded; the rest are not."""
    groups: dict[tuple[str, str, Path], list[Submission]] = {}
    keep: list[Submission] = []
    for sub in subs:
        ex = _exercise_of(sub, sources)
        if ex is None:
            keep.append(sub)
        else:
            groups.setdefault((sub.student, ex, sub.path.parent), []).append(sub)  # one folder's notebooks
    notes: dict[Path, str] = {}
    for (_, ex, _), group in groups.items():
        def rank(sub: Submission, ex=ex) -> tuple:
            try:
                mtime = os.lstat(sub.path).st_mtime
            except OSError:
                mtime = 0.0
            return (sub.path.stem != ex, -mtime, str(sub.path))

        group.sort(key=rank)
        keep.append(group[0])
        if len(group) > 1:
            others = ", ".join(safe_name(_printable(str(s.path))) for s in group[1:])
            notes[group[0].path] = (f"{len(group)} notebooks of exercise {ex} were handed in; this one was graded, "
                                    f"not {others}")
    order = {id(s): k for k, s in enumerate(subs)}
    return sorted(keep, key=lambda s: order[id(s)]), notes


def grade_many(subs: list[Submission], *, sources_dir: Path, out: Path, jobs: int = 1,
               settings: Settings | None = None, progress: ProgressBar | None = None) -> list[dict]:
    """Grade every submission (``jobs`` at a time); write the result files after each one.

    A student's second notebook of the same exercise is not graded (:func:`one_per_exercise`);
    the graded one's notes say so.
    """
    settings = settings or Settings()
    sources = load_sources(sources_dir)
    subs, duplicates = one_per_exercise(subs, sources)
    if progress is not None:
        progress.total = max(len(subs), 1)
    remove_stale(out)
    results: list[dict] = []
    lock = threading.Lock()
    slots = [sandbox.UidSlot() for _ in range(max(1, jobs))]
    uids: queue.Queue = queue.Queue()
    try:
        for slot in slots:
            uids.put(slot.__enter__() if settings.sandboxed else None)

        def run(sub: Submission) -> dict:
            uid = uids.get()
            try:
                return grade_one(sub, sources, settings, uid)
            finally:
                uids.put(uid)

        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            futures = {pool.submit(run, s): s for s in subs}
            for fut in as_completed(futures):
                sub = futures[fut]
                try:
                    res = fut.result()
                except Exception as exc:  # noqa: BLE001 - one bad submission never stops the batch
                    why = f"grader error: {type(exc).__name__}: {exc}"
                    res = _zero(sub, settings, sources, None, "grader error", why, [why])
                if sub.path in duplicates:
                    res.setdefault("notes", []).append(duplicates[sub.path])
                with lock:
                    results.append(res)
                    write_results(results, out, changed={res["student"]})
                if progress is not None:
                    progress.update(f"{sub.student} {sub.path.name}")
    finally:
        for slot in slots:
            slot.__exit__(None, None, None)
    if progress is not None:
        progress.close()
    write_results(results, out)
    return results
