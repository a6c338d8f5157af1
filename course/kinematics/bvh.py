"""BVH (Biovision Hierarchy) motion files, read into and written from plain data.

A file is a HIERARCHY (one ROOT and its JOINTs, depth first, each with an ``OFFSET`` from its
parent, its ``CHANNELS`` and at most one ``End Site``), then the MOTION: ``Frames: N``,
``Frame Time: t`` and N lines of numbers, one column per channel in hierarchy order.

What is read: any whitespace between words (spaces, tabs, CRLF line ends, blank lines, a UTF-8
byte order mark); braces and statements on their own lines or several to a line (``End Site { OFFSET 0 1 0 }``).
``OFFSET``'s 3 numbers, ``CHANNELS``' count and names, a joint's name and ``Site`` are on their keyword's line;
``MOTION``, ``Frames: N``, ``Frame Time: t`` and each frame have a line each. Keywords and channel names are
case-sensitive, as in the format. A joint name is one word (no spaces).
Each joint has 0 (``CHANNELS 0`` or no ``CHANNELS`` line), 3 or 6 channels among the six
:data:`CHANNEL_NAMES`, none twice: 6 channels are all six, in any order (the position channels
anywhere among the rotations); 3 channels are the three rotations in any order, or the three
positions in any order (a joint that only slides). ``Frame Time`` is a finite number >= 0.

What is refused (:class:`BvhError`, naming the line): several ROOTs; a channel count other than 0, 3
or 6; 3 channels mixing positions and rotations; unknown or repeated channel names; duplicate joint names;
two End Sites in one joint; a number that is not a plain decimal (``nan``, ``inf``, ``1_0``) or
overflows; a frame line without exactly one number per channel; a frame count other than ``Frames:``;
anything after ``MOTION`` on its line. (Without channels there are no frame lines: a non-blank one is refused.)

Conventions (:func:`joint_frames`): angles are in degrees; the rotation channels compose left to
right in the order listed (``Zrotation Xrotation Yrotation`` is ``Rz @ Rx @ Ry``); a joint's local
transform is ``[R, offset + p]`` with ``p`` its position channels (zero without them), for the ROOT
too, wherever the position channels are listed; ``world_k = world_parent @ local_k``.

>>> text = '''HIERARCHY
... ROOT Hips {
...   OFFSET 0 0 0
...   CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
...   JOINT Arm { OFFSET 1 0 0
...     CHANNELS 3 Zrotation Xrotation Yrotation
...     End Site { OFFSET 1 0 0 } } }
... MOTION
... Frames: 1
... Frame Time: 0.04
... 0 0 5 90 0 0 0 0 0'''
>>> hierarchy, motion = parse_bvh(text)
>>> hierarchy.names, hierarchy.channel_slice("Arm"), motion.shape
(('Hips', 'Arm'), slice(6, 9, None), (1, 9))
>>> joint_positions(hierarchy, motion[0])
array([[0., 0., 5.],
       [0., 1., 5.]])
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from course._files import write_atomic
from course._validate import _short, as_finite, as_real, as_scalar

__all__ = ["BvhError", "BvhJoint", "BvhHierarchy", "CHANNEL_NAMES", "parse_bvh", "read_bvh", "format_bvh",
           "write_bvh", "local_rotation", "joint_frames", "joint_positions", "end_site_positions"]

POSITIONS = ("Xposition", "Yposition", "Zposition")
ROTATIONS = ("Xrotation", "Yrotation", "Zrotation")
#: The six channel names a BVH file may list.
CHANNEL_NAMES = POSITIONS + ROTATIONS

_NUM = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_NUMBER = re.compile(_NUM, re.ASCII)
_ROW = re.compile(rf"(?:{_NUM}(?:\s+{_NUM})*)?", re.ASCII)
_FRAMES = re.compile(r"Frames:\s*(.*)", re.ASCII)
_FRAME_TIME = re.compile(r"Frame\s+Time:\s*(.*)", re.ASCII)
_KEYWORDS = frozenset(("{", "}", "OFFSET", "CHANNELS", "JOINT", "End", "ROOT", "MOTION"))


class BvhError(ValueError):
    """Malformed BVH text. The message starts with ``line N:`` (1-based); ``line`` holds ``N``.

    >>> parse_bvh("HIERARCHY\\nJOINT a")
    Traceback (most recent call last):
    ...
    course.kinematics.bvh.BvhError: line 2: expected 'ROOT' after 'HIERARCHY', found 'JOINT'
    """

    def __init__(self, message: str, line: int | None = None):
        super().__init__(message)
        self.line = line


def _error(line: int, message: str) -> BvhError:
    return BvhError(f"line {line}: {message}", line)


def _found(word, end: str = "the end of the file") -> str:
    return end if word is None else _short(word)


def _channel_problem(channels: tuple) -> str | None:
    """What is wrong with a joint's channel list, or None (the rules of the module docstring)."""
    unknown = [c for c in channels if c not in CHANNEL_NAMES]
    if unknown:
        return (f"unknown channel name(s) {', '.join(_short(c) for c in unknown)}: "
                f"expected names among {', '.join(CHANNEL_NAMES)}")
    repeated = sorted({c for c in channels if channels.count(c) > 1})
    if repeated:
        return f"channel(s) {', '.join(repeated)} listed twice"
    if len(channels) not in (0, 3, 6):
        return f"expected 0, 3 or 6 channels, found {len(channels)}"
    if len(channels) == 3 and set(channels) not in (set(POSITIONS), set(ROTATIONS)):
        return f"expected 3 channels to be the three rotations or the three positions, found {' '.join(channels)}"
    return None


