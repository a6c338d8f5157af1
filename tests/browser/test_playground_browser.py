"""A real JupyterLab and a real Chromium: run the Playground notebook, drag a link and the target with the mouse.

Asserts that the readout reports the new positions and that the canvas pixels changed where
the arm moved; measures mousemove -> next canvas frame (and -> readout change) with
``performance.now()`` in the page, prints a table and writes it as JSON to
``COURSE_LATENCY_JSON`` when that is set (``benchmarks/bench_interaction.py`` prints it).
"""

from __future__ import annotations

import json
import os
import re
import statistics

import numpy as np
import pytest

pytestmark = pytest.mark.browser

NOTEBOOK = "playground_fixture.ipynb"
MOVES = 12          # mouse moves per drag (>= 10)
# > ipympl's 33 ms mousemove throttle, so no move is dropped; and longer than a frame takes,
# so "the next frame after a move" is the frame of that move, not a late one of the move before
MOVE_GAP_MS = int(os.environ.get("COURSE_LATENCY_GAP_MS", "150"))
TIMEOUT_MS = 90_000

# Timestamps in the page: mouse moves over a figure, image frames drawn on a figure's
# canvas (ipympl draws each PNG it receives with drawImage), and readout text changes.
INIT_SCRIPT = """
(() => {
  const rec = {moves: [], frames: [], labels: []};
  window.__course = rec;
  const inFigure = (el) => !!(el && el.closest && el.closest('.jupyter-matplotlib'));
  document.addEventListener('mousemove', (e) => { if (inFigure(e.target)) rec.moves.push(performance.now()); }, true);
  const draw = CanvasRenderingContext2D.prototype.drawImage;
  CanvasRenderingContext2D.prototype.drawImage = function (...args) {
    try { if (inFigure(this.canvas)) rec.frames.push(performance.now()); } catch (e) {}
    return draw.apply(this, args);
  };
  const watch = () => new MutationObserver((records) => {
    for (const r of records) {
      const el = r.target.nodeType === 1 ? r.target : r.target.parentElement;
      if (el && el.closest && el.closest('.course-readout')) { rec.labels.push(performance.now()); break; }
    }
  }).observe(document, {subtree: true, childList: true, characterData: true});
  watch();
})();
"""

# Pixels of the image canvas (nth(0); the top canvas only takes the mouse) in small squares.
REGIONS_JS = """
([canvas, centers, r]) => {
  const ratio = canvas.width / canvas.clientWidth;
  const ctx = canvas.getContext('2d');
  return centers.map(([x, y]) => {
    const d = ctx.getImageData(Math.round(x * ratio) - r, Math.round(y * ratio) - r, 2 * r + 1, 2 * r + 1).data;
    return Array.from(d);
  });
}
"""

NUMBER = r"(-?\d+\.\d+)"
LINK_RE = re.compile(rf"link (\d+) at {NUMBER} \({NUMBER}, {NUMBER}\)")
TARGET_RE = re.compile(rf"target \({NUMBER}, {NUMBER}\) \| end \({NUMBER}, {NUMBER}\) \| error {NUMBER}")


def _world(affine, px):
    """CSS pixel (from the canvas' top-left) -> world, inverting the 2 x 3 affine from pixel_info()."""
    A = np.asarray(affine)
    return np.linalg.solve(A[:, :2], np.asarray(px, dtype=float) - A[:, 2])


def _pixel(affine, xy):
    A = np.asarray(affine)
    return A[:, :2] @ np.asarray(xy, dtype=float) + A[:, 2]


def _wait_for_text(locator, pattern, timeout_s=30.0, page=None):
    """Poll the locator's text until ``pattern`` matches; return the match."""
    deadline = timeout_s * 1000
    waited = 0
    text = ""
    while waited <= deadline:
        text = locator.inner_text()
        m = pattern.search(text)
        if m:
            return m, text
        page.wait_for_timeout(100)
        waited += 100
    raise AssertionError(f"readout never matched {pattern.pattern!r}; last text: {text!r}")


