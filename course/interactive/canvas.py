"""The browser canvas of the playgrounds: an anywidget that draws display lists and reports the mouse.

The front end is one ES module shipped in the package (``course/interactive/static/canvas.js``), with no
build step and nothing fetched: it draws what the kernel sends (the display lists of
:mod:`course.interactive.display`, in canvas pixels) and sends pointer events back in the same pixels.
It never solves, picks or projects. The protocol, as JSON custom messages:

- front end -> kernel: ``{"type": "pointer", "event": "down" | "move" | "up", "x": px, "y": px,
  "button": 0, "seq": n}`` (pixels from the canvas' top-left; ``seq`` counts up). The front end
  keeps at most one ``move`` in flight: until the frame that answers it arrives, newer
  positions replace each other and only the latest is sent, so no queue builds up behind a
  slow solve. Presses and releases are always sent. Moves are read from ``pointerrawupdate``
  where the browser has it (Chromium): ``pointermove`` waits for the next animation frame,
  which cost up to 16 ms before the kernel heard of a move.
- kernel -> front end: ``{"type": "frame", "ack": n, "items": [...], "readout": "...",
  "background": [...]}``; every pointer message is answered by one frame whose ``ack`` is its
  ``seq`` (``items``, ``readout`` and ``background`` only when they changed).

The kernel wraps each message's handling in a busy and an idle status. The course command
(:mod:`course.lab.launch`) has JupyterLab leave them out of the kernel indicator, which otherwise
re-renders the toolbar on each move before the frame is drawn.

The last full picture is also kept in the synced ``snapshot`` trait, which draws a view opened
later (or a notebook reopened without a kernel). A malformed message (wrong types, NaN or
huge coordinates, unknown events) is logged as a warning and answered with an empty frame;
it never raises in the kernel and never reaches the controller.

This module needs ``anywidget`` (``pip install -e '.[lab]'``); :mod:`course.interactive.widgets` imports
it only when a live playground is built.

>>> canvas = GeometryCanvas(width=200, height=100)
>>> events = []
>>> canvas.on_pointer(events.append)
>>> canvas.receive({"type": "pointer", "event": "down", "x": 10, "y": 20, "button": 0, "seq": 1})
>>> events
[PointerEvent(event='down', x=10.0, y=20.0, button=0, seq=1)]
>>> canvas.close()
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import anywidget
import traitlets

__all__ = ["GeometryCanvas", "PointerEvent", "parse_pointer", "ESM_PATH"]

log = logging.getLogger(__name__)

ESM_PATH = Path(__file__).resolve().parent / "static" / "canvas.js"
POINTER_EVENTS = ("down", "move", "up")
#: Coordinates beyond this many pixels from the canvas are not a mouse position.
MAX_PIXELS = 1e5


@dataclass(frozen=True)
class PointerEvent:
    """A checked pointer message: ``event`` in :data:`POINTER_EVENTS`, canvas pixels from the top-left."""

    event: str
    x: float
    y: float
    button: int
    seq: int


def _number(content, key):
    v = content.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f"{key} must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v) or abs(v) > MAX_PIXELS:
        raise ValueError(f"{key} must be a finite pixel position within {MAX_PIXELS:g}, got {v!r}")
    return v


def _integer(content, key, default=None):
    v = content.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise ValueError(f"{key} must be an integer >= 0, got {v!r}")
    return v


def parse_pointer(content) -> PointerEvent:
    """Check a pointer message from the front end; ValueError says what is wrong.

    >>> parse_pointer({"type": "pointer", "event": "move", "x": 1.5, "y": 2, "seq": 3})
    PointerEvent(event='move', x=1.5, y=2.0, button=0, seq=3)
    >>> parse_pointer({"type": "pointer", "event": "move", "x": float("nan"), "y": 2, "seq": 3})
    Traceback (most recent call last):
    ...
    ValueError: x must be a finite pixel position within 100000, got nan
    """
    if not isinstance(content, dict):
        raise ValueError(f"a pointer message must be a JSON object, got {type(content).__name__}")
    event = content.get("event")
    if event not in POINTER_EVENTS:
        raise ValueError(f"event must be one of {list(POINTER_EVENTS)}, got {event!r}")
    seq = _integer(content, "seq")
    return PointerEvent(event, _number(content, "x"), _number(content, "y"), _integer(content, "button", 0), seq)


def _seq_of(content):
    seq = content.get("seq") if isinstance(content, dict) else None
    return seq if isinstance(seq, int) and not isinstance(seq, bool) and seq >= 0 else None


class GeometryCanvas(anywidget.AnyWidget):
    """A canvas of ``width`` x ``height`` CSS pixels that draws display lists and reports pointer events.

    ``on_pointer(callback)`` registers ``callback(PointerEvent)``; the callback's changes are
    answered by :meth:`send_frame`. :meth:`close` drops every callback and closes the widget.
    ``frames_sent`` and ``last_frame_bytes`` count what went to the browser.
    """

    _esm = ESM_PATH.read_text(encoding="utf-8")
    width = traitlets.Int(500).tag(sync=True)
    height = traitlets.Int(500).tag(sync=True)
    styles = traitlets.Dict().tag(sync=True)
    snapshot = traitlets.Dict().tag(sync=True)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._pointer_callbacks = []
        self.frames_sent = 0
        self.last_frame_bytes = 0
        self.on_msg(self._on_custom_message)

    def on_pointer(self, callback) -> None:
        """Call ``callback(event)`` for every well-formed pointer message."""
        if not callable(callback):
            raise TypeError(f"callback must be callable, got {callback!r}")
        self._pointer_callbacks.append(callback)

    def _on_custom_message(self, _widget, content, _buffers):
        self.receive(content)

    def receive(self, content) -> None:
        """Handle one message from the front end (what ``on_msg`` delivers); never raises."""
        seq = _seq_of(content)
        try:
            kind = content.get("type") if isinstance(content, dict) else None
            if kind != "pointer":
                raise ValueError(f"unknown message type {kind!r} (expected 'pointer')")
            event = parse_pointer(content)
        except ValueError as exc:
            log.warning("course canvas: ignored a malformed message from the front end: %s", exc)
            if seq is not None:
                self.send_frame(ack=seq)  # the front end waits for this answer before its next move
            return
        answered = self.frames_sent
        for callback in list(self._pointer_callbacks):
            try:
                callback(event)
            except Exception:  # a broken handler must not take the kernel's message loop with it
                log.warning("course canvas: a pointer handler failed on %s", event, exc_info=True)
        if self.frames_sent == answered:
            self.send_frame(ack=event.seq)

    def send_frame(self, *, ack=None, items=None, readout=None, background=None) -> None:
        """Send one frame; ``None`` parts are unchanged in the browser."""
        content = {"type": "frame", "ack": ack}
        if items is not None:
            content["items"] = items
        if readout is not None:
            content["readout"] = readout
        if background is not None:
            content["background"] = background
        self.last_frame_bytes = len(json.dumps(content, separators=(",", ":")))
        self.frames_sent += 1
        if self.comm is not None:
            self.send(content)

    def close(self) -> None:
        """Drop the callbacks, stop listening, close the widget (and its comm)."""
        self._pointer_callbacks.clear()
        self.on_msg(self._on_custom_message, remove=True)
        super().close()