def _triple(value, name: str) -> tuple[float, float, float]:
    return tuple(float(v) for v in as_finite(value, name, shape=(3,)))


@dataclass(frozen=True)
class BvhJoint:
    """One joint: its name, its parent's index (None for the ROOT), offset, channels and End Site offset.

    >>> BvhJoint("Hips", None, (0, 0, 0), ("Zrotation", "Xrotation", "Yrotation")).offset
    (0.0, 0.0, 0.0)
    """

    name: str
    parent: int | None
    offset: tuple[float, float, float]
    channels: tuple[str, ...] = ()
    end_site: tuple[float, float, float] | None = None

    def __post_init__(self):
        name = self.name
        if not isinstance(name, str) or name in ("{", "}") or name.split() != [name]:
            raise ValueError(f"name must be one word (no spaces, not a brace), got {_short(name)}")
        parent = self.parent
        if parent is not None and (isinstance(parent, bool) or not isinstance(parent, (int, np.integer))
                                   or parent < 0):
            raise ValueError(f"parent of {name!r} must be None or an index >= 0, got {_short(parent)}")
        object.__setattr__(self, "parent", None if parent is None else int(parent))
        object.__setattr__(self, "offset", _triple(self.offset, f"offset of {name!r}"))
        if isinstance(self.channels, str) or not np.iterable(self.channels):
            raise TypeError(f"channels of {name!r} must be a sequence of channel names, got {_short(self.channels)}")
        channels = tuple(self.channels)
        if (problem := _channel_problem(channels)) is not None:
            raise ValueError(f"channels of {name!r}: {problem}")
        object.__setattr__(self, "channels", channels)
        if self.end_site is not None:
            object.__setattr__(self, "end_site", _triple(self.end_site, f"end_site of {name!r}"))


@dataclass(frozen=True)
class BvhHierarchy:
    """The skeleton of a file: its joints in file order (depth first, the ROOT first) and the frame time.

    >>> h = BvhHierarchy((BvhJoint("Hips", None, (0, 0, 0), POSITIONS + ROTATIONS),
    ...                   BvhJoint("Leg", 0, (0, -1, 0), ROTATIONS)), frame_time=0.04)
    >>> h.channel_count, h.channel_slice("Leg"), h.index("Leg")
    (9, slice(6, 9, None), 1)
    """

    joints: tuple[BvhJoint, ...]
    frame_time: float

    def __post_init__(self):
        if isinstance(self.joints, (str, bytes)) or not np.iterable(self.joints):
            raise TypeError(f"joints must be a sequence of BvhJoint, got {_short(self.joints)}")
        joints = tuple(self.joints)
        if not joints:
            raise ValueError("joints must contain at least one BvhJoint (the ROOT)")
        path, first = [], {}  # the open joints (the ancestors of the next one); where each name is
        for k, j in enumerate(joints):
            if not isinstance(j, BvhJoint):
                raise TypeError(f"joints[{k}] must be a BvhJoint, got {type(j).__name__}")
            if j.name in first:
                raise ValueError(f"joint names must be unique: joints[{first[j.name]}] and joints[{k}] are {j.name!r}")
            first[j.name] = k
            if (k == 0) != (j.parent is None):
                raise ValueError(f"joints[{k}] ({j.name!r}) has parent {j.parent}: joints[0] is the one ROOT "
                                 "(parent None), every other joint has a parent")
            while path and path[-1] != j.parent:
                path.pop()
            if k and not path:
                raise ValueError(f"joints[{k}] ({j.name!r}) has parent {j.parent}, which is neither joints[{k - 1}] "
                                 "nor one of its ancestors: joints must be in depth-first file order")
            path.append(k)
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "frame_time", as_scalar(self.frame_time, "frame_time", nonnegative=True))
        object.__setattr__(self, "_index", first)
        object.__setattr__(self, "_starts", tuple(np.cumsum([0] + [len(j.channels) for j in joints]).tolist()))

    @property
    def channel_count(self) -> int:
        """The number of columns of the motion: all the joints' channels."""
        return self._starts[-1]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def index(self, name: str) -> int:
        """The index of the joint called ``name``; a KeyError listing the names if there is none."""
        if name not in self._index:
            raise KeyError(f"no joint named {_short(name)}; the joints are: {', '.join(self.names)}")
        return self._index[name]

    def channel_slice(self, name: str) -> slice:
        """The columns of joint ``name`` in the motion (an empty slice for a joint without channels)."""
        k = self.index(name)
        return slice(self._starts[k], self._starts[k + 1])


