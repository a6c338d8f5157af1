"""The figure playground (course.interactive.figure_playground): select, pull, pin, in window pixels."""

from __future__ import annotations

import numpy as np
import pytest

import course
from course import Bone, Figure, Joint
from course.interactive.figure_playground import FigurePlayground
from course.interactive.widgets import window_from_top_left


def puppet() -> Figure:
    """A 2D puppet: a root that slides, a torso, two arms with hands, two legs with feet."""
    def rot(name):
        return (Joint.revolute(0, name=name),)
    bones = [Bone("pelvis", None, (0, 1.0), (Joint.prismatic((1, 0)), Joint.prismatic((0, 1)))),
             Bone("chest", "pelvis", (0, 0.6), rot("waist")),
             Bone("l_elbow", "chest", (0.35, 0), rot("l_shoulder")), Bone("l_hand", "l_elbow", (0.35, 0), rot("l_elbow")),
             Bone("r_elbow", "chest", (-0.35, 0), rot("r_shoulder")), Bone("r_hand", "r_elbow", (-0.35, 0), rot("r_elbow")),
             Bone("l_knee", "pelvis", (0.15, -0.5), rot("l_hip")), Bone("l_foot", "l_knee", (0, -0.5), rot("l_knee")),
             Bone("r_knee", "pelvis", (-0.15, -0.5), rot("r_hip")), Bone("r_foot", "r_knee", (0, -0.5), rot("r_knee"))]
    return Figure(bones, dim=2)


def window(pg, name):
    x, y = pg.pixel_info()["joints"][name]
    return window_from_top_left(x, y, pg.view.size[1])


def test_dragging_a_hand_moves_it_and_the_pinned_feet_stay():
    figure = puppet()
    pg = FigurePlayground(figure, pins=["l_foot", "r_foot"], interactive=False)
    feet = [figure.point(pg.q, f) for f in ("l_foot", "r_foot")]
    x, y = window(pg, "l_hand")
    assert pg.controller.press_px(x, y) == "l_hand"
    assert "bone l_hand: pelvis > chest > l_elbow > l_hand" in pg.readout_text()
    grabbed = pg.controller.grab
    start = figure.point(pg.q, *grabbed)
    for k in range(1, 11):  # 10 motions of 3 pixels up and 2 to the left
        pg.controller.drag_px(x - 2 * k, y + 3 * k)
    pg.controller.release_px(x - 20, y + 30)
    moved = figure.point(pg.q, *pg.controller.pins[0]) - feet[0], figure.point(pg.q, "r_foot") - feet[1]
    assert max(np.linalg.norm(m) for m in moved) < 1e-6
    per_pixel = 1.0 / pg.view.pixels_per_unit
    np.testing.assert_allclose(figure.point(pg.q, *grabbed) - start, [-20 * per_pixel, 30 * per_pixel], atol=1e-3)
    assert "pull missed by 0.0000" in pg.readout_text()
    assert pg.pins == [("l_foot", 1.0), ("r_foot", 1.0)]  # a drag pins nothing
    pg.close()


def test_a_click_pins_a_point_and_a_click_on_a_pin_unpins_it():
    pg = FigurePlayground(puppet(), interactive=False)
    x, y = window(pg, "r_hand")
    pg.controller.press_px(x, y)
    pg.controller.release_px(x, y)
    assert [name for name, _ in pg.pins] == ["r_hand"]
    assert any(item[0] == "line" and item[1] == "pin" for item in pg.items())  # drawn as a square
    pg.controller.press_px(x + 2, y)
    pg.controller.release_px(x + 2, y)
    assert pg.pins == []
    assert "pins: none" in pg.readout_text()
    pg.close()


def test_a_press_on_nothing_grabs_nothing_and_the_still_picture_is_there():
    pg = FigurePlayground(puppet(), interactive=False)
    assert pg.controller.press_px(2.0, 2.0) is None
    pg.controller.drag_px(10.0, 10.0)
    pg.controller.release_px(10.0, 10.0)
    assert pg.pins == [] and pg.controller.result is None
    bundle = pg._repr_mimebundle_()
    assert bundle["image/png"] and "course-playground-static" in bundle["text/html"]
    pg.close()


@pytest.mark.parametrize("kwargs, match", [
    (dict(figure=Figure.from_chain(course.Chain([Joint.revolute(1.0)], dim=3))), "2D figure"),
    (dict(figure=course.planar_chain([1.0])), "course.Figure"),
    (dict(method="ccd"), "method"),
    (dict(pins=["wrist"]), "name must be a bone"),
    (dict(iterations=0), "iterations"),
])
def test_bad_playgrounds_are_clear_errors(kwargs, match):
    args = dict(figure=puppet())
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        FigurePlayground(args.pop("figure"), interactive=False, **args)
