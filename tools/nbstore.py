"""Execute chapter notebooks in a fresh kernel and store only the outputs nbval compares.

Usage: ``python tools/nbstore.py notebooks/05-iterative-solver.ipynb [...]``

Cells marked ``# NBVAL_CHECK_OUTPUT`` (or tagged ``nbval-check-output``) keep their fresh
outputs; every other cell is stripped, as the style guide asks. Checked cells are numbered 1, 2, ...
(nbval needs an execution count on a cell whose output it compares); the others have none.
The file is replaced atomically, only after the whole notebook ran without error.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

from course._files import write_atomic


def is_checked(cell) -> bool:
    return "NBVAL_CHECK_OUTPUT" in cell.source or "nbval-check-output" in cell.metadata.get("tags", [])


def store(path: Path, timeout: int = 300) -> None:
    nb = nbformat.read(path, as_version=4)
    resources = {"metadata": {"path": str(path.parent)}}
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3", resources=resources)
    client.execute()
    count = 0
    for cell in nb.cells:
        cell.metadata.pop("execution", None)  # nbclient's wall-clock timestamps: noise in a diff
        if cell.cell_type != "code":
            continue
        if is_checked(cell):
            # nbval refuses a stored output on a cell with no execution count ("unrun reference cell").
            count += 1
            cell.execution_count = count
            for out in cell.outputs:
                if "execution_count" in out:
                    out["execution_count"] = count
        else:
            cell.execution_count = None
            cell.outputs = []
    nb.metadata.pop("widgets", None)
    write_atomic(path, nbformat.writes(nb) + "\n")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for arg in sys.argv[1:]:
        store(Path(arg))
        print(f"stored checked outputs of {arg}")
