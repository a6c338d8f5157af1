"""course.exercises.checks: the check library that exercise notebooks use, without a kernel."""

from __future__ import annotations

import functools
import sys

import numpy as np
import pytest

from course.exercises.assertions import (
    Mistake,
    describe_convergence,
    diagnose,
    expect_choice,
    expect_close,
    expect_number,
    expect_raises,
    expect_ranking,
)
from course.exercises.checks import LocalBackend, Points, Question, use_backend
from course.exercises.forbid import forbidden_names, private_names, unresolved


def _question(func, forbid=(), **kw):
    q = Question("demo", points=3, answer="f", forbid=forbid, namespace={"f": func} if func else {}, **kw)

    @q.part(1, "f(2) is 4")
    def _(f):
        expect_close(f(2.0), 4.0, "f(2.0)")

    @q.part(2, "f of a vector doubles it")
    def _(f):
        expect_close(f(np.array([1.0, 2.0])), [2.0, 4.0], "f([1, 2])")

    return q


def test_points_are_earned_per_part_with_specific_messages(capsys):
    r = _question(lambda x: x * 2).run()
    assert (r.points, r.status) == (3, "passed")
    points = _question(lambda x: x * 2 if np.ndim(x) == 0 else x).report()  # outside IPython: printed
    assert repr(points) == "1.0" and "[demo] 1/3 points" in capsys.readouterr().out  # nbgrader's partial credit
    r = _question(lambda x: x * 2 if np.ndim(x) == 0 else x).run()
    assert (r.points, r.status) == (1, "partial")
    assert r.parts[1].message == ("f([1, 2]) differs at index 0: expected [2.0, 4.0], got [1.0, 2.0]; "
                                  "it is 0.5 times the expected value: a factor too many or too few?")


def test_not_implemented_and_missing_give_zero_without_raising():
    def stub(x):
        raise NotImplementedError()

    r = _question(stub).run()
    assert (r.points, r.status) == (0, "not implemented") and "not implemented" in r.message
    def helper(x):
        raise NotImplementedError

    r = _question(lambda x: helper(x)).run()
    assert r.status == "not implemented" and "calls `helper`, which is not implemented" in r.message
    r = _question(None).run()
    assert (r.points, r.status) == (0, "missing") and "`f` is not defined" in r.message


def test_student_exceptions_name_the_call_and_check_bugs_are_not_blamed_on_the_student():
    def bad(x):
        raise ValueError("no")

    r = _question(bad).run()
    assert r.points == 0 and "your function raised ValueError: no when called as f(2.0)" in r.parts[0].message
    r = _question(lambda x: sys.exit(3)).run()
    assert r.points == 0 and "your function raised SystemExit: 3" in r.parts[0].message

    def mutates(x):
        x *= 0
        return 2 * x

    q = Question("mut", points=1, answer="f", namespace={"f": mutates})

    @q.part(1, "leaves its argument alone")
    def _(f):
        v = np.ones(2)
        f(v)
        expect_close(v, [1, 1], "the argument after the call")

    r = q.run()  # the check's own array is left alone, and the change is named
    assert r.points == 0 and "changed its argument x in place" in r.parts[0].message, r.parts[0].message
    q = Question("bug", points=1, answer="f", namespace={"f": abs})

    @q.part(1, "buggy check")
    def _(f):
        return 1 / 0

    r = q.run()
    assert r.status == "check error" and "tell your instructor" in r.parts[0].message


def test_calls_into_the_package_implementation_are_flagged_statically_and_at_run_time():
    from course import planar_chain

    def static_cheat(x):
        return planar_chain([1.0]).end_point([0.0]) * 0 + 2 * x

    # a call through a value: the source does not say what planar_chain([1.0]) is, the run-time record does
    assert forbidden_names(static_cheat, ["course.kinematics.chain.Chain.end_point"]) == []
    r = _question(static_cheat, forbid=["course.kinematics.chain.Chain.end_point"]).run()
    assert (r.points, r.status) == (0, "forbidden") and "course.kinematics.chain.Chain.end_point" in r.message

    def sneaky(x):
        arm = planar_chain([1.0])
        getattr(arm, "end" + "_point")([0.0])  # invisible to the static check
        return 2 * x

    assert forbidden_names(sneaky, ["course.kinematics.chain.Chain.end_point"]) == []
    r = _question(sneaky, forbid=["course.kinematics.chain.Chain.end_point"]).run()
    assert r.status == "forbidden"
    from course.kinematics.chain import Chain

    assert Chain.end_point.__name__ == "end_point" and not hasattr(Chain.end_point, "__wrapped__")  # restored

    def helper(x):
        return np.linalg.pinv(np.atleast_2d(x))

    def through_a_helper(x):
        return 2 * x + 0 * helper(x).sum()

    assert forbidden_names(through_a_helper, ["numpy.linalg.pinv"]) == ["numpy.linalg.pinv"]
    assert forbidden_names(lambda x: 2 * x, ["numpy.linalg.pinv"]) == []
    import functools

    assert forbidden_names(np.linalg.pinv, ["numpy.linalg.pinv"]) == ["numpy.linalg.pinv"]  # truncated_pinv = np.linalg.pinv
    assert forbidden_names(functools.partial(np.linalg.pinv, rcond=1e-3), ["numpy.linalg.pinv"]) == ["numpy.linalg.pinv"]


