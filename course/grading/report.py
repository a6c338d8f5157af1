"""The instructor's class report: what the class got wrong, at a glance (``OUT/report.html``).

:func:`summarize` reads the grader's records (``grades.json``) and computes, per exercise:

- the score distribution (a histogram), and over the course;
- per question: the shares of students with full, partial and zero points, the hardest first;
- per question: the symptoms of the parts that failed, with how many students showed each.
  A symptom is the check's diagnosis (the text after ``"; "``, which is where a
  :class:`~course.exercises.assertions.Mistake` or :func:`~course.exercises.assertions.diagnose`
  message goes), or else the failure message with its numbers blanked out;
- item analysis: a question's difficulty (its mean score, 0 to 1) and discrimination (the
  correlation of its score with the rest of the exercise's, across students); a question whose
  discrimination is below :data:`LOW_DISCRIMINATION`, or undefined, is flagged;
- the submissions that did not run (not run, check errors, missing answers, notes) and the
  answers the provenance judgement flagged or forbade, listed apart;
- the run: seeds, whether it was sandboxed and under cgroups, the package's version.

:func:`render_html` makes one self-contained page of it (plots embedded as PNG, no remote
asset, every student-derived text escaped); :func:`console_summary` the terminal's short form.
``python -m course.grade ... --out OUT`` writes the page; ``python -m course.grade --report-only OUT``
rebuilds it from ``OUT/grades.json``.

>>> q = lambda gid, pts, mx, msg="": {"grade_id": gid, "points": pts, "max_points": mx, "status": "x",
...     "parts": [{"title": "t", "points": mx, "earned": pts, "passed": pts == mx, "message": msg}]}
>>> recs = [{"student": s, "exercise": "ex", "total": a + b, "max_total": 3.0, "notes": [], "seed": "1",
...          "questions": [q("a", a, 1.0, "" if a else "f(q) differs at index 1: expected 2, got 3; check a sign"),
...                        q("b", b, 2.0)]} for s, a, b in [("x", 1.0, 2.0), ("y", 0.0, 1.0), ("z", 0.0, 0.0)]]
>>> summary = summarize(recs)
>>> item = summary["exercises"]["ex"]["questions"][0]
>>> top = item["mistakes"][0]
>>> item["grade_id"], round(item["difficulty"], 3), round(item["zero"], 3), top["symptom"], top["students"]
('a', 0.333, 0.667, 'check a sign', 2)
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import re
from collections import Counter, defaultdict
from pathlib import Path

from course._files import write_atomic
from course.grading.results import safe_text

__all__ = ["summarize", "render_html", "console_summary", "write_report", "load_records", "LOW_DISCRIMINATION",
           "REPORT"]

REPORT = "report.html"
#: Below this item-rest correlation a question does not tell the stronger students from the weaker ones.
LOW_DISCRIMINATION = 0.2
#: Statuses of a question that did not run or could not be checked (told apart from wrong answers).
DID_NOT_RUN = ("not run", "check error")
#: Statuses given by the provenance judgement.
PROVENANCE = ("forbidden", "flagged")
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_ARRAY = re.compile(r"\[[^\[\]]*\]")
MAX_SYMPTOM = 300


def symptom(message: str) -> str:
    """The symptom a failed part's message names: its diagnosis after ``"; "``, else the message with its
    values blanked (``#``), so that one mistake made by many students counts as one.

    >>> symptom("f(q) differs at index 0: expected [1.0, 2.5], got [-1.0, -2.5]; it is the negative of the expected")
    'it is the negative of the expected'
    >>> symptom("errors[3] is 0.25, expected 0.5")
    'errors[#] is #, expected #'
    """
    text = " ".join(str(message).split())
    if "; " in text:
        text = text.rsplit("; ", 1)[1]
    else:
        text = _NUMBER.sub("#", _ARRAY.sub("[#]", text))
    return text[:MAX_SYMPTOM]


def _fraction(points, max_points) -> float:
    return float(points) / float(max_points) if max_points else 0.0


def _correlation(xs: list[float], ys: list[float]) -> float | None:
    """Pearson's r, or None when either side does not vary (or fewer than 3 students)."""
    n = len(xs)
    if n < 3:
        return None
    mx, my = sum(xs) / n, sum(ys) / n
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True))
    sxx = sum((x - mx) ** 2 for x in xs)
    syy = sum((y - my) ** 2 for y in ys)
    if sxx <= 1e-12 or syy <= 1e-12:
        return None
    return sxy / math.sqrt(sxx * syy)


