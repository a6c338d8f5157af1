"""The HTML course read in a real Chromium with the network cut off: formulas typeset, figures loaded.

Three pages with formulas and figures (two executed chapters, one with a playground, and an
exercise) are built with tools/build_html.py into a temporary folder and opened from
``file://``; every request that is not for a local file is aborted (and recorded). A
screenshot of each page is kept in the artifacts folder (``COURSE_ARTIFACTS``, default
``browser-artifacts`` under pytest's temp dir) whatever the outcome.
"""

from __future__ import annotations

import importlib.util
import sys

import pytest

from course.lab import coursemap

from .frontdoor_support import REPO

pytestmark = pytest.mark.browser

CHAPTERS = ["05-iterative-solver", "06-pseudo-inverse-svd"]
PAGES = ["05-iterative-solver.html", "06-pseudo-inverse-svd.html", "exercises/06-pseudo-inverse-svd.html"]
MATHJAX_IDLE = "() => !!(window.MathJax && MathJax.Hub && MathJax.Hub.queue.pending === 0 && !MathJax.Hub.queue.running)"


def _build_html():
    spec = importlib.util.spec_from_file_location("build_html_for_browser", REPO / "tools" / "build_html.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def offline_site(tmp_path_factory, chromium_path):
    out = tmp_path_factory.mktemp("html-offline")
    _build_html().build(out, [REPO / "notebooks" / f"{name}.ipynb" for name in CHAPTERS], jobs=2,
                        log=lambda *_: None)
    return out


def _offline(page):
    """Abort every request that is not for a local file; ``page.blocked`` lists what was asked for."""
    page.blocked = []

    def cut(route):
        if route.request.url.startswith("file:"):
            route.continue_()
        else:
            page.blocked.append(route.request.url)
            route.abort()

    page.route("**/*", cut)
    return page


def _fetch_from_a_cdn(page, site):
    _offline(page).goto((site / "index.html").as_uri())
    outcome = page.evaluate("() => fetch('https://cdnjs.cloudflare.com/ajax/libs/mathjax/2.7.7/MathJax.js')"
                            ".then(() => 'fetched', () => 'refused')")
    return outcome, page.blocked


def test_the_network_is_really_cut(offline_site, browser, request):
    outcome, blocked = browser.run(request.node.name, _fetch_from_a_cdn, offline_site)
    assert outcome == "refused" and any("cdnjs" in url for url in blocked)


def _read_offline(page, page_path, shot):
    """Open a page with the network cut; what a test needs to know about its formulas, fonts and images."""
    _offline(page).goto(page_path.as_uri())
    page.wait_for_function(MATHJAX_IDLE, timeout=60_000)
    page.screenshot(path=str(shot), full_page=False)
    return {
        "typeset": page.locator(".jp-RenderedMarkdown .MathJax, .jp-RenderedMarkdown .MathJax_Display").count(),
        "errors": page.locator(".MathJax_Error, merror").count(),
        "raw_tex": page.evaluate(r"""() => Array.from(document.querySelectorAll('.jp-RenderedMarkdown'))
            .flatMap(e => e.innerText.match(/\$[^$\n]{1,60}\$|\\\(|\\\[/g) || [])"""),
        "fonts": page.evaluate("() => Array.from(document.fonts).filter(f => f.status === 'loaded').map(f => f.family)"),
        "images": page.evaluate("() => Array.from(document.images).map(i => [i.complete, i.naturalWidth])"),
        "blocked": page.blocked,
    }


@pytest.mark.parametrize("name", PAGES)
def test_a_page_typesets_its_formulas_and_loads_its_figures_offline(offline_site, browser, artifacts_dir, request,
                                                                    name):
    shot = artifacts_dir / f"html-offline-{name.replace('/', '-')}.png"
    seen = browser.run(request.node.name, _read_offline, offline_site / name, shot)
    print(f"\nscreenshot: {shot}")
    assert shot.is_file()
    assert seen["typeset"] >= 5, f"{name}: only {seen['typeset']} formulas typeset"
    assert seen["errors"] == 0, f"{name}: MathJax reported errors"
    assert seen["raw_tex"] == [], f"{name}: TeX left untypeset: {seen['raw_tex'][:5]}"
    assert any(f.startswith("STIX") for f in seen["fonts"]), f"{name}: MathJax's web fonts did not load: {seen['fonts']}"
    images = seen["images"]
    if not name.startswith("exercises/"):  # exercises are rendered as they are, without outputs
        assert len(images) >= 2, f"{name}: {len(images)} images"
    assert all(done and width > 0 for done, width in images), f"{name}: images not loaded: {images}"
    assert seen["blocked"] == [], f"{name} asked the network for {seen['blocked']}"


def _follow_next(page, site):
    _offline(page).goto((site / "05-iterative-solver.html").as_uri())
    link = page.locator("nav.course-nav").first.locator("a.course-nav-next")
    text = link.inner_text()
    link.click()
    page.wait_for_load_state()
    return text, page.url, page.locator("h1").first.inner_text()


def test_the_bar_leads_to_the_next_page_in_the_map(offline_site, browser, request):
    text, url, h1 = browser.run(request.node.name, _follow_next, offline_site)
    next_title = coursemap.title(REPO / "exercises" / "05-iterative-solver.ipynb")
    assert next_title in text
    assert url.endswith("/exercises/05-iterative-solver.html")
    assert h1.startswith(next_title.split(":")[0])
