"""How fast a drag is handled: the kernel side of one pointer event, bytes per frame, and a real browser.

Kernel side: a live Playground (2D: planar chains of 3, 7 and 20 links, every method; 3D: a
4-joint arm) receives the pointer messages the browser sends, fed to its canvas as the
kernel's comm would (``GeometryCanvas.receive``); each is timed from the message to the frame
handed to the comm: parse, pixel -> ray -> pick -> drag_in_screen_plane -> solve from the
previous pose -> project -> display list -> JSON. The frame's size is its JSON. For
comparison, the same per event on a trivial ipympl figure (a line set to the mouse, then
what ipympl does for a frame: an Agg draw and a PNG diff image).

Browser: runs tests/browser/test_playground_browser.py (JupyterLab + Chromium) and prints its
table (mousemove -> next frame, bytes per frame, and the ipympl reference measured in the same run).
``--compare`` runs it twice, with the course command's default and with ``--widget-busy``
(Jupyter's default kernel indicator, which shows every widget message), and prints both tables
and the medians of both side by side.

    python benchmarks/bench_interaction.py [--events 200] [--no-browser | --compare]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from course import Chain, Joint, planar_chain  # noqa: E402
from course.interactive.widgets import Playground, Playground3D  # noqa: E402
from course.kinematics.solvers import METHODS  # noqa: E402
from course.picking.camera import project  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def arm(n):
    lengths = np.linspace(1.0, 0.5, n)
    lengths *= 2.3 / lengths.sum()
    return planar_chain(lengths), np.full(n, 0.9 / n) + 0.05


def robot():
    chain = Chain([Joint.revolute(0.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0)),
                   Joint.revolute(0.8, axis=(0, 1, 0)), Joint.revolute(0.5, axis=(0, 0, 1))], dim=3)
    return chain, np.array([0.3, -0.6, 0.8, 0.2])


def canvas_px(pg, world):
    w = np.append(world, 0.0) if len(world) == 2 else np.asarray(world)
    win = project(w, *pg.view.camera())
    return float(win[0]), float(pg.view.size[1] - win[1])


def time_events(pg, grabbed_world, events, radius_px=40.0):
    """Per-event times (ms) and frame sizes (bytes) of pointer moves on a circle, after a press on ``grabbed_world``."""
    canvas = canvas_px(pg, grabbed_world)
    seq = 0

    def send(event, xy):
        nonlocal seq
        seq += 1
        pg.canvas.receive({"type": "pointer", "event": event, "x": xy[0], "y": xy[1], "button": 0, "seq": seq})

    send("down", canvas)
    times, sizes = [], []
    for t in np.linspace(0.0, 2 * np.pi, events):
        xy = (canvas[0] + radius_px * np.sin(t), canvas[1] - radius_px * (1 - np.cos(t)))
        t0 = time.perf_counter()
        send("move", xy)
        times.append((time.perf_counter() - t0) * 1e3)
        sizes.append(pg.canvas.last_frame_bytes)
    send("up", xy)
    return times, sizes


def live(cls, chain, q0, method):
    pg = cls(chain, q0=q0, method=method, interactive=True)
    pg.canvas.comm.publish_msg = lambda *args, **kwargs: None  # no front end: frames stop at the comm
    return pg


def stats(times):
    return statistics.median(times), float(np.percentile(times, 90)), max(times)


def time_ipympl(events):
    """Per-event times (ms) on ipympl's canvas: the front end's JSON, then a frame (Agg draw + PNG diff image)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from ipympl.backend_nbagg import Canvas, FigureManager
    from matplotlib.figure import Figure

    matplotlib.use("Agg")  # importing ipympl switched the backend
    fig = Figure(figsize=(4.2, 4.2), dpi=100)
    canvas = Canvas(fig)
    manager = FigureManager(canvas, 0)
    canvas.send = lambda content, buffers=None: None
    ax = fig.add_subplot()
    ax.set(xlim=(0, 1), ylim=(0, 1))
    (line,) = ax.plot([0.5, 0.5], [0.0, 1.0], lw=3)
    fig.canvas.mpl_connect("motion_notify_event",
                           lambda e: line.set_xdata([e.xdata, e.xdata]) if e.inaxes is ax else None)
    canvas.draw()
    canvas.get_diff_image()
    times = []
    for k in range(events):
        t0 = time.perf_counter()
        manager.handle_json({"type": "motion_notify", "x": 100 + k % 200, "y": 200, "button": 0, "buttons": 0,
                             "modifiers": [], "guiEvent": None})
        canvas.draw()
        canvas.get_diff_image()
        times.append((time.perf_counter() - t0) * 1e3)
    manager.destroy()
    return times


