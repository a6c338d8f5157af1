"""The HTML rendering of the course (``make html`` = ``tools/build_html.py``) builds and holds real content.

The whole course is built once, with the same command line the Makefile uses, from a copy
of the course into a temporary folder (the copy's notebooks/ must come out unchanged); then
every chapter's page is checked for its title and its outputs, every link between pages is
followed, the previous/next bars follow the map, and nothing is loaded from the network
(MathJax is the copy beside the pages). A real browser with the network cut off opens
pages in tests/frontdoor/test_html_offline.py.
"""

import html
import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from course.lab import coursemap

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
SCRIPT = ROOT / "tools" / "build_html.py"

_spec = importlib.util.spec_from_file_location("build_html", SCRIPT)
build_html = importlib.util.module_from_spec(_spec)
sys.modules["build_html"] = build_html
_spec.loader.exec_module(build_html)

CHAPTERS = sorted(NOTEBOOKS.glob("[0-9][0-9]-*.ipynb"))
EXERCISES = sorted((ROOT / "exercises").glob("[0-9][0-9]-*.ipynb"))
PNG = re.compile(r'<img[^>]+src="data:image/png;base64,[A-Za-z0-9+/=]{200,}')
REMOTE = re.compile(r'<(?:script|img|link|iframe|source)\b[^>]*\b(?:src|href)="(?:https?:)?//[^"]*"')


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*") if p.is_file()}


def _title(nb_path: Path) -> str:
    first = nbformat.read(nb_path, as_version=4).cells[0]
    assert first.cell_type == "markdown" and first.source.lstrip().startswith("# "), f"{nb_path.name}: no H1 first"
    return coursemap.title(nb_path)


def _page(site: Path, nb_path: Path) -> Path:
    return site / ("exercises/" if nb_path.parent.name == "exercises" else "") / f"{nb_path.stem}.html"


