"""Helpers of the front-door tests: a Jupyter environment of its own, a copy of the course, driving JupyterLab.

The browser and its skip-or-fail rule come from ``tests/browser/conftest.py`` (loaded from
that file rather than written twice); the lab is :func:`course.lab.start_lab`.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

_spec = importlib.util.spec_from_file_location("_course_browser_fixtures", REPO / "tests" / "browser" / "conftest.py")
browser_fixtures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(browser_fixtures)

free_port = browser_fixtures._free_port
unavailable = browser_fixtures._unavailable  # skip, or fail under COURSE_REQUIRE_BROWSER=1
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