class _Cursor:
    """The words of the hierarchy, with their 1-based line numbers."""

    def __init__(self, lines: list[str]):
        self.lines, self.row, self.words, self.col, self.last = lines, 0, [], 0, 1

    def peek(self) -> tuple[str | None, int]:
        while self.col >= len(self.words) and self.row < len(self.lines):
            self.words, self.col, self.row = self.lines[self.row].split(), 0, self.row + 1
        if self.col < len(self.words):
            self.last = self.row
            return self.words[self.col], self.row
        return None, self.last

    def take(self) -> tuple[str | None, int]:
        word, line = self.peek()
        self.col += 1
        return word, line

    def word_on_line(self) -> str | None:
        """The next word if it is on the line of the last word taken (consumed), else None."""
        if self.col < len(self.words):
            self.col += 1
            return self.words[self.col - 1]
        return None

    def statement(self) -> list[str]:
        """The words of a statement: the rest of the line, up to a brace or a keyword (left for the next take)."""
        end = self.col
        while end < len(self.words) and self.words[end] not in _KEYWORDS:
            end += 1
        words, self.col = self.words[self.col:end], end
        return words


def _offset(cur: _Cursor, where: str) -> tuple[float, float, float]:
    word, line = cur.take()
    if word != "OFFSET":
        raise _error(line, f"expected 'OFFSET' in {where}, found {_found(word)}")
    words = cur.statement()
    if len(words) != 3 or not all(_NUMBER.fullmatch(w) for w in words):
        raise _error(line, f"expected 3 numbers after 'OFFSET', found {_short(' '.join(words)) if words else 'none'}")
    values = tuple(float(w) for w in words)
    if not all(map(math.isfinite, values)):
        raise _error(line, f"OFFSET {' '.join(words)} overflows: expected finite numbers")
    return values


def _channels(cur: _Cursor, line: int) -> tuple[str, ...]:
    words = cur.statement()
    if not words or not re.fullmatch(r"\d+", words[0], re.ASCII):
        found = _short(words[0]) if words else "none"
        raise _error(line, f"expected a channel count after 'CHANNELS', found {found}")
    count, names = int(words[0]), tuple(words[1:])
    if count not in (0, 3, 6):
        raise _error(line, f"expected 0, 3 or 6 channels after 'CHANNELS', found {count}")
    if len(names) != count:
        raise _error(line, f"expected {count} channel names after 'CHANNELS {count}', found {len(names)}")
    if (problem := _channel_problem(names)) is not None:
        raise _error(line, problem)
    return names


def _open(cur: _Cursor, keyword: str, line: int, parent: int | None, rows: list, first: dict) -> int:
    """Read ``name {``, the OFFSET and the CHANNELS of a joint; append its row and return its index."""
    name = cur.word_on_line()
    if name is None or name in ("{", "}"):
        raise _error(line, f"expected a joint name after '{keyword}' on its line, found {_found(name, 'none')}")
    if name in first:
        raise _error(line, f"duplicate joint name {name!r} (first at line {first[name]})")
    first[name] = line
    where = f"'{keyword} {name}'"
    word, at = cur.take()
    if word != "{":
        raise _error(at, f"expected '{{' after {where}, found {_found(word)}")
    offset = _offset(cur, where)
    channels = ()
    word, at = cur.peek()
    if word == "CHANNELS":
        cur.take()
        channels = _channels(cur, at)
    rows.append([name, parent, offset, channels, None, where])
    return len(rows) - 1


