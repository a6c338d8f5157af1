"""The course command, ``python -m course.lab``: the JupyterLab command line it builds, without starting it.

The server itself is started and clicked through in test_lab_browser.py (as the user running
the tests) and in test_release.py (the release's own command, as root and as a normal user).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from course.lab import launch as lab

REPO = Path(__file__).resolve().parents[2]


def _options(cmd):
    return {a.split("=", 1)[0]: (a.split("=", 1)[1] if "=" in a else True) for a in cmd if a.startswith("--")}


def test_the_lab_is_rooted_at_the_course_and_opens_the_map():
    opts = _options(lab.lab_command(REPO, euid=1000))
    assert opts["--ServerApp.root_dir"] == str(REPO)
    assert opts["--LabApp.default_url"] == "/lab/tree/notebooks/index.ipynb"
    assert (REPO / "notebooks" / "index.ipynb").is_file() and (REPO / "exercises").is_dir()


def test_allow_root_exactly_when_running_as_root():
    assert "--allow-root" in lab.lab_command(REPO, euid=0)
    for euid in (1, 1000, 65534):
        assert "--allow-root" not in lab.lab_command(REPO, euid=euid)
    expected = hasattr(os, "geteuid") and os.geteuid() == 0
    assert ("--allow-root" in lab.lab_command(REPO)) == expected  # default: this process's user


def test_kernel_websockets_send_without_nagle_delay(monkeypatch):
    # the frame of a drag would otherwise wait for the browser's delayed ACK of "status: busy" (up to 40 ms)
    assert lab.NO_DELAY in lab.lab_command("/srv/course", euid=1000)
    from jupyter_server.services.kernels.connection.channels import ZMQChannelsWebsocketConnection
    from jupyter_server.services.kernels.websocket import KernelWebsocketHandler

    from course.lab.websocket import NoDelayConnection

    calls = []

    class Handler(KernelWebsocketHandler):
        def __init__(self):  # no server: only what the connection calls
            pass

        def set_nodelay(self, value):
            calls.append(("nodelay", value))

    monkeypatch.setattr(ZMQChannelsWebsocketConnection, "connect", lambda self: calls.append("connect"))
    NoDelayConnection(websocket_handler=Handler()).connect()
    assert calls == [("nodelay", True), "connect"]  # set before Jupyter's connect sends anything
    assert lab.NO_DELAY.endswith("=" + NoDelayConnection.__module__ + "." + NoDelayConnection.__name__)


def test_port_ip_browser_and_token_are_passed_on():
    cmd = lab.lab_command(REPO, port=9123, ip="127.0.0.1", open_browser=False, token="t0k", euid=1000,
                          extra=["--ServerApp.port_retries=0"])
    assert cmd[:3] == [sys.executable, "-m", "jupyterlab"]
    assert {"--port=9123", "--ip=127.0.0.1", "--no-browser", "--IdentityProvider.token=t0k"} <= set(cmd)
    assert cmd[-1] == "--ServerApp.port_retries=0"  # extras last: they win over the defaults
    assert "--no-browser" not in lab.lab_command(REPO, euid=1000)


@pytest.mark.parametrize("port", [0, 70000, "8888", True, 8.5])
def test_a_bad_port_is_refused_with_its_name(port):
    with pytest.raises(ValueError, match="port must be an int between 1 and 65535"):
        lab.lab_command(REPO, port=port)


def test_the_course_root_is_found_from_any_folder_inside_it():
    assert lab.find_course_root(REPO / "notebooks") == REPO
    assert lab.find_course_root(REPO / "course") == REPO
    assert lab.find_course_root(REPO) == REPO


def test_a_folder_without_the_map_is_refused(tmp_path):
    with pytest.raises(ValueError, match="notebooks/index.ipynb"):
        lab.find_course_root(tmp_path)


def test_main_says_what_is_wrong_and_exits_2(tmp_path, capsys):
    assert lab.main(["--root", str(tmp_path), "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert "no course found" in err and "--root DIR" in err


def test_main_becomes_jupyterlab_with_the_options_given(monkeypatch, capsys):
    """main() replaces itself by JupyterLab (one PID to stop); here that last step is caught."""
    calls = []
    monkeypatch.setattr(lab, "_become", lambda cmd, cwd: calls.append((cmd, cwd)) or 0)
    monkeypatch.setattr(os, "geteuid", lambda: 0)
    assert lab.main(["--root", str(REPO / "notebooks"), "--port", "9124", "--no-browser",
                     "--ServerApp.port_retries=0"]) == 0
    argv, cwd = calls[0]
    assert cwd == REPO and argv[0] == sys.executable
    assert {"--port=9124", "--no-browser", "--allow-root", "--ServerApp.port_retries=0",
            f"--ServerApp.root_dir={REPO}"} <= set(argv)
    err = capsys.readouterr().err
    assert "notebooks/index.ipynb" in err and "exercises/" in err and "--allow-root" in err


def test_main_as_a_normal_user_does_not_allow_root(monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(lab, "_become", lambda cmd, cwd: calls.append(cmd) or 0)
    monkeypatch.setattr(os, "geteuid", lambda: 1000)
    lab.main(["--root", str(REPO)])
    assert "--allow-root" not in calls[0] and "--no-browser" not in calls[0]
    assert "root" not in capsys.readouterr().err.lower().replace("--root", "")


def test_help_names_the_map_and_the_folders():
    proc = subprocess.run([sys.executable, "-m", "course.lab", "--help"], capture_output=True, text=True,
                          cwd=REPO, timeout=60)
    assert proc.returncode == 0
    assert "notebooks/index.ipynb" in proc.stdout and "exercises/" in proc.stdout and "--port" in proc.stdout


def _untracked(cmd):
    """The untracked message types a real Jupyter server gets from ``cmd``'s options."""
    from jupyter_server.serverapp import ServerApp
    from jupyter_server.services.kernels.kernelmanager import MappingKernelManager

    app = ServerApp()
    app.parse_command_line([a for a in cmd[3:] if a.startswith("--MappingKernelManager.")])
    return MappingKernelManager(config=app.config).untracked_message_types