def kernel_tables(events):
    print(f"kernel side: one pointer message -> its frame handed to the comm (pixel -> ray -> pick -> "
          f"drag_in_screen_plane -> solve from the previous pose -> project -> display list -> JSON), "
          f"{events} moves on a 40-pixel circle, default iterations per event (25; 5 sweeps for ccd/fabrik); ms")
    print("| chain | method | drag | median | p90 | max | bytes/frame median | bytes/frame max |")
    print("|---|---|---|---|---|---|---|---|")
    rows = [(f"2D, {n} links", Playground, *arm(n), method) for n in (3, 7, 20) for method in METHODS]
    rows += [("3D, 4 joints", Playground3D, *robot(), method) for method in ("pinv", "dls", "ccd")]
    for name, cls, chain, q0, method in rows:
        for drag in ("target", "link"):
            pg = live(cls, chain, q0, method)
            ctl = pg.controller
            grabbed = ctl.end_point if drag == "target" else chain.point_on_link(ctl.q, chain.n // 2, 0.5)
            try:
                times, sizes = time_events(pg, grabbed, events)
            finally:
                pg.close()
            m = stats(times)
            print(f"| {name} | {method} | {drag} | {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} | "
                  f"{statistics.median(sizes):.0f} | {max(sizes)} |")
    print()
    try:
        m = stats(time_ipympl(events))
    except ImportError:
        print("(ipympl is not installed: no reference row)")
        return
    print("reference: a trivial ipympl figure per mousemove (handle_json + Agg draw + PNG diff image), ms")
    print("| median | p90 | max |")
    print("|---|---|---|")
    print(f"| {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} |")
    print()


def browser_tables(widget_busy=False):
    """Run the browser test, print its table; what it measured (its JSON; None when it measured nothing)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "latency.json"
        env = dict(os.environ, COURSE_LATENCY_JSON=str(out), COURSE_WIDGET_BUSY="1" if widget_busy else "0")
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                               "tests/browser/test_playground_browser.py"], cwd=ROOT, env=env,
                              capture_output=True, text=True)
        md = out.with_suffix(".md")
        if not md.exists():
            tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-15:])
            print(f"browser test produced no measurement:\n{tail}")
            return None
        print(md.read_text())
        data = json.loads(out.read_text())
        print(f"(browser test exit code {proc.returncode}; {len(data['rows'])} rows)")
        return data


def compare_tables():
    """The browser test with the course command's default, then with --widget-busy; medians side by side."""
    runs = {}
    for label, busy in (("default", False), ("--widget-busy", True)):
        print(f"### course command: {label}")
        runs[label] = browser_tables(widget_busy=busy)
    if not all(runs.values()):
        return
    print("mousemove -> next frame, median ms (worst), the course command's default against --widget-busy")
    print("| path | drag | default | --widget-busy |")
    print("|---|---|---|---|")
    busy = {(r["path"], r["drag"]): r for r in runs["--widget-busy"]["rows"]}
    for r in runs["default"]["rows"]:
        b = busy.get((r["path"], r["drag"]))
        other = f"{b['median_ms']:.1f} ({b['worst_ms']:.1f})" if b else "-"
        print(f"| {r['path']} | {r['drag']} | {r['median_ms']:.1f} ({r['worst_ms']:.1f}) | {other} |")
    pooled = {label: data["pooled_ms"] for label, data in runs.items()}  # the test's "all drags together" median
    if None not in pooled.values():
        print(f"| geometry canvas | all six drags' moves | {pooled['default']:.1f} | {pooled['--widget-busy']:.1f} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", type=int, default=200, help="pointer moves per measurement")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--no-browser", action="store_true", help="skip the JupyterLab + Chromium measurement")
    group.add_argument("--compare", action="store_true",
                       help="run the browser measurement with the course command's default and with --widget-busy")
    args = parser.parse_args(argv)
    kernel_tables(args.events)
    if args.compare:
        compare_tables()
    elif not args.no_browser:
        browser_tables()


if __name__ == "__main__":
    main()
