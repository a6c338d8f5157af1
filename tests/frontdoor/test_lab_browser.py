"""The course opened in a real Chromium: from ``/`` to the map, a chapter, the next chapter, an exercise and back.

The server is :func:`course.lab.launch.start_lab` (the function behind ``python -m course.lab``)
on a copy of the course, run as the user running the tests (root under CI; the normal-user
case runs the student release's own command, in test_release.py).
"""

import pytest

from course.lab import coursemap

from .frontdoor_support import click_through

pytestmark = pytest.mark.browser


def _walk_and_tabs(page, server):
    opened = click_through(page, server, server.root)
    return opened, {t.strip() for t in page.locator(".lm-DockPanel-tabBar .lm-TabBar-tab").all_inner_texts()}


def test_the_map_reaches_chapters_and_exercises_in_jupyterlab(course_lab, browser, request):
    opened, tabs = browser.run(request.node.name, _walk_and_tabs, course_lab)
    exercise = coursemap.exercises(course_lab.root)[0].name
    chapters = [p.name for p in coursemap.chapters(course_lab.root)]
    after = chapters[chapters.index(exercise) + 1]
    assert opened == ["notebooks/index.ipynb", f"notebooks/{exercise}", f"notebooks/{after}",
                      f"exercises/{exercise}", f"notebooks/{exercise}"]
    assert {"index.ipynb", exercise, after} <= tabs