def _end_site(cur: _Cursor, line: int, row: list) -> tuple[float, float, float]:
    site = cur.word_on_line()
    if site != "Site":
        raise _error(line, f"expected 'Site' after 'End', found {_found(site, 'none')}")
    where = f"the End Site of {row[5]}"
    if row[4] is not None:
        raise _error(line, f"{row[5]} has a second End Site: expected at most one per joint")
    word, at = cur.take()
    if word != "{":
        raise _error(at, f"expected '{{' after 'End Site' in {row[5]}, found {_found(word)}")
    offset = _offset(cur, where)
    word, at = cur.take()
    if word != "}":
        raise _error(at, f"expected '}}' closing {where}, found {_found(word)}")
    return offset


def _motion(lines: list[str], start: int, channel_count: int) -> tuple[float, np.ndarray]:
    """Read the lines after MOTION (``lines[start:]``; ``start`` is also the MOTION line's number)."""
    def statement(i: int, after: int, pattern: re.Pattern, what: str) -> tuple[int, str]:
        while i < len(lines) and not lines[i].strip():
            i += 1
        match = pattern.fullmatch(lines[i].strip()) if i < len(lines) else None
        if match is None:
            found = _short(lines[i].strip()) if i < len(lines) else "the end of the file"
            raise _error(i + 1 if i < len(lines) else after, f"expected '{what}' after line {after}, found {found}")
        return i, match[1].strip()

    i, count = statement(start, start, _FRAMES, "Frames: <count>")
    frames_line = i + 1
    if not re.fullmatch(r"\d+", count, re.ASCII):
        raise _error(frames_line, f"expected a whole number after 'Frames:', found {_short(count)}")
    frames = int(count)
    i, value = statement(i + 1, frames_line, _FRAME_TIME, "Frame Time: <seconds>")
    if not _NUMBER.fullmatch(value) or not 0 <= float(value) < math.inf:
        raise _error(i + 1, f"expected a finite number of seconds >= 0 after 'Frame Time:', found {_short(value)}")
    values, where = [], []
    for j in range(i + 1, len(lines)):
        text = lines[j].strip()
        if not text:
            continue
        words, row = text.split(), len(where)
        if not _ROW.fullmatch(text):
            bad = next((w for w in words if not _NUMBER.fullmatch(w)), None)
            if bad is not None:
                raise _error(j + 1, f"motion row {row}: expected a number, found {_short(bad)}")
        if row == frames:
            raise _error(j + 1, f"expected {frames} frame lines after 'Frames: {frames}' (line {frames_line}), "
                                "found more")
        if len(words) != channel_count:
            raise _error(j + 1, f"motion row {row}: expected {channel_count} numbers (one per channel), "
                                f"found {len(words)}")
        values.extend(map(float, words))
        where.append(j + 1)
    if channel_count == 0:
        return float(value), np.zeros((frames, 0))
    if len(where) != frames:
        raise _error(frames_line, f"expected {frames} frame lines after 'Frames: {frames}', found {len(where)}")
    motion = np.array(values, dtype=np.float64).reshape(frames, channel_count)
    if not np.isfinite(motion).all():
        row, col = (int(v) for v in np.argwhere(~np.isfinite(motion))[0])
        word = lines[where[row] - 1].split()[col]
        raise _error(where[row], f"motion row {row}: {word} overflows: expected a finite number")
    return float(value), motion


