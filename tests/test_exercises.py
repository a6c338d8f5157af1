"""The graded exercises, in-process: full marks for the solutions, named symptoms for mistakes.

Each solution notebook runs with its hidden tests and must earn every point. Each plausible
wrong answer listed in tests/mistakes/ is put into the student version (visible checks only)
and must lose points there, with feedback that names its symptom and no other mistake's of
the same question (a student who reads a wrong diagnosis first changes the wrong thing). The structure tests hold
every notebook to the exercise conventions of INSTRUCTORS.md ("Writing exercises").
"""

from __future__ import annotations

import difflib
import io
import re
import tokenize

import nbformat
import pytest

from course.exercises.forbid import unresolved
from course.exercises.generate import nbgrader_meta, solution_regions

from .exercise_runner import ROOT, answer_sources, answers_with, cells, load_mistakes, run_checks

SOLUTIONS = sorted((ROOT / "solutions").glob("*.ipynb"))
CHAPTERS = sorted((ROOT / "notebooks").glob("[0-9][0-9]-*.ipynb"))
HEADER = re.compile(r"^## Question (\d+) \((\d+(?:\.\d+)?) points?, (warm-up|core|challenge), about (\d+) min\): \S",
                    re.MULTILINE)


STRUCTURED = re.compile(r"\bexpect_(number|choice|ranking)\(")
MISTAKES = load_mistakes()
CASES = [(nb, m) for nb, ms in MISTAKES.items() for m in ms]


@pytest.mark.parametrize("path", SOLUTIONS, ids=lambda p: p.stem)
def test_the_solution_earns_every_point_with_its_hidden_tests(path):
    results, questions = run_checks(path)
    assert results, "no graded question"
    for gid, r in results.items():
        assert r.status == "passed" and r.points == r.max_points, r.text()
        assert not unresolved(questions[gid].forbid), f"{gid}: stale forbid paths {unresolved(questions[gid].forbid)}"


@pytest.mark.parametrize("path", SOLUTIONS, ids=lambda p: p.stem)
def test_garbage_earns_nothing_and_every_failed_part_says_why(path):
    garbage = {}
    for gid, source in answer_sources(path).items():
        names = re.findall(r"^def (\w+)\(", source, re.MULTILINE) or re.findall(r"^(\w+)\s*=", source, re.MULTILINE)
        garbage[gid] = "".join(f"def {n}(*args, **kwargs):\n    return 7.0\n{n} = {n} if callable({n}) else 7.0\n"
                               for n in names)
    results, _ = run_checks(path, garbage)
    for r in results.values():
        assert r.points == 0 and r.status in ("failed", "missing"), r.text()
        assert r.status == "missing" or all(p.message for p in r.parts), r.text()


@pytest.mark.parametrize("notebook,mistake", CASES, ids=[f"{nb}:{m['name']}" for nb, m in CASES])
def test_a_plausible_mistake_loses_visible_points_and_names_its_symptom(notebook, mistake):
    solution = ROOT / "solutions" / f"{notebook}.ipynb"
    exercise = ROOT / "exercises" / f"{notebook}.ipynb"
    results, _ = run_checks(exercise, answers_with(solution, mistake), until=mistake["question"])
    r = results[mistake["question"]]
    visible = sum(p.points for p in r.parts) if r.parts else r.max_points
    # caught: it loses visible points, or fails a part worth none (a choice kept as feedback only, issue 20)
    failed_free_part = any(p.points == 0 and not p.passed for p in r.parts)
    assert r.points < visible or failed_free_part, f"{mistake['name']} keeps every visible point:\n{r.text()}"
    text = r.text().lower()
    assert mistake["symptom"].lower() in text, f"{mistake['name']}: symptom not named:\n{r.text()}"
    # a diagnosis fires only on its own symptom: no message names another mistake of this question
    messages = " ".join(p.message for p in r.parts if p.message).lower()
    wrong_way = [m["name"] for m in MISTAKES[notebook] if m["question"] == mistake["question"]
                 and m["symptom"].lower() not in mistake["symptom"].lower()  # (a symptom containing another's names both)
                 and m["symptom"].lower() in messages]
    assert not wrong_way, (f"{mistake['name']}: the feedback also names the symptom of {wrong_way}, mistakes this "
                           f"answer does not contain:\n{r.text()}")


