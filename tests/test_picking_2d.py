"""course.picking.picking2d and course.maths.geometry.closest_on_segments: the joint or link nearest to a click."""

import numpy as np
import pytest

from course.maths.geometry import closest_on_segments
from course.picking.picking2d import pick_2d


# ------------------------------------------------------------------------ 2D picking
def test_pick_2d_points_and_segments():
    P = np.array([[0, 0], [1, 0], [1, 1], [2, 1]], float)
    assert pick_2d(P, [1.02, 0.98], 0.05) == 2
    assert pick_2d(P, [0.5, 0.5], 0.05) is None
    assert pick_2d(P, [0.5, 0.0], 0.5) == 0  # tie: lowest index
    segs = np.stack([P[:-1], P[1:]], axis=1)
    assert pick_2d(segs, [0.5, 0.03], 0.05) == 0
    assert pick_2d(segs, [1.04, 0.5], 0.05) == 1
    assert pick_2d(segs, [1.5, 1.1], 0.05) is None
    assert pick_2d(np.zeros((0, 2)), [0, 0], 1) is None
    d, s = closest_on_segments(segs, [1.5, 1.5])
    np.testing.assert_allclose(d, [np.hypot(0.5, 1.5), np.sqrt(0.5), 0.5])
    np.testing.assert_allclose(s, [1.0, 1.0, 0.5])
    with pytest.raises(ValueError, match="points_or_segments must be points"):
        pick_2d(np.zeros((3, 3, 2)), [0, 0], 1)
    with pytest.raises(ValueError, match="tolerance must be >= 0"):
        pick_2d(P, [0, 0], -1)


def test_huge_coordinates_are_a_clear_error_and_the_bound_is_exact():
    with pytest.raises(ValueError, match=r"points_or_segments must have entries of magnitude <= 1e\+150"):
        pick_2d([[0, 0], [1e200, 1e200]], [0, 0], 1)
    with pytest.raises(ValueError, match=r"xy must have entries of magnitude <= 1e\+150"):
        pick_2d([[0, 0]], [-1e300, 0], 1)
    with pytest.raises(ValueError, match=r"tolerance must be <= 1e\+150"):
        pick_2d([[0, 0]], [0, 0], 1e160)
    with pytest.raises(ValueError, match=r"segments must have entries of magnitude <= 1e\+150"):
        closest_on_segments([[[-1e154, 0], [1e154, 0]]], [0, 1])
    big = 1e150
    assert pick_2d([[0, 0], [big, big]], [big, big * (1 - 1e-12)], big * 1e-11) == 1
    assert pick_2d(np.array([[[-big, 0], [big, 0]]]), [0, big], 1) is None
    d, s = closest_on_segments([[[-big, 0], [big, 0]]], [big / 2, big])
    np.testing.assert_allclose(d, [big])
    np.testing.assert_allclose(s, [0.75])
