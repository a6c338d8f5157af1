"""What a question can end in: the statuses, and the exceptions that carry an answer's failure from the
call to the report (raised by a backend's wrapped answer, caught by :class:`~course.exercises.checks.Question`).

>>> "forbidden" in STATUSES
True
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["RECORD_MIME", "STATUSES", "SELF_CHECK_NOTE", "StudentError", "StudentCallFailed",
    "NotImplementedByStudent", "ForbiddenUse", "AnswerMissing"]

#: MIME type of the record a check cell displays (kept for tools that read notebooks' outputs;
#: the official grade does not read it, see :mod:`course.grading.grader`).
RECORD_MIME = "application/vnd.course.grade+json"

#: Statuses a question can end in ("flagged": the grader found a suspicious construct in the
#: answer's source and gave 0 for the instructor to review).
STATUSES = ("passed", "partial", "failed", "not implemented", "missing", "forbidden", "flagged", "check error")

#: The line a self-check adds to its report.
SELF_CHECK_NOTE = ("self-check: the official grade is computed by your instructor, "
                   "with hidden tests on fresh random inputs")



# -- what a call to the student's code can end in (raised by a backend's wrapped answer) ----------


class StudentError(Exception):
    """The student's code raised (or timed out): ``description`` says what, ``call`` how it was called.

    ``exc_types``: the names of the exception's classes, most derived first (empty when the call
    did not raise, e.g. it timed out), so that :func:`expect_raises` works across the grader's
    process boundary.
    """

    def __init__(self, description: str, call: str, exc_types: Sequence[str] = ()):
        super().__init__(description)
        self.description = description
        self.call = call
        self.exc_types = tuple(exc_types)


class StudentCallFailed(StudentError):
    """A call of the student's code gave nothing to check (it timed out, killed the sandbox, returned what
    cannot be read, or was not made); ``description`` says which, as the rest of "``call`` ...".
    """


class NotImplementedByStudent(Exception):
    """The student's code (``where``: the function that raised) is still a ``NotImplementedError`` stub."""

    def __init__(self, where: str = ""):
        super().__init__(where)
        self.where = where


class ForbiddenUse(Exception):
    """The answer uses ``path``, an implementation it was asked to write (``reason`` says why it is not allowed)."""

    def __init__(self, path: str, reason: str = "forbidden", line: str = ""):
        super().__init__(path)
        self.path = path
        self.reason = reason  # "forbidden" (a listed or private implementation) or "flagged" (suspicious)
        self.line = line


class AnswerMissing(Exception):
    """The answer is not there (not defined, not run, or of the wrong kind); the message says which."""
