"""course.kinematics.solvers: the loop's rules (stalls, slow progress, bounds on every method), the reasons it
gives and what they prove, thresholds relative to the problem's scale, and the inputs it refuses."""

import pickle
import warnings

import numpy as np
import pytest

from course import Chain, Joint, planar_chain
from course.kinematics.loop import NOISE_RTOL, REASONS
from course.kinematics.solvers import METHODS, solve, solve_many

ALL = list(METHODS)


def corner_arm():
    """Chapter 07's arm: limits on the elbow and the wrist."""
    return planar_chain([1.0, 0.8, 0.6], limits=[None, (0.0, np.pi), (-np.pi / 2, np.pi / 2)])


# --- the slow-progress rule ------------------------------------------------------------------------------
# pinv with 1e-4 rad steps toward a target 0.5 away: steady progress of about 0.4 % per 20 iterations.
SLOW = dict(target=[1.2, 0.9], q0=[0.3, 0.4], max_step=1e-4, max_iter=300)


def slow_solve(**kwargs):
    return solve(planar_chain([1.0, 1.0]), SLOW["target"], SLOW["q0"], max_step=SLOW["max_step"],
                 max_iter=SLOW["max_iter"], **kwargs)


@pytest.mark.parametrize("patience", [20, 7, 1])
def test_slow_progress_rule_fires_after_patience_iterations(patience):
    """Less than progress_rtol of progress over `patience` iterations is a stall: without probes, the solve
    stops right there. This fails if the rule stops firing (the solve would run to max_iter)."""
    res = slow_solve(patience=patience, progress_rtol=0.01, max_perturbations=0)
    assert (res.reason, res.iterations) == ("stalled", patience)
    assert res.errors[-1] > (1 - 0.01) * res.errors[0]  # it was indeed slow
    out = solve_many(planar_chain([1.0, 1.0]), [SLOW["target"]] * 2, SLOW["q0"], max_step=SLOW["max_step"],
                     max_iter=SLOW["max_iter"], patience=patience, progress_rtol=0.01, max_perturbations=0)
    assert out.reason.tolist() == ["stalled"] * 2 and out.iterations.tolist() == [patience] * 2


def test_slow_progress_rule_lets_steady_progress_run():
    """With the default progress_rtol (1e-6 over 20 iterations) the same steady descent is not slow."""
    res = slow_solve()
    assert (res.reason, res.iterations) == ("max_iter", SLOW["max_iter"])
    assert np.all(np.diff(res.errors) < 0)


def test_slow_progress_windows_restart_when_progress_is_made():
    """Progress in one window does not count for the next: the rule fires in the first slow window."""
    arm = planar_chain([1.0, 1.0])
    # fast steps first (the lecture's 2 degrees) until the error is small, then the slow tail of the
    # clamp-free transpose method near a singular target on the reach
    res = solve(arm, [2.0, 0.0], [0.4, 0.3], method="transpose", patience=10, progress_rtol=0.05,
                max_perturbations=0, max_iter=5000)
    errors = res.errors
    k = res.iterations
    assert res.reason == "stalled" and k % 10 == 0 and k < 5000
    assert errors[k] > 0.95 * errors[k - 10]  # the window that fired was slow
    for start in range(0, k - 10, 10):  # every earlier window made its 5 %
        assert errors[start + 10] <= 0.95 * errors[start]


def test_patience_and_progress_rtol_change_the_solve():
    """The keywords do something: a demanding rule stops a solve that the defaults let converge."""
    arm = planar_chain([1.0, 1.0, 1.0])
    default = solve(arm, [1.5, 1.0], [0.3, 0.3, 0.3])
    strict = solve(arm, [1.5, 1.0], [0.3, 0.3, 0.3], patience=3, progress_rtol=0.999)
    assert default.reason == "converged"
    assert strict.iterations != default.iterations
    assert not np.allclose(strict.q, default.q)