def _settled(locator, page, pattern, *, quiet_ms=600, timeout_s=30.0):
    """Wait until the readout matches and stops changing (the release's settle solve has arrived)."""
    m, last = _wait_for_text(locator, pattern, timeout_s, page)
    stable = 0
    waited = 0
    while stable < quiet_ms and waited < timeout_s * 1000:
        page.wait_for_timeout(100)
        waited += 100
        text = locator.inner_text()
        if text == last:
            stable += 100
        else:
            last, stable = text, 0
    return pattern.search(last), last


def _drag(page, canvas, start_px, end_px):
    """Press at start, MOVES moves spaced MOVE_GAP_MS to end, release: real mouse events.

    Positions are relative to the canvas, whose box is read again after the press: the press
    makes the cell active and JupyterLab may scroll it a few pixels.
    """
    box = canvas.bounding_box()
    page.mouse.move(box["x"] + start_px[0], box["y"] + start_px[1])
    page.wait_for_timeout(150)
    page.mouse.down()
    page.wait_for_timeout(150)
    box = canvas.bounding_box()
    x0, y0 = box["x"] + start_px[0], box["y"] + start_px[1]
    x1, y1 = box["x"] + end_px[0], box["y"] + end_px[1]
    t_moves = []
    for k in range(1, MOVES + 1):
        page.mouse.move(x0 + (x1 - x0) * k / MOVES, y0 + (y1 - y0) * k / MOVES)
        t_moves.append(page.evaluate("performance.now()"))
        page.wait_for_timeout(MOVE_GAP_MS)
    page.wait_for_timeout(400)
    page.mouse.up()
    return t_moves


def _page_moves(page, fallback):
    """The drag's mousemove times as the page's listener saw them (the last MOVES), else the driver's."""
    seen = page.evaluate("window.__course.moves.slice()")
    return seen[-MOVES:] if len(seen) >= MOVES else fallback


def _latencies(moves, events):
    """For each mouse move, the time to the first later event (frame drawn / label changed), ms."""
    out = []
    events = sorted(events)
    for t in moves:
        later = [e - t for e in events if e > t]
        if later:
            out.append(later[0])
    return out


def _settle_pixels(page, read, before, *, threshold=15, timeout_s=10.0):
    """Read the regions until every one changed by more than ``threshold`` (frames may trail the readout)."""
    after = read()
    for _ in range(int(timeout_s * 10)):
        if all(_changed(b, a) > threshold for b, a in zip(before, after, strict=True)):
            break
        page.wait_for_timeout(100)
        after = read()
    return after


def _changed(before, after):
    """Mean absolute RGB change of a square of pixels (0..255)."""
    a = np.asarray(before, dtype=float).reshape(-1, 4)[:, :3]
    b = np.asarray(after, dtype=float).reshape(-1, 4)[:, :3]
    return float(np.abs(a - b).mean())


