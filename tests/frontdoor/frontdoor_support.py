"""Helpers of the front-door tests: a Jupyter environment of its own, a copy of the course, driving JupyterLab.

The browser, its command line, its skip-or-fail rule and the Jupyter env come from
``tests/browser_support.py``; the lab is :func:`course.lab.launch.start_lab`.
Chromium is driven from a thread of its own (:class:`BrowserThread`): Playwright's sync API
allows one instance per thread, and the session of tests/browser holds the main thread's.
"""

from __future__ import annotations

import re
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from course.lab import coursemap

from ..browser_support import (  # noqa: F401 (re-exported for the front-door tests)
    find_chromium,
    free_port,
    jupyter_env,
    launch_context,
    required,
    start_test_lab,
    unavailable,
)

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]


class BrowserThread:
    """A Chromium context owned by one worker thread; :meth:`run` calls a function there with a fresh page.

    A function that raises leaves a screenshot of its page in ``artifacts`` (the exception
    is then raised in the caller's thread).
    """

    def __init__(self, chromium: str, profile: Path, artifacts: Path):
        self.artifacts = artifacts
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="frontdoor-chromium")
        self._pool.submit(self._start, chromium, profile).result()

    def _start(self, chromium: str, profile: Path) -> None:
        from playwright.sync_api import sync_playwright

        self._playwright = sync_playwright().start()
        try:
            self._context = launch_context(self._playwright, chromium, profile)
        except Exception:
            self._playwright.stop()
            raise

    def run(self, name: str, fn, *args):
        """``fn(page, *args)`` in the browser's thread; its result, or its exception with a screenshot kept."""
        return self._pool.submit(self._call, name, fn, args).result()

    def _call(self, name, fn, args):
        page = self._context.new_page()
        try:
            return fn(page, *args)
        except BaseException:
            shot = self.artifacts / f"{re.sub(r'[^A-Za-z0-9_.-]+', '_', name)}.png"
            try:
                page.screenshot(path=str(shot), full_page=True)
                print(f"\nscreenshot of the failure: {shot}")
            except Exception as exc:  # the page may be gone; the failure itself is what matters
                print(f"\ncould not save a screenshot: {exc}")
            raise
        finally:
            page.close()

    def close(self) -> None:
        def stop():
            self._context.close()
            self._playwright.stop()

        self._pool.submit(stop).result()
        self._pool.shutdown()


def copy_course(source: Path, dest: Path) -> Path:
    """Copy the course's notebooks/ and exercises/ (what the lab serves) into ``dest``."""
    for folder in ("notebooks", "exercises"):
        shutil.copytree(source / folder, dest / folder, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    return dest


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


def click_through(page, server, root: Path) -> list[str]:
    """From ``/``: the map, a chapter, the next chapter, back to the map, an exercise, and its chapter.

    Checks on the way that the map links every chapter and exercise and that JupyterLab
    serves each; returns the paths opened, in order. Used by the launcher's browser test and
    the release's normal-user test, so both check the same walk.
    """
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
    for _ in range(150):  # JupyterLab resolves a rendered page's relative links after drawing it
        listed = linked_paths(panel)
        missing = sorted(set(chapters + exercises) - set(listed))
        if not missing:
            break
        page.wait_for_timeout(200)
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
