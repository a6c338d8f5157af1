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
from frontdoor_support import REPO

from course import coursemap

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


@pytest.fixture
def offline_page(browser_context):
    """A page whose every non-file request is aborted; ``page.blocked`` lists what was asked for."""
    blocked = []

    def cut(route):
        if route.request.url.startswith("file:"):
            route.continue_()
        else:
            blocked.append(route.request.url)
            route.abort()

    browser_context.route("**/*", cut)
    pg = browser_context.new_page()
    pg.blocked = blocked
    try:
        yield pg
    finally:
        pg.close()
        browser_context.unroute("**/*", cut)


def test_the_network_is_really_cut(offline_site, offline_page):
    offline_page.goto((offline_site / "index.html").as_uri())
    outcome = offline_page.evaluate("() => fetch('https://cdnjs.cloudflare.com/ajax/libs/mathjax/2.7.7/MathJax.js')"
                                    ".then(() => 'fetched', () => 'refused')")
    assert outcome == "refused" and any("cdnjs" in url for url in offline_page.blocked)


@pytest.mark.parametrize("name", PAGES)
def test_a_page_typesets_its_formulas_and_loads_its_figures_offline(offline_site, offline_page, artifacts_dir, name):
    page_path = offline_site / name
    offline_page.goto(page_path.as_uri())
    offline_page.wait_for_function(MATHJAX_IDLE, timeout=60_000)
    shot = artifacts_dir / f"html-offline-{name.replace('/', '-')}.png"
    offline_page.screenshot(path=str(shot), full_page=False)
    print(f"\nscreenshot: {shot}")

    typeset = offline_page.locator(".jp-RenderedMarkdown .MathJax, .jp-RenderedMarkdown .MathJax_Display").count()
    assert typeset >= 5, f"{name}: only {typeset} formulas typeset"
    assert offline_page.locator(".MathJax_Error, merror").count() == 0, f"{name}: MathJax reported errors"
    raw_tex = offline_page.evaluate(r"""() => Array.from(document.querySelectorAll('.jp-RenderedMarkdown'))
        .flatMap(e => e.innerText.match(/\$[^$\n]{1,60}\$|\\\(|\\\[/g) || [])""")
    assert raw_tex == [], f"{name}: TeX left untypeset: {raw_tex[:5]}"
    fonts = offline_page.evaluate("() => Array.from(document.fonts).filter(f => f.status === 'loaded')"
                                  ".map(f => f.family)")
    assert any(family.startswith("STIX") for family in fonts), f"{name}: MathJax's web fonts did not load: {fonts}"

    images = offline_page.evaluate("() => Array.from(document.images).map(i => [i.complete, i.naturalWidth])")
    if not name.startswith("exercises/"):  # exercises are rendered as they are, without outputs
        assert len(images) >= 2, f"{name}: {len(images)} images"
    assert all(done and width > 0 for done, width in images), f"{name}: images not loaded: {images}"
    assert offline_page.blocked == [], f"{name} asked the network for {offline_page.blocked}"


def test_the_bar_leads_to_the_next_page_in_the_map(offline_site, offline_page):
    offline_page.goto((offline_site / "05-iterative-solver.html").as_uri())
    bar = offline_page.locator("nav.course-nav").first
    next_title = coursemap.title(REPO / "exercises" / "05-iterative-solver.ipynb")
    assert next_title in bar.locator("a.course-nav-next").inner_text()
    bar.locator("a.course-nav-next").click()
    offline_page.wait_for_load_state()
    assert offline_page.url.endswith("/exercises/05-iterative-solver.html")
    assert offline_page.locator("h1").first.inner_text().startswith(next_title.split(":")[0])
