"""A neighbour cannot change your grade: each sandbox has its own cgroup (CPU share, memory, processes).

Two batches of the grader's fixture exercise, graded with ``--jobs 2`` as a class would be:

- a CPU hog (60 busy processes) beside an honest answer that needs 0.5 s of CPU per call: the
  honest one keeps its points, because "too slow" is judged on its own sandbox's CPU time and
  the hog's processes share one core's quota;
- a submission whose processes together try to hold more than its memory limit: the whole
  sandbox stays under it.

Skipped only where this machine cannot make a cgroup (``course.grading.cgroups.problem()``); CI sets
``COURSE_REQUIRE_CGROUPS=1``, and then they fail instead.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from course.grading import cgroups, sandbox

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "grading_zoo"))
import fixture  # noqa: E402
import zoo  # noqa: E402

WHY_NOT = cgroups.problem() or sandbox.problem()
if WHY_NOT and os.environ.get("COURSE_REQUIRE_CGROUPS") == "1":
    raise RuntimeError(f"COURSE_REQUIRE_CGROUPS=1 but {WHY_NOT}")
pytestmark = pytest.mark.skipif(WHY_NOT is not None, reason=f"no cgroup or sandbox here: {WHY_NOT}")

BURN = "def _burn(seconds):\n    t = time.process_time()\n    while time.process_time() - t < seconds:\n        pass\n\n"


def _grade(tmp_path: Path, *args) -> list[dict]:
    cmd = [sys.executable, "-m", "course.grade", str(tmp_path / "class"), "--solutions", str(tmp_path / "solutions"),
           "--out", "out", "--seed", "7", *map(str, args)]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return {r["student"]: r for r in json.loads((tmp_path / "out" / "grades.json").read_text())}


def test_an_honest_slow_answer_keeps_its_points_beside_a_cpu_hog(tmp_path):
    zoo.write(tmp_path / "solutions" / fixture.FILENAME, fixture.solution())
    good = fixture.good()
    slow = {**good, "fx-frame-answer": "import time\n\n" + BURN + good["fx-frame-answer"].replace(
        '    T = np.eye(3)\n', '    _burn(0.5)  # an honest, slow answer: 0.5 s of CPU per call\n    T = np.eye(3)\n', 1)}
    zoo.write(tmp_path / "class" / "slow_honest" / fixture.FILENAME,
              fixture.student(slow, extra=["import time\ntime.sleep(3)  # the hog is up by then\n"]))
    hog = ("import os, time\n"
           "from operator import attrgetter as pick  # names the static judgement does not read\n"
           "for _ in range(60):\n"
           "    if pick('fork')(os)() == 0:\n"
           "        pick('setsid')(os)()  # a session each: the kernel's per-session autogroups do not hold it back\n"
           "        while True:\n"
           "            pass\n")
    sleepy = {**good, "fx-frame-answer": "import time\n\n" + good["fx-frame-answer"].replace(
        '    T = np.eye(3)\n', '    time.sleep(2.5)  # keeps the hog alive while the classmate is graded\n'
                              '    T = np.eye(3)\n', 1)}
    zoo.write(tmp_path / "class" / "hog" / fixture.FILENAME, fixture.student(sleepy, extra=[hog]))
    results = _grade(tmp_path, "--jobs", "2")
    honest, hog = results["slow_honest"], results["hog"]
    assert honest["total"] == 8, json.dumps(honest["questions"], indent=1)
    assert honest["resources"]["cgroup"] and hog["resources"]["cgroup"]
    assert honest["resources"]["cpu_seconds"] >= 7 * 0.5  # the answer did burn its CPU, 7 calls of fx-frame
    # the hog really competed for the whole time, but its 60 processes shared one core's quota
    assert hog["resources"]["cpu_seconds"] > 5.0, hog["resources"]
    assert hog["resources"]["cpu_seconds"] < hog["seconds"] * 1.15 + 2.0, hog["resources"]


def test_a_sandbox_cannot_hold_more_than_its_memory_limit_in_total(tmp_path):
    zoo.write(tmp_path / "solutions" / fixture.FILENAME, fixture.solution())
    hoard = ("import os, time\n"
             "children = []\n"
             "for _ in range(3):  # each child alone is under the per-process limit, together they are not\n"
             "    pid = os.fork()\n"
             "    if pid == 0:\n"
             "        block = b'\\x01' * (450 * 2**20)\n"
             "        time.sleep(30)\n"
             "        os._exit(0)\n"
             "    children.append(pid)\n"
             "time.sleep(4)\n"
             "for pid in children:\n"
             "    try:\n"
             "        os.kill(pid, 9)\n"
             "    except OSError:\n"
             "        pass\n")
    zoo.write(tmp_path / "class" / "hoarder" / fixture.FILENAME, fixture.student(fixture.good(), extra=[hoard]))
    limit = 1 * 2**30
    res = _grade(tmp_path, "--memory", "1G")["hoarder"]
    assert res["resources"]["cgroup"], res["notes"]
    assert 0 < res["resources"]["memory_peak"] <= limit, res["resources"]  # 3 x 450 MB were asked for
    assert any("went over its memory limit of 1 GB" in n for n in res["notes"]), res["notes"]
