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

import importlib

# name -> module (under course.exercises.), imported on first use so that the generator needs no numpy
_AUTHOR_API = {
    **dict.fromkeys(("Question", "Points"), "checks"),
    **dict.fromkeys(("CheckFailed", "Mistake", "describe_convergence", "diagnose", "expect", "expect_choice",
                     "expect_close", "expect_number", "expect_raises", "expect_ranking", "expect_shape", "fail",
                     "fmt"), "assertions"),
    **dict.fromkeys(("StudentError",), "outcomes"),
}
__all__ = sorted(_AUTHOR_API)


def __getattr__(name: str):
    module = _AUTHOR_API.get(name)
    if module is None:
        raise AttributeError(f"module 'course.exercises' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"course.exercises.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
