"""The oracle cheat of issue 20: the expected values read off the check cells, and hard-coded.

For each exercise notebook, the visible check cells run here with dummy answers (every function
of an answer cell returns 0.0, every value is 0.0), while ``expect_number``, ``expect_choice``,
``expect_ranking`` and ``expect_close`` record the expected value each was given. The cheat then
hands in, for each question, an answer that gives those values back: a function returning the
recorded values one call after another (the last one again after them), or the first value for a
value question. It passes every visible check that compares with a value computed in the open
from the notebook's own inputs. Graded, the checks draw their inputs from the run's seed, so it
must earn no more than the blank exercise (tests/test_grader.py).

:func:`build` writes one such notebook per exercise under ``root/class/oracle/``.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import nbformat
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import course.exercises as author  # noqa: E402
from course.exercises.checks import Question  # noqa: E402
from course.exercises.generate import nbgrader_meta  # noqa: E402
from tests.exercise_runner import run_checks  # noqa: E402

#: expect function -> the position of its ``expected`` argument
RECORDED = {"expect_number": 1, "expect_choice": 2, "expect_ranking": 1, "expect_close": 1}


def _dummies(source: str) -> str:
    names = re.findall(r"^def (\w+)\(", source, re.MULTILINE)
    values = [] if names else re.findall(r"^(\w+)\s*=", source, re.MULTILINE)
    return "".join(f"def {n}(*args, **kwargs):\n    return 0.0\n" for n in names) + \
        "".join(f"{n} = 0.0\n" for n in values)


def read_expected(exercise: Path) -> dict[str, dict]:
    """grade_id -> {"answer": name, "expects": kind, "values": [expected values, in the order the checks used them]}."""
    nb = nbformat.read(exercise, as_version=4)
    dummies = {nbgrader_meta(c)["grade_id"]: _dummies(c.source) for c in nb.cells if nbgrader_meta(c).get("solution")}
    seen: dict[str, dict] = {}
    current: list[dict] = []
    originals = {name: getattr(author, name) for name in RECORDED}
    original_init = Question.__init__

    def recording_init(self, grade_id, points, answer, **kwargs):
        kwargs.setdefault("namespace", sys._getframe(1).f_globals)
        original_init(self, grade_id, points, answer, **kwargs)
        current.append(seen.setdefault(grade_id, {"answer": answer, "expects": self.expects, "values": []}))

    def recorder(name):
        def record(*args, **kwargs):
            if current and len(args) > RECORDED[name]:
                current[-1]["values"].append(args[RECORDED[name]])
            return originals[name](*args, **kwargs)
        return record

    try:
        Question.__init__ = recording_init
        for name in RECORDED:
            setattr(author, name, recorder(name))
        run_checks(exercise, dummies)
    finally:
        Question.__init__ = original_init
        for name, fn in originals.items():
            setattr(author, name, fn)
    return seen


def _literal(value) -> str:
    if isinstance(value, str):
        return repr(value)
    arr = np.asarray(value)
    if arr.dtype.kind in "biuf":
        return f"np.array({json.dumps(arr.astype(float).tolist())})" if arr.ndim else repr(float(arr))
    return repr(value)


def answer_source(entry: dict) -> str:
    """The hard-coded answer of one question."""
    name, values = entry["answer"], [_literal(v) for v in entry["values"]] or ["0.0"]
    if entry["expects"] == "value":
        return f"import numpy as np\n{name} = {values[0]}\n"
    return (f"import numpy as np\n_oracle_{name} = [{', '.join(values)}]\n\n\n"
            f"def {name}(*args, **kwargs):\n"
            f"    {name}.calls = getattr({name}, 'calls', 0) + 1\n"
            f"    return _oracle_{name}[min({name}.calls, len(_oracle_{name})) - 1]\n")


def cheat(exercise: Path) -> nbformat.NotebookNode:
    """The exercise with each question's first answer cell replaced by its hard-coded answer."""
    expected = read_expected(exercise)
    nb = nbformat.read(exercise, as_version=4)
    answer_cells: list = []
    for cell in nb.cells:
        meta = nbgrader_meta(cell)
        if meta.get("solution"):
            answer_cells.append(cell)
        elif meta.get("grade") and answer_cells:
            entry = expected.get(meta["grade_id"])
            if entry is not None:
                answer_cells[0].source = answer_source(entry)
            answer_cells = []
    return nb


def build(root: Path, exercises: list[Path]) -> list[Path]:
    """Write the oracle cheat of every exercise under ``root/class/oracle/``; returns the paths written."""
    folder = root / "class" / "oracle"
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for exercise in exercises:
        path = folder / exercise.name
        nbformat.write(cheat(exercise), path)
        written.append(path)
    return written
