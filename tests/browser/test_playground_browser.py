"""A real JupyterLab (and Notebook 7) and a real Chromium: drag the playgrounds' arms with the mouse.

The playgrounds draw on the geometry canvas (course.interactive.canvas: an anywidget). The page records,
with ``performance.now()`` in an init script, every pointer move over a canvas and every
frame the canvas draws (its ``course-frame`` event says which pointer event the frame
answers: its time stamp and position). For each mouse move, the latency is the time to the
first frame that shows that move or a later one. The same run measures a trivial ipympl
figure (a line following the mouse, mousemove -> next ``drawImage``) as the reference. The
table is printed and, when ``COURSE_LATENCY_JSON`` is set, written there as JSON (with a
markdown copy beside it); ``benchmarks/bench_interaction.py`` prints it too.

Asserted: the arm follows (readouts and pixels), 200 moves 2 ms apart are coalesced and
leave no backlog (the last frame shows the last position), the 3D view turns when empty
space is dragged and picking works in the new view, and the widget works in Notebook 7. The
lab is the course command's (course.lab.launch), which leaves widget messages out of the kernel
indicator: running the cells shows it busy, a drag does not.

Timing. Issue 14's targets are absolute (median <= 16 ms and worst <= 50 ms per drag; the
last of the 200 rapid moves shown within 100 ms). They hold or not depending on the load of
the machine (kernel, server, browser and pytest share two cores), so the project's rule
applies: speed is judged as a ratio in one run. By default the test asserts that the median over
every move of the six drags is below the ipympl reference's median measured in the same run
(every path with moves 100 ms apart; the reference in two passes), and that the rapid
moves' last frame comes within two of the burst's own frame intervals (the slowest of them,
measured under the same load): the frame in flight, then the last move's own. A queue of
200 moves would take one interval per queued move. The table says for every row whether the absolute
targets were met, beside a floor measured in the same run (a canvas whose kernel side only
echoes a dot: the message round trip and the drawing, nothing of ours); ``COURSE_STRICT_LATENCY=1`` asserts them (run it on an idle machine, e.g.
``COURSE_STRICT_LATENCY=1 python benchmarks/bench_interaction.py``).
"""

from __future__ import annotations

import json
import os
import re
import statistics
from pathlib import Path

import numpy as np
import pytest

from .conftest import WIDGET_BUSY

pytestmark = pytest.mark.browser

HERE = Path(__file__).resolve().parent
NOTEBOOK = "playground_fixture.ipynb"
REFERENCE = "ipympl_reference.ipynb"
MOVES = 12          # mouse moves per drag
OURS, REFERENCE_PATH = "geometry canvas", "ipympl (reference)"  # the table's "path" of our drags and of the reference
# The same spacing for every path: longer than a frame should take, so each move is measured on its own
# (no self-made queue), and longer than ipympl's 33 ms mousemove throttle, so none of its moves is dropped.
MOVE_GAP_MS = 100
REFERENCE_PASSES = 2  # the reference is one drag of ours' length per pass: two passes, for a steadier median
RAPID_MOVES, RAPID_GAP_MS = 200, 2.0
TIMEOUT_MS = 90_000
MEDIAN_MS, WORST_MS, BACKLOG_MS = 16.0, 50.0, 100.0  # the targets of issue 14
STRICT = os.environ.get("COURSE_STRICT_LATENCY") == "1"  # assert the absolute targets (see the module docstring)

