"""Grade one submission in the grader's trusted worker process: ``python -m course.grading.worker JOB``.

The batch grader (:mod:`course.grading.grader`) prepares a job: the merged notebook's code cells
(the source's locked and check cells, the student's answer and added cells), the limits and
this run's secret seed. The worker

1. starts one executor for the submission (:class:`course.grading.remote.Session`, in the sandbox
   unless the job says otherwise) and sends it the non-check cells, in order;
2. runs the source's setup cell (the first code cell: imports) and, at its place in the
   notebook, each check cell with its hidden tests, **here**, against a
   :class:`course.grading.remote.RemoteBackend`: the answers are proxies into the sandbox, the static
   judgement (:mod:`course.grading.provenance`) reads the source of the cells that ran, the random
   inputs come from the seed;
3. writes the result (points, status and feedback per question) as JSON.

The job file is deleted as soon as it is read, so the hidden tests exist only in this
process's memory while student code runs.
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

from course._files import write_atomic
from course.exercises.checks import use_backend
from course.grading.provenance import Cell, Program
from course.grading.remote import STARTUP_TIMEOUT, Channel, ChannelError, RemoteBackend, Session
from course.grading.sandbox import Limits

__all__ = ["grade_job", "python_only", "main"]


NO_CGROUP = ("no cgroup: this sandbox's CPU share and total memory were not enforced, and 'too slow' was judged "
             "on the wall clock")


class _OutOfTime(BaseException):
    """The submission's total time ran out inside a check (not an ``Exception``: checks cannot catch it)."""


def python_only(source: str) -> str:
    """An instructor's cell without IPython magics (``%matplotlib widget`` becomes ``pass``).

    >>> print(python_only("%matplotlib widget\\nimport numpy as np"))
    pass
    import numpy as np
    """
    lines = []
    for line in source.splitlines():
        stripped = line.lstrip()
        lines.append(line[: len(line) - len(stripped)] + "pass" if stripped.startswith(("%", "!")) else line)
    return "\n".join(lines)


def _question(gid: str, maxp: float, points: float, status: str, feedback: str, parts=()) -> dict:
    """A question's record; ``parts`` (the checks' parts: title, points, earned, passed, message) feed the report."""
    return {"grade_id": gid, "points": points, "max_points": maxp, "status": status, "feedback": feedback,
            "parts": [{"title": p.title, "points": float(p.points), "earned": float(p.earned), "passed": bool(p.passed),
                       "message": p.message} for p in parts]}


def grade_job(job: dict) -> dict:
    """The result of one prepared job (see :mod:`course.grading.grader` for its fields)."""
    t0 = time.monotonic()
    deadline = t0 + float(job["total_timeout"])
    scratch = Path(tempfile.mkdtemp(prefix="course-executor-"))  # logs, and the cwd without a sandbox
    limits = Limits(**job["limits"])
    pid_file = Path(job["pid_file"]) if job.get("pid_file") else None

    def open_channel() -> Channel:
        channel = Channel(sandboxed=job["sandboxed"], limits=limits, uid=job.get("uid"), workdir=scratch,
                          mpl_cache=Path(job["mpl_cache"]) if job.get("mpl_cache") else None,
                          max_reply=int(job["max_reply"]), max_log=int(job["max_log"]),
                          cgroup=bool(job.get("cgroup", True)))
        try:
            channel.start(timeout=min(STARTUP_TIMEOUT, max(deadline - time.monotonic(), 1.0)))
        except ChannelError as exc:
            why = channel.startup_error() or exc.kind
            channel.close()
            raise ChannelError("dead", why) from exc
        except BaseException:
            channel.close()
            raise
        if pid_file is not None:
            pid_file.write_text(str(channel.proc.pid))
        return channel

    session = Session(open_channel, cell_timeout=float(job["cell_timeout"]), deadline=deadline)
    ran: list[Cell] = []
    backend = RemoteBackend(session, lambda q: Program(ran).judge(q.answer, q.forbid), int(job["seed"]),
                            accepted=frozenset(job.get("accepted", ())), wall_slack=float(job.get("wall_slack", 2.0)))
    trusted: dict = {"__name__": "__grader__"}
    setup_error = ""
    pending: list[str] = []  # problems of the cells before a check, told with it
    questions = []
    try:
        for cell in job["cells"]:
            role = cell["role"]
            if role != "check":
                out = session.run_cell(cell["index"], cell["source"])
                if out["status"] in ("ok", "error"):
                    ran.append(Cell(cell["label"], cell["python"], trusted=role in ("setup", "locked"),
                                    source=cell["source"]))
                if out["status"] != "ok":
                    pending.append(f"{cell['label']}: {out['error']}")
                if role == "setup":
                    setup_error = _run_trusted(cell["source"], trusted, f"<setup {cell['label']}>") or setup_error
                continue
            q = _check(cell, trusted, backend, session, setup_error, deadline, job["total_timeout"])
            if pending:
                q["feedback"] += "\n  Problems in the cells before this check:\n" + \
                    "\n".join(f"    {p}" for p in pending)
                pending = []
            questions.append(q)
    finally:
        session.close()
        shutil.rmtree(scratch, ignore_errors=True)
    notes = list(job.get("notes", []))
    if session.cgroup_problem:
        why = "--no-cgroup" if session.cgroup_problem == "not asked for" else session.cgroup_problem
        notes.append(f"{NO_CGROUP} ({why})")
    if session.usage["oom_kills"]:
        notes.append(f"the sandbox went over its memory limit of {limits.memory / 2**30:g} GB "
                     f"({session.usage['oom_kills']} process(es) killed)")
    return {"student": job["student"], "submission": job["submission"], "exercise": job["exercise"],
            "total": sum(q["points"] for q in questions), "max_total": job["max_total"], "questions": questions,
            "notes": notes, "seconds": round(time.monotonic() - t0, 2),
            "sandboxed": bool(job["sandboxed"]), "seed": str(job["seed"]),
            "resources": {"cgroup": not session.cgroup_problem,
                          "cpu_seconds": round(session.usage["cpu_seconds"], 3),
                          "memory_peak": int(session.usage["memory_peak"])}}


