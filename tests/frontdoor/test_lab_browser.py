"""The course opened in a real Chromium: from ``/`` to the map, a chapter, the next chapter, an exercise and back.

The server is :func:`course.lab.start_lab` (the function behind ``python -m course.lab``)
on a copy of the course, run as the user running the tests (root under CI; the normal-user
case runs the student release's own command, in test_release.py).
"""

import pytest

from course import coursemap

pytestmark = pytest.mark.browser


def test_the_map_reaches_chapters_and_exercises_in_jupyterlab(course_lab, page, click_through):
    opened = click_through(page, course_lab, course_lab.root)
    exercise = coursemap.exercises(course_lab.root)[0].name
    chapters = [p.name for p in coursemap.chapters(course_lab.root)]
    after = chapters[chapters.index(exercise) + 1]
    assert opened == ["notebooks/index.ipynb", f"notebooks/{exercise}", f"notebooks/{after}",
                      f"exercises/{exercise}", f"notebooks/{exercise}"]
    tabs = {t.strip() for t in page.locator(".lm-DockPanel-tabBar .lm-TabBar-tab").all_inner_texts()}
    assert {"index.ipynb", exercise, after} <= tabs