@pytest.mark.parametrize("name,value", [("patience", 0), ("patience", 1.5), ("progress_rtol", -0.1),
                                        ("progress_rtol", 2.0), ("progress_rtol", np.nan),
                                        ("max_perturbations", -1), ("max_halvings", True),
                                        ("perturbation", 0.0), ("minimum_rtol", -1.0)])
def test_loop_keywords_are_checked(name, value):
    with pytest.raises(ValueError, match=name):
        solve(planar_chain([1.0, 1.0]), [1.0, 0.5], [0.1, 0.2], **{name: value})


# --- no progress beyond rounding -------------------------------------------------------------------------
def test_a_step_lost_in_rounding_is_a_stall_at_any_scale():
    """A zero step (stretched arm, target inward along it) is caught by the relative no-progress rule, for a
    chain in micrometres as for one in kilometres, and the probes get the solve out."""
    for scale in (1e-6, 1.0, 1e3):
        arm = planar_chain(scale * np.array([0.5, 0.3, 0.2]))
        res = solve(arm, [0.6 * scale, 0.0], np.zeros(3), tol=1e-6 * scale)
        assert res.success, scale
        assert np.any(res.history[1].step != 0.0)  # the first recorded step is the move to a probe


def test_noise_rtol_is_far_below_any_real_progress():
    assert 0 < NOISE_RTOL <= 1e-10


# --- every method is bounded -------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ALL)
def test_every_method_stops_on_its_own_without_a_cap(method):
    """Out of reach, cornered by limits, or stuck at a saddle: the stall rules end the solve long before a
    huge max_iter, with a reason."""
    arm = corner_arm()
    cases = [(planar_chain([0.5, 0.5]), [3.0, 1.0], [0.2, 0.3]), (arm, [-1.0, 0.6], np.deg2rad([-50, 5, 80])),
             (arm, [4.0, -1.0], np.deg2rad([-50, 5, 80]))]
    for chain, t, q0 in cases:
        res = solve(chain, t, q0, method=method, max_iter=10**6, record_history=False)
        assert res.reason in ("out_of_reach", "local_minimum", "stalled", "converged"), res.reason
        assert res.iterations < METHODS[method].max_iter, (method, t, res.iterations)


def test_fabrik_pulling_a_link_with_a_flat_error_stops():
    """The case of issue 13: a flat error from the start ran 100,000 iterations in solve. Now both solve and
    solve_many stop at once: the target is beyond the pulled point's reach."""
    arm = planar_chain([0.39918552580432637, 0.4426674880377129, 0.8661727681270499, 0.4424542572650502,
                        0.7895940252267162])
    link = (1, 0.03603674350042674)
    q0 = np.array([-0.7507440179411611, -1.3406416648994102, -2.40617901347002, 1.4531982412012665,
                   -3.0094976727924356])
    t = np.array([-5.635968833170334, -10.075951745249323])
    res = solve(arm, t, q0, method="fabrik", link=link, max_iter=100_000)
    out = solve_many(arm, t[None], q0, method="fabrik", link=link, max_iter=100_000)
    assert res.reason == out.reason[0] == "out_of_reach"
    assert res.iterations == out.iterations[0] < 20


# --- reasons ---------------------------------------------------------------------------------------------
def test_reasons_are_documented():
    assert set(REASONS) == {"converged", "max_iter", "out_of_reach", "local_minimum", "stalled"}
    doc = solve.__doc__
    for name in REASONS:
        assert f'"{name}"' in doc


def test_local_minimum_is_a_minimum_from_this_start_only():
    """Chapter 07's cornered arm: the limits trap the solver; another start reaches the same target."""
    arm = corner_arm()
    stuck = solve(arm, [-1.0, 0.6], np.deg2rad([-50.0, 5.0, 80.0]))
    other = solve(arm, [-1.0, 0.6], np.deg2rad([60.0, 90.0, 30.0]))
    assert (stuck.success, stuck.reason) == (False, "local_minimum")
    assert (other.success, other.reason) == (True, "converged")