def test_widget_messages_leave_the_kernel_indicator_alone_unless_asked():
    # JupyterLab and Notebook 7 skip the busy/idle statuses of untracked parents: a drag's moves
    # no longer re-render the toolbar (tests/browser checks the indicator and the latency)
    from jupyter_server.services.kernels.kernelmanager import MappingKernelManager

    default = list(MappingKernelManager.class_traits()["untracked_message_types"].default())
    assert "comm_msg" not in default and "execute_request" not in default
    assert _untracked(lab.lab_command(REPO, euid=1000)) == default + ["comm_msg"]
    assert _untracked(lab.lab_command(REPO, euid=1000, widget_busy=True)) == default
    more = lab.lab_command(REPO, euid=1000, extra=["--MappingKernelManager.untracked_message_types=my_msg"])
    assert _untracked(more) == default + ["comm_msg", "my_msg"]  # a user's own types extend the list


def test_main_passes_widget_busy_on(monkeypatch):
    calls = []
    monkeypatch.setattr(lab, "_become", lambda cmd, cwd: calls.append(cmd) or 0)
    lab.main(["--root", str(REPO)])
    lab.main(["--root", str(REPO), "--widget-busy"])
    assert "--MappingKernelManager.untracked_message_types=comm_msg" in calls[0]
    assert not any(a.startswith("--MappingKernelManager.") for a in calls[1]) and "--widget-busy" not in calls[1]


def test_main_without_jupyterlab_says_how_to_install_it(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "jupyter_server.services.kernels.kernelmanager", None)  # as if not installed
    monkeypatch.setattr(lab, "_become", lambda cmd, cwd: pytest.fail("started JupyterLab without it"))
    assert lab.main(["--root", str(REPO)]) == 2
    assert "pip install -e '.[lab]'" in capsys.readouterr().err


def test_the_kernels_get_one_blas_thread_unless_the_user_chose(monkeypatch):
    """The course's matrices are small: BLAS threads only spin (course.config.ONE_BLAS_THREAD)."""
    seen = []
    monkeypatch.setattr(lab, "_become", lambda cmd, cwd: seen.append(dict(os.environ)) or 0)
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    lab.main(["--root", str(REPO), "--no-browser"])
    assert seen[0]["OPENBLAS_NUM_THREADS"] == "1" and seen[0]["OMP_NUM_THREADS"] == "3"
