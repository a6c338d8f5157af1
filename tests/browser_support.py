"""What the real-browser tests share: finding Chromium, the skip-or-fail rule, ports, a Jupyter env of its own.

Used by tests/browser/ and tests/frontdoor/ (``from ..browser_support import ...``). Chromium is the system one (``/usr/bin/chromium``, or
``COURSE_CHROMIUM``); Playwright never downloads a browser. Where none is found the tests skip
and say why, unless ``COURSE_REQUIRE_BROWSER=1`` (set by ``.ci/run``), where that is a failure.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-dev-shm-usage", "--force-device-scale-factor=1",
]


def required() -> bool:
    """Whether the browser tests must run (CI) rather than skip."""
    return os.environ.get("COURSE_REQUIRE_BROWSER", "") not in ("", "0")


def unavailable(reason: str):
    """Skip on a student's machine; fail where the browser tests are required (CI)."""
    if required():
        pytest.fail(f"COURSE_REQUIRE_BROWSER=1 but {reason}", pytrace=False)
    pytest.skip(reason)


def find_chromium() -> str | None:
    """Path of a Chromium to drive: ``COURSE_CHROMIUM``, else /usr/bin/chromium or one on PATH."""
    env = os.environ.get("COURSE_CHROMIUM")
    if env:
        return env if os.access(env, os.X_OK) else None
    if os.access("/usr/bin/chromium", os.X_OK):
        return "/usr/bin/chromium"
    for name in CHROMIUM_CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def jupyter_env(tmp: Path, *, pythonpath: str | None = None, home: Path | None = None) -> dict:
    """An environment whose Jupyter, IPython and matplotlib dirs are fresh folders under ``tmp``.

    The "Jupyter news" toast is disabled (it can cover what a test clicks). ``pythonpath``
    replaces PYTHONPATH (None removes it), ``home`` sets HOME.
    """
    env = dict(os.environ)
    for var, sub in (("JUPYTER_CONFIG_DIR", "config"), ("JUPYTER_RUNTIME_DIR", "runtime"),
                     ("JUPYTER_DATA_DIR", "data"), ("IPYTHONDIR", "ipython"), ("MPLCONFIGDIR", "mpl")):
        (tmp / sub).mkdir(parents=True, exist_ok=True)
        env[var] = str(tmp / sub)
    (tmp / "config" / "labconfig").mkdir(exist_ok=True)
    (tmp / "config" / "labconfig" / "page_config.json").write_text(
        json.dumps({"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": True}}))
    env.pop("MPLBACKEND", None)
    env.pop("PYTHONPATH", None)
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    if home is not None:
        env["HOME"] = str(home)
    return env


@pytest.fixture(scope="session")
def chromium_path():
    """The Chromium to drive, or skip (fail under CI) saying how to install one."""
    path = find_chromium()
    if path is None:
        unavailable("no Chromium found (install Debian's: apt-get install chromium; or set COURSE_CHROMIUM)")
    return path


@pytest.fixture(scope="session")
def artifacts_dir(tmp_path_factory) -> Path:
    """Where screenshots go: ``COURSE_ARTIFACTS``, else ``browser-artifacts`` under pytest's temp dir."""
    path = Path(os.environ.get("COURSE_ARTIFACTS") or tmp_path_factory.getbasetemp() / "browser-artifacts")
    path.mkdir(parents=True, exist_ok=True)
    return path


def launch_context(playwright, chromium: str, profile: Path):
    """A persistent headless Chromium context on ``profile`` (Playwright refuses --user-data-dir in launch args)."""
    return playwright.chromium.launch_persistent_context(
        str(profile), executable_path=chromium, headless=True, args=CHROMIUM_ARGS,
        viewport={"width": 1400, "height": 1000}, device_scale_factor=1)


def start_test_lab(root: Path, tmp: Path, *, widget_busy: bool = False):
    """``python -m course.lab``'s server (:func:`course.lab.launch.start_lab`) on ``root``, for a test.

    127.0.0.1, a free port, a random token, Jupyter's folders under ``tmp`` and this checkout
    first on PYTHONPATH; a server that does not start fails the test with its message.
    ``widget_busy`` is the course command's ``--widget-busy`` (Jupyter's default kernel indicator).
    """
    from course.lab.launch import start_lab

    env = jupyter_env(tmp, pythonpath=os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p))
    try:
        return start_lab(root, port=free_port(), token=os.urandom(16).hex(), env=env, log=tmp / "lab.log",
                         widget_busy=widget_busy)
    except RuntimeError as exc:
        pytest.fail(str(exc), pytrace=False)
