"""The grader's command line, ``python -m course.grade`` (and ``... merge``): options checked, the
destination checked before anything is graded, then :func:`course.grading.grader.grade_many`.

>>> main(["--jobs", "0", "x"])
Traceback (most recent call last):
...
SystemExit: 2
"""

from __future__ import annotations

import argparse
import os
import secrets
import shutil
import sys
import tempfile
from pathlib import Path

from course._files import _nearest_existing
from course.grading import cgroups, sandbox
from course.grading.grader import (
    DEFAULT_CELL_TIMEOUT,
    DEFAULT_MAX_OUTPUT,
    DEFAULT_TOTAL_TIMEOUT,
    ProgressBar,
    Settings,
    SolutionsError,
    _printable,
    find_solutions,
    find_submissions,
    font_cache,
    grade_many,
    load_sources,
    shard,
    skipped,
)
from course.grading.report import console_summary, load_records, write_report
from course.grading.results import MergeConflict, merge_results, remove_stale, safe_name, table, write_results

__all__ = ["main", "check_destination"]


# -- the command line ---------------------------------------------------------------------------------


def _memory(text: str) -> int:
    units = {"k": 2**10, "m": 2**20, "g": 2**30}
    text = text.strip().lower().removesuffix("b")
    try:
        value = float(text[:-1]) * units[text[-1]] if text[-1:] in units else float(text)
    except (ValueError, IndexError):
        raise argparse.ArgumentTypeError(f"expected a size like 3G or 512M, got {text!r}") from None
    if value < 256 * 2**20:
        raise argparse.ArgumentTypeError("the sandbox needs at least 256M")
    return int(value)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, got {text!r}")
    return value


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not 0 < value < 1e6:
        raise argparse.ArgumentTypeError(f"expected a number of seconds above 0, got {text!r}")
    return value


def check_destination(out: Path, *, force: bool = False) -> str:
    """Why the results cannot go to ``out`` ("" when they can): checked before anything is graded.

    ``out`` must be a folder (made if missing) that this user can write; one that holds an
    earlier run's grades is refused unless ``force``, so an earlier run is never lost by accident.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        return f"--out {out} is a file, not a folder"
    earlier = [name for name in ("grades.csv", "grades.json") if (out / name).exists()]
    if earlier and not force:
        return (f"--out {out} holds an earlier run's results ({', '.join(earlier)}); pass --force to replace them, "
                "or choose another folder")
    existing = _nearest_existing(out.absolute())
    if not existing.is_dir():
        return f"--out {out} lies under {existing}, which is a file"
    try:  # a probe that leaves nothing behind: nothing is created before grading starts
        os.rmdir(tempfile.mkdtemp(prefix=".course-grade-probe-", dir=existing))
    except OSError as exc:
        return f"--out {out} cannot be written ({exc.strerror or exc})"
    return ""


def _shard(text: str) -> tuple[int, int]:
    try:
        k, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected K/N like 2/4, got {text!r}") from None
    if not 1 <= k <= n:
        raise argparse.ArgumentTypeError(f"expected 1 <= K <= N, got {text!r}")
    return k, n


def _accepted(values: list[str]) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for v in values:
        student, sep, gid = v.rpartition(":")
        if not sep or not student or not gid:
            raise argparse.ArgumentTypeError(f"--accept-flagged expects STUDENT:GRADE_ID, got {v!r}")
        out.setdefault(student, set()).add(gid)
    return out


def _merge_main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="python -m course.grade merge",
                                description="Combine the result folders of several shards (--shard K/N) into one.")
    p.add_argument("folders", nargs="+", type=Path, help="result folders (each with a grades.json)")
    p.add_argument("--out", type=Path, default=Path("grades"), help="folder for the combined results")
    p.add_argument("--force", action="store_true", help="replace the results already in --out")
    args = p.parse_args(argv)
    try:
        results = merge_results(args.folders)
    except MergeConflict as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if any(Path(f).resolve() == args.out.resolve() for f in args.folders):
        print(f"error: --out {args.out} is one of the folders merged; choose a new folder", file=sys.stderr)
        return 2
    if (why := check_destination(args.out, force=args.force)):
        print(f"error: {why}. Nothing was written.", file=sys.stderr)
        return 2
    remove_stale(args.out)
    write_results(results, args.out)
    print(table(results))
    _write_report(results, args.out)
    print(f"\n{len(results)} submissions from {len(args.folders)} folders -> {args.out}/")
    return 0


def _write_report(results: list[dict], out: Path) -> Path | None:
    """``out/report.html`` and the terminal's summary of it; a failure to build it is a warning, not a lost run."""
    try:
        path, summary = write_report(results, out)
    except Exception as exc:  # noqa: BLE001 - the grades are written already: say so, keep them
        print(f"warning: the class report could not be written: {type(exc).__name__}: {exc}", file=sys.stderr)
        return None
    print("\n" + console_summary(summary))
    return path


