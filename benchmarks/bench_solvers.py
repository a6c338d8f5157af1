"""Speed and success of the IK solvers, against a plain numpy DLS loop and ikpy.

The problem (issue 3): planar chains of N = 2, 7, 20, 50 revolute joints, each link 1/N
long (reach 1); targets f(q) of uniform random angles in [-pi, pi); one random initial guess
per target from the same range; success means |f(q) - target| < 1e-6.

Printed per method and N: success rate, median and 95th-percentile time per solve,
median iterations; then the batched solves (time per target = batch time / B). References,
in the same run:

* ``plain loop``: damped least squares written directly in numpy in this script (2 x N
  analytic Jacobian, closed-form 2x2 solve), with *the same rule as* ``solve(method="dls")``:
  lambda^2 = 0.5 |E|^2 + 1e-6, the lecture's 2-degree clamp, the same tolerance and cap. It
  has none of the loop's safeguards (limits, backtracking, stall probes, history), so the
  ratio ``solve / plain`` is the price of the shared loop.
* ``plain batched``: the same loop vectorised over the targets (reference for solve_many).
* ``ikpy`` (when installed): an equivalent ikpy chain (revolute about z, links along x),
  ``chain.inverse_kinematics(target, initial_position=...)`` with its defaults (scipy
  least_squares). It is slow, so only a subset of the targets is timed (printed).

Times are CPU time of this process (``time.process_time``), which other programs running
on the machine disturb much less than wall time. Single solves are timed target by target with the solvers interleaved (each target runs
every solver in turn), so that background load affects them alike; batched solves are run
five times, interleaved, and the best time kept. ``record_history=False`` everywhere. One
extra row, ``solve dls, max_step=None``, drops the lecture's 2-degree clamp (the damping
alone bounds the steps) to show what the clamp costs in iterations; it is compared with
``plain loop, max_step=None``, the plain loop without the clamp (the like-for-like reference).

The last table is the bar of issue 13, in one run: ``solve(method="dls", max_step=None)``
no slower than 1.5x the plain loop without the clamp (like for like: same problem, same
tolerance, the same damping rule), and ``solve_many(method="dls")`` within 2x of the plain
batched loop; medians over every target.

A second reference, ``fast plain loop``, is the loop a user would write to converge as fast as
the best library (Chan's damping lambda^2 = |E|^2 / 2, as robotics-toolbox's ``ik_LM``; 5-7
iterations here): beside it a call's fixed cost shows, and so does ``start on the target``, a
solve of 0 iterations (timed a pass over all the targets at a time, so that the clock's own cost,
about 1 us a reading, does not count; the median pass). A third, ``plain clamped pinv loop``, is
the lecture's loop with numpy's ``pinv`` and the 2-degree clamp, run for as many iterations as
``solve pinv`` took on each target: the clamped solve's cost per iteration. Issue 22's tables
compare them; ``--guard`` (run by ``.ci/run``) prints them for dls alone and exits 1 when
``solve(method="dls", max_step=None)`` is over 2.5x the fast loop.

Run:  python benchmarks/bench_solvers.py            (1000 targets per N; several minutes)
      python benchmarks/bench_solvers.py --quick    (300 targets per N)
      python benchmarks/bench_solvers.py --guard    (CI's regression guard: dls, 300 targets per N)
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings

import numpy as np

from course import METHODS, planar_chain, solve, solve_many

NS = (2, 7, 20, 50)
FAST = "fast plain loop (Chan damping, no clamp)"
PINV_PLAIN = "plain clamped pinv loop, solve pinv's iterations"
ZERO, ZERO_FAST = "solve dls, start on the target", "fast plain loop, start on the target"
GUARD = 2.5  # --guard fails past this ratio of solve(dls, max_step=None) to the fast plain loop (issue 22)
SOLVE_BAR, BATCH_BAR = 1.5, 2.0  # issue 13
clock = time.process_time  # CPU time of this process: robust to other processes sharing the machine
TOL = 1e-6
MAX_STEP = np.deg2rad(2.0)
DAMPING, MIN_DAMPING = 0.5, 1e-3  # the defaults of course.kinematics.steps.dls_step
MAX_ITER = METHODS["dls"].max_iter


def make_problem(N, B, seed=0):
    rng = np.random.default_rng(seed * 1000 + N)
    arm = planar_chain(np.full(N, 1.0 / N))
    targets = arm.end_point(rng.uniform(-np.pi, np.pi, (B, N)))
    q0 = rng.uniform(-np.pi, np.pi, (B, N))
    return arm, targets, q0


# --- references ------------------------------------------------------------------------------------------
def plain_dls(lengths, t, q, tol=TOL, max_iter=MAX_ITER, max_step=MAX_STEP, damping=DAMPING, min_damping=MIN_DAMPING):
    """Damped least squares in plain numpy for a planar chain: returns (q, iterations)."""
    q = q.copy()
    tx, ty = float(t[0]), float(t[1])
    tol2 = tol * tol
    md2 = min_damping * min_damping
    for k in range(max_iter + 1):
        th = np.cumsum(q)
        c = np.cos(th) * lengths
        s = np.sin(th) * lengths
        ex = tx - float(c.sum())
        ey = ty - float(s.sum())
        e2 = ex * ex + ey * ey
        if e2 < tol2 or k == max_iter:
            return q, k
        jx = -np.cumsum(s[::-1])[::-1]  # d(x)/dq_i = -sum_{j>=i} l_j sin(theta_j)
        jy = np.cumsum(c[::-1])[::-1]  # d(y)/dq_i = +sum_{j>=i} l_j cos(theta_j)
        lam2 = damping * e2 + md2
        a = float(jx @ jx) + lam2
        b = float(jx @ jy)
        d = float(jy @ jy) + lam2
        det = a * d - b * b
        y0 = (d * ex - b * ey) / det
        y1 = (a * ey - b * ex) / det
        L = jx * y0 + jy * y1
        m = float(np.abs(L).max())
        if m > max_step:
            L *= max_step / m
        q += L
    return q, max_iter


def plain_dls_fast(lengths, t, q, tol=TOL, max_iter=MAX_ITER):
    """The loop a user would write to converge as fast as the best library: DLS with Chan's damping
    lambda^2 = |E|^2 / 2 (robotics-toolbox's ``ik_LM``), in its 2x2 dual form, no clamp, nothing else.

    Returns (q, iterations); 5-7 iterations on this problem, so a solver's fixed cost per call shows.
    """
    q = q.copy()
    tx, ty = float(t[0]), float(t[1])
    tol2 = tol * tol
    for k in range(max_iter + 1):
        th = np.cumsum(q)
        rx = np.cumsum((lengths * np.cos(th))[::-1])[::-1]  # the end's x minus joint i's: J[1, i]
        ry = np.cumsum((lengths * np.sin(th))[::-1])[::-1]  # the end's y minus joint i's: -J[0, i]
        ex, ey = tx - rx[0], ty - ry[0]
        e2 = ex * ex + ey * ey
        if e2 < tol2 or k == max_iter:
            return q, k
        lam2 = 0.5 * e2
        a, b, d = ry @ ry + lam2, -(ry @ rx), rx @ rx + lam2  # J J^T + lambda^2 I
        det = a * d - b * b
        y0, y1 = (d * ex - b * ey) / det, (a * ey - b * ex) / det
        q += rx * y1 - ry * y0  # J^T y
    return q, max_iter


def plain_pinv(lengths, t, q, iterations, tol=TOL, max_step=MAX_STEP, rcond=1e-3):
    """The lecture's loop as a user writes it: ``L = pinv(J) E`` (numpy's SVD pseudo-inverse), the 2-degree
    clamp (the whole step scaled), for exactly ``iterations`` steps (those the solve took), or until ``|E| < tol``.

    Issue 22's clamped reference: per iteration, what the lecture's algorithm costs in plain numpy.
    """
    q = q.copy()
    tol2 = tol * tol
    for k in range(iterations + 1):
        th = np.cumsum(q)
        c = np.cos(th) * lengths
        s = np.sin(th) * lengths
        E = np.array([t[0] - c.sum(), t[1] - s.sum()])
        if E @ E < tol2 or k == iterations:
            return q, k
        J = np.array([-np.cumsum(s[::-1])[::-1], np.cumsum(c[::-1])[::-1]])
        L = np.linalg.pinv(J, rcond=rcond) @ E
        m = np.abs(L).max()
        if m > max_step:
            L *= max_step / m
        q += L
    return q, iterations


def plain_dls_batched(lengths, T, Q, tol=TOL, max_iter=MAX_ITER, max_step=MAX_STEP, damping=DAMPING,
                      min_damping=MIN_DAMPING):
    """The same loop vectorised over targets: returns (Q, iterations)."""
    Q = Q.copy()
    iters = np.zeros(len(Q), dtype=int)
    act = np.arange(len(Q))
    for k in range(max_iter + 1):
        q = Q[act]
        th = np.cumsum(q, axis=1)
        c = np.cos(th) * lengths
        s = np.sin(th) * lengths
        ex = T[act, 0] - c.sum(axis=1)
        ey = T[act, 1] - s.sum(axis=1)
        e2 = ex * ex + ey * ey
        keep = e2 >= tol * tol
        if k == max_iter or not keep.any():
            break
        if not keep.all():
            act, q, c, s, ex, ey, e2 = act[keep], q[keep], c[keep], s[keep], ex[keep], ey[keep], e2[keep]
        jx = -np.cumsum(s[:, ::-1], axis=1)[:, ::-1]
        jy = np.cumsum(c[:, ::-1], axis=1)[:, ::-1]
        lam2 = damping * e2 + min_damping * min_damping
        a = np.einsum("ij,ij->i", jx, jx) + lam2
        b = np.einsum("ij,ij->i", jx, jy)
        d = np.einsum("ij,ij->i", jy, jy) + lam2
        det = a * d - b * b
        y0 = (d * ex - b * ey) / det
        y1 = (a * ey - b * ex) / det
        L = jx * y0[:, None] + jy * y1[:, None]
        m = np.abs(L).max(axis=1)
        L *= np.minimum(1.0, max_step / np.where(m > 0, m, 1.0))[:, None]
        Q[act] = q + L
        iters[act] += 1
    return Q, iters


def ikpy_solver(N):
    """An ikpy chain equivalent to planar_chain([1/N] * N), or None when ikpy is not installed."""
    try:
        from ikpy.chain import Chain as IKChain
        from ikpy.link import OriginLink, URDFLink
    except ImportError:
        return None
    length = 1.0 / N
    links = [OriginLink()]
    for i in range(N):
        links.append(URDFLink(name=f"q{i + 1}", origin_translation=[0.0 if i == 0 else length, 0.0, 0.0],
                              origin_orientation=[0.0, 0.0, 0.0], rotation=[0.0, 0.0, 1.0]))
    links.append(URDFLink(name="tip", origin_translation=[length, 0.0, 0.0], origin_orientation=[0.0, 0.0, 0.0],
                          joint_type="fixed"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = IKChain(links, active_links_mask=[False] + [True] * N + [False])

    def run(t, q0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = chain.inverse_kinematics([t[0], t[1], 0.0], initial_position=np.concatenate([[0.0], q0, [0.0]]))
        return np.asarray(sol[1:-1]), -1

    return run


# --- measuring -------------------------------------------------------------------------------------------
def stats(name, times, q, iters, arm, targets):
    err = np.linalg.norm(arm.end_point(np.asarray(q)) - targets, axis=1)
    times = np.asarray(times)
    return {
        "name": name, "n": len(times), "success": float(np.mean(err < TOL)),
        "median": float(np.median(times)), "p95": float(np.percentile(times, 95)),
        "iters": float(np.median(iters)) if np.all(np.asarray(iters) >= 0) else float("nan"),
    }


def bench_N(N, B, n_ikpy, methods, repeat=3):
    arm, targets, q0 = make_problem(N, B)
    lengths = np.full(N, 1.0 / N)
    solvers = {"plain loop": lambda t, q: plain_dls(lengths, t, q)}
    taken = {}  # the iterations of the last solve of each method, for the reference that takes as many
    for m in methods:
        def run(t, q, m=m):
            r = solve(arm, t, q, method=m, record_history=False)
            taken[m] = r.iterations
            return r.q, r.iterations
        solvers[f"solve {m}"] = run
        if m == "pinv":  # right after it on each target: the plain clamped loop, for as many iterations
            solvers[PINV_PLAIN] = lambda t, q: plain_pinv(lengths, t, q, taken["pinv"])
    if "dls" in methods:  # without the lecture's clamp, for comparison: the damping alone bounds the steps
        def run_free(t, q):
            r = solve(arm, t, q, method="dls", max_step=None, record_history=False)
            return r.q, r.iterations
        solvers["solve dls, max_step=None"] = run_free
        solvers["plain loop, max_step=None"] = lambda t, q: plain_dls(lengths, t, q, max_step=np.inf)
        solvers[FAST] = lambda t, q: plain_dls_fast(lengths, t, q)
    out = {name: ([], [], []) for name in solvers}
    for b in range(B):  # interleaved: every solver on this target, in turn
        for name, fn in solvers.items():
            t0 = clock()
            q, it = fn(targets[b], q0[b])
            dt = clock() - t0
            out[name][0].append(dt)
            out[name][1].append(q)
            out[name][2].append(it)
    rows = [stats(name, *out[name], arm, targets) for name in solvers]
    if "dls" in methods:  # a start on the target: 0 iterations, the fixed cost of a call alone
        ends = [out["solve dls, max_step=None"][1][b] for b in range(B)]
        zero = {ZERO: lambda t, q: solve(arm, t, q, method="dls", max_step=None, record_history=False),
                ZERO_FAST: lambda t, q: plain_dls_fast(lengths, t, q)}
        # timed a pass over all B targets at a time (the clock's own microsecond would be a twentieth of a call),
        # the two interleaved pass by pass; the median pass, per call
        on_target = arm.end_point(np.asarray(ends))
        passes = {name: [] for name in zero}
        for _ in range(max(5, repeat)):
            for name, fn in zero.items():
                t0 = clock()
                for b in range(B):
                    fn(on_target[b], ends[b])
                passes[name].append((clock() - t0) / B)
        rows += [stats(name, passes[name], ends, [0] * B, arm, on_target) for name in zero]
    ik = ikpy_solver(N)
    if ik is not None and n_ikpy:
        ts, qs = [], []
        for b in range(n_ikpy):
            t0 = clock()
            q, _ = ik(targets[b], q0[b])
            ts.append(clock() - t0)
            qs.append(q)
        rows.append(stats(f"ikpy ({n_ikpy} targets)", ts, qs, [-1] * n_ikpy, arm, targets[:n_ikpy]))
    # batched: each timed `repeat` times, interleaved, best time kept
    batched = {"plain batched": lambda: plain_dls_batched(lengths, targets, q0)}
    for m in methods:
        def run_many(m=m):
            res = solve_many(arm, targets, q0, method=m)
            return res.q, res.iterations
        batched[f"solve_many {m}"] = run_many
    best = {name: np.inf for name in batched}
    results = {}
    for _ in range(repeat):
        for name, fn in batched.items():
            t0 = clock()
            results[name] = fn()
            best[name] = min(best[name], clock() - t0)
    batch = [stats(name, [best[name] / B] * B, *results[name], arm, targets) for name in batched]
    return rows, batch


def fmt_us(seconds):
    us = seconds * 1e6
    return f"{us:,.0f}" if us >= 10 else f"{us:.1f}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="300 targets per N instead of 1000")
    parser.add_argument("--targets", type=int, default=None, help="targets per N (overrides --quick)")
    parser.add_argument("--methods", default=",".join(METHODS), help="comma-separated methods")
    parser.add_argument("--ns", default=",".join(map(str, NS)), help="comma-separated chain sizes")
    parser.add_argument("--guard", action="store_true",
                        help=f"CI's short form: dls only, 300 targets, exit 1 past {GUARD}x the fast plain loop")
    args = parser.parse_args(argv)
    if args.guard:
        args.methods, args.quick = "dls", True
    B = args.targets or (300 if args.quick else 1000)
    methods = [m for m in args.methods.split(",") if m]
    ns = [int(n) for n in args.ns.split(",") if n]
    print(f"# bench_solvers: {B} targets per N, tol {TOL:g}, max_step 2 deg; numpy {np.__version__}, "
          f"python {platform.python_version()}, {os.cpu_count()} CPUs")
    print("| N | solver | success | median us | p95 us | median iters | vs plain loop | vs ikpy |")
    print("|---|---|---|---|---|---|---|---|")
    batch_lines = []
    bars = []
    fast_bars = []
    pinv_bars = []
    for N in ns:
        n_ikpy = min(B, {2: 100, 3: 100, 7: 50, 20: 20}.get(N, 10))
        if args.quick:
            n_ikpy = min(n_ikpy, 20)
        rows, batch = bench_N(N, B, n_ikpy, methods, repeat=3 if args.quick else 5)
        plain = rows[0]["median"]
        # rows without the clamp are compared with the plain loop without the clamp
        plain_free = next((r["median"] for r in rows if r["name"] == "plain loop, max_step=None"), plain)
        fast = next((r["median"] for r in rows if r["name"] == FAST), None)
        zero_fast = next((r["median"] for r in rows if r["name"] == ZERO_FAST), None)
        pinv_plain = next((r["median"] for r in rows if r["name"] == PINV_PLAIN), None)
        ikpy = next((r["median"] for r in rows if r["name"].startswith("ikpy")), None)
        for r in rows:
            reference = {ZERO: zero_fast, FAST: fast, "solve pinv": pinv_plain}.get(r["name"])
            reference = reference or (plain_free if r["name"].endswith("max_step=None") else plain)
            vs_plain = f"{r['median'] / reference:.2f}x"
            vs_ikpy = "" if ikpy is None or r["name"].startswith("ikpy") else f"{ikpy / r['median']:.0f}x faster"
            it = "" if np.isnan(r["iters"]) else f"{r['iters']:.0f}"
            print(f"| {N} | {r['name']} | {100 * r['success']:.1f}% | {fmt_us(r['median'])} | {fmt_us(r['p95'])} "
                  f"| {it} | {vs_plain} | {vs_ikpy} |", flush=True)
        ref = batch[0]["median"]
        for r in batch:
            batch_lines.append(f"| {N} | {r['name']} | {100 * r['success']:.1f}% | {fmt_us(r['median'])} "
                               f"| {r['iters']:.0f} | {r['median'] / ref:.2f}x |")
        single = next((r["median"] for r in rows if r["name"] == "solve dls, max_step=None"), None)
        many = next((r["median"] for r in batch if r["name"] == "solve_many dls"), None)
        if single is not None and many is not None:
            bars.append((N, single / plain_free, many / ref))
        zero = next((r["median"] for r in rows if r["name"] == ZERO), None)
        if single is not None and fast is not None:
            fast_bars.append((N, single / fast, zero, zero / zero_fast))
        pinv = next((r["median"] for r in rows if r["name"] == "solve pinv"), None)
        if pinv is not None:
            pinv_bars.append((N, pinv / pinv_plain, None if many is None else many / ref))
    print()
    print("Batched (time per target = batch time / B):")
    print()
    print("| N | solver | success | us per target | median iters | vs plain batched |")
    print("|---|---|---|---|---|---|")
    for line in batch_lines:
        print(line)
    if bars:
        print()
        print(f"Issue 13's bars, medians over {B} targets: solve dls (max_step=None) / plain loop (max_step=None) "
              f"<= {SOLVE_BAR}x; solve_many dls / plain batched <= {BATCH_BAR}x")
        print()
        print("| N | solve / plain | within | solve_many / plain batched | within |")
        print("|---|---|---|---|---|")
        for N, single, many in bars:
            print(f"| {N} | {single:.2f}x | {'yes' if single <= SOLVE_BAR else 'NO'} | {many:.2f}x "
                  f"| {'yes' if many <= BATCH_BAR else 'NO'} |")
    if fast_bars:
        print()
        print(f"Issue 22's bars: solve dls (max_step=None) / the fast plain loop <= {SOLVE_BAR}x; a 0-iteration solve "
              f"<= 25 us. The guard (--guard, in CI) fails past {GUARD}x.")
        print()
        print("| N | solve / fast plain | within 1.5x | within the guard | 0-iteration solve us | vs the fast loop's |")
        print("|---|---|---|---|---|---|")
        for N, ratio, zero, zero_ratio in fast_bars:
            print(f"| {N} | {ratio:.2f}x | {'yes' if ratio <= SOLVE_BAR else 'NO'} | {'yes' if ratio <= GUARD else 'NO'} "
                  f"| {fmt_us(zero)} | {zero_ratio:.1f}x |")
    if pinv_bars:
        print()
        print(f"Issue 22's other bars: solve pinv (2-degree clamp) / the plain clamped pinv loop run for the same "
              f"iterations <= {SOLVE_BAR}x; solve_many dls / the plain batched loop (the same rule) <= {SOLVE_BAR}x.")
        print()
        print("| N | solve pinv / plain pinv | within | solve_many dls / plain batched | within |")
        print("|---|---|---|---|---|")
        for N, ratio, many in pinv_bars:
            many_text = ("", "") if many is None else (f"{many:.2f}x", "yes" if many <= SOLVE_BAR else "NO")
            print(f"| {N} | {ratio:.2f}x | {'yes' if ratio <= SOLVE_BAR else 'NO'} | {many_text[0]} | {many_text[1]} |")
    if args.guard:
        over = [(N, round(ratio, 2)) for N, ratio, _, _ in fast_bars if ratio > GUARD]
        if over or not fast_bars:
            print(f"\nguard: solve(method='dls', max_step=None) is over {GUARD}x the fast plain loop at (N, ratio) "
                  f"{over}: a regression of the single solve", file=sys.stderr)
            return 1
        print(f"\nguard: every N within {GUARD}x the fast plain loop")
    return 0


if __name__ == "__main__":
    sys.exit(main())
