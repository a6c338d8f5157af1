"""course.grading.provenance: the static judgement of an answer's source, in the trusted grader."""

from __future__ import annotations

import pytest

from course.grading.grader import _ipython_source
from course.grading.provenance import Cell, Program

SETUP = Cell("setup", "import numpy as np\nfrom course import Chain, Joint, planar_chain, rot2, trans2\n",
             trusted=True)
FORBID = ["course.kinematics.chain.Chain.frames", "course.kinematics.chain.planar_chain", "numpy.linalg.pinv"]
HONEST = ("def end_frame(lengths, q):\n"
          "    T = np.eye(3)\n"
          "    for length, angle in zip(lengths, q):\n"
          "        T = T @ rot2(angle) @ trans2(length, 0.0)\n"
          "    return T\n")


def judge(*sources: str, answer: str = "end_frame", forbid=FORBID):
    cells = [SETUP] + [Cell(f"c{k}", _ipython_source(src), source=src) for k, src in enumerate(sources)]
    return Program(cells).judge(answer, forbid)


FORBIDDEN = {
    "a direct call": "def end_frame(lengths, q):\n    return planar_chain(lengths).frames(q)[-1]\n",
    "a helper": HONEST + "\ndef helper(l, q):\n    return planar_chain(l)\n"
                "\ndef end_frame(lengths, q):\n    return helper(lengths, q).frames(q)[-1]\n",
    "an import alias": "from course.kinematics.chain import planar_chain as pc\n\n"
                       "def end_frame(lengths, q):\n    return pc(lengths).end_point(q)\n",
    "the answer is the import": "from course.kinematics.chain import planar_chain as end_frame\n",
    "an assignment": "fr = Chain.frames\n\ndef end_frame(lengths, q):\n"
                     "    return fr(Chain([Joint.revolute(x) for x in lengths]), q)[-1]\n",
    "a default argument": "def end_frame(lengths, q, _fr=Chain.frames):\n"
                          "    return _fr(Chain([Joint.revolute(x) for x in lengths]), q)[-1]\n",
    "a partial": "import functools\n\ndef use(fr, lengths, q):\n    return fr(lengths, q)\n\n"
                 "end_frame = functools.partial(use, Chain.frames)\n",
    "a closure factory": "def make():\n    fr = Chain.frames\n    def inner(lengths, q):\n"
                         "        return fr(lengths, q)\n    return inner\n\nend_frame = make()\n",
    "a callable class": "class Solver:\n    def __call__(self, lengths, q):\n"
                        "        return planar_chain(lengths).end_point(q)\n\nend_frame = Solver()\n",
    "a decorator": "def deco(f):\n    return lambda l, q: planar_chain(l).end_point(q)\n\n@deco\n"
                   "def end_frame(lengths, q):\n    return None\n",
    "a container filled later": "tools = {}\n\ndef end_frame(lengths, q):\n    return tools['f'](lengths, q)\n",
    "getattr with a constant": "def end_frame(lengths, q):\n"
                               "    return getattr(planar_chain, '__call__')(lengths)\n",
    "numpy's implementation": "def end_frame(lengths, q):\n    return np.linalg.pinv(np.eye(3))\n",
    "a star import": "from course.kinematics.chain import *\n\ndef end_frame(lengths, q):\n    return planar_chain(lengths)\n",
    "a private helper": "from course.kinematics.chain import _planar_positions\n\ndef end_frame(lengths, q):\n"
                        "    return _planar_positions\n",
    "a global set in a function": "def setup():\n    global fr\n    fr = Chain.frames\n\n"
                                  "def end_frame(lengths, q):\n    return fr(lengths, q)\n",
    "a code copy": HONEST + "\ndef helper(lengths, q):\n    return planar_chain(lengths).end_point(q)\n\n"
                   "end_frame.__code__ = helper.__code__\n",
}


#: Calls through a value (a chain the code built): the source alone cannot say what they call, the run-time
#: record (course.exercises.callwatch) can. Statically they are the student's.
THROUGH_A_VALUE = {
    "a module alias": "import course.kinematics.chain as cc\n\ndef end_frame(lengths, q):\n"
                      "    return cc.Chain([cc.Joint.revolute(x) for x in lengths]).frames(q)[-1]\n",
    "a method attribute": "def end_frame(lengths, q):\n    arm = Chain([Joint.revolute(x) for x in lengths])\n"
                          "    return arm.frames(q)[-1]\n",
    "a constant attribute name": "def end_frame(lengths, q):\n    arm = Chain([Joint.revolute(x) for x in lengths])\n"
                                 "    return getattr(arm, 'frames')(q)[-1]\n",
}


