"""Speed of solving a figure (issue 24): a 20-joint character with 1, 2 and 4 targets, with and without pins.

The figure: a pelvis, two legs (a ball hip of 3 joints, a knee), a spine of 2, two arms (a ball shoulder
of 3, an elbow), a neck of 2: 20 revolute joints, 3D. Targets are points the figure reaches: the hands
(1 or 2 targets) or the hands and the feet (4), placed by a random pose near the start; with pins,
the feet are held and the pose only moves the joints off the feet's paths.

Rows, each timed target by target with the references interleaved (CPU time, medians):

* ``solve dls`` (``max_step=None``) and ``solve pinv`` (the lecture's 2-degree clamp): ``course.solve``.
* ``plain loop``: the stacked damped least squares a user would write with the figure's public
  ``point_and_jacobian`` (Chan's damping ``lambda^2 = |E|^2 / 2``, no clamp, no limits): the loop's
  fixed costs show beside it.
* ``plain priority loop``: with pins, the two-level step written plainly (``L1 = J1+ E1``,
  ``L = L1 + (J2 N1)+ (E2 - J2 L1)``) with the same damping, and the pins restored by one
  Gauss-Newton step after each step, as ``solve`` does.
* ``drag event``: what one mouse move costs in a playground: a solve from the previous pose to a
  target 1 cm further, the lecture's clamp, as a drag would call it.

* ``solve_many dls``: the same targets of a case as one batch (``course.solve_many``), time per target,
  best of 3 runs; beside it the plain loop's median.

Usage: ``python benchmarks/bench_figures.py [--targets 100]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import course
from course import Bone, Figure, Joint


def character() -> Figure:
    def ball(name):
        return tuple(Joint.revolute(0, axis=a, name=f"{name}.{k}")
                     for k, a in zip("zxy", [(0, 0, 1), (1, 0, 0), (0, 1, 0)], strict=True))

    def hinge(name, axis=(1, 0, 0)):
        return (Joint.revolute(0, axis=axis, name=name),)

    bones = [Bone("pelvis", None, (0, 1.0, 0)),
             Bone("l_hip", "pelvis", (0.1, 0, 0), ball("l_hip")), Bone("l_knee", "l_hip", (0, -0.45, 0), hinge("l_knee")),
             Bone("l_foot", "l_knee", (0, -0.45, 0)),
             Bone("r_hip", "pelvis", (-0.1, 0, 0), ball("r_hip")), Bone("r_knee", "r_hip", (0, -0.45, 0), hinge("r_knee")),
             Bone("r_foot", "r_knee", (0, -0.45, 0)),
             Bone("spine", "pelvis", (0, 0.25, 0), hinge("spine.x") + hinge("spine.z", (0, 0, 1))),
             Bone("l_arm", "spine", (0.2, 0.25, 0), ball("l_sh")), Bone("l_hand", "l_arm", (0.3, 0, 0), hinge("l_el", (0, 1, 0))),
             Bone("l_tip", "l_hand", (0.3, 0, 0)),
             Bone("r_arm", "spine", (-0.2, 0.25, 0), ball("r_sh")),
             Bone("r_hand", "r_arm", (-0.3, 0, 0), hinge("r_el", (0, 1, 0))), Bone("r_tip", "r_hand", (-0.3, 0, 0)),
             Bone("head", "spine", (0, 0.3, 0), hinge("neck.x") + hinge("neck.y", (0, 1, 0)))]
    return Figure(bones, dim=3)


CASES = {  # name -> (pulled points, pins)
    "1 target": (["l_tip"], []),
    "2 targets": (["l_tip", "r_tip"], []),
    "4 targets": (["l_tip", "r_tip", "l_foot", "r_foot"], []),
    "2 pins + 1 pull": (["l_tip"], ["l_foot", "r_foot"]),
    "2 pins + 2 pulls": (["l_tip", "r_tip"], ["l_foot", "r_foot"]),
}
TOL = 1e-6


def plain_loop(figure, names, goals, q, max_iter=200):
    for k in range(max_iter):
        P, J = zip(*(figure.point_and_jacobian(q, n) for n in names), strict=True)
        E = (goals - np.array(P)).ravel()
        if np.linalg.norm(E) < TOL:
            return q, k
        J = np.concatenate(J)
        lam2 = 0.5 * E @ E
        q = q + J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(len(E)), E)
    return q, max_iter


def plain_priority_loop(figure, names, goals, pins, pin_goals, q, max_iter=200):
    def stack(q, names, goals):
        P, J = zip(*(figure.point_and_jacobian(q, n) for n in names), strict=True)
        return (goals - np.array(P)).ravel(), np.concatenate(J)

    for k in range(max_iter):
        E1, J1 = stack(q, pins, pin_goals)
        E2, J2 = stack(q, names, goals)
        if np.linalg.norm(np.concatenate([E1, E2])) < TOL:
            return q, k
        J1p = np.linalg.pinv(J1, rcond=1e-3)
        L1 = J1p @ E1
        JN = J2 @ (np.eye(figure.n) - J1p @ J1)
        r = E2 - J2 @ L1
        L2 = JN.T @ np.linalg.solve(JN @ JN.T + 0.5 * (r @ r) * np.eye(len(r)), r)
        q = q + L1 + L2
        E1, J1 = stack(q, pins, pin_goals)  # back onto the pins
        q = q + np.linalg.pinv(J1, rcond=1e-3) @ E1
    return q, max_iter


def timed(f):
    t = time.process_time()
    out = f()
    return time.process_time() - t, out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=100, help="targets per case (default 100)")
    args = parser.parse_args(argv)
    figure = character()
    rng = np.random.default_rng(24)
    print(f"figure: {len(figure.bones)} bones, {figure.n} joints; {args.targets} targets a case; CPU ms, medians\n")
    print("| case | solve dls (no clamp) | iters | plain loop | iters | ratio | solve pinv (2 deg) | iters | "
          "drag event (pinv, 1 cm) | solve_many dls, per target | success dls / pinv / plain |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    revolute_owner = np.repeat(np.arange(len(figure.bones)), [len(b.dofs) for b in figure.bones])
    for case, (names, pins) in CASES.items():
        pinned = np.isin(revolute_owner, [figure.names.index(b) for p in pins for b in figure.path(p)])
        rows = {k: [] for k in ("dls", "plain", "pinv", "drag", "it_dls", "it_plain", "it_pinv", "ok_dls", "ok_pinv",
                                "ok_plain")}
        batch_q0, batch_goals = [], []
        for _ in range(args.targets):
            q0 = rng.uniform(-0.3, 0.3, figure.n)
            pose = q0 + np.where(pinned, 0.0, rng.uniform(-0.5, 0.5, figure.n))
            goals = np.array([figure.point(pose, n) for n in names])
            targets = dict(zip(names, goals, strict=True))
            batch_q0.append(q0)
            batch_goals.append(goals)
            t, res = timed(lambda t=targets, q=q0, p=pins: course.solve(figure, t, q, method="dls", pins=p,
                                                                        max_step=None, record_history=False))
            rows["dls"].append(t)
            rows["it_dls"].append(res.iterations)
            rows["ok_dls"].append(res.success)
            if pins:
                pin_goals = np.array([figure.point(q0, p) for p in pins])
                t, (q, k) = timed(lambda n=names, g=goals, p=pins, pg=pin_goals, q=q0:
                                  plain_priority_loop(figure, n, g, p, pg, q))
            else:
                t, (q, k) = timed(lambda n=names, g=goals, q=q0: plain_loop(figure, n, g, q))
            rows["plain"].append(t)
            rows["it_plain"].append(k)
            rows["ok_plain"].append(k < 200)
            t, res = timed(lambda t=targets, q=q0, p=pins: course.solve(figure, t, q, method="pinv", pins=p,
                                                                        record_history=False))
            rows["pinv"].append(t)
            rows["it_pinv"].append(res.iterations)
            rows["ok_pinv"].append(res.success)
            nudged = {n: g + [0.01, 0.0, 0.0] for n, g in targets.items()}
            t, _ = timed(lambda t=nudged, q=res.q, p=pins: course.solve(figure, t, q, method="pinv", pins=p,
                                                                        max_iter=20, record_history=False))
            rows["drag"].append(t)

        many = {n: np.array([g[j] for g in batch_goals]) for j, n in enumerate(names)}
        Q0 = np.array(batch_q0)
        best = min(timed(lambda m=many, p=pins, q=Q0: course.solve_many(figure, m, q, method="dls", pins=p,
                                                                        max_step=None))[0] for _ in range(3))

        def ms(key, rows=rows):
            return 1e3 * statistics.median(rows[key])

        ratio = ms("dls") / ms("plain")
        print(f"| {case} | {ms('dls'):.2f} | {statistics.median(rows['it_dls']):.0f} | {ms('plain'):.2f} | "
              f"{statistics.median(rows['it_plain']):.0f} | {ratio:.2f}x | {ms('pinv'):.2f} | "
              f"{statistics.median(rows['it_pinv']):.0f} | {ms('drag'):.2f} | {1e3 * best / args.targets:.2f} | "
              f"{np.mean(rows['ok_dls']):.0%} / {np.mean(rows['ok_pinv']):.0%} / {np.mean(rows['ok_plain']):.0%} |")


if __name__ == "__main__":
    main()
