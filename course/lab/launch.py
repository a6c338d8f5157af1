"""Open the course in JupyterLab, starting on the course map, with chapters and exercises reachable.

Usage::

    python -m course.lab [--port 8888] [--ip localhost] [--no-browser] [--root DIR] [JUPYTER OPTION ...]

JupyterLab is rooted at the course folder (the one holding ``notebooks/`` and
``exercises/``), so the map's links to both folders open, and it opens
``notebooks/index.ipynb`` first (also what ``/`` redirects to). As root (containers, many
hub images) it adds ``--allow-root``, which Jupyter otherwise asks for; as any other user it
does not. Any option this command does not know is passed to JupyterLab unchanged.

Widget messages leave the kernel indicator alone: the widgets' ``comm_msg`` is added to
Jupyter's ``MappingKernelManager.untracked_message_types``, whose busy and idle statuses
JupyterLab and Notebook 7 do not show. Otherwise every pointer move of a playground flips the
indicator to busy and back, and the page's re-rendering of it (toolbar, favicon, a forced
layout) delays the move's frame, by 3-6 ms at the median over a drag (issue 14).
Running a cell still shows busy. ``--widget-busy`` keeps Jupyter's default. (JupyterLab and
Notebook 7 read the list from their page config since JupyterLab 4.5; older ones ignore it.)

>>> cmd = lab_command("/srv/course", port=8899, open_browser=False, euid=1000)
>>> cmd[1:3], cmd[3:5]
(['-m', 'jupyterlab'], ['--ServerApp.root_dir=/srv/course', '--LabApp.default_url=/lab/tree/notebooks/index.ipynb'])
>>> [a for a in cmd if a in ("--allow-root", "--no-browser", "--port=8899")]
['--port=8899', '--no-browser']
>>> "--allow-root" in lab_command("/srv/course", euid=0)
True
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

from course.config import use_one_blas_thread

__all__ = ["INDEX", "UNTRACKED", "find_course_root", "lab_command", "untracked_options", "start_lab", "LabServer",
           "main"]

INDEX = "notebooks/index.ipynb"  # the course map, relative to the course root
# No news toast and no update check: nothing to fetch from outside, nothing covering the map.
QUIET = ("--LabApp.news_url=None", "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate")
#: Kernel websockets without Nagle's delay (see :mod:`course.lab.websocket`): a drag's frame leaves at once.
NO_DELAY = "--ServerApp.kernel_websocket_connection_class=course.lab.websocket.NoDelayConnection"
#: Message types added to Jupyter's untracked ones: their busy/idle statuses are not shown (see the module docstring).
UNTRACKED = ("comm_msg",)


def untracked_options() -> list[str]:
    """The options that make Jupyter leave :data:`UNTRACKED` out of the kernel indicator (and of its activity).

    Jupyter's own default list is kept and :data:`UNTRACKED` is appended, one option a type
    (a list option given again appends, so any added after these extend the list).

    >>> options = untracked_options()
    >>> options[-1]
    '--MappingKernelManager.untracked_message_types=comm_msg'
    >>> "--MappingKernelManager.untracked_message_types=kernel_info_request" in options
    True
    """
    try:
        from jupyter_server.services.kernels.kernelmanager import MappingKernelManager
    except ImportError as exc:
        raise ImportError(f"JupyterLab is not installed here ({exc}): pip install -e '.[lab]'") from exc
    default = list(MappingKernelManager.class_traits()["untracked_message_types"].default())
    types = default + [t for t in UNTRACKED if t not in default]
    return [f"--MappingKernelManager.untracked_message_types={t}" for t in types]


def _is_course_root(folder: Path) -> bool:
    return (folder / INDEX).is_file()


def find_course_root(start: str | os.PathLike | None = None) -> Path:
    """The course folder: ``start`` or the first of its parents holding ``notebooks/index.ipynb``.

    Without ``start``, the current folder and its parents are tried, then the folder this
    package was installed from (an editable install). Raises ``ValueError`` when none holds
    the map.

    >>> find_course_root(Path(__file__).parent) == Path(__file__).resolve().parents[2]
    True
    """
    if start is not None:
        candidates = [Path(start).resolve()]
    else:
        candidates = [Path.cwd().resolve(), Path(__file__).resolve().parents[2]]
    for first in candidates:
        for folder in (first, *first.parents):
            if _is_course_root(folder):
                return folder
    where = f"{start} nor any folder above it" if start is not None else "the current folder nor any folder above it"
    raise ValueError(f"root: no course found ({INDEX} is in neither {where}); run this command in the "
                     "course folder (the one with notebooks/ and exercises/) or pass --root DIR")


def lab_command(root: str | os.PathLike, *, port: int | None = None, ip: str | None = None,
                open_browser: bool = True, token: str | None = None, extra: tuple[str, ...] | list[str] = (),
                euid: int | None = None, widget_busy: bool = False) -> list[str]:
    """The JupyterLab command line that opens the course at ``root`` on its map.

    ``euid`` is the effective user id to plan for (default: this process's); ``--allow-root``
    is added exactly when it is 0. ``token`` fixes the access token (tests); ``extra`` is
    appended as it is (later options win in Jupyter). ``widget_busy=True`` leaves out
    :func:`untracked_options` (widget messages then show the kernel busy, as in plain Jupyter).
    """
    if port is not None and (isinstance(port, bool) or not isinstance(port, int) or not 0 < port < 65536):
        raise ValueError(f"port must be an int between 1 and 65535, got {port!r}")
    if euid is None:
        euid = os.geteuid() if hasattr(os, "geteuid") else -1
    cmd = [sys.executable, "-m", "jupyterlab", f"--ServerApp.root_dir={os.fspath(root)}",
           f"--LabApp.default_url=/lab/tree/{INDEX}", *QUIET, NO_DELAY]
    if not widget_busy:
        cmd.extend(untracked_options())
    if port is not None:
        cmd.append(f"--port={port}")
    if ip is not None:
        cmd.append(f"--ip={ip}")
    if not open_browser:
        cmd.append("--no-browser")
    if token is not None:
        cmd.append(f"--IdentityProvider.token={token}")
    if euid == 0:
        cmd.append("--allow-root")
    cmd.extend(extra)
    return cmd


class LabServer:
    """A JupyterLab started by :func:`start_lab`: ``url`` (no trailing slash), ``token``, ``root``, ``proc``."""

    def __init__(self, proc: subprocess.Popen, url: str, token: str, root: Path, log: Path | None):
        self.proc, self.url, self.token, self.root, self.log = proc, url, token, root, log

    @property
    def index_url(self) -> str:
        """The course map's page in JupyterLab, token included."""
        return f"{self.url}/lab/tree/{INDEX}?token={self.token}"

    def log_tail(self, n: int = 40) -> str:
        if self.log is None:
            return ""
        try:
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-n:])
        except OSError:
            return ""

    def wait_ready(self, timeout: float = 60.0) -> None:
        """Return once the server answers ``/api/status``; ``RuntimeError`` if it exits or times out."""
        deadline = time.monotonic() + timeout
        while True:
            if self.proc.poll() is not None:
                raise RuntimeError(f"JupyterLab exited with code {self.proc.returncode}:\n{self.log_tail()}")
            try:
                with urllib.request.urlopen(f"{self.url}/api/status?token={self.token}", timeout=2) as r:
                    if r.status == 200:
                        return
            except OSError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError(f"JupyterLab did not answer on {self.url} within {timeout:g} s:\n{self.log_tail()}")
            time.sleep(0.25)

    def stop(self, timeout: float = 20.0) -> None:
        """SIGTERM the server (it shuts its kernels down); SIGKILL that one PID only if it hangs."""
        if self.proc.poll() is not None:
            return
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=5)