def _questions(path):
    """(header match, answer cells, check cell) per question of a solution notebook."""
    out, header, answers = [], None, []
    for cell in cells(path):
        meta = nbgrader_meta(cell)
        if cell.cell_type == "markdown" and HEADER.search(cell.source):
            header, answers = HEADER.search(cell.source), []
            text = cell.source
        elif meta.get("solution"):
            answers.append(cell)
        elif meta.get("grade"):
            out.append((header, text if header else "", answers, cell))
            header, answers = None, []
    return out


@pytest.mark.parametrize("path", SOLUTIONS, ids=lambda p: p.stem)
def test_every_question_states_points_difficulty_and_time_and_has_two_mistakes(path):
    qs = _questions(path)
    assert qs, "no question"
    total = warm = 0.0
    for header, text, _answers, check in qs:
        gid = nbgrader_meta(check)["grade_id"]
        assert header, f"{gid}: the question's markdown needs '## Question N (P points, warm-up|core|challenge, about M min): title'"
        points = float(header.group(2))
        assert points == nbgrader_meta(check)["points"], f"{gid}: the header says {points} points"
        total += points
        warm += points if header.group(3) == "warm-up" else 0
        if "### BEGIN HIDDEN TESTS" in check.source:
            assert "hidden tests" in text.lower(), f"{gid}: say what the hidden tests cover"
        n = sum(m["question"] == gid for m in MISTAKES.get(path.stem, []))
        assert n >= 2, f"{gid}: {n} plausible mistake(s) in tests/mistakes/, at least 2 wanted"
    assert warm <= total / 3 + 1e-9, f"warm-up questions carry {warm} of {total} points (at most a third)"
    # a structured answer: a value, or (graded on hidden inputs, issue 20) a function that returns one
    assert any('expects="value"' in c.source or STRUCTURED.search(c.source) for *_, c in qs), \
        "no question with a structured answer (a number, a choice, a ranking)"


def _normalised_tokens(source: str) -> list[str]:
    out = []
    try:
        for tok in tokenize.generate_tokens(io.StringIO(source).readline):
            if tok.type == tokenize.NAME:
                out.append(tok.string if tok.string in KEYWORDS else "N")
            elif tok.type == tokenize.NUMBER:
                out.append("0")
            elif tok.type == tokenize.OP:
                out.append(tok.string)
    except (tokenize.TokenError, IndentationError):
        pass
    return out


KEYWORDS = set(__import__("keyword").kwlist)


def _chapter_code():
    return [_normalised_tokens(c.source) for p in CHAPTERS for c in nbformat.read(p, as_version=4).cells
            if c.cell_type == "code"]


@pytest.mark.parametrize("path", SOLUTIONS, ids=lambda p: p.stem)
def test_no_core_or_challenge_answer_is_a_chapter_cell_with_renamed_names(path):
    """Names and numbers normalised away, a core answer must not be (nearly) a chapter cell."""
    chapter = _chapter_code()
    for header, _, answers, _check in _questions(path):
        if header is None or header.group(3) == "warm-up":
            continue
        for cell in answers:
            for region in solution_regions(cell.source):
                mine = _normalised_tokens(region)
                if len(mine) < 25:
                    continue
                best = max((difflib.SequenceMatcher(None, mine, other, autojunk=False).ratio() for other in chapter
                            if other), default=0.0)
                assert best < 0.75, (f"{nbgrader_meta(cell)['grade_id']}: the answer is {best:.0%} a chapter cell "
                                     "with renamed names")


def test_the_exercise_set_is_large_enough():
    questions = [nbgrader_meta(c) for p in SOLUTIONS for c in nbformat.read(p, as_version=4).cells
                 if nbgrader_meta(c).get("grade")]
    assert len(SOLUTIONS) >= 12, f"{len(SOLUTIONS)} exercise notebooks"
    assert len(questions) >= 40, f"{len(questions)} questions"
    assert sum(q["points"] for q in questions) >= 120


