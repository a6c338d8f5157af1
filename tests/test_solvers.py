"""course.kinematics.solvers: the shared IK loop and its methods, checked on random chains and random reachable targets.

Reachable targets are drawn as f(q) of random angles; success means |f(q) - target| < tol = 1e-6.
Success-rate thresholds are per method (pinv and dls: >= 99.5 % within their default caps,
METHODS[...].max_iter = 1000 iterations each).
"""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from course import Chain, Joint, planar_chain
from course.kinematics.loop import REASONS
from course.kinematics.solvers import METHODS, BatchResult, IKResult, Step, solve, solve_many
from course.kinematics.steps import dls_step, pinv_step, sdls_step, transpose_step
from course.maths.linalg import pinv

ALL = ["pinv", "dls", "sdls", "transpose", "ccd", "fabrik"]
TOL = 1e-6


def random_planar(rng, n_min=2, n_max=8, limits=False):
    n = int(rng.integers(n_min, n_max + 1))
    lengths = rng.uniform(0.2, 1.0, n)
    if not limits:
        return planar_chain(lengths)
    lo = -rng.uniform(0.3, 2.5, n)
    hi = rng.uniform(0.3, 2.5, n)
    return planar_chain(lengths, limits=np.stack([lo, hi], axis=1))


def random_problems(rng, chain, B):
    lo, hi = chain.limits.T
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    targets = chain.end_point(rng.uniform(lo, hi, (B, chain.n)))
    q0 = rng.uniform(lo, hi, (B, chain.n))
    return targets, q0


def spatial_arm():
    return Chain(
        [
            Joint.revolute(0.0, axis=(0, 0, 1)),
            Joint.revolute(0.5, axis=(0, 1, 0)),
            Joint.revolute(0.4, axis=(0, 1, 0)),
            Joint.revolute(0.3, axis=(1, 0, 0)),
            Joint.prismatic(axis=(1, 0, 0), limits=(0.0, 0.2)),
        ],
        dim=3,
    )


# --- success rates ------------------------------------------------------------------------------
@pytest.mark.parametrize("method,chains,per_chain,rate", [
    ("pinv", 40, 25, 0.995), ("dls", 40, 25, 0.995), ("sdls", 40, 25, 0.99),
    ("transpose", 12, 10, 0.9), ("ccd", 12, 10, 0.9), ("fabrik", 20, 10, 0.9),
])
def test_success_rate_on_random_reachable_targets(method, chains, per_chain, rate):
    rng = np.random.default_rng(1000 + len(method))
    ok = total = 0
    for _ in range(chains):
        chain = random_planar(rng)
        targets, q0 = random_problems(rng, chain, per_chain)
        out = solve_many(chain, targets, q0, method=method, tol=TOL)
        # success means what it says: the end point is on the target
        reached = np.linalg.norm(chain.end_point(out.q) - targets, axis=1) < TOL
        assert np.array_equal(reached, out.success)
        assert np.all(out.iterations <= METHODS[method].max_iter)
        ok += reached.sum()
        total += per_chain
    assert ok / total >= rate, f"{method}: {ok}/{total}"


@pytest.mark.parametrize("method", ["pinv", "dls"])
def test_single_solves_succeed_with_the_lecture_clamp(method):
    rng = np.random.default_rng(5)
    results = []
    for _ in range(60):
        chain = random_planar(rng)
        (t,), (q0,) = random_problems(rng, chain, 1)
        res = solve(chain, t, q0, method=method)
        results.append(res.success)
        if res.success:
            assert np.linalg.norm(chain.end_point(res.q) - t) < TOL
            assert res.reason == "converged" and res.error < TOL
            steps = np.array([h.step for h in res.history])
            assert np.abs(steps).max() <= np.deg2rad(2) + 1e-12  # "garder pas < 2 degres"
    assert np.mean(results) >= 59 / 60


def test_3d_chain_with_a_prismatic_joint():
    arm = spatial_arm()
    rng = np.random.default_rng(9)
    for method in ["pinv", "dls", "sdls", "ccd"]:
        ok = 0
        for _ in range(8):
            qt = np.append(rng.uniform(-2, 2, 4), rng.uniform(0, 0.2))
            q0 = np.append(rng.uniform(-2, 2, 4), 0.1)
            res = solve(arm, arm.end_point(qt), q0, method=method, record_history=False)
            ok += res.success
            assert arm.within_limits(res.q)
        assert ok >= 7, method


