"""course.maths.linalg: the teaching SVD against numpy, the truncated pseudo-inverse, the null-space projector."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from course.maths.linalg import null_space_projector, null_space_step, pinv, pinv_solve, svd

RNG = np.random.default_rng(20261214)


def _check_svd(A, atol=1e-10):
    U, s, Vt = svd(A)
    m, n = A.shape
    k = min(m, n)
    assert U.shape == (m, k) and s.shape == (k,) and Vt.shape == (k, n)
    scale = max(1.0, np.abs(A).max())
    np.testing.assert_allclose(U @ np.diag(s) @ Vt, A, atol=atol * scale)
    np.testing.assert_allclose(U.T @ U, np.eye(k), atol=1e-9)
    np.testing.assert_allclose(Vt @ Vt.T, np.eye(k), atol=1e-9)
    assert np.all(s >= 0)
    assert np.all(np.diff(s) <= 1e-12 * scale), "singular values must be sorted descending"
    np.testing.assert_allclose(s, np.linalg.svd(A, compute_uv=False), atol=atol * scale)
    return U, s, Vt


@pytest.mark.parametrize("shape", [(1, 1), (3, 3), (6, 3), (9, 2), (2, 7), (3, 8), (1, 5), (5, 1), (2, 50)])
def test_svd_matches_numpy_on_random_matrices(shape):
    for _ in range(5):
        _check_svd(RNG.normal(size=shape))


@pytest.mark.parametrize("shape,rank", [((5, 4), 2), ((4, 6), 1), ((6, 6), 3), ((3, 3), 0)])
def test_svd_rank_deficient(shape, rank):
    m, n = shape
    A = RNG.normal(size=(m, rank)) @ RNG.normal(size=(rank, n)) if rank else np.zeros(shape)
    U, s, Vt = _check_svd(A)
    assert np.sum(s > 1e-10) == rank  # rank = number of non-zero singular values
    assert np.allclose(s[rank:], 0.0, atol=1e-10)


@pytest.mark.parametrize("cond", [1e3, 1e8, 1e12])
def test_svd_ill_conditioned(cond):
    Q1, _ = np.linalg.qr(RNG.normal(size=(6, 4)))
    Q2, _ = np.linalg.qr(RNG.normal(size=(4, 4)))
    s_true = np.logspace(0, -np.log10(cond), 4)
    A = Q1 @ np.diag(s_true) @ Q2.T
    U, s, Vt = _check_svd(A, atol=1e-12)
    np.testing.assert_allclose(s, s_true, rtol=1e-3, atol=1e-14)


def test_svd_of_a_planar_jacobian_at_a_singular_pose():
    J = np.array([[0.0, 0.0, 0.0], [3.0, 2.0, 1.0]])  # stretched 3-link arm along x
    U, s, Vt = _check_svd(J)
    assert s[1] == 0.0
    np.testing.assert_allclose(np.abs(U[:, 0]), [0.0, 1.0])


@settings(max_examples=60, deadline=None, derandomize=True)
@given(arrays(np.float64, st.tuples(st.integers(1, 6), st.integers(1, 6)),
              elements=st.floats(-10, 10, allow_nan=False, allow_subnormal=False)))
def test_svd_property_reconstruction_and_orthogonality(A):
    _check_svd(A, atol=1e-9)


def test_svd_rounding_noise_columns_are_zero_singular_values_with_orthonormal_u():
    """Found by hypothesis: a column the sweeps left alone as negligible (norm ~1e-14, pure rounding) was kept as a
    singular value, its U column noise, not orthogonal to the others."""
    A = np.array([[0.0, -1.0, 0.0, 0.0, 0.0, 0.0], [2.75, 0.0, 0.0, -0.25, -4.25, 0.0], [0.0] * 6,
                  [-9.75, 0.0, 1.0, 2.5, 0.0, 0.0], [0.0] * 6, [0.0, 0.0, -2.5, 0.0, 0.0, 0.0]])
    U, s, Vt = _check_svd(A, atol=1e-9)
    assert s[-2:].tolist() == [0.0, 0.0]
    rng = np.random.default_rng(0)
    for _ in range(2000):  # sparse, rank-deficient matrices with zero rows: where the noise columns appear
        m, n = rng.integers(1, 7, 2)
        A = np.round(rng.uniform(-10, 10, (m, n)) * 4) / 4
        A[rng.random((m, n)) < 0.6] = 0
        A[rng.random(m) < 0.4] = 0
        _check_svd(A, atol=1e-9)


def test_svd_rejects_bad_input():
    with pytest.raises(ValueError, match="A must be a matrix"):
        svd(np.ones(3))
    with pytest.raises(ValueError, match="finite"):
        svd([[1.0, np.nan]])


# --- pinv ------------------------------------------------------------------------------------
@pytest.mark.parametrize("shape", [(2, 5), (3, 3), (6, 2), (2, 2), (3, 7)])
def test_pinv_penrose_conditions_full_rank(shape):
    for _ in range(5):
        A = RNG.normal(size=shape)
        P = pinv(A)
        assert P.shape == shape[::-1]
        np.testing.assert_allclose(A @ P @ A, A, atol=1e-10)
        np.testing.assert_allclose(P @ A @ P, P, atol=1e-10)
        np.testing.assert_allclose((A @ P).T, A @ P, atol=1e-10)
        np.testing.assert_allclose((P @ A).T, P @ A, atol=1e-10)
        np.testing.assert_allclose(P, np.linalg.pinv(A), atol=1e-10)


def test_pinv_truncates_below_rcond_times_s0():
    U, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    V, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    A = U @ np.diag([2.0, 1e-2, 1e-4]) @ V.T
    want = V @ np.diag([0.5, 100.0, 0.0]) @ U.T  # 1e-4 < 1e-3 * 2: dropped; 1e-2 kept
    np.testing.assert_allclose(pinv(A, rcond=1e-3), want, atol=1e-8)
    np.testing.assert_allclose(pinv(A, rcond=0.0), np.linalg.pinv(A, rcond=0.0), rtol=1e-6)
    np.testing.assert_allclose(pinv(A, rcond=0.1), V[:, :1] @ U[:, :1].T * 0.5, atol=1e-10)


def test_pinv_matches_the_teaching_svd():
    for shape in [(2, 6), (5, 3)]:
        A = RNG.normal(size=shape)
        U, s, Vt = svd(A)
        keep = s >= 1e-3 * s[0]
        s_inv = np.where(keep, 1.0 / s, 0.0)
        np.testing.assert_allclose(pinv(A), Vt.T @ np.diag(s_inv) @ U.T, atol=1e-10)


def test_pinv_least_squares_for_tall_matrices():
    A = RNG.normal(size=(8, 3))
    b = RNG.normal(size=8)
    x = pinv(A) @ b
    np.testing.assert_allclose(x, np.linalg.lstsq(A, b, rcond=None)[0], atol=1e-10)
    for _ in range(20):  # any other x is no better
        y = x + RNG.normal(scale=0.1, size=3)
        assert np.linalg.norm(A @ y - b) >= np.linalg.norm(A @ x - b) - 1e-12


def test_pinv_minimum_norm_for_wide_matrices():
    A = RNG.normal(size=(2, 6))  # like a planar Jacobian of 6 joints
    b = RNG.normal(size=2)
    x = pinv(A) @ b
    np.testing.assert_allclose(A @ x, b, atol=1e-10)  # a solution...
    N = np.eye(6) - pinv(A) @ A
    for _ in range(20):  # ...of minimum norm among all solutions x + (null vector)
        y = x + N @ RNG.normal(size=6)
        np.testing.assert_allclose(A @ y, b, atol=1e-10)
        assert np.linalg.norm(y) >= np.linalg.norm(x) - 1e-12


def test_pinv_rank_deficient_and_zero():
    A = np.outer([1.0, 2.0], [1.0, 0.0, -1.0])
    P = pinv(A)
    np.testing.assert_allclose(A @ P @ A, A, atol=1e-12)
    np.testing.assert_allclose(P @ A @ P, P, atol=1e-12)
    assert np.all(pinv(np.zeros((2, 3))) == 0.0)


def test_pinv_on_a_stack():
    A = RNG.normal(size=(4, 2, 5))
    P = pinv(A)
    assert P.shape == (4, 5, 2)
    for i in range(4):
        np.testing.assert_allclose(P[i], pinv(A[i]), atol=1e-12)


def test_pinv_rejects_bad_input():
    with pytest.raises(ValueError, match="rcond"):
        pinv(np.eye(2), rcond=-1)
    with pytest.raises(ValueError, match="finite"):
        pinv([[np.inf, 0.0]])


# --- null-space projector -------------------------------------------------------------------------
def test_null_space_projector_annihilates_and_has_the_lecture_sign():
    for n in (2, 3, 5, 8):
        J = RNG.normal(size=(2, n))
        N = null_space_projector(J)
        np.testing.assert_allclose(N, pinv(J) @ J - np.eye(n), atol=1e-12)
        for _ in range(10):
            C = RNG.normal(size=n)
            np.testing.assert_allclose(J @ N @ C, 0.0, atol=1e-10)  # J (J+J - I) C = 0
            assert C @ N @ C <= 1e-12  # minus a projector: N C points against C
        P = -N  # the orthogonal projector onto the null space
        np.testing.assert_allclose(P @ P, P, atol=1e-10)
        np.testing.assert_allclose(P, P.T, atol=1e-12)
        assert round(np.trace(P)) == n - 2


def test_null_space_projector_with_a_given_pinv_and_checks_its_shape():
    J = RNG.normal(size=(2, 4))
    Jp = pinv(J)
    np.testing.assert_allclose(null_space_projector(J, Jp), null_space_projector(J), atol=1e-12)
    with pytest.raises(ValueError, match="J_pinv"):
        null_space_projector(J, np.zeros((2, 4)))


def test_null_space_projector_is_zero_for_a_full_rank_square_jacobian():
    J = RNG.normal(size=(3, 3))
    np.testing.assert_allclose(null_space_projector(J), 0.0, atol=1e-10)


# --- the kernels the solvers use: A+ b and (J+ J - I) C without forming the matrices --------------------------
@pytest.mark.parametrize("shape", [(2, 1), (2, 3), (2, 7), (3, 5), (6, 4)])
def test_pinv_solve_is_pinv_times_b_with_the_same_truncation(shape):
    for rcond in (1e-3, 0.0, 0.1):
        A = RNG.normal(size=(10,) + shape)
        A[:3, 1] = A[:3, 0] + 1e-4 * RNG.normal(size=(3, shape[1]))  # s_1 ~ 1e-4 s_0: cut by 1e-3, not by 0
        b = RNG.normal(size=(10, shape[0]))
        x = pinv_solve(A, b, rcond)
        # (the 2 x n closed form works on A A^T: with s_1 = 1e-4 s_0 kept, it is good to about 1e-8 / 1e-4^2)
        np.testing.assert_allclose(x, np.einsum("bnm,bm->bn", pinv(A, rcond), b), rtol=1e-5, atol=1e-8)
        for i in range(10):
            np.testing.assert_allclose(pinv_solve(A[i], b[i], rcond), x[i], atol=1e-12)


def test_null_space_step_is_the_projector_times_c():
    for n in (2, 3, 6):
        J = RNG.normal(size=(5, 2, n))
        C = RNG.normal(size=(5, n))
        step = null_space_step(J, C)
        np.testing.assert_allclose(step, np.einsum("bij,bj->bi", null_space_projector(J), C), atol=1e-10)
        np.testing.assert_allclose(np.einsum("bmn,bn->bm", J, step), 0.0, atol=1e-10)  # J (J+ J - I) C = 0


def test_pinv_solve_and_null_space_step_check_their_input():
    with pytest.raises(ValueError, match="b must have shape"):
        pinv_solve(np.eye(2), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="rcond"):
        pinv_solve(np.eye(2), [1.0, 2.0], rcond=-1.0)
    with pytest.raises(ValueError, match="C must have shape"):
        null_space_step(np.ones((2, 3)), [1.0, 2.0])
    with pytest.raises(TypeError, match="b must be real"):
        pinv_solve(np.eye(2), [1.0, 2.0j])


@pytest.mark.parametrize("kwargs,match", [
    ({"max_sweeps": -1}, "max_sweeps"), ({"max_sweeps": 0}, "max_sweeps"), ({"max_sweeps": 2.5}, "max_sweeps"),
    ({"max_sweeps": True}, "max_sweeps"), ({"tol": np.inf}, "tol"), ({"tol": np.nan}, "tol"), ({"tol": 0.0}, "tol"),
    ({"tol": 1.0}, "tol"), ({"tol": -1e-9}, "tol"),
])
def test_svd_checks_its_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        svd([[1.0, 2.0], [3.0, 4.0]], **kwargs)


def test_svd_says_when_it_did_not_converge_instead_of_returning_wrong_values():
    A = np.array([[1.0, 2.0], [3.0, 4.0]])
    with pytest.raises(np.linalg.LinAlgError, match="max_sweeps=1"):
        svd(A, max_sweeps=1)  # one sweep rotates; only a second one can confirm
    np.testing.assert_allclose(svd(A, max_sweeps=2)[1], np.linalg.svd(A, compute_uv=False), rtol=1e-12)
    assert issubclass(np.linalg.LinAlgError, ValueError)


def test_svd_of_repeated_columns_converges():
    """Columns that become zero at the precision of A count as orthogonal (rank-deficient matrices)."""
    _check_svd(np.ones((4, 5)))
    _check_svd(np.outer([1.0, 2.0, 3.0], [1.0, 1.0, 1.0, 1.0]))


@pytest.mark.parametrize("f", [svd, pinv, null_space_projector])
def test_complex_matrices_are_a_type_error(f):
    with pytest.raises(TypeError, match="real"):
        f(np.array([[1.0, 2.0j], [3.0, 4.0]]))


# -- extreme scales: the matrices are divided by a power of two first, and the results scaled back ---------
SCALES = [1e-300, 1e-200, 1e-170, 1e-150, 1e-100, 1e-50, 1.0, 1e50, 1e100, 1e150, 1e155, 1e200, 1e300]


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("shape", [(2, 3), (3, 4), (4, 2), (3, 3)])
def test_svd_and_pseudo_inverse_hold_at_any_scale(shape, scale):
    """Unscaled, the sweeps square the entries: singular values [0, 0] past 1e154 or below 1e-160 (issue 27)."""
    A = RNG.normal(size=shape)
    B = A * scale
    U, s, Vt = svd(B)
    np.testing.assert_allclose(s, np.linalg.svd(B, compute_uv=False), rtol=1e-9)
    np.testing.assert_allclose(s / scale, np.linalg.svd(A, compute_uv=False), rtol=1e-9)
    np.testing.assert_allclose(U @ np.diag(s) @ Vt, B, rtol=0, atol=1e-12 * np.abs(B).max())
    np.testing.assert_allclose(pinv(B) * scale, pinv(A), rtol=1e-9, atol=1e-12 * np.abs(pinv(A)).max())
    np.testing.assert_allclose(pinv(B), np.linalg.pinv(B, rtol=1e-3), rtol=1e-9, atol=1e-12 * np.abs(pinv(B)).max())
    b, C = RNG.normal(size=shape[0]), RNG.normal(size=shape[1])
    for b_scale in (1.0, scale):
        x = pinv_solve(B, b * b_scale)
        np.testing.assert_allclose(x, pinv(B) @ (b * b_scale), rtol=1e-9, atol=1e-12 * np.abs(x).max())
    np.testing.assert_allclose(null_space_step(B, C), null_space_projector(A) @ C, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(null_space_step(B, C * scale) / scale, null_space_projector(B) @ C, rtol=1e-9,
                               atol=1e-12)


def test_scaled_stacks_scale_each_matrix_by_its_own_size():
    A = RNG.normal(size=(3, 2, 4)) * np.array([1e-200, 1.0, 1e200])[:, None, None]
    b = RNG.normal(size=(3, 2)) * np.array([1e-200, 1.0, 1e200])[:, None]  # A+ b is about 1
    C = RNG.normal(size=(3, 4)) * np.array([1e200, 1.0, 1e-200])[:, None]
    for k in range(3):
        np.testing.assert_allclose(pinv(A)[k], pinv(A[k]), rtol=1e-12)
        np.testing.assert_allclose(pinv_solve(A, b)[k], pinv_solve(A[k], b[k]), rtol=1e-12)
        np.testing.assert_allclose(null_space_step(A, C)[k], null_space_step(A[k], C[k]), rtol=1e-12, atol=1e-300)


def test_results_too_large_for_a_float_are_a_value_error_naming_the_argument():
    tiny = np.array([[1e-310, 0.0], [0.0, 1e-310]])  # its pseudo-inverse has entries 1e310
    with pytest.raises(ValueError, match=r"pinv\(A\) overflows"):
        pinv(tiny, rcond=0)
    with pytest.raises(ValueError, match=r"pinv_solve\(A, b\) overflows"):
        pinv_solve(tiny, [1.0, 1.0], rcond=0)
    with pytest.raises(ValueError, match="J_pinv"):
        null_space_projector([[1e300, 1e300]], J_pinv=[[1e308], [1e308]])


def test_mismatched_shapes_name_both_arguments():
    with pytest.raises(ValueError, match=r"b must have shape \(1,\) \(one entry per row of A, of shape \(1, 3\)"):
        pinv_solve(np.ones((1, 3)), [1.0, 2.0])
    with pytest.raises(ValueError, match=r"C must have shape \(2,\) \(one entry per column of J"):
        null_space_step(np.ones((3, 2)), [1.0, 2.0, 3.0])


@pytest.mark.parametrize("value", [10**400, -(10**400), [[10**400, 0], [0, 1]]])
def test_integers_too_large_for_a_float_are_a_value_error(value):
    with pytest.raises(ValueError, match="too large for a float"):
        svd(value if np.ndim(value) == 2 else [[value, 0.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="rcond"):
        pinv(np.eye(2), rcond=10**400)
