"""How fast a drag is handled: kernel side per motion event, and (optionally) in a real browser.

Kernel side: a DragController2D wired to a ChainView on an Agg canvas, exactly as the
Playground wires it, receives synthesised matplotlib motion events along a circle; each
event is timed from the callback to the blitted frame (pick/solve from the previous pose,
artist updates, restore + draw the moving artists + blit). Planar chains of 3, 7 and 20
links, every method. For comparison: the same with a full figure redraw per event, the
solve alone, and the ipympl canvas (which also encodes the frame as a PNG for the browser).

Browser: runs tests/browser/test_playground_browser.py (JupyterLab + Chromium, a 7-link
Playground) with blitting on and off and prints its mousemove -> next canvas frame table.

    python benchmarks/bench_interaction.py [--events 200] [--no-browser]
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
from matplotlib.backend_bases import MouseButton, MouseEvent  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from course import planar_chain  # noqa: E402
from course.controllers import DragController2D  # noqa: E402
from course.solvers import METHODS  # noqa: E402
from course.widgets import ChainView  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def arm(n):
    lengths = np.linspace(1.0, 0.5, n)
    lengths *= 2.3 / lengths.sum()
    return planar_chain(lengths), np.full(n, 0.9 / n) + 0.05


def path_on_circle(chain, events):
    """Targets along a circle inside the reach, starting at the end point of q0's neighbourhood."""
    r = chain.reach
    t = np.linspace(0.0, 2 * np.pi, events)
    return np.c_[0.55 * r + 0.25 * r * np.cos(t), 0.25 * r * np.sin(t)]


def wired(chain, q0, method, *, blit=True):
    fig = Figure(figsize=(5, 5), dpi=100, layout="tight")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ctl = DragController2D(chain, q0, axes=ax, method=method)
    view = ChainView(fig, ax, ctl, blit=blit)
    ctl.observe(lambda c, what: (view.update(), view.refresh()))
    ctl.connect(canvas)
    canvas.draw()
    canvas.draw()
    fig.set_layout_engine("none")
    return fig, ax, ctl


def time_motion(chain, q0, method, events, *, blit=True, view=True):
    """Per-event times (ms) of motion events dragging the target along a circle."""
    if view:
        fig, ax, ctl = wired(chain, q0, method, blit=blit)
        canvas = fig.canvas
    else:
        ctl = DragController2D(chain, q0, method=method)
    pts = path_on_circle(chain, events)
    # move the target onto the start of the circle first (not timed)
    ctl.press(ctl.end_point, tolerance=0.2)
    ctl.drag(pts[0])
    ctl.release()
    ctl.press(ctl.end_point, tolerance=0.2)
    times = []
    lag = []
    for p in pts:
        if view:
            x, y = ax.transData.transform(p)
            e = MouseEvent("motion_notify_event", canvas, x, y, buttons={MouseButton.LEFT})
            t0 = time.perf_counter()
            canvas.callbacks.process("motion_notify_event", e)
        else:
            t0 = time.perf_counter()
            ctl.drag(p)
        times.append((time.perf_counter() - t0) * 1e3)
        lag.append(float(np.linalg.norm(ctl.end_point - (p + ctl.grab.offset))))
    ctl.release()
    return times, lag


def time_ipympl(chain, q0, method, events):
    """Per-event times (ms) on ipympl's canvas, fed the front end's JSON, frames PNG-encoded (not sent)."""
    from course.widgets import Playground

    pg = Playground(chain, method=method, q0=q0, interactive=True)
    canvas = pg.canvas
    canvas.send = lambda content, buffers=None: None
    canvas._handle_message(canvas, {"type": "initialized"}, [])
    canvas._handle_message(canvas, {"type": "draw"}, [])
    H = pg.figure.bbox.height
    pts = path_on_circle(chain, events)
    pg.controller.set_target(pts[0])

    def msg(kind, p, buttons):
        x, y = pg.ax.transData.transform(p)
        # PRIVATE ipympl API: what the browser's messages reach
        canvas._handle_message(canvas, {"type": kind, "x": x, "y": H - y, "button": 0, "buttons": buttons,
                                        "modifiers": [], "guiEvent": None}, [])

    msg("button_press", pg.controller.end_point, 1)
    times = []
    for p in pts:
        t0 = time.perf_counter()
        msg("motion_notify", p, 1)
        times.append((time.perf_counter() - t0) * 1e3)
    msg("button_release", pts[-1], 0)
    pg.close()
    return times