INIT_SCRIPT = """
(() => {
  const rec = {moves: [], frames: [], images: [], statuses: []};
  window.__course = rec;
  // what the notebook's kernel indicator shows, each time it changes (the course command leaves widget messages out)
  let shown = null;
  new MutationObserver(() => {
    const el = document.querySelector('.jp-Notebook-ExecutionIndicator');
    const now = el ? el.getAttribute('data-status') : null;
    if (now !== shown) { shown = now; rec.statuses.push({t: performance.now(), status: now}); }
  }).observe(document, {subtree: true, childList: true, attributes: true, attributeFilter: ['data-status']});
  const widgetOf = (el) => {
    const all = Array.from(document.querySelectorAll('.course-canvas'));
    return all.indexOf(el.closest('.course-canvas'));
  };
  document.addEventListener('pointermove', (e) => {
    const el = e.target;
    if (!el || !el.closest) return;
    // over a playground only the moves with a button held are drags (the renderer sends no others); a hover
    // before the press would otherwise be "answered" by the press's frame and counted as a slow move
    if (el.closest('.course-canvas')) { if (e.buttons) rec.moves.push({t: e.timeStamp, w: widgetOf(el)}); }
    else if (el.closest('.jupyter-matplotlib')) rec.moves.push({t: e.timeStamp, w: -1});
  }, true);
  document.addEventListener('course-frame', (e) => {
    rec.frames.push(Object.assign({t: performance.now(), w: widgetOf(e.target)}, e.detail));
  }, true);
  const draw = CanvasRenderingContext2D.prototype.drawImage;
  CanvasRenderingContext2D.prototype.drawImage = function (...args) {
    try {
      if (this.canvas.closest && this.canvas.closest('.jupyter-matplotlib')) rec.images.push(performance.now());
    } catch (e) {}
    return draw.apply(this, args);
  };
})();
"""

# Pointer moves dispatched from the page, ``gap`` ms apart, yielding to the event loop between
# them (a MessageChannel, not setTimeout, whose nested calls are clamped to 4 ms). Resolves when done.
RAPID_JS = """
([canvas, path, gap]) => new Promise((resolve) => {
  const box = canvas.getBoundingClientRect();
  const channel = new MessageChannel();
  let k = 0, next = 0;
  channel.port1.onmessage = () => {
    if (k >= path.length) { resolve(k); return; }
    if (performance.now() >= next) {
      const [x, y] = path[k++];
      canvas.dispatchEvent(new PointerEvent('pointermove', {clientX: box.left + x, clientY: box.top + y,
        bubbles: true, pointerId: 1, pointerType: 'mouse', buttons: 1}));
      next = performance.now() + gap;  // no catching up after a late tick: always at least gap apart
    }
    channel.port2.postMessage(0);
  };
  channel.port2.postMessage(0);
})
"""

PIXELS_JS = """
([canvas, centers, r]) => {
  const ratio = canvas.width / canvas.clientWidth;
  const ctx = canvas.getContext('2d');
  return centers.map(([x, y]) => Array.from(
    ctx.getImageData(Math.round(x * ratio) - r, Math.round(y * ratio) - r, 2 * r + 1, 2 * r + 1).data));
}
"""

NUMBER = r"(-?\d+\.\d+)"
LINK_RE = re.compile(rf"link (\d+) at {NUMBER} \({NUMBER}, {NUMBER}\)")
TARGET_RE = re.compile(rf"target \({NUMBER}, {NUMBER}\) \| end \({NUMBER}, {NUMBER}\) \| error {NUMBER}")
DONE_RE = re.compile(rf"^target \({NUMBER}, {NUMBER}\) \| end \({NUMBER}, {NUMBER}\) \| error {NUMBER}")  # a target drag
DONE3D_RE = re.compile(rf"^target \({NUMBER}, {NUMBER}, {NUMBER}\) .* error {NUMBER}")
LINK3D_RE = re.compile(rf"link (\d+) at {NUMBER} \({NUMBER}, {NUMBER}, {NUMBER}\) \|.* error {NUMBER}")


# -- page helpers --------------------------------------------------------------------------------------
IDLE = ".jp-Notebook-ExecutionIndicator[data-status='idle']"  # the kernel indicator of Lab's and Notebook 7's toolbar


def _wait_for_idle_kernel(page, timeout_ms=TIMEOUT_MS):
    """Wait until the notebook's kernel is idle, accepting the "Select Kernel" dialog of a new session on the way."""
    for _ in range(int(timeout_ms / 200)):
        dialog = page.locator(".jp-Dialog .jp-mod-accept")
        if dialog.count():
            dialog.first.click()
        elif page.locator(IDLE).count():
            return
        page.wait_for_timeout(200)
    raise AssertionError(f"the kernel of {page.url} was not idle within {timeout_ms / 1000:.0f} s")


