"""Render the whole course as HTML a student can read without running anything, offline.

Usage: ``python tools/build_html.py [--out _build/html] [--jobs 2] [NOTEBOOK ...]``
(needs ``pip install -e ".[html]"``; ``make html`` runs it).

Every chapter notebook (``notebooks/*.ipynb``, the course map ``index.ipynb`` included) is
executed top to bottom in a fresh kernel with nbclient and exported with nbconvert's HTML
exporter into ``OUT/NAME.html``; the course map becomes ``OUT/index.html``. The student
versions of the exercises (``exercises/*.ipynb``) are rendered as they are, without running
them (their answers are blank), into ``OUT/exercises/``. Links between notebooks are
rewritten to the HTML pages, and every page gets a bar with the previous and next page in
the map's order and a link back to the map.

Nothing is fetched from the network when a page is read: MathJax comes from the
``jupyter-server-mathjax`` package and is copied to ``OUT/mathjax/``, figures are embedded
in the pages, the widget and require.js scripts are left out (the pages hold no live
widget), and an animation's icon font is replaced by plain glyphs. An interactive output
(a playground, sliders) shows its static fallback with a note on how to run it live.

Execution works on an in-memory copy: nothing is ever written into the course's sources,
and a notebook that raises makes the build fail with the notebook's name and the error.

The output folder (``_build/html`` by default; ``_build/`` is not committed) is checked
before any notebook runs. It may not be the repository, a folder holding it, or lie in a
source folder (``course/``, ``notebooks/``, ``solutions/``, ``exercises/``, ``tests/``...);
it must be missing, empty, or a previous build: one with the file ``.course-html``, which
lists the files the build wrote, and nothing else in it. The pages are built in a folder
beside it, which then takes its place in one rename; a failed build leaves it as it was.
"""

from __future__ import annotations

import argparse
import asyncio
import html
import os
import re
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from course._files import CannotWrite, is_inside, publish_folder, stage_beside
from course.config import use_one_blas_thread
from course.lab import coursemap

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
EXERCISES = ROOT / "exercises"
DEFAULT_OUT = ROOT / "_build" / "html"
SOURCE_FOLDERS = ("course", "notebooks", "solutions", "exercises", "tests", "tools", "benchmarks", ".ci", ".git")
BUILD_MARK = ".course-html"  # in the output folder: the files this script wrote there

MATHJAX_DIR = "mathjax"  # inside the output folder
MATHJAX_SCRIPT = "MathJax.js?config=TeX-AMS-MML_HTMLorMML-full,Safe"
LIVE_NOTE = ("This output is interactive in JupyterLab; here it is a still picture. To use it live, run the course "
             "(<code>pip install -e \".[lab]\" &amp;&amp; python -m course.lab</code>, see the README) and run "
             "this notebook's cells.")

# The page template: nbconvert's "lab" page, with MathJax from the copy beside the pages (HTML-CSS output with
# the STIX web fonts, the only ones the package ships), no require.js, and the previous/next bar.
TEMPLATE = r"""{%- extends 'index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{%- block html_head_js_mathjax -%}
<script type="text/x-mathjax-config">
MathJax.Hub.Config({
  tex2jax: {inlineMath: [["$", "$"], ["\\(", "\\)"]], displayMath: [["$$", "$$"], ["\\[", "\\]"]],
            processEscapes: true, processEnvironments: true},
  TeX: {equationNumbers: {autoNumber: "AMS", useLabelIds: true}},
  "HTML-CSS": {availableFonts: [], preferredFont: null, webFont: "STIX-Web", imageFont: null},
  displayAlign: "center", messageStyle: "none", showMathMenu: false
});
</script>
<script src="{{ resources.mathjax_url }}"></script>
{%- endblock html_head_js_mathjax -%}
{%- block html_head_css -%}
<style>
.course-nav {display: flex; gap: 1.5em; justify-content: space-between; padding: 0.6em 1em; margin: 0.5em 0;
  border: 1px solid #ddd; border-radius: 4px; background: #f7f7f7; font-family: sans-serif; font-size: 0.95em}
.course-nav a {text-decoration: none} .course-nav-map {text-align: center} .course-nav-next {text-align: right}
.course-live-note {border-left: 4px solid #f0ad4e; background: #fcf8e3; padding: 0.4em 0.8em; font-family: sans-serif}
</style>
{%- endblock html_head_css -%}
{%- block body_header -%}{{ super() }}
{{ resources.course_nav }}
{%- endblock body_header -%}
{% block body_footer %}
{{ resources.course_nav }}
{{ super() }}
{% endblock body_footer %}
"""

