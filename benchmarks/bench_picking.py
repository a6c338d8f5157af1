"""How fast is picking? Scenes of 10 to 10,000 capsule links, with bounding boxes and by brute force.

Two kinds of scene, both chains of capsules built with ``chain_scene``:

- forest: chains of 10 links (random 3D joint axes and angles) planted on a square grid, under one root;
- long chain: a single chain of N links curled into a 3D spiral (the hierarchy is N deep).

Rays: 75 % aimed at the middle of a random link from a random direction, 25 % random (mostly misses).
Columns: time per pick with the bounding-box hierarchy (``pick``), by brute force
(``pick(..., use_bounds=False)``, vectorised too), with the readable one-node-at-a-time descent
(``pick_descend`` with boxes / without, pure Python loops, skipped above 1,000 links), the mean
number of primitive tests and box
tests per pick, and the one-off cost of building the scene and its cached boxes (the first pick).

Run: ``python benchmarks/bench_picking.py`` (``--quick`` for fewer rays).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from course.kinematics.chain import Chain, Joint
from course.maths.transforms import trans3
from course.picking import Node, PickStats, Ray, chain_scene, pick, pick_descend


def forest(n_links, rng, links_per_chain=10):
    k = max(1, n_links // links_per_chain)
    side = int(np.ceil(np.sqrt(k)))
    chains, qs = [], []
    for c in range(k):
        axes = rng.normal(size=(links_per_chain, 3))
        joints = [Joint.revolute(0.3, axis=a) for a in axes]
        base = trans3(3.0 * (c % side), 3.0 * (c // side), 0.0)
        chains.append(Chain(joints, dim=3, base=base))
        qs.append(rng.uniform(-0.8, 0.8, links_per_chain))
    scenes = [chain_scene(ch, q, 0.05, name=f"arm{c}") for c, (ch, q) in enumerate(zip(chains, qs, strict=True))]
    return Node("world", None, [], scenes), chains, qs


def spiral(n_links, rng):
    joints = [Joint.revolute(0.05, axis=(0.2, 0.3, 1.0)) for _ in range(n_links)]
    chain = Chain(joints, dim=3)
    q = np.full(n_links, 2 * np.pi / 60) + rng.normal(scale=0.01, size=n_links)
    return chain_scene(chain, q, 0.01), [chain], [q]


def rays_for(chains, qs, rng, n):
    out = []
    for k in range(n):
        c = rng.integers(len(chains))
        p = chains[c].point_on_link(qs[c], int(rng.integers(chains[c].n)), 0.5)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        if k % 4 == 3:
            out.append(Ray(p + 20 * u, rng.normal(size=3)))  # anywhere: mostly a miss
        else:
            out.append(Ray(p + 20 * u, -u))
    return out


def time_per_call(fn, rays, min_time=0.05, rounds=5):
    """Best of ``rounds`` (each at least ``min_time`` s) of the mean time per call: robust to a busy machine."""
    fn(rays[0])
    best = np.inf
    for _ in range(rounds):
        reps, start = 0, time.perf_counter()
        while True:
            for r in rays:
                fn(r)
            reps += len(rays)
            total = time.perf_counter() - start
            if total >= min_time:
                break
        best = min(best, total / reps)
    return best


def row(kind, n, make, rng, n_rays, with_descend):
    t0 = time.perf_counter()
    scene, chains, qs = make(n, rng)
    built = time.perf_counter()
    scene.bounds  # noqa: B018  (flattens and caches the boxes)
    cached = time.perf_counter()
    rays = rays_for(chains, qs, rng, n_rays)
    sb, sf = PickStats(), PickStats()
    hits = 0
    for r in rays:
        h = pick(scene, r, stats=sb)
        hb = pick(scene, r, use_bounds=False, stats=sf)
        assert (h is None) == (hb is None) and (h is None or abs(h.t - hb.t) < 1e-9), "pick != brute force"
        hits += h is not None
    t_bounds = time_per_call(lambda r: pick(scene, r), rays)
    t_brute = time_per_call(lambda r: pick(scene, r, use_bounds=False), rays)
    t_desc = time_per_call(lambda r: pick_descend(scene, r), rays[:20], rounds=3) if with_descend else None
    t_desc_brute = (time_per_call(lambda r: pick_descend(scene, r, use_bounds=False), rays[:20], rounds=3)
                    if with_descend else None)
    return (kind, n, len(rays), hits, t_bounds, t_brute, (t_desc, t_desc_brute), sb.primitive_tests / len(rays),
            sf.primitive_tests / len(rays), sb.box_tests / len(rays), (built - t0), (cached - built))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rays, shorter timings")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    n_rays = 40 if args.quick else 200
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"# bench_picking  python {platform.python_version()}  numpy {np.__version__}  {platform.machine()}  "
          f"{os.cpu_count()} cpus, load average {load:.1f} at start; times: best of 5 rounds, per pick")
    print("| scene | links | hits/rays | pick, boxes | pick, brute force | pick_descend boxes / none | "
          "prim. tests (boxes) | prim. tests (brute) | box tests | build scene | cache boxes |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for kind, make in (("forest of 10-link chains", forest), ("one long chain", spiral)):
        for n in (10, 100, 1000, 10000):
            r = row(kind, n, make, rng, n_rays, with_descend=n <= 1000)
            desc = "-" if r[6][0] is None else f"{r[6][0] * 1e3:.2f} / {r[6][1] * 1e3:.2f} ms"
            print(f"| {r[0]} | {r[1]} | {r[3]}/{r[2]} | {r[4] * 1e3:.3f} ms | {r[5] * 1e3:.3f} ms | {desc} | "
                  f"{r[7]:.1f} | {r[8]:.0f} | {r[9]:.1f} | {r[10] * 1e3:.1f} ms | {r[11] * 1e3:.1f} ms |")


if __name__ == "__main__":
    main()