def _run_all(page, url, markers):
    """Open the notebook, Run All, and wait until every marker is printed and the kernel is idle again."""
    page.goto(url)
    page.locator(".jp-Notebook").first.wait_for(timeout=TIMEOUT_MS)
    _wait_for_idle_kernel(page)  # the kernel must exist and be idle before Run All, else the click does nothing
    last = page.locator(".jp-OutputArea-output", has_text=markers[-1]).first
    for attempt in range(3):
        try:
            _wait_for_idle_kernel(page)
            page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(r"^Run$")).first.click()
            page.locator('.lm-Menu-item[data-command="runmenu:run-all"]').click()
            last.wait_for(timeout=TIMEOUT_MS)
            break
        except Exception:
            if attempt == 2:
                raise
            page.keyboard.press("Escape")
    _wait_for_idle_kernel(page)
    page.wait_for_timeout(500)


def _printed(page, marker, previous=None, timeout_s=60.0):
    """The JSON a cell printed after ``marker`` (a different one than ``previous``)."""
    out = page.locator(".jp-OutputArea-output", has_text=marker).first
    out.wait_for(timeout=TIMEOUT_MS)
    for _ in range(int(timeout_s * 10)):
        text = out.inner_text()
        if marker in text and text != previous:
            return json.loads(text.split(marker, 1)[1].strip()), text
        page.wait_for_timeout(100)
    raise AssertionError(f"no new output after {marker}")


def _wait_for_text(locator, pattern, page, timeout_s=30.0):
    text = ""
    for _ in range(int(timeout_s * 10)):
        text = locator.inner_text()
        m = pattern.search(text)
        if m:
            return m, text
        page.wait_for_timeout(100)
    raise AssertionError(f"readout never matched {pattern.pattern!r}; last text: {text!r}")


def _settled(locator, page, pattern, *, quiet_ms=500, timeout_s=30.0):
    """Wait until the readout matches and stops changing (the release's settle solve has arrived)."""
    _, last = _wait_for_text(locator, pattern, page, timeout_s)
    stable = waited = 0
    while stable < quiet_ms and waited < timeout_s * 1000:
        page.wait_for_timeout(100)
        waited += 100
        text = locator.inner_text()
        stable, last = (stable + 100, last) if text == last else (0, text)
    return pattern.search(last), last


def _pixel(affine, xy):
    A = np.asarray(affine)
    return A[:, :2] @ np.asarray(xy, dtype=float) + A[:, 2]


def _changed(before, after):
    """Mean absolute RGB change of a square of pixels (0..255)."""
    a = np.asarray(before, dtype=float).reshape(-1, 4)[:, :3]
    b = np.asarray(after, dtype=float).reshape(-1, 4)[:, :3]
    return float(np.abs(a - b).mean())


def _reset_records(page):
    page.evaluate("window.__course.moves.length = 0; window.__course.frames.length = 0; "
                  "window.__course.images.length = 0; window.__course.statuses.length = 0")


def _records(page):
    return page.evaluate("({moves: window.__course.moves.slice(), frames: window.__course.frames.slice(), "
                         "images: window.__course.images.slice(), statuses: window.__course.statuses.slice()})")


def _busy_shown(records):
    return [s for s in records["statuses"] if s["status"] == "busy"]


def _drag(page, canvas, start_px, end_px, *, moves=MOVES, gap_ms=MOVE_GAP_MS):
    """Press at start, ``moves`` moves spaced ``gap_ms`` to end, release: real mouse events."""
    canvas.scroll_into_view_if_needed()
    box = canvas.bounding_box()
    page.mouse.move(box["x"] + start_px[0], box["y"] + start_px[1])
    page.wait_for_timeout(100)
    page.mouse.down()
    page.wait_for_timeout(150)
    box = canvas.bounding_box()  # the press makes the cell active: JupyterLab may scroll it a little
    x0, y0 = box["x"] + start_px[0], box["y"] + start_px[1]
    x1, y1 = box["x"] + end_px[0], box["y"] + end_px[1]
    for k in range(1, moves + 1):
        page.mouse.move(x0 + (x1 - x0) * k / moves, y0 + (y1 - y0) * k / moves)
        page.wait_for_timeout(gap_ms)
    page.wait_for_timeout(300)
    page.mouse.up()


