"""Writing files so that a reader never sees half of one: shared by authoring, grading and tools."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path


def write_atomic(path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder, then rename it.

    The file gets the usual permissions (0666 less the umask), not mkstemp's private 0600.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = Path(d) / "out" / "a.txt"
    ...     write_atomic(p, "hello")
    ...     p.read_text()
    'hello'
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class CannotWrite(OSError):
    """A folder cannot be created where asked: a file in the way, or the file system refuses."""


def is_inside(path, folder) -> bool:
    """Whether ``path`` is ``folder`` or lies under it (both resolved: links followed, ``..`` gone).

    >>> is_inside("/a/b/../c", "/a"), is_inside("/ab", "/a")
    (True, False)
    """
    return Path(folder).resolve() in (p := Path(path).resolve(), *p.parents)


def _nearest_existing(path: Path) -> Path:
    """``path`` itself if it exists (or is a symbolic link), else its nearest ancestor that does."""
    while not (path.exists() or path.is_symlink()) and path != path.parent:
        path = path.parent
    return path


def stage_beside(dest) -> Path:
    """Create a hidden, private, empty folder beside ``dest``, to build in and then rename onto ``dest``.

    Being in the same parent, the rename is atomic. The parent is created if missing. Raises
    :class:`CannotWrite` saying why when it cannot be done, before anything is written.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     stage = stage_beside(Path(d) / "out")
    ...     stage.parent == Path(d), stage.name.startswith(".out-")
    (True, True)
    >>> with tempfile.NamedTemporaryFile() as f:
    ...     stage_beside(Path(f.name) / "out")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    course._files.CannotWrite: ... is a file, not a folder
    """
    parent = Path(dest).parent
    existing = _nearest_existing(parent)
    if not existing.is_dir():
        raise CannotWrite(f"{existing} is a file, not a folder")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        return Path(tempfile.mkdtemp(prefix=f".{Path(dest).name}-", dir=parent))
    except OSError as exc:
        raise CannotWrite(f"cannot create a folder in {parent} ({exc.strerror or exc})") from exc


def publish_folder(stage, dest) -> None:
    """Put the folder ``stage`` in the place of ``dest`` (missing, an empty folder, or a folder to replace).

    Each step is a rename in one parent, so ``dest`` is at every moment either whole old or whole new;
    a replaced folder is deleted only once the new one is in place. ``stage`` gets the usual
    permissions of a folder (0777 less the umask), not mkdtemp's private 0700.
    """
    stage, dest = Path(stage), Path(dest)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(stage, 0o777 & ~umask)
    old = None
    if dest.is_dir() and not any(dest.iterdir()):
        dest.rmdir()
    elif dest.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{dest.name}-old-", dir=dest.parent))
        dest.rename(old / dest.name)
    stage.rename(dest)
    if old is not None:
        shutil.rmtree(old)
