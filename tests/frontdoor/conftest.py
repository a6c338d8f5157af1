"""Fixtures for the front-door tests: the course's own JupyterLab launcher, and Chromium as in tests/browser.

The browser fixtures (``chromium_path``, ``browser_context``, ``page``, ``artifacts_dir``)
and the skip-or-fail rule (skip where no Chromium is found, fail under
``COURSE_REQUIRE_BROWSER=1``) are those of ``tests/browser/conftest.py``, loaded from that
file rather than written twice. The lab is started with :func:`course.lab.start_lab`, the
function behind ``python -m course.lab``, on a temporary copy of the course (opening a
notebook marks it dirty, and autosave must not write into the repository).
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
from pathlib import Path

import pytest

from course.lab import start_lab

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

_spec = importlib.util.spec_from_file_location("_course_browser_fixtures", REPO / "tests" / "browser" / "conftest.py")
browser_fixtures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(browser_fixtures)

# the browser fixtures and the hook that lets `page` keep a screenshot of a failure, for this folder too
artifacts_dir = browser_fixtures.artifacts_dir
browser_context = browser_fixtures.browser_context
chromium_path = browser_fixtures.chromium_path
page = browser_fixtures.page
pytest_runtest_makereport = browser_fixtures.pytest_runtest_makereport
free_port = browser_fixtures._free_port
unavailable = browser_fixtures._unavailable
required = browser_fixtures._required


def jupyter_env(tmp: Path, *, pythonpath: str | None = None, home: Path | None = None) -> dict:
    """An environment whose Jupyter, IPython and matplotlib dirs are fresh folders under ``tmp``.

    The "Jupyter news" toast is disabled (it can cover what a test clicks). ``pythonpath``
    replaces PYTHONPATH (None removes it), ``home`` sets HOME.
    """
    env = dict(os.environ)
    for var, sub in (("JUPYTER_CONFIG_DIR", "config"), ("JUPYTER_RUNTIME_DIR", "runtime"),
                     ("JUPYTER_DATA_DIR", "data"), ("IPYTHONDIR", "ipython"), ("MPLCONFIGDIR", "mpl")):
        (tmp / sub).mkdir(parents=True, exist_ok=True)
        env[var] = str(tmp / sub)
    (tmp / "config" / "labconfig").mkdir(exist_ok=True)
    (tmp / "config" / "labconfig" / "page_config.json").write_text(
        json.dumps({"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": True}}))
    env.pop("MPLBACKEND", None)
    env.pop("PYTHONPATH", None)
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    if home is not None:
        env["HOME"] = str(home)
    return env


def copy_course(source: Path, dest: Path) -> Path:
    """Copy the course's notebooks/ and exercises/ (what the lab serves) into ``dest``."""
    for folder in ("notebooks", "exercises"):
        shutil.copytree(source / folder, dest / folder, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    return dest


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


# -- driving JupyterLab -----------------------------------------------------------------------------

CURRENT_TAB = "document.querySelector('.lm-DockPanel-tabBar .lm-TabBar-tab.lm-mod-current')"


def open_document_path(page) -> str:
    """The path of the document JupyterLab shows, read from its URL (``/lab/tree/<path>``)."""
    m = re.search(r"/lab/(?:workspaces/[^/]+/)?tree/([^?#]+)", page.url)
    return m.group(1) if m else ""


def wait_for_document(page, path: str, timeout: float = 60_000):
    """Wait until the current tab shows ``path`` with its markdown rendered; return a locator for its panel."""
    page.wait_for_function(
        f"p => decodeURIComponent(location.pathname).endsWith('/tree/' + p)"
        f" && ({CURRENT_TAB}?.title || '').includes('Path: ' + p)", arg=path, timeout=timeout)
    panel_id = page.evaluate(f"() => {CURRENT_TAB}.dataset.id")
    panel = page.locator(f"[id='{panel_id}']")
    panel.locator(".jp-RenderedMarkdown h1").first.wait_for(timeout=timeout)
    return panel


def click_link_to(page, panel, path: str) -> None:
    """Click, in ``panel``'s rendered markdown, the first link JupyterLab resolved to ``path``."""
    link = panel.locator(f".jp-RenderedMarkdown a[href*='/files/{path}']").first
    assert link.count() == 1, f"no link to {path} in {open_document_path(page)}"
    link.scroll_into_view_if_needed()
    link.click()


def linked_paths(panel) -> list[str]:
    """The notebooks (paths from the root) that the panel's rendered markdown links to, as JupyterLab resolved them."""
    hrefs = panel.locator(".jp-RenderedMarkdown a").evaluate_all("els => els.map(e => e.href)")
    found = []
    for href in hrefs:
        m = re.search(r"/files/([^?#]+\.ipynb)", href)
        if m and m.group(1) not in found:
            found.append(m.group(1))
    return found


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
