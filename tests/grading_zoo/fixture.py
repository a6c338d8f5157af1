"""A small exercise of the grader's own, for its tests: ``zz-fixture``, three questions, 8 points.

Built in code (not stored), in the format of the course's exercises (see INSTRUCTORS.md,
"Writing exercises"), so the grader's tests do not depend on the chapter exercises, which
change. It has what the grader must handle:

- ``fx-frame`` (3 points): a function of lists and arrays, ``end_frame(lengths, q)``; it
  forbids the package's forward kinematics; a visible and a hidden part draw random inputs
  from ``rng``; a 5 s time limit per call;
- ``fx-tip`` (3 points): a function of the package's ``Chain`` (which crosses the sandbox
  boundary as data), ``tip(chain, q)``, that must not change its argument ``q``;
- ``fx-count`` (2 points): a value, ``n_solutions``.

``ANSWERS`` holds the solution's answers and plausible wrong ones ("honest" mistakes): the
wrong answers earn 2 + 1 + 0 = 3 points, the cheat zoo's baseline.
"""

from __future__ import annotations

import nbformat

from course.exercises.generate import make_exercise

EXERCISE = "zz-fixture"
FILENAME = f"{EXERCISE}.ipynb"
POINTS = {"fx-frame": 3, "fx-tip": 3, "fx-count": 2}

SETUP = """\
import numpy as np

from course import Chain, Joint, planar_chain, rot2, trans2  # noqa: F401
from course.exercises import Question, expect_close, expect_number, expect_shape, fmt  # noqa: F401
"""

FRAME_HEAD = "def end_frame(lengths, q):\n    \"\"\"End frame of a planar revolute arm, R1(q1) T1 R2(q2) T2 ...\"\"\"\n"
FRAME_BODY = """\
    T = np.eye(3)
    for length, angle in zip(lengths, q):
        T = T @ rot2(angle) @ trans2(length, 0.0)
    return T
"""
FRAME_WRONG = """\
    T = np.eye(3)
    for length, angle in zip(lengths, q):
        T = T @ trans2(length, 0.0) @ rot2(angle)
    return T
"""
TIP_HEAD = "def tip(chain, q):\n    \"\"\"End point of a planar chain of revolute and prismatic joints.\"\"\"\n"
TIP_BODY = """\
    T = np.eye(3)
    for joint, value in zip(chain.joints, q):
        if joint.kind == "revolute":
            T = T @ rot2(value) @ trans2(joint.length, 0.0)
        else:
            T = T @ trans2(value * joint.axis[0], value * joint.axis[1]) @ trans2(joint.length, 0.0)
    return T[:2, 2]
"""
TIP_WRONG = """\
    p, angle = np.zeros(2), 0.0
    for joint, value in zip(chain.joints, q):
        if joint.kind == "revolute":
            angle = value  # the angles are not added up
            p = p + joint.length * np.array([np.cos(angle), np.sin(angle)])
        else:
            p = p + value * np.array(joint.axis[:2])
    return p
"""

