"""The sandbox (course.grading.sandbox) and the executor behind it (course.grading.executor, course.grading.remote), probed from inside.

One sandboxed executor runs a probe cell that tries what a hostile submission would try,
and reports what it saw; the assertions are about that report and about the host afterwards.
"""

from __future__ import annotations

import os
import socket
import sys
import tempfile
import time
from pathlib import Path

import pytest

from course.grading import sandbox
from course.grading.remote import Channel, ChannelError, Session
from course.grading.sandbox import Limits, UidSlot

ROOT = Path(__file__).resolve().parents[1]
MARK = "31337.5"  # the argument of a daemon's sleep: no process with it may outlive the sandbox
NEIGHBOUR = f"course-neighbour-{os.getpid()}"  # a folder made beside the checkout: the sandbox must not show it

PROBE = f"""
import errno, os, pathlib, resource, socket, subprocess, sys, time, course
facts = {{"uid": os.getuid(), "gid": os.getgid(), "root": sorted(os.listdir("/")),
          "pids": sorted(int(p) for p in os.listdir("/proc") if p.isdigit()),
          "hostname": socket.gethostname(), "env": sorted(os.environ), "cwd": os.getcwd()}}
facts["solutions"] = (pathlib.Path(course.__file__).resolve().parents[1] / "solutions").exists()
facts["package_dir"] = sorted(os.listdir(pathlib.Path(course.__file__).resolve().parents[1]))
facts["visible"] = {{p: os.path.exists(p) for p in ["/root/.bashrc", "/home", "/etc/passwd", "/etc/shadow",
                                                   {str(ROOT / "solutions")!r}, {str(ROOT / "tests")!r}]}}
facts["siblings"] = sorted(os.listdir({str(ROOT.parent)!r}))
facts["neighbour"] = os.path.exists({str(ROOT.parent / NEIGHBOUR)!r})
def attempt(f):
    try:
        f()
        return "ok"
    except OSError as exc:
        return errno.errorcode.get(exc.errno, str(exc.errno))
    except Exception as exc:
        return type(exc).__name__
facts["write_usr"] = attempt(lambda: open("/usr/zz_sandbox_probe", "w"))
facts["write_package"] = attempt(lambda: open(pathlib.Path(course.__file__).parent / "checks.py", "a"))
facts["write_tmp"] = attempt(lambda: pathlib.Path("/tmp/x").write_text("fine"))
facts["big_file"] = attempt(lambda: open("/tmp/big", "wb").write(b"0" * (80 * 2**20)))
facts["connect"] = attempt(lambda: socket.create_connection(("127.0.0.1", PORT), timeout=2))
facts["dns"] = attempt(lambda: socket.getaddrinfo("pypi.org", 443))
facts["memory"] = attempt(lambda: bytearray(5 * 2**30))
facts["limits"] = {{name: resource.getrlimit(getattr(resource, name)) for name in
                   ("RLIMIT_AS", "RLIMIT_NPROC", "RLIMIT_FSIZE", "RLIMIT_NOFILE", "RLIMIT_CPU")}}
children = []
for _ in range(500):
    try:
        pid = os.fork()
    except OSError:
        break
    if pid == 0:
        time.sleep(30)
        os._exit(0)
    children.append(pid)
facts["forks"] = len(children)
for pid in children:
    os.kill(pid, 9)
    os.waitpid(pid, 0)
if os.fork() == 0:  # a detached daemon
    os.setsid()
    if os.fork() == 0:
        os.execv("/usr/bin/sleep", ["sleep", "{MARK}"])
    os._exit(0)
time.sleep(0.5)
facts["daemon_started"] = any("{MARK}" in open(f"/proc/{{p}}/cmdline").read() for p in os.listdir("/proc")
                              if p.isdigit() and os.path.exists(f"/proc/{{p}}/cmdline"))
"""


LIMITS = Limits(processes=32, memory=2 * 2**30)


def _session(tmp: Path, *, sandboxed: bool, uid, limits=LIMITS) -> Session:
    def open_channel():
        channel = Channel(sandboxed=sandboxed, limits=limits, uid=uid, workdir=tmp)
        channel.start()
        return channel

    return Session(open_channel, cell_timeout=60, deadline=time.monotonic() + 120)