def parse_bvh(text: str) -> tuple[BvhHierarchy, np.ndarray]:
    """The hierarchy and the motion ``(frames, channel_count)`` (float64) of BVH ``text``; BvhError if malformed.

    >>> h, m = parse_bvh("HIERARCHY ROOT a { OFFSET 0 0 0 }\\nMOTION\\nFrames: 2\\nFrame Time: 0.5")
    >>> h.joints[0], m.shape
    (BvhJoint(name='a', parent=None, offset=(0.0, 0.0, 0.0), channels=(), end_site=None), (2, 0))
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a str (decode bytes first), got {type(text).__name__}")
    lines = text.removeprefix("\ufeff").split("\n")
    cur = _Cursor(lines)
    word, line = cur.take()
    if word != "HIERARCHY":
        raise _error(line, f"expected 'HIERARCHY' at the start, found {_found(word)}")
    word, line = cur.take()
    if word != "ROOT":
        raise _error(line, f"expected 'ROOT' after 'HIERARCHY', found {_found(word)}")
    rows, first = [], {}
    stack = [_open(cur, "ROOT", line, None, rows, first)]
    while stack:
        word, line = cur.take()
        if word == "JOINT":
            stack.append(_open(cur, "JOINT", line, stack[-1], rows, first))
        elif word == "End":
            rows[stack[-1]][4] = _end_site(cur, line, rows[stack[-1]])
        elif word == "}":
            stack.pop()
        else:
            raise _error(line, f"expected 'JOINT', 'End Site' or '}}' in {rows[stack[-1]][5]}, found {_found(word)}")
    word, line = cur.take()
    if word == "ROOT":
        raise _error(line, "found a second 'ROOT': files with several ROOTs are not supported (one skeleton per file)")
    if word != "MOTION":
        raise _error(line, f"expected 'MOTION' after the hierarchy, found {_found(word)}")
    if (extra := cur.word_on_line()) is not None:
        raise _error(line, f"expected nothing after 'MOTION' on its line, found {_short(extra)}")
    frame_time, motion = _motion(lines, line, sum(len(row[3]) for row in rows))
    return BvhHierarchy(tuple(BvhJoint(*row[:5]) for row in rows), frame_time), motion


def read_bvh(path) -> tuple[BvhHierarchy, np.ndarray]:
    """:func:`parse_bvh` of the UTF-8 file ``path``; its errors start with the path."""
    path = Path(path)
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            text = fh.read()
    except UnicodeDecodeError as exc:
        raise BvhError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason})") from exc
    try:
        return parse_bvh(text)
    except BvhError as exc:
        raise BvhError(f"{path}: {exc}", exc.line) from None


def _check_hierarchy(hierarchy) -> BvhHierarchy:
    if not isinstance(hierarchy, BvhHierarchy):
        raise TypeError(f"hierarchy must be a BvhHierarchy, got {type(hierarchy).__name__}")
    return hierarchy


def _check_motion(hierarchy, motion) -> np.ndarray:
    _check_hierarchy(hierarchy)
    arr = as_real(motion, "motion")
    count = hierarchy.channel_count
    if arr.ndim != 2 or arr.shape[1] != count:
        raise ValueError(f"motion must have shape (frames, {count}) (one column per channel of the hierarchy), "
                         f"got shape {arr.shape}")
    if not np.isfinite(arr).all():
        row, col = (int(v) for v in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"motion must be finite (no NaN or inf), got {arr[row, col]} at row {row}, column {col}")
    return arr


def format_bvh(hierarchy: BvhHierarchy, motion) -> str:
    """Canonical BVH text: tab indentation, numbers as ``repr`` (``parse_bvh`` gives them back bit for bit).

    >>> h = BvhHierarchy((BvhJoint("a", None, (0, 0.5, 0), ("Zrotation", "Xrotation", "Yrotation")),), 0.04)
    >>> format_bvh(h, [[90, 0, 0]]).splitlines()
    ['HIERARCHY', 'ROOT a', '{', '\\tOFFSET 0.0 0.5 0.0', '\\tCHANNELS 3 Zrotation Xrotation Yrotation', '}',
     'MOTION', 'Frames: 1', 'Frame Time: 0.04', '90.0 0.0 0.0']
    """
    motion = _check_motion(hierarchy, motion)
    joints, out, path = hierarchy.joints, ["HIERARCHY"], []

    def numbers(values) -> str:
        return " ".join(map(repr, values))

    def close():
        j, tabs = joints[path.pop()], "\t" * len(path)
        if j.end_site is not None:
            out.extend([f"{tabs}\tEnd Site", f"{tabs}\t{{", f"{tabs}\t\tOFFSET {numbers(j.end_site)}", f"{tabs}\t}}"])
        out.append(f"{tabs}}}")

    for k, j in enumerate(joints):
        while path and path[-1] != j.parent:
            close()
        tabs = "\t" * len(path)
        out.extend([f"{tabs}{'JOINT' if path else 'ROOT'} {j.name}", f"{tabs}{{", f"{tabs}\tOFFSET {numbers(j.offset)}",
                    f"{tabs}\tCHANNELS {len(j.channels)}" + "".join(f" {c}" for c in j.channels)])
        path.append(k)
    while path:
        close()
    out.extend(["MOTION", f"Frames: {len(motion)}", f"Frame Time: {hierarchy.frame_time!r}"])
    out.extend(numbers(row) for row in motion.tolist())
    return "\n".join(out) + "\n"


def write_bvh(path, hierarchy: BvhHierarchy, motion) -> None:
    """Write :func:`format_bvh` to ``path`` through a temporary file beside it, then rename it.

    The arguments are checked before anything is written: a bad call leaves ``path`` as it was.
    """
    write_atomic(Path(path), format_bvh(hierarchy, motion))


def _cos_sin(degrees: float) -> tuple[float, float]:
    """cos and sin of an angle in degrees, exact at multiples of 90."""
    quarter, rest = divmod(degrees, 90.0)
    if rest == 0.0:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(quarter) % 4]
    radians = math.radians(degrees)
    return math.cos(radians), math.sin(radians)


def _rotation(channels: tuple, values) -> np.ndarray:
    R = np.eye(3)
    for name, value in zip(channels, values, strict=True):
        if name in ROTATIONS:
            c, s = _cos_sin(float(value))
            ns = 0.0 - s  # (not -s: no -0.0 in an exact matrix)
            R = R @ {"X": np.array([[1.0, 0.0, 0.0], [0.0, c, ns], [0.0, s, c]]),
                     "Y": np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [ns, 0.0, c]]),
                     "Z": np.array([[c, ns, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])}[name[0]]
    return R


def local_rotation(channels, values) -> np.ndarray:
    """The (3, 3) rotation of channel ``values`` (degrees): the rotation channels composed in the order listed.

    Position channels among ``channels`` are skipped (their values are not used).

    >>> local_rotation(("Zrotation", "Xrotation", "Yrotation"), [90, 0, 0])
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    if isinstance(channels, str) or not np.iterable(channels):
        raise TypeError(f"channels must be a sequence of channel names, got {_short(channels)}")
    channels = tuple(channels)
    unknown = [c for c in channels if c not in CHANNEL_NAMES]
    if unknown or len(set(channels)) != len(channels):
        raise ValueError(f"channels must be distinct names among {', '.join(CHANNEL_NAMES)}, got {_short(channels)}")
    return _rotation(channels, as_finite(values, "values", shape=(len(channels),)))


