"""Homogeneous transforms: exact values, group properties, and the messages of bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from course.maths.transforms import (
    apply,
    compose,
    inverse,
    rot2,
    rot3,
    rotation_part,
    skew,
    trans2,
    trans3,
    translation_part,
    unit,
    wrap_angle,
)

FAST = settings(max_examples=100, deadline=None)
angles = st.floats(-10.0, 10.0, allow_nan=False)
coords = st.floats(-5.0, 5.0, allow_nan=False)
vectors3 = st.tuples(coords, coords, coords).filter(lambda v: np.linalg.norm(v) > 0.1)


def rigid2(theta, x, y):
    return compose(trans2(x, y), rot2(theta))


def rigid3(axis, theta, offset):
    return compose(trans3(*offset), rot3(axis, theta))


# -- exact values -----------------------------------------------------------------------------


def test_rot2_quarter_turn_maps_x_to_y():
    assert np.allclose(rot2(np.pi / 2) @ [1, 0, 1], [0, 1, 1], atol=1e-15)


def test_trans2_and_trans3_move_the_origin():
    assert trans2(2, -3) @ [0, 0, 1] == pytest.approx([2, -3, 1])
    assert trans3(1, 2, 3) @ [0, 0, 0, 1] == pytest.approx([1, 2, 3, 1])
    assert np.array_equal(trans3(1, 2, 3)[:3, :3], np.eye(3))


@pytest.mark.parametrize(
    "axis, v, expected",
    [((1, 0, 0), (0, 1, 0), (0, 0, 1)), ((0, 1, 0), (0, 0, 1), (1, 0, 0)), ((0, 0, 1), (1, 0, 0), (0, 1, 0))],
)
def test_rot3_quarter_turns_about_the_axes(axis, v, expected):
    assert np.allclose(rot3(axis, np.pi / 2)[:3, :3] @ v, expected, atol=1e-15)


def test_rot3_about_z_is_rot2_embedded():
    R3, R2 = rot3((0, 0, 1), 0.7), rot2(0.7)
    assert np.allclose(R3[:2, :2], R2[:2, :2])
    assert R3[2, 2] == 1.0 and R3[3, 3] == 1.0


def test_rot3_normalises_its_axis():
    assert np.allclose(rot3((0, 0, 5), 0.3), rot3((0, 0, 1), 0.3))


def test_compose_applies_the_last_transform_first():
    T = compose(trans2(1, 0), rot2(np.pi / 2))
    assert np.allclose(apply(T, [1, 0]), [1, 1])
    T = compose(rot2(np.pi / 2), trans2(1, 0))
    assert np.allclose(apply(T, [1, 0]), [0, 2])


def test_parts_are_copies():
    T = trans2(4, 5)
    R, p = rotation_part(T), translation_part(T)
    R[0, 0] = 9.0
    p[0] = 9.0
    assert np.array_equal(T, trans2(4, 5))


# -- properties -----------------------------------------------------------------------------


@FAST
@given(angles, angles)
def test_rot2_is_a_rotation_and_angles_add(a, b):
    R = rot2(a)[:2, :2]
    assert np.allclose(R.T @ R, np.eye(2), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert np.allclose(rot2(a) @ rot2(b), rot2(a + b), atol=1e-12)


@FAST
@given(vectors3, angles, angles)
def test_rot3_is_a_rotation_fixing_its_axis(axis, a, b):
    R = rot3(axis, a)[:3, :3]
    k = np.asarray(axis) / np.linalg.norm(axis)
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert np.allclose(R @ k, k, atol=1e-12)
    assert np.allclose(rot3(axis, a) @ rot3(axis, b), rot3(axis, a + b), atol=1e-12)
    # the angle of the rotation is |a| mod 2 pi: trace = 1 + 2 cos a
    assert np.trace(R) == pytest.approx(1 + 2 * np.cos(a), abs=1e-12)


@FAST
@given(angles, coords, coords, angles, coords, coords)
def test_inverse_2d(a, x, y, b, u, v):
    A, B = rigid2(a, x, y), rigid2(b, u, v)
    assert np.allclose(inverse(A) @ A, np.eye(3), atol=1e-12)
    assert np.allclose(inverse(A), np.linalg.inv(A), atol=1e-12)
    assert np.allclose(inverse(compose(A, B)), compose(inverse(B), inverse(A)), atol=1e-10)


@FAST
@given(vectors3, angles, st.tuples(coords, coords, coords))
def test_inverse_3d(axis, a, offset):
    T = rigid3(axis, a, offset)
    assert np.allclose(inverse(T) @ T, np.eye(4), atol=1e-12)
    assert np.allclose(T @ inverse(T), np.eye(4), atol=1e-12)


@FAST
@given(vectors3, angles, st.tuples(coords, coords, coords), st.lists(st.tuples(coords, coords, coords), min_size=1))
def test_apply_matches_homogeneous_product_one_point_or_many(axis, a, offset, points):
    T = rigid3(axis, a, offset)
    P = np.array(points)
    expected = np.array([(T @ np.append(p, 1.0))[:3] for p in P])
    assert np.allclose(apply(T, P), expected, atol=1e-12)
    assert np.allclose(apply(T, P[0]), expected[0], atol=1e-12)


@FAST
@given(vectors3, vectors3)
def test_skew_is_the_cross_product(v, w):
    assert np.allclose(skew(v) @ w, np.cross(v, w), atol=1e-12)
    assert np.allclose(skew(v), -skew(v).T)


def test_inputs_are_not_mutated():
    T = rigid3((1, 2, 3), 0.4, (1, 0, 0))
    P = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    axis = np.array([0.0, 0.0, 2.0])
    for a in (T, P, axis):
        a.setflags(write=False)
    T0, P0 = T.copy(), P.copy()
    apply(T, P)
    inverse(T)
    compose(T, T)
    rot3(axis, 1.0)
    unit(axis)
    assert np.array_equal(T, T0) and np.array_equal(P, P0) and np.array_equal(axis, [0, 0, 2])


# -- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: rot2(np.nan), "theta"),
        (lambda: rot2(np.inf), "theta"),
        (lambda: trans2(np.nan, 0), "x"),
        (lambda: trans2(0, np.inf), "y"),
        (lambda: trans3(0, 0, np.nan), "z"),
        (lambda: rot3((0, 0, 0), 1.0), "axis"),
        (lambda: rot3((1, 0), 1.0), "axis"),
        (lambda: rot3((np.nan, 0, 1), 1.0), "axis"),
        (lambda: rot3((0, 0, 1), np.nan), "theta"),
        (lambda: unit([0.0, 0.0]), "axis"),
        (lambda: unit([0.0, 0.0], "direction"), "direction"),
        (lambda: skew([1, 2]), "v"),
        (lambda: compose(), "at least one"),
        (lambda: compose(np.eye(3), np.eye(4)), r"transforms\[1\]"),
        (lambda: compose(np.eye(2)), r"transforms\[0\]"),
        (lambda: inverse(np.eye(5)), "T"),
        (lambda: inverse(np.full((4, 4), np.nan)), "T"),
        (lambda: apply(np.eye(3), [1, 2, 3]), "points"),
        (lambda: apply(np.eye(4), [[1, 2]]), "points"),
        (lambda: apply(np.eye(4), [1, np.nan, 3]), "points"),
        (lambda: rotation_part(np.eye(2)), "T"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_non_numbers_raise_type_error_naming_the_argument():
    with pytest.raises(TypeError, match="theta"):
        rot2("a quarter turn")
    with pytest.raises(TypeError, match="x"):
        trans3(None, 0, 0)


# -- numbers at the edges (issue 27) ----------------------------------------------------------------
@pytest.mark.filterwarnings("ignore:invalid value encountered in remainder:RuntimeWarning")  # (inf, then the error)
@pytest.mark.parametrize("value", [None, np.nan, np.inf, 1 + 2j, "1", "pi", [np.nan, 0.0], np.array([0.0, -np.inf]),
                                   10**400, [[1.0], [2.0, 3.0]]])
def test_wrap_angle_refuses_what_is_not_finite_real_angles(value):
    with pytest.raises((TypeError, ValueError), match=r"\ba\b"):
        wrap_angle(value)


def test_wrap_angle_keeps_floats_floats_and_arrays_arrays():
    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2) and isinstance(wrap_angle(4.0), float)
    assert wrap_angle(np.array([4.0, -4.0])).shape == (2,) and wrap_angle(np.zeros((2, 3))).shape == (2, 3)
    assert np.isfinite(wrap_angle(1.7e308))  # huge but finite angles still have a (meaningless) wrapped value


@pytest.mark.parametrize("T", [np.diag([2.0, 1.0, 1.0]), [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                               [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.0, 1.0]], np.diag([1.0, 1.0, 1.0, 2.0])])
def test_inverse_refuses_transforms_that_are_not_rigid(T):
    """(R^T, -R^T p) is the inverse only of a rigid transform: anything else is refused, not inverted wrongly."""
    with pytest.raises(ValueError, match="T must be a rigid transform"):
        inverse(T)


def test_inverse_accepts_rounding_of_rigid_transforms():
    T = compose(*[rigid3((1, 2, 3), 0.1 * k, (k, 0, 1)) for k in range(50)])  # rounding accumulates
    assert np.allclose(inverse(T) @ T, np.eye(4), atol=1e-12)


@pytest.mark.parametrize("call, match", [
    (lambda: rot2(10**400), "theta must be a finite number, got an integer too large for a float"),
    (lambda: trans3(0, -(10**400), 0), "y"),
    (lambda: rot3([10**400, 0, 0], 0.5), "axis"),
    (lambda: apply(np.eye(3), 5.0), "points"),
    (lambda: apply(np.eye(3), [[1.0, 2.0], [3.0]]), "points must be a rectangular array"),
])
def test_huge_integers_scalars_and_ragged_lists_are_a_value_error_naming_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()
