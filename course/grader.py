"""The batch grader: ``python -m course.grade PATH... [--out DIR] [--jobs N]``.

Each PATH is a notebook or a folder searched recursively for notebooks (a student's name is
the first folder under it, or the file name). Every submission is graded in its own worker
process, on a temporary copy, in a temporary working folder, by a fresh kernel (nbclient):

1. its exercise is recognised (notebook metadata ``course.exercise``, else the file name,
   else its cells' grade ids) and the instructor's version is taken from ``solutions/``;
2. the notebook that runs is the instructor's, with the student's answer cells put in:
   the check cells, with their hidden tests, and every locked cell come from the source,
   so editing a check cannot change a grade; cells the student added are kept;
3. cells run one by one with a per-cell timeout, within a total timeout. A cell that
   times out or kills the kernel (``os._exit``) is skipped and the notebook re-run in a
   new kernel without it, so it costs only the questions it breaks. Outputs beyond a size
   limit are dropped (the check records are always kept);
4. each check cell's record (see :mod:`course.checks`) gives the points of its question;
   a check cell without a record gets 0 and the reason (timed out, kernel died, not run).

Results go to ``--out`` (default ``grades/``): ``grades.csv`` (one row per submission, one
column per question), ``grades.json`` (everything, with feedback) and ``feedback/<student>.txt``,
each written atomically (a temporary file then a rename). A table is printed and a progress
bar shown on a terminal (or with ``--progress``). Submissions are only ever read.
"""

from __future__ import annotations

import sys

if __name__ == "__main__":
    # nbformat imports jsonschema, which imports the optional rfc3987_syntax if installed: it
    # compiles a grammar for 1-3 s at every start, in the grader and in each worker, for IRI
    # formats that notebooks never use. Only the command line skips it; importing this module
    # as a library changes nothing.
    sys.modules.setdefault("rfc3987_syntax", None)

import argparse
import csv
import io
import json
import os
import re
import signal
import subprocess
import tempfile
import threading
import time
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import nbformat

from ._files import write_atomic
from .authoring import ROOT, exercise_cell, nbgrader_meta
from .checks import RECORD_MIME

__all__ = ["Submission", "find_submissions", "load_sources", "merge", "grade_many", "ProgressBar", "main"]

DEFAULT_CELL_TIMEOUT = 30.0
DEFAULT_TOTAL_TIMEOUT = 300.0
DEFAULT_MAX_OUTPUT = 200_000  # characters of output kept per cell
MAX_RESTARTS = 5


# -- finding submissions and their source --------------------------------------------------------


@dataclass(frozen=True)
class Submission:
    """A notebook to grade and whose it is."""

    student: str
    path: Path


def find_submissions(paths: Iterable[str | Path]) -> list[Submission]:
    """Notebooks under ``paths``; the student is the first folder below a given folder, or the stem.

    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     d = Path(tmp)
    ...     (d / "alice").mkdir()
    ...     _ = (d / "alice" / "01-x.ipynb").write_text("{}")
    ...     _ = (d / "bob.ipynb").write_text("{}")
    ...     [(s.student, s.path.name) for s in find_submissions([d])]
    [('alice', '01-x.ipynb'), ('bob', 'bob.ipynb')]
    """
    out = []
    for p in map(Path, paths):
        if p.is_dir():
            for nb in sorted(p.rglob("*.ipynb")):
                rel = nb.relative_to(p)
                if any(part.startswith(".") for part in rel.parts):
                    continue  # .ipynb_checkpoints and the like
                out.append(Submission(rel.parts[0] if len(rel.parts) > 1 else nb.stem, nb))
        elif p.exists():
            out.append(Submission(p.stem, p))
        else:
            raise FileNotFoundError(f"no such notebook or folder: {p}")
    return out