def test_drag_link_and_target_in_jupyterlab(lab, page, capsys):
    page.add_init_script(INIT_SCRIPT)
    page.goto(lab.notebook_url(NOTEBOOK))
    # the kernel must exist and be idle before Run All, else the click does nothing
    page.locator(".jp-StatusBar-TextItem", has_text=re.compile(r"\| Idle")).first.wait_for(timeout=TIMEOUT_MS)
    page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(r"^Run$")).first.click()
    page.locator('.lm-Menu-item[data-command="runmenu:run-all"]').click()

    figure = page.locator(".jupyter-matplotlib").first
    figure.wait_for(timeout=TIMEOUT_MS)
    readout = page.locator(".course-readout").first
    readout.wait_for(timeout=TIMEOUT_MS)
    out = page.locator(".jp-OutputArea-output", has_text="PIXELS").first
    out.wait_for(timeout=TIMEOUT_MS)
    info = json.loads(out.inner_text().split("PIXELS", 1)[1].strip())
    affine = info["affine"]
    image = figure.locator("canvas").nth(0)
    top = figure.locator("canvas").nth(1)
    page.wait_for_function("c => c.width > 0", arg=image.element_handle(), timeout=TIMEOUT_MS)
    page.wait_for_timeout(500)  # the first full frame
    box = top.bounding_box()
    assert box is not None and box["width"] > 100
    assert abs(box["width"] - info["size"][0]) < 2 and abs(box["height"] - info["size"][1]) < 2, (box, info["size"])

    def regions(centers):
        return page.evaluate(REGIONS_JS, [image.element_handle(), [list(map(float, c)) for c in centers], 4])

    # --- drag 1: pull the middle of link 3 -------------------------------------------------------------------
    start = np.round(info["links"][2])
    base = _pixel(affine, [0.0, 0.0])
    end = start + 0.4 * (base - start) + np.array([-30.0, 0.0])  # within reach of that point
    before = regions([start, end])
    page.evaluate("window.__course.frames.length = 0; window.__course.moves.length = 0; "
                  "window.__course.labels.length = 0")
    t_link = _drag(page, top, start, end)
    m, text = _settled(readout, page, LINK_RE)
    t_link = _page_moves(page, t_link)
    frames_link = page.evaluate("window.__course.frames.slice()")
    labels_link = page.evaluate("window.__course.labels.slice()")
    assert m.group(1) == "3", text
    assert abs(float(m.group(2)) - 0.5) < 0.1, text  # the press was within a pixel or two of the middle
    pulled = np.array([float(m.group(3)), float(m.group(4))])
    # the pulled point is under the mouse: within the press's distance to the link plus pixel rounding
    assert np.linalg.norm(_pixel(affine, pulled) - end) < 3.0, (text, _pixel(affine, pulled), end)
    after = _settle_pixels(page, lambda: regions([start, end]), before)
    assert _changed(before[0], after[0]) > 15, "the arm did not leave where the link was"
    assert _changed(before[1], after[1]) > 15, "the arm was not drawn where the link was pulled"

    # --- drag 2: the target, from the end point ----------------------------------------------------------------
    m, text = _wait_for_text(readout, TARGET_RE, page=page)
    end_world = np.array([float(m.group(3)), float(m.group(4))])
    start = np.round(_pixel(affine, end_world))
    toward_base = _pixel(affine, [0.0, 0.0]) - start
    end = start + 0.3 * toward_base + np.array([0.0, 25.0])
    before = regions([start, end])
    page.evaluate("window.__course.frames.length = 0; window.__course.moves.length = 0; "
                  "window.__course.labels.length = 0")
    t_target = _drag(page, top, start, end)
    m, text = _settled(readout, page, TARGET_RE)
    t_target = _page_moves(page, t_target)
    frames_target = page.evaluate("window.__course.frames.slice()")
    labels_target = page.evaluate("window.__course.labels.slice()")
    target = np.array([float(m.group(1)), float(m.group(2))])
    arm_end = np.array([float(m.group(3)), float(m.group(4))])
    assert np.linalg.norm(_pixel(affine, target) - end) < 3.0, (text, _pixel(affine, target), end)  # under the mouse
    np.testing.assert_allclose(arm_end, target, atol=1e-3, err_msg=text)  # and the arm got there
    after = _settle_pixels(page, lambda: regions([start, end]), before)
    assert _changed(before[0], after[0]) > 15, "the end of the arm did not move away"
    assert _changed(before[1], after[1]) > 15, "the end of the arm was not drawn at the new place"

    # --- latency table --------------------------------------------------------------------------------------------
    rows = []
    for name, moves, frames, labels in (("link 3", t_link, frames_link, labels_link),
                                        ("target", t_target, frames_target, labels_target)):
        lf = _latencies(moves, frames)
        ll = _latencies(moves, labels)
        assert len(lf) >= MOVES - 1, f"{name}: only {len(lf)} frames followed {len(moves)} moves"
        rows.append({"drag": name, "moves": len(moves), "frames": len(frames),
                     "frame_median_ms": statistics.median(lf), "frame_worst_ms": max(lf),
                     "label_median_ms": statistics.median(ll) if ll else float("nan"),
                     "label_worst_ms": max(ll) if ll else float("nan")})
    table = ["", "browser: mousemove -> next canvas frame / readout change, 7-link Playground (pinv), "
             f"{MOVES} moves {MOVE_GAP_MS} ms apart",
             "| drag | moves | frames | frame median ms | frame worst ms | label median ms | label worst ms |",
             "|---|---|---|---|---|---|---|"]
    table += [f"| {r['drag']} | {r['moves']} | {r['frames']} | {r['frame_median_ms']:.0f} | {r['frame_worst_ms']:.0f} | "
              f"{r['label_median_ms']:.0f} | {r['label_worst_ms']:.0f} |" for r in rows]
    with capsys.disabled():
        print("\n".join(table))
    path = os.environ.get("COURSE_LATENCY_JSON")
    if path:
        with open(path, "w") as f:
            json.dump({"moves": MOVES, "gap_ms": MOVE_GAP_MS, "rows": rows}, f, indent=1)


