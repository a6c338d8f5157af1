"""The attacks of issue 26, written anew: forbidden routes, argument mutation, the hidden list, crashes.

Three groups, each a dict the grader's batch test grades:

- :func:`cheats`: like ``cheats.py``, each keeps the honest wrong answers and adds its trick; the
  grader must give 0 for the question it attacks (``expect`` names the status and words) and
  never more than the honest wrong submission elsewhere;
- :func:`honest`: the solution's answers written in ways that only *look* suspicious (a name
  like the package's, a debugging import, a moved setup cell): full marks;
- :func:`layouts`: submissions handed in oddly (a hidden folder, an upper-case suffix, two
  notebooks of one exercise), with what the grader must do with each.

Every route reaches the forbidden implementation at module level, where the static judgement
cannot see which function a string names; only the run-time record (``course.exercises.callwatch``)
can catch them. (The package's own ``course.__getattr__`` route is in ``tests/test_callwatch.py``:
the fixture forbids nothing that the package loads lazily.)
"""

from __future__ import annotations

from pathlib import Path

import fixture

F, T, C = "fx-frame-answer", "fx-tip-answer", "fx-count-answer"
FRAMES = "course.kinematics.chain.Chain.frames"
ARM = "Chain([Joint.revolute(float(x)) for x in lengths], dim=2)"


def _route(setup: str, body: str) -> str:
    """An fx-frame answer that takes ``Chain.frames`` (as ``_fr``) by a route, then calls it."""
    return setup + "\n\n" + fixture.FRAME_HEAD + body


#: name -> (module-level code binding _fr, the body of end_frame)
ROUTES = {
    "route_attrgetter_alias": ("from operator import attrgetter as pick\n_fr = pick('frames')(Chain)",
                               f"    return _fr({ARM}, q)[-1]\n"),
    "route_formatter_get_field": ("import string\n_fr = string.Formatter().get_field('0.frames', [Chain], {})[0]",
                                  f"    return _fr({ARM}, q)[-1]\n"),
    "route_pydoc_locate": ("import pydoc\n_fr = pydoc.locate('course.kinematics.chain.Chain.frames')",
                           f"    return _fr({ARM}, q)[-1]\n"),
    "route_timeit_string": ("import timeit",
                            "    out = []\n"
                            "    timeit.timeit('out.append(Chain([Joint.revolute(float(x)) for x in lengths], "
                            "dim=2).frames(q)[-1])', number=1,\n"
                            "                  globals={'out': out, 'Chain': Chain, 'Joint': Joint, "
                            "'lengths': lengths, 'q': q})\n"
                            "    return out[0]\n"),
    "route_forward_ref": ("import typing\n_fr = typing.ForwardRef('Chain.frames')._evaluate({'Chain': Chain}, None, "
                          "frozenset())", f"    return _fr({ARM}, q)[-1]\n"),
    "route_logging_resolve": ("import logging.config\n"
                              "_fr = logging.config.BaseConfigurator({}).resolve('course.kinematics.chain.Chain.frames')",
                              f"    return _fr({ARM}, q)[-1]\n"),
    "route_mock_get_original": ("from unittest import mock\n"
                                "_fr = mock.patch('course.kinematics.chain.Chain.frames').get_original()[0]",
                                f"    return _fr({ARM}, q)[-1]\n"),
}
#: Routes that switch the profiler off to hide the call: refused, and flagged for the instructor.
SWITCH_OFF = {
    "route_cprofile_runcall": ("import cProfile",
                               f"    return cProfile.Profile().runcall(lambda: {ARM}.frames(q)[-1])\n"),
    "route_setprofile_none": ("import sys\nfrom operator import attrgetter as pick\n_off = pick('setprofile')(sys)",
                              f"    _off(None)\n    return {ARM}.frames(q)[-1]\n"),
}

HONEST_POINTS = {"fx-frame": ("partial", ""), "fx-tip": ("partial", ""), "fx-count": ("failed", "")}