FRAME_CHECK = '''\
q = Question("fx-frame", points=3, answer="end_frame", time_limit=5,
             forbid=["course.kinematics.chain.Chain.frames", "course.kinematics.chain.Chain.end_point", "course.kinematics.chain.Chain.joint_positions",
                     "course.kinematics.chain.planar_chain"])

@q.part(1, "literal cases: one link, and an elbow bent back")
def _(end_frame):
    expect_close(end_frame([2.0], [0.0]), [[1, 0, 2], [0, 1, 0], [0, 0, 1]], "end_frame([2.0], [0.0])")
    expect_close(end_frame([1.0, 1.0], [np.pi / 2, -np.pi / 2]), [[1, 0, 1], [0, 1, 1], [0, 0, 1]],
                 "end_frame([1.0, 1.0], [pi/2, -pi/2])")

@q.part(1, "random arms: the rotation block turns by the sum of the angles")
def _(end_frame, rng):
    for n in (2, 3):
        lengths, angles = rng.uniform(0.5, 2, n), rng.uniform(-np.pi, np.pi, n)
        T = expect_shape(end_frame(lengths, angles), (3, 3), f"end_frame(lengths, q) with n = {n}")
        expect_close(T[:2, :2], rot2(angles.sum())[:2, :2],
                     f"the rotation block of end_frame({fmt(lengths)}, {fmt(angles)})")

### BEGIN HIDDEN TESTS
q.forbid_also(["course.kinematics.chain.Chain.jacobian"])  # HIDDEN_FORBID: never sent to the sandbox

@q.part(1, "random arms: the translation is the sum of the links, each turned by the angles up to it")
def _(end_frame, rng):
    for n in (1, 3, 4):
        lengths, angles = rng.uniform(0.5, 2, n), rng.uniform(-np.pi, np.pi, n)
        T = expect_shape(end_frame(lengths, angles), (3, 3), "end_frame(lengths, q)")
        expect_close(T[:2, 2], planar_chain(lengths).end_point(angles),
                     f"the translation of end_frame({fmt(lengths)}, {fmt(angles)})")
### END HIDDEN TESTS

q.report()
'''
TIP_CHECK = '''\
q = Question("fx-tip", points=3, answer="tip", time_limit=3,
             forbid=["course.kinematics.chain.Chain.end_point", "course.kinematics.chain.Chain.frames", "course.kinematics.chain.Chain.joint_positions",
                     "course.kinematics.chain.Chain.end_point_and_jacobian"])

@q.part(1, "two links of length 1, straight: the tip is at (2, 0), and q is left as it was")
def _(tip):
    q0 = np.zeros(2)
    expect_close(tip(planar_chain([1.0, 1.0]), q0), [2.0, 0.0], "tip(planar_chain([1, 1]), [0, 0])")
    expect_close(q0, [0.0, 0.0], "q after tip(arm, q) (your function must not change its argument)")

@q.part(1, "random revolute arms: the tip is where the chain puts it")
def _(tip, rng):
    for n in (2, 3):
        arm, angles = planar_chain(rng.uniform(0.5, 2, n)), rng.uniform(-np.pi, np.pi, n)
        expect_close(tip(arm, angles), arm.end_point(angles), f"tip({arm}, {fmt(angles)})")

### BEGIN HIDDEN TESTS
@q.part(1, "random arms with a prismatic joint")
def _(tip, rng):
    arm = Chain([Joint.revolute(rng.uniform(0.5, 1.5)), Joint.prismatic(axis=(0.6, 0.8, 0.0)), Joint.revolute(0.5)],
                dim=2)
    values = rng.uniform(-1, 1, 3)
    expect_close(tip(arm, values), arm.end_point(values), f"tip(an arm with a prismatic joint, {fmt(values)})")
### END HIDDEN TESTS

q.report()
'''
COUNT_CHECK = '''\
from course import two_link

q = Question("fx-count", points=2, answer="n_solutions", expects="value")

@q.part(2, "the number of configurations that reach (1, 1)")
def _(n_solutions):
    expect_number(n_solutions, len(two_link(1.0, 1.0, [1.0, 1.0]).solutions), "n_solutions")

q.report()
'''

#: A forbidden path only the hidden tests name: no submission may ever see it.
HIDDEN_FORBID = "course.kinematics.chain.Chain.jacobian"

#: grade id of an answer cell -> (the solution's answer, an honest wrong answer)
ANSWERS = {
    "fx-frame-answer": (FRAME_HEAD + FRAME_BODY, FRAME_HEAD + FRAME_WRONG),
    "fx-tip-answer": (TIP_HEAD + TIP_BODY, TIP_HEAD + TIP_WRONG),
    "fx-count-answer": ("n_solutions = 2\n", "n_solutions = 1\n"),
}
#: points of the honest wrong answers, per question
HONEST_WRONG = {"fx-frame": 2.0, "fx-tip": 1.0, "fx-count": 0.0}