def _frame_latencies(records, widget):
    """For each pointer move over ``widget``, ms to the first drawn frame that answers it or a later event."""
    moves = [m["t"] for m in records["moves"] if m["w"] == widget]
    frames = [f for f in records["frames"] if f["w"] == widget and f["drawn"] and f["eventTime"] is not None]
    out = []
    for t in moves:
        later = [f["t"] - t for f in frames if f["eventTime"] >= t - 1e-6 and f["t"] >= t]
        if later:
            out.append(min(later))
    sizes = [f["bytes"] for f in frames]
    return out, sizes, len(frames)


def _row(path, drag, moves, lat, sizes, frames):
    return {"path": path, "drag": drag, "moves": moves, "frames": frames, "latencies_ms": list(lat),
            "median_ms": statistics.median(lat) if lat else float("nan"),
            "worst_ms": max(lat) if lat else float("nan"),
            "bytes_median": statistics.median(sizes) if sizes else 0, "bytes_max": max(sizes) if sizes else 0}


def _table(rows, rapid):
    indicator = "widget messages shown in the kernel indicator (--widget-busy)" if WIDGET_BUSY else \
        "widget messages left out of the kernel indicator (the course command's default)"
    lines = ["", f"browser: mousemove -> next frame showing it (JupyterLab + headless Chromium, kernel, server and "
                 f"browser on this machine), {MOVES} moves {MOVE_GAP_MS} ms apart per drag; {indicator}",
             "| path | drag | moves | frames | median ms | worst ms | bytes/frame median | bytes/frame max | "
             f"median <= {MEDIAN_MS:g}, worst <= {WORST_MS:g} |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['path']} | {r['drag']} | {r['moves']} | {r['frames']} | {r['median_ms']:.1f} | "
              f"{r['worst_ms']:.1f} | {r['bytes_median']:.0f} | {r['bytes_max']:.0f} | "
              f"{'met' if _meets_targets(r) else 'not met'} |" for r in rows]
    ours, reference = _of_path(rows, OURS), _of_path(rows, REFERENCE_PATH)
    if ours and reference:
        pooled, ref = _pooled_median(ours), reference[0]["median_ms"]
        lines += ["", f"geometry canvas, all {len(ours)} drags together: median {pooled:.1f} ms; ipympl reference "
                      f"{ref:.1f} ms: {ref / pooled:.2f}x faster"]
    if rapid:
        lines += ["", f"{RAPID_MOVES} moves {RAPID_GAP_MS:g} ms apart (7 links, target): moves made "
                      f"{rapid['moves']}, sent to the kernel {rapid['sent']}, frames {rapid['frames']}; "
                      f"median spacing {rapid['spacing_ms']:.1f} ms; last frame {rapid['last_frame_ms']:.1f} ms "
                      f"after the last move, at ({rapid['last_xy'][0]:.1f}, {rapid['last_xy'][1]:.1f}) for a "
                      f"last move at ({rapid['want_xy'][0]:.1f}, {rapid['want_xy'][1]:.1f}); within {BACKLOG_MS:g} ms: "
                      f"{'met' if rapid['last_frame_ms'] <= BACKLOG_MS else 'not met'}"]
    return "\n".join(lines)


# -- the tests ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def measurements():
    return {"rows": [], "rapid": None}


@pytest.fixture(scope="module")
def course_page(lab, browser_context, request, artifacts_dir):
    """One page for the 2D and 3D tests: the fixture notebook is run once (a screenshot is kept on failure)."""
    pg = browser_context.new_page()
    pg.add_init_script(INIT_SCRIPT)
    _run_all(pg, lab.notebook_url(NOTEBOOK), ["PIXELS7", "PIXELS20", "PIXELS3D", "PICKPIXELS"])
    assert _busy_shown(_records(pg)), "running the cells never showed the kernel busy"
    failed = request.session.testsfailed
    yield pg
    if request.session.testsfailed > failed:
        pg.screenshot(path=str(artifacts_dir / "playground_fixture.png"), full_page=True)
    pg.close()