def load_sources(folder: Path) -> dict[str, tuple[Path, nbformat.NotebookNode]]:
    """Exercise id -> (path, notebook) for the solution notebooks in ``folder``."""
    sources = {}
    for path in sorted(Path(folder).glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        sources[nb.metadata.get("course", {}).get("exercise", path.stem)] = (path, nb)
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
    # source cells without a grade id (none in this project's solutions) are kept in place
    nb = nbformat.v4.new_notebook(cells=cells, metadata=json.loads(json.dumps(source.metadata)))
    return nb, notes


# -- the worker: execute one merged notebook --------------------------------------------------------


def _output_size(content: dict) -> int:
    if "text" in content:
        return len(content["text"])
    size = 0
    for value in content.get("data", {}).values():
        size += len(value) if isinstance(value, str) else len(json.dumps(value))
    size += sum(len(line) for line in content.get("traceback", []))
    return size


def _client_class():
    from nbclient import NotebookClient

    class LimitedClient(NotebookClient):
        """A NotebookClient that keeps at most ``max_output`` characters of output per cell."""

        max_output = DEFAULT_MAX_OUTPUT

        def output(self, outs, msg, display_id, cell_index):
            content = msg.get("content", {})
            if RECORD_MIME in content.get("data", {}):
                return super().output(outs, msg, display_id, cell_index)
            sizes = self.__dict__.setdefault("_sizes", {})
            used = sizes.get(cell_index, 0)
            size = _output_size(content)
            sizes[cell_index] = used + size
            if used + size > self.max_output:
                if used <= self.max_output:
                    outs.append(nbformat.v4.new_output(
                        "stream", name="stderr",
                        text=f"[output beyond {self.max_output} characters dropped by the grader]\n"))
                return None
            return super().output(outs, msg, display_id, cell_index)

    return LimitedClient


def _kernel_pid(client) -> int | None:
    try:
        return int(client.km.provisioner.pid)
    except Exception:  # noqa: BLE001
        return None


def execute(nb, workdir: Path, *, cell_timeout: float, total_timeout: float, max_output: int,
            pid_file: Path | None = None) -> dict[int, dict]:
    """Run the code cells of ``nb`` (in place) in fresh kernels; return an outcome per cell index.

    An outcome is ``{"status": "ok" | "error" | "timeout" | "dead" | "not run", "error": str}``.
    """
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    Client = _client_class()
    env = dict(os.environ, MPLBACKEND="Agg", COURSE_GRADING="1", PYTHONDONTWRITEBYTECODE="1")
    code = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    skipped: dict[int, dict] = {}
    outcomes: dict[int, dict] = {}
    start = time.monotonic()
    for _attempt in range(MAX_RESTARTS + 1):
        client = Client(nb, timeout=int(cell_timeout), kernel_name="python3", allow_errors=True,
                        shutdown_kernel="immediate", iopub_timeout=2, record_timing=False,
                        extra_arguments=["--HistoryManager.enabled=False"],
                        resources={"metadata": {"path": str(workdir)}})
        client.max_output = max_output
        failed_at = None
        try:
            with client.setup_kernel(env=env):
                if pid_file is not None and (pid := _kernel_pid(client)):
                    pid_file.write_text(str(pid))
                for i in code:
                    if i in skipped:
                        continue
                    remaining = total_timeout - (time.monotonic() - start)
                    if remaining <= 0.5:
                        outcomes[i] = {"status": "not run", "error": f"total time limit of {total_timeout:g} s reached"}
                        continue
                    client.timeout = max(1, int(min(cell_timeout, remaining)))
                    client._sizes = {}
                    try:
                        client.execute_cell(nb.cells[i], i)
                    except CellTimeoutError:
                        limit = client.timeout
                        skipped[i] = {"status": "timeout", "error": f"timed out after {limit:g} s (an infinite loop?)"}
                        failed_at = i
                        break
                    except DeadKernelError:
                        skipped[i] = {"status": "dead", "error": "the kernel died while running this cell "
                                      "(os._exit, a crash, or memory exhausted)"}
                        failed_at = i
                        break
                    errors = [o for o in nb.cells[i].outputs if o.get("output_type") == "error"]
                    if errors:
                        first = errors[0]
                        outcomes[i] = {"status": "error", "error": f"{first.get('ename')}: {first.get('evalue')}"}
                    else:
                        outcomes[i] = {"status": "ok", "error": ""}
        except (CellTimeoutError, DeadKernelError, RuntimeError, OSError) as exc:
            if failed_at is None:  # the kernel failed to start or stop
                for i in code:
                    outcomes.setdefault(i, {"status": "not run", "error": f"kernel problem: {exc}"})
                break
        if failed_at is None:
            break
        for i in code:  # the re-run will redo these
            if i not in skipped:
                outcomes.pop(i, None)
        if time.monotonic() - start > total_timeout:
            break
    outcomes.update(skipped)
    for i in code:
        outcomes.setdefault(i, {"status": "not run", "error": "not run: too many timeouts or kernel deaths"})
    return outcomes


def _records(cell) -> list[dict]:
    return [o["data"][RECORD_MIME] for o in cell.get("outputs", [])
            if o.get("output_type") in ("display_data", "execute_result") and RECORD_MIME in o.get("data", {})]


def _text_of_record(rec: dict) -> str:
    from .checks import PartResult, QuestionResult

    parts = [PartResult(**p) for p in rec.get("parts", [])]
    fields = {k: rec[k] for k in ("grade_id", "points", "max_points", "status", "message") if k in rec}
    return QuestionResult(parts=parts, **fields).text()


def grade_notebook(sub_path: Path, student: str, source_path: Path | None, sources_dir: Path, *,
                   cell_timeout: float, total_timeout: float, max_output: int, pid_file: Path | None = None) -> dict:
    """Grade one submission in this process (the worker's job); returns its result dict."""
    t0 = time.monotonic()
    result = {"student": student, "submission": str(sub_path), "exercise": None, "total": 0.0,
              "max_total": 0.0, "questions": [], "notes": [], "seconds": 0.0}
    sources = load_sources(sources_dir) if source_path is None else None
    raw = Path(sub_path).read_bytes()
    with tempfile.TemporaryDirectory(prefix="course-grade-") as tmp:
        tmp = Path(tmp)
        workdir = tmp / "work"
        workdir.mkdir()
        copy_path = workdir / Path(sub_path).name
        copy_path.write_bytes(raw)  # the copy; the original is never opened for writing
        try:
            sub_nb = nbformat.reads(raw.decode("utf-8"), as_version=4)
        except Exception as exc:  # noqa: BLE001 - any unreadable file
            sub_nb = None
            result["notes"].append(f"the notebook could not be read ({type(exc).__name__}: {exc}); "
                                   "no answer was graded")
        if source_path is None:
            ex = identify(sub_nb, Path(sub_path).name, sources)
            if ex is None:
                result["notes"].append("could not tell which exercise this notebook is")
                result["seconds"] = round(time.monotonic() - t0, 2)
                return result
            source_path, source = sources[ex]
        else:
            source = nbformat.read(source_path, as_version=4)
        ex = source.metadata.get("course", {}).get("exercise", Path(source_path).stem)
        result["exercise"] = ex
        questions = questions_of(source)
        result["max_total"] = sum(q["max_points"] for q in questions)
        if sub_nb is None:
            result["questions"] = [dict(q, points=0.0, status="unreadable",
                                        feedback=f"[{q['grade_id']}] 0/{q['max_points']:g} points - "
                                                 "the notebook could not be read") for q in questions]
            result["seconds"] = round(time.monotonic() - t0, 2)
            return result
        nb, notes = merge(source, sub_nb)
        result["notes"].extend(notes)
        outcomes = execute(nb, workdir, cell_timeout=cell_timeout, total_timeout=total_timeout,
                           max_output=max_output, pid_file=pid_file)
        pending: list[str] = []  # problems of answer / extra cells, told with the next question
        for i, cell in enumerate(nb.cells):
            meta = nbgrader_meta(cell)
            out = outcomes.get(i)
            label = meta.get("grade_id") or f"cell {i} (added by you)"
            if not meta.get("grade"):
                if out and out["status"] != "ok" and cell.cell_type == "code":
                    pending.append(f"{label}: {out['error']}")
                continue
            gid = meta["grade_id"]
            maxp = float(meta.get("points", 0))
            recs = [r for r in _records(cell) if r.get("grade_id") == gid]
            if recs:
                rec = recs[-1]
                points = max(0.0, min(float(rec.get("points", 0)), maxp))
                status = rec.get("status", "failed")
                feedback = _text_of_record(rec)
            else:
                points = 0.0
                if out is None:
                    status, why = "not run", "the check did not run"
                elif out["status"] in ("timeout", "dead", "not run"):
                    status = {"timeout": "timed out", "dead": "kernel died"}.get(out["status"], "not run")
                    why = out["error"]
                elif out["status"] == "error":
                    status, why = "check error", f"the check cell raised {out['error']}"
                else:
                    status, why = "check error", "the check cell gave no result"
                feedback = f"[{gid}] 0/{maxp:g} points - {why}"
            if pending:
                feedback += "\n  Problems in the cells before this check:\n" + "\n".join(f"    {p}" for p in pending)
                pending = []
            result["questions"].append({"grade_id": gid, "points": points, "max_points": maxp,
                                        "status": status, "feedback": feedback})
        result["total"] = sum(q["points"] for q in result["questions"])
    result["seconds"] = round(time.monotonic() - t0, 2)
    return result


def _worker_main(job_file: str) -> int:
    job = json.loads(Path(job_file).read_text())
    try:
        res = grade_notebook(Path(job["submission"]), job["student"],
                             Path(job["source"]) if job.get("source") else None, Path(job["sources_dir"]),
                             cell_timeout=job["cell_timeout"], total_timeout=job["total_timeout"],
                             max_output=job["max_output"], pid_file=Path(job["pid_file"]))
    except Exception as exc:  # noqa: BLE001 - reported to the parent
        import traceback

        res = {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}
    write_atomic(Path(job["result"]), json.dumps(res))
    return 0


# -- the parent: many submissions, in parallel ------------------------------------------------------


def _kill_group(pid: int) -> None:
    try:
        os.killpg(os.getpgid(pid), signal.SIGKILL)
    except (ProcessLookupError, PermissionError, OSError):
        pass


def _failed_result(sub: Submission, reason: str, sources: dict) -> dict:
    res = {"student": sub.student, "submission": str(sub.path), "exercise": None, "total": 0.0, "max_total": 0.0,
           "questions": [], "notes": [reason], "seconds": 0.0}
    try:
        nb = nbformat.reads(sub.path.read_text(encoding="utf-8"), as_version=4)
    except Exception:  # noqa: BLE001
        nb = None
    ex = identify(nb, sub.path.name, sources)
    if ex is not None:
        res["exercise"] = ex
        qs = questions_of(sources[ex][1])
        res["max_total"] = sum(q["max_points"] for q in qs)
        res["questions"] = [dict(q, points=0.0, status="grader error",
                                 feedback=f"[{q['grade_id']}] 0 points - {reason}") for q in qs]
    return res


def grade_one(sub: Submission, sources_dir: Path, sources: dict, *, cell_timeout: float, total_timeout: float,
              max_output: int) -> dict:
    """Grade one submission in a worker subprocess; never raises."""
    with tempfile.TemporaryDirectory(prefix="course-job-") as tmp:
        tmp = Path(tmp)
        job = {"submission": str(sub.path.resolve()), "student": sub.student, "sources_dir": str(sources_dir),
               "cell_timeout": cell_timeout, "total_timeout": total_timeout, "max_output": max_output,
               "pid_file": str(tmp / "kernel.pid"), "result": str(tmp / "result.json")}
        (tmp / "job.json").write_text(json.dumps(job))
        cmd = [sys.executable, "-m", "course.grader", "--worker", str(tmp / "job.json")]
        path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        env = dict(os.environ, PYTHONPATH=path)
        proc = subprocess.Popen(cmd, cwd=tmp, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env,
                                start_new_session=True)
        try:
            _, err = proc.communicate(timeout=total_timeout + 60)
        except subprocess.TimeoutExpired:
            _kill_group(proc.pid)
            _, err = proc.communicate()
            err = (err or b"") + b"\nworker killed: over the total time limit"
        finally:
            pid_file = tmp / "kernel.pid"
            if pid_file.exists():
                try:
                    _kill_group(int(pid_file.read_text()))
                except ValueError:
                    pass
        result_file = tmp / "result.json"
        if result_file.exists():
            res = json.loads(result_file.read_text())
            if "error" not in res:
                return res
            reason = f"grader error: {res['error']}"
        else:
            tail = (err or b"").decode("utf-8", "replace").strip().splitlines()[-3:]
            reason = "grader error: the worker stopped without a result" + (f" ({' | '.join(tail)})" if tail else "")
        return _failed_result(sub, reason, sources)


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


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._") or "student"


def write_results(results: list[dict], out: Path) -> None:
    """grades.csv, grades.json and feedback/<student>.txt under ``out``, each atomically."""
    out.mkdir(parents=True, exist_ok=True)
    results = sorted(results, key=lambda r: (r["student"], r["exercise"] or "", r["submission"]))
    qids = []
    for r in results:
        for q in r["questions"]:
            if q["grade_id"] not in qids:
                qids.append(q["grade_id"])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["student", "exercise", "submission", "total", "max_total", *qids])
    for r in results:
        pts = {q["grade_id"]: q["points"] for q in r["questions"]}
        w.writerow([r["student"], r["exercise"] or "", r["submission"], f"{r['total']:g}", f"{r['max_total']:g}",
                    *[(f"{pts[q]:g}" if q in pts else "") for q in qids]])
    write_atomic(out / "grades.csv", buf.getvalue())
    write_atomic(out / "grades.json", json.dumps(results, indent=1) + "\n")
    by_student: dict[str, list[dict]] = {}
    for r in results:
        by_student.setdefault(r["student"], []).append(r)
    for student, rs in by_student.items():
        lines = [f"Feedback for {student}", ""]
        for r in rs:
            lines.append(f"== {r['exercise'] or '?'} ({Path(r['submission']).name}): "
                         f"{r['total']:g}/{r['max_total']:g} points")
            lines.extend(f"  note: {n}" for n in r["notes"])
            lines.extend(q["feedback"] for q in r["questions"])
            lines.append("")
        write_atomic(out / "feedback" / f"{_safe_name(student)}.txt", "\n".join(lines))