def _run_trusted(source: str, namespace: dict, name: str) -> str:
    """Run an instructor's cell here; the error it raised ("" if none)."""
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            exec(compile(python_only(source), name, "exec"), namespace)
    except Exception as exc:  # noqa: BLE001 - reported as a check error
        return f"{type(exc).__name__}: {exc}"
    return ""


def _on_alarm(signum, frame):
    raise _OutOfTime


def _check(cell: dict, trusted: dict, backend: RemoteBackend, session: Session, setup_error: str,
           deadline: float, total: float) -> dict:
    """Run one check cell here and turn its result into the question's points, status and feedback."""
    gid, maxp = cell["grade_id"], float(cell["points"])
    left = deadline - time.monotonic()
    if left <= 0.5:
        return _question(gid, maxp, 0.0, "not run", f"[{gid}] 0/{maxp:g} points - not run: the total time "
                                                    f"limit of {total:g} s was reached")
    if setup_error:
        return _question(gid, maxp, 0.0, "check error", f"[{gid}] 0/{maxp:g} points - the notebook's setup cell "
                                                        f"raised {setup_error}; tell your instructor")
    backend.results.pop(gid, None)
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, left + 1.0)
    error = ""
    try:
        with use_backend(backend):
            error = _run_trusted(cell["source"], trusted, f"<check {gid}>")
    except _OutOfTime:
        session.close()  # a request may be half done: the next use starts afresh
        return _question(gid, maxp, 0.0, "not run", f"[{gid}] 0/{maxp:g} points - not run: the total time "
                                                    f"limit of {total:g} s was reached")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    result = backend.results.get(gid)
    if result is None:
        why = f"the check cell raised {error}" if error else "the check cell gave no result"
        return _question(gid, maxp, 0.0, "check error", f"[{gid}] 0/{maxp:g} points - {why}; tell your instructor")
    feedback = result.text()
    for note in backend.notes.get(gid, []):
        feedback += f"\n  (note: {note})"
    return _question(gid, maxp, max(0.0, min(float(result.points), maxp)), result.status, feedback, result.parts)


def main(argv: list[str]) -> int:
    """Read the job file (and delete it), grade, write the result file."""
    job_file = Path(argv[0])
    job = json.loads(job_file.read_text(encoding="utf-8"))
    job_file.unlink()
    try:
        res = grade_job(job)
    except Exception as exc:  # noqa: BLE001 - reported to the batch grader
        res = {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}
    write_atomic(Path(job["result"]), json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