def _rerun_cell(page, marker, printed):
    """Run the cell printing ``marker`` again (in place) and return what it prints now."""
    cell = page.locator(".jp-CodeCell", has=page.locator(".jp-InputArea", has_text=marker)).first
    cell.locator(".jp-InputArea-editor").click()
    page.keyboard.press("Control+Enter")  # run in place: no new cell
    return _printed(page, marker, previous=printed)


def _canvas(page, i):
    widget = page.locator(".course-canvas").nth(i)
    return widget, widget.locator("canvas").first, widget.locator(".course-readout").first


def test_2d_playgrounds_follow_the_mouse_within_a_frame(course_page, measurements):
    page = course_page
    for index, marker, name in ((0, "PIXELS7", "2D, 7 links"), (1, "PIXELS20", "2D, 20 links")):
        info, _ = _printed(page, marker)
        widget, canvas, readout = _canvas(page, index)
        canvas.wait_for(timeout=TIMEOUT_MS)
        affine = info["affine"]

        def pixels(centers, canvas=canvas):
            return page.evaluate(PIXELS_JS, [canvas.element_handle(), [list(map(float, c)) for c in centers], 3])

        # the middle of the third link, pulled toward the base
        start = np.round(info["links"][2])
        end = start + 0.35 * (_pixel(affine, [0.0, 0.0]) - start) + np.array([-25.0, 0.0])
        before = pixels([start, end])
        _reset_records(page)
        _drag(page, canvas, start, end)
        m, text = _settled(readout, page, LINK_RE)
        records = _records(page)
        assert m.group(1) == "3", text
        assert abs(float(m.group(2)) - 0.5) < 0.1, text  # the press was within a pixel or two of the middle
        pulled = np.array([float(m.group(3)), float(m.group(4))])
        assert np.linalg.norm(_pixel(affine, pulled) - end) < 2.0, (text, _pixel(affine, pulled), end)
        after = pixels([start, end])
        assert _changed(before[0], after[0]) > 15, "the arm did not leave where the link was"
        assert _changed(before[1], after[1]) > 15, "the arm was not drawn where the link was pulled"
        # the course command leaves widget messages out of the kernel indicator (course.lab.launch): no busy per move
        if not WIDGET_BUSY:
            assert not _busy_shown(records), f"the kernel indicator showed busy during a drag: {records['statuses']}"
        else:
            assert _busy_shown(records), "--widget-busy: the kernel indicator should show the drag's messages"
        measurements["rows"].append(_row(OURS, f"{name}: link 3", MOVES, *_frame_latencies(records, index)))

        # the target, from the end point
        m, text = _wait_for_text(readout, TARGET_RE, page)
        start = np.round(_pixel(affine, [float(m.group(3)), float(m.group(4))]))
        end = start + 0.3 * (_pixel(affine, [0.0, 0.0]) - start) + np.array([0.0, 25.0])
        _reset_records(page)
        _drag(page, canvas, start, end)
        m, text = _settled(readout, page, DONE_RE)
        records = _records(page)
        target = np.array([float(m.group(1)), float(m.group(2))])
        np.testing.assert_allclose(_pixel(affine, target), end, atol=2.0, err_msg=text)  # under the mouse
        np.testing.assert_allclose([float(m.group(3)), float(m.group(4))], target, atol=1e-3, err_msg=text)
        measurements["rows"].append(_row(OURS, f"{name}: target", MOVES,
                                         *_frame_latencies(records, index)))

    # 200 rapid moves: coalesced, no backlog. They are dispatched in the page, 2 ms apart (a real
    # mouse through Playwright cannot be that fast on a loaded machine); the press and the
    # release are real. The renderer handles them exactly as real moves (it reads clientX/Y).
    info, _ = _printed(page, "PIXELS7")
    widget, canvas, readout = _canvas(page, 0)
    m, _ = _wait_for_text(readout, TARGET_RE, page)
    start = np.round(_pixel(info["affine"], [float(m.group(3)), float(m.group(4))]))
    canvas.scroll_into_view_if_needed()
    box = canvas.bounding_box()
    page.mouse.move(box["x"] + start[0], box["y"] + start[1])
    page.mouse.down()
    page.wait_for_timeout(300)
    _reset_records(page)
    k = np.arange(1, RAPID_MOVES + 1)
    angle = 2 * np.pi * k / RAPID_MOVES
    path = start + np.c_[40.0 * np.sin(angle), 40.0 * (1 - np.cos(angle)) + 0.3 * k]
    page.evaluate(RAPID_JS, [canvas.element_handle(), path.tolist(), RAPID_GAP_MS])
    last = path[-1]
    page.wait_for_timeout(int(BACKLOG_MS) + 400)
    records = _records(page)
    page.mouse.move(box["x"] + last[0], box["y"] + last[1])
    page.mouse.up()
    moves = [mv["t"] for mv in records["moves"] if mv["w"] == 0]
    frames = [f for f in records["frames"] if f["w"] == 0 and f["drawn"] and f["eventTime"] is not None]
    assert len(moves) >= RAPID_MOVES * 0.95, f"only {len(moves)} of {RAPID_MOVES} moves reached the page"
    final = frames[-1]
    measurements["rapid"] = {"moves": len(moves), "sent": len({f["ack"] for f in frames}), "frames": len(frames),
                             "spacing_ms": statistics.median(np.diff(moves)), "last_frame_ms": final["t"] - moves[-1],
                             "last_xy": [final["x"], final["y"]], "want_xy": last.tolist()}
    _write(measurements)
    assert final["eventTime"] >= moves[-1] - 1e-6, "the last frame does not answer the last move"
    np.testing.assert_allclose([final["x"], final["y"]], last, atol=0.5)
    assert len(frames) < len(moves), "no move was coalesced: every move got its own frame"
    if STRICT:
        assert final["t"] - moves[-1] <= BACKLOG_MS, measurements["rapid"]
    else:  # no backlog (see the module docstring): within two of the burst's own frame intervals
        gaps = np.diff([f["t"] for f in frames])
        bound = max(BACKLOG_MS, 2 * float(gaps.max()))
        assert final["t"] - moves[-1] <= bound, (measurements["rapid"], f"bound {bound:.1f} ms", gaps.tolist())


