"""A control group for each grader sandbox: its CPU share, its memory and its processes, in total.

Resource limits per process (``setrlimit``, :mod:`course.grading.sandbox`) do not stop a submission
that starts 60 processes: together they take the machine's CPU from the classmate graded beside
it and hold many times the memory limit. A cgroup bounds the whole sandbox:

- ``cpu``: at most ``cpus`` cores (a quota), and a fair share beside other sandboxes;
- ``memory``: ``memory`` bytes for all its processes together (no swap beyond it);
- ``pids``: ``processes`` processes and threads together;
- and it measures the sandbox's CPU time (:meth:`Cgroup.cpu_seconds`), on which the grader
  judges "too slow" instead of the wall clock, which a neighbour's load stretches.

Both kernel interfaces work: cgroup v1 (one hierarchy per controller under ``/sys/fs/cgroup``)
and v2 (one unified hierarchy). The grader makes the groups under ``course-grade/`` and removes
them when the sandbox ends. Making them needs root (or a v2 subtree delegated to the grader's
user); :func:`problem` says why none can be made here, and the results then say so.

>>> problem() is None or isinstance(problem(), str)
True
"""

from __future__ import annotations

import os
import secrets
import signal
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

__all__ = ["CgroupError", "Cgroup", "problem", "mounts", "PARENT"]

#: The folder, in each hierarchy, under which the grader makes its groups.
PARENT = "course-grade"
_V1_CONTROLLERS = ("memory", "pids", "cpu", "cpuacct")
_V2_CONTROLLERS = ("memory", "pids", "cpu")
_PERIOD_US = 100_000


class CgroupError(OSError):
    """No control group can be made here; the message says why."""


def mounts(mountinfo: str | None = None) -> dict[str, Path]:
    """The cgroup hierarchies mounted here: controller name -> mount point (v1), and ``"unified"`` ->
    the cgroup2 mount point (v2), read from ``/proc/self/mountinfo``."""
    if mountinfo is None:
        try:
            mountinfo = Path("/proc/self/mountinfo").read_text()
        except OSError:
            return {}
    out: dict[str, Path] = {}
    for line in mountinfo.splitlines():
        left, sep, right = line.partition(" - ")
        if not sep:
            continue
        fields, tail = left.split(), right.split()
        if len(fields) < 5 or len(tail) < 3:
            continue
        point, fstype, options = Path(fields[4].replace("\\040", " ")), tail[0], tail[2].split(",")
        if fstype == "cgroup2":
            out.setdefault("unified", point)
        elif fstype == "cgroup":
            for name in options:
                if name in _V1_CONTROLLERS:
                    out.setdefault(name, point)
    return out


def _write(path: Path, text: str) -> None:
    with open(path, "w") as fh:
        fh.write(text)


def _read_int(path: Path) -> int | None:
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


