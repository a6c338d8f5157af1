"""Graded exercises: the checks inside them, the generator of ``exercises/`` and the student release.

The author API of an exercise notebook is importable from here (``from course.exercises import
Question, expect_close, fail, fmt``): :class:`~course.exercises.checks.Question` (parts, hidden
tests, the self-check) and the assertions of :mod:`course.exercises.assertions`. Beside them:
:mod:`~course.exercises.outcomes` (what a question can end in), :mod:`~course.exercises.forbid` and
:mod:`~course.exercises.callwatch` (what an answer may not call, judged before and while it runs),
:mod:`~course.exercises.generate` with :mod:`~course.exercises.markers` (``solutions/`` ->
``exercises/``) and :mod:`~course.exercises.release` (the student release). The command is
``python -m course.authoring``.
"""

from __future__ import annotations

from course.exercises.assertions import (
    CheckFailed,
    Mistake,
    describe_convergence,
    diagnose,
    distinct_mistakes,
    expect,
    expect_choice,
    expect_close,
    expect_number,
    expect_raises,
    expect_ranking,
    expect_shape,
    fail,
    fmt,
)
from course.exercises.checks import Points, Question
from course.exercises.outcomes import StudentError

__all__ = ["CheckFailed", "Mistake", "Points", "Question", "StudentError", "describe_convergence", "diagnose",
           "distinct_mistakes", "expect",
           "expect_choice", "expect_close", "expect_number", "expect_raises", "expect_ranking", "expect_shape", "fail",
           "fmt"]