# matplotlib's animation controls take their icons from a font on a CDN: plain glyphs instead, offline
_ICON_FONT = re.compile(r'<link[^>]*href="https?://[^"]*font-awesome[^"]*"[^>]*>')
_ICON_GLYPHS = ("<style>.fa{font-style:normal;display:inline-block;min-width:1em}"  # glyphs common fonts have
                ".fa-minus:before{content:'\\2212'}.fa-plus:before{content:'+'}"
                ".fa-fast-backward:before{content:'|\\25C0'}.fa-fast-forward:before{content:'\\25B6|'}"
                ".fa-step-backward:before{content:'\\25C1'}.fa-step-forward:before{content:'\\25B7'}"
                ".fa-play:before{content:'\\25B6'}.fa-pause:before{content:'||'}"
                ".fa-flip-horizontal{transform:scaleX(-1)}</style>")

# href="../exercises/05-x.ipynb#frag" -> exercises/05-x.html#frag; href="05-x.ipynb" -> 05-x.html
_LINK = re.compile(r'href="(?P<dir>(?:\.\./)?(?:notebooks/|exercises/)?)(?P<name>[\w.-]+)\.ipynb(?P<frag>#[^"]*)?"')


@dataclass(frozen=True)
class Page:
    source: Path  # the notebook
    target: Path  # the HTML page, inside the output folder
    execute: bool
    seconds: float = 0.0
    nav: str = ""  # the previous / map / next bar
    mathjax_url: str = f"{MATHJAX_DIR}/{MATHJAX_SCRIPT}"


def _shown(path: Path, base: Path = ROOT) -> str:
    return str(path.relative_to(base)) if is_inside(path, base) else str(path)


def rewrite_links(text: str, *, from_exercises: bool = False) -> str:
    """Point links to ``.ipynb`` notebooks at their HTML pages, as laid out in the output folder.

    >>> rewrite_links('<a href="01-forward-kinematics.ipynb">')
    '<a href="01-forward-kinematics.html">'
    >>> rewrite_links('<a href="../exercises/05-iterative-solver.ipynb#part-1">')
    '<a href="exercises/05-iterative-solver.html#part-1">'
    >>> rewrite_links('<a href="../notebooks/05-iterative-solver.ipynb">', from_exercises=True)
    '<a href="../05-iterative-solver.html">'
    """

    def repl(m: re.Match) -> str:
        folder = m["dir"].replace("../", "")
        name, frag = m["name"], m["frag"] or ""
        if from_exercises:  # pages in OUT/exercises/
            prefix = "" if folder in ("", "exercises/") else "../"
        else:  # pages in OUT/
            prefix = "exercises/" if folder == "exercises/" else ""
        return f'href="{prefix}{name}.html{frag}"'

    return _LINK.sub(repl, text)


