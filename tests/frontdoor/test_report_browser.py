"""The class report (``OUT/report.html``) in a real Chromium, opened from ``file://`` with the network cut off.

A small class (exercise 01: the solution three times, the blank exercise, every one-mistake answer of
``tests/mistakes/``) is graded by ``python -m course.grade``; its page must need nothing but itself, and its plots
must be real pictures (loaded, and more than one colour). The screenshot (``class-report.png`` in the artifacts
folder) is the one INSTRUCTORS.md shows.
"""

from __future__ import annotations

import os
import subprocess
import sys

import nbformat
import pytest

from ..test_report import MISTAKES, _submission
from .frontdoor_support import REPO

pytestmark = pytest.mark.browser
NOTEBOOK = "01-forward-kinematics"


@pytest.fixture(scope="module")
def report_page(tmp_path_factory):
    base = tmp_path_factory.mktemp("report-browser")
    plan = [(f"solution-{k}", None, False) for k in range(3)] + [("blank", None, True)]
    plan += [(m["name"], m, False) for m in MISTAKES[NOTEBOOK]]
    for student, edit, blank in plan:
        (base / "subs" / student).mkdir(parents=True)
        nbformat.write(_submission(NOTEBOOK, edit, blank), base / "subs" / student / f"{NOTEBOOK}.ipynb")
    proc = subprocess.run([sys.executable, "-m", "course.grade", str(base / "subs"), "--out", str(base / "out"),
                           "--jobs", "2", "--seed", "1"], capture_output=True, text=True, timeout=900,
                          env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert proc.returncode == 0, proc.stderr[-3000:]
    return base / "out" / "report.html"


def _read(page, path, shot):
    page.blocked = []

    def cut(route):
        if route.request.url.startswith(("file:", "data:")):
            route.continue_()
        else:
            page.blocked.append(route.request.url)
            route.abort()

    page.route("**/*", cut)
    page.set_viewport_size({"width": 1100, "height": 1400})
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    page.screenshot(path=str(shot), full_page=False)
    images = page.evaluate("""() => Array.from(document.images).map(img => {
        const c = document.createElement('canvas');
        c.width = img.naturalWidth; c.height = img.naturalHeight;
        const g = c.getContext('2d');
        if (!img.complete || !img.naturalWidth) return [false, 0, 0];
        g.drawImage(img, 0, 0);
        const d = g.getImageData(0, 0, c.width, c.height).data, colours = new Set();
        for (let i = 0; i < d.length; i += 4 * 97) colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
        return [true, img.naturalWidth, colours.size];
    })""")
    return {"images": images, "blocked": page.blocked, "title": page.title(),
            "tables": page.locator("table").count(), "h1": page.locator("h1").first.inner_text()}


def test_the_report_opens_offline_with_its_plots(report_page, browser, artifacts_dir, request):
    shot = artifacts_dir / "class-report.png"
    seen = browser.run(request.node.name, _read, report_page, shot)
    print(f"\nscreenshot: {shot}")
    assert shot.is_file()
    assert seen["blocked"] == [], f"the report asked the network for {seen['blocked']}"
    assert seen["h1"] == "Class report" and seen["tables"] >= 3
    assert len(seen["images"]) == 3, seen["images"]  # the course's histogram; the exercise's scores and shares
    for loaded, width, colours in seen["images"]:
        assert loaded and width > 100, seen["images"]
        assert colours >= 3, f"a blank plot: {seen['images']}"
