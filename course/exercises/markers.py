"""The markers of a solution notebook (nbgrader's), and the regions they enclose.

Shared by the generator (:mod:`course.exercises.generate`) and the student release
(:mod:`course.exercises.release`), which checks that no marked text is handed out.

>>> marked_regions("a\\n### BEGIN SOLUTION\\nb = 1\\n### END SOLUTION\\n", BEGIN_SOLUTION, END_SOLUTION)
[(1, 3)]
"""

from __future__ import annotations

__all__ = ["BEGIN_SOLUTION", "END_SOLUTION", "BEGIN_HIDDEN", "END_HIDDEN", "ANSWER_PROMPT", "AuthoringError",
           "marked_regions", "solution_regions", "nbgrader_meta"]

BEGIN_SOLUTION = "### BEGIN SOLUTION"
END_SOLUTION = "### END SOLUTION"
BEGIN_HIDDEN = "### BEGIN HIDDEN TESTS"
END_HIDDEN = "### END HIDDEN TESTS"
ANSWER_PROMPT = "YOUR ANSWER HERE"


class AuthoringError(ValueError):
    """A solution notebook breaks the authoring rules (unbalanced markers, bad metadata...)."""


def _marker(line: str, marker: str) -> bool:
    return line.strip() == marker


def marked_regions(source: str, begin: str, end: str) -> list[tuple[int, int]]:
    """Line index pairs ``(i_begin, i_end)`` of the marked regions; unbalanced markers raise."""
    out, start = [], None
    for i, line in enumerate(source.splitlines()):
        if _marker(line, begin):
            if start is not None:
                raise AuthoringError(f"line {i + 1}: {begin!r} inside another region")
            start = i
        elif _marker(line, end):
            if start is None:
                raise AuthoringError(f"line {i + 1}: {end!r} without {begin!r}")
            out.append((start, i))
            start = None
    if start is not None:
        raise AuthoringError(f"line {start + 1}: {begin!r} is never closed by {end!r}")
    return out


def solution_regions(source: str) -> list[str]:
    """The text inside each solution region (markers excluded).

    >>> solution_regions("a\\n### BEGIN SOLUTION\\nb = 1\\n### END SOLUTION\\n")
    ['b = 1']
    """
    lines = source.splitlines()
    return ["\n".join(lines[a + 1 : b]) for a, b in marked_regions(source, BEGIN_SOLUTION, END_SOLUTION)]


def nbgrader_meta(cell) -> dict:
    """The cell's nbgrader metadata (empty dict when it has none)."""
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return meta if isinstance(meta, dict) else {}