def flatten_widgets(nb) -> None:
    """Make widget outputs readable without a kernel or a widget library: static outputs only.

    Interactive outputs (``interact`` sliders, ipympl canvases, playgrounds) live in widget
    models. A widget view whose ``Output`` widgets captured outputs (the figure an ``interact``
    drew) is replaced by those outputs; then the widget state is dropped, so that the exporter
    shows every other view's static fallback (an ipympl figure's image, a playground's image)
    instead of an empty placeholder that needs JavaScript from the network. Each interactive
    view but a plain ipympl figure is followed by a note on how to run it live.

    >>> import nbformat
    >>> view = {"output_type": "display_data", "metadata": {},
    ...         "data": {"application/vnd.jupyter.widget-view+json": {"model_id": "box"}, "text/plain": "VBox()"}}
    >>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("interact(f)", outputs=[view])])
    >>> drawn = {"output_type": "stream", "name": "stdout", "text": "drawn"}
    >>> nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {
    ...     "box": {"model_name": "VBoxModel", "state": {"children": ["IPY_MODEL_out"]}},
    ...     "out": {"model_name": "OutputModel", "state": {"outputs": [drawn]}}}}}
    >>> flatten_widgets(nb)
    >>> [o.get("text") for o in nb.cells[0].outputs[:1]], "widgets" in nb.metadata
    (['drawn'], False)
    >>> "python -m course.lab" in nb.cells[0].outputs[1].data["text/plain"]
    True
    """
    import nbformat

    state = nb.metadata.get("widgets", {}).get("application/vnd.jupyter.widget-state+json", {}).get("state", {})

    def captured(model_id, seen):
        model = state.get(model_id)
        if model is None or model_id in seen:
            return []
        seen.add(model_id)
        if model.get("model_name") == "OutputModel":
            return list(model.get("state", {}).get("outputs", []))
        children = model.get("state", {}).get("children", [])
        refs = [c[len("IPY_MODEL_"):] for c in children if isinstance(c, str) and c.startswith("IPY_MODEL_")]
        return [out for ref in refs for out in captured(ref, seen)]

    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        outputs = []
        for out in cell.outputs:
            view = out.get("data", {}).get("application/vnd.jupyter.widget-view+json", {})
            inner = captured(view["model_id"], set()) if view.get("model_id") else []
            # a view with captured outputs is replaced by them (its own fallback is a repr like "interactive(...)")
            outputs.extend([nbformat.from_dict(o) for o in inner] if inner else [out])
            model = state.get(view.get("model_id"), {}).get("model_name")
            if view and model != "MPLCanvasModel":  # a playground or sliders, not a plain ipympl figure
                outputs.append(nbformat.v4.new_output(
                    "display_data", data={"text/html": f'<div class="course-live-note">{LIVE_NOTE}</div>',
                                          "text/plain": LIVE_NOTE}))
        cell.outputs = outputs
    nb.metadata.pop("widgets", None)


def _render(page: Page, timeout: int) -> Page:
    """Execute (if asked) and export one notebook; runs in a worker process."""
    import jinja2
    import nbformat
    from nbclient import NotebookClient
    from nbconvert import HTMLExporter

    nb = nbformat.read(page.source, as_version=4)
    start = time.perf_counter()
    if page.execute:
        resources = {"metadata": {"path": str(page.source.parent)}}
        client = NotebookClient(nb, timeout=timeout, kernel_name="python3", resources=resources)
        asyncio.run(client.async_execute())  # a fresh event loop per notebook: no task left over between them
    seconds = time.perf_counter() - start
    flatten_widgets(nb)
    exporter = HTMLExporter(template_name="lab", template_file="course.html.j2",
                            extra_loaders=[jinja2.DictLoader({"course.html.j2": TEMPLATE})],
                            mathjax_url=page.mathjax_url)
    resources = {"course_nav": page.nav, "metadata": {"name": coursemap.title(page.source)}}
    body, _ = exporter.from_notebook_node(nb, resources=resources)
    body = offline_outputs(rewrite_links(body, from_exercises=page.source.parent.name == "exercises"))
    page.target.parent.mkdir(parents=True, exist_ok=True)
    page.target.write_text(body, encoding="utf-8")
    return Page(page.source, page.target, page.execute, seconds, page.nav, page.mathjax_url)


def offline_outputs(page: str) -> str:
    """Replace what outputs would fetch from the network (an animation's icon font) by local equivalents.

    >>> offline_outputs('<link href="https://cdn.example/font-awesome/4.4.0/css/font-awesome.min.css" rel="x"/>')[:7]
    '<style>'
    """
    return _ICON_FONT.sub(lambda _: _ICON_GLYPHS, page)