def test_default_arguments_partials_and_private_helpers_are_forbidden():
    from course.kinematics.chain import Chain

    def captured(lengths, q, _fr=Chain.frames):  # the implementation smuggled in as a default
        return _fr

    assert forbidden_names(captured, ["course.kinematics.chain.Chain.frames"]) == ["course.kinematics.chain.Chain.frames"]
    bound = functools.partial(lambda f, x: f(x), np.linalg.pinv)
    assert forbidden_names(bound, ["numpy.linalg.pinv"]) == ["numpy.linalg.pinv"]
    from course.maths import transforms

    private = sorted(n for n in private_names() if private_names()[n].startswith("course.maths.transforms."))
    assert private, "course.maths.transforms has private helpers to test with"
    name = private[0]

    src = f"def f(x):\n    return transforms.{name}\n"
    ns = {"transforms": transforms}
    exec(src, ns)
    assert forbidden_names(ns["f"], []) == [private_names()[name]]
    r = Question("p", points=1, answer="f", namespace=ns).run()
    assert r.status == "forbidden" and "a private part of the package" in r.message


def test_a_stale_forbid_path_is_reported():
    assert unresolved(["numpy.linalg.pinv", "course.kinematics.chain.Chain.frames"]) == []
    assert unresolved(["course.kinematics.chain.Chain.no_such"]) == ["course.kinematics.chain.Chain.no_such"]


def test_parts_get_a_reproducible_generator_and_the_backend_can_replace_it():
    seen = []
    q = Question("rng", points=1, answer="f", namespace={"f": abs})

    @q.part(1, "draws")
    def _(f, rng):
        seen.append(rng.uniform())

    q.run()
    q.run()
    assert seen[0] == seen[1]  # the self-check gives the same inputs at every run

    class Fresh(LocalBackend):
        def rng(self, question, index):
            return np.random.default_rng(12345)

    with use_backend(Fresh()):
        q.run()
    assert seen[2] == np.random.default_rng(12345).uniform() != seen[0]


def test_value_answers_choices_rankings_and_numbers():
    q = Question("v", points=1, answer="choice", expects="value", namespace={"choice": "b"})
    q.part(1, "a choice")(lambda v: expect_choice(v, ["a", "b"], "b", "your choice"))
    assert q.run().status == "passed"
    r = Question("v", points=1, answer="missing_value", expects="value", namespace={}).run()
    assert r.status == "missing" and "is not set yet" in r.message
    q = Question("v", points=1, answer="x", expects="value", namespace={"x": "b"})
    q.part(1, "a number")(lambda v: expect_number(v, 0.5, "your estimate", atol=0.1))
    r = q.run()
    assert r.points == 0 and "should be a number, got 'b'" in r.parts[0].message
    with pytest.raises(AssertionError, match="0 of 2 items in their place"):
        expect_ranking(["b", "a"], ["a", "b"], "your ranking")
    with pytest.raises(AssertionError, match="should order exactly"):
        expect_ranking(["a", "c"], ["a", "b"], "your ranking")
    with pytest.raises(AssertionError, match="is not the right one: look at the first step"):
        expect_choice("a", ["a", "b"], "b", "your choice", why="look at the first step")


def test_common_mistakes_are_named():
    J = np.array([[1.0, 2.0], [3.0, 4.0]])
    assert "transpose" in diagnose(J.T, J)
    assert "negative" in diagnose(-J, J)
    assert "degrees" in diagnose(np.rad2deg([0.1, 0.2]), [0.1, 0.2])
    assert "radians once too often" in diagnose(np.deg2rad([0.1, 0.2]), [0.1, 0.2])
    assert diagnose([1.0, 5.0], [1.0, 2.0]) == ""
    own = Mistake([0.0, 1.0], "this is the axis in the joint's own frame")
    with pytest.raises(AssertionError, match="joint's own frame"):
        expect_close([0.0, 1.0], [1.0, 0.0], "the axis", mistakes=[own])
    predicate = Mistake(lambda v: np.allclose(np.sort(v), [1.0, 2.0]), "the right values in the wrong order")
    assert diagnose([2.0, 1.0], [1.0, 2.0], [predicate]) == "the right values in the wrong order"


