"""Grader throughput: notebooks per minute, sandboxed vs --no-sandbox vs the previous nbclient grader.

    python benchmarks/bench_grader.py [--notebooks 12] [--repeats 3] [--jobs 2]

Grades the same class (the fixture exercise of tests/grading_zoo: right, wrong and blank
submissions in turn) with ``python -m course.grade --jobs N`` three ways, and prints the median
wall time over the repeats:

- ``sandboxed``: this grader, each submission in its own bubblewrap sandbox;
- ``no sandbox``: this grader with ``--no-sandbox`` (the same executor as a plain subprocess);
- ``nbclient (old)``: the grader before the sandbox (commit ``OLD_GRADER``: check cells ran in the
  student's own Jupyter kernel), extracted from git into a temporary folder.

Wall time includes each run's start (probing the sandbox, building the font cache once).

Then the class report (``report.html``, :mod:`course.grading.report`): the sandboxed run's records
copied to ``--report-submissions`` students (default 100), and the median time of
:func:`~course.grading.report.write_report` over the repeats (the target: under 10 s).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "grading_zoo"))
import fixture  # noqa: E402
import zoo  # noqa: E402

OLD_GRADER = "e5762a4"  # the last commit whose grader (then course.grader) ran the checks in nbclient kernels


def build_class(folder: Path, n: int) -> None:
    kinds = [fixture.good(), fixture.honest_wrong(), None]
    zoo.write(folder / "solutions" / fixture.FILENAME, fixture.solution())
    for k in range(n):
        zoo.write(folder / "class" / f"student{k:03d}" / fixture.FILENAME, fixture.student(kinds[k % 3]))


def old_class(folder: Path) -> None:
    """The same class for the old grader: its notebooks import the author API from where it then was."""
    for path in [*(folder / "class").rglob("*.ipynb"), *(folder / "solutions").glob("*.ipynb")]:
        old = folder / "old-notebooks" / path.relative_to(folder)
        old.parent.mkdir(parents=True, exist_ok=True)
        old.write_text(path.read_text().replace("from course.exercises import", "from course.checks import"))


def old_grader(folder: Path) -> Path:
    """The package as it was at OLD_GRADER, extracted from git."""
    archive = folder / "old.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "-o", str(archive), OLD_GRADER, "course"],
                   check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(folder / "old", filter="data")
    return folder / "old"


def run(mode: str, folder: Path, jobs: int, old: Path) -> tuple[float, dict]:
    out = folder / f"out-{mode.replace(' ', '-')}"
    notebooks = folder / "old-notebooks" if mode == "nbclient (old)" else folder
    args = [str(notebooks / "class"), "--solutions", str(notebooks / "solutions"), "--out", str(out), "--jobs",
            str(jobs), "--no-progress"]
    env = dict(os.environ)
    if mode == "nbclient (old)":
        env["PYTHONPATH"] = str(old)
    else:
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        args += ["--seed", "1", "--force"] + (["--no-sandbox"] if mode == "no sandbox" else [])  # repeats reuse out
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "course.grade", *args], env=env, cwd=folder, capture_output=True,
                          text=True)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{mode}: the grader failed:\n{proc.stderr[-2000:]}")
    results = json.loads((out / "grades.json").read_text())
    return seconds, {r["student"]: r["total"] for r in results}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--notebooks", type=int, default=12)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--report-submissions", type=int, default=100, help="submissions in the timed class report")
    args = p.parse_args()
    modes = ["sandboxed", "no sandbox", "nbclient (old)"]
    with tempfile.TemporaryDirectory(prefix="bench-grader-") as tmp:
        folder = Path(tmp)
        build_class(folder, args.notebooks)
        old_class(folder)
        old = old_grader(folder)
        times: dict[str, list[float]] = {m: [] for m in modes}
        totals = {}
        for _ in range(args.repeats):
            for mode in modes:  # interleaved, so that a change in the machine's load hits every mode alike
                seconds, totals[mode] = run(mode, folder, args.jobs, old)
                times[mode].append(seconds)
        if len({json.dumps(t, sort_keys=True) for t in totals.values()}) != 1:
            raise SystemExit(f"the graders disagree: {totals}")
        report_seconds = time_report(folder / "out-sandboxed", args.report_submissions, args.repeats)
    reference = statistics.median(times["nbclient (old)"])
    print(f"{args.notebooks} notebooks, --jobs {args.jobs}, {os.cpu_count()} cores, median of {args.repeats} runs")
    print(f"{'grader':<16} {'seconds':>8} {'notebooks/min':>14} {'vs old':>7}")
    for mode in modes:
        median = statistics.median(times[mode])
        print(f"{mode:<16} {median:8.1f} {60 * args.notebooks / median:14.1f} {reference / median:6.2f}x")
    print(f"\nclass report, {args.report_submissions} submissions: {report_seconds:.2f} s (median of {args.repeats}; "
          f"target under 10 s: {'met' if report_seconds < 10 else 'NOT met'})")


def time_report(out: Path, submissions: int, repeats: int) -> float:
    """Median seconds of write_report on ``submissions`` records copied from a run's grades.json."""
    sys.path.insert(0, str(ROOT))
    from course.grading.report import write_report

    records = json.loads((out / "grades.json").read_text())
    many = [dict(records[k % len(records)], student=f"student{k:04d}") for k in range(submissions)]
    times = []
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        for _ in range(repeats):
            t0 = time.perf_counter()
            write_report(many, Path(tmp))
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


if __name__ == "__main__":
    main()
