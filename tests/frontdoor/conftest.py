"""Fixtures for the front-door tests: the course's own JupyterLab launcher, and Chromium as in tests/browser.

The browser fixtures (``chromium_path``, ``browser_context``, ``page``, ``artifacts_dir``)
and the skip-or-fail rule (skip where no Chromium is found, fail under
``COURSE_REQUIRE_BROWSER=1``) are those of ``tests/browser/conftest.py``. The lab is
started with :func:`course.lab.start_lab`, the function behind ``python -m course.lab``, on
a temporary copy of the course (opening a notebook marks it dirty, and autosave must not
write into the repository).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from frontdoor_support import (
    REPO,
    browser_fixtures,
    click_link_to,
    copy_course,
    free_port,
    jupyter_env,
    linked_paths,
    open_document_path,
    unavailable,
    wait_for_document,
)

from course.lab import start_lab

# the browser fixtures, and the hook that lets `page` keep a screenshot of a failure, for this folder too
artifacts_dir = browser_fixtures.artifacts_dir
browser_context = browser_fixtures.browser_context
chromium_path = browser_fixtures.chromium_path
page = browser_fixtures.page
pytest_runtest_makereport = browser_fixtures.pytest_runtest_makereport


@pytest.fixture(scope="module")
def course_lab(tmp_path_factory, chromium_path):
    """``python -m course.lab``'s server on 127.0.0.1, a token and a free port, serving a copy of the course."""
    try:
        import jupyterlab  # noqa: F401
    except ImportError:
        unavailable("jupyterlab is not installed (pip install -e '.[test]')")
    tmp = tmp_path_factory.mktemp("frontdoor-lab")
    root = copy_course(REPO, tmp / "course")
    env = jupyter_env(tmp, pythonpath=os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p))
    try:
        server = start_lab(root, port=free_port(), token=os.urandom(16).hex(), env=env, log=tmp / "lab.log")
    except RuntimeError as exc:
        pytest.fail(str(exc), pytrace=False)
    try:
        yield server
    finally:
        server.stop()


@pytest.fixture
def click_through():
    """``click_through(page, server, root)``: from ``/``, the map, a chapter, the next one, an exercise and back.

    Returns the paths opened, in order. Shared by the launcher's browser test and the
    release's normal-user test, so both check the same walk.
    """
    from course import coursemap

    def walk(page, server, root: Path) -> list[str]:
        rel = lambda p: p.relative_to(root.resolve()).as_posix()  # noqa: E731
        chapters = [rel(p) for p in coursemap.chapters(root)]
        exercises = [rel(p) for p in coursemap.exercises(root)]
        assert len(chapters) >= 2 and exercises, f"the course at {root} has no chapters or exercises to click"
        exercise = exercises[0]
        chapter = exercise.replace("exercises/", "notebooks/")
        after = chapters[chapters.index(chapter) + 1]
        opened = []

        page.goto(f"{server.url}/?token={server.token}")  # what `python -m course.lab` opens
        panel = wait_for_document(page, "notebooks/index.ipynb")
        opened.append(open_document_path(page))
        listed = linked_paths(panel)
        missing = sorted(set(chapters + exercises) - set(listed))
        assert not missing, f"the map in JupyterLab does not link {missing}"
        for path in listed:  # every link leads to a file the server has (a 404 here is a dead link)
            r = page.request.get(f"{server.url}/api/contents/{path}?content=0&token={server.token}")
            assert r.status == 200, f"the map links {path}, which JupyterLab answers with {r.status}"

        for target in (chapter, after):  # the map to a chapter, then the chapter to the next one
            click_link_to(page, panel, target)
            panel = wait_for_document(page, target)
            opened.append(open_document_path(page))
        page.locator(".lm-DockPanel-tabBar .lm-TabBar-tab", has_text="index.ipynb").click()
        panel = wait_for_document(page, "notebooks/index.ipynb")
        click_link_to(page, panel, exercise)  # the map to an exercise, then the exercise to its chapter
        panel = wait_for_document(page, exercise)
        opened.append(open_document_path(page))
        click_link_to(page, panel, chapter)
        wait_for_document(page, chapter)
        opened.append(open_document_path(page))
        return opened

    return walk
