"""Speed of forward kinematics + Jacobian: course.kinematics.chain against hand-written numpy references.

For planar chains of N = 2, 3, 7, 20, 50 links and a 3D chain of 7 revolute joints, prints
the median time of one ``end_point(q)`` + ``jacobian(q)`` pair of calls, and the median time
per configuration when both are called once on a batch ``Q`` of B = 10,000 configurations,
each next to a reference written directly in numpy (planar: cumulative sums of angles; 3D: a
loop of 4x4 matrix products). All numbers of a table come from the same run.

Aims (issue 2): single calls within 2x of the reference at every N; batched cost per
configuration at least 20x below the single-call cost.

    python benchmarks/bench_kinematics.py [--repeats 21] [--batch 10000] [--clock cpu|wall]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from course import Chain, Joint, planar_chain

# -- references -----------------------------------------------------------------------------


def ref_planar(q, lengths):
    """End point (..., 2) and Jacobian (..., 2, n) of a planar revolute chain from cumulative sums."""
    theta = np.cumsum(q, axis=-1)
    lc = lengths * np.cos(theta)
    ls = lengths * np.sin(theta)
    # end - p_i = sum_{k >= i} l_k (cos theta_k, sin theta_k): reversed cumulative sums
    rx = np.cumsum(lc[..., ::-1], axis=-1)[..., ::-1]
    ry = np.cumsum(ls[..., ::-1], axis=-1)[..., ::-1]
    end = np.stack([rx[..., 0], ry[..., 0]], axis=-1)
    J = np.stack([-ry, rx], axis=-2)
    return end, J


def ref_spatial(q, axes, lengths):
    """End point and Jacobian of a 3D revolute chain: a loop of 4x4 products T = T R(q_i) T(l_i)."""
    batch = q.shape[:-1]
    n = q.shape[-1]
    T = np.broadcast_to(np.eye(4), batch + (4, 4)).copy()
    origins = np.empty(batch + (n, 3))
    world_axes = np.empty(batch + (n, 3))
    for i in range(n):
        x, y, z = axes[i]
        c, s = np.cos(q[..., i]), np.sin(q[..., i])
        v = 1.0 - c
        R = np.zeros(batch + (4, 4))
        R[..., 0, 0] = c + x * x * v
        R[..., 0, 1] = x * y * v - z * s
        R[..., 0, 2] = x * z * v + y * s
        R[..., 1, 0] = y * x * v + z * s
        R[..., 1, 1] = c + y * y * v
        R[..., 1, 2] = y * z * v - x * s
        R[..., 2, 0] = z * x * v - y * s
        R[..., 2, 1] = z * y * v + x * s
        R[..., 2, 2] = c + z * z * v
        R[..., 3, 3] = 1.0
        L = np.eye(4)
        L[0, 3] = lengths[i]
        origins[..., i, :] = T[..., :3, 3]
        world_axes[..., i, :] = T[..., :3, :3] @ axes[i]
        T = T @ R @ L
    end = T[..., :3, 3]
    J = np.cross(world_axes, end[..., None, :] - origins)
    return end, np.swapaxes(J, -1, -2)


# -- timing -------------------------------------------------------------------------------------

# CPU time of this process by default (all its threads): other programs on a busy machine then
# disturb the numbers much less than they disturb wall-clock time. --clock wall switches.
CLOCK = time.process_time


def calls_for(fn, min_time):
    """How many calls of ``fn`` take about ``min_time`` seconds."""
    fn()
    number = 1
    while True:
        t0 = CLOCK()
        for _ in range(number):
            fn()
        elapsed = CLOCK() - t0
        if elapsed >= min_time / 4 or number >= 1 << 20:
            return max(1, int(number * min_time / max(elapsed, 1e-9)))
        number *= 2


def per_call(fns, *, repeats, min_time=0.005):
    """Median time per call (seconds) of each callable over ``repeats`` short samples (about
    ``min_time`` each); the callables take turns sample by sample, so that a busy machine slows
    them alike and their ratios stay meaningful."""
    numbers = [calls_for(fn, min_time) for fn in fns]
    times = [[] for _ in fns]
    for _ in range(repeats):
        for fn, number, out in zip(fns, numbers, times, strict=True):
            t0 = CLOCK()
            for _ in range(number):
                fn()
            out.append((CLOCK() - t0) / number)
    return [statistics.median(t) for t in times]


def spatial_chain(n, rng):
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    lengths = rng.uniform(0.2, 1.0, size=n)
    chain = Chain([Joint.revolute(float(lengths[i]), axis=axes[i]) for i in range(n)], dim=3)
    return chain, axes, lengths


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21, help="samples for each median (default 21)")
    parser.add_argument("--batch", type=int, default=10_000, help="batch size B (default 10000)")
    parser.add_argument("--clock", choices=["cpu", "wall"], default="cpu", help="process CPU time or wall time")
    args = parser.parse_args(argv)
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    rng = np.random.default_rng(0)
    B = args.batch

    cases = []
    for n in (2, 3, 7, 20, 50):
        lengths = rng.uniform(0.2, 1.0, size=n)
        chain = planar_chain(lengths)
        cases.append((f"planar N={n}", chain, lambda Q, lengths=lengths: ref_planar(Q, lengths)))
    chain3, axes3, lengths3 = spatial_chain(7, rng)
    cases.append(("3D N=7", chain3, lambda Q: ref_spatial(Q, axes3, lengths3)))

    header = (
        f"{'chain':<13} | {'single: course':>14} {'ref':>9} {'ratio':>6} | "
        f"{'batched/config: course':>22} {'ref':>9} {'ratio':>6} {'sin+cos':>8} | {'single/batched':>14}"
    )
    print(
        f"end_point(q) + jacobian(q); medians of {args.repeats} interleaved samples; "
        f"{args.clock} time in microseconds; B = {B}"
    )
    print(header)
    print("-" * len(header))
    worst_single, worst_speedup = 0.0, np.inf
    for label, chain, ref in cases:
        q = rng.uniform(-np.pi, np.pi, size=chain.n)
        Q = rng.uniform(-np.pi, np.pi, size=(B, chain.n))
        # the two agree before anything is timed
        for x in (q, Q[:5]):
            e_ref, J_ref = ref(x)
            assert np.allclose(chain.end_point(x), e_ref, atol=1e-9), label
            assert np.allclose(chain.jacobian(x), J_ref, atol=1e-9), label

        def course_single(q=q, chain=chain):
            chain.end_point(q)
            chain.jacobian(q)

        def course_batch(Q=Q, chain=chain):
            chain.end_point(Q)
            chain.jacobian(Q)

        def trig(Q, planar=chain.dim == 2):
            """The floor of two calls: each needs n sines and n cosines (of cumulated angles in 2D)."""
            theta = np.cumsum(Q, axis=-1) if planar else Q
            for _ in range(2):
                np.cos(theta)
                np.sin(theta)

        t_single, t_ref = per_call([course_single, lambda q=q, ref=ref: ref(q)], repeats=args.repeats)
        t_batch, t_ref_batch, t_trig = (
            t / B
            for t in per_call(
                [course_batch, lambda Q=Q, ref=ref: ref(Q), lambda Q=Q: trig(Q)], repeats=args.repeats, min_time=0.01
            )
        )
        worst_single = max(worst_single, t_single / t_ref)
        worst_speedup = min(worst_speedup, t_single / t_batch)
        us = 1e6
        print(
            f"{label:<13} | {t_single * us:>14.2f} {t_ref * us:>9.2f} {t_single / t_ref:>6.2f} | "
            f"{t_batch * us:>22.3f} {t_ref_batch * us:>9.3f} {t_batch / t_ref_batch:>6.2f} {t_trig * us:>8.3f} | "
            f"{t_single / t_batch:>13.0f}x"
        )
    print()
    print(f"worst single-call ratio course/ref: {worst_single:.2f} (aim <= 2)")
    print(f"smallest single/batched-per-config speedup: {worst_speedup:.0f}x (aim >= 20)")
    print("sin+cos: the 2n sines and cosines per configuration that end_point + jacobian need at the least;")
    print("the aim of 20x is out of reach wherever single / sin+cos < 20.")


if __name__ == "__main__":
    main()
