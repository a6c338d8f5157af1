"""Create (or reuse) the separate virtual environment with nbgrader, for the round-trip test.

    python tools/nbgrader_venv.py [--venv DIR]

nbgrader pins its own Jupyter stack, so it lives in its own venv rather than in the test
extra. The venv holds nbgrader and this project's runtime dependencies (read from
the installed ``ik-course`` metadata); the tests put the checkout on ``PYTHONPATH`` so nbgrader's kernels import
``course`` from it. The default place is ``COURSE_NBGRADER_VENV`` or
``~/.cache/ik-course/nbgrader-venv``; running it again with the venv in place does nothing.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NBGRADER = "nbgrader==0.9.6"


def default_venv() -> Path:
    """Where the venv lives: ``COURSE_NBGRADER_VENV``, else under the user's cache folder."""
    env = os.environ.get("COURSE_NBGRADER_VENV")
    return Path(env) if env else Path.home() / ".cache" / "ik-course" / "nbgrader-venv"


def requirements() -> list[str]:
    """nbgrader (pinned) and the project's own runtime dependencies."""
    own = [r for r in importlib.metadata.requires("ik-course") or [] if "extra ==" not in r]
    return [NBGRADER, *own]


def ensure(venv: Path) -> Path:
    """The venv's ``bin/nbgrader``, creating the venv first when it is missing or incomplete."""
    exe = venv / "bin" / "nbgrader"
    marker = venv / ".ik-course-requirements"
    wanted = "\n".join(requirements())
    if exe.exists() and marker.exists() and marker.read_text() == wanted:
        return exe
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    subprocess.run([*pip, *requirements()], check=True)
    marker.write_text(wanted)
    return exe


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--venv", type=Path, default=default_venv(), help="where the venv goes (default: %(default)s)")
    args = p.parse_args(argv)
    print(ensure(args.venv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
