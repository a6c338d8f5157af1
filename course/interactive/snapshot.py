"""The static figure of a playground: its display lists drawn by matplotlib, as a PNG.

Where widgets do not run (nbconvert, the HTML course, a plain kernel) a playground shows
this picture instead of the live canvas. It is drawn from the very lists the browser draws
(:mod:`course.interactive.display`), so the still image and the live view agree pixel for pixel in
layout: one axes covering the figure, x to the right and y DOWN in canvas pixels.

>>> png = png_of([["line", "link", 0, [10, 10, 90, 50]]], size=(100, 60))
>>> png[:4]
b'\\x89PNG'
"""

from __future__ import annotations

import io

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Arc, Circle, Ellipse, Polygon

from course._validate import as_finite, as_scalar
from course.interactive.display import STYLES

__all__ = ["draw_items", "png_of", "MAX_PIXELS"]

#: The largest side of a picture, in pixels (and the largest ``dpi``).
MAX_PIXELS = 10_000


def _pt(px, dpi):
    return float(px) * 72.0 / dpi  # matplotlib widths and font sizes are in points


def _style(styles, name, width, dpi):
    s = styles.get(name, {})
    stroke = s.get("stroke", "#000000")
    style = {"color": stroke, "alpha": s.get("alpha", 1.0), "lw": _pt(width if width else s.get("width", 1), dpi),
             "solid_capstyle": "round" if s.get("cap") == "round" else "butt"}
    if s.get("dash"):
        style["linestyle"] = (0, tuple(_pt(d, dpi) / style["lw"] for d in s["dash"]))  # dashes scale with width
    return style, s


def draw_items(ax, items, *, styles=None, dpi: float = 100.0) -> None:
    """Draw display-list items (:mod:`course.interactive.display`) on ``ax``, whose data coordinates are pixels."""
    styles = STYLES if styles is None else styles
    for item in items:
        kind, name = item[0], item[1]
        if kind == "text":
            s = styles.get(name, {})
            size = float(str(s.get("font", "11px")).split("px")[0])
            ax.text(*item[2], str(item[3]), fontsize=_pt(size, dpi), color=s.get("fill", "#000000"),
                    ha="left", va="baseline")
            continue
        if kind in ("poly", "dots"):
            s = styles.get(name, {})
            fill = dict(color=s.get("fill", s.get("stroke", "#000000")), alpha=s.get("alpha", 1.0), lw=0)
            p = np.reshape(item[2], (-1, 2 if kind == "poly" else 3))
            if kind == "poly" and len(p) >= 3:
                ax.add_patch(Polygon(p, closed=True, **fill))
            elif kind == "dots":
                for x, y, r in p:
                    ax.add_patch(Circle((x, y), r, **fill))
            continue
        line, s = _style(styles, name, item[2], dpi)
        p = np.asarray(item[3], dtype=float)
        if kind == "line":
            xy = p.reshape(-1, 2)
            ax.plot(xy[:, 0], xy[:, 1], **line)
        elif kind == "segs":
            for seg in p.reshape(-1, 2, 2):
                ax.plot(seg[:, 0], seg[:, 1], **line)
        elif kind == "cross":
            for x, y, h in p.reshape(-1, 3):
                ax.plot([x - h, x + h], [y - h, y + h], **line)
                ax.plot([x - h, x + h], [y + h, y - h], **line)
        else:
            patch = dict(edgecolor=line["color"], alpha=line["alpha"], lw=line["lw"], fill=False,
                         linestyle=line.get("linestyle", "solid"))
            if kind == "ring":
                for x, y, r in p.reshape(-1, 3):
                    ax.add_patch(Circle((x, y), r, **patch))
            elif kind == "arc":  # canvas angles (towards +y, down) are matplotlib's in these y-down axes
                cx, cy, r, a0, a1 = p
                ax.add_patch(Arc((cx, cy), 2 * r, 2 * r, theta1=np.degrees(a0), theta2=np.degrees(a1), **patch))
            elif kind == "ellipse":
                cx, cy, rx, ry, angle = p
                ax.add_patch(Ellipse((cx, cy), 2 * rx, 2 * ry, angle=np.degrees(angle), **patch))


def png_of(*layers, size, styles=None, dpi: float = 100.0) -> bytes:
    """PNG bytes of the display lists ``layers`` (drawn in order) on a white canvas of ``size`` pixels.

    ``size``: (width, height), whole pixels 1 to :data:`MAX_PIXELS`; ``0 < dpi <= MAX_PIXELS``.
    """
    px = as_finite(size, "size", shape=(2,))
    if np.any(px < 1) or np.any(px > MAX_PIXELS) or np.any(px != np.round(px)):
        raise ValueError(f"size must be whole pixels (width, height), 1 to {MAX_PIXELS}, got {px.tolist()}")
    w, h = (int(v) for v in px)
    dpi = as_scalar(dpi, "dpi", positive=True, maximum=MAX_PIXELS)
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_axis_off()
    for items in layers:
        draw_items(ax, items, styles=styles, dpi=dpi)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, facecolor="white")
    return buf.getvalue()