def summarize(records: list[dict]) -> dict:
    """The numbers of the report, from the grader's records (see the module docstring)."""
    graded = [r for r in records if r.get("exercise")]
    by_exercise: dict[str, list[dict]] = defaultdict(list)
    for r in graded:
        by_exercise[r["exercise"]].append(r)
    anonymous = {name: f"student {k + 1}" for k, name in enumerate(sorted({str(r["student"]) for r in records}))}
    exercises = {}
    for ex in sorted(by_exercise):
        recs = by_exercise[ex]
        order = [q["grade_id"] for q in max(recs, key=lambda r: len(r["questions"]))["questions"]]
        questions = []
        for gid in order:
            rows = [(r, next((q for q in r["questions"] if q["grade_id"] == gid), None)) for r in recs]
            rows = [(r, q) for r, q in rows if q is not None]
            fractions = [_fraction(q["points"], q["max_points"]) for _, q in rows]
            rest = [_fraction(float(r["total"]) - float(q["points"]), float(r["max_total"]) - float(q["max_points"]))
                    for r, q in rows]
            students_by_symptom: dict[str, set[str]] = defaultdict(set)
            example: dict[str, tuple[str, str]] = {}
            for r, q in rows:
                for part in q.get("parts") or ():
                    if part.get("passed") or not part.get("message"):
                        continue
                    key = symptom(part["message"])
                    students_by_symptom[key].add(str(r["student"]))
                    example.setdefault(key, (anonymous[str(r["student"])], f"{part['title']}: {part['message']}"))
            mistakes = [{"symptom": key, "students": len(who), "who": sorted(who), "example_student": example[key][0],
                         "example": safe_text(example[key][1], limit=1000)}
                        for key, who in sorted(students_by_symptom.items(), key=lambda kv: (-len(kv[1]), kv[0]))]
            n = len(rows)
            full = sum(1 for f in fractions if f >= 1.0 - 1e-9)
            zero = sum(1 for f in fractions if f <= 1e-9)
            discrimination = _correlation(fractions, rest)
            questions.append({
                "grade_id": gid, "students": n, "max_points": float(rows[0][1]["max_points"]) if rows else 0.0,
                "difficulty": sum(fractions) / n if n else 0.0,
                "full": full / n if n else 0.0, "zero": zero / n if n else 0.0,
                "partial": (n - full - zero) / n if n else 0.0,
                "discrimination": discrimination,
                "low_discrimination": discrimination is None or discrimination < LOW_DISCRIMINATION,
                "mistakes": mistakes,
            })
        questions.sort(key=lambda q: (q["difficulty"], q["grade_id"]))
        exercises[ex] = {"students": len(recs), "max_total": float(recs[0]["max_total"]),
                         "scores": [_fraction(r["total"], r["max_total"]) for r in recs], "questions": questions}
    course_scores = defaultdict(lambda: [0.0, 0.0])
    for r in graded:
        course_scores[str(r["student"])][0] += float(r["total"])
        course_scores[str(r["student"])][1] += float(r["max_total"])
    did_not_run, provenance = [], []
    for r in records:
        who = {"student": anonymous[str(r["student"])], "student_name": str(r["student"]),
               "where": r.get("exercise") or Path(str(r.get("submission", ""))).name}
        for q in r.get("questions", ()):
            listed = did_not_run if q["status"] in DID_NOT_RUN else provenance if q["status"] in PROVENANCE else None
            if listed is not None:
                listed.append({**who, "question": q["grade_id"], "status": q["status"],
                               "why": safe_text(q.get("feedback", ""), limit=300)})
        if not r.get("exercise"):
            did_not_run.append({**who, "question": "", "status": "not graded",
                                "why": safe_text("; ".join(r.get("notes", ())), limit=300)})
    from course import __version__

    return {
        "exercises": exercises,
        "course_scores": sorted(_fraction(t, m) for t, m in course_scores.values()),
        "submissions": len(records), "students": len({str(r["student"]) for r in records}),
        "did_not_run": did_not_run, "provenance": provenance,
        "run": {"seeds": sorted({str(r.get("seed")) for r in records if r.get("seed") is not None}),
                "sandboxed": sorted({bool(r.get("sandboxed", False)) for r in records}),
                "cgroup": sorted({bool((r.get("resources") or {}).get("cgroup", False)) for r in records}),
                "version": __version__},
    }