def _h1s(page: str) -> list[str]:
    return [html.unescape(re.sub(r"<[^>]+>|¶", "", h)).strip() for h in re.findall(r"<h1[^>]*>(.*?)</h1>", page, re.S)]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """Build from a copy of the course (so that nothing else writes there meanwhile) into a temporary folder."""
    copy = tmp_path_factory.mktemp("course")
    for folder in ("notebooks", "exercises", "tools"):
        shutil.copytree(ROOT / folder, copy / folder, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    out = tmp_path_factory.mktemp("html")
    before = _snapshot(copy / "notebooks")
    proc = subprocess.run([sys.executable, str(copy / "tools" / SCRIPT.name), "--out", str(out), "--jobs", "2"],
                          cwd=copy, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, f"the HTML build failed:\n{proc.stdout}\n{proc.stderr[-4000:]}"
    assert _snapshot(copy / "notebooks") == before, "the HTML build changed files in notebooks/"
    return out


def test_there_are_chapters_to_build():
    assert CHAPTERS, "no chapter notebooks found in notebooks/"


@pytest.mark.parametrize("nb_path", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_chapter_page_has_title_and_rendered_outputs(site, nb_path):
    page_path = site / f"{nb_path.stem}.html"
    assert page_path.exists(), f"no page for {nb_path.name}"
    page = page_path.read_text(encoding="utf-8")
    assert _title(nb_path) in _h1s(page), f"{page_path.name}: H1 {_title(nb_path)!r} not found in {_h1s(page)}"
    outputs = re.findall(r'<div class="[^"]*\bjp-OutputArea-output\b[^"]*"', page)
    assert outputs, f"{page_path.name}: no executed output at all"
    assert PNG.search(page), f"{page_path.name}: no rendered figure"


def test_index_is_the_course_map_and_links_every_chapter(site):
    page = (site / "index.html").read_text(encoding="utf-8")
    assert _title(NOTEBOOKS / "index.ipynb") in _h1s(page)
    assert "chapters in the map" in page  # the checked output of the map's own consistency check
    hrefs = set(re.findall(r'href="([^"#]+\.html)', page))
    for nb_path in CHAPTERS:
        assert f"{nb_path.stem}.html" in hrefs, f"index.html does not link {nb_path.stem}.html"


def test_every_local_link_between_pages_resolves(site):
    pages = sorted(site.rglob("*.html"))
    assert len(pages) >= len(CHAPTERS) + 1
    broken = []
    for page_path in pages:
        for href in re.findall(r'href="([^"#:]+\.(?:html|ipynb))(?:#[^"]*)?"', page_path.read_text(encoding="utf-8")):
            if not (page_path.parent / href).resolve().exists():
                broken.append(f"{page_path.relative_to(site)} -> {href}")
    assert not broken, "broken links:\n" + "\n".join(broken)


def test_build_script_examples_hold():
    import doctest

    result = doctest.testmod(build_html, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 5 and result.failed == 0


def test_links_are_rewritten_to_pages():
    assert build_html.rewrite_links('href="02-analytic-solutions.ipynb"') == 'href="02-analytic-solutions.html"'
    assert build_html.rewrite_links('href="../exercises/05-x.ipynb#q1"') == 'href="exercises/05-x.html#q1"'
    assert build_html.rewrite_links('href="../notebooks/05-x.ipynb"', from_exercises=True) == 'href="../05-x.html"'
    assert build_html.rewrite_links('href="https://example.org/a.ipynb"') == 'href="https://example.org/a.ipynb"'


def test_build_refuses_to_write_into_notebooks():
    with pytest.raises(ValueError, match="must not lie inside"):
        build_html.build(NOTEBOOKS / "html", [], exercises=False)


def test_a_failing_notebook_fails_the_build(tmp_path):
    bad = tmp_path / "99-broken.ipynb"
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Broken"),
                                         nbformat.v4.new_code_cell("raise RuntimeError('boom')")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, bad)
    with pytest.raises(RuntimeError, match="99-broken.ipynb"):
        build_html.build(tmp_path / "out", [bad], exercises=False, jobs=1, log=lambda *_: None)


def test_every_page_loads_nothing_from_the_network_and_mathjax_from_beside_it(site):
    assert (site / "mathjax" / "MathJax.js").is_file(), "MathJax was not copied beside the pages"
    for page_path in sorted(site.rglob("*.html")):
        if "mathjax" in page_path.relative_to(site).parts:
            continue
        page = page_path.read_text(encoding="utf-8")
        remote = REMOTE.findall(page)
        assert not remote, f"{page_path.relative_to(site)} loads from the network: {remote[:3]}"
        scripts = re.findall(r'<script src="([^"]*MathJax\.js[^"]*)"', page)
        assert len(scripts) == 1, f"{page_path.name}: expected one MathJax script, found {scripts}"
        assert (page_path.parent / scripts[0].split("?")[0]).resolve().is_file(), scripts[0]
        assert "require.min.js" not in page


def _nav(page: str) -> dict:
    """The bar's links: {"prev": href, "map": href, "next": href}, those present."""
    bar = re.search(r'<nav class="course-nav">(.*?)</nav>', page, re.S)
    assert bar, "no previous/next bar"
    return dict(re.findall(r'<a class="course-nav-(\w+)" href="([^"]+)"', bar.group(1)))


def test_previous_and_next_follow_the_map(site):
    order = [NOTEBOOKS / "index.ipynb", *coursemap.reading_order(ROOT)]
    assert set(CHAPTERS + EXERCISES) <= set(order)
    pages = [_page(site, nb) for nb in order]
    for i, page_path in enumerate(pages):
        nav = _nav(page_path.read_text(encoding="utf-8"))
        where = page_path.relative_to(site)
        if i > 0:
            assert (page_path.parent / nav["prev"]).resolve() == pages[i - 1].resolve(), f"{where}: previous"
        else:
            assert "prev" not in nav and "map" not in nav, f"{where}: the map is first"
        if i + 1 < len(pages):
            assert (page_path.parent / nav["next"]).resolve() == pages[i + 1].resolve(), f"{where}: next"
        else:
            assert "next" not in nav, f"{where}: the last page has no next"
        if i > 0:
            assert (page_path.parent / nav["map"]).resolve() == (site / "index.html").resolve(), f"{where}: map"


def test_playgrounds_show_their_picture_and_how_to_run_them_live(site):
    with_playground = [nb for nb in CHAPTERS if any(
        c.cell_type == "code" and re.search(r"\bPlayground(3D)?\(", c.source)
        for c in nbformat.read(nb, as_version=4).cells)]
    assert with_playground, "no chapter has a playground to check"
    for nb in with_playground:
        page = _page(site, nb).read_text(encoding="utf-8")
        notes = [m.end() for m in re.finditer(r'<div class="course-live-note">', page)]
        assert notes, f"{nb.name}: no note on how to run the playground live"
        assert "python -m course.lab" in page
        for end in notes:  # the still picture is in the same cell, before the note
            cell = page[page.rfind('<div class="jp-Cell ', 0, end):end]
            assert PNG.search(cell), f"{nb.name}: a live note without a picture before it"


def test_the_offline_helpers_hold():
    glyphs = build_html.offline_outputs('<link href="https://x.org/font-awesome/4.4.0/css/font-awesome.min.css"/>')
    assert "font-awesome" not in glyphs and ".fa-play:before" in glyphs
    assert build_html.offline_outputs("<p>plain</p>") == "<p>plain</p>"
