"""The sandbox that runs a submission's cells: bubblewrap namespaces plus resource limits.

:func:`launch` starts a command (the executor, :mod:`course.grading.executor`) in a Linux namespace
sandbox made by bubblewrap (Debian's ``bubblewrap``):

- no network (``--unshare-net``), its own process list (``--unshare-pid``: the host's
  processes, the grader's command line and other submissions are invisible), IPC and host name;
- a read-only view of ``/usr``, of the Python environment (``sys.prefix``) and of the ``course``
  package directory only (so ``solutions/`` beside it does not exist inside), a private
  writable ``/tmp`` (a size-limited tmpfs) and nothing else: not ``/root``, ``/home``, the
  output folder, the submissions or the grader's job files;
- under an unprivileged user id (one per concurrent job: process limits count per user),
  with no capabilities, and limits on memory, CPU time, processes, file size and open files
  (setrlimit);
- killed with every process it started when its parent goes (``--die-with-parent``: the
  sandbox's first process is the init of its pid namespace, so a detached daemon dies too).

:func:`problem` says why the sandbox cannot run here (no bubblewrap, not Linux, user
namespaces refused), ``None`` when it can; with ``sandboxed=False`` :func:`launch` runs the same
command as a plain subprocess (the grader's ``--no-sandbox``, whose results say so), which dies
with the process that started it (:func:`die_with_parent`) but can leave daemons of its own.

>>> Limits().memory // 2**30
3
"""

from __future__ import annotations

import fcntl
import os
import resource
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from course.config import ONE_BLAS_THREAD

__all__ = ["Limits", "problem", "launch", "UidSlot", "PACKAGE_DIR", "MPL_CACHE"]

#: The directory of the ``course`` package (bound read-only inside, alone).
PACKAGE_DIR = Path(__file__).resolve().parents[1]  # course/, the whole package
#: Where a prebuilt matplotlib font cache is bound inside (read-only; the executor copies it).
MPL_CACHE = "/var/cache/course-matplotlib"
_UID_BASE, _UID_COUNT = 61000, 1000


@dataclass(frozen=True)
class Limits:
    """Resource limits of one sandbox (setrlimit): bytes, seconds, counts."""

    memory: int = 3 * 2**30  # RLIMIT_AS: address space of each process
    cpu_seconds: int = 600  # RLIMIT_CPU
    processes: int = 64  # RLIMIT_NPROC: processes of the sandbox's user
    file_size: int = 64 * 2**20  # RLIMIT_FSIZE: largest file it may write
    open_files: int = 256  # RLIMIT_NOFILE
    tmp_size: int = 256 * 2**20  # size of its private /tmp
    cpus: float = 1.0  # cores the whole sandbox may use at once (its cgroup's quota, course.grading.cgroups)


def _ancestors(path: Path) -> list[Path]:
    """``/a``, ``/a/b`` for ``/a/b/c``: the folders bubblewrap must create before binding ``path``."""
    return list(reversed(path.parents))[1:]


def _bwrap_args(*, unprivileged_uid: int | None, limits: Limits, mpl_cache: Path | None) -> list[str]:
    args = ["bwrap", "--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts", "--unshare-cgroup-try",
            "--die-with-parent", "--new-session", "--hostname", "sandbox"]
    if unprivileged_uid is None:
        args.append("--unshare-user")  # not root: an unprivileged user namespace
    else:
        args += ["--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID"]  # only for setpriv, which drops all
    args += ["--ro-bind", "/usr", "/usr", "--symlink", "usr/lib", "/lib", "--symlink", "usr/lib64", "/lib64",
             "--symlink", "usr/bin", "/bin", "--symlink", "usr/sbin", "/sbin"]
    if Path("/etc/fonts").is_dir():
        args += ["--ro-bind", "/etc/fonts", "/etc/fonts"]  # fontconfig's configuration, nothing else of /etc
    args += ["--proc", "/proc", "--dev", "/dev", "--size", str(limits.tmp_size), "--perms", "1777", "--tmpfs", "/tmp",
             "--perms", "1777", "--dir", "/tmp/work", "--perms", "1777", "--dir", "/tmp/home"]
    made: set[Path] = {Path("/usr"), Path("/tmp")}
    binds = []
    for prefix in dict.fromkeys([Path(sys.prefix).resolve(), Path(sys.base_prefix).resolve(), PACKAGE_DIR]):
        if not any(prefix == p or p in prefix.parents for p in made - {Path("/tmp")}):
            binds.append(prefix)
            made.add(prefix)
    for target in binds:  # after the tmpfs: a package or a Python under /tmp stays visible
        for folder in _ancestors(target):
            if folder not in made:
                args += ["--perms", "0755", "--dir", str(folder)]  # bwrap would copy /root's 0700
                made.add(folder)
        args += ["--ro-bind", str(target), str(target)]
    if mpl_cache is not None:
        args += ["--ro-bind", str(mpl_cache), MPL_CACHE]
    args += ["--chdir", "/tmp/work"]
    if unprivileged_uid is not None:
        args += ["--", "setpriv", f"--reuid={unprivileged_uid}", f"--regid={unprivileged_uid}", "--clear-groups",
                 "--inh-caps=-all", "--bounding-set=-all"]
    else:
        args.append("--")
    return args


def _user_processes() -> int:
    uid, count = os.getuid(), 0
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                count += os.stat(f"/proc/{entry}").st_uid == uid
            except OSError:
                continue
    return count


def die_with_parent(parent: int) -> None:
    """In a child, before it runs: die when its parent dies (PR_SET_PDEATHSIG), so nothing outlives a killed grader.

    ``parent`` is the pid of the process that started the child: if it died between the fork
    and the prctl, the signal would never come, so exit now.
    """
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:
        os._exit(1)


