"""One loop: solve is solve_many on a batch of one, so they agree, on any chain, method and target.

The property test draws random chains (planar and 3D, with and without limits), a method of
METHODS, an option (none, link=, orientation=, q_pref=/weights=) and targets inside, on and
outside the reach, and checks that solve and solve_many give the same reason and the same q
(to 1e-9) for batches of 1 and of 100. It holds because every phase computes one pose with
the same operations as a row of a batch; the kernel tests below check that, form by form.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from course import Chain, Joint, planar_chain
from course.kinematics import loop, solvers, steps
from course.kinematics.solvers import METHODS, solve, solve_many
from course.maths.linalg import _svd2, sym2_eig

MAX_ITER = 50  # a short cap keeps the test fast; max_iter is then one of the reasons compared


def random_chain(rng, dim, limits):
    n = int(rng.integers(2, 6 if dim == 2 else 4))
    if dim == 2:
        lim = np.stack([-rng.uniform(0.3, 2.5, n), rng.uniform(0.3, 2.5, n)], axis=1) if limits else None
        return planar_chain(rng.uniform(0.2, 1.0, n), limits=lim)
    joints = [Joint.revolute(rng.uniform(0.2, 0.8), axis=rng.normal(size=3),
                             limits=(-rng.uniform(0.5, 2.5), rng.uniform(0.5, 2.5)) if limits else None)
              for _ in range(n)]
    if rng.random() < 0.5:
        joints.append(Joint.prismatic(axis=rng.normal(size=3), limits=(0.0, 0.3) if limits else None))
    return Chain(joints, dim=3)


@st.composite
def problems(draw, method, B):
    """A chain, B starts and targets, and the keyword arguments of one solve problem.

    A batch of one has its target inside, on or outside the reach; a larger batch mixes all three.
    Hypothesis's first example is its simplest (a planar chain, no option): a batch of 100 draws
    its chain kind from the seed as well, so that its one example may be anything.
    """
    m = METHODS[method]
    options = ["none", "link"] + (["orientation"] if m.orientation else []) + (["preference"] if m.preference else [])
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed + len(method))
    choose = (lambda values: draw(st.sampled_from(values))) if B == 1 else (lambda values: values[
        rng.integers(len(values))])
    dim = 2 if method == "fabrik" else choose([2, 3])
    limits = choose([False, True])
    option = choose(options)
    max_step = choose([solvers.DEFAULT_MAX_STEP, None, 0.3])
    where = choose(["inside", "on", "outside"]) if B == 1 else "mixed"
    chain = random_chain(rng, dim, limits)
    lo, hi = chain.limits.T
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    q0 = rng.uniform(lo, hi, (B, chain.n))
    Q = rng.uniform(lo, hi, (B, chain.n))
    kwargs = {"max_step": max_step}
    if option == "link":
        kwargs["link"] = (int(rng.integers(chain.n)), float(rng.choice([0.0, 1.0, rng.uniform()])))
    elif option == "preference":
        kwargs["q_pref"] = rng.uniform(-0.5, 0.5, chain.n)
        kwargs["weights"] = rng.uniform(0.0, 1.0, chain.n)
    elif option == "orientation":
        R = chain.frames(Q)[:, -1]
        kwargs["orientation"] = np.arctan2(R[:, 1, 0], R[:, 0, 0]) if dim == 2 else R[:, :3, :3]
        kwargs["orientation_weight"] = float(rng.uniform(0.2, 1.0))
    link = kwargs.get("link")
    targets = chain.end_point(Q) if link is None else chain.point_on_link(Q, *link)
    _, r_max = loop._reach(chain, link, limits)
    if not np.isfinite(r_max):  # an unlimited prismatic joint: the reach is the link lengths
        r_max = chain.reach
    u = rng.normal(size=(B, dim))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    kinds = np.full(B, where) if B == 1 else rng.choice(["inside", "on", "outside"], B)
    factor = np.where(kinds == "on", 1.0, rng.uniform(1.05, 2.0, B))[:, None]
    targets = np.where((kinds == "inside")[:, None], targets, chain.base[:dim, dim] + u * r_max * factor)
    return chain, targets, q0, kwargs


def one(kwargs, b):
    """The keyword arguments of row b alone."""
    out = dict(kwargs)
    if "orientation" in out:
        out["orientation"] = out["orientation"][b]
    return out


def check_agreement(chain, targets, q0, kwargs, method):
    out = solve_many(chain, targets, q0, method=method, max_iter=MAX_ITER, **kwargs)
    for b in range(len(targets)):
        res = solve(chain, targets[b], q0[b], method=method, max_iter=MAX_ITER, record_history=False,
                    **one(kwargs, b))
        assert res.reason == out.reason[b], (b, res.reason, out.reason[b])
        np.testing.assert_allclose(res.q, out.q[b], rtol=0, atol=1e-9)
        assert res.error == pytest.approx(out.error[b], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("method", list(METHODS))
@settings(max_examples=8, deadline=None, derandomize=True)
@given(data=st.data())
def test_solve_and_solve_many_agree_on_a_batch_of_one(method, data):
    check_agreement(*data.draw(problems(method, 1)), method)


@pytest.mark.parametrize("method", list(METHODS))
@settings(max_examples=1, deadline=None, derandomize=True)
@given(data=st.data())
def test_solve_and_solve_many_agree_on_a_batch_of_100(method, data):
    """Targets inside, on and outside the reach in one batch: rows that finish early leave it."""
    check_agreement(*data.draw(problems(method, 100)), method)


# --- each scalar fast path against its vector form ---------------------------------------------------------
RNG = np.random.default_rng(20261215)


@pytest.mark.parametrize("step", [steps.pinv_step, steps.dls_step, steps.transpose_step, steps.sdls_step])
@pytest.mark.parametrize("m,n", [(2, 1), (2, 2), (2, 7), (2, 20), (3, 4), (6, 7)])
def test_a_step_on_one_jacobian_is_its_row_of_a_batch(step, m, n):
    J = RNG.normal(size=(40, m, n))
    J[::4, :, 0] = 0.0  # locked joints
    J[1::4, 1] = 1e-5 * J[1::4, 0] + 1e-9  # nearly singular: the truncation and the damping at work
    E = RNG.normal(size=(40, m))
    L, s = step(J, E, want_sv=True)
    for i in range(40):
        Li, si = step(J[i], E[i], want_sv=True)
        np.testing.assert_array_equal(Li, L[i])
        np.testing.assert_array_equal(si, s[i])


def test_sym2_eig_on_floats_is_its_element_of_arrays_and_is_right():
    a, b, c = RNG.normal(size=(3, 500))
    a, c = a * a, c * c
    a[:50], b[:50], c[:50] = 1.0, 0.0, 1.0  # multiples of I
    arrays = sym2_eig(a, b, c)
    for i in range(500):
        floats = sym2_eig(float(a[i]), float(b[i]), float(c[i]))
        assert [float(v) for v in floats] == [float(v[i]) for v in arrays]
    l1, l2, x, y = arrays
    A = np.stack([np.stack([a, b], -1), np.stack([b, c], -1)], -2)
    np.testing.assert_allclose(np.stack([l2, l1], -1), np.linalg.eigvalsh(A), atol=1e-12)
    v = np.stack([x, y], -1)
    np.testing.assert_allclose(np.einsum("bij,bj->bi", A, v), l1[:, None] * v, atol=1e-12)
    np.testing.assert_allclose(np.hypot(x, y), 1.0)


@pytest.mark.parametrize("n", [1, 2, 5, 30])
def test_svd_of_2_rows_matches_numpy(n):
    J = RNG.normal(size=(20, 2, n))
    J[0] = 0.0
    J[1, 1] = 3.0 * J[1, 0]  # rank one
    U, s, Vt = _svd2(J)
    # from the eigenvalues of J J^T: a small singular value is known to about sqrt(eps) s_0
    k = min(2, n)  # (for n = 1 the second singular value is 0)
    np.testing.assert_allclose(s[:, :k], np.linalg.svd(J, compute_uv=False), atol=1e-7 * np.abs(J).max())
    keep = s > 1e-9
    np.testing.assert_allclose(np.einsum("bik,bk,bkn->bin", U, s * keep, Vt * keep[..., None]), J, atol=1e-12)
    np.testing.assert_allclose(U @ np.swapaxes(U, -1, -2), np.broadcast_to(np.eye(2), (20, 2, 2)), atol=1e-12)
    for i in range(20):
        for got, want in zip(_svd2(J[i]), (U[i], s[i], Vt[i]), strict=True):
            np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("link", [None, (2, 0.5), (0, 1.0)])
@pytest.mark.parametrize("limits", [False, True])
def test_planar_ccd_on_complex_numbers_is_its_vector_form(link, limits):
    arm = Chain([Joint.revolute(0.6), Joint.revolute(0.5, axis=(0, 0, -1), limits=(-1.0, 1.2)),
                 Joint.revolute(0.4, limits=(-2.0, 0.5)), Joint.revolute(0.3)], dim=2, base=[0.1, -0.2])
    Q = np.clip(RNG.uniform(-2, 2, (30, 4)), arm.limits[:, 0], arm.limits[:, 1])
    T = RNG.uniform(-1.5, 1.5, (30, 2))
    problem = loop._Problem(arm, T, link, None, 1.0, limits)
    vector = steps.ccd_sweep(problem, Q, None, max_step=solvers.DEFAULT_MAX_STEP, limits=limits)
    for i in range(30):
        one_problem = loop._Problem(arm, T[i : i + 1], link, None, 1.0, limits)
        np.testing.assert_array_equal(steps.ccd_sweep(one_problem, Q[i : i + 1], None, max_step=solvers.DEFAULT_MAX_STEP,
                                                  limits=limits)[0], vector[i])


def test_the_loop_phases_on_one_pose_are_their_rows_of_a_batch():
    L, L_prev = RNG.normal(size=(2, 50, 5)) * 0.03
    L_prev[::2] = -L[::2]  # reversals: the trust region halves those caps
    cap = RNG.uniform(0.01, 0.05, 50)
    Lb, capb = loop._trust_region(L, L_prev, cap, 0.04)
    for i in range(50):
        Li, capi = loop._trust_region(L[i], L_prev[i], float(cap[i]), 0.04)
        np.testing.assert_array_equal(Li, Lb[i])
        assert float(capi) == capb[i]
        np.testing.assert_array_equal(steps._clamp(L[i], float(cap[i])), steps._clamp(L, cap)[i])
    E = RNG.normal(size=(50, 3))
    assert [loop._norms(e) for e in E] == loop._norms(E).tolist()


@pytest.mark.parametrize("kind", ["planar", "link", "orientation", "3d", "3d orientation"])
def test_a_problem_evaluates_one_pose_as_its_row_of_a_batch(kind):
    spatial = Chain([Joint.revolute(0.5, axis=(0, 0, 1)), Joint.revolute(0.4, axis=(0, 1, 0)),
                     Joint.prismatic(axis=(1, 0, 0)), Joint.revolute(0.3, axis=(1, 0, 1))], dim=3)
    arm = spatial if kind.startswith("3d") else planar_chain([0.5, 0.4, 0.3, 0.2])
    Q = RNG.uniform(-2, 2, (20, 4))
    T = RNG.uniform(-1, 1, (20, arm.dim))
    orientation = None
    if kind.endswith("orientation"):
        R = arm.frames(RNG.uniform(-2, 2, (20, 4)))[:, -1]
        orientation = np.arctan2(R[:, 1, 0], R[:, 0, 0]) if arm.dim == 2 else R[:, :3, :3]
    link = (2, 0.3) if kind == "link" else None
    batch = loop._Problem(arm, T, link, orientation, 0.7, True).evaluate(Q)
    for i in range(20):
        single = loop._Problem(arm, T[i : i + 1], link, None if orientation is None else orientation[i : i + 1], 0.7,
                            True)
        E, J = single.evaluate(Q[i])
        np.testing.assert_array_equal(E, batch[0][i])
        np.testing.assert_array_equal(J, batch[1][i])