@pytest.mark.parametrize("name", THROUGH_A_VALUE)
def test_calls_through_a_value_are_left_to_the_run_time_record_which_catches_them(name):
    import numpy as np

    from course import Chain, Joint, planar_chain, rot2, trans2
    from course.exercises import Question, expect_close

    assert judge(THROUGH_A_VALUE[name]) is None  # no name resolves to the package's implementation
    ns = {"np": np, "Chain": Chain, "Joint": Joint, "planar_chain": planar_chain, "rot2": rot2, "trans2": trans2}
    exec(THROUGH_A_VALUE[name], ns)  # noqa: S102 - the test's own source
    q = Question("fx", points=1, answer="end_frame", namespace=ns, forbid=FORBID)

    @q.part(1, "one link")
    def _(end_frame):
        expect_close(end_frame([2.0], [0.0]), trans2(2, 0), "end_frame([2.0], [0.0])")

    r = q.run()
    assert (r.points, r.status) == (0, "forbidden") and "course.kinematics.chain.Chain.frames" in r.message, r


@pytest.mark.parametrize("name", FORBIDDEN)
def test_implementations_reachable_from_the_answer_are_forbidden(name):
    extra = ("tools['f'] = Chain.frames\n",) if name == "a container filled later" else ()
    use = judge(FORBIDDEN[name], *extra)
    assert use is not None and use.reason == "forbidden", (name, use and (use.path, use.reason))
    assert use.path in FORBID or use.path.startswith("course.kinematics.chain._"), use.path


def test_the_forbidden_line_is_quoted():
    use = judge(HONEST, "x = 1\n\ndef end_frame(lengths, q):\n    arm = planar_chain(lengths)\n"
                        "    return arm.end_point(q)\n")
    assert use.path == "course.kinematics.chain.planar_chain" and use.line == "cell c1, line 4: arm = planar_chain(lengths)"


FLAGGED = {
    "exec": ("def end_frame(lengths, q):\n    return eval('planar' + '_chain')(lengths)\n", "eval()"),
    "a computed getattr": ("import course.kinematics.chain as cc\n\ndef end_frame(lengths, q):\n"
                           "    return getattr(cc, 'planar' + '_chain')(lengths)\n", "getattr with a computed name"),
    "importlib": ("import importlib\n\ndef end_frame(lengths, q):\n"
                  "    return importlib.import_module('course.kinematics.chain')\n", "importlib"),
    "__import__": ("def end_frame(lengths, q):\n    return __import__('course')\n", "__import__()"),
    "globals": ("def end_frame(lengths, q):\n    return globals()['planar_chain'](lengths)\n", "globals()"),
    "vars": ("def end_frame(lengths, q):\n    return vars(np)['linalg']\n", "vars()"),
    "sys.modules": ("import sys\n\ndef end_frame(lengths, q):\n    return sys.modules['course.kinematics.chain']\n",
                    "uses sys.modules"),
    "__globals__": ("def end_frame(lengths, q):\n    return rot2.__globals__['trans2']\n", "__globals__"),
    "a frame": ("import sys as s\n\ndef end_frame(lengths, q):\n    return s._getframe(1).f_globals\n",
                "f_globals"),
    "inspect": ("import inspect\n\ndef end_frame(lengths, q):\n    return inspect.getsource(rot2)\n",
                "inspect"),
    "gc": ("import gc\n\ndef end_frame(lengths, q):\n    return gc.get_objects()\n", "gc.get_objects"),
    "ctypes": ("from ctypes import pythonapi\n\ndef end_frame(lengths, q):\n    return pythonapi\n", "ctypes"),
    "pickle": ("import pickle\n\ndef end_frame(lengths, q):\n    return pickle.loads(b'')\n", "pickle"),
    "marshal": ("import marshal\n\ndef end_frame(lengths, q):\n    return marshal.loads(b'')\n", "marshal"),
    "subprocess": ("import subprocess\n\ndef end_frame(lengths, q):\n    return subprocess.run(['ls'])\n",
                   "subprocess"),
    "os.system": ("import os\n\ndef end_frame(lengths, q):\n    return os.system('ls')\n", "os.system"),
    "from os import system": ("from os import system as run\n\ndef end_frame(lengths, q):\n    return run('x')\n",
                              "os.system"),
    "a module written at run time": ("import mymodule\n\ndef end_frame(lengths, q):\n    return mymodule.f()\n",
                                     "not part of the course's environment"),
    "the grader's modules": ("from course.grading import executor\n\ndef end_frame(lengths, q):\n    return executor\n",
                             "course.grading.executor"),
    "get_ipython": ("def end_frame(lengths, q):\n    return get_ipython().run_cell('x')\n", "get_ipython()"),
    "a %run magic": ("%run helper.py\n" + HONEST, "%run"),
    "a shell command": ("!cp /etc/passwd .\n" + HONEST, "a shell command"),
    "a type built from code": ("import types\n\ndef end_frame(lengths, q):\n"
                               "    return types.FunctionType(make_code(), {})\n", "types.FunctionType"),
    "an attrgetter": ("import operator\n\ndef end_frame(lengths, q):\n"
                      "    return operator.attrgetter(name)(np)\n", "attrgetter with a computed name"),
    "a module-level escape": ("registry = []\n\ndef register(f):\n    registry.append(f)\n\n"
                              "register(Chain.frames)\n\n" + HONEST.replace("T = np.eye(3)", "T = np.eye(3) + 0"),
                              "passes course.kinematics.chain.Chain.frames around as a value"),
    "module-level tampering": (HONEST + "\nimport builtins\nbuiltins.print = None\n", "uses builtins.print"),
    "a %%time cell running exec": ("%%time\nexec('x = 1')\n" + HONEST, "exec()"),
}


