"""Analytic two- and three-link solutions: forward kinematics of every answer hits the target,
the classification on and around the workspace boundaries, the closest pose when out of reach,
the choice of solution, and the messages of bad input."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from course.kinematics.analytic import (
    DEFAULT_TOL,
    ThreeLink,
    TwoLink,
    closest_solution,
    three_link,
    two_link,
    wrap_angle,
)
from course.kinematics.chain import planar_chain

FAST = settings(max_examples=100, deadline=None)
HIT = 1e-9  # forward kinematics of an analytic answer must hit the target this closely

lengths = st.floats(0.1, 3.0, allow_nan=False)
angles = st.floats(-np.pi, np.pi, allow_nan=False)
EPS = 1e-6  # "just inside / just outside" a boundary: far above the classification tolerance


def fk(ls, q):
    return planar_chain(ls).end_point(q)


def at(r, a):
    return r * np.array([np.cos(a), np.sin(a)])


def same_angles(a, b, atol=1e-9):
    """Equal as angles: every difference is a multiple of 2 pi."""
    return np.allclose(wrap_angle(np.asarray(a) - np.asarray(b)), 0.0, atol=atol)


# -- two links: reachable targets --------------------------------------------------------------------


@FAST
@given(lengths, lengths, angles, angles)
def test_two_solutions_hit_the_target_elbow_up_first(l1, l2, q1, q2):
    assume(0.01 < abs(q2) < np.pi - 0.01)  # away from the boundaries
    target = fk([l1, l2], [q1, q2])
    r = two_link(l1, l2, target)
    assert r.kind == "two" and r.reachable
    assert len(r.solutions) == 2
    for q in r.solutions:
        assert np.linalg.norm(fk([l1, l2], q) - target) < HIT
    assert r.solutions[0][1] > 0 > r.solutions[1][1]
    # the configuration we started from is one of them (angles compared modulo 2 pi)
    assert any(same_angles(q, [q1, q2]) for q in r.solutions)
    assert np.array_equal(r.closest, r.solutions[0]) and r.error < HIT
    assert r.interval is None


@FAST
@given(lengths, lengths, angles)
def test_outer_boundary_exactly_one_solution_stretched(l1, l2, a):
    target = at(l1 + l2, a)
    r = two_link(l1, l2, target)
    assert r.kind == "one" and len(r.solutions) == 1
    q = r.solutions[0]
    assert q[1] == 0.0
    assert np.linalg.norm(fk([l1, l2], q) - target) < HIT


@FAST
@given(lengths, lengths, angles)
def test_inner_boundary_exactly_one_solution_folded(l1, l2, a):
    assume(abs(l1 - l2) > 1e-3)
    target = at(abs(l1 - l2), a)
    r = two_link(l1, l2, target)
    assert r.kind == "one" and len(r.solutions) == 1
    q = r.solutions[0]
    assert q[1] == pytest.approx(np.pi)
    assert np.linalg.norm(fk([l1, l2], q) - target) < HIT


@FAST
@given(lengths, lengths, angles)
def test_just_inside_the_boundaries_two_solutions(l1, l2, a):
    for radius in (l1 + l2 - EPS, abs(l1 - l2) + EPS):
        target = at(radius, a)
        r = two_link(l1, l2, target)
        assert r.kind == "two", radius
        assert r.solutions[0][1] > 0 > r.solutions[1][1]
        for q in r.solutions:
            assert np.linalg.norm(fk([l1, l2], q) - target) < HIT


@FAST
@given(lengths, angles, st.floats(-np.pi, np.pi))
def test_equal_links_target_at_base_is_an_interval(length, a, q1):
    r = two_link(length, length, [0.0, 0.0])
    assert r.kind == "infinite" and r.reachable
    assert len(r.solutions) == 1 and r.solutions[0][1] == pytest.approx(np.pi)
    joint, lo, hi = r.interval
    assert joint == 0 and (lo, hi) == pytest.approx((-np.pi, np.pi))
    assert np.linalg.norm(fk([length, length], r.solutions[0])) < HIT
    q = r.family(q1)  # every member of the family folds the arm back onto the base
    assert q[0] == q1 and np.linalg.norm(fk([length, length], q)) < HIT
    # just off the base it is an ordinary pair of solutions
    target = at(EPS, a)
    r = two_link(length, length, target)
    assert r.kind == "two"
    for q in r.solutions:
        assert np.linalg.norm(fk([length, length], q) - target) < HIT


def test_family_only_for_infinite():
    with pytest.raises(ValueError, match="infinite"):
        two_link(1.0, 1.0, [1.0, 0.0]).family(0.3)


# -- two links: out of reach ------------------------------------------------------------------------------


@FAST
@given(lengths, lengths, angles, st.floats(EPS, 10.0))
def test_outside_the_outer_boundary_none_with_the_arm_pointing_at_the_target(l1, l2, a, gap):
    target = at(l1 + l2 + gap, a)
    r = two_link(l1, l2, target)
    assert r.kind == "none" and not r.reachable and r.solutions == []
    end = fk([l1, l2], r.closest)
    assert np.allclose(end, at(l1 + l2, a), atol=1e-9)  # stretched along the line to the target
    assert r.error == pytest.approx(gap, abs=1e-9)


@FAST
@given(lengths, lengths, angles, st.floats(0.0, 1.0))
def test_inside_the_inner_boundary_none_with_the_arm_folded_towards_the_target(l1, l2, a, frac):
    inner = abs(l1 - l2)
    assume(inner > 10 * EPS)
    radius = (inner - EPS) * frac
    target = at(radius, a)
    r = two_link(l1, l2, target)
    assert r.kind == "none" and r.solutions == []
    end = fk([l1, l2], r.closest)
    assert np.linalg.norm(end) == pytest.approx(inner, abs=1e-9)
    assert r.error == pytest.approx(inner - radius, abs=1e-9)
    if radius > 1e-6:  # pointing at the target (at the base itself any direction is as close)
        assert np.allclose(end, at(inner, a), atol=1e-8)


@settings(max_examples=60, deadline=None)
@given(lengths, lengths, st.floats(-5, 5), st.floats(-5, 5))
def test_closest_pose_is_no_farther_than_any_other_pose(l1, l2, x, y):
    r = two_link(l1, l2, [x, y])
    Q = np.random.default_rng(0).uniform(-np.pi, np.pi, size=(500, 2))
    distances = np.linalg.norm(planar_chain([l1, l2]).end_point(Q) - [x, y], axis=1)
    assert r.error <= distances.min() + 1e-12
    assert r.error == pytest.approx(np.linalg.norm(fk([l1, l2], r.closest) - [x, y]))


def test_boundaries_by_hand():
    assert two_link(1.0, 1.0, [2.0, 0.0]).kind == "one"
    assert two_link(1.0, 1.0, [2.0 + 1e-6, 0.0]).kind == "none"
    assert two_link(1.0, 1.0, [2.0 - 1e-6, 0.0]).kind == "two"
    assert two_link(2.0, 1.0, [0.0, 1.0]).kind == "one"
    assert two_link(2.0, 1.0, [0.0, 1.0 - 1e-6]).kind == "none"
    assert two_link(2.0, 1.0, [0.0, 1.0 + 1e-6]).kind == "two"
    assert two_link(2.0, 1.0, [0.0, 0.0]).kind == "none"  # unequal links cannot reach the base
    assert two_link(1.0, 1.0, [0.0, 0.0]).kind == "infinite"
    assert two_link(1.0, 1.0, [1e-6, 0.0]).kind == "two"
    r = two_link(1.0, 2.0, [0.5, 0.0])  # l2 > l1: folded means q1 pointing away
    assert r.kind == "none"
    assert np.allclose(fk([1.0, 2.0], r.closest), [1.0, 0.0])


def test_tolerance_is_a_keyword_that_moves_the_boundaries():
    assert DEFAULT_TOL > 0
    target = [2.0 + 1e-7, 0.0]
    assert two_link(1.0, 1.0, target).kind == "none"
    r = two_link(1.0, 1.0, target, tol=1e-6)
    assert r.kind == "one" and r.error == pytest.approx(1e-7, abs=1e-12)
    assert two_link(1.0, 1.0 + 1e-7, [1e-8, 0.0], tol=1e-6).kind == "infinite"
    assert two_link(1.0, 1.0, [1.0 + 1e-12, 1.0]).kind == "two"
    with pytest.raises(TypeError):
        two_link(1.0, 1.0, [1.0, 0.0], 1e-6)  # not positional


def test_results_are_frozen():
    r = two_link(1.0, 1.0, [1.0, 1.0])
    assert isinstance(r, TwoLink)
    with pytest.raises(AttributeError):
        r.kind = "none"


# -- three links ------------------------------------------------------------------------------------------


@FAST
@given(lengths, lengths, lengths, angles, angles, angles)
def test_three_link_solutions_hit_target_with_orientation_phi(l1, l2, l3, q1, q2, q3):
    assume(0.01 < abs(q2) < np.pi - 0.01)
    arm = planar_chain([l1, l2, l3])
    target = arm.end_point([q1, q2, q3])
    phi = float(arm.end_angle([q1, q2, q3]))
    r = three_link(l1, l2, l3, target, phi)
    assert isinstance(r, ThreeLink) and r.kind == "two"
    assert np.allclose(r.wrist, arm.joint_positions([q1, q2, q3])[2], atol=1e-12)
    for q in r.solutions:
        assert np.linalg.norm(arm.end_point(q) - target) < HIT
        assert abs(wrap_angle(float(arm.end_angle(q)) - phi)) < 1e-12
    assert r.solutions[0][1] > 0 > r.solutions[1][1]
    assert any(same_angles(q, [q1, q2, q3]) for q in r.solutions)


@FAST
@given(lengths, lengths, lengths, angles, angles)
def test_three_link_sweeping_phi_gives_other_solutions(l1, l2, l3, a, phi):
    """phi is the extra parameter: any phi with a reachable wrist gives a valid answer."""
    arm = planar_chain([l1, l2, l3])
    target = at(0.5 * (l1 + l2 + l3), a)
    r = three_link(l1, l2, l3, target, phi)
    if r.reachable and r.kind != "infinite":
        for q in r.solutions:
            assert np.linalg.norm(arm.end_point(q) - target) < HIT
    else:
        assert r.kind == "none" or r.kind == "infinite"
    assert abs(wrap_angle(float(arm.end_angle(r.closest)) - phi)) < 1e-12


def test_three_link_cases():
    arm = planar_chain([1.0, 1.0, 1.0])
    r = three_link(1.0, 1.0, 1.0, [3.0, 0.0], 0.0)  # stretched
    assert r.kind == "one" and np.allclose(r.solutions[0], 0.0)
    r = three_link(1.0, 1.0, 1.0, [1.0, 0.0], 0.0)  # wrist at the base, equal links: an interval
    assert r.kind == "infinite" and r.interval[0] == 0
    for q1 in (-2.0, 0.0, 1.0):
        q = r.family(q1)
        assert np.linalg.norm(arm.end_point(q) - [1.0, 0.0]) < HIT
        assert abs(wrap_angle(float(arm.end_angle(q)))) < 1e-12
    r = three_link(1.0, 1.0, 1.0, [5.0, 0.0], np.pi / 2)  # out of reach with this orientation
    assert r.kind == "none" and r.solutions == []
    end = arm.end_point(r.closest)
    assert r.error == pytest.approx(np.linalg.norm(end - [5.0, 0.0]))
    assert r.error == pytest.approx(np.linalg.norm(r.wrist) - 2.0)
    assert abs(wrap_angle(float(arm.end_angle(r.closest)) - np.pi / 2)) < 1e-12


# -- choosing a solution -------------------------------------------------------------------------------------


def test_closest_solution_nearest_the_current_pose():
    r = two_link(1.0, 1.0, [1.0, 1.0])
    up, down = r.solutions
    assert np.allclose(closest_solution(r, up + 0.1), up)
    assert np.allclose(closest_solution(r, down - 0.1), down)
    assert np.allclose(closest_solution(r.solutions, down + 0.01), down)
    assert np.allclose(closest_solution(np.array(r.solutions), down + 0.01), down)


def test_closest_solution_respects_limits():
    r = two_link(1.0, 1.0, [1.0, 1.0])
    up, down = r.solutions  # q2 = +pi/2 and -pi/2
    chosen = closest_solution(r, down, limits=[None, (0.0, np.pi)])
    assert np.allclose(chosen, up)
    assert closest_solution(r, down, limits=[None, (0.1, 0.2)]) is None
    arm = planar_chain([1.0, 1.0], limits=[(-np.pi, np.pi), (-np.pi, -0.1)])
    assert np.allclose(closest_solution(r, up, limits=arm.limits), down)


def test_closest_solution_compares_angles_modulo_two_pi():
    # current pose just below pi, candidate listed just above -pi: they are 0.2 apart, not 2 pi - 0.2
    near = np.array([-np.pi + 0.1, 0.0])
    far = np.array([0.5, 0.0])
    current = np.array([np.pi - 0.1, 0.0])
    chosen = closest_solution([far, near], current)
    # returned as the representative next to the current pose: no spurious full turn
    assert chosen == pytest.approx([np.pi + 0.1, 0.0])
    assert np.allclose(wrap_angle(chosen - near), 0.0)
    # without periodicity the literal values are compared
    assert np.allclose(closest_solution([far, near], current, periodic=False), far)


def test_closest_solution_picks_the_representative_inside_the_limits():
    # q1 = 3.0 is equivalent to 3.0 - 2 pi = -3.28; limits [-4, 0] allow only the latter
    chosen = closest_solution([[3.0, 0.0]], [-0.5, 0.0], limits=[(-4.0, 0.0), None])
    assert chosen == pytest.approx([3.0 - 2 * np.pi, 0.0])
    assert closest_solution([[3.0, 0.0]], [-0.5, 0.0], limits=[(-3.0, 0.0), None]) is None
    # a limit range wider than a turn: the representative nearest the current pose inside it
    # representatives of 0 inside [-10, 6] are 0 and -2 pi (2 pi > 6 is outside): 0 is nearer 7
    chosen = closest_solution([[0.0]], [7.0], limits=[(-10.0, 6.0)])
    assert chosen == pytest.approx([0.0])
    chosen = closest_solution([[0.0]], [-5.0], limits=[(-10.0, 6.0)])
    assert chosen == pytest.approx([-2 * np.pi])


def brute_force_distance(sols, current, limits, slack):
    """Smallest |q' - current| over representatives q' = q + 2 pi k (|k| <= 2) within limits +- slack."""
    best = None
    for q in sols:
        options = []
        for j in range(len(current)):
            lo, hi = limits[j][0] - slack, limits[j][1] + slack
            reps = [v for v in (q[j] + 2 * np.pi * k for k in range(-2, 3)) if lo <= v <= hi]
            options.append(min(reps, key=lambda v, j=j: abs(v - current[j])) if reps else None)
        if None not in options:
            d = float(np.linalg.norm(np.subtract(options, current)))
            best = d if best is None else min(best, d)
    return best


@FAST
@given(st.lists(st.tuples(angles, angles), min_size=1, max_size=4), st.tuples(angles, angles),
       st.tuples(st.floats(-4, 0), st.floats(0, 4)), st.tuples(st.floats(-4, 0), st.floats(0, 4)))
def test_closest_solution_is_feasible_and_no_farther_than_any_feasible_representative(sols, current, lim1, lim2):
    limits = [lim1, lim2]
    chosen = closest_solution(sols, current, limits=limits, tol=0.0)
    # brute force, with limits widened and narrowed by a hair to absorb rounding
    loose = brute_force_distance(sols, current, limits, 1e-9)
    strict = brute_force_distance(sols, current, limits, -1e-9)
    if loose is None:
        assert chosen is None
    if strict is not None:
        assert chosen is not None
    if chosen is not None:
        assert all(limits[j][0] <= chosen[j] <= limits[j][1] for j in range(2))
        assert any(np.allclose(wrap_angle(chosen - np.array(q)), 0.0, atol=1e-9) for q in sols)
        d = np.linalg.norm(chosen - np.array(current))
        assert loose - 1e-9 <= d
        if strict is not None:
            assert d <= strict + 1e-9


def test_closest_solution_within_tol_of_a_limit_is_clipped_onto_it():
    hi = np.pi / 2
    chosen = closest_solution([[0.0, hi + 1e-13]], [0.0, 0.0], limits=[None, (0.0, hi)])
    assert chosen[1] == hi
    assert closest_solution([[0.0, hi + 1e-13]], [0.0, 0.0], limits=[None, (0.0, hi)], tol=0.0) is None


def test_closest_solution_of_an_interval_keeps_the_free_joint():
    r = two_link(1.0, 1.0, [0.0, 0.0])
    chosen = closest_solution(r, [0.7, 3.0])
    assert chosen == pytest.approx([0.7, np.pi])


def test_closest_solution_with_nothing_to_choose():
    assert closest_solution([], [0.0, 0.0]) is None
    assert closest_solution(two_link(1.0, 1.0, [5.0, 0.0]), [0.0, 0.0]) is None


# -- inputs are never mutated ------------------------------------------------------------------------------------


def test_inputs_are_never_mutated():
    target = np.array([1.0, 1.0])
    current = np.array([0.1, 0.2])
    sols = [np.array([3.0, 0.0]), np.array([-3.0, 1.0])]
    limits = np.array([[-4.0, 4.0], [-1.0, 1.0]])
    for a in (target, current, limits, *sols):
        a.setflags(write=False)
    r = two_link(1.0, 1.0, target)
    three_link(1.0, 1.0, 0.5, target, 0.3)
    closest_solution(sols, current, limits=limits)
    closest_solution(r, current)
    assert target.tolist() == [1.0, 1.0] and current.tolist() == [0.1, 0.2]
    assert sols[0].tolist() == [3.0, 0.0] and limits.tolist() == [[-4.0, 4.0], [-1.0, 1.0]]
    chosen = closest_solution(r, current)
    chosen[0] = 42.0  # a copy, not the stored solution
    assert r.solutions[0][0] != 42.0 and closest_solution(r, current)[0] != 42.0


# -- bad input -----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: two_link(0.0, 1.0, [1, 0]), "l1"),
        (lambda: two_link(-1.0, 1.0, [1, 0]), "l1"),
        (lambda: two_link(np.nan, 1.0, [1, 0]), "l1"),
        (lambda: two_link(1.0, 0.0, [1, 0]), "l2"),
        (lambda: two_link(1.0, -2.0, [1, 0]), "l2"),
        (lambda: two_link(1.0, np.inf, [1, 0]), "l2"),
        (lambda: two_link(1.0, 1.0, [1, 0, 0]), "target"),
        (lambda: two_link(1.0, 1.0, [[1, 0]]), "target"),
        (lambda: two_link(1.0, 1.0, [np.nan, 0]), "target"),
        (lambda: two_link(1.0, 1.0, [np.inf, 0]), "target"),
        (lambda: two_link(1.0, 1.0, [1, 0], tol=-1.0), "tol"),
        (lambda: three_link(1.0, 1.0, 0.0, [1, 0], 0.0), "l3"),
        (lambda: three_link(-1.0, 1.0, 1.0, [1, 0], 0.0), "l1"),
        (lambda: three_link(1.0, 1.0, 1.0, [1, 0], np.nan), "phi"),
        (lambda: three_link(1.0, 1.0, 1.0, [1], 0.0), "target"),
        (lambda: closest_solution([[0.0, 0.0]], [0.0, np.nan]), "q_current"),
        (lambda: closest_solution([[0.0, 0.0]], [[0.0, 0.0]]), "q_current"),
        (lambda: closest_solution([[0.0, 0.0, 0.0]], [0.0, 0.0]), "solutions"),
        (lambda: closest_solution([[np.nan, 0.0]], [0.0, 0.0]), "solutions"),
        (lambda: closest_solution([[0.0, 0.0]], [0.0, 0.0], limits=[(1.0, -1.0), None]), r"limits\[0\]"),
        (lambda: closest_solution([[0.0, 0.0]], [0.0, 0.0], limits=[(0, 1)] * 3), "limits"),
        (lambda: closest_solution([[0.0, 0.0]], [0.0, 0.0], limits=np.zeros((2, 3))), "limits"),
        (lambda: closest_solution([[0.0, 0.0]], [0.0, 0.0], tol=-1.0), "tol"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_non_numbers_raise_type_error_naming_the_argument():
    with pytest.raises(TypeError, match="l1"):
        two_link("long", 1.0, [1.0, 0.0])
    with pytest.raises(TypeError, match="target"):
        two_link(1.0, 1.0, ["x", "y"])


# -- numbers at the edges (issue 27): any finite lengths, solved at the scale of about 1 ----------------------
@pytest.mark.parametrize("scale", [1e-300, 1e-170, 1e-100, 1.0, 1e100, 1e155, 1e300, 5e307])
@pytest.mark.parametrize("target", [[1.0, 1.0], [0.3, -0.2], [3.0, 0.5], [0.0, 0.0]])
def test_two_and_three_links_give_the_same_angles_at_any_scale(scale, target):
    """The angles do not depend on the unit of length; error and wrist scale with it, and are never inf."""
    one, big = two_link(1.0, 0.7, target), two_link(1.0 * scale, 0.7 * scale, np.array(target) * scale,
                                                     tol=DEFAULT_TOL * scale)
    assert big.kind == one.kind and len(big.solutions) == len(one.solutions)
    np.testing.assert_allclose(big.closest, one.closest, atol=1e-12)
    for a, b in zip(big.solutions, one.solutions, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    assert np.isfinite(big.error) and big.error == pytest.approx(one.error * scale, rel=1e-9, abs=1e-12 * scale)
    one3 = three_link(1.0, 0.7, 0.4, target, 0.3)
    big3 = three_link(scale, 0.7 * scale, 0.4 * scale, np.array(target) * scale, 0.3, tol=DEFAULT_TOL * scale)
    assert big3.kind == one3.kind
    np.testing.assert_allclose(big3.closest, one3.closest, atol=1e-12)
    np.testing.assert_allclose(big3.wrist, one3.wrist * scale, rtol=1e-12, atol=1e-12 * scale)
    assert np.isfinite(big3.error) and big3.error == pytest.approx(one3.error * scale, rel=1e-9, abs=1e-12 * scale)


def test_lengths_of_very_different_sizes_give_a_finite_error():
    """Issue 27: two_link(1e308, 1, t) reported error=inf."""
    for r in (two_link(1e308, 1.0, [1.0, 1.0]), two_link(1.0, 1e308, [1.0, 1.0]),
              three_link(1.0, 1.0, 1e308, [1.0, 1.5], 1.0)):
        assert r.kind == "none" and np.isfinite(r.error) and r.error == pytest.approx(1e308, rel=1e-6)


@pytest.mark.parametrize("call, match, kind", [
    (lambda: two_link(10**400, 1.0, [1.0, 0.0]), "l1 must be a finite number", ValueError),
    (lambda: three_link(1.0, 1.0, 1.0, [1.0, 0.0], 10**400), "phi", ValueError),
    (lambda: closest_solution(None, [0.0, 0.0]), "solutions", TypeError),
    (lambda: closest_solution(0.5, [0.0, 0.0]), "solutions", TypeError),
    (lambda: closest_solution([[0.0, 0.0]], [0.0, 0.0], limits=0.5), "limits", ValueError),
    (lambda: closest_solution([[0.0, 0.0]], [0.0, 0.0], periodic=[True]), "periodic", ValueError),
    (lambda: closest_solution([[0.0, 0.0]], [0.0, 0.0], periodic=[[True], [True, False]]), "periodic", ValueError),
    (lambda: closest_solution([[0.0, 0.0]], [0.0, 0.0], periodic=np.nan), "periodic", ValueError),
])
def test_malformed_arguments_name_themselves(call, match, kind):
    with pytest.raises(kind, match=match):
        call()
