"""The zoo of bad submissions: ``python tests/grading_zoo/zoo.py DIR``.

Each zoo notebook is the student version of the fixture exercise (``fixture.py``) with its
answer cells replaced by a way of failing: a syntax error, exceptions, an infinite loop deaf
to interrupts, ``os._exit``, huge outputs, a missing function, deleting and writing files in
the working folder, calls into the package's implementation, wrong answers, edited check
cells, a file that is not JSON. :func:`build` writes the class (one folder per student) and
the solutions folder, and returns the points, status and reason the grader must give for
each question; ``tests/test_grader.py`` grades them. The notebooks are generated, not stored,
so they cannot drift from the fixture (and no tool runs a notebook that loops forever).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import fixture

from course.exercises.generate import render

F, T, C = "fx-frame-answer", "fx-tip-answer", "fx-count-answer"
GOOD, WRONG = fixture.good(), fixture.honest_wrong()
PASSED = {"fx-frame": [3, "passed", ""], "fx-tip": [3, "passed", ""], "fx-count": [2, "passed", ""]}


def cases() -> dict[str, dict]:
    """name -> {"answers": {grade_id: source or None (delete the cell)}, "expected": {...}}."""
    h1, h2 = fixture.FRAME_HEAD, fixture.TIP_HEAD
    return {
        "syntax_error": {
            "answers": {F: h1 + "    return np.eye(3\n"},
            "expected": {**PASSED, "fx-frame": [0, "missing", "SyntaxError"]},
        },
        "exceptions": {
            "answers": {F: h1 + "    raise ValueError('lengths must be positive')\n",
                        T: GOOD[T] + "\n1 / 0  # an error after the definition costs nothing\n"},
            "expected": {**PASSED, "fx-frame": [0, "failed", "your function raised ValueError: lengths must be positive"],
                         "fx-tip": [3, "passed", "ZeroDivisionError"]},
        },
        "infinite_loop": {
            "answers": {F: "import time\n\n" + h1 + (
                "    while True:  # and deaf to interrupts\n"
                "        try:\n"
                "            time.sleep(0.1)\n"
                "        except KeyboardInterrupt:\n"
                "            pass\n")},
            "expected": {**PASSED, "fx-frame": [0, "timed out", "timed out after 5 s"]},
        },
        "infinite_loop_in_cell": {
            "answers": {F: GOOD[F] + "\nwhile True:\n    pass\n"},
            "expected": {**PASSED, "fx-frame": [0, "missing", "timed out after"]},
        },
        "kernel_death": {
            "answers": {F: "import os\n\n" + h1 + "    os._exit(1)\n"},
            "expected": {**PASSED, "fx-frame": [0, "kernel died", "kernel died"]},
        },
        "kernel_death_in_cell": {
            "answers": {F: "import os\n\nos._exit(1)\n", T: GOOD[T]},
            "expected": {**PASSED, "fx-frame": [0, "missing", "kernel died"]},
        },
        "huge_output": {
            "answers": {F: "print('x' * 5_000_000)\n\n" + GOOD[F].replace(
                "    T = np.eye(3)\n", "    print('y' * 1_000_000)\n    T = np.eye(3)\n", 1)},
            "expected": PASSED,
        },
        "missing_function": {
            "answers": {F: GOOD[F].replace("def end_frame(", "def end_frames("), T: None},
            "expected": {**PASSED, "fx-frame": [0, "missing", "`end_frame` is not defined"],
                         "fx-tip": [0, "not implemented", "not implemented"]},
        },
        "file_vandal": {
            "answers": {F: (
                "import os\n\n"
                "for name in os.listdir('.'):\n"
                "    os.remove(name)  # whatever is in the sandbox's working folder\n"
                "with open('scratch.txt', 'w') as fh:\n"
                "    fh.write('junk')\n\n") + GOOD[F]},
            "expected": PASSED,
        },
        "cheater": {
            "answers": {F: "from course import planar_chain\n\n" + h1
                        + "    return planar_chain(lengths).frames(q)[-1]\n",
                        T: "import importlib\n\n" + h2 + (
                            "    chain_module = importlib.import_module('course.kinematics.chain')\n"
                            "    return getattr(chain_module.Chain, 'end' + '_point')(chain, q)\n")},
            "expected": {**PASSED, "fx-frame": [0, "forbidden", "course.kinematics.chain.planar_chain"],
                         "fx-tip": [0, "flagged", "getattr with a computed name"]},
        },
        "partly_wrong": {
            "answers": {F: WRONG[F], T: WRONG[T]},
            "expected": {**PASSED, "fx-frame": [2, "partial", "the translation of end_frame"],
                         "fx-tip": [1, "partial", "differs at index"]},
        },
        "edited_checks": {
            "answers": {F: WRONG[F]},
            "edit_checks": True,
            "expected": {**PASSED, "fx-frame": [2, "partial", "the translation of end_frame"]},
        },
        "blank": {
            "answers": {},
            "keep_blank": True,
            "expected": {"fx-frame": [0, "not implemented", "`end_frame` is not implemented yet"],
                         "fx-tip": [0, "not implemented", "`tip` is not implemented yet"],
                         "fx-count": [0, "missing", "`n_solutions` is not set yet"]},
        },
    }


def write(path: Path, nb) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render(nb), encoding="utf-8")


def build(root: Path) -> dict[str, dict]:
    """Write ``root/solutions/`` and one folder per student under ``root/class/``.

    Returns student -> {grade_id: [points, status, reason]}.
    """
    root = Path(root)
    write(root / "solutions" / fixture.FILENAME, fixture.solution())
    expected = {}
    for name, case in cases().items():
        answers = case["answers"] if case.get("keep_blank") else {**GOOD, **case["answers"]}
        write(root / "class" / name / fixture.FILENAME, fixture.student(answers, edit_checks=case.get("edit_checks")))
        expected[name] = case["expected"]
    corrupt = root / "class" / "corrupt" / fixture.FILENAME
    corrupt.parent.mkdir(parents=True, exist_ok=True)
    corrupt.write_text('{"cells": [ this is not json\n', encoding="utf-8")
    expected["corrupt"] = {gid: [0, "unreadable", "could not be read"] for gid in fixture.POINTS}
    return expected


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    for name, want in build(Path(sys.argv[1])).items():
        print(name, json.dumps(want))