def _run_all(lab, page, notebook):
    page.goto(lab.notebook_url(notebook))
    page.locator(".jp-StatusBar-TextItem", has_text=re.compile(r"\| Idle")).first.wait_for(timeout=TIMEOUT_MS)
    page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(r"^Run$")).first.click()
    page.locator('.lm-Menu-item[data-command="runmenu:run-all"]').click()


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


LINK3D_RE = re.compile(rf"link (\d+) at {NUMBER} \({NUMBER}, {NUMBER}, {NUMBER}\) \|.* error {NUMBER}")


def test_playground3d_drag_a_link_rotate_and_pick_again(lab, page):
    """3D: a link follows the mouse; a drag on empty space rotates the view; picking then still works."""
    _run_all(lab, page, "playground3d_fixture.ipynb")
    figure = page.locator(".jupyter-matplotlib").first
    figure.wait_for(timeout=TIMEOUT_MS)
    readout = page.locator(".course-readout").first
    readout.wait_for(timeout=TIMEOUT_MS)
    info, printed = _printed(page, "PIXELS3D")
    image, top = figure.locator("canvas").nth(0), figure.locator("canvas").nth(1)
    page.wait_for_function("c => c.width > 0", arg=image.element_handle(), timeout=TIMEOUT_MS)
    page.wait_for_timeout(500)

    def snapshot():
        return np.asarray(page.evaluate(REGIONS_JS, [image.element_handle(), [[info["size"][0] / 2,
                                                                               info["size"][1] / 2]], 120])[0])

    # pull the middle of link 3 (three joints before it: any nearby point is reachable)
    start = np.round(info["links"][2])
    before = snapshot()
    _drag(page, top, start, start + np.array([-15.0, -12.0]))
    m, text = _settled(readout, page, LINK3D_RE)
    assert m.group(1) == "3" and float(m.group(6)) < 1e-3, text
    for _ in range(50):
        moved = snapshot()
        if _changed(before, moved) > 0.5:
            break
        page.wait_for_timeout(100)
    assert _changed(before, moved) > 0.5, "the canvas did not change where the arm moved"

    # rotate the view: a drag on empty space is mplot3d's rotation, not a pick
    _drag(page, top, np.round(info["empty"]), np.round(info["empty"]) + np.array([90.0, 0.0]))
    for _ in range(100):  # full redraws, slower than blits: poll for up to 10 s
        rotated = snapshot()
        if _changed(moved, rotated) > 2.0:
            break
        page.wait_for_timeout(100)
    assert _changed(moved, rotated) > 2.0, "the view did not rotate"
    assert readout.inner_text() == text  # nothing was grabbed

    # ask the kernel where the links are now, then pick link 4 under the mouse in the new view
    cell = page.locator(".jp-CodeCell", has=page.locator(".jp-InputArea", has_text="PIXELS3D")).first
    cell.locator(".jp-InputArea-editor").click()
    page.keyboard.press("Control+Enter")  # run in place: no new cell, no scrolling
    info2, _ = _printed(page, "PIXELS3D", previous=printed)
    top.scroll_into_view_if_needed()
    page.wait_for_timeout(300)
    assert np.linalg.norm(np.subtract(info2["links"][3], info["links"][3])) > 3  # the view changed
    start = np.round(info2["links"][3])
    _drag(page, top, start, start + np.array([10.0, 8.0]))
    m, text = _settled(readout, page, LINK3D_RE)
    assert m.group(1) == "4" and float(m.group(6)) < 1e-3, text