def test_convergence_descriptions_separate_sign_frozen_crawl_and_swing():
    assert "check the sign of E" in describe_convergence([1.0, 1.2, 1.5, 3.0], tol=1e-6)
    assert "updated at every step" in describe_convergence([1.0] * 5, tol=1e-6)
    assert "is J recomputed" in describe_convergence(1.0 - 0.001 * np.arange(50), tol=1e-6)
    assert "too big" in describe_convergence([1.0, 0.5, 0.9, 0.4, 0.8, 0.3, 0.7], tol=1e-6)
    assert describe_convergence([1.0, 0.1, 1e-8], tol=1e-6).endswith("It converges.")
    assert "NaN" in describe_convergence([1.0, np.inf, np.nan], tol=1e-6)


def test_points_show_as_a_self_check_line_and_stay_a_number_for_nbgrader():
    p = Points(2.0, 3)
    assert repr(p) == "2.0" and float(p) == 2.0 and "self-check: 2 of 3 points" in p._repr_html_()


def test_question_options_are_checked():
    with pytest.raises(ValueError, match="expects must be 'function' or 'value'"):
        Question("x", points=1, answer="f", expects="number", namespace={})


def test_the_run_time_record_sees_calls_between_the_package_modules():
    from course.exercises.callwatch import forbidden_code, graded_call, install, reached, verdict
    from course.picking import rays, selection

    install()
    graded_call(rays.ray_through_pixel, (1.0, 1.0, np.eye(4), np.eye(4), (0, 0, 2, 2)), {})
    # a re-export (rays calls it as camera.unproject) is the same code
    assert verdict(reached(), forbidden_code(["course.picking.unproject"]))[:2] == ("course.picking.unproject",
                                                                                    "forbidden")
    graded_call(selection.pick_matrix, (1.0, 1.0, 2.0, 2.0, (0, 0, 4, 4)), {})
    assert verdict(reached(), forbidden_code(["course.picking.camera.pick_matrix"]))[0] == "course.picking.camera.pick_matrix"
    assert verdict(reached(), forbidden_code(["course.picking.camera.unproject"])) is None  # each call has its own record


def test_the_forbidden_path_named_is_the_one_the_answer_used():
    def uses_numpy(A):
        return np.linalg.pinv(A)

    forbid = ["course.maths.linalg.pinv", "course.pinv", "numpy.linalg.pinv"]
    assert forbidden_names(uses_numpy, forbid)[0] == "numpy.linalg.pinv"
    from course.maths import linalg

    def uses_course(A):
        return linalg.pinv(A)

    assert forbidden_names(uses_course, forbid)[0] == "course.maths.linalg.pinv"
    r = Question("pinv", points=1, answer="f", forbid=forbid, namespace={"f": uses_numpy}).run()
    assert "uses numpy.linalg.pinv" in r.message


def test_expect_raises_across_any_backend():
    def careful(x):
        if x < 0:
            raise ValueError("x must be >= 0")
        return x

    q = Question("raises", points=2, answer="f", namespace={"f": careful})
    q.part(1, "rejects negatives")(lambda f: expect_raises(ValueError, f, -1.0))
    q.part(1, "accepts 0")(lambda f: expect_raises("ValueError", f, 0.0))
    r = q.run()
    assert [p.passed for p in r.parts] == [True, False]
    assert r.parts[1].message == "f(0.0) should raise a ValueError, it returned 0.0"


def test_the_self_check_interrupts_a_function_that_loops_with_the_graders_message():
    import time as _time

    def loops(x):
        while True:
            try:
                _time.sleep(0.05)
            except KeyboardInterrupt:  # deaf to Ctrl+C, like the grader zoo's infinite loop
                pass

    q = Question("loop", points=1, answer="f", namespace={"f": loops}, time_limit=0.3)
    q.part(1, "returns")(lambda f: f(1.0))
    start = _time.monotonic()
    r = q.run()
    assert _time.monotonic() - start < 5
    assert r.points == 0 and "f(1.0) took longer than 0.3 s (an infinite loop?)" in r.parts[0].message, r.text()