# -- the page -----------------------------------------------------------------------------------------------------


def _png(fig) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=80)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def _histogram(scores: list[float], title: str) -> str:
    from matplotlib.figure import Figure  # no pyplot: no global state, no display

    fig = Figure(figsize=(4.2, 2.4))
    ax = fig.add_subplot()
    ax.hist([100 * s for s in scores], bins=[0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100.001], color="#4c78a8",
            edgecolor="white")
    ax.set(xlabel="score (%)", ylabel="students", title=title, xlim=(0, 100))
    fig.tight_layout()
    return _png(fig)


def _shares(questions: list[dict], title: str) -> str:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 0.45 * len(questions) + 1.0))
    ax = fig.add_subplot()
    names = [q["grade_id"] for q in questions][::-1]
    full = [100 * q["full"] for q in questions][::-1]
    part = [100 * q["partial"] for q in questions][::-1]
    zero = [100 * q["zero"] for q in questions][::-1]
    ax.barh(names, zero, color="#e45756", label="zero")
    ax.barh(names, part, left=zero, color="#f2b447", label="partial")
    ax.barh(names, full, left=[a + b for a, b in zip(zero, part, strict=True)], color="#54a24b", label="full")
    ax.set(xlabel="students (%)", xlim=(0, 100), title=title)
    ax.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    return _png(fig)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _e(text) -> str:
    return html.escape(safe_text(text))


_STYLE = """body{font-family:system-ui,sans-serif;margin:2em auto;max-width:60em;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:.25em .5em;text-align:left;
vertical-align:top}th{background:#f3f3f3}.flag{color:#b00}.num{text-align:right}img{max-width:100%}
details{margin:.2em 0}code,pre{font-size:.9em}pre{white-space:pre-wrap;background:#f7f7f7;padding:.5em}"""