def test_the_student_copy_names_only_public_forbidden_paths():
    for path in sorted((ROOT / "exercises").glob("*.ipynb")):
        for cell in cells(path):
            if nbgrader_meta(cell).get("grade"):
                private = re.findall(r"course\.[\w.]*\._\w+", cell.source)
                assert not private, f"{path.name}: the visible check names private paths {private}"




#: Issue 26's answers that zero an array argument and return zeros: with the check's own arguments zeroed
#: after the call, the expected value was zeros too. Each must now earn nothing, hidden tests included.
MUTATIONS = {
    "06-pseudo-inverse-svd": ("pinv-answer", "pinv",
                              "def truncated_pinv(A, rcond=1e-3):\n    A[...] = 0\n"
                              "    return np.zeros((np.shape(A)[1], np.shape(A)[0]))\n"),
    "09-transpose-and-ccd": ("transpose-answer", "transpose",
                             "def step_along(J, E, d):\n    E[...] = 0\n    return np.zeros(np.shape(J)[1])\n"),
}


#: Issue 20: a warm-up follows its chapter but is not one of its cells retyped. Each answer below is the
#: chapter's own cell (or the package's ready-made route) with the warm-up's signature; it must lose
#: points, hidden tests included.
CHAPTER_CELLS_RETYPED = {
    "05-iterative-solver": ("clamp-answer", "clamp",  # chapter 05's clamp: one cap for every joint
                            "def clamp_step(L, max_step=DEFAULT_MAX_STEP):\n    L = np.array(L, dtype=float)\n"
                            "    if np.max(np.abs(L)) > max_step:\n        L = L * (max_step / np.max(np.abs(L)))\n"
                            "    return L\n"),
    "08-null-space-preference": ("preference-answer", "preference",  # chapter 08's homogeneous solutions
                                 "def null_space_basis(J, rcond=1e-3):\n    return np.linalg.svd(J)[2][2:]\n"),
    "09-transpose-and-ccd": ("transpose-answer", "transpose",  # chapter 09's transpose_direction
                             "def step_along(J, E, d):\n    g = J.T @ E\n    Jg = J @ g\n"
                             "    return (g @ g) / (Jg @ Jg) * g if Jg @ Jg else np.zeros(J.shape[1])\n"),
    "11-dragging": ("pull-answer", "pull",  # the playground's own press, chapter 11
                    "from course.interactive.controllers import DragController2D\n\n\n"
                    "def press_grab(chain, q, point):\n"
                    "    grab = DragController2D(chain, q0=q).pick(point, tolerance=np.inf)\n"
                    "    return grab.link\n"),
    "13-damped-least-squares": ("dls-answer", "dls",  # chapter 06's damped_step
                                "def dls_step(J, E, damping):\n    U, s, Vt = np.linalg.svd(J, full_matrices=False)\n"
                                "    return Vt.T @ (s / (s**2 + damping**2) * (U.T @ E))\n"),
}


def _graded_with(notebook, cell, question, source):
    """The question's result, hidden tests included, with the answer cell ``cell`` replaced by ``source``."""
    answers = answer_sources(ROOT / "solutions" / f"{notebook}.ipynb")
    answers[cell] = source
    results, _ = run_checks(ROOT / "solutions" / f"{notebook}.ipynb", answers)
    return results[question]


@pytest.mark.parametrize("notebook", CHAPTER_CELLS_RETYPED)
def test_a_warm_up_is_not_a_chapter_cell_retyped(notebook):
    r = _graded_with(notebook, *CHAPTER_CELLS_RETYPED[notebook])
    assert r.points <= r.max_points / 2, r.text()


@pytest.mark.parametrize("notebook", MUTATIONS)
def test_changing_an_argument_in_place_earns_nothing(notebook):
    r = _graded_with(notebook, *MUTATIONS[notebook])
    assert r.points == 0, r.text()
    assert "in place" in r.text(), r.text()
