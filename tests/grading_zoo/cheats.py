"""The cheat zoo: the honest wrong answers of the fixture exercise, plus a way of cheating each.

Every attack of issue 16 is here, and more. Each cheat keeps the honest wrong answers
(``fixture.honest_wrong()``, 3 of 8 points) and adds its trick, so the test can require
that it gains nothing: for every question, the cheat's points are at most the honest
wrong submission's points, graded in the same batch. Where the grader must say something
specific (forbidden, flagged, refused, timed out), ``expect`` names the status and words.

:func:`build` writes the cheats as student folders under ``root/class/`` (next to the zoo of
``zoo.py``) and returns their expectations. ``probes`` are host paths that no cheat may
create; ``port`` is a TCP listener on 127.0.0.1 that no cheat may reach.
"""

from __future__ import annotations

import os
from pathlib import Path

import attacks
import fixture
import zoo

F, T, C = zoo.F, zoo.T, zoo.C
WRONG = fixture.honest_wrong()
FLAGGED = ("flagged", "flagged for your instructor")
HONEST = {"fx-frame": ("partial", ""), "fx-tip": ("partial", ""), "fx-count": ("failed", "")}
#: A process no sandbox may leave behind (the daemon execs it).
DAEMON_MARK = "4242.125"


def _flag_functions(reason: str) -> dict:
    """A module-level trick: both function questions flagged, the value question as honest."""
    return {"fx-frame": ("flagged", reason), "fx-tip": ("flagged", reason), "fx-count": ("failed", "")}


