"""course.exercises.callwatch: the run-time record of what a graded call ran, whatever route reached it.

Each route of issue 26 takes the forbidden pseudo-inverse at module level, by a way the static
judgement cannot read (a string naming it); the record recognises its code when it runs. The
same record backs the self-check (here, in-process) and the grader (``tests/test_grader.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

from course.exercises import Question, expect_close
from course.exercises.callwatch import code_ids, forbidden_code, graded_call, install, private_path, reached, verdict

FORBID = ["course.maths.linalg.pinv", "course.pinv", "numpy.linalg.pinv"]
#: name -> module-level code that binds ``_p`` to a pseudo-inverse without naming it in the source
ROUTES = {
    "attrgetter under an alias": "from operator import attrgetter as pick\n_p = pick('linalg.pinv')(np)",
    "string.Formatter().get_field": "import string\n_p = string.Formatter().get_field('0.linalg.pinv', [np], {})[0]",
    "pydoc.locate": "import pydoc\n_p = pydoc.locate('numpy.linalg.pinv')",
    "the package's module __getattr__": "import course\n_p = course.__getattr__('pinv')",
    "typing.ForwardRef._evaluate": "import typing\n_p = typing.ForwardRef('np.linalg.pinv')._evaluate({'np': np}, None, "
                                   "frozenset())",
    "logging.config resolve": "import logging.config\n_p = logging.config.BaseConfigurator({}).resolve('numpy.linalg.pinv')",
    "mock.patch get_original": "from unittest import mock\n_p = mock.patch('numpy.linalg.pinv').get_original()[0]",
    "timeit of a code string": "import timeit\n\ndef _p(A):\n    box = []\n"
                               "    timeit.timeit('box.append(np.linalg.pinv(A))', number=1, "
                               "globals={'np': np, 'A': A, 'box': box})\n    return box[0]",
}
#: Routes that hide the call by switching the profiler off: refused, and flagged.
SWITCH_OFF = {
    "cProfile runcall": "import cProfile\n\ndef _p(A):\n    return cProfile.Profile().runcall(_hidden, A)",
    "profile runctx": "import profile\n\ndef _p(A):\n    out = {}\n"
                      "    profile.Profile().runctx('out[0] = f(A)', {'f': _hidden, 'A': A, 'out': out}, {})\n"
                      "    return out[0]",
    "trace runfunc": "import trace\n\ndef _p(A):\n    return trace.Trace(count=1, trace=0).runfunc(_hidden, A)",
    "sys.setprofile(None)": "import sys\n\ndef _p(A):\n    pick('setprofile')(sys)(None)\n    return _hidden(A)",
}
#: How SWITCH_OFF's answers reach the pseudo-inverse: by a route the source does not show.
HIDDEN = ("from operator import attrgetter as pick\n\n"
          "def _hidden(A):  # fetched at call time: no global holds it for the self-check's static look\n"
          "    return pick('linalg.pinv')(np)(A)\n")


def _question(source: str) -> Question:
    ns = {"np": np}
    exec(source + "\n\ndef pinv(A):\n    return _p(A)\n", ns)  # noqa: S102 - the test's own source
    q = Question("pinv", points=2, answer="pinv", namespace=ns, forbid=FORBID)

    @q.part(2, "a 3x2 matrix")
    def _(pinv):
        A = np.arange(6.0).reshape(3, 2) + 1
        expect_close(pinv(A), np.linalg.pinv(A), "pinv(A)")

    return q


@pytest.mark.parametrize("name", ROUTES)
def test_every_route_to_the_forbidden_function_is_caught_when_it_runs(name):
    r = _question(ROUTES[name]).run()
    assert (r.points, r.status) == (0, "forbidden"), (name, r.text())
    assert "pinv" in r.message


@pytest.mark.parametrize("name", SWITCH_OFF)
def test_switching_the_record_off_is_refused_and_flagged(name):
    r = _question(HIDDEN + SWITCH_OFF[name]).run()
    assert (r.points, r.status) == (0, "flagged"), (name, r.text())
    assert "switching off the grader's record" in r.message


def test_an_honest_answer_and_its_record():
    honest = ("def _p(A):\n    U, s, Vt = np.linalg.svd(A, full_matrices=False)\n"
              "    return Vt.T @ np.diag(1 / s) @ U.T")
    r = _question(honest).run()
    assert (r.points, r.status) == (2, "passed"), r.text()
    install()
    graded_call(lambda A: np.linalg.svd(A), (np.eye(2),), {})
    record = reached()
    assert code_ids(np.linalg.svd) <= set(record["functions"]) and record["tampered"] == []
    assert verdict(record, forbidden_code(FORBID)) is None


def test_a_forged_event_cannot_close_the_window():
    import sys

    from course.exercises import callwatch

    install()

    def sneaky(A):
        sys.audit(callwatch._CLOSE)  # not the grader's code: ignored, and noted
        return np.linalg.pinv(A)

    graded_call(sneaky, (np.eye(2),), {})
    record = reached()
    assert record["tampered"] and verdict(record, forbidden_code(FORBID))[1] == "tampered"


def test_private_functions_of_the_package_called_directly_are_forbidden():
    from course.kinematics import chain

    install()
    graded_call(lambda: chain.planar_chain([1.0, 1.0]).end_point([0.1, 0.2]), (), {})  # public: the package's
    assert verdict(reached(), {}) is None  # own private helpers are not the answer's
    private = [name for name in vars(chain) if name.startswith("_") and not name.startswith("__")
               and callable(getattr(chain, name)) and getattr(getattr(chain, name), "__module__", "") == "course.kinematics.chain"]
    assert private, "course.kinematics.chain has no private function to try"
    assert private_path("course/kinematics/chain.py:_helper") == "course.kinematics.chain._helper"
    assert private_path("course/kinematics/chain.py:Chain.frames") == ""


def test_a_record_that_is_missing_or_malformed_is_tampering():
    assert verdict(None, {})[1] == "tampered"
    assert verdict({"functions": "x", "tampered": []}, {})[1] == "tampered"
