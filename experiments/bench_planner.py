"""Benchmark of the planner's exhaustive triplet search.

Run: ``python -m experiments.bench_planner`` (``--quick`` for fewer repeats). Prints a markdown
table: cloud size n (the paper's 42-point subsample and its raw cloud sizes 347, 599, 757),
method, seconds per plan, triplets examined per second. The clouds are noisy (0.3 mm) samples
of a random convex 9-gon about 12 cm across; one core.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from analytic.planner import boundary_cloud, plan_cage


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat, smaller clouds")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, 9))
    poly = np.c_[0.06 * np.cos(ang), 0.04 * np.sin(ang)]
    sizes = [42, 347] if args.quick else [42, 347, 599, 757]
    repeats = 1 if args.quick else 3
    plan_cage(boundary_cloud(poly, 30))  # JIT warm-up
    plan_cage(boundary_cloud(poly, 30), method="normals")
    print("| n | method | seconds per plan | triplets examined per second | closure | "
          "Exp. (5) (mm) |")
    print("|---|---|---|---|---|---|")
    for n in sizes:
        cloud = boundary_cloud(poly, n) + rng.normal(0, 0.0003, (n, 2))
        for method in ("lemma1", "normals"):
            best = np.inf
            for _ in range(repeats):
                t0 = time.perf_counter()
                plan = plan_cage(cloud, method=method)
                best = min(best, time.perf_counter() - t0)
            print(f"| {n} | {method} | {best:.4f} | {plan.triplets_examined / best:,.0f} | "
                  f"{plan.closure} | {1000 * plan.exp5:.2f} |")


if __name__ == "__main__":
    main()