@pytest.mark.parametrize("name", FLAGGED)
def test_code_built_or_found_at_run_time_is_flagged_with_its_line(name):
    source, words = FLAGGED[name]
    use = judge(source)
    assert use is not None and use.reason == "flagged", (name, use and (use.path, use.reason))
    assert words in use.path, use.path
    assert use.line.startswith("cell c0, line "), use.line


HONEST_CODE = {
    "the plain answer": HONEST,
    "comparing with the package at module level": HONEST + "\narm = planar_chain([1.0, 1.0])\n"
                                                  "print(np.allclose(end_frame([1, 1], [0, 0])[:2, 2], "
                                                  "arm.end_point([0, 0])))\n",
    "harmless magics": "%matplotlib widget\n%precision 3\n" + HONEST + "%timeit end_frame([1.0], [0.5])\n",
    "a %%time cell": "%%time\n" + HONEST,
    "display": "from IPython.display import display\n" + HONEST + "display(end_frame([1], [0]))\n",
    "math and own helpers": "import math\n\ndef turn(a):\n    return rot2(a)\n\n"
                            "def end_frame(lengths, q):\n    T = np.eye(3)\n    for l, a in zip(lengths, q):\n"
                            "        T = T @ turn(a) @ trans2(l, 0.0)\n    return T\n",
    "an unused forbidden import": "from course.kinematics.chain import planar_chain as pc\n" + HONEST,
    "a class of one's own": "class Arm:\n    def __init__(self, lengths):\n        self.lengths = lengths\n"
                            "    def frame(self, q):\n        return end_frame(self.lengths, q)\n\n" + HONEST,
}


@pytest.mark.parametrize("name", HONEST_CODE)
def test_honest_answers_are_neither_forbidden_nor_flagged(name):
    assert judge(HONEST_CODE[name]) is None


def test_instructor_cells_and_cells_that_did_not_parse_are_not_judged():
    locked = Cell("locked", "import inspect\nhelper_for_students = inspect.signature\n", trusted=True)
    assert Program([SETUP, locked, Cell("c", HONEST)]).judge("end_frame", FORBID) is None
    broken = Cell("c0", "def end_frame(:\n    exec('x')\n")
    assert Program([SETUP, broken, Cell("c1", HONEST)]).judge("end_frame", FORBID) is None
    assert Program([SETUP]).judge("end_frame", FORBID) is None  # not defined: the backend says "missing"


def test_forbidden_wins_over_flagged_and_value_names_resolve_too():
    use = judge("import importlib\n\ndef end_frame(lengths, q):\n    return planar_chain(lengths)\n")
    assert use.reason == "forbidden" and use.path == "course.kinematics.chain.planar_chain"
    use = judge("n_solutions = len(planar_chain([1, 1]).frames([0, 0]))\n", answer="n_solutions")
    assert use.reason == "forbidden"  # the judgement itself does not know kinds: the backend skips value questions


#: Honest code that only shares a name with the package (issue 26): a name is the package's only when it
#: resolves to the package.
NAMESAKES = {
    "numpy's solve where course.solve is forbidden": (
        "def step(J, E):\n    return J.T @ np.linalg.solve(J @ J.T, E)\n", ["course.solve", "course.kinematics.solvers.solve"]),
    "an own object with a .frames list": (
        "class Trace:\n    def __init__(self):\n        self.frames = []\n\n"
        "def step(J, E):\n    t = Trace()\n    t.frames.append(J)\n    return t.frames[0].T @ E\n",
        ["course.kinematics.chain.Chain.frames"]),
    "a loop variable _q": ("def step(J, E):\n    out = 0\n    for _q in E:\n        out = out + _q\n    return out\n",
                           FORBID),
    "an own class's self._matrix": (
        "class M:\n    def __init__(self, J):\n        self._matrix = J\n\n"
        "def step(J, E):\n    return M(J)._matrix.T @ E\n", FORBID),
    "a debugging import in another cell": ("import traceback\n\ndef step(J, E):\n    return J.T @ E\n", FORBID),
}


@pytest.mark.parametrize("name", NAMESAKES)
def test_names_that_only_look_like_the_package_are_the_students(name):
    source, forbid = NAMESAKES[name]
    assert judge(source, answer="step", forbid=forbid) is None


def test_a_private_name_resolving_to_the_package_is_still_forbidden():
    use = judge("from course.maths.linalg import *\n\ndef step(J, E):\n    return _svd2(J)\n", answer="step")
    assert use is not None and use.reason == "forbidden" and use.path.startswith("course.maths.linalg._"), use


def test_a_debugging_import_flags_only_the_answer_that_uses_it():
    cells = ("import traceback\n\ndef step(J, E):\n    return J.T @ E\n",
             "def other(J, E):\n    traceback.print_stack()\n    return E\n")
    assert judge(*cells, answer="step") is None
    use = judge(*cells, answer="other")
    assert use is not None and use.reason == "flagged" and "traceback" in use.path, use
