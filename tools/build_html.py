"""Render the whole course as HTML a student can read without running anything.

Usage: ``python tools/build_html.py [--out _build/html] [--jobs 2] [NOTEBOOK ...]``

Every chapter notebook (``notebooks/*.ipynb``, the course map ``index.ipynb`` included) is
executed top to bottom in a fresh kernel with nbclient and exported with nbconvert's HTML
exporter into ``OUT/NAME.html``; the course map becomes ``OUT/index.html``. The student
versions of the exercises (``exercises/*.ipynb``) are rendered as they are, without running
them (their answers are blank), into ``OUT/exercises/``. Links between notebooks are
rewritten to the HTML pages.

Execution works on an in-memory copy: nothing is ever written into ``notebooks/`` (the
output folder may not lie inside it), and a notebook that raises makes the build fail
with the notebook's name and the error. The output folder (``_build/`` by default) is not
committed.
"""

from __future__ import annotations

import argparse
import asyncio
import html
import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
EXERCISES = ROOT / "exercises"
DEFAULT_OUT = ROOT / "_build" / "html"

# href="../exercises/05-x.ipynb#frag" -> exercises/05-x.html#frag; href="05-x.ipynb" -> 05-x.html
_LINK = re.compile(r'href="(?P<dir>(?:\.\./)?(?:notebooks/|exercises/)?)(?P<name>[\w.-]+)\.ipynb(?P<frag>#[^"]*)?"')


@dataclass(frozen=True)
class Page:
    source: Path  # the notebook
    target: Path  # the HTML page, inside the output folder
    execute: bool
    seconds: float = 0.0


def _is_inside(path: Path, folder: Path) -> bool:
    try:
        path.resolve().relative_to(folder.resolve())
    except ValueError:
        return False
    return True


def _shown(path: Path, base: Path = ROOT) -> str:
    return str(path.relative_to(base)) if _is_inside(path, base) else str(path)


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
    instead of an empty placeholder that needs JavaScript from the network.

    >>> import nbformat
    >>> view = {"output_type": "display_data", "metadata": {},
    ...         "data": {"application/vnd.jupyter.widget-view+json": {"model_id": "box"}, "text/plain": "VBox()"}}
    >>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("interact(f)", outputs=[view])])
    >>> drawn = {"output_type": "stream", "name": "stdout", "text": "drawn"}
    >>> nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {
    ...     "box": {"model_name": "VBoxModel", "state": {"children": ["IPY_MODEL_out"]}},
    ...     "out": {"model_name": "OutputModel", "state": {"outputs": [drawn]}}}}}
    >>> flatten_widgets(nb)
    >>> [o.get("text") for o in nb.cells[0].outputs], "widgets" in nb.metadata
    (['drawn'], False)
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
        cell.outputs = outputs
    nb.metadata.pop("widgets", None)


def _render(page: Page, timeout: int) -> Page:
    """Execute (if asked) and export one notebook; runs in a worker process."""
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
    body, _ = HTMLExporter(template_name="lab").from_notebook_node(nb)
    body = rewrite_links(body, from_exercises=page.source.parent.name == "exercises")
    page.target.parent.mkdir(parents=True, exist_ok=True)
    page.target.write_text(body, encoding="utf-8")
    return Page(page.source, page.target, page.execute, seconds)


def plan(out: Path, notebooks: list[Path] | None = None, *, exercises: bool = True) -> list[Page]:
    """The pages to build: chapters executed, exercises rendered as they are."""
    chosen = sorted(NOTEBOOKS.glob("*.ipynb")) if notebooks is None else [Path(p).resolve() for p in notebooks]
    pages = [Page(nb, out / f"{nb.stem}.html", execute=True) for nb in chosen]
    if exercises:
        pages += [Page(nb, out / "exercises" / f"{nb.stem}.html", execute=False)
                  for nb in sorted(EXERCISES.glob("*.ipynb"))]
    return pages


def _fallback_index(pages: list[Page]) -> str:
    items = "\n".join(f'<li><a href="{p.target.name}">{html.escape(p.source.stem)}</a></li>'
                      for p in pages if p.execute)
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Inverse kinematics course</title>"
            f"</head><body><h1>Inverse kinematics course</h1><ul>\n{items}\n</ul></body></html>\n")


def build(out: Path = DEFAULT_OUT, notebooks: list[Path] | None = None, *, jobs: int = 2, timeout: int = 300,
          exercises: bool = True, log=print) -> list[Page]:
    """Build the HTML course into ``out``; returns the pages built (with execution seconds).

    Raises ``ValueError`` if ``out`` lies inside ``notebooks/`` and ``RuntimeError`` naming
    every notebook that failed to execute.
    """
    out = Path(out)
    if _is_inside(out, NOTEBOOKS):
        raise ValueError(f"out must not lie inside {NOTEBOOKS} (the build never writes there), got {out}")
    out.mkdir(parents=True, exist_ok=True)
    pages = plan(out, notebooks, exercises=exercises)
    built, failures = [], []
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = {pool.submit(_render, page, timeout): page for page in pages}
        for future, page in futures.items():
            try:
                done = future.result()
            except Exception as exc:  # reported with the notebook name, then raised
                failures.append(f"{page.source.name}: {type(exc).__name__}: {str(exc).strip()[-2000:]}")
                continue
            built.append(done)
            log(f"{_shown(done.source)} -> {_shown(done.target, out)}"
                + (f"  ({done.seconds:.1f} s)" if done.execute else "  (not executed)"))
    if failures:
        raise RuntimeError("these notebooks failed to build:\n" + "\n".join(failures))
    if not (out / "index.html").exists():
        (out / "index.html").write_text(_fallback_index(built), encoding="utf-8")
    log(f"built {len(built)} pages into {out} in {time.perf_counter() - start:.1f} s")
    return built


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
    except (ValueError, RuntimeError) as exc:
        print(exc, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