def joint_frames(hierarchy: BvhHierarchy, frame) -> np.ndarray:
    """The (len(joints), 4, 4) world transforms of the joints for one ``frame`` (a row of the motion).

    ``world_k = world_parent @ [R_k, offset_k + p_k]`` (module docstring); the ROOT's parent is the world.
    """
    frame = as_finite(frame, "frame", shape=(_check_hierarchy(hierarchy).channel_count,))
    out = np.empty((len(hierarchy.joints), 4, 4))
    for k, j in enumerate(hierarchy.joints):
        values = frame[hierarchy._starts[k]:hierarchy._starts[k + 1]]
        local = np.eye(4)
        local[:3, :3] = _rotation(j.channels, values)
        local[:3, 3] = j.offset
        for name, value in zip(j.channels, values, strict=True):
            if name in POSITIONS:
                local[POSITIONS.index(name), 3] += value
        out[k] = local if j.parent is None else out[j.parent] @ local
    return out


def joint_positions(hierarchy: BvhHierarchy, frame) -> np.ndarray:
    """The (len(joints), 3) world positions of the joints for one ``frame`` (a row of the motion)."""
    return joint_frames(hierarchy, frame)[:, :3, 3].copy()


def end_site_positions(hierarchy: BvhHierarchy, frame) -> np.ndarray:
    """The (m, 3) world positions of the End Sites for one ``frame``: row i is the i-th joint having one, in file order.

    >>> h = BvhHierarchy((BvhJoint("a", None, (0, 0, 0), ("Zrotation", "Xrotation", "Yrotation"), (1, 0, 0)),), 1)
    >>> end_site_positions(h, [90, 0, 0])
    array([[0., 1., 0.]])
    """
    frames = joint_frames(hierarchy, frame)
    ends = [(k, j.end_site) for k, j in enumerate(hierarchy.joints) if j.end_site is not None]
    return np.array([frames[k, :3, :3] @ e + frames[k, :3, 3] for k, e in ends]).reshape(len(ends), 3)