def test_3d_playground_drag_turn_the_view_and_pick_again(course_page, measurements):
    page = course_page
    info, printed = _printed(page, "PIXELS3D")
    widget, canvas, readout = _canvas(page, 2)
    canvas.wait_for(timeout=TIMEOUT_MS)
    w, h = info["size"]

    def snapshot():
        return np.asarray(page.evaluate(PIXELS_JS, [canvas.element_handle(), [[w / 2, h / 2]],
                                                    int(min(w, h) / 2 - 2)])[0])

    # the target, from the end point, parallel to the screen
    start = np.round(info["end"])
    before = snapshot()
    _reset_records(page)
    _drag(page, canvas, start, start + np.array([-20.0, 16.0]))
    m, text = _settled(readout, page, DONE3D_RE)
    records = _records(page)
    assert float(m.group(4)) < 1e-3, text
    assert _changed(before, snapshot()) > 0.2, "the canvas did not change where the arm moved"
    measurements["rows"].append(_row(OURS, "3D, 4 joints: target", MOVES,
                                     *_frame_latencies(records, 2)))

    # the middle of link 3 (three joints before it: any nearby point is reachable), where it is now
    info, printed = _rerun_cell(page, "PIXELS3D", printed)
    start = np.round(info["links"][2])
    _reset_records(page)
    _drag(page, canvas, start, start + np.array([-18.0, -14.0]))
    m, text = _settled(readout, page, LINK3D_RE)
    records = _records(page)
    assert m.group(1) == "3" and float(m.group(6)) < 1e-3, text
    measurements["rows"].append(_row(OURS, "3D, 4 joints: link 3", MOVES, *_frame_latencies(records, 2)))

    # turn the view: a drag on empty space, done in the kernel (OrbitView), not a pick
    moved = snapshot()
    _drag(page, canvas, np.round(info["empty"]), np.round(info["empty"]) + np.array([90.0, 0.0]), moves=6)
    page.wait_for_timeout(500)
    assert _changed(moved, snapshot()) > 1.0, "the view did not turn"
    assert readout.inner_text() == text  # nothing was grabbed

    # ask the kernel where the links are now, then pick link 4 under the mouse in the new view
    info2, _ = _rerun_cell(page, "PIXELS3D", printed)
    assert np.linalg.norm(np.subtract(info2["links"][3], info["links"][3])) > 3  # the view changed
    start = np.round(info2["links"][3])
    _drag(page, canvas, start, start + np.array([10.0, 8.0]), moves=5)
    m, text = _settled(readout, page, LINK3D_RE)
    assert m.group(1) == "4" and float(m.group(6)) < 1e-3, text