@pytest.mark.parametrize("method", ALL)
def test_out_of_reach_inside_the_hole_of_a_revolute_chain(method):
    """A long link folded back over a short one cannot bring the end closer to the base than 1.0 - 0.3."""
    arm = planar_chain([1.0, 0.3])
    res = solve(arm, [0.1, 0.1], [0.5, 0.5], method=method)
    assert res.reason == "out_of_reach"
    assert abs(res.error - (0.7 - np.hypot(0.1, 0.1))) < 1e-5


def test_out_of_reach_counts_the_prismatic_extension_its_limits_allow():
    arm = Chain([Joint.revolute(0.5), Joint.prismatic(axis=(1, 0, 0), limits=(0.0, 0.2))], dim=2)
    far = solve(arm, [1.0, 0.0], [0.3, 0.1])  # beyond 0.5 + 0.2
    assert (far.reason, round(far.error, 6)) == ("out_of_reach", 0.3)
    free = solve(arm, [1.0, 0.0], [0.3, 0.1], limits=False)  # without limits the joint extends: reachable
    assert free.success


def test_out_of_reach_of_a_pulled_point():
    arm = planar_chain([1.0, 1.0, 1.0])
    res = solve(arm, [0.0, 1.8], [0.1, 0.2, 0.3], link=(1, 0.5))  # the middle of link 1 reaches 1.5
    assert res.reason == "out_of_reach" and abs(res.error - 0.3) < 1e-5
    assert solve(arm, [0.0, 1.4], [0.1, 0.2, 0.3], link=(1, 0.5)).success


def test_a_target_within_tol_of_the_reach_is_not_claimed_out_of_reach():
    arm = planar_chain([1.0, 1.0])
    res = solve(arm, [2.0 + 5e-7, 0.0], [0.3, 0.2], tol=1e-6)
    assert res.reason != "out_of_reach"


def test_reasons_are_plain_strings_and_the_removed_names_are_gone():
    arm = planar_chain([0.5, 0.5])
    far = solve(arm, [3.0, 0.0], [0.1, 0.2])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no name warns any more
        assert type(far.reason) is str and far.reason == "out_of_reach" and far.reason in REASONS
        assert far.reason != "unreachable"  # the name removed in CHANGELOG.md
        assert pickle.loads(pickle.dumps(far.reason)) == "out_of_reach" and repr(far.reason) == "'out_of_reach'"
    with pytest.raises((TypeError, ValueError), match="unreachable_rtol"):
        solve(arm, [3.0, 0.0], [0.1, 0.2], unreachable_rtol=0.0)


# --- thresholds relative to the scale of the problem -----------------------------------------------------
def scaled_problem(scale):
    """Chapter 07's cornered arm in other units, with targets inside, out of reach and cornered."""
    arm = planar_chain(scale * np.array([1.0, 0.8, 0.6]), limits=[None, (0.0, np.pi), (-np.pi / 2, np.pi / 2)])
    targets = scale * np.array([[1.2, 1.1], [2.0, 2.5], [-1.0, 0.6], [-0.55, -2.1]])
    return arm, targets, np.deg2rad([-50.0, 5.0, 80.0])


def damping_for(scale, method):
    """DLS's damping floor is a length: it scales with the arm."""
    return {"min_damping": 1e-3 * scale} if method == "dls" else {}


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("scale", [1e-6, 1e4])
def test_a_chain_in_other_units_gives_the_same_answers(method, scale):
    """The same arm in other units (lengths, targets, tol and DLS's damping floor scaled) is solved the same
    way, stalls and probes included: nothing in the loop is an absolute length. (Angles are the same in any
    unit of length; a chain that mixes revolute and prismatic joints is not invariant, since the
    pseudo-inverse's minimum norm adds radians to lengths.)"""
    ref_arm, ref_targets, q0 = scaled_problem(1.0)
    arm, targets, _ = scaled_problem(scale)
    reasons = set()
    for t_ref, t in zip(ref_targets, targets, strict=True):
        ref = solve(ref_arm, t_ref, q0, method=method, record_history=False, **damping_for(1.0, method))
        res = solve(arm, t, q0, method=method, tol=1e-6 * scale, record_history=False, **damping_for(scale, method))
        assert res.reason == ref.reason
        np.testing.assert_allclose(res.q, ref.q, atol=1e-7)
        assert res.error == pytest.approx(scale * ref.error, rel=1e-6, abs=1e-6 * scale)
        reasons.add(ref.reason)
    assert {"converged", "out_of_reach"} <= reasons


