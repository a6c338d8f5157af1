"""No chapter is a wall of text: at most 1,600 words of prose each (issue 21).

Prose is what a student reads between the code: the markdown cells without their code
(fenced or inline), their mathematics (``$...$`` and ``$$...$$``), their tables, HTML tags
and link targets. A word is a run of letters or digits (with inner apostrophes and
hyphens), so "l'effecteur" and "two-link" count once.

Run ``python tests/test_chapter_prose.py`` to print every chapter's count.
"""

import re
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
CHAPTERS = sorted((ROOT / "notebooks").glob("[0-9][0-9]-*.ipynb"))
MOST_WORDS = 1600

_FENCED = re.compile(r"```.*?```", re.S)
_DISPLAY_MATH = re.compile(r"\$\$.*?\$\$", re.S)
_INLINE_MATH = re.compile(r"\$[^$]*\$")
_INLINE_CODE = re.compile(r"`[^`]*`")
_TAG = re.compile(r"<[^>]+>")
_LINK_TARGET = re.compile(r"\]\([^)]*\)")
_WORD = re.compile(r"[^\W_][\w'’-]*")


def prose_words(markdown: str) -> int:
    """Count the words a student reads in one markdown cell.

    >>> prose_words("The step $L = J^+ E$ is `pinv(J) @ E`, see [06](06-x.ipynb).")
    5
    """
    text = _FENCED.sub(" ", markdown)
    text = _DISPLAY_MATH.sub(" ", text)
    text = _INLINE_MATH.sub(" ", text)
    text = _INLINE_CODE.sub(" ", text)
    text = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("|"))
    text = _TAG.sub(" ", text)
    text = _LINK_TARGET.sub("]", text)
    return len(_WORD.findall(text))


def chapter_prose_words(path: Path) -> int:
    nb = nbformat.read(path, as_version=4)
    return sum(prose_words(cell.source) for cell in nb.cells if cell.cell_type == "markdown")


def test_the_counter_skips_code_maths_tables_and_links():
    cell = "Two words\n\n$$J^+ = V S^{-1} U^T$$\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n```python\nx = 1\n```\n[here](a.ipynb)"
    assert prose_words(cell) == 3
    assert prose_words("l'effecteur du two-link arm") == 4


def test_there_are_chapters_to_count():
    assert len(CHAPTERS) >= 14


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_no_chapter_is_a_wall_of_text(path):
    words = chapter_prose_words(path)
    assert words <= MOST_WORDS, f"{path.name}: {words} words of prose, more than {MOST_WORDS}: cut, or split the chapter"


if __name__ == "__main__":
    for chapter in CHAPTERS:
        print(f"{chapter_prose_words(chapter):5d}  {chapter.name}")