def _preexec(limits: Limits, processes: int, parent: int | None = None, cgroup=None):
    def apply():
        if cgroup is not None:  # first: every process the sandbox starts is born inside the group
            cgroup.join()
        if parent is not None:  # without the sandbox, nothing else kills the executor with its worker
            die_with_parent(parent)
        for which, value in ((resource.RLIMIT_AS, limits.memory), (resource.RLIMIT_CPU, limits.cpu_seconds),
                             (resource.RLIMIT_NPROC, processes), (resource.RLIMIT_FSIZE, limits.file_size),
                             (resource.RLIMIT_NOFILE, limits.open_files), (resource.RLIMIT_CORE, 0)):
            resource.setrlimit(which, (value, value))

    return apply


def executor_env(package_parent: Path, *, sandboxed: bool, home: str) -> dict[str, str]:
    """The whole environment of the executor: nothing of the grader's (no paths, no settings)."""
    env = {
        "PATH": os.pathsep.join(dict.fromkeys([str(Path(sys.executable).parent), "/usr/bin", "/bin"])),
        "HOME": home, "LANG": "C.UTF-8", "PYTHONPATH": str(package_parent), "PYTHONDONTWRITEBYTECODE": "1",
        "PYTHONNOUSERSITE": "1", "MPLBACKEND": "Agg", "MPLCONFIGDIR": f"{home}/matplotlib", "COURSE_GRADING": "1",
        **ONE_BLAS_THREAD,
    }
    if not sandboxed and "SYSTEMROOT" in os.environ:  # pragma: no cover - Windows
        env["SYSTEMROOT"] = os.environ["SYSTEMROOT"]
    return env


def launch(argv: list[str], *, sandboxed: bool, limits: Limits, uid: int | None = None, pass_fds=(),
           stdout=subprocess.DEVNULL, stderr=None, cwd: Path | None = None,
           mpl_cache: Path | None = None, cgroup=None) -> subprocess.Popen:
    """Start ``argv`` (a Python command) in the sandbox, or as a plain subprocess with ``sandboxed=False``.

    ``uid`` is the unprivileged user to run as when the grader is root (see :class:`UidSlot`).
    The process starts a new session, so its process group can be killed whole. With a
    ``cgroup`` (:class:`course.grading.cgroups.Cgroup`) it and all it starts are inside that group.
    """
    if sandboxed:
        root = os.geteuid() == 0
        if root and uid is None:
            raise ValueError("uid is required when the grader runs as root (see UidSlot)")
        command = _bwrap_args(unprivileged_uid=uid if root else None, limits=limits, mpl_cache=mpl_cache) + argv
        processes = limits.processes if root else _user_processes() + limits.processes
        env = executor_env(PACKAGE_DIR.parent, sandboxed=True, home="/tmp/home")
        cwd = None
    else:
        command = argv
        processes = _user_processes() + limits.processes if os.geteuid() != 0 else limits.processes
        home = Path(cwd if cwd is not None else os.getcwd()).parent / "home"
        home.mkdir(exist_ok=True)
        env = executor_env(PACKAGE_DIR.parent, sandboxed=False, home=str(home))
    return subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=stdout, stderr=stderr,
                            pass_fds=tuple(pass_fds), env=env, cwd=cwd, start_new_session=True,
                            preexec_fn=_preexec(limits, processes, parent=None if sandboxed else os.getpid(),
                                                cgroup=cgroup))


@cache
def problem() -> str | None:
    """Why the sandbox cannot run on this machine, or ``None`` when it can (probed once)."""
    if not sys.platform.startswith("linux"):
        return f"the sandbox needs Linux namespaces, and this is {sys.platform}"
    if shutil.which("bwrap") is None:
        return "bubblewrap (bwrap) is not installed: apt-get install bubblewrap"
    if os.geteuid() == 0 and shutil.which("setpriv") is None:
        return "setpriv (util-linux) is not installed: it drops the sandbox to an unprivileged user"
    probe = [sys.executable, "-c", "import os, course; print(os.getuid())"]
    try:
        with UidSlot() as uid:
            proc = launch(probe, sandboxed=True, limits=Limits(), uid=uid, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE)
            out, err = proc.communicate(timeout=60)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"bubblewrap could not start: {exc}"
    if proc.returncode != 0:
        text = (err or b"").decode("utf-8", "replace").strip().splitlines()
        return "bubblewrap could not start a sandbox here" + (f": {text[-1]}" if text else "")
    if os.geteuid() == 0 and out.strip() in (b"", b"0"):
        return "the sandbox did not drop root (setpriv failed)"
    return None


class UidSlot:
    """An unprivileged user id for one job, unused by any other job on this machine while held.

    Only the grader running as root needs one (bubblewrap then drops to it with setpriv);
    otherwise it holds ``None``. Held with a lock file, so concurrent graders do not share ids.
    """

    folder = Path("/tmp/course-grade-uids")

    def __init__(self):
        self.uid: int | None = None
        self._fh = None

    def __enter__(self) -> int | None:
        if os.geteuid() != 0:
            return None
        self.folder.mkdir(mode=0o755, exist_ok=True)
        for k in range(_UID_COUNT):
            fh = open(self.folder / f"{_UID_BASE + k}.lock", "a")  # noqa: SIM115 - held until __exit__
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                continue
            self._fh, self.uid = fh, _UID_BASE + k
            return self.uid
        raise RuntimeError(f"no free sandbox user id in {_UID_BASE}..{_UID_BASE + _UID_COUNT - 1}")

    def __exit__(self, *exc):
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        return False