# --- joint limits ---------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ALL)
def test_limits_are_never_violated(method):
    rng = np.random.default_rng(77)
    ok = total = 0
    for _ in range(6):
        chain = random_planar(rng, 3, 6, limits=True)
        targets, q0 = random_problems(rng, chain, 6)
        for t, q in zip(targets, q0, strict=True):
            res = solve(chain, t, q, method=method, max_iter=300)
            assert chain.within_limits(res.q)
            for h in res.history:
                assert chain.within_limits(h.q), (method, h.q, chain.limits)
                for i in h.clamped:  # a clamped joint was held still or moved toward one of its limits
                    before = h.q[i] - h.step[i]
                    gap_before = np.abs(before - chain.limits[i]).min()
                    assert h.step[i] == 0.0 or np.abs(h.q[i] - chain.limits[i]).min() < gap_before
            ok += res.success
            total += 1
        out = solve_many(chain, targets, q0, method=method, max_iter=300)
        assert np.all(chain.within_limits(out.q))
    assert ok / total >= 0.6  # local methods can be trapped by limits; most still succeed


def test_limits_are_reached_when_the_target_needs_it():
    chain = planar_chain([1.0, 1.0], limits=[(-np.pi, np.pi), (0.0, 1.0)])
    target = chain.end_point([0.3, 1.0])  # the elbow exactly on its upper limit
    res = solve(chain, target, [0.0, 0.2], method="pinv")
    assert res.success and res.q[1] <= 1.0
    np.testing.assert_allclose(res.q, [0.3, 1.0], atol=1e-5)
    assert any(1 in h.clamped for h in res.history)


def test_limit_locks_the_joint_and_re_solves():
    """The lecture's rule: the column of a joint that would leave is zeroed, J+ recomputed."""
    chain = planar_chain([1.0, 1.0], limits=[(-np.pi, np.pi), (0.5, 0.5 + 1e-9)])
    res = solve(chain, chain.end_point([1.2, 0.5]), [0.0, 0.5], method="pinv")
    # the elbow cannot move: every step leaves it alone, the shoulder does the work
    assert all(abs(h.step[1]) <= 1e-9 for h in res.history)
    assert res.success


def test_q0_outside_limits_is_an_error():
    chain = planar_chain([1.0, 1.0], limits=[(-1, 1), (0, 2)])
    with pytest.raises(ValueError, match="q0"):
        solve(chain, [1.0, 1.0], [0.0, -0.5])
    with pytest.raises(ValueError, match="q0"):
        solve_many(chain, [[1.0, 1.0]], [[0.0, 3.0]])
    res = solve(chain, [1.0, 1.0], [0.0, -0.5], limits=False)  # allowed when limits are off
    assert res.success


# --- null-space preference --------------------------------------------------------------------------
def test_preference_pulls_toward_q_pref_and_still_reaches():
    rng = np.random.default_rng(3)
    chain = planar_chain([0.3] * 6)  # redundant: 6 joints for 2 coordinates
    q_pref = np.zeros(6)
    closer = 0
    for _ in range(25):
        t = chain.end_point(rng.uniform(-1, 1, 6))
        q0 = rng.uniform(-1, 1, 6)
        plain = solve(chain, t, q0, record_history=False)
        pref = solve(chain, t, q0, q_pref=q_pref, record_history=False)
        assert plain.success and pref.success
        closer += np.linalg.norm(pref.q - q_pref) < np.linalg.norm(plain.q - q_pref) - 1e-3
    assert closer >= 23


def test_preference_moves_in_the_null_space_and_toward_q_pref():
    chain = planar_chain([0.3] * 5)
    q0 = np.array([0.4, -0.3, 0.5, 0.2, -0.6])
    t = chain.end_point(q0) + [1e-3, 0.0]
    q_pref = np.zeros(5)
    res = solve(chain, t, q0, q_pref=q_pref, weights=0.5, tol=1e-9)
    first = res.history[1]
    assert np.linalg.norm(first.q - q_pref) < np.linalg.norm(q0 - q_pref)
    assert res.success and np.linalg.norm(chain.end_point(res.q) - t) < 1e-9
    # the first step is the lecture's L = J+ E + (J+ J - I) C, C_i = w_i (Q_i - Qpref_i), clamped
    w = np.array([1.0, 0.5, 2.0, 1.0, 0.0])
    t = chain.end_point(q0) + [0.02, 0.01]
    r0 = solve(chain, t, q0, q_pref=q_pref, weights=w, max_iter=1, tol=1e-12)
    J = chain.jacobian(q0)
    E = t - chain.end_point(q0)
    C = w * (q0 - q_pref)
    want = pinv(J) @ E + (pinv(J) @ J - np.eye(5)) @ C
    scale = min(1.0, np.deg2rad(2) / np.abs(want).max())
    np.testing.assert_allclose(r0.history[1].step, scale * want, atol=1e-12)
    assert C @ want < 0  # it leans toward q_pref


