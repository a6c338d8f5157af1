"""The links between notebooks, read from their markdown, work in JupyterLab rooted at the course.

JupyterLab (``python -m course.lab``) serves the course root, so a link works when it is
relative, stays inside the root and names a notebook that exists. The map links every
chapter and exercise, each chapter links the next, and each exercise links its chapter.
"""

from pathlib import Path

import pytest

from course.lab import coursemap

REPO = Path(__file__).resolve().parents[2]
INDEX = REPO / "notebooks" / "index.ipynb"
CHAPTERS = coursemap.chapters(REPO)
EXERCISES = coursemap.exercises(REPO)
NOTEBOOKS = [INDEX, *CHAPTERS, *EXERCISES]


def _rel(path: Path) -> str:
    return path.relative_to(REPO).as_posix()


def test_there_is_a_course_to_link():
    assert INDEX.is_file() and len(CHAPTERS) >= 2 and EXERCISES


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=_rel)
def test_every_link_to_a_notebook_is_relative_and_leads_to_one_in_the_course(nb):
    problems = []
    for target in coursemap.markdown_links(nb):
        path = target.split("#", 1)[0]
        if path.startswith("/") or path.lower().startswith("file:"):
            problems.append(f"{target}: absolute (JupyterLab resolves links against the notebook's folder)")
    for linked in coursemap.notebook_links(nb):
        if REPO not in linked.parents:
            problems.append(f"{linked}: outside the course root, which JupyterLab cannot open")
        elif not linked.is_file():
            problems.append(f"{_rel(linked)}: no such notebook")
        elif linked.parent.name == "solutions":
            problems.append(f"{_rel(linked)}: students do not get solutions/")
    assert not problems, f"{_rel(nb)}:\n" + "\n".join(problems)


def test_the_map_links_every_chapter_and_exercise():
    linked = set(coursemap.notebook_links(INDEX))
    missing = [_rel(p) for p in [*CHAPTERS, *EXERCISES] if p not in linked]
    assert not missing, f"the map does not link {missing}"


def test_the_reading_order_puts_each_exercise_after_its_chapter():
    order = coursemap.reading_order(REPO)
    for exercise in EXERCISES:
        chapter = REPO / "notebooks" / exercise.name
        assert order.index(chapter) < order.index(exercise), f"{_rel(exercise)} comes before its chapter in the map"


@pytest.mark.parametrize("chapter,after", list(zip(CHAPTERS[:-1], CHAPTERS[1:], strict=True)), ids=[p.stem for p in CHAPTERS[:-1]])
def test_each_chapter_links_the_next(chapter, after):
    assert after in coursemap.notebook_links(chapter), f"{_rel(chapter)} has no link to {_rel(after)}"


@pytest.mark.parametrize("exercise", EXERCISES, ids=lambda p: p.stem)
def test_each_exercise_links_its_chapter(exercise):
    chapter = REPO / "notebooks" / exercise.name
    assert chapter.is_file(), f"{_rel(exercise)} has no chapter of the same name"
    assert chapter in coursemap.notebook_links(exercise), f"{_rel(exercise)} has no link to {_rel(chapter)}"


def test_the_link_reader_sees_markdown_and_html_links_and_skips_images_and_sites(tmp_path):
    import nbformat

    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell('# T\n[a](01-a.ipynb) ![img](fig.png) <a href="../exercises/01-a.ipynb">b</a>'),
        nbformat.v4.new_code_cell("# [not](02-b.ipynb): code cells are not read"),
        nbformat.v4.new_markdown_cell("[c](https://example.org/x.ipynb) [d](<03 c.ipynb>) [e](#top) [a](01-a.ipynb)")])
    path = tmp_path / "notebooks" / "nb.ipynb"
    path.parent.mkdir()
    nbformat.write(nb, path)
    assert coursemap.markdown_links(path) == ["01-a.ipynb", "../exercises/01-a.ipynb", "https://example.org/x.ipynb",
                                              "03 c.ipynb", "#top", "01-a.ipynb"]
    assert [p.relative_to(tmp_path.resolve()).as_posix() for p in coursemap.notebook_links(path)] == [
        "notebooks/01-a.ipynb", "exercises/01-a.ipynb", "notebooks/03 c.ipynb"]
    assert coursemap.title(path) == "T"
