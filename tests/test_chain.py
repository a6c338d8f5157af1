"""Chains: forward kinematics against explicit matrix products, Jacobians against central
differences (property tests on random 2D/3D chains mixing revolute and prismatic joints),
batched == per-configuration, inputs never mutated, and the messages of bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from course.kinematics.chain import MAX_MAGNITUDE, Chain, Joint, numerical_jacobian, planar_chain
from course.maths.transforms import compose, rot2, rot3, trans2, trans3

FAST = settings(max_examples=100, deadline=None)

coords = st.floats(-2.0, 2.0, allow_nan=False)
angles = st.floats(-np.pi, np.pi, allow_nan=False)


def unit_vectors(dim):
    return st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * dim).filter(lambda v: np.linalg.norm(v) > 0.2)


@st.composite
def rigid(draw, dim):
    if dim == 2:
        return compose(trans2(draw(coords), draw(coords)), rot2(draw(angles)))
    return compose(trans3(draw(coords), draw(coords), draw(coords)), rot3(draw(unit_vectors(3)), draw(angles)))


@st.composite
def chains(draw, dim=None, max_joints=6):
    """A random chain (2D or 3D; revolute and prismatic mixed; random axes, lengths, base, tip)."""
    dim = draw(st.sampled_from([2, 3])) if dim is None else dim
    n = draw(st.integers(1, max_joints))
    joints = []
    for _ in range(n):
        length = draw(st.floats(0.0, 2.0, allow_nan=False))
        if draw(st.booleans()):
            axis = (0.0, 0.0, draw(st.sampled_from([-1.0, 1.0]))) if dim == 2 else draw(unit_vectors(3))
            joints.append(Joint.revolute(length, axis=axis))
        else:
            joints.append(Joint.prismatic(axis=draw(unit_vectors(dim)), length=length))
    base = draw(st.one_of(st.none(), rigid(dim)))
    tip = draw(st.one_of(st.none(), rigid(dim)))
    return Chain(joints, dim=dim, base=base, tip=tip)


@st.composite
def chain_and_q(draw, dim=None, batch=None):
    chain = draw(chains(dim))
    shape = (chain.n,) if batch is None else (draw(st.integers(1, batch)), chain.n)
    q = np.array(draw(st.lists(angles, min_size=int(np.prod(shape)), max_size=int(np.prod(shape))))).reshape(shape)
    return chain, q


def explicit_frames(chain, q):
    """World frames built independently with course.maths.transforms: base A_1(q1) ... A_n(qn) M0.

    Revolute: rotation about the axis, then the link along local x; prismatic: translation
    by t along the axis, then the link."""
    d = chain.dim
    T = chain.base.copy()
    frames = [T]
    for j, x in zip(chain.joints, q, strict=True):
        a = np.array(j.axis)
        if d == 2:
            move = rot2(a[2] * x) if j.is_revolute else trans2(*(x * a[:2]))
            link = trans2(j.length, 0)
        else:
            move = rot3(a, x) if j.is_revolute else trans3(*(x * a))
            link = trans3(j.length, 0, 0)
        T = compose(T, move, link)
        frames.append(T)
    frames[-1] = compose(T, chain.tip)
    return np.array(frames)


def rel_close(a, b, rtol=1e-6):
    scale = max(1.0, float(np.max(np.abs(b))))
    return np.allclose(a, b, rtol=rtol, atol=rtol * scale)


# -- forward kinematics ---------------------------------------------------------------------------


@FAST
@given(chain_and_q())
def test_frames_equal_the_explicit_matrix_product(cq):
    chain, q = cq
    F = chain.frames(q)
    assert F.shape == (chain.n + 1, chain.dim + 1, chain.dim + 1)
    assert np.allclose(F, explicit_frames(chain, q), atol=1e-10)


@FAST
@given(chain_and_q())
def test_joint_positions_and_end_point_are_the_frame_origins(cq):
    chain, q = cq
    d = chain.dim
    F = explicit_frames(chain, q)
    P = chain.joint_positions(q)
    assert P.shape == (chain.n + 1, d)
    assert np.allclose(P, F[:, :d, d], atol=1e-10)
    assert np.allclose(chain.end_point(q), F[-1, :d, d], atol=1e-10)


@FAST
@given(st.lists(st.floats(0.1, 2.0), min_size=1, max_size=8).flatmap(
    lambda ls: st.tuples(st.just(ls), st.lists(angles, min_size=len(ls), max_size=len(ls)))))
def test_planar_end_point_is_the_sum_of_rotated_links(lq):
    lengths, q = map(np.array, lq)
    theta = np.cumsum(q)
    expected = [np.sum(lengths * np.cos(theta)), np.sum(lengths * np.sin(theta))]
    arm = planar_chain(lengths)
    assert np.allclose(arm.end_point(q), expected, atol=1e-12)
    assert float(arm.end_angle(q)) == pytest.approx(theta[-1])


def test_planar_values_by_hand():
    arm = planar_chain([1.0, 2.0])
    assert np.allclose(arm.end_point([np.pi / 2, -np.pi / 2]), [2.0, 1.0])
    assert np.allclose(arm.joint_positions([np.pi, 0]), [[0, 0], [-1, 0], [-3, 0]])
    assert np.allclose(arm.jacobian([0, 0]), [[0, 0], [3, 2]])


def test_prismatic_joint_moves_along_its_axis_in_the_rotated_frame():
    arm = Chain([Joint.revolute(1.0), Joint.prismatic(axis=(0, 1))], dim=2)
    # after a quarter turn, local y is world -x
    assert np.allclose(arm.end_point([np.pi / 2, 0.5]), [-0.5, 1.0])
    assert np.allclose(arm.jacobian([np.pi / 2, 0.5])[:, 1], [-1.0, 0.0])


def test_base_and_tip_are_applied():
    base = compose(trans2(1, 1), rot2(np.pi / 2))
    arm = planar_chain([1.0], base=base, tip=[0.5, 0.0])
    assert np.allclose(arm.end_point([0.0]), [1.0, 2.5])
    assert np.allclose(arm.frames([0.0])[0], base)


def test_3d_values_by_hand():
    arm = Chain([Joint.revolute(1.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0))], dim=3)
    # second joint about y by +90 degrees turns local x into -z
    assert np.allclose(arm.end_point([0.0, np.pi / 2]), [1.0, 0.0, -1.0])
    assert np.allclose(arm.end_point([np.pi / 2, 0.0]), [0.0, 2.0, 0.0])


# -- Jacobians ------------------------------------------------------------------------------------


@FAST
@given(chain_and_q())
def test_jacobian_equals_central_differences(cq):
    chain, q = cq
    J = chain.jacobian(q)
    assert J.shape == (chain.dim, chain.n)
    assert rel_close(J, numerical_jacobian(chain.end_point, q))
    p, J2 = chain.end_point_and_jacobian(q)
    assert np.allclose(p, chain.end_point(q)) and np.allclose(J2, J)


@FAST
@given(chain_and_q(), st.data())
def test_jacobian_at_equals_central_differences_of_point_on_link(cq, data):
    chain, q = cq
    i = data.draw(st.integers(0, chain.n - 1))
    s = data.draw(st.floats(0.0, 1.0))
    J = chain.jacobian_at(q, i, s)
    assert J.shape == (chain.dim, chain.n)
    assert rel_close(J, numerical_jacobian(lambda x: chain.point_on_link(x, i, s), q))
    assert np.all(J[:, i + 1:] == 0.0)
    p, Jp = chain.point_and_jacobian_at(q, i, s)
    assert np.allclose(p, chain.point_on_link(q, i, s)) and np.allclose(Jp, J)
    # the point runs along the link, from joint i (s = 0) to the next joint or the end (s = 1)
    P = chain.joint_positions(q)
    assert np.allclose(p, (1 - s) * P[i] + s * P[i + 1], atol=1e-10)
    assert np.allclose(chain.jacobian_at(q, chain.n - 1, 1.0), chain.jacobian(q), atol=1e-10)


@FAST
@given(chain_and_q())
def test_jacobian_columns_are_the_lecture_formulas(cq):
    """Revolute column = world axis x (p_end - p_i); prismatic column = world axis."""
    chain, q = cq
    F = explicit_frames(chain, q)
    d = chain.dim
    end = F[-1, :d, d]
    J = chain.jacobian(q)
    for i, j in enumerate(chain.joints):
        a = np.array(j.axis)
        if d == 2:
            w = F[i, :2, :2] @ a[:2]
            col = a[2] * np.array([-(end - F[i, :2, 2])[1], (end - F[i, :2, 2])[0]]) if j.is_revolute else w
        else:
            w = F[i, :3, :3] @ a
            col = np.cross(w, end - F[i, :3, 3]) if j.is_revolute else w
        assert np.allclose(J[:, i], col, atol=1e-10)


@FAST
@given(chain_and_q(dim=2))
def test_angular_jacobian_2d_equals_differences_of_end_angle(cq):
    chain, q = cq
    Jw = chain.angular_jacobian(q)
    assert Jw.shape == (1, chain.n)
    assert rel_close(Jw, numerical_jacobian(lambda x: np.atleast_1d(chain.end_angle(x)), q))


@FAST
@given(chain_and_q(dim=3))
def test_angular_jacobian_3d_equals_differences_of_the_end_rotation(cq):
    chain, q = cq
    h = 1e-6
    R = chain.frames(q)[-1, :3, :3]
    Jw = chain.angular_jacobian(q)
    for k in range(chain.n):
        dq = np.zeros(chain.n)
        dq[k] = h
        dR = (chain.frames(q + dq)[-1, :3, :3] - chain.frames(q - dq)[-1, :3, :3]) / (2 * h)
        W = dR @ R.T  # skew(omega)
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        assert np.allclose(Jw[:, k], omega, atol=1e-6)


def test_numerical_jacobian_of_a_linear_map_is_its_matrix():
    A = np.array([[1.0, 2.0, 3.0], [-1.0, 0.5, 4.0]])
    assert np.allclose(numerical_jacobian(lambda x: A @ x, [0.3, -0.2, 1.0]), A)


# -- batches ------------------------------------------------------------------------------------------


@FAST
@given(chain_and_q(batch=4), st.data())
def test_batched_equals_per_configuration(cq, data):
    chain, Q = cq
    B, d, n = Q.shape[0], chain.dim, chain.n
    shapes = {
        "end_point": (B, d), "jacobian": (B, d, n), "frames": (B, n + 1, d + 1, d + 1),
        "joint_positions": (B, n + 1, d), "angular_jacobian": (B, 1 if d == 2 else 3, n),
    }
    if d == 2:
        shapes["end_angle"] = (B,)
    for name, shape in shapes.items():
        batched = getattr(chain, name)(Q)
        assert batched.shape == shape, name
        for b in range(B):
            assert np.allclose(batched[b], getattr(chain, name)(Q[b]), atol=1e-12), name
    i = data.draw(st.integers(0, n - 1))
    s = data.draw(st.floats(0.0, 1.0))
    P, JP = chain.point_on_link(Q, i, s), chain.jacobian_at(Q, i, s)
    p_end, J_end = chain.end_point_and_jacobian(Q)
    for b in range(B):
        assert np.allclose(P[b], chain.point_on_link(Q[b], i, s), atol=1e-12)
        assert np.allclose(JP[b], chain.jacobian_at(Q[b], i, s), atol=1e-12)
        assert np.allclose(p_end[b], chain.end_point(Q[b]), atol=1e-12)
        assert np.allclose(J_end[b], chain.jacobian(Q[b]), atol=1e-12)


def test_large_batch_of_a_planar_chain():
    rng = np.random.default_rng(0)
    arm = planar_chain([1.0, 0.5, 0.25])
    Q = rng.uniform(-np.pi, np.pi, size=(1000, 3))
    theta = np.cumsum(Q, axis=1)
    expected = np.stack([(arm.lengths * np.cos(theta)).sum(1), (arm.lengths * np.sin(theta)).sum(1)], axis=1)
    assert np.allclose(arm.end_point(Q), expected, atol=1e-12)
    assert arm.jacobian(Q).shape == (1000, 2, 3)


# -- inputs are never mutated; chains are immutable -----------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(chain_and_q(batch=3))
def test_inputs_are_never_mutated(cq):
    chain, Q = cq
    Q.setflags(write=False)  # any in-place write would raise
    Q0 = Q.copy()
    for q in (Q, Q[0], Q.tolist()):
        chain.end_point(q)
        chain.jacobian(q)
        chain.frames(q)
        chain.joint_positions(q)
        chain.angular_jacobian(q)
        chain.end_point_and_jacobian(q)
        chain.point_on_link(q, 0, 0.5)
        chain.jacobian_at(q, chain.n - 1, 0.5)
    assert np.array_equal(Q, Q0)


def test_results_do_not_alias_the_input_or_each_other():
    arm = planar_chain([1.0, 1.0])
    q = np.array([0.1, 0.2])
    p = arm.end_point(q)
    P = arm.joint_positions(q)
    p[0] = 99.0
    P[:] = 99.0
    assert np.array_equal(q, [0.1, 0.2])
    assert not np.allclose(arm.end_point(q), 99.0)


def test_base_and_tip_are_copied_and_read_only():
    base = trans2(1.0, 2.0)
    arm = planar_chain([1.0], base=base)
    base[0, 2] = 50.0  # changing the caller's array afterwards does not move the chain
    assert np.allclose(arm.end_point([0.0]), [2.0, 2.0])
    with pytest.raises(ValueError):
        arm.base[0, 2] = 3.0
    with pytest.raises(ValueError):
        arm.limits[0, 0] = 3.0
    with pytest.raises(AttributeError):
        arm.dim = 3


def test_joint_axis_is_normalised_and_immutable():
    j = Joint.revolute(1.0, axis=(0, 0, -3))
    assert j.axis == (0.0, 0.0, -1.0)
    assert Joint.prismatic(axis=(3, 4)).axis == (0.6, 0.8, 0.0)
    with pytest.raises(AttributeError):
        j.length = 2.0


def test_huge_and_tiny_axes_normalise_without_overflow():
    assert Joint.revolute(1.0, axis=[1e300, 1e300, 0]).axis == pytest.approx((2**-0.5, 2**-0.5, 0.0), rel=1e-15)
    assert Joint.prismatic(axis=[0, 1e-320, 0]).axis == (0.0, 1.0, 0.0)
    assert Joint.prismatic(axis=[1.7e308, -1.7e308, 1.7e308]).axis == pytest.approx((3**-0.5, -(3**-0.5), 3**-0.5))
    with pytest.raises(ValueError, match=r"axis must be a non-zero vector, got \[0.0, 0.0, 0.0\]"):
        Joint.revolute(1.0, axis=[0, 0, 0])


@pytest.mark.parametrize("limits", [(np.inf, np.inf), (-np.inf, -np.inf), (np.inf, -np.inf), (2.0, np.inf * -1)])
def test_limits_with_an_infinite_side_the_wrong_way_are_rejected(limits):
    # (inf, inf) used to be accepted, then ignored by every solver: an empty range at infinity
    with pytest.raises(ValueError, match=r"limits must have lo < inf and hi > -inf \(an open side is lo = -inf or "
                                         r"hi = inf\), got lo="):
        Joint.revolute(1.0, limits=limits)
    with pytest.raises(ValueError, match=r"limits\[1\] must have lo < inf and hi > -inf"):
        planar_chain([1.0, 1.0], limits=[(0, 1), limits])


def test_half_open_limits_are_kept():
    assert Joint.revolute(1.0, limits=(-np.inf, 0.5)).limits == (-np.inf, 0.5)
    assert Joint.prismatic(limits=(0.0, np.inf)).limits == (0.0, np.inf)


# -- description and limits -------------------------------------------------------------------------------


def test_description():
    arm = Chain([Joint.revolute(1.0, name="shoulder"), Joint.prismatic(axis=(1, 0)), Joint.revolute(0.5)], dim=2)
    assert arm.n == 3 and arm.dim == 2
    assert arm.names == ["shoulder", "t2", "q3"]
    assert arm.lengths.tolist() == [1.0, 0.0, 0.5]
    assert arm.revolute.tolist() == [True, False, True]
    assert np.all(np.isinf(arm.limits))
    assert planar_chain([1.0, 2.0], tip=[0.5, 0]).reach == pytest.approx(3.5)


def test_limits_forms_and_within_limits():
    arm = planar_chain([1, 1, 1], limits=(-1, 1))
    assert arm.limits.tolist() == [[-1, 1]] * 3
    arm = planar_chain([1, 1], limits=[(-1, 1), None])
    assert arm.limits[0].tolist() == [-1, 1] and np.all(np.isinf(arm.limits[1]))
    assert arm.within_limits([0.5, 100.0])
    assert not arm.within_limits([1.5, 0.0])
    assert arm.within_limits([1.05, 0.0], tol=0.1)
    assert arm.within_limits([[0.0, 0.0], [2.0, 0.0]]).tolist() == [True, False]
    narrowed = arm.with_limits([(0, 0.5), (-2, 2)])
    assert narrowed.limits.tolist() == [[0, 0.5], [-2, 2]]
    assert arm.limits[0].tolist() == [-1, 1]  # the original is unchanged
    assert np.allclose(narrowed.end_point([0.3, 0.4]), arm.end_point([0.3, 0.4]))


# -- bad input ------------------------------------------------------------------------------------------------

ARM = planar_chain([1.0, 1.0])
ARM3 = Chain([Joint.revolute(1.0, axis=(1, 0, 0)), Joint.prismatic(axis=(0, 1, 0))], dim=3)


@pytest.mark.parametrize(
    "call, match",
    [
        # joints
        (lambda: Joint.revolute(1.0, axis=(0, 0, 0)), "axis"),
        (lambda: Joint.prismatic(axis=(0, 0)), "axis"),
        (lambda: Joint.revolute(1.0, axis=(1, 0, 0, 0)), "axis"),
        (lambda: Joint.revolute(1.0, axis=(np.nan, 0, 1)), "axis"),
        (lambda: Joint.revolute(-1.0), "length"),
        (lambda: Joint.revolute(np.inf), "length"),
        (lambda: Joint.revolute(1.0, limits=(1, -1)), "limits"),
        (lambda: Joint.revolute(1.0, limits=(np.nan, 1)), "limits"),
        (lambda: Joint.revolute(1.0, limits=(1, 2, 3)), "limits"),
        (lambda: Joint("ball", (0, 0, 1)), "kind"),
        # chains
        (lambda: Chain([Joint.revolute()], dim=4), "dim"),
        (lambda: Chain([], dim=2), "joints"),
        (lambda: Chain([Joint.revolute(axis=(1, 0, 0))], dim=2), r"joints\[0\]"),
        (lambda: Chain([Joint.revolute(), Joint.prismatic(axis=(0, 0, 1))], dim=2), r"joints\[1\]"),
        (lambda: Chain([Joint.revolute()], dim=2, base=np.eye(4)), "base"),
        (lambda: Chain([Joint.revolute()], dim=2, base=2 * np.eye(3)), "base"),
        (lambda: Chain([Joint.revolute()], dim=2, base=np.diag([1.0, -1.0, 1.0])), "base"),
        (lambda: Chain([Joint.revolute()], dim=3, tip=np.eye(3)), "tip"),
        (lambda: Chain([Joint.revolute()], dim=2, tip=[np.nan, 0]), "tip"),
        (lambda: Chain([Joint.revolute()], dim=2, tip=[[1, 0, 0], [0, 1, 0], [1, 0, 1]]), "tip"),
        (lambda: planar_chain([1.0, -1.0]), "lengths"),
        (lambda: planar_chain([1.0, 0.0]), "lengths"),
        (lambda: planar_chain([]), "lengths"),
        (lambda: planar_chain([[1.0, 1.0]]), "lengths"),
        (lambda: planar_chain([1.0, np.nan]), "lengths"),
        (lambda: planar_chain([1.0, 1.0], limits=[(0, 1)] * 3), "limits"),
        (lambda: planar_chain([1.0, 1.0], limits=[(0, 1), (2, 1)]), r"limits\[1\]"),
        (lambda: ARM.with_limits([(0, 1), (1, 0)]), r"limits\[1\]"),
        # joint parameters
        (lambda: ARM.end_point([0.0]), "q"),
        (lambda: ARM.end_point([0.0, 0.0, 0.0]), "q"),
        (lambda: ARM.end_point(np.zeros((2, 2, 2))), "q"),
        (lambda: ARM.end_point([0.0, np.nan]), "q"),
        (lambda: ARM.jacobian([np.inf, 0.0]), "q"),
        (lambda: ARM.jacobian(np.array([[0.0, 0.0], [np.nan, 0.0]])), "q"),
        (lambda: ARM.frames([0.0]), "q"),
        (lambda: ARM.joint_positions([0.0, 0.0, 1.0]), "q"),
        (lambda: ARM3.end_point([0.0, np.nan]), "q"),
        (lambda: ARM3.jacobian([0.0]), "q"),
        (lambda: ARM.within_limits([0.0]), "q"),
        (lambda: ARM3.end_angle([0.0, 0.0]), "2D"),
        # links
        (lambda: ARM.point_on_link([0, 0], 2, 0.5), "i"),
        (lambda: ARM.point_on_link([0, 0], -1, 0.5), "i"),
        (lambda: ARM.jacobian_at([0, 0], 0.5, 0.5), "i"),
        (lambda: ARM.jacobian_at([0, 0], 0, 1.5), "s"),
        (lambda: ARM.point_on_link([0, 0], 0, np.nan), "s"),
        (lambda: ARM.point_on_link([0, np.nan], 0, 0.5), "q"),
        # finite differences
        (lambda: numerical_jacobian(ARM.end_point, [0, 0], h=0.0), "h"),
        (lambda: numerical_jacobian(ARM.end_point, [[0, 0]]), "q"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_joints_that_are_not_joints_raise_type_error():
    with pytest.raises(TypeError, match=r"joints\[1\]"):
        Chain([Joint.revolute(), "elbow"], dim=2)
    with pytest.raises(TypeError, match="q"):
        ARM.end_point(["a", "b"])


# -- numbers at the edges (issue 27): magnitudes beyond MAX_MAGNITUDE are refused, never a NaN end point ------
@pytest.mark.filterwarnings("ignore:overflow encountered in dot:RuntimeWarning")  # the fast path's check
@pytest.mark.parametrize("q", [[1.7e308] * 2, [1e301, 0.0], [-(10**400), 0.0], np.array([[0.0, 0.0], [0.0, 1.7e308]])])
def test_joint_values_too_large_are_a_value_error_naming_q(q):
    for f in (ARM.end_point, ARM.frames, ARM.jacobian, ARM.joint_positions, ARM3.end_point, ARM3.frames):
        with pytest.raises(ValueError, match="q must"):
            f(q)


@pytest.mark.filterwarnings("ignore:overflow encountered in dot:RuntimeWarning")
def test_the_largest_joint_values_and_lengths_give_finite_kinematics():
    big = planar_chain([MAX_MAGNITUDE] * 3)
    q = np.array([MAX_MAGNITUDE, -MAX_MAGNITUDE, 0.5])
    for value in (big.end_point(q), big.jacobian(q), big.frames(q), big.joint_positions([q, q])):
        assert np.isfinite(value).all()


@pytest.mark.parametrize("call, match", [
    (lambda: planar_chain([1.7e308, 1.0]), "lengths must have entries of magnitude <= 1e"),
    (lambda: Joint.revolute(1e301), "length"),
    (lambda: planar_chain([1.0], base=[1e301, 0.0]), "base"),
    (lambda: planar_chain([1.0], tip=[0.0, 1e301]), "tip"),
    (lambda: Joint.revolute(10**400), "too large for a float"),
    (lambda: Joint.revolute(1.0, limits=(0, 10**400)), "limits"),
    (lambda: ARM.with_limits(0.5), "limits"),
    (lambda: ARM.within_limits([0.0, 0.0], tol=-1.0), "tol"),
    (lambda: ARM.within_limits([0.0, 0.0], tol=np.nan), "tol"),
    (lambda: Chain([Joint.revolute()], dim=np.array([2, 3])), "dim"),
    (lambda: numerical_jacobian(ARM.end_point, []), "q"),
    (lambda: numerical_jacobian(lambda q: q * np.nan, [0.0, 0.0]), "f"),
])
def test_numbers_at_the_edges_raise_value_error_naming_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_non_sequences_of_joints_raise_type_error():
    with pytest.raises(TypeError, match="joints"):
        Chain(None, dim=2)
    with pytest.raises(TypeError, match="f must be a function"):
        numerical_jacobian(None, [0.0])


def test_one_pair_of_limits_is_for_every_joint_even_with_two_joints():
    assert planar_chain([1.0, 1.0], limits=(-1, 1)).limits.tolist() == [[-1.0, 1.0], [-1.0, 1.0]]
    assert planar_chain([1.0, 1.0], limits=[(-1, 1), None]).limits.tolist() == [[-1.0, 1.0], [-np.inf, np.inf]]


def test_the_size_of_a_chain_adds_its_lengths_and_offsets():
    assert planar_chain([1.0, 2.0], base=[3.0, 4.0], tip=[0.0, 1.0]).size == pytest.approx(9.0)
