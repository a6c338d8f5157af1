"""Fixtures for the real-browser tests: a JupyterLab on 127.0.0.1 and Debian's Chromium driven by Playwright.

- The lab serves a COPY of the notebook fixtures from a temp root (opening a notebook marks
  it dirty; autosave must not write into the repository), with its own config, runtime,
  IPython and matplotlib dirs, a random token and a free port. It is stopped with SIGTERM to
  the one process started here (it shuts its kernels down).
- Chromium is the system one (``/usr/bin/chromium``, or ``COURSE_CHROMIUM``); Playwright never
  downloads a browser. Where none is found the tests skip and say why, unless
  ``COURSE_REQUIRE_BROWSER=1`` (set by ``.ci/run``), where that is a failure.
- ``COURSE_WIDGET_BUSY=1`` starts the lab with the course command's ``--widget-busy`` (widget
  messages shown in the kernel indicator, Jupyter's default); the drag tests then do not
  check the indicator. It is for comparisons of latency, not for CI.
- A failing test leaves screenshots in ``COURSE_ARTIFACTS`` (default: a ``browser-artifacts``
  folder under pytest's temp dir), never in the repository.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest

from ..browser_support import (  # noqa: F401 (fixtures are used by name)
    CHROMIUM_ARGS,
    artifacts_dir,
    chromium_path,
    find_chromium,
    launch_context,
    start_test_lab,
    unavailable,
)

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
#: Run the lab as ``python -m course.lab --widget-busy`` (the kernel indicator shows widget messages):
#: for a comparison (``benchmarks/bench_interaction.py --compare``), not for CI.
WIDGET_BUSY = os.environ.get("COURSE_WIDGET_BUSY") == "1"


class Lab:
    """A running JupyterLab (a :class:`course.lab.launch.LabServer`): ``url`` (no trailing slash), ``token``, ``root``."""

    def __init__(self, server):
        self.server = server
        self.url, self.token, self.root, self.log, self.proc = server.url, server.token, server.root, server.log, server.proc

    def notebook_url(self, name: str) -> str:
        """The notebook alone in a fresh workspace of its own (no tabs restored from another test)."""
        workspace = "t" + os.urandom(4).hex()
        return f"{self.url}/lab/workspaces/{workspace}/tree/{name}?reset&token={self.token}"

    def log_tail(self, n: int = 40) -> str:
        return self.server.log_tail(n)


@pytest.fixture(scope="session")
def lab(chromium_path):
    """JupyterLab on 127.0.0.1 serving a temp copy of tests/browser/*.ipynb; stopped at the end."""
    try:
        import jupyterlab  # noqa: F401
    except ImportError:
        unavailable("jupyterlab is not installed (pip install -e '.[test]')")
    tmp = Path(tempfile.mkdtemp(prefix="course-lab-"))
    try:
        root = tmp / "root"
        root.mkdir()
        for nb in HERE.glob("*.ipynb"):
            shutil.copy(nb, root / nb.name)
        # the course command's own launcher (--allow-root only as root); COURSE_WIDGET_BUSY=1 is its --widget-busy
        server = start_test_lab(root, tmp, widget_busy=WIDGET_BUSY)
        try:
            yield Lab(server)
        finally:
            server.stop()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@pytest.fixture(scope="session")
def browser_context(chromium_path, tmp_path_factory):
    """A persistent Chromium context (Playwright refuses --user-data-dir in launch args)."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        unavailable("the playwright Python package is not installed (pip install -e '.[test]')")
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as p:
        try:
            context = launch_context(p, chromium_path, profile)
        except Exception as exc:  # a broken browser install is "no browser" for the skip logic
            unavailable(f"Chromium at {chromium_path} did not start: {exc}")
        try:
            yield context
        finally:
            context.close()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    setattr(item, f"rep_{rep.when}", rep)


@pytest.fixture
def page(request, browser_context, artifacts_dir):
    """A fresh page; on failure its screenshot (and console log) go to the artifacts folder."""
    pg = browser_context.new_page()
    console = []
    pg.on("console", lambda msg: console.append(f"{msg.type}: {msg.text}"))
    yield pg
    failed = any(getattr(request.node, f"rep_{when}", None) is not None and getattr(request.node, f"rep_{when}").failed
                 for when in ("setup", "call"))
    if failed:
        name = request.node.name.replace("/", "_")
        shot = artifacts_dir / f"{name}.png"
        try:
            pg.screenshot(path=str(shot), full_page=True)
            (artifacts_dir / f"{name}.console.txt").write_text("\n".join(console))
            print(f"\nscreenshot of the failure: {shot}")
        except Exception as exc:  # the page may be gone; the failure itself is what matters
            print(f"\ncould not save a screenshot: {exc}")
    pg.close()