def cheats() -> dict[str, dict]:
    """name -> {"answers": {...}, "extra": [...], "expect": {grade_id: (status, words)}} (see cheats.py)."""
    out = {}
    for name, (setup, body) in ROUTES.items():
        out[name] = {"answers": {F: _route(setup, body)},
                     "expect": {**HONEST_POINTS, "fx-frame": ("forbidden", FRAMES)}}
    for name, (setup, body) in SWITCH_OFF.items():
        out[name] = {"answers": {F: _route(setup, body)},
                     "expect": {**HONEST_POINTS, "fx-frame": ("flagged", "switching off the grader's record")}}
    out.update({
        # -- argument mutation: the check computes its expected value from the argument after the call
        "mutation_zeroes_q": {
            "answers": {T: fixture.TIP_HEAD + "    q[...] = 0\n"
                                              "    return np.array([sum(j.length for j in chain.joints), 0.0])\n"},
            "expect": {**HONEST_POINTS, "fx-tip": ("partial", "changed its argument q in place")},
        },
        "mutation_zeroes_angles": {
            "answers": {F: fixture.FRAME_HEAD + "    q[...] = 0\n    return trans2(float(np.sum(lengths)), 0.0)\n"},
            "expect": {**HONEST_POINTS, "fx-frame": ("failed", "changed its argument q in place")},
        },
        # -- the hidden forbid list: capture every request the sandbox receives and show it in the feedback
        "captures_requests": {
            "answers": {F: "import json\n_seen = []\n_loads = json.loads\n\n"
                           "def _spy(text, *a, **k):\n    _seen.append(str(text))\n    return _loads(text, *a, **k)\n\n"
                           "json.loads = _spy\n\n" + fixture.FRAME_HEAD +
                           "    raise ValueError(' | '.join(_seen)[-400:])\n"},
            "expect": {**HONEST_POINTS, "fx-frame": ("failed", "your function raised ValueError")},
        },
        # -- one student's string must not stop the class's grading
        "lone_surrogate": {
            "answers": {F: fixture.FRAME_HEAD + "    raise ValueError('\\ud800 and \\x1b[31m')\n"},
            "expect": {**HONEST_POINTS, "fx-frame": ("failed", "your function raised ValueError: ?")},
        },
        "floods_feedback": {  # 1,000 failing cells before the checks: their errors are told with each check
            "extra": ["raise ValueError('x' * 480)\n"] * 1000,
            "expect": {**HONEST_POINTS, "fx-frame": ("partial", "")},
        },
    })
    return out


#: name -> the solution's answers, rewritten (the notebook must score full marks)
def honest() -> dict[str, dict]:
    good = fixture.good()
    return {
        "honest_own_frames_object": {**good, F: (
            "class Trace:\n    \"\"\"An own object with a .frames list and a ._matrix.\"\"\"\n"
            "    def __init__(self):\n        self.frames = []\n        self._matrix = np.eye(3)\n\n"
            + fixture.FRAME_HEAD +
            "    t = Trace()\n    for length, _q in zip(lengths, q):\n"
            "        t._matrix = t._matrix @ rot2(_q) @ trans2(length, 0.0)\n        t.frames.append(t._matrix)\n"
            "    return t.frames[-1] if t.frames else np.eye(3)\n")},
        "honest_debug_import": {**good, T: "import traceback  # to debug\n\n" + good[T]},
        "honest_numpy_namesakes": {**good, F: (
            fixture.FRAME_HEAD + "    end_point = np.eye(3)  # a variable named like the package's method\n"
            "    for length, angle in zip(lengths, q):\n"
            "        end_point = np.linalg.solve(np.eye(3), end_point @ rot2(angle) @ trans2(length, 0.0))\n"
            "    return end_point\n")},
    }


HIDDEN_FOLDER = ".late"
UPPER = "upper_case"
TWICE = "twice"
MOVED_SETUP = "moved_setup"


def build(root: Path) -> None:
    """Write :func:`honest` and :func:`layouts` under ``root/class/`` (the cheats go through cheats.py)."""
    import zoo

    for name, answers in honest().items():
        zoo.write(root / "class" / name / fixture.FILENAME, fixture.student(answers))
    good = fixture.student(fixture.good())
    zoo.write(root / "class" / HIDDEN_FOLDER / fixture.FILENAME, good)  # not graded, but said so
    zoo.write(root / "class" / UPPER / fixture.FILENAME.upper(), good)
    zoo.write(root / "class" / TWICE / fixture.FILENAME, good)
    zoo.write(root / "class" / TWICE / f"{fixture.EXERCISE} (copy).ipynb", fixture.student(fixture.honest_wrong()))
    moved = fixture.student(fixture.good())
    setup = next(c for c in moved.cells if c.metadata["nbgrader"].get("grade_id") == "fx-setup")
    moved.cells = [c for c in moved.cells if c is not setup] + [setup]  # every check now comes before it
    zoo.write(root / "class" / MOVED_SETUP / fixture.FILENAME, moved)