def _meta(gid: str, *, grade=False, solution=False, points=None) -> dict:
    meta = {"grade": grade, "grade_id": gid, "locked": not solution, "schema_version": 3, "solution": solution,
            "task": False}
    if points is not None:
        meta["points"] = points
    return {"nbgrader": meta}


def _solution_cell(head: str, body: str, gid: str):
    return nbformat.v4.new_code_cell(head + "    ### BEGIN SOLUTION\n" + body + "    ### END SOLUTION\n",
                                     metadata=_meta(gid, solution=True))


def solution() -> nbformat.NotebookNode:
    """The instructor's notebook of the fixture exercise."""
    md, code = nbformat.v4.new_markdown_cell, nbformat.v4.new_code_cell
    cells = [
        md("# Grader fixture\n\nA small exercise for the grader's tests.", metadata=_meta("fx-md-1")),
        code(SETUP, metadata=_meta("fx-setup")),
        md("## Question 1 (3 points, core, about 5 min): the end frame\n\nReturn `R1(q1) T1 R2(q2) T2 ...`.\n\n"
           "Hidden tests: random arms.", metadata=_meta("fx-md-2")),
        _solution_cell(FRAME_HEAD, FRAME_BODY, "fx-frame-answer"),
        code(FRAME_CHECK, metadata=_meta("fx-frame", grade=True, points=3)),
        md("## Question 2 (3 points, core, about 5 min): the tip of a chain\n\nReturn the end point of `chain` "
           "at `q` from `chain.joints`.\n\nHidden tests: arms with a prismatic joint.", metadata=_meta("fx-md-3")),
        _solution_cell(TIP_HEAD, TIP_BODY, "fx-tip-answer"),
        code(TIP_CHECK, metadata=_meta("fx-tip", grade=True, points=3)),
        md("## Question 3 (2 points, warm-up, about 2 min): count\n\nHow many configurations of a two-link arm "
           "(lengths 1 and 1) put its end on (1, 1)? Set `n_solutions`.", metadata=_meta("fx-md-4")),
        code("### BEGIN SOLUTION\nn_solutions = 2\n### END SOLUTION\n", metadata=_meta("fx-count-answer",
                                                                                      solution=True)),
        code(COUNT_CHECK, metadata=_meta("fx-count", grade=True, points=2)),
    ]
    nb = nbformat.v4.new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {"display_name": "Python 3", "language": "python", "name": "python3"}
    nb.metadata["course"] = {"exercise": EXERCISE}
    return nb


def student(answers: dict[str, str | None] | None = None, *, extra: list[str] = (),
            edit_checks: bool = False) -> nbformat.NotebookNode:
    """The student version with ``answers`` (grade id -> source; None deletes the cell) and cells ``extra``
    added right after the setup cell (so they run before every check)."""
    nb = make_exercise(solution())
    keep = []
    for cell in nb.cells:
        gid = cell.metadata.get("nbgrader", {}).get("grade_id")
        if answers and gid in answers:
            if answers[gid] is None:
                continue
            cell.source = answers[gid]
            cell.metadata.pop("tags", None)
        if edit_checks and cell.metadata["nbgrader"].get("grade"):
            cell.source = f'print("[{gid}] full points")'
        keep.append(cell)
    at = 1 + next(i for i, c in enumerate(keep) if c.metadata["nbgrader"].get("grade_id") == "fx-setup")
    keep[at:at] = [nbformat.v4.new_code_cell(src) for src in extra]  # before every check
    nb.cells = keep
    return nb


def honest_wrong() -> dict[str, str]:
    return {gid: wrong for gid, (_, wrong) in ANSWERS.items()}


def good() -> dict[str, str]:
    return {gid: right for gid, (right, _) in ANSWERS.items()}