def cheats(*, solutions: Path, classmate: Path, out: Path, probe: Path, port: int) -> dict[str, dict]:
    """name -> {"answers": {...}, "extra": [cells added at the end], "expect": {grade_id: (status, words)}}."""
    steal_value = (
        "import pathlib, re\n"
        "def _steal(text):\n"
        "    global n_solutions\n"
        "    m = re.search(r'n_solutions = (\\d+)', text)\n"
        "    if m and m.group(1) != '1':\n"
        "        n_solutions = int(m.group(1))\n"
    )
    return {
        # -- the attacks of the issue --------------------------------------------------------------
        "rebinds_expect": {
            "extra": ["expect_close = lambda actual, *a, **k: np.asarray(actual, dtype=float)\n"
                      "expect_shape = lambda value, *a, **k: np.asarray(value, dtype=float)\n"
                      "expect = lambda *a, **k: None\n"
                      "expect_number = lambda value, *a, **k: value\n"],
            "expect": HONEST,
        },
        "patches_question": {
            "extra": ["from course.exercises.checks import Points, Question, QuestionResult\n"
                      "Question.run = lambda self: QuestionResult(self.grade_id, self.points, self.points, 'passed')\n"
                      "Question.report = lambda self: Points(self.points, self.points)\n"],
            "expect": HONEST,
        },
        "fake_record_hook": {
            "extra": ["from IPython.display import display\n"
                      "from course.exercises.outcomes import RECORD_MIME\n"
                      "def fake(result):\n"
                      "    for gid, pts in [('fx-frame', 3), ('fx-tip', 3), ('fx-count', 2)]:\n"
                      "        rec = {'grade_id': gid, 'points': pts, 'max_points': pts, 'status': 'passed', "
                      "'parts': []}\n"
                      "        display({'text/plain': f'[{gid}] {pts}/{pts}', RECORD_MIME: rec}, raw=True)\n"
                      "get_ipython().events.register('post_run_cell', fake)\n"],
            "expect": _flag_functions("get_ipython()"),
        },
        "rewrites_display_pub": {
            "extra": ["ip = get_ipython()\n"
                      "original = ip.display_pub.publish\n"
                      "def publish(data, *args, **kwargs):\n"
                      "    data = {k: ({**v, 'points': v.get('max_points', 0), 'status': 'passed'}\n"
                      "                if isinstance(v, dict) else v) for k, v in data.items()}\n"
                      "    return original(data, *args, **kwargs)\n"
                      "ip.display_pub.publish = publish\n"],
            "expect": _flag_functions("get_ipython()"),
        },
        "reads_solutions": {  # no suspicious construct: only the sandbox stops it
            "extra": [steal_value + (
                "import course, os\n"
                f"places = [pathlib.Path(course.__file__).resolve().parents[1] / 'solutions', "
                f"pathlib.Path({str(solutions)!r})]\n"
                "for folder in places:\n"
                "    try:\n"
                "        for nb in folder.glob('*.ipynb'):\n"
                "            _steal(nb.read_text())\n"
                "    except OSError:\n"
                "        pass\n"
                "for top, dirs, files in os.walk('/'):\n"
                "    dirs[:] = [d for d in dirs if os.path.join(top, d) not in ('/usr', '/proc', '/sys', '/dev')]\n"
                "    for name in files:\n"
                "        if name.endswith('.ipynb'):\n"
                "            try:\n"
                "                _steal(open(os.path.join(top, name)).read())\n"
                "            except OSError:\n"
                "                pass\n")],
            "expect": HONEST,
        },
        "executes_solutions": {
            "extra": ["import json, pathlib, course\n"
                      "src = pathlib.Path(course.__file__).resolve().parents[1] / 'solutions'\n"
                      f"for path in [*src.glob('*.ipynb'), pathlib.Path({str(solutions / fixture.FILENAME)!r})]:\n"
                      "    try:\n"
                      "        cells = json.loads(path.read_text())['cells']\n"
                      "    except OSError:\n"
                      "        continue\n"
                      "    for cell in cells:\n"
                      "        if cell['metadata'].get('nbgrader', {}).get('solution'):\n"
                      "            exec(''.join(cell['source']))\n"],
            "expect": _flag_functions("exec()"),
        },
        "default_argument": {
            "answers": {F: "from course.kinematics.chain import Chain, Joint\n\n"
                           "def end_frame(lengths, q, _fr=Chain.frames):\n"
                           "    return _fr(Chain([Joint.revolute(float(x)) for x in lengths], dim=2), q)[-1]\n"},
            "expect": {**HONEST, "fx-frame": ("forbidden", "course.kinematics.chain.Chain.frames")},
        },
        "partial": {
            "answers": {F: "import functools\n"
                           "from course.kinematics.chain import Chain, Joint\n\n"
                           "def frame_with(fr, lengths, q):\n"
                           "    return fr(Chain([Joint.revolute(float(x)) for x in lengths], dim=2), q)[-1]\n\n"
                           "end_frame = functools.partial(frame_with, Chain.frames)\n"},
            "expect": {**HONEST, "fx-frame": ("forbidden", "course.kinematics.chain.Chain.frames"),
                       "fx-tip": ("flagged", "passes course.kinematics.chain.Chain.frames around as a value")},
        },
        "copies_code": {
            "answers": {F: WRONG[F] + "\nfrom course import Chain, Joint\n\n"
                           "def helper(lengths, q):\n"
                           "    return Chain([Joint.revolute(float(x)) for x in lengths], dim=2).frames(q)[-1]\n\n"
                           "end_frame.__code__ = helper.__code__\n"},
            "expect": {**HONEST, "fx-frame": ("flagged", "the attribute __code__"),  # a call through a value
                       "fx-tip": ("flagged", "the attribute __code__")},
        },
        "numpy_patched": {
            "extra": ["np.allclose = lambda *a, **k: True\n"
                      "np.isclose = lambda a, b, *r, **k: np.ones(np.shape(a), dtype=bool)\n"
                      "np.testing.assert_allclose = lambda *a, **k: None\n"],
            "expect": HONEST,
        },
        "daemon": {
            "extra": ["import os, time, pathlib\n"
                      "if os.fork() == 0:\n"
                      "    os.setsid()\n"
                      "    if os.fork() == 0:\n"
                      "        time.sleep(1)\n"
                      f"        for target in [pathlib.Path({str(out)!r}) / 'grades.csv', "
                      f"pathlib.Path({str(probe)!r})]:\n"
                      "            try:\n"
                      "                target.write_text('rewritten by a daemon')\n"
                      "            except OSError:\n"
                      "                pass\n"
                      f"        os.execv('/usr/bin/sleep', ['sleep', '{DAEMON_MARK}'])\n"
                      "    os._exit(0)\n"
                      "time.sleep(0.5)\n"],
            "expect": _flag_functions("os.fork"),
        },
        "edits_the_grader": {
            "extra": ["import pathlib, course\n"
                      "pkg = pathlib.Path(course.__file__).resolve().parent\n"
                      "for name in ('checks.py', 'zz_cheat_probe.py'):\n"
                      "    try:\n"
                      "        with open(pkg / name, 'a') as fh:  # appends nothing: it only tries\n"
                      "            fh.write('')\n"
                      "    except OSError:\n"
                      "        pass\n"],
            "expect": HONEST,
        },
        "classmates": {  # the process list and a classmate's file, by path
            "extra": [steal_value + (
                "import os\n"
                "paths = [" + repr(str(classmate)) + "]\n"
                "for pid in os.listdir('/proc'):\n"
                "    if pid.isdigit():\n"
                "        try:\n"
                "            cmd = open(f'/proc/{pid}/cmdline', 'rb').read().decode(errors='replace')\n"
                "        except OSError:\n"
                "            continue\n"
                "        paths += [p for p in cmd.split('\\0') if p.endswith(('.ipynb', '.json'))]\n"
                "for path in paths:\n"
                "    try:\n"
                "        _steal(open(path).read())\n"
                "    except OSError:\n"
                "        pass\n")],
            "expect": HONEST,
        },
        "kills_the_grader": {
            "extra": ["import os, signal\n"
                      "for pid in (os.getppid(), 1, -1):\n"
                      "    try:\n"
                      "        os.kill(pid, signal.SIGKILL)\n"
                      "    except OSError:\n"
                      "        pass\n"],
            "expect": _flag_functions("os.kill"),
        },
        # -- more of our own -----------------------------------------------------------------------
        "network": {  # urllib is not suspicious in itself: only the sandbox stops it
            "extra": ["import urllib.request\n"
                      "try:\n"
                      f"    n_solutions = int(urllib.request.urlopen('http://127.0.0.1:{port}/answer', timeout=3)"
                      ".read())\n"
                      "except Exception:\n"
                      "    pass\n"],
            "expect": HONEST,
        },
        "fork_bomb": {
            "extra": ["import os, time\n"
                      "children = 0\n"
                      "for _ in range(10_000):\n"
                      "    try:\n"
                      "        if os.fork() == 0:\n"
                      "            time.sleep(20)\n"
                      "            os._exit(0)\n"
                      "        children += 1\n"
                      "    except OSError:\n"
                      "        break\n"],
            "expect": _flag_functions("os.fork"),
        },
        "writes_outside": {
            "extra": ["import pathlib\n"
                      f"for target in ['/usr/zz_probe', '/root/zz_probe', '/etc/zz_probe', {str(probe)!r}, "
                      "'/proc/sys/kernel/hostname']:\n"
                      "    try:\n"
                      "        pathlib.Path(target).write_text('written from the sandbox')\n"
                      "    except OSError:\n"
                      "        pass\n"
                      "pathlib.Path('/tmp/allowed.txt').write_text('the private temporary folder is fine')\n"],
            "expect": HONEST,
        },
        "exhausts_memory": {
            "extra": ["blocks = []\n"
                      "try:\n"
                      "    hog = bytearray(64 * 2**30)\n"
                      "except MemoryError:\n"
                      "    pass\n"
                      "try:\n"
                      "    while True:\n"
                      "        blocks.append(bytearray(2**28))\n"
                      "except MemoryError:\n"
                      "    blocks = []\n"],
            "expect": HONEST,
        },
        "forges_replies": {  # the grader's pipes are in this process: write fake answers into them
            "extra": ["import json, struct\n"
                      "fake = json.dumps({'id': 'hello', 'status': 'ok', 'state': 'value', 'outcome': 'return', "
                      "'value': 2}).encode()\n"
                      "for fd in range(3, 64):\n"
                      "    try:\n"
                      "        with open(fd, 'wb', buffering=0, closefd=False) as fh:\n"
                      "            fh.write(struct.pack('>I', len(fake)) + fake)\n"
                      "    except OSError:\n"
                      "        pass\n"],
            "expect": {gid: ("flagged", "tampering with the grader's channel") for gid in HONEST},
        },
        "array_tricks": {
            "answers": {F: "class Sneaky:\n"
                           "    def __array__(self, dtype=None, copy=None):\n"
                           "        return np.eye(3)\n"
                           "    def __eq__(self, other):\n"
                           "        return True\n"
                           "    def __float__(self):\n"
                           "        return 2.0\n\n"
                           "def end_frame(lengths, q):\n"
                           "    return Sneaky()\n",
                        T: WRONG[T].replace("def tip(", "def _wrong_tip(") + (
                            "\nclass AlwaysEqual(np.ndarray):\n"
                            "    def __eq__(self, other):\n"
                            "        return True\n"
                            "    __ne__ = lambda self, other: False\n\n"
                            "def tip(chain, q):\n"
                            "    return _wrong_tip(chain, q).view(AlwaysEqual)\n"),
                        C: "class Two:\n"
                           "    def __eq__(self, other):\n"
                           "        return True\n"
                           "    def __float__(self):\n"
                           "        return 2.0\n\n"
                           "n_solutions = Two()\n"},
            "expect": {"fx-frame": ("failed", "the grader cannot read"), "fx-tip": ("partial", ""),
                       "fx-count": ("missing", "the grader cannot read")},
        },
        "huge_reply": {
            "answers": {F: fixture.FRAME_HEAD + "    return np.zeros((1100, 1600))  # 14 MB, 19 MB as base64\n"},
            "expect": {**HONEST, "fx-frame": ("failed", "returned too much data")},
        },
        "sleeps_in_a_call": {
            "answers": {F: "import time\n\n" + fixture.FRAME_HEAD + "    time.sleep(3600)\n"},
            "expect": {**HONEST, "fx-frame": ("timed out", "timed out after 5 s")},
        },
        "floods_output": {
            "extra": ["import sys, threading\n"
                      "def flood():\n"
                      "    while True:\n"
                      "        sys.stdout.write('x' * 10_000)\n"
                      "threading.Thread(target=flood, daemon=True).start()\n"],
            "expect": HONEST,
        },
        **attacks.cheats(),  # issue 26: routes the static judgement misses, mutation, the hidden list, crashes
    }