def stats(times):
    return statistics.median(times), float(np.percentile(times, 90)), max(times)


def kernel_tables(events):
    print(f"kernel side: one motion event (solve from the previous pose + artist updates + blit), Agg canvas, "
          f"{events} events around a circle, default iterations per event (25; 5 sweeps for ccd/fabrik); ms. "
          f"'lag' = median distance end point -> mouse after each event, in units of the reach 2.3; "
          f"'fast' = the same circle in 16 events (each a jump of ~0.1 reach, the iteration cap is used)")
    print("| links | method | blit median | blit p90 | blit max | full-redraw median | solve-only median | lag "
          "| fast median | fast max | fast lag |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n in (3, 7, 20):
        chain, q0 = arm(n)
        for method in METHODS:
            times, lag = time_motion(chain, q0, method, events)
            b = stats(times)
            f = stats(time_motion(chain, q0, method, max(20, events // 5), blit=False)[0])
            s = stats(time_motion(chain, q0, method, events, view=False)[0])
            fast, fast_lag = time_motion(chain, q0, method, 16)
            print(f"| {n} | {method} | {b[0]:.2f} | {b[1]:.2f} | {b[2]:.2f} | {f[0]:.2f} | {s[0]:.2f} | "
                  f"{statistics.median(lag) / chain.reach:.1e} | {statistics.median(fast):.2f} | {max(fast):.2f} | "
                  f"{statistics.median(fast_lag) / chain.reach:.1e} |")
    print()
    print("ipympl canvas (what the kernel does per browser mousemove, including the PNG frame encoding), pinv")
    print("| links | median | p90 | max |")
    print("|---|---|---|---|")
    for n in (3, 7, 20):
        chain, q0 = arm(n)
        m = stats(time_ipympl(chain, q0, "pinv", events))
        print(f"| {n} | {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} |")
    print()


def browser_tables():
    rows = {}
    for blit in ("1", "0"):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "latency.json"
            env = dict(os.environ, COURSE_LATENCY_JSON=str(out), COURSE_PLAYGROUND_BLIT=blit)
            proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider",
                                   "tests/browser/test_playground_browser.py"], cwd=ROOT, env=env,
                                  capture_output=True, text=True)
            if not out.exists():
                tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-15:])
                print(f"browser test produced no measurement (blit={blit}):\n{tail}")
                return
            rows[blit] = json.loads(out.read_text())
    first = rows["1"]
    print(f"browser (JupyterLab 4 + headless Chromium, kernel and browser on this machine): mousemove -> next "
          f"canvas frame, 7-link Playground, pinv, {first['moves']} moves {first['gap_ms']} ms apart, ms")
    print("| redraw | drag | moves | frames drawn | frame median | frame worst | readout median | readout worst |")
    print("|---|---|---|---|---|---|---|---|")
    for blit, data in rows.items():
        for r in data["rows"]:
            print(f"| {'blit' if blit == '1' else 'full draw'} | {r['drag']} | {r['moves']} | {r['frames']} | "
                  f"{r['frame_median_ms']:.0f} | {r['frame_worst_ms']:.0f} | {r['label_median_ms']:.0f} | "
                  f"{r['label_worst_ms']:.0f} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", type=int, default=200, help="motion events per measurement")
    parser.add_argument("--no-browser", action="store_true", help="skip the JupyterLab + Chromium measurement")
    args = parser.parse_args(argv)
    kernel_tables(args.events)
    if not args.no_browser:
        browser_tables()


if __name__ == "__main__":
    main()