def render_html(summary: dict) -> str:
    """One self-contained page (no script, no remote asset) of :func:`summarize`'s numbers."""
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           "<title>Class report</title>", f"<style>{_STYLE}</style></head><body>",
           "<h1>Class report</h1>",
           f"<p>{_count(summary['students'], 'student')}, {_count(summary['submissions'], 'submission')}, "
           f"{_count(len(summary['exercises']), 'exercise')}.</p>"]
    if summary["course_scores"]:
        plot = _histogram(summary["course_scores"], "over the course")
        out.append(f'<img alt="course scores" class="plot" src="{plot}">')
    hardest = sorted(((ex, q) for ex, e in summary["exercises"].items() for q in e["questions"]),
                     key=lambda eq: eq[1]["difficulty"])
    out.append("<h2>Hardest questions</h2><table><tr><th>exercise</th><th>question</th><th>mean score</th>"
               "<th>zero</th><th>top symptom</th></tr>")
    for ex, q in hardest[:10]:
        top = q["mistakes"][0] if q["mistakes"] else None
        out.append(f"<tr><td>{_e(ex)}</td><td>{_e(q['grade_id'])}</td><td class=num>{100 * q['difficulty']:.0f}%</td>"
                   f"<td class=num>{100 * q['zero']:.0f}%</td><td>"
                   + (f"{_e(top['symptom'])} ({top['students']})" if top else "") + "</td></tr>")
    out.append("</table>")
    for ex, e in summary["exercises"].items():
        out.append(f"<h2 id=\"{_e(ex)}\">{_e(ex)}</h2><p>{_count(e['students'], 'student')}, out of "
                   f"{e['max_total']:g} points.</p>")
        out.append(f'<img alt="{_e(ex)} scores" class="plot" src="{_histogram(e["scores"], ex)}"> '
                   f'<img alt="{_e(ex)} questions" class="plot" src="{_shares(e["questions"], "per question")}">')
        out.append("<table><tr><th>question</th><th>points</th><th>full</th><th>partial</th><th>zero</th>"
                   "<th>difficulty (mean)</th><th>discrimination</th></tr>")
        for q in e["questions"]:
            disc = "undefined" if q["discrimination"] is None else f"{q['discrimination']:.2f}"
            flag = ' class="flag"' if q["low_discrimination"] else ""
            out.append(f"<tr><td>{_e(q['grade_id'])}</td><td class=num>{q['max_points']:g}</td>"
                       f"<td class=num>{100 * q['full']:.0f}%</td><td class=num>{100 * q['partial']:.0f}%</td>"
                       f"<td class=num>{100 * q['zero']:.0f}%</td><td class=num>{q['difficulty']:.2f}</td>"
                       f"<td class=num{flag}>{disc}{' (does not discriminate)' if q['low_discrimination'] else ''}"
                       "</td></tr>")
        out.append("</table>")
        for q in e["questions"]:
            if not q["mistakes"]:
                continue
            out.append(f"<h3>{_e(ex)} / {_e(q['grade_id'])}: what failed</h3><table><tr><th>students</th>"
                       "<th>symptom</th><th>example</th></tr>")
            for m in q["mistakes"]:
                out.append(f"<tr><td class=num>{m['students']}</td><td>{_e(m['symptom'])}</td><td><details><summary>"
                           f"{_e(m['example_student'])}</summary><pre>{_e(m['example'])}</pre></details></td></tr>")
            out.append("</table>")
    for title, rows in (("Submissions that did not run", summary["did_not_run"]),
                        ("Flagged or forbidden answers (provenance)", summary["provenance"])):
        out.append(f"<h2>{title}</h2>")
        if not rows:
            out.append("<p>None.</p>")
            continue
        out.append("<table><tr><th>student</th><th>where</th><th>question</th><th>status</th><th>why</th></tr>")
        for row in rows:
            out.append(f"<tr><td>{_e(row['student_name'])}</td><td>{_e(row['where'])}</td><td>{_e(row['question'])}"
                       f"</td><td>{_e(row['status'])}</td><td><pre>{_e(row['why'])}</pre></td></tr>")
        out.append("</table>")
    run = summary["run"]
    out.append("<h2>The run</h2><p>"
               f"seed {_e(', '.join(run['seeds']) or 'unknown')}; sandboxed: {_e(run['sandboxed'])}; "
               f"cgroups: {_e(run['cgroup'])}; ik-course {_e(run['version'])}. Student names in the examples are "
               "replaced by numbers; the lists at the end name them, for follow-up.</p>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def console_summary(summary: dict, top: int = 5) -> str:
    """The hardest questions and the most common symptoms, as text for the terminal."""
    items = sorted(((ex, q) for ex, e in summary["exercises"].items() for q in e["questions"]),
                   key=lambda eq: eq[1]["difficulty"])
    lines = ["hardest questions (mean score):"]
    lines += [f"  {100 * q['difficulty']:3.0f}%  {ex} / {q['grade_id']}" for ex, q in items[:top]]
    mistakes = Counter()
    for ex, q in items:
        for m in q["mistakes"]:
            mistakes[(ex, q["grade_id"], m["symptom"])] = m["students"]
    if mistakes:
        lines.append("most common symptoms (students):")
        for (ex, gid, text), count in mistakes.most_common(top):
            lines.append(f"  {count:3d}  {ex} / {gid}: {safe_text(text, limit=100)}")
    return "\n".join(lines)


def load_records(out: Path) -> list[dict]:
    """The records of ``out/grades.json`` (a ``ValueError`` naming the file when it is not a grader's)."""
    path = Path(out) / "grades.json"
    try:
        records = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise ValueError(f"{path} does not exist: grade first, or give the folder --out wrote") from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} cannot be read as the grader's results: {exc}") from exc
    if not isinstance(records, list) or not all(isinstance(r, dict) and "student" in r and "questions" in r
                                                for r in records):
        raise ValueError(f"{path} is not the grader's results (a list of records with 'student' and 'questions')")
    return records


def write_report(records: list[dict], out: Path) -> tuple[Path, dict]:
    """Write ``out/report.html`` whole; return its path and the summary."""
    summary = summarize(records)
    path = Path(out) / REPORT
    write_atomic(path, render_html(summary))
    return path, summary