# --- inputs it refuses -----------------------------------------------------------------------------------
@pytest.mark.parametrize("method,options,name", [
    ("dls", {"damping": -1.0}, "damping"), ("dls", {"damping": np.nan}, "damping"),
    ("dls", {"damping": np.inf}, "damping"), ("dls", {"min_damping": 0.0}, "min_damping"),
    ("dls", {"min_damping": -1e-3}, "min_damping"), ("sdls", {"gamma_max": np.nan}, "gamma_max"),
    ("sdls", {"gamma_max": 0.0}, "gamma_max"), ("sdls", {"gamma_max": -0.5}, "gamma_max"),
])
def test_method_options_are_checked(method, options, name):
    with pytest.raises(ValueError, match=name):
        solve(planar_chain([1.0, 1.0]), [1.0, 0.5], [0.1, 0.2], method=method, **options)
    with pytest.raises(ValueError, match=name):
        solve_many(planar_chain([1.0, 1.0]), [[1.0, 0.5]], [0.1, 0.2], method=method, **options)


@pytest.mark.parametrize("arg", ["target", "q0", "q_pref", "weights", "tol", "max_step", "orientation"])
def test_complex_numbers_are_a_type_error(arg):
    args = {"target": [1.0, 0.5], "q0": [0.1, 0.2]}
    value = {"target": [1.0 + 1j, 0.5], "q0": np.array([0.1, 0.2j]), "q_pref": [0.0, 1j], "weights": [1, 1j],
             "tol": 1e-6 + 0j, "max_step": np.complex128(0.1), "orientation": 0.5j}[arg]
    extra = {"q_pref": [0.0, 0.0]} if arg == "weights" else {}
    args[arg] = value
    arm = planar_chain([1.0, 1.0])
    with pytest.raises(TypeError, match=arg):
        solve(arm, args.pop("target"), args.pop("q0"), **args, **extra)


def test_complex_batches_are_a_type_error():
    arm = planar_chain([1.0, 1.0])
    with pytest.raises(TypeError, match="targets"):
        solve_many(arm, np.array([[1.0, 0.5j]]), [0.1, 0.2])
    with pytest.raises(TypeError, match="q0"):
        solve_many(arm, [[1.0, 0.5]], np.array([[0.1, 0.2 + 0j]]))


@pytest.mark.parametrize("coordinate", [1e154, 1e200, 1e308, -1e250])
def test_huge_targets_are_refused_with_a_clear_message(coordinate):
    arm = planar_chain([1.0, 1.0])
    with pytest.raises(ValueError, match="target must have coordinates within"):
        solve(arm, [coordinate, 0.0], [0.1, 0.2])
    with pytest.raises(ValueError, match="targets must have coordinates within"):
        solve_many(arm, [[0.5, 0.5], [0.0, coordinate]], [0.1, 0.2])


@pytest.mark.parametrize("method", ALL)
def test_far_but_finite_targets_give_a_bounded_honest_result(method):
    arm = planar_chain([1.0, 1.0])
    for distance in (1e6, 1e50, 1e100):
        res = solve(arm, [distance, 0.0], [0.1, 0.2], method=method)
        assert res.reason == "out_of_reach" and np.isfinite(res.q).all()
        assert distance - 2.0 <= res.error <= distance + 2.0


def test_orientation_weight_is_bounded():
    with pytest.raises(ValueError, match="orientation_weight"):
        solve(planar_chain([1.0, 1.0]), [1.0, 0.5], [0.1, 0.2], orientation=0.3, orientation_weight=1e200)