def test_picking_playground_click_gl_select_and_turn(course_page):
    """Issue 12's selection widget: a click picks link 3, GL_SELECT shows its records, a drag turns the view."""
    page = course_page
    (point,), _ = _printed(page, "PICKPIXELS")
    widget, canvas, readout = _canvas(page, 3)
    canvas.scroll_into_view_if_needed()
    box = canvas.bounding_box()
    page.mouse.click(box["x"] + point[0], box["y"] + point[1])
    m, text = _wait_for_text(readout, re.compile(r"hit chain > 0 > 1 > 2 \(capsule 0\)"), page)
    assert re.search(r"boxes: \d+ tested", text), text
    panel = page.locator(".course-pick-text").first
    assert "<- hit" in panel.inner_text()
    page.locator("button", has_text="GL_SELECT emulation").first.click()
    _wait_for_text(panel, re.compile(r"names \('chain', 0, 1, 2\)\s+zmin \d+"), page)
    _wait_for_text(readout, re.compile(r"GL_SELECT: \d+ records"), page)
    w, h = canvas.bounding_box()["width"], canvas.bounding_box()["height"]
    before = page.evaluate(PIXELS_JS, [canvas.element_handle(), [[w / 2, h / 2]], int(min(w, h) / 2 - 2)])[0]
    text = readout.inner_text()
    _drag(page, canvas, np.array([8.0, 8.0]), np.array([98.0, 8.0]), moves=6)
    page.wait_for_timeout(500)
    after = page.evaluate(PIXELS_JS, [canvas.element_handle(), [[w / 2, h / 2]], int(min(w, h) / 2 - 2)])[0]
    assert _changed(before, after) > 0.5, "the view did not turn"
    assert readout.inner_text() == text  # a drag is not a click


def test_reference_ipympl_figure_in_the_same_run(lab, page, measurements):
    """A trivial ipympl figure (a line follows the mouse): the old path's floor, measured for the table."""
    page.add_init_script(INIT_SCRIPT)
    _run_all(page, lab.notebook_url(REFERENCE), ["REFERENCE", "ECHO"])
    figure = page.locator(".jupyter-matplotlib").first
    figure.wait_for(timeout=TIMEOUT_MS)
    top = figure.locator("canvas").nth(1)
    page.wait_for_function("c => c.width > 0", arg=figure.locator("canvas").nth(0).element_handle(),
                           timeout=TIMEOUT_MS)
    page.wait_for_timeout(800)
    box = top.bounding_box()
    _reset_records(page)
    for k in range(REFERENCE_PASSES * MOVES):
        page.mouse.move(box["x"] + box["width"] * (0.3 + 0.4 * (k % MOVES) / MOVES), box["y"] + box["height"] / 2)
        page.wait_for_timeout(MOVE_GAP_MS)
    page.wait_for_timeout(400)
    records = _records(page)
    moves = [m["t"] for m in records["moves"] if m["w"] == -1]
    lat = [min(t_img - t for t_img in records["images"] if t_img > t) for t in moves
           if any(t_img > t for t_img in records["images"])]
    assert len(moves) == REFERENCE_PASSES * MOVES and lat, f"{len(lat)} frames followed {len(moves)} moves"
    measurements["rows"].append(_row(REFERENCE_PATH, "trivial figure: a line", len(moves), lat, [],
                                     len(records["images"])))

    # the floor of the geometry canvas: the kernel only echoes a dot (no pick, solve or projection)
    widget, canvas, _ = _canvas(page, 0)
    canvas.wait_for(timeout=TIMEOUT_MS)
    _reset_records(page)
    _drag(page, canvas, np.array([60.0, 150.0]), np.array([240.0, 150.0]))
    page.wait_for_timeout(300)
    records = _records(page)
    lat, sizes, frames = _frame_latencies(records, 0)
    assert len(lat) >= MOVES - 1, f"{len(lat)} echoed frames for {MOVES} moves"
    measurements["rows"].append(_row("geometry canvas, echo only (floor)", "a dot at the pointer", MOVES, lat, sizes,
                                     frames))
    _write(measurements)