def start_lab(root: str | os.PathLike, *, port: int, token: str, ip: str = "127.0.0.1", env: dict | None = None,
              log: str | os.PathLike | None = None, extra: tuple[str, ...] | list[str] = (),
              python: str | None = None, wait: float | None = 60.0, widget_busy: bool = False) -> LabServer:
    """Start the course's JupyterLab in the background, without a browser, and wait until it answers.

    The command is :func:`lab_command`'s (``python`` replaces the interpreter, e.g. a venv's;
    ``widget_busy`` is passed on), with no port retries, so the server is on ``port`` or fails.
    Its output goes to ``log``. Stop it with :meth:`LabServer.stop`.
    """
    cmd = lab_command(root, port=port, ip=ip, open_browser=False, token=token,
                      extra=("--ServerApp.port_retries=0", *extra), widget_busy=widget_busy)
    if python is not None:
        cmd[0] = python
    out = open(log, "wb") if log is not None else subprocess.DEVNULL  # the child keeps its own copy
    try:
        proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=out, stderr=subprocess.STDOUT)
    finally:
        if log is not None:
            out.close()
    server = LabServer(proc, f"http://{ip}:{port}", token, Path(root), Path(log) if log is not None else None)
    if wait:
        try:
            server.wait_ready(wait)
        except RuntimeError:
            server.stop()
            raise
    return server


def main(argv: list[str] | None = None) -> int:
    """Command line entry point: print what opens, then become JupyterLab (exit status is its own)."""
    parser = argparse.ArgumentParser(
        prog="python -m course.lab",
        description="Open the course in JupyterLab on its map (notebooks/index.ipynb); chapters in notebooks/, "
                    "exercises in exercises/. Unknown options are passed to JupyterLab.")
    parser.add_argument("--port", type=int, help="port to serve on (default: JupyterLab's, 8888 or the next free)")
    parser.add_argument("--ip", help="address to listen on (default: JupyterLab's, localhost)")
    parser.add_argument("--no-browser", action="store_true", help="do not open a browser; open the printed URL")
    parser.add_argument("--root", help="the course folder (default: found from the current folder)")
    parser.add_argument("--widget-busy", action="store_true",
                        help="show the kernel busy while it handles widget messages, as plain Jupyter does "
                             "(default: not, which makes dragging a playground 3-6 ms faster a frame)")
    args, extra = parser.parse_known_args(argv)
    try:
        root = find_course_root(args.root)
        cmd = lab_command(root, port=args.port, ip=args.ip, open_browser=not args.no_browser, extra=extra,
                          widget_busy=args.widget_busy)
    except (ValueError, ImportError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"Opening the course in {root}: the map {INDEX} first; chapters in notebooks/, exercises in exercises/.",
          file=sys.stderr)
    use_one_blas_thread()  # for the kernels (course.config.ONE_BLAS_THREAD)
    if "--allow-root" in cmd and "--allow-root" not in extra:
        print("Running as root: passing --allow-root to JupyterLab.", file=sys.stderr)
    print("Stop it with Ctrl+C twice in this terminal; save your notebooks first (Ctrl+S in JupyterLab).",
          file=sys.stderr, flush=True)
    return _become(cmd, root)


def _become(cmd: list[str], cwd: Path) -> int:
    """Run ``cmd`` in ``cwd`` in place of this process where the system allows it, else as a child."""
    if os.name == "posix":  # one process, which gets the signals and whose PID the caller knows
        os.chdir(cwd)
        os.execv(cmd[0], cmd)  # does not return
    return subprocess.call(cmd, cwd=cwd)