def plan(out: Path, notebooks: list[Path] | None = None, *, exercises: bool = True) -> list[Page]:
    """The pages to build (chapters executed, exercises rendered as they are), each with its navigation bar."""
    chosen = sorted(NOTEBOOKS.glob("*.ipynb")) if notebooks is None else [Path(p).resolve() for p in notebooks]
    sources = [(nb, out / f"{nb.stem}.html", True) for nb in chosen]
    if exercises:
        sources += [(nb, out / "exercises" / f"{nb.stem}.html", False) for nb in sorted(EXERCISES.glob("*.ipynb"))]
    targets = {src.resolve(): target for src, target, _ in sources}
    map_source = NOTEBOOKS / "index.ipynb"
    order = [p for p in coursemap.reading_order(ROOT) if p in targets] if map_source.exists() else []
    if map_source.resolve() in targets:
        order.insert(0, map_source.resolve())
    pages = []
    for src, target, execute in sources:
        up = "../" if target.parent != out else ""
        pages.append(Page(src, target, execute, nav=navigation(src.resolve(), order, targets, target.parent),
                          mathjax_url=f"{up}{MATHJAX_DIR}/{MATHJAX_SCRIPT}"))
    return pages


def navigation(source: Path, order: list[Path], targets: dict[Path, Path], here: Path) -> str:
    """The bar on a page: the previous and next pages in the map's order, and the map itself.

    A page the map does not link gets only the link to the map.
    """
    def link(path: Path, text: str, cls: str) -> str:
        href = Path(os.path.relpath(targets[path], here)).as_posix()
        return f'<a class="{cls}" href="{html.escape(href)}">{text}</a>'

    index = NOTEBOOKS.resolve() / "index.ipynb"
    parts = ['<span class="course-nav-prev"></span>', '<span class="course-nav-map"></span>',
             '<span class="course-nav-next"></span>']
    if source in order:
        i = order.index(source)
        if i > 0:
            parts[0] = link(order[i - 1], f"&larr; {html.escape(coursemap.title(order[i - 1]))}", "course-nav-prev")
        if i + 1 < len(order):
            parts[2] = link(order[i + 1], f"{html.escape(coursemap.title(order[i + 1]))} &rarr;", "course-nav-next")
    if index in targets and source != index:
        parts[1] = link(index, "Course map", "course-nav-map")
    return f'<nav class="course-nav">{"".join(parts)}</nav>'


def install_mathjax(out: Path) -> Path:
    """Copy MathJax from the jupyter-server-mathjax package into ``out/mathjax``; ``RuntimeError`` if missing."""
    try:
        import jupyter_server_mathjax
    except ImportError:
        raise RuntimeError("MathJax for the offline pages comes from the jupyter-server-mathjax package: "
                           'pip install -e ".[html]"') from None
    source = Path(jupyter_server_mathjax.__file__).parent / "static"
    if not (source / "MathJax.js").is_file():
        raise RuntimeError(f"jupyter-server-mathjax at {source} has no MathJax.js")
    target = out / MATHJAX_DIR
    shutil.copytree(source, target, dirs_exist_ok=True)
    return target


def _fallback_index(pages: list[Page]) -> str:
    items = "\n".join(f'<li><a href="{p.target.name}">{html.escape(p.source.stem)}</a></li>'
                      for p in pages if p.execute)
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Inverse kinematics course</title>"
            f"</head><body><h1>Inverse kinematics course</h1><ul>\n{items}\n</ul></body></html>\n")


def _files_under(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file() or p.is_symlink())