@dataclass
class Cgroup:
    """One sandbox's group: ``folders`` are its directories (one per v1 hierarchy, or the v2 one)."""

    version: int
    folders: dict[str, Path]

    @classmethod
    def create(cls, *, memory: int, processes: int, cpus: float = 1.0, found: dict[str, Path] | None = None,
               name: str | None = None) -> Cgroup:
        """A new group with these limits; :class:`CgroupError` saying why when none can be made."""
        found = mounts() if found is None else found
        name = name or f"sandbox-{os.getpid()}-{secrets.token_hex(4)}"
        if all(c in found for c in _V1_CONTROLLERS):
            group = cls(1, {c: found[c] / PARENT / name for c in _V1_CONTROLLERS})
        elif "unified" in found:
            group = cls(2, {"unified": _v2_parent(found["unified"]) / name})
        else:
            raise CgroupError("no cgroup hierarchy with the memory, pids and cpu controllers is mounted")
        try:
            for folder in dict.fromkeys(group.folders.values()):
                folder.mkdir(parents=True, exist_ok=True)
            group._limit(memory=memory, processes=processes, cpus=cpus)
        except OSError as exc:
            group.remove()
            raise CgroupError(f"cannot make a cgroup under {next(iter(group.folders.values())).parent} "
                              f"({exc.strerror or exc})") from exc
        return group

    def _limit(self, *, memory: int, processes: int, cpus: float) -> None:
        quota = max(1000, int(cpus * _PERIOD_US))
        if self.version == 1:
            f = self.folders
            _write(f["memory"] / "memory.limit_in_bytes", str(memory))
            if (f["memory"] / "memory.memsw.limit_in_bytes").exists():
                _write(f["memory"] / "memory.memsw.limit_in_bytes", str(memory))
            _write(f["pids"] / "pids.max", str(processes))
            _write(f["cpu"] / "cpu.cfs_period_us", str(_PERIOD_US))
            _write(f["cpu"] / "cpu.cfs_quota_us", str(quota))
        else:
            folder = self.folders["unified"]
            _write(folder / "memory.max", str(memory))
            if (folder / "memory.swap.max").exists():
                _write(folder / "memory.swap.max", "0")
            _write(folder / "pids.max", str(processes))
            _write(folder / "cpu.max", f"{quota} {_PERIOD_US}")

    def join(self, pid: int = 0) -> None:
        """Put process ``pid`` (0: the caller) in the group; its children are born inside it."""
        pid = pid or os.getpid()
        for folder in dict.fromkeys(self.folders.values()):
            _write(folder / "cgroup.procs", str(pid))

    def pids(self) -> set[int]:
        """The processes in the group now."""
        out: set[int] = set()
        for folder in dict.fromkeys(self.folders.values()):
            try:
                out.update(int(x) for x in (folder / "cgroup.procs").read_text().split())
            except (OSError, ValueError):
                continue
        return out

    def cpu_seconds(self) -> float:
        """CPU time used by every process of the group so far (user and system), in seconds."""
        if self.version == 1:
            value = _read_int(self.folders["cpuacct"] / "cpuacct.usage")
            return (value or 0) / 1e9
        try:
            for line in (self.folders["unified"] / "cpu.stat").read_text().splitlines():
                key, _, value = line.partition(" ")
                if key == "usage_usec":
                    return int(value) / 1e6
        except (OSError, ValueError):
            pass
        return 0.0

    def memory_peak(self) -> int | None:
        """The most memory the group held at once, in bytes (``None`` where the kernel does not say)."""
        if self.version == 1:
            return _read_int(self.folders["memory"] / "memory.max_usage_in_bytes")
        return _read_int(self.folders["unified"] / "memory.peak")

    def oom_kills(self) -> int:
        """How many of its processes the kernel killed for going over the memory limit."""
        path = (self.folders["memory"] / "memory.oom_control" if self.version == 1
                else self.folders["unified"] / "memory.events")
        try:
            for line in path.read_text().splitlines():
                key, _, value = line.partition(" ")
                if key == "oom_kill":
                    return int(value)
        except (OSError, ValueError):
            pass
        return 0

    def remove(self) -> None:
        """Kill what is left in the group and remove it."""
        for _ in range(50):
            left = self.pids()
            if not left:
                break
            for pid in left:
                try:
                    os.kill(pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
            time.sleep(0.02)
        for folder in dict.fromkeys(self.folders.values()):
            for _ in range(50):
                try:
                    folder.rmdir()
                    break
                except FileNotFoundError:
                    break
                except OSError:
                    time.sleep(0.02)  # the last processes are still being reaped


def _v2_parent(mount: Path) -> Path:
    """The v2 folder for the grader's groups, with the controllers enabled for its children."""
    own = "/"
    try:
        for line in Path("/proc/self/cgroup").read_text().splitlines():
            if line.startswith("0::"):
                own = line[3:] or "/"
    except OSError:
        pass
    base = mount / own.lstrip("/")
    parent = base / PARENT
    wanted = " ".join(f"+{c}" for c in _V2_CONTROLLERS)
    available = set((base / "cgroup.controllers").read_text().split()) if (base / "cgroup.controllers").exists() \
        else set()
    missing = [c for c in _V2_CONTROLLERS if c not in available]
    if missing:
        raise CgroupError(f"cgroup v2: {base} does not offer the {', '.join(missing)} controller(s)")
    try:
        enabled = set((base / "cgroup.subtree_control").read_text().split())
        if not set(_V2_CONTROLLERS) <= enabled:
            _write(base / "cgroup.subtree_control", wanted)
        parent.mkdir(exist_ok=True)
        if not set(_V2_CONTROLLERS) <= set((parent / "cgroup.subtree_control").read_text().split()):
            _write(parent / "cgroup.subtree_control", wanted)
    except OSError as exc:
        raise CgroupError(f"cgroup v2: cannot enable {wanted} under {base} ({exc.strerror or exc}); the grader "
                          "needs root in the root cgroup, or a delegated subtree (systemd Delegate=yes)") from exc
    return parent


@cache
def problem() -> str | None:
    """Why no cgroup can be made for a sandbox here, or ``None`` when one can (probed once)."""
    try:
        group = Cgroup.create(memory=256 * 2**20, processes=8)
    except CgroupError as exc:
        return str(exc)
    group.remove()
    return None
