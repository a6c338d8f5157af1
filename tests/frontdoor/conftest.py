"""Fixtures for the front-door tests: the course's own JupyterLab launcher, and Chromium as in tests/browser.

``browser`` is a Chromium driven from a thread of its own (see frontdoor_support.py), found
and launched as tests/browser does, with the same rule: skip where none is found, fail under
``COURSE_REQUIRE_BROWSER=1``. A failing browser step leaves a screenshot in
``artifacts_dir`` (``COURSE_ARTIFACTS``, default ``browser-artifacts`` under pytest's temp
dir). The lab is started with :func:`course.lab.launch.start_lab`, the function behind ``python -m
course.lab.launch``, on a temporary copy of the course (opening a notebook marks it dirty, and
autosave must not write into the repository).
"""

from __future__ import annotations

import pytest

from ..browser_support import artifacts_dir, chromium_path  # noqa: F401 (fixtures, used by name)
from .frontdoor_support import REPO, BrowserThread, copy_course, start_test_lab, unavailable


@pytest.fixture(scope="session")
def browser(chromium_path, artifacts_dir, tmp_path_factory):
    """Chromium in a thread of its own: ``browser.run(name, fn, *args)`` calls ``fn(page, *args)`` there."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        unavailable("the playwright Python package is not installed (pip install -e '.[test]')")
    try:
        b = BrowserThread(chromium_path, tmp_path_factory.mktemp("frontdoor-chromium"), artifacts_dir)
    except Exception as exc:  # a broken browser install is "no browser" for the skip logic
        unavailable(f"Chromium at {chromium_path} did not start: {exc}")
    try:
        yield b
    finally:
        b.close()


@pytest.fixture(scope="module")
def course_lab(tmp_path_factory, chromium_path):
    """``python -m course.lab``'s server on 127.0.0.1, a token and a free port, serving a copy of the course."""
    try:
        import jupyterlab  # noqa: F401
    except ImportError:
        unavailable("jupyterlab is not installed (pip install -e '.[test]')")
    tmp = tmp_path_factory.mktemp("frontdoor-lab")
    root = copy_course(REPO, tmp / "course")
    server = start_test_lab(root, tmp)
    try:
        yield server
    finally:
        server.stop()