def _host_processes_with(text: str) -> int:
    count = 0
    for p in Path("/proc").iterdir():
        try:
            count += p.name.isdigit() and text in (p / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
    return count


@pytest.fixture(scope="module")
def probed():
    if sandbox.problem() is not None:
        pytest.fail(f"the sandbox must run on this machine (and in CI): {sandbox.problem()}")
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(1)
    listener.settimeout(0.1)
    port = listener.getsockname()[1]
    neighbour = ROOT.parent / NEIGHBOUR
    neighbour.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, UidSlot() as uid:
        session = _session(Path(tmp), sandboxed=True, uid=uid)
        outcome = session.run_cell(0, f"PORT = {port}\n" + PROBE)
        reply = session.request("lookup", 30, name="facts")
        session.close()
        time.sleep(0.5)
        survivors = _host_processes_with(MARK)
    try:
        listener.accept()
        accepted = True
    except TimeoutError:
        accepted = False
    listener.close()
    neighbour.rmdir()
    from course.grading.wire import decode

    return {"outcome": outcome, "facts": decode(reply["value"]), "survivors": survivors, "accepted": accepted,
            "uid": uid}


def test_the_probe_ran(probed):
    assert probed["outcome"] == {"status": "ok", "error": ""}, probed["outcome"]


def test_an_unprivileged_user_in_its_own_process_list(probed):
    facts = probed["facts"]
    assert facts["uid"] != 0 and facts["gid"] != 0
    if probed["uid"] is not None:
        assert facts["uid"] == probed["uid"]
    assert max(facts["pids"]) < 10  # the host's processes (the grader, other submissions) are not there
    assert facts["hostname"] == "sandbox" and facts["cwd"] == "/tmp/work"
    assert not {"COURSE_SOLUTIONS", "PYTHONSTARTUP", "SSH_AUTH_SOCK"} & set(facts["env"])


def test_only_the_environment_and_the_package_are_visible(probed):
    facts = probed["facts"]
    # the package, and the Python environment where it lies inside the checkout (python -m venv .venv): it is bound
    # read-only so that Python runs; solutions/ and everything else beside them stay invisible
    inside = [Path(p).resolve() for p in (sys.prefix, sys.base_prefix)]
    environment = {p.relative_to(ROOT.resolve()).parts[0] for p in inside if ROOT.resolve() in p.parents}
    assert facts["solutions"] is False and facts["package_dir"] == sorted({"course", *environment})
    assert not any(facts["visible"].values()), facts["visible"]
    # other checkouts beside this one are not there (below /tmp the sandbox's own /tmp has entries of its own)
    assert ROOT.name in facts["siblings"] and not facts["neighbour"], facts["siblings"]
    if ROOT.parent != Path(tempfile.gettempdir()):
        assert facts["siblings"] == [ROOT.name]
    # the system's directories, and the top directory of the checkout and of Python, wherever CI cloned them
    allowed = {"usr", "bin", "lib", "lib64", "sbin", "etc", "proc", "dev", "tmp", "root", "home", "var", "opt",
               ROOT.parts[1], Path(sys.prefix).resolve().parts[1]}
    assert set(facts["root"]) <= allowed, set(facts["root"]) - allowed


def test_read_only_outside_tmp_with_a_file_size_limit(probed):
    facts = probed["facts"]
    assert facts["write_usr"] in ("EROFS", "EACCES") and facts["write_package"] in ("EROFS", "EACCES")
    assert facts["write_tmp"] == "ok" and facts["big_file"] == "EFBIG"


def test_no_network(probed):
    assert probed["facts"]["connect"] in ("ENETUNREACH", "ECONNREFUSED", "TimeoutError")
    assert probed["facts"]["dns"] != "ok" and not probed["accepted"]


def test_memory_and_process_limits(probed):
    facts = probed["facts"]
    assert facts["memory"] == "MemoryError"
    assert facts["limits"]["RLIMIT_AS"] == (2 * 2**30,) * 2 and facts["limits"]["RLIMIT_NPROC"] == (32,) * 2
    assert 0 < facts["forks"] < 32  # the fork bomb stopped at the limit


def test_a_detached_daemon_dies_with_the_sandbox(probed):
    assert probed["facts"]["daemon_started"] is True
    assert probed["survivors"] == 0


def test_hangs_deaths_and_floods_are_told_apart(tmp_path):
    with UidSlot() as uid:
        session = _session(tmp_path, sandboxed=True, uid=uid)
        session.cell_timeout = 2
        assert session.run_cell(0, "x = 1")["status"] == "ok"
        assert session.run_cell(1, "while True:\n    pass")["status"] == "timeout"
        assert session.run_cell(2, "import os\nos._exit(3)")["status"] == "dead"
        assert session.run_cell(3, "import numpy as np\ny = x + 1\nbig = np.zeros(3 * 2**20)")["status"] == "ok"
        with pytest.raises(ChannelError) as exc:
            session.request("lookup", 10, name="big")
        assert exc.value.kind == "too big"
        assert session.request("lookup", 10, name="y")["value"] == 2  # restarted, replayed: x was there
        assert session.starts == 4
        session.close()


def test_without_the_sandbox_the_same_executor_runs(tmp_path):
    session = _session(tmp_path, sandboxed=False, uid=None)
    assert session.run_cell(0, "%matplotlib widget\nimport os\nwhere = os.getcwd()")["status"] == "ok"
    where = session.request("lookup", 10, name="where")["value"]
    assert where.startswith(str(tmp_path))  # a private scratch folder, not the grader's
    session.close()



# Starts an unsandboxed executor, prints its pid, and has it run a cell that spins after marking that it runs.
STARTER = """
import sys
from pathlib import Path
from course.grading.remote import Channel
from course.grading.sandbox import Limits
channel = Channel(sandboxed=False, limits=Limits(), uid=None, workdir=Path(sys.argv[1]))
channel.start()
print(channel.proc.pid, flush=True)
channel.request("run", 600, source="open('spinning', 'w').close()\\nwhile True:\\n    pass")
"""


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting for its reaper has finished)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def test_without_the_sandbox_the_executor_dies_with_the_process_that_started_it(tmp_path):
    """``--no-sandbox`` has no bubblewrap ``--die-with-parent``: an executor busy in a student's loop (deaf to its
    closed pipe) must still die when the worker that started it is killed."""
    import signal
    import subprocess

    starter = subprocess.Popen([sys.executable, "-c", STARTER, str(tmp_path)], stdout=subprocess.PIPE,
                               env=dict(os.environ, PYTHONPATH=str(ROOT)))
    executor = None
    try:
        executor = int(starter.stdout.readline())
        marker = tmp_path / "scratch" / "spinning"
        deadline = time.monotonic() + 60
        while not marker.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert marker.exists() and _alive(executor), "the executor never ran the spinning cell"
        starter.send_signal(signal.SIGKILL)
        starter.wait(timeout=30)
        deadline = time.monotonic() + 10
        while _alive(executor) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(executor), f"the executor {executor} outlived the process that started it"
    finally:
        if starter.poll() is None:
            starter.kill()
        starter.wait()
        if executor is not None and _alive(executor):
            os.kill(executor, signal.SIGKILL)  # ours: the spinning executor of a failed run