def table(results: list[dict]) -> str:
    """The summary table printed at the end."""
    rows = [("student", "exercise", "points", "problems")]
    for r in sorted(results, key=lambda r: (r["student"], r["exercise"] or "")):
        bad = sorted({q["status"] for q in r["questions"] if q["status"] != "passed"})
        rows.append((r["student"], r["exercise"] or "?", f"{r['total']:g}/{r['max_total']:g}",
                     ", ".join(bad + (["note"] if r["notes"] else []))))
    widths = [max(len(row[k]) for row in rows) for k in range(4)]
    lines = ["  ".join(cell.ljust(wd) for cell, wd in zip(row, widths, strict=True)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * wd for wd in widths))
    return "\n".join(lines)


def grade_many(subs: list[Submission], *, sources_dir: Path, out: Path, jobs: int = 1,
               cell_timeout: float = DEFAULT_CELL_TIMEOUT, total_timeout: float = DEFAULT_TOTAL_TIMEOUT,
               max_output: int = DEFAULT_MAX_OUTPUT, progress: ProgressBar | None = None) -> list[dict]:
    """Grade every submission (``jobs`` at a time); write the result files after each one."""
    sources = load_sources(sources_dir)
    results: list[dict] = []
    lock = threading.Lock()
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = {pool.submit(grade_one, s, sources_dir, sources, cell_timeout=cell_timeout,
                               total_timeout=total_timeout, max_output=max_output): s for s in subs}
        for fut in as_completed(futures):
            sub = futures[fut]
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 - one bad submission never stops the batch
                res = _failed_result(sub, f"grader error: {type(exc).__name__}: {exc}", sources)
            with lock:
                results.append(res)
                write_results(results, out)
            if progress is not None:
                progress.update(f"{sub.student} {sub.path.name}")
    if progress is not None:
        progress.close()
    return results


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit status (0 once everything was graded)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        return _worker_main(argv[1])
    p = argparse.ArgumentParser(
        prog="python -m course.grade",
        description="Grade submitted exercise notebooks, each in a fresh kernel on a temporary copy; "
                    "write grades.csv, grades.json and feedback/<student>.txt under --out.")
    p.add_argument("paths", nargs="+", help="submitted notebooks, or folders of them")
    p.add_argument("--out", type=Path, default=Path("grades"), help="folder for the results (default: grades/)")
    p.add_argument("--jobs", "-j", type=int, default=1, help="submissions graded in parallel")
    p.add_argument("--solutions", type=Path, default=ROOT / "solutions", help="the instructor's notebooks")
    p.add_argument("--cell-timeout", type=float, default=DEFAULT_CELL_TIMEOUT, help="seconds per cell")
    p.add_argument("--total-timeout", type=float, default=DEFAULT_TOTAL_TIMEOUT, help="seconds per submission")
    p.add_argument("--max-output", type=int, default=DEFAULT_MAX_OUTPUT, help="characters of output kept per cell")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show a progress bar (default: on a terminal, for more than one submission)")
    args = p.parse_args(argv)
    try:
        subs = find_submissions(args.paths)
    except FileNotFoundError as exc:
        p.error(str(exc))
    if not subs:
        p.error("no notebooks found")
    show = args.progress if args.progress is not None else (sys.stderr.isatty() and len(subs) > 1)
    bar = ProgressBar(len(subs), enabled=show)
    results = grade_many(subs, sources_dir=args.solutions, out=args.out, jobs=args.jobs,
                         cell_timeout=args.cell_timeout, total_timeout=args.total_timeout,
                         max_output=args.max_output, progress=bar)
    print(table(results))
    print(f"\nresults: {args.out / 'grades.csv'}, {args.out / 'grades.json'}, {args.out / 'feedback'}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