def check_out(out: Path) -> None:
    """``ValueError`` saying why ``out`` may not receive the build: a source folder, or someone else's files."""
    where, root = Path(out).resolve(), ROOT.resolve()
    if where == root or where in root.parents:
        raise ValueError(f"--out must not be the repository or hold it ({root}): use a folder outside it or "
                         f"under _build/, got {out}")
    for name in SOURCE_FOLDERS:
        if is_inside(where, root / name):
            raise ValueError(f"--out must not lie inside the course sources ({name}/; the build never writes there), "
                             f"got {out}")
    if where.exists() and not where.is_dir():
        raise ValueError(f"--out {out} is a file, not a folder")
    if not where.is_dir() or not any(where.iterdir()):
        return
    mark = where / BUILD_MARK
    if not mark.is_file():
        raise ValueError(f"--out {out} is not empty and was not written by tools/build_html.py (no {BUILD_MARK} "
                         "file in it); choose a new or empty folder, or delete it")
    written = {line for line in mark.read_text(encoding="utf-8").splitlines() if line and not line.startswith("#")}
    others = [f for f in _files_under(where) if f not in written and f != BUILD_MARK]
    if others:
        shown = ", ".join(others[:5]) + (f" and {len(others) - 5} more" if len(others) > 5 else "")
        raise ValueError(f"--out {out} holds files that tools/build_html.py did not write ({shown}): "
                         "move them away, or choose another folder")


def _write_mark(folder: Path) -> None:
    files = _files_under(folder)
    (folder / BUILD_MARK).write_text("# written by tools/build_html.py: a new build replaces this folder whole\n"
                                     + "".join(f"{f}\n" for f in files), encoding="utf-8")


def build(out: Path = DEFAULT_OUT, notebooks: list[Path] | None = None, *, jobs: int = 2, timeout: int = 300,
          exercises: bool = True, log=print) -> list[Page]:
    """Build the HTML course into ``out``; returns the pages built (with execution seconds).

    Raises, before any notebook runs, ``ValueError`` if ``out`` may not receive the build
    (:func:`check_out`) and ``OSError`` if it cannot be written; then ``RuntimeError`` naming
    every notebook that failed to execute (``out`` is then left as it was).
    """
    out = Path(out)
    check_out(out)
    try:
        stage = stage_beside(out.resolve())
    except CannotWrite as exc:
        raise CannotWrite(f"--out {out} cannot be written: {exc}") from None
    try:
        install_mathjax(stage)
        pages = plan(stage, notebooks, exercises=exercises)
        built, failures = [], []
        start = time.perf_counter()
        use_one_blas_thread()  # the kernels' (course.config.ONE_BLAS_THREAD)
        with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
            futures = {pool.submit(_render, page, timeout): page for page in pages}
            for future, page in futures.items():
                try:
                    done = future.result()
                except Exception as exc:  # reported with the notebook name, then raised
                    failures.append(f"{page.source.name}: {type(exc).__name__}: {str(exc).strip()[-2000:]}")
                    continue
                built.append(done)
                log(f"{_shown(done.source)} -> {_shown(done.target, stage)}"
                    + (f"  ({done.seconds:.1f} s)" if done.execute else "  (not executed)"))
        if failures:
            raise RuntimeError("these notebooks failed to build:\n" + "\n".join(failures))
        if not (stage / "index.html").exists():
            (stage / "index.html").write_text(_fallback_index(built), encoding="utf-8")
        _write_mark(stage)
        check_out(out)  # again: the build took minutes, someone may have put a file there meanwhile
        publish_folder(stage, out.resolve())
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    log(f"built {len(built)} pages into {out} in {time.perf_counter() - start:.1f} s")
    return [Page(p.source, out / p.target.relative_to(stage), p.execute, p.seconds, p.nav, p.mathjax_url)
            for p in built]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("notebooks", nargs="*", type=Path, help="chapters to build (default: notebooks/*.ipynb)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default: _build/html)")
    parser.add_argument("--jobs", type=int, default=2, help="notebooks executed at once (default: 2)")
    parser.add_argument("--timeout", type=int, default=300, help="seconds allowed per cell (default: 300)")
    parser.add_argument("--no-exercises", action="store_true", help="do not render exercises/")
    args = parser.parse_args(argv)
    try:
        build(args.out, args.notebooks or None, jobs=args.jobs, timeout=args.timeout,
              exercises=not args.no_exercises)
    except (ValueError, RuntimeError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
