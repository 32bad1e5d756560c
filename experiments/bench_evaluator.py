"""Benchmark of the caging evaluator: placements per second and microseconds per call.

Run: ``python -m experiments.bench_evaluator`` (add ``--quick`` for a short run). Prints a
markdown table. Everything runs on one core (numba kernels are single-threaded).

Placements are near-contact triplets (three boundary points of the object pushed outward by
0-3 mm), the hard case for the complete test; the table also reports the rate on the subset
that are translational cages (every one of them needs the full rotation analysis), there with
every fit depth by the straight skeleton alone too (``warm=False``: the kernel before its
warm-started dual simplex), and the rate of the robustness estimate's batches (64 draws of
1 mm around each of those cages, the complete verdict of each) with and without the warm start.
The 30-sided object with 5 mm fingers is the size of the perceived outlines the learned agents
and the depth oracle check (50-100 edges once dilated).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from functools import partial

import numpy as np

from analytic import ConvexShape, evaluate, evaluate_batch, translational_batch
from analytic.checks import seed_int
from analytic.evaluator import complete_verdicts
from analytic.geometry import near_contact_fingers, random_star_polygon


def random_polygon(rng: np.random.Generator, n_sides: int, size_m: float) -> np.ndarray:
    """``n_sides`` points at random angles, radius ``size_m / 2`` times 0.7 to 1 (its hull is
    the object)."""
    return random_star_polygon(
        rng, n_sides, semi_axes_m=(size_m / 2, size_m / 2), radius_range=(0.7, 1.0)
    )


def near_contact_placements(rng, shape: ConvexShape, k: int, max_gap_m=0.003) -> np.ndarray:
    """(k, 3, 2) fingers: boundary points of ``shape`` pushed outward by 0..max_gap_m."""
    return near_contact_fingers(
        shape.vertices,
        rng,
        k,
        gap_max_m=max_gap_m,
        finger_radius_m=shape.finger_radius,
        by_length=False,
        t_range=(0, 1),
    )


def _rate(fn, n_items: int, repeat: int = 3) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return n_items / best


def _per_call_us(fn, n_calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n_calls):
        fn()
    return (time.perf_counter() - t0) / n_calls * 1e6


def compile_seconds() -> float:
    """First-call time in a fresh process with an empty numba cache (JIT compile included)."""
    code = (
        "import time; t=time.perf_counter(); import numpy as np; from analytic import "
        "ConvexShape, evaluate; evaluate(ConvexShape([[0,0],[1,0],[0,1]]), "
        "[[0.3,-0.01],[0.6,0.6],[-0.01,0.3]]); print(time.perf_counter()-t)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
    return float(out.stdout.strip())


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer placements (CI smoke run)")
    ap.add_argument("--seed", type=seed_int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    k = 20_000 if args.quick else 200_000
    n_single = 300 if args.quick else 3000

    rows = []
    for n_sides, r in [(3, 0.0), (6, 0.0), (12, 0.0), (6, 0.005), (32, 0.0), (30, 0.005)]:
        shape = ConvexShape(random_polygon(rng, n_sides, 0.1), finger_radius=r)
        fingers = near_contact_placements(rng, shape, k)
        translational_batch(shape, fingers[:10])
        evaluate_batch(shape, fingers[:10])
        tb = translational_batch(shape, fingers)
        cages = fingers[tb.translational]
        trans_rate = _rate(partial(translational_batch, shape, fingers), k)
        comp_rate = _rate(partial(evaluate_batch, shape, fingers), k)
        comp_cage_rate = (
            _rate(partial(evaluate_batch, shape, cages), len(cages)) if len(cages) else np.nan
        )
        skel_rate = (
            _rate(partial(evaluate_batch, shape, cages, warm=False), len(cages))
            if len(cages)
            else np.nan
        )
        eps = rng.normal(0.0, 0.001, (64, 3, 2))  # (64, 3, 2) metres: draws of 1 mm
        draws = (cages[: 50 if args.quick else 500, None] + eps[None]).reshape(-1, 3, 2)
        draw_rates = [
            _rate(partial(complete_verdicts, shape, draws, warm=w), len(draws))
            if len(draws)
            else np.nan
            for w in (True, False)
        ]
        one = cages[0] if len(cages) else fingers[0]
        us_eval = _per_call_us(partial(evaluate, shape, one), n_single)
        b = evaluate_batch(shape, cages[: min(len(cages), 2000)])
        rows.append(
            (
                n_sides,
                r,
                len(shape.eval_vertices),
                trans_rate,
                comp_rate,
                comp_cage_rate,
                skel_rate,
                *draw_rates,
                us_eval,
                tb.translational.mean(),
                b.complete.mean() if len(b) else np.nan,
            )
        )

    print(
        "| object sides | finger r (m) | edges evaluated | translational + margin, batched "
        "(placements/s) | complete, batched, near-contact mix (placements/s) | complete, "
        "batched, translational cages only (placements/s) | the same, skeleton alone "
        "(placements/s) | robustness draws around those cages, warm / skeleton alone "
        "(placements/s) | evaluate(), one call (us) | share translational | share complete "
        "among those |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n_sides, r, m, tr, cr, ccr, skr, dw, ds, us, st, sc in rows:
        print(
            f"| {n_sides} | {r:g} | {m} | {tr:,.0f} | {cr:,.0f} | {ccr:,.0f} | {skr:,.0f} | "
            f"{dw:,.0f} / {ds:,.0f} | {us:.1f} | {st:.2f} | {sc:.2f} |"
        )
    print(f"\nFirst call with an empty numba cache (JIT compile): {compile_seconds():.1f} s")


if __name__ == "__main__":
    main()
