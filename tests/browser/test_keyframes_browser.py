"""Chapter 12's keyframe playground in a real JupyterLab and a real Chromium: drag a keyframe, scrub the frames.

The fixture notebook (``keyframes_fixture.ipynb``) builds the playground on chapter 12's arm and
keys, prints where the keys are on the canvas (``pixel_info``), and in a second cell the
Python side's state (the keys, the frame, whether the poses are ``follow_path``'s for those
keys). The test drags key 1 with the mouse, checks that the readout and the kernel saw it
move and solved the path again, then moves the frame slider with the keyboard and checks that
the arm is drawn elsewhere. Nothing is timed: every wait is for a change, with a timeout.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from .test_playground_browser import (
    PIXELS_JS,
    TIMEOUT_MS,
    _changed,
    _drag,
    _pixel,
    _printed,
    _rerun_cell,
    _run_all,
    _settled,
    _wait_for_text,
)

pytestmark = pytest.mark.browser

NOTEBOOK = "keyframes_fixture.ipynb"
NUMBER = r"(-?\d+\.\d+)"
KEY_RE = re.compile(rf"^key (\d+) at \({NUMBER}, {NUMBER}\) \| frame (\d+) of 48 .*"
                    r"reached: previous (\d+)/49, fixed (\d+)/49$")


def _panel_pixels(page, canvas, info, panel):
    """The pixels of a square covering most of one panel (RGBA, as PIXELS_JS reads them)."""
    w, h = info["panel"], info["size"][1]
    center = [w * (panel + 0.5), h / 2]
    return np.asarray(page.evaluate(PIXELS_JS, [canvas.element_handle(), [center], int(min(w, h) / 2 - 4)])[0])


def test_drag_a_keyframe_then_scrub_the_frames(lab, page):
    _run_all(page, lab.notebook_url(NOTEBOOK), ["KEYPIXELS", "KEYSTATE"])
    info, _ = _printed(page, "KEYPIXELS")
    state, printed = _printed(page, "KEYSTATE")
    assert state["resolved"] and state["frame"] == 0
    widget = page.locator(".course-canvas").first
    canvas, readout = widget.locator("canvas").first, widget.locator(".course-readout").first
    canvas.wait_for(timeout=TIMEOUT_MS)
    assert canvas.bounding_box()["width"] == pytest.approx(info["size"][0], abs=1)  # two panels wide
    previous, fixed = info["jumps"]
    assert previous < 30 < fixed  # the side-by-side replay: continuous on the left, a flip on the right
    _wait_for_text(readout, re.compile(rf"largest jump: previous {previous}°, fixed {fixed}°"), page)

    # drag key 1 with the mouse, from its handle in the left panel
    start = np.round(info["keys"][1])
    end = start + np.array([30.0, 24.0])
    right_before = _panel_pixels(page, canvas, info, 1)
    _drag(page, canvas, start, end, moves=6)
    m, text = _settled(readout, page, KEY_RE)
    assert m is not None and m.group(1) == "1", text
    key = np.array([float(m.group(2)), float(m.group(3))])
    np.testing.assert_allclose(_pixel(info["affine"], key), end, atol=1.5, err_msg=text)  # under the mouse
    assert m.group(5) == "49" and m.group(6) == "49", text  # every frame solved again, and reached
    assert _changed(right_before, _panel_pixels(page, canvas, info, 1)) > 0.05, "the right panel's path did not move"

    # the kernel's side: the key moved, the others did not, the poses are follow_path's for the new keys
    state, printed = _rerun_cell(page, "KEYSTATE", printed)
    np.testing.assert_allclose(state["keys"][1], key, atol=5e-4)
    np.testing.assert_allclose(np.delete(state["keys"], 1, axis=0), [[1.9, 0.6], [0.7, 0.2], [1.2, 1.0]])
    assert state["resolved"], state

    # the slider: focus its handle and step it with the keyboard; the arm is drawn at another frame
    before = _panel_pixels(page, canvas, info, 0)
    handle = page.locator(".widget-hslider .noUi-handle").first
    handle.scroll_into_view_if_needed()
    handle.focus()
    steps = 10
    for _ in range(steps):
        page.keyboard.press("ArrowRight")  # one frame each
    _, text = _wait_for_text(readout, re.compile(rf"^key 1 at .* \| frame {steps} of 48"), page)
    state, printed = _rerun_cell(page, "KEYSTATE", printed)
    assert state["frame"] == steps, (state, text)
    assert _changed(before, _panel_pixels(page, canvas, info, 0)) > 0.05, "the arm was not drawn at the new frame"
    assert np.linalg.norm(np.subtract(state["arm"][-1], np.round(info["arm"][-1]))) > 5  # its end moved on the canvas
