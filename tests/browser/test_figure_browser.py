"""Chapter 15's figure playground in a real JupyterLab and a real Chromium: pull a hand, the pinned feet stay.

The fixture notebook (``figure_fixture.ipynb``) builds the playground on a 2D puppet with both feet
pinned, prints where its joints are on the canvas (``pixel_info``), and in a second cell the
Python side's state (the pins, the hand, the feet). The test drags the left hand with the mouse
and checks that the readout names the bone and its hierarchy path, that the kernel moved the
hand under the mouse and left the feet where they were; then it clicks the right hand, which
pins it. Nothing is timed: every wait is for a change, with a timeout.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from .test_playground_browser import TIMEOUT_MS, _drag, _printed, _rerun_cell, _run_all, _settled

pytestmark = pytest.mark.browser

NOTEBOOK = "figure_fixture.ipynb"
PULLED = re.compile(r"^bone l_hand: pelvis > chest > l_elbow > l_hand \| pins: l_foot, r_foot \| "
                    r"pull missed by (\d+\.\d+) \((\w+)\)$")
PINNED = re.compile(r"^bone r_hand: pelvis > chest > r_elbow > r_hand \| pins: l_foot, r_foot, r_hand")


def test_pull_a_hand_with_the_mouse_while_the_feet_stay_pinned(lab, page):
    _run_all(page, lab.notebook_url(NOTEBOOK), ["FIGPIXELS", "FIGSTATE"])
    info, _ = _printed(page, "FIGPIXELS")
    state, printed = _printed(page, "FIGSTATE")
    assert state["pins"] == ["l_foot", "r_foot"]
    widget = page.locator(".course-canvas").first
    canvas, readout = widget.locator("canvas").first, widget.locator(".course-readout").first
    canvas.wait_for(timeout=TIMEOUT_MS)

    start = np.round(info["joints"]["l_hand"])
    end = start + np.array([-12.0, -24.0])  # up and in: within the arm's reach
    _drag(page, canvas, start, end, moves=6)
    m, text = _settled(readout, page, PULLED)
    assert m is not None and float(m.group(1)) < 1e-3, text

    state, printed = _rerun_cell(page, "FIGSTATE", printed)
    np.testing.assert_allclose(state["pixels"]["l_hand"], end, atol=1.5, err_msg=str(state))  # under the mouse
    for foot, where in state["feet0"].items():
        np.testing.assert_allclose(state["feet"][foot], where, atol=1e-6, err_msg=foot)

    # a click (press and release, no motion) pins the point under the mouse
    at = np.round(state["pixels"]["r_hand"])
    canvas.scroll_into_view_if_needed()  # running the state cell again scrolled the notebook
    box = canvas.bounding_box()
    page.mouse.click(box["x"] + at[0], box["y"] + at[1])
    _, text = _settled(readout, page, PINNED)
    state, printed = _rerun_cell(page, "FIGSTATE", printed)
    assert state["pins"] == ["l_foot", "r_foot", "r_hand"], (state, text)
