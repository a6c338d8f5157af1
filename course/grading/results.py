"""The grader's result files: ``grades.csv``, ``grades.json`` and ``feedback/<student>.txt``.

- Each file is written atomically (a temporary file, then a rename), after every graded
  submission, so a killed grader loses at most the submissions in flight.
- Student names map to distinct, safe file names that keep Unicode letters
  (:func:`feedback_names`): "Zoë" and "Zoé", "王伟" and "李娜" stay apart, and names that
  differ only by case or Unicode normalisation get a short suffix.
- CSV cells that a spreadsheet would run as a formula (starting with ``=``, ``+``, ``-``,
  ``@``, a tab or a carriage return) are escaped with a leading apostrophe.
- Every run replaces the previous run's feedback: the files the grader wrote are listed in
  ``.grader-files.json`` and the stale ones are removed (and only those).
- :func:`merge_results` combines the ``grades.json`` of several shards (``--shard K/N``).
- Every string is made safe before it is written (:func:`safe_text`, :func:`safe_record`): what a
  student's code says (an exception's message, a printed value) may hold lone surrogates, which
  no UTF-8 file can store, or terminal escapes; a student's name never holds a line break or a
  control character, so it cannot forge rows of the console table or of ``grades.csv``.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import re
import unicodedata
from pathlib import Path

from course._files import write_atomic

__all__ = ["feedback_names", "csv_cell", "safe_text", "safe_name", "safe_record", "write_results", "remove_stale",
           "merge_results", "table", "MergeConflict"]

MANIFEST = ".grader-files.json"
UNSANDBOXED = "NOT SANDBOXED: graded with --no-sandbox, so this is not an official grade."


class MergeConflict(ValueError):
    """Two result folders disagree about the same submission."""


_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")
_NAME_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")
#: The longest feedback text kept for one question (a flood of output is cut, not stored).
MAX_FEEDBACK = 20_000


def _escape(match: re.Match) -> str:
    return f"\\x{ord(match.group()):02x}"


def safe_text(text, *, limit: int | None = None) -> str:
    """``text`` as a string any UTF-8 file can hold, with control characters (not newlines or tabs) shown
    escaped, cut to ``limit`` characters.

    >>> safe_text("bad \\ud800 and \\x1b[31mred")
    'bad ? and \\\\x1b[31mred'
    """
    text = str(text).encode("utf-8", "replace").decode("utf-8")
    text = _CONTROL.sub(_escape, text)
    if limit is not None and len(text) > limit:
        text = text[: limit - 40] + f" ... [{len(text) - limit + 40} characters cut]"
    return text


def safe_name(name) -> str:
    """A student's name on one line: lone surrogates replaced, every control character shown escaped.

    >>> safe_name("eve\\nalice  10/10")
    'eve\\\\x0aalice  10/10'
    """
    return _NAME_CONTROL.sub(_escape, str(name).encode("utf-8", "replace").decode("utf-8"))


def safe_record(value, *, limit: int = MAX_FEEDBACK):
    """A result (dicts, lists, strings, numbers) with every string made safe (:func:`safe_text`), and
    long strings cut to ``limit``; names are made safe by :func:`safe_name` where they are read."""
    if isinstance(value, str):
        return safe_text(value, limit=limit)
    if isinstance(value, dict):
        return {safe_text(k, limit=200): safe_record(v, limit=limit) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [safe_record(v, limit=limit) for v in value]
    return value


def _safe(text: str) -> str:
    text = unicodedata.normalize("NFC", text)
    out = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text)
    out = out.strip("._ ")[:80]
    return out or "student"


def feedback_names(students) -> dict[str, str]:
    """Student name -> a distinct, safe file stem, stable for a given set of names.

    >>> names = feedback_names(["Zoë", "Zoé", "王伟", "李娜", "ann", "Ann", "../etc/passwd"])
    >>> names["Zoë"], names["Zoé"], names["王伟"], names["李娜"], names["../etc/passwd"]
    ('Zoë', 'Zoé', '王伟', '李娜', 'etc_passwd')
    >>> names["ann"] != names["Ann"] and names["ann"].lower() != names["Ann"].lower()
    True
    """
    students = sorted(set(students))
    base = {s: _safe(s) for s in students}
    groups: dict[str, list[str]] = {}
    for s in students:
        groups.setdefault(base[s].casefold(), []).append(s)
    out = {}
    for s in students:
        if len(groups[base[s].casefold()]) > 1:
            digest = hashlib.sha256(s.encode("utf-8", "surrogatepass")).hexdigest()[:8]
            out[s] = f"{base[s]}-{digest}"
        else:
            out[s] = base[s]
    return out


def csv_cell(value) -> str:
    """A CSV cell that no spreadsheet runs as a formula.

    >>> csv_cell("=HYPERLINK(1)"), csv_cell("-1"), csv_cell("alice")
    ("'=HYPERLINK(1)", "'-1", 'alice')
    """
    text = str(value)
    return "'" + text if text[:1] in ("=", "+", "-", "@", "\t", "\r") else text


def _key(r: dict) -> tuple:
    return (r["student"], r.get("exercise") or "", r["submission"])


def _feedback_text(student: str, rs: list[dict]) -> str:
    lines = [f"Feedback for {student}", ""]
    if any(not r.get("sandboxed", True) for r in rs):
        lines += [UNSANDBOXED, ""]
    for r in rs:
        lines.append(f"== {r['exercise'] or '?'} ({Path(r['submission']).name}): "
                     f"{r['total']:g}/{r['max_total']:g} points")
        lines.extend(f"  note: {n}" for n in r["notes"])
        lines.extend(q["feedback"] for q in r["questions"])
        lines.append("")
    return "\n".join(lines)


def _manifest(out: Path) -> list[str]:
    try:
        names = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    return [n for n in names if isinstance(n, str)] if isinstance(names, list) else []


def _delete(out: Path, names) -> None:
    for name in names:
        if "/" in name or "\\" in name or name.startswith("."):
            continue  # not a name this module writes
        path = out / "feedback" / name
        if path.is_file() and not path.is_symlink():
            path.unlink()


def remove_stale(out: Path) -> None:
    """Delete the feedback files the previous run wrote (listed in the manifest), and only those."""
    _delete(out, _manifest(out))
    if (out / MANIFEST).exists():
        write_atomic(out / MANIFEST, "[]\n")


def write_results(results: list[dict], out: Path, *, changed: set[str] | None = None) -> None:
    """grades.csv, grades.json and feedback files under ``out``, each atomically.

    ``changed``: the students whose feedback to (re)write (all when None); a student whose file
    name changed (a new classmate's name now collides with theirs) is rewritten too.
    """
    out.mkdir(parents=True, exist_ok=True)
    results = sorted((_safe_result(r) for r in results), key=_key)
    qids = []
    for r in results:
        for q in r["questions"]:
            if q["grade_id"] not in qids:
                qids.append(q["grade_id"])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["student", "exercise", "submission", "total", "max_total", *map(csv_cell, qids), "sandboxed"])
    for r in results:
        pts = {q["grade_id"]: q["points"] for q in r["questions"]}
        w.writerow([csv_cell(r["student"]), csv_cell(r["exercise"] or ""), csv_cell(r["submission"]),
                    f"{r['total']:g}", f"{r['max_total']:g}", *[(f"{pts[q]:g}" if q in pts else "") for q in qids],
                    "yes" if r.get("sandboxed", True) else "NO (--no-sandbox: not official)"])
    write_atomic(out / "grades.csv", buf.getvalue())
    write_atomic(out / "grades.json", json.dumps(results, indent=1, ensure_ascii=False) + "\n")
    by_student: dict[str, list[dict]] = {}
    for r in results:
        by_student.setdefault(r["student"], []).append(r)
    names = feedback_names(by_student)
    previous = set(_manifest(out))
    for student, rs in by_student.items():
        name = f"{names[student]}.txt"
        if changed is None or student in changed or name not in previous:
            write_atomic(out / "feedback" / name, _feedback_text(student, rs))
    current = {f"{names[s]}.txt" for s in by_student}
    _delete(out, previous - current)
    write_atomic(out / MANIFEST, json.dumps(sorted(current), ensure_ascii=False) + "\n")


def _safe_result(r: dict) -> dict:
    r = safe_record(r)
    r["student"] = safe_name(r["student"])
    return r


def merge_results(folders: list[Path]) -> list[dict]:
    """The results of several result folders (shards), each submission once.

    The same submission graded in two folders must have the same points and statuses;
    otherwise :class:`MergeConflict` says where.
    """
    merged: dict[tuple, tuple[dict, Path]] = {}
    for folder in folders:
        path = Path(folder) / "grades.json"
        try:
            results = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise MergeConflict(f"{path}: cannot read results ({exc})") from exc
        if not isinstance(results, list):
            raise MergeConflict(f"{path}: not a list of results")
        for r in results:
            key = _key(r)
            if key in merged:
                other, where = merged[key]
                if _grades(other) != _grades(r):
                    raise MergeConflict(f"conflicting results for {r['student']} ({Path(r['submission']).name}): "
                                        f"{where} says {other['total']:g}, {folder} says {r['total']:g}")
                continue
            merged[key] = (r, Path(folder))
    return [r for r, _ in merged.values()]


def _grades(r: dict) -> list:
    return [(q["grade_id"], q["points"], q["status"]) for q in r["questions"]] + [r["total"]]


def table(results: list[dict]) -> str:
    """The summary table printed at the end."""
    rows = [("student", "exercise", "points", "problems")]
    for r in sorted(results, key=lambda r: (r["student"], r["exercise"] or "")):
        bad = sorted({q["status"] for q in r["questions"] if q["status"] != "passed"})
        extra = (["note"] if r["notes"] else []) + ([] if r.get("sandboxed", True) else ["NOT SANDBOXED"])
        rows.append((safe_name(r["student"]), safe_name(r["exercise"] or "?"), f"{r['total']:g}/{r['max_total']:g}",
                     ", ".join(bad + extra)))
    widths = [max(len(row[k]) for row in rows) for k in range(4)]
    lines = ["  ".join(cell.ljust(wd) for cell, wd in zip(row, widths, strict=True)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * wd for wd in widths))
    return "\n".join(lines)