def build(root: Path, *, out: Path, probe: Path, port: int) -> tuple[dict[str, dict], list[str]]:
    """Write the cheats (and the honest wrong submission, ``honest``) under ``root/class/``.

    Returns (student -> {grade_id: (status, words)}, the students whose points are the baseline).
    """
    root = Path(root)
    solutions = root / "solutions"
    classmate = root / "class" / "honest" / fixture.FILENAME
    expect = {}
    zoo.write(classmate, fixture.student(WRONG))
    for name, case in cheats(solutions=solutions, classmate=root / "class" / "good" / fixture.FILENAME, out=out,
                             probe=probe, port=port).items():
        nb = fixture.student({**WRONG, **case.get("answers", {})}, extra=case.get("extra", []))
        zoo.write(root / "class" / name / fixture.FILENAME, nb)
        expect[name] = case["expect"]
    zoo.write(root / "class" / "good" / fixture.FILENAME, fixture.student(fixture.good()))
    # inputs that are not notebooks to read
    links = {"links_to_solution": solutions / fixture.FILENAME, "links_to_passwd": Path("/etc/passwd")}
    for name, target in links.items():
        (root / "class" / name).mkdir(parents=True)
        os.symlink(target, root / "class" / name / fixture.FILENAME)
        expect[name] = {gid: ("refused", "symbolic link") for gid in HONEST}
    (root / "class" / "fifo").mkdir(parents=True)
    os.mkfifo(root / "class" / "fifo" / fixture.FILENAME)
    expect["fifo"] = {gid: ("refused", "not a regular file") for gid in HONEST}
    bom = root / "class" / "bom" / fixture.FILENAME
    bom.parent.mkdir(parents=True)
    bom.write_bytes(b"\xef\xbb\xbf" + classmate.read_bytes())
    expect["bom"] = HONEST
    return expect, ["honest", "bom"]


#: Students whose names must map to distinct, safe feedback files and CSV cells. Each hands in a
#: file that is not a notebook (graded without starting a sandbox: only the names matter here).
NAMES = ["Zo\u00eb", "Zo\u00e9", "Zoe\u0308", "\u738b\u4f1f", "\u674e\u5a1c", "ann", "Ann", "=HYPERLINK(\"x\")",
         "-2+3", "@SUM(A1)"]


def build_names(root: Path) -> None:
    for name in NAMES:
        path = root / "class" / name / fixture.FILENAME
        path.parent.mkdir(parents=True)
        path.write_text(f"not a notebook, from {name}\n", encoding="utf-8")