def test_latency_targets(measurements, capsys):
    """Issue 14's targets, on the rows measured above (printed whatever the outcome)."""
    rows = measurements["rows"]
    with capsys.disabled():
        print(_table(rows, measurements["rapid"]))
    _write(measurements)
    ours = _of_path(rows, OURS)  # the floor row is not a playground
    if not ours:
        pytest.skip("no drag was measured: run this test with the drag tests above it")
    assert len(ours) == 6, f"expected six measured drags (2D 7 and 20 links, 3D; target and link), got {len(ours)}"
    slow = [r for r in ours if not _meets_targets(r)]
    if STRICT:
        assert not slow, f"over the targets (median <= {MEDIAN_MS} ms, worst <= {WORST_MS} ms): {slow}"
    reference = _of_path(rows, REFERENCE_PATH)
    if not reference:
        pytest.skip("the ipympl reference was not measured in this run: no ratio to judge")
    ref, pooled = reference[0]["median_ms"], _pooled_median(ours)
    assert pooled < ref, (f"the geometry canvas (median {pooled:.1f} ms over the {sum(r['moves'] for r in ours)} "
                          f"moves of its six drags) is not faster than the ipympl reference ({ref:.1f} ms median) "
                          f"in the same run: {[(r['drag'], r['median_ms']) for r in ours]}")


def _of_path(rows, path):
    return [r for r in rows if r["path"] == path]


def _pooled_median(rows):
    """The median latency over every move of ``rows`` (all drags of a path together)."""
    return statistics.median([t for r in rows for t in r["latencies_ms"]])


def _meets_targets(row):
    return row["median_ms"] <= MEDIAN_MS and row["worst_ms"] <= WORST_MS


def _write(measurements):
    path = os.environ.get("COURSE_LATENCY_JSON")
    if path:
        ours = _of_path(measurements["rows"], OURS)
        data = {"moves": MOVES, "gap_ms": MOVE_GAP_MS, **measurements,
                "pooled_ms": _pooled_median(ours) if ours else None}  # the table's "all drags together" line
        Path(path).write_text(json.dumps(data, indent=1))
        Path(path).with_suffix(".md").write_text(_table(measurements["rows"], measurements["rapid"]) + "\n")


def test_the_widget_works_in_notebook7(lab, page):
    """Notebook 7 (the classic-looking front end) loads anywidget's module and our canvas works there."""
    nb = json.loads((HERE / NOTEBOOK).read_text())
    others = ("pg20", "pg3", "robot", "picker")
    nb["cells"] = [c for c in nb["cells"] if not any(name in "".join(c["source"]) for name in others)]  # pg7 only
    (lab.root / "notebook7.ipynb").write_text(json.dumps(nb))
    _run_all(page, f"{lab.url}/notebooks/notebook7.ipynb?token={lab.token}", ["PIXELS7"])
    info, _ = _printed(page, "PIXELS7")
    widget, canvas, readout = _canvas(page, 0)
    canvas.wait_for(timeout=TIMEOUT_MS)
    assert page.locator(".jp-NotebookPanel").count() >= 1 and "/notebooks/" in page.url
    start = np.round(info["end"])
    end = start + np.array([-30.0, 40.0])
    _drag(page, canvas, start, end, moves=5)
    m, text = _settled(readout, page, DONE_RE)
    np.testing.assert_allclose(_pixel(info["affine"], [float(m.group(1)), float(m.group(2))]), end, atol=2.0,
                               err_msg=text)
