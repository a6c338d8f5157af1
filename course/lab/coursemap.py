"""The course map: chapters, exercises and the links between them, read from the notebooks' markdown.

The map is ``notebooks/index.ipynb``; the order of its links is the reading order (a
chapter, then its exercise). The launcher's tests, the HTML build (previous/next links)
and the student release all read links here, with the json module alone (no Jupyter needed).

>>> import json, tempfile
>>> with tempfile.TemporaryDirectory() as d:
...     nb = Path(d) / "notebooks" / "index.ipynb"
...     nb.parent.mkdir()
...     links = "[one](01-a.ipynb#top), [ex](../exercises/01-a.ipynb)"
...     cell = {"cell_type": "markdown", "metadata": {}, "source": ["# Map\\n", links]}
...     _ = nb.write_text(json.dumps({"cells": [cell], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}))
...     title(nb), markdown_links(nb), [p.relative_to(Path(d).resolve()).as_posix() for p in notebook_links(nb)]
('Map', ['01-a.ipynb#top', '../exercises/01-a.ipynb'], ['notebooks/01-a.ipynb', 'exercises/01-a.ipynb'])
"""

from __future__ import annotations

import json
import re
from pathlib import Path

__all__ = ["INDEX", "markdown_links", "notebook_links", "title", "chapters", "exercises", "reading_order"]

INDEX = Path("notebooks") / "index.ipynb"
NUMBERED = "[0-9][0-9]-*.ipynb"

# [text](target), [text](<target with spaces>), [text](target "title"), not images; <a href="target"> in HTML
_MD_LINK = re.compile(r"(?<!!)\[[^\]]*\]\(\s*(?:<([^>]+)>|([^)\s]+))(?:\s+\"[^\"]*\")?\s*\)")
_HREF = re.compile(r"""<a\s[^>]*href=["']([^"']+)["']""", re.IGNORECASE)
_EXTERNAL = re.compile(r"^[a-z][a-z0-9+.-]*:", re.IGNORECASE)  # http:, https:, mailto:, file:, ...


def _cells(nb_path: Path) -> list[dict]:
    try:
        nb = json.loads(Path(nb_path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"nb_path: {nb_path} is not a readable notebook ({exc})") from None
    return nb.get("cells", [])


def _source(cell: dict) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def markdown_links(nb_path) -> list[str]:
    """Every link target in the notebook's markdown cells, in order (images excluded)."""
    found = []
    for cell in _cells(nb_path):
        if cell.get("cell_type") == "markdown":
            text = _source(cell)
            found_here = [m for rx in (_MD_LINK, _HREF) for m in rx.finditer(text)]
            spans = [(m.start(), next(g for g in m.groups() if g)) for m in found_here]
            found.extend(target for _, target in sorted(spans))
    return found


def notebook_links(nb_path) -> list[Path]:
    """The notebooks a notebook links to, resolved against its folder, in order, each once.

    Links to other sites, in-page anchors and files that are not notebooks are left out; a
    link to a notebook that does not exist is kept (so that a check can report it).
    """
    base = Path(nb_path).resolve().parent
    out: list[Path] = []
    for target in markdown_links(nb_path):
        path = target.split("#", 1)[0].split("?", 1)[0]
        if not path.endswith(".ipynb") or _EXTERNAL.match(path) or path.startswith("/"):
            continue
        resolved = (base / path).resolve()
        if resolved not in out:
            out.append(resolved)
    return out


def title(nb_path) -> str:
    """The notebook's title: its first markdown cell's H1, without markdown emphasis."""
    for cell in _cells(nb_path):
        if cell.get("cell_type") == "markdown":
            for line in _source(cell).splitlines():
                if line.startswith("# "):
                    return re.sub(r"[*_`]", "", line[2:]).strip()
            break
    return Path(nb_path).stem


def chapters(root) -> list[Path]:
    """The chapter notebooks ``notebooks/NN-*.ipynb`` under the course root, in order."""
    return sorted((Path(root).resolve() / "notebooks").glob(NUMBERED))


def exercises(root) -> list[Path]:
    """The exercise notebooks ``exercises/NN-*.ipynb`` under the course root, in order."""
    return sorted((Path(root).resolve() / "exercises").glob(NUMBERED))


def reading_order(root) -> list[Path]:
    """The notebooks in the order the map links them (existing ones inside the root only)."""
    root = Path(root).resolve()
    index = root / INDEX
    if not index.is_file():
        raise ValueError(f"root: {root} has no course map {INDEX}")
    return [p for p in notebook_links(index) if p.is_file() and p != index and root in p.parents]