def _report_main(argv: list[str]) -> int:
    """``python -m course.grade --report-only OUT``: rebuild ``OUT/report.html`` from ``OUT/grades.json``."""
    p = argparse.ArgumentParser(prog="python -m course.grade --report-only",
                                description="Rebuild OUT/report.html from OUT/grades.json, without grading again.")
    p.add_argument("--report-only", type=Path, required=True, metavar="OUT", help="the folder --out wrote")
    args = p.parse_args(argv)
    try:
        records = load_records(args.report_only)
    except ValueError as exc:
        print(f"error: --report-only: {exc}", file=sys.stderr)
        return 2
    report = _write_report(records, args.report_only)
    if report is None:
        return 1
    print(f"\nreport: {report}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit status (0 once everything was graded)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["merge"]:
        return _merge_main(argv[1:])
    if "--report-only" in argv:
        return _report_main(argv)
    p = argparse.ArgumentParser(
        prog="python -m course.grade",
        description="Grade submitted exercise notebooks: the student's cells run in a sandbox, the checks in the "
                    "grader; write grades.csv, grades.json and feedback/<student>.txt under --out. "
                    "`python -m course.grade merge DIR... --out OUT` combines shards; "
                    "`python -m course.grade --report-only OUT` rebuilds OUT/report.html from OUT/grades.json.")
    p.add_argument("paths", nargs="+", help="submitted notebooks, a student's folder, or a folder of student folders")
    p.add_argument("--out", type=Path, default=Path("grades"), help="folder for the results (default: grades/)")
    p.add_argument("--jobs", "-j", type=_positive_int, default=1, help="submissions graded in parallel (at least 1)")
    p.add_argument("--force", action="store_true", help="replace the results of an earlier run in --out")
    p.add_argument("--solutions", type=Path, default=None,
                   help="the instructor's notebooks (default: $COURSE_SOLUTIONS, else solutions/ of the checkout)")
    p.add_argument("--cell-timeout", type=_positive_seconds, default=DEFAULT_CELL_TIMEOUT, help="seconds per cell")
    p.add_argument("--total-timeout", type=_positive_seconds, default=DEFAULT_TOTAL_TIMEOUT,
                   help="seconds per submission")
    p.add_argument("--max-output", type=_positive_int, default=DEFAULT_MAX_OUTPUT,
                   help="characters of a submission's output kept (in the sandbox's log)")
    p.add_argument("--memory", type=_memory, default=sandbox.Limits.memory,
                   help="address space of each sandboxed process (default 3G)")
    p.add_argument("--seed", type=int, default=None, help="seed of the hidden tests' random inputs (default: fresh)")
    p.add_argument("--shard", type=_shard, default=None, metavar="K/N", help="grade only slice K of N of the students")
    p.add_argument("--accept-flagged", action="append", default=[], metavar="STUDENT:GRADE_ID",
                   help="grade a flagged answer normally, after review (repeatable)")
    p.add_argument("--no-cgroup", action="store_true",
                   help="no cgroup per sandbox: limits per process only, 'too slow' on the wall clock (results say so)")
    p.add_argument("--no-sandbox", action="store_true",
                   help="run student code without the sandbox (results are marked as not official)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show a progress bar (default: on a terminal, for more than one submission)")
    args = p.parse_args(argv)
    try:
        accepted = _accepted(args.accept_flagged)
    except argparse.ArgumentTypeError as exc:
        p.error(str(exc))
    solutions = find_solutions(args.solutions)
    try:
        load_sources(solutions)  # here, so that a wrong folder stops everything before a file is written
    except SolutionsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        subs = find_submissions(args.paths)
    except FileNotFoundError as exc:
        p.error(str(exc))
    for path, why in skipped():
        print(f"warning: not graded: {safe_name(_printable(str(path)))}: {why}", file=sys.stderr)
    if args.shard:
        subs = shard(subs, *args.shard)
    if not subs and not args.shard:
        p.error("no notebooks found")
    sandboxed = not args.no_sandbox
    if sandboxed and (why := sandbox.problem()) is not None:
        print(f"error: the sandbox cannot run here: {why}.\nNo grade was written. Grades computed without the "
              "sandbox are not official; to compute them anyway (marked as such), pass --no-sandbox.", file=sys.stderr)
        return 2
    if (why := check_destination(args.out, force=args.force)):
        print(f"error: {why}. Nothing was graded.", file=sys.stderr)
        return 2
    if not sandboxed:
        print("warning: --no-sandbox: student code runs unconfined; every result is marked NOT SANDBOXED.",
              file=sys.stderr)
    settings = Settings(cell_timeout=args.cell_timeout, total_timeout=args.total_timeout, max_output=args.max_output,
                        limits=sandbox.Limits(memory=args.memory,
                                              cpu_seconds=int(args.total_timeout) + 30),
                        sandboxed=sandboxed, seed=secrets.randbits(63) if args.seed is None else args.seed,
                        accepted=accepted, mpl_cache=font_cache() if sandboxed else None,
                        wall_slack=max(2.0, 2.0 * args.jobs / (os.cpu_count() or 1)), cgroups=not args.no_cgroup)
    if not args.no_cgroup and (why := cgroups.problem()) is not None:
        print(f"warning: no cgroup can be made here ({why}): a sandbox's CPU share and total memory are not "
              "enforced and 'too slow' is judged on the wall clock; every result says so.", file=sys.stderr)
    show = args.progress if args.progress is not None else (sys.stderr.isatty() and len(subs) > 1)
    bar = ProgressBar(len(subs), enabled=show)
    try:
        results = grade_many(subs, sources_dir=solutions, out=args.out, jobs=args.jobs, settings=settings,
                             progress=bar)
    finally:
        if settings.mpl_cache:
            shutil.rmtree(settings.mpl_cache, ignore_errors=True)
    print(table(results))
    report = _write_report(results, args.out)
    print(f"\nresults: {args.out / 'grades.csv'}, {args.out / 'grades.json'}, {args.out / 'feedback'}/"
          f"{f', {report}' if report else ''} (seed {settings.seed})")
    readable = [r for r in results if not any(n.startswith("refused") for n in r["notes"])]
    if readable and all(r["exercise"] is None for r in readable):
        print(f"error: none of the {len(readable)} submissions matches an exercise in {solutions} "
              "(is --solutions the right folder?)", file=sys.stderr)
        return 2
    return 0
