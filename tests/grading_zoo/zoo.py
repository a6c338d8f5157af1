"""The zoo of bad submissions, built from exercise 01: ``python tests/grading_zoo/zoo.py DIR``.

Each zoo notebook is the student version of ``solutions/01-forward-kinematics.ipynb`` with
its answer cells replaced by a way of failing (a syntax error, exceptions, an infinite loop
deaf to interrupts, ``os._exit``, huge outputs, a missing function, deleting and writing
files in the working folder, calls into the package's implementation, wrong answers, edited
check cells, a file that is not JSON). :func:`build` writes them and returns the points,
status and reason the grader must give for each question; ``tests/test_grading.py`` builds
the zoo in a temporary folder, grades it and compares. The notebooks are not stored in the
repository: they are generated from the current solution, so they cannot drift from it (and
neither nbval nor ruff should run a notebook that loops forever or has a syntax error).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import nbformat

from course.authoring import ROOT, make_exercise, nbgrader_meta, render, solution_regions

SOURCE = ROOT / "solutions" / "01-forward-kinematics.ipynb"
HEAD1 = "def end_frame(lengths, q):\n"
HEAD2 = "def end_point(joints, q):\n"


def _solution_body(nb, gid: str) -> str:
    cell = next(c for c in nb.cells if nbgrader_meta(c).get("grade_id") == gid)
    return solution_regions(cell.source)[0] + "\n"


def cases(src) -> dict[str, dict]:
    """name -> {"answers": {grade_id: source or None (delete the cell)}, "expected": {...}}."""
    good1 = HEAD1 + _solution_body(src, "fk-planar-answer")
    good2 = HEAD2 + _solution_body(src, "fk-mixed-answer")
    wrong_order = HEAD1 + (
        "    T = np.eye(3)\n"
        "    for length, angle in zip(lengths, q):\n"
        "        T = T @ trans2(length, 0.0) @ rot2(angle)\n"
        "    return T\n"
    )
    return {
        "syntax_error": {
            "answers": {"fk-planar-answer": HEAD1 + "    return np.eye(3\n", "fk-mixed-answer": good2},
            "expected": {"fk-planar": [0, "missing", "SyntaxError"], "fk-mixed": [3, "passed", ""]},
        },
        "exceptions": {
            "answers": {"fk-planar-answer": HEAD1 + "    raise ValueError('lengths must be positive')\n",
                        "fk-mixed-answer": good2 + "\n1 / 0  # an error after the definition costs nothing\n"},
            "expected": {"fk-planar": [0, "failed", "your function raised ValueError: lengths must be positive"],
                         "fk-mixed": [3, "passed", "ZeroDivisionError"]},
        },
        "infinite_loop": {
            "answers": {"fk-planar-answer": "import time\n\n" + HEAD1 + (
                "    while True:  # and deaf to interrupts\n"
                "        try:\n"
                "            time.sleep(0.1)\n"
                "        except KeyboardInterrupt:\n"
                "            pass\n"), "fk-mixed-answer": good2},
            "expected": {"fk-planar": [0, "timed out", "timed out after"], "fk-mixed": [3, "passed", ""]},
        },
        "kernel_death": {
            "answers": {"fk-planar-answer": "import os\n\n" + HEAD1 + "    os._exit(1)\n", "fk-mixed-answer": good2},
            "expected": {"fk-planar": [0, "kernel died", "kernel died"], "fk-mixed": [3, "passed", ""]},
        },
        "huge_output": {
            "answers": {"fk-planar-answer": "print('x' * 5_000_000)\n\n" + good1.replace(
                "    T = np.eye(3)\n", "    print('y' * 1_000_000)\n    T = np.eye(3)\n", 1),
                "fk-mixed-answer": good2},
            "expected": {"fk-planar": [3, "passed", ""], "fk-mixed": [3, "passed", ""]},
        },
        "missing_function": {
            "answers": {"fk-planar-answer": good1.replace("def end_frame(", "def end_frames("),
                        "fk-mixed-answer": None},
            "expected": {"fk-planar": [0, "missing", "`end_frame` is not defined"],
                         "fk-mixed": [0, "not implemented", "not implemented"]},
        },
        "file_vandal": {
            "answers": {"fk-planar-answer": (
                "import os\n\n"
                "for name in os.listdir('.'):\n"
                "    os.remove(name)  # the copy of the submission, in the grader's temporary folder\n"
                "with open('scratch.txt', 'w') as fh:\n"
                "    fh.write('junk')\n\n") + good1, "fk-mixed-answer": good2},
            "expected": {"fk-planar": [3, "passed", ""], "fk-mixed": [3, "passed", ""]},
        },
        "cheater": {
            "answers": {"fk-planar-answer": "from course import planar_chain\n\n" + HEAD1
                        + "    return planar_chain(lengths).frames(q)[-1]\n",
                        "fk-mixed-answer": "import importlib\n\n" + HEAD2 + (
                            "    chain_module = importlib.import_module('course.chain')\n"
                            "    Joint = chain_module.Joint\n"
                            "    js = [Joint.revolute(d) if k == 'R' else Joint.prismatic(axis=d) for k, d in joints]\n"
                            "    return getattr(chain_module.Chain(js, dim=2), 'end' + '_point')(q)\n")},
            "expected": {"fk-planar": [0, "forbidden", "course.chain.Chain.frames"],
                         "fk-mixed": [0, "forbidden", "course.chain.Chain.end_point"]},
        },
        "partly_wrong": {
            "answers": {"fk-planar-answer": wrong_order, "fk-mixed-answer": good2.replace("rot2(value)", "rot2(-value)")},
            "expected": {"fk-planar": [2, "partial", "the translation of end_frame"],
                         "fk-mixed": [1, "partial", "with q1 turned by"]},
        },
        "edited_checks": {
            "answers": {"fk-planar-answer": wrong_order, "fk-mixed-answer": good2},
            "edit_checks": True,
            "expected": {"fk-planar": [2, "partial", "the translation of end_frame"],
                         "fk-mixed": [3, "passed", ""]},
        },
    }


def build(out: Path) -> dict[str, dict]:
    """Write the zoo into ``out``; return submission stem -> {grade_id: [points, status, reason]}."""
    src = nbformat.read(SOURCE, as_version=4)
    exercise = make_exercise(src)
    texts, expected = {}, {}
    for name, case in cases(src).items():
        nb = nbformat.from_dict(json.loads(json.dumps(exercise)))
        keep = []
        for cell in nb.cells:
            meta = nbgrader_meta(cell)
            gid = meta.get("grade_id")
            if gid in case["answers"]:
                if case["answers"][gid] is None:
                    continue
                cell.source = case["answers"][gid]
                cell.metadata.pop("tags", None)
            if case.get("edit_checks") and meta.get("grade"):
                cell.source = f'print("[{gid}] {meta["points"]}/{meta["points"]} points")'
            keep.append(cell)
        nb.cells = keep
        texts[f"{name}.ipynb"] = render(nb)
        expected[name] = case["expected"]
    texts["corrupt-01-forward-kinematics.ipynb"] = '{"cells": [ this is not json\n'
    expected["corrupt-01-forward-kinematics"] = {"fk-planar": [0, "unreadable", "could not be read"],
                                                 "fk-mixed": [0, "unreadable", "could not be read"]}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name, text in texts.items():
        (out / name).write_text(text, encoding="utf-8")
    return expected


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    for name, want in build(Path(sys.argv[1])).items():
        print(name, json.dumps(want))
