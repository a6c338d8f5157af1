"""Build the zoo of bad submissions from exercise 01: ``python tests/grading_zoo/build.py``.

Each zoo notebook is the student version of ``solutions/01-forward-kinematics.ipynb`` with
its answer cells replaced by a way of failing. ``expected.json`` holds the points and the
reasons the grader must give; ``tests/test_grading.py`` grades the zoo and compares, and
checks that these files are what this script builds.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import nbformat

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

from course.authoring import make_exercise, nbgrader_meta, render, solution_regions  # noqa: E402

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


def build(out: Path = HERE) -> dict[str, str]:
    """Write the zoo; return name -> file text (also used by the test to check it is current)."""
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
    texts["expected.json"] = json.dumps(expected, indent=1, sort_keys=True) + "\n"
    for name, text in texts.items():
        (out / name).write_text(text, encoding="utf-8")
    return texts


if __name__ == "__main__":
    for name in build():
        print("wrote", HERE / name)