def test_preference_options_are_checked():
    chain = planar_chain([1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="q_pref"):
        solve(chain, [1.0, 1.0], [0.1, 0.1, 0.1], q_pref=[0.0, 0.0])
    with pytest.raises(ValueError, match="weights"):
        solve(chain, [1.0, 1.0], [0.1, 0.1, 0.1], weights=[1, 1, 1])
    with pytest.raises(ValueError, match="weights"):
        solve(chain, [1.0, 1.0], [0.1, 0.1, 0.1], q_pref=[0, 0, 0], weights=[1, -1, 1])
    with pytest.raises(ValueError, match="q_pref"):
        solve(chain, [1.0, 1.0], [0.1, 0.1, 0.1], method="ccd", q_pref=[0, 0, 0])


# --- targets out of reach ---------------------------------------------------------------------------
@pytest.mark.parametrize("method", ALL)
def test_target_out_of_reach_stretches_the_arm_toward_it(method):
    rng = np.random.default_rng(11)
    for _ in range(4):
        chain = random_planar(rng, 2, 6)
        angle = rng.uniform(-np.pi, np.pi)
        dist = chain.reach * rng.uniform(1.05, 2.0)
        t = dist * np.array([np.cos(angle), np.sin(angle)])
        q0 = rng.uniform(-np.pi, np.pi, chain.n)
        res = solve(chain, t, q0, method=method)
        assert not res.success
        assert res.reason == "out_of_reach"
        assert np.all(np.isfinite(res.q))
        assert abs(res.error - (dist - chain.reach)) < 1e-4
        end = chain.end_point(res.q)
        np.testing.assert_allclose(end / np.linalg.norm(end), t / dist, atol=1e-3)  # pointing at it
        # no oscillation: the error never goes up
        assert np.all(np.diff(res.errors) <= 0.0)


def test_out_of_reach_in_a_batch():
    chain = planar_chain([0.5, 0.5])
    out = solve_many(chain, [[2.0, 0.0], [0.0, 0.5], [0.0, -3.0]], [0.3, 0.3], method="dls")
    assert out.success.tolist() == [False, True, False]
    assert out.reason.tolist() == ["out_of_reach", "converged", "out_of_reach"]
    np.testing.assert_allclose(out.error[[0, 2]], [1.0, 2.0], atol=1e-4)


def test_stalled_when_the_truncated_pseudo_inverse_drops_the_needed_direction():
    """A target 3e-4 from the base of a folded 2-link arm: the unfolding direction has s_1 < rcond s_0."""
    arm = planar_chain([0.5, 0.5])
    t, q0 = [-0.00025872, -0.00015525], [0.8150629, 2.86132226]
    res = solve(arm, t, q0)  # rcond = 1e-3, the lecture's truncation
    assert (res.success, res.reason) == (False, "stalled")
    assert np.all(np.diff(res.errors) <= 0.0)
    assert solve(arm, t, q0, rcond=1e-5).success  # keep that direction: it converges
    assert solve(arm, t, q0, method="dls").success  # damping instead of truncation


# --- singular starts -------------------------------------------------------------------------------
def test_singular_start_gives_exactly_zero_lecture_steps():
    chain = planar_chain([0.5, 0.3, 0.2])
    q0 = np.zeros(3)  # stretched along x
    t = np.array([0.6, 0.0])  # inside reach, along the arm
    p, J = chain.end_point_and_jacobian(q0)
    E = t - p
    assert np.all(pinv_step(J, E)[0] == 0.0)
    assert np.all(transpose_step(J, E)[0] == 0.0)
    assert np.all(dls_step(J, E)[0] == 0.0)
    assert np.all(pinv(J) @ E == 0.0)


@pytest.mark.parametrize("method", ALL)
def test_singular_start_does_not_stall(method):
    # the target further than |l1 - l2| along the arm makes the stretched pose a saddle where every
    # single joint moved alone increases the error (e.g. [1, 1] with the target at 1.5)
    cases = [([0.5, 0.3, 0.2], 0.6), ([1.0, 1.0], 0.5), ([0.25] * 4, -0.3), ([1.0, 1.0], 1.5),
             ([1.0, 1.0, 1.0], 2.5), ([0.2] * 5, 0.9)]
    for lengths, r in cases:
        chain = planar_chain(lengths)
        res = solve(chain, [r, 0.0], np.zeros(chain.n), method=method)
        assert res.success, (method, lengths, res.reason)
        # the way out is a perturbation of the free joints, recorded as a step
        assert np.any(res.history[1].step != 0.0)


def test_singular_start_with_solve_many():
    chain = planar_chain([0.5, 0.3, 0.2])
    out = solve_many(chain, [[0.6, 0.0], [0.3, 0.0], [0.5, 0.5]], np.zeros(3), method="pinv")
    assert out.success.all()


# --- link pulling, orientation ---------------------------------------------------------------------
@pytest.mark.parametrize("method", ALL)
def test_pulling_a_point_of_a_link(method):
    rng = np.random.default_rng(21)
    chain = planar_chain([0.4, 0.3, 0.3, 0.2])
    for i, s in [(1, 0.5), (2, 1.0), (0, 0.7), (3, 0.3)]:
        qt = rng.uniform(-1, 1, 4)
        t = chain.point_on_link(qt, i, s)
        q0 = rng.uniform(-1, 1, 4)
        res = solve(chain, t, q0, method=method, link=(i, s))
        assert res.success, (method, i, s, res.reason)
        np.testing.assert_allclose(chain.point_on_link(res.q, i, s), t, atol=TOL)
        np.testing.assert_array_equal(res.q[i + 1 :], q0[i + 1 :])  # later joints do not move


def test_link_is_checked():
    chain = planar_chain([1.0, 1.0])
    with pytest.raises(ValueError, match="link"):
        solve(chain, [1.0, 0.0], [0.0, 0.0], link=(2, 0.5))
    with pytest.raises(ValueError, match="link"):
        solve(chain, [1.0, 0.0], [0.0, 0.0], link=(0, 1.5))


@pytest.mark.parametrize("method", ["pinv", "dls", "sdls"])
def test_end_orientation_in_2d(method):
    rng = np.random.default_rng(4)
    chain = planar_chain([0.4, 0.3, 0.3, 0.2])
    for _ in range(10):
        qt = rng.uniform(-1.5, 1.5, 4)
        t, phi = chain.end_point(qt), float(chain.end_angle(qt)) + 2 * np.pi  # any turn of the angle
        res = solve(chain, t, rng.uniform(-1.5, 1.5, 4), method=method, orientation=phi)
        assert res.success
        np.testing.assert_allclose(chain.end_point(res.q), t, atol=TOL)
        err = (chain.end_angle(res.q) - phi + np.pi) % (2 * np.pi) - np.pi
        assert abs(err) < TOL


@pytest.mark.parametrize("method", ["pinv", "dls"])
def test_end_orientation_in_3d(method):
    rng = np.random.default_rng(6)
    arm = spatial_arm()
    for _ in range(5):
        qt = np.append(rng.uniform(-1.5, 1.5, 4), rng.uniform(0, 0.2))
        F = arm.frames(qt)[-1]
        q0 = np.append(qt[:4] + rng.uniform(-0.5, 0.5, 4), 0.1)
        res = solve(arm, F[:3, 3], q0, method=method, orientation=F[:3, :3], orientation_weight=0.5)
        assert res.success, res.reason
        np.testing.assert_allclose(arm.frames(res.q)[-1][:3, :3], F[:3, :3], atol=1e-5)


def test_orientation_is_checked():
    chain = planar_chain([1.0, 1.0])
    with pytest.raises(ValueError, match="orientation"):
        solve(chain, [1.0, 0.0], [0.1, 0.1], orientation=[0.1, 0.2])
    with pytest.raises(ValueError, match="orientation"):
        solve(chain, [1.0, 0.0], [0.1, 0.1], method="ccd", orientation=0.3)
    with pytest.raises(ValueError, match="orientation"):
        solve(spatial_arm(), [0.5, 0.0, 0.5], np.zeros(5), orientation=np.ones((3, 3)))


# --- batched = per target --------------------------------------------------------------------------
@pytest.mark.parametrize("method", ALL)
def test_solve_many_equals_solve_per_target(method):
    """One loop: each row of a batch is exactly what solve gives it (see test_solvers_agreement for the property)."""
    rng = np.random.default_rng(31)
    chain = planar_chain([0.5, 0.3, 0.2, 0.2])
    targets, q0 = random_problems(rng, chain, 30)
    out = solve_many(chain, targets, q0, method=method, max_iter=400)
    assert isinstance(out, BatchResult) and out.q.shape == (30, 4) and len(out) == 30
    for b in range(30):
        res = solve(chain, targets[b], q0[b], method=method, max_iter=400, record_history=False)
        assert (res.success, res.reason, res.iterations, res.error) == \
            (out.success[b], out.reason[b], out.iterations[b], out.error[b])
        np.testing.assert_array_equal(out.q[b], res.q)


def test_solve_many_broadcasts_one_start_and_preference():
    chain = planar_chain([0.3] * 5)
    rng = np.random.default_rng(2)
    targets, _ = random_problems(rng, chain, 8)
    q0 = np.full(5, 0.2)
    q_pref = np.full(5, 0.3)
    out = solve_many(chain, targets, q0, method="dls", q_pref=q_pref)
    assert out.success.all()
    for b in (0, 5):
        res = solve(chain, targets[b], q0, method="dls", q_pref=q_pref)
        np.testing.assert_allclose(out.q[b], res.q, atol=1e-8)


def test_solve_many_is_vectorised():
    """Rows share the loop: the iteration count of the batch is that of its slowest row, not the sum."""
    calls = []
    chain = planar_chain([0.5, 0.5])
    original = chain._jacobian_columns  # the kinematics kernel the loop evaluates

    def counting(q, *args):
        calls.append(np.shape(q))
        return original(q, *args)

    object.__setattr__(chain, "_jacobian_columns", counting)
    rng = np.random.default_rng(8)
    targets, q0 = random_problems(rng, chain, 50)
    out = solve_many(chain, targets, q0, method="dls")
    assert out.success.all()
    assert len(calls) <= 3 * out.iterations.max() + 10
    assert calls[0] == (50, 2)


# --- results and bad input ---------------------------------------------------------------------------
def test_result_records():
    chain = planar_chain([1.0, 1.0])
    res = solve(chain, [0.5, 1.2], [0.2, 0.3])
    assert isinstance(res, IKResult) and res.reason in REASONS
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.success = False
    assert len(res.history) == res.iterations + 1
    h0 = res.history[0]
    assert isinstance(h0, Step) and np.all(h0.step == 0.0)
    np.testing.assert_array_equal(h0.q, [0.2, 0.3])
    assert h0.error == pytest.approx(np.linalg.norm(np.array([0.5, 1.2]) - chain.end_point([0.2, 0.3])))
    assert res.history[-1].error == res.error
    for a, b in zip(res.history[:-1], res.history[1:], strict=True):
        np.testing.assert_allclose(a.q + b.step, b.q, atol=1e-15)
    assert res.history[1].singular_values.shape == (2,)
    assert res.errors.shape == (res.iterations + 1,)
    quiet = solve(chain, [0.5, 1.2], [0.2, 0.3], record_history=False)
    assert quiet.history == () and quiet.iterations == res.iterations
    np.testing.assert_array_equal(quiet.q, res.q)


def test_max_iter_reason_and_zero_iterations():
    chain = planar_chain([1.0, 1.0])
    res = solve(chain, [0.0, 1.5], [1.0, 1.0], max_iter=3)
    assert (res.success, res.reason, res.iterations) == (False, "max_iter", 3)
    res = solve(chain, [0.0, 1.5], [1.0, 1.0], max_iter=0)
    assert res.iterations == 0 and res.reason == "max_iter" and len(res.history) == 1
    res = solve(chain, chain.end_point([1.0, 1.0]), [1.0, 1.0], max_iter=0)
    assert res.success and res.reason == "converged"


def test_methods_table():
    assert {"pinv", "transpose", "ccd", "dls", "sdls", "fabrik"} <= set(METHODS)
    for name, m in METHODS.items():
        assert m.name == name
        assert isinstance(m.description, str) and m.description and "\n" not in m.description
        assert m.__doc__ == m.description
        assert m.max_iter > 0
    res = METHODS["dls"](planar_chain([1.0, 1.0]), [0.5, 1.2], [0.2, 0.3])
    assert res.success


@pytest.mark.parametrize("kwargs,name", [
    ({"target": [np.nan, 0.0]}, "target"),
    ({"target": [1.0, 0.0, 0.0]}, "target"),
    ({"target": [np.inf, 0.0]}, "target"),
    ({"q0": [0.0]}, "q0"),
    ({"q0": [0.0, np.nan]}, "q0"),
    ({"method": "newton"}, "pinv"),
    ({"tol": -1e-6}, "tol"),
    ({"tol": 0.0}, "tol"),
    ({"max_step": -0.1}, "max_step"),
    ({"max_iter": -1}, "max_iter"),
    ({"rcond": -1.0}, "rcond"),
])
def test_bad_input_raises_value_error_naming_the_argument(kwargs, name):
    chain = planar_chain([1.0, 1.0])
    args = {"target": [1.0, 0.5], "q0": [0.1, 0.2]}
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        solve(chain, args.pop("target"), args.pop("q0"), **args)


def test_unknown_method_lists_the_known_ones():
    with pytest.raises(ValueError) as info:
        solve(planar_chain([1.0]), [1.0, 0.0], [0.0], method="magic")
    for name in ALL:
        assert name in str(info.value)


def test_bad_batch_input():
    chain = planar_chain([1.0, 1.0])
    with pytest.raises(ValueError, match="targets"):
        solve_many(chain, [[1.0, np.nan]], [0.0, 0.0])
    with pytest.raises(ValueError, match="targets"):
        solve_many(chain, [1.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="q0"):
        solve_many(chain, [[1.0, 0.0], [0.0, 1.0]], np.zeros((3, 2)))
    with pytest.raises(TypeError, match="damping"):
        solve(chain, [1.0, 0.0], [0.0, 0.0], method="pinv", damping=0.1)
    with pytest.raises(TypeError, match="chain"):
        solve("arm", [1.0, 0.0], [0.0, 0.0])


def test_inputs_are_not_mutated():
    chain = planar_chain([1.0, 1.0])
    t = np.array([0.5, 1.0])
    q0 = np.array([0.1, 0.2])
    solve(chain, t, q0)
    solve_many(chain, t[None], q0)
    np.testing.assert_array_equal(q0, [0.1, 0.2])
    np.testing.assert_array_equal(t, [0.5, 1.0])


def test_fabrik_needs_a_planar_revolute_chain():
    with pytest.raises(ValueError, match="fabrik"):
        solve(spatial_arm(), [0.5, 0.0, 0.5], np.zeros(5), method="fabrik")


# --- the steps on their own ---------------------------------------------------------------------------
def test_steps_agree_with_their_formulas():
    rng = np.random.default_rng(12)
    for m in (2, 3):
        for n in (2, 4, 7):
            J = rng.normal(size=(m, n))
            E = rng.normal(size=m)
            np.testing.assert_allclose(pinv_step(J, E)[0], pinv(J) @ E, atol=1e-10)
            lam2 = 0.5 * E @ E + 1e-6
            want = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(m), E)
            np.testing.assert_allclose(dls_step(J, E)[0], want, atol=1e-10)
            g = J.T @ E
            alpha = (E @ (J @ g)) / ((J @ g) @ (J @ g))
            np.testing.assert_allclose(transpose_step(J, E)[0], alpha * g, atol=1e-10)
            # small E on a well-conditioned J: SDLS is the plain pseudo-inverse step
            e = 1e-3 * E
            if np.linalg.cond(J) < 10:
                np.testing.assert_allclose(sdls_step(J, e)[0], pinv(J, rcond=0) @ e, atol=1e-10)
            # batched steps = per-row steps
            Jb = rng.normal(size=(5, m, n))
            Eb = rng.normal(size=(5, m))
            for step in (pinv_step, dls_step, transpose_step, sdls_step):
                Lb = step(Jb, Eb)[0]
                for i in range(5):
                    np.testing.assert_allclose(Lb[i], step(Jb[i], Eb[i])[0], atol=1e-10)


def test_sdls_damps_a_near_singular_direction():
    J = np.array([[1.0, 1.0], [0.0, 1e-6]])
    E = np.array([0.0, 1.0])
    assert np.abs(pinv(J, rcond=0) @ E).max() > 1e5
    assert np.abs(sdls_step(J, E)[0]).max() <= np.pi / 4 + 1e-12


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.lists(st.floats(0.1, 1.0), min_size=2, max_size=7), st.integers(0, 2**32 - 1))
def test_property_dls_reaches_fk_of_random_angles(lengths, seed):
    chain = planar_chain(lengths)
    rng = np.random.default_rng(seed)
    t = chain.end_point(rng.uniform(-np.pi, np.pi, chain.n))
    q0 = rng.uniform(-np.pi, np.pi, chain.n)
    res = solve(chain, t, q0, method="dls", record_history=False)
    assert res.success, res.reason
    assert np.linalg.norm(chain.end_point(res.q) - t) < TOL
