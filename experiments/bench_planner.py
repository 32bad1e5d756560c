"""Benchmark of the planner: the exhaustive triplet search, and the robust objective.

Run: ``python -m experiments.bench_planner`` (writes ``results/bench_planner.md``; ``--quick``
for CI: fewer repeats, smaller clouds, 10 objects, two budgets, prints only). One core: the
thread pools of numpy's BLAS and numba are limited to one thread before numpy is imported.

1. **Exhaustive search** (the paper's objective). Cloud size n (the paper's 42-point
   subsample and its raw cloud sizes 347, 599, 757), method, seconds per plan (best of 3),
   triplets examined per second. The clouds are noisy (0.3 mm) samples of a random convex
   9-gon about 12 cm across.
2. **Robust objective** (docs/design.md section 7), per family and overall, on the first
   ``--objects`` entries of the env's default test catalogue
   (``ObjectSampler("test", pool_size=1000, pool_seed=0)``): cloud
   ``boundary_cloud(polygon, max(64, len(polygon)))`` on the true outline, 5 mm fingers,
   ``sigma`` = 1 mm, no clearance, seed 0, ``plan_cage(..., objective="robust")``. Seconds per
   plan (median, 95th percentile over the objects; one call each, JIT warm) and the robustness
   reached (median, 10th percentile), every plan scored by
   ``robust_success(shape, fingers, 0.001, samples=1024, seed=12345)``: draws independent of
   the search's, so no selection bias.
3. **Budgets.** The same objects with the search sizes ``screen``, ``rounds``, ``children`` and
   ``search_samples`` of :class:`analytic.robust_search.SearchSettings` scaled by a factor
   (0.25x ... 4x); ``shrink`` is set to ``0.6 ** (4 / rounds)`` so that the step schedule spans
   the same range (2 sigma down to about 0.4 sigma) whatever the number of rounds, and one row
   keeps the default ``shrink`` at 4x; each is ``plan_cage(..., search=settings)`` (1x is
   ``SearchSettings()``, the default).

Goals: at most 0.5 s per robust plan on one core, 0.1 s stretch.
"""

from __future__ import annotations

import os

# Before numpy and numba load (importing any analytic module loads both): one core.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass, replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from analytic.checks import positive_int, seed_int  # noqa: E402
from analytic.files import atomic_write_text, out_folder  # noqa: E402
from analytic.geometry import random_star_polygon  # noqa: E402
from analytic.planner import boundary_cloud, plan_cage  # noqa: E402
from analytic.robust import robust_success  # noqa: E402
from analytic.robust_search import SearchSettings  # noqa: E402
from analytic.shape import ConvexShape  # noqa: E402

FINGER_RADIUS_M = 0.005
SIGMA_M = 0.001
SCORE_SAMPLES = 1024
SCORE_SEED = 12345
GOAL_S, STRETCH_S = 0.5, 0.1
#: (label, factor, keep the default shrink)
BUDGETS = [
    ("0.25x", 0.25, False),
    ("0.5x", 0.5, False),
    ("1x (default)", 1.0, False),
    ("2x", 2.0, False),
    ("4x", 4.0, False),
    ("4x, shrink 0.6", 4.0, True),
]
QUICK_BUDGETS = [BUDGETS[0], BUDGETS[2]]


def scaled_settings(factor: float, keep_shrink: bool = False) -> SearchSettings:
    """``SearchSettings()`` with screen, rounds, children and search_samples times ``factor``."""
    d = SearchSettings()
    rounds = max(1, round(d.rounds * factor))
    shrink = d.shrink if keep_shrink else d.shrink ** (d.rounds / rounds)
    return replace(
        d,
        screen=max(1, round(d.screen * factor)),
        rounds=rounds,
        children=max(1, round(d.children * factor)),
        search_samples=max(1, round(d.search_samples * factor)),
        shrink=shrink,
    )


@dataclass
class Run:
    family: str
    seconds: float  # CPU seconds of the process (one thread: the one-core cost)
    wall: float  # wall-clock seconds (inflated when other jobs share the cores)
    robustness: float  # independent score (SCORE_SAMPLES draws); 0 when no cage was found
    planner_robustness: float  # the planner's own estimate
    evaluations: int


def exhaustive_table(quick: bool, seed: int) -> str:
    rng = np.random.default_rng(seed)
    poly = random_star_polygon(rng, 9, semi_axes_m=(0.06, 0.04))
    sizes = [42, 347] if quick else [42, 347, 599, 757]
    repeats = 1 if quick else 3
    plan_cage(boundary_cloud(poly, 30))  # JIT warm-up
    plan_cage(boundary_cloud(poly, 30), method="normals")
    lines = [
        "| n | method | seconds per plan (wall) | CPU seconds per plan | triplets examined "
        "per second (wall) | closure | Exp. (5) (mm) |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in sizes:
        cloud = boundary_cloud(poly, n) + rng.normal(0, 0.0003, (n, 2))
        for method in ("lemma1", "normals"):
            best = best_cpu = np.inf
            for _ in range(repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                plan = plan_cage(cloud, method=method)
                best = min(best, time.perf_counter() - t0)
                best_cpu = min(best_cpu, time.process_time() - c0)
            lines.append(
                f"| {n} | {method} | {best:.4f} | {best_cpu:.4f} | "
                f"{plan.triplets_examined / best:,.0f} | {plan.closure} | "
                f"{1000 * plan.margin:.2f} |"
            )
    return "\n".join(lines)


def test_objects(n: int):
    from cage_env.objects import ObjectSampler

    sampler = ObjectSampler("test", pool_size=1000, pool_seed=0)
    return [sampler.pool_entry(i) for i in range(n)]


def _score(shape: ConvexShape, fingers) -> float:
    if fingers is None:
        return 0.0
    return robust_success(shape, fingers, SIGMA_M, samples=SCORE_SAMPLES, seed=SCORE_SEED)


def robust_runs(objects, budgets, log=None) -> dict[str, list[Run]]:
    """Every budget on every object, through ``plan_cage(..., search=...)``."""
    warm = boundary_cloud([[0, 0], [0.1, 0], [0.05, 0.08]], 30)
    plan_cage(warm, objective="robust", sigma=SIGMA_M, finger_radius=FINGER_RADIUS_M)  # JIT
    out: dict[str, list[Run]] = {label: [] for label, _, _ in budgets}
    for i, obj in enumerate(objects):
        cloud = boundary_cloud(obj.polygon, max(64, len(obj.polygon)))
        shape = ConvexShape(obj.polygon, finger_radius=FINGER_RADIUS_M)
        for label, factor, keep_shrink in budgets:
            st = scaled_settings(factor, keep_shrink)
            t0, c0 = time.perf_counter(), time.process_time()
            plan = plan_cage(
                cloud,
                objective="robust",
                sigma=SIGMA_M,
                finger_radius=FINGER_RADIUS_M,
                seed=0,
                search=st,
            )
            dt, dc = time.perf_counter() - t0, time.process_time() - c0
            out[label].append(
                Run(
                    obj.family,
                    dc,
                    dt,
                    _score(shape, plan.fingers),
                    plan.robustness,
                    plan.evaluations,
                )
            )
        if log is not None and (i + 1) % 10 == 0:
            log(f"  {i + 1}/{len(objects)} objects")
    return out


def _q(x, p: float) -> float:
    return float(np.percentile(np.asarray(x, dtype=float), p))


def _groups(runs: list[Run]):
    fams = sorted({r.family for r in runs})
    return [(f, [r for r in runs if r.family == f]) for f in fams] + [("all", runs)]


def _family_cell(fam: str) -> str:
    """A table's first cell: the family, or ``**all**`` for the row of all objects."""
    return "**all**" if fam == "all" else fam


def _seconds_robustness(rs: list[Run]) -> tuple[np.ndarray, np.ndarray]:
    """CPU seconds per plan and the independent robustness score of the runs ``rs``: (n,) each."""
    return np.array([r.seconds for r in rs], dtype=float), np.array([r.robustness for r in rs])


def robust_table(runs: list[Run]) -> str:
    lines = [
        "| family | objects | CPU s per plan, median | CPU s per plan, p95 | wall s, median "
        "| wall s, p95 | robustness, median | robustness, p10 | robustness, min | objects "
        "below 0.9 | planner's own estimate, median |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for fam, rs in _groups(runs):
        s, p = _seconds_robustness(rs)
        w = [r.wall for r in rs]
        lines.append(
            f"| {_family_cell(fam)} | {len(rs)} | {_q(s, 50):.3f} | {_q(s, 95):.3f} | "
            f"{_q(w, 50):.3f} | {_q(w, 95):.3f} | {_q(p, 50):.3f} | "
            f"{_q(p, 10):.3f} | {min(p):.3f} | "
            f"{sum(x < 0.9 for x in p)} | "
            f"{_q([r.planner_robustness for r in rs], 50):.3f} |"
        )
    return "\n".join(lines)


def budget_table(runs: dict[str, list[Run]], budgets) -> str:
    base = runs.get(BUDGETS[2][0])
    lines = [
        "| budget | screen / rounds / children / search_samples / shrink | evaluations, "
        "median | CPU s per plan, median | CPU s per plan, p95 | robustness, median | "
        "robustness, p10 | robustness, mean | robustness, min | mean change vs 1x "
        "(paired, +- se) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, factor, keep_shrink in budgets:
        rs = runs[label]
        st = scaled_settings(factor, keep_shrink)
        s, p = _seconds_robustness(rs)
        ev = [r.evaluations for r in rs if r.evaluations >= 0]
        ev_s = f"{_q(ev, 50):,.0f}" if ev else "-"
        if base is None or label == BUDGETS[2][0]:
            diff = "-"
        else:
            d = p - _seconds_robustness(base)[1]
            diff = f"{d.mean():+.4f} +- {d.std(ddof=1) / np.sqrt(len(d)):.4f}"
        lines.append(
            f"| {label} | {st.screen} / {st.rounds} / {st.children} / "
            f"{st.search_samples} / {st.shrink:.3f} | {ev_s} | {_q(s, 50):.3f} | "
            f"{_q(s, 95):.3f} | {np.median(p):.3f} | {_q(p, 10):.3f} | "
            f"{p.mean():.4f} | {p.min():.3f} | {diff} |"
        )
    return "\n".join(lines)


def budget_family_table(runs: dict[str, list[Run]], budgets) -> str:
    labels = [b[0] for b in budgets]
    lines = ["| family | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    fams = [f for f, _ in _groups(runs[labels[0]])]
    for fam in fams:
        cells = []
        for label in labels:
            rs = [r for r in runs[label] if fam == "all" or r.family == fam]
            s, p = _seconds_robustness(rs)
            cells.append(f"{_q(s, 50):.3f} s / {_q(p, 10):.3f}")
        lines.append(f"| {_family_cell(fam)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="CI: one repeat, smaller clouds, 10 objects, budgets 0.25x and 1x; prints only",
    )
    ap.add_argument("--seed", type=seed_int, default=0, help="seed of the exhaustive-search clouds")
    ap.add_argument(
        "--objects",
        type=positive_int,
        default=None,
        help="test-catalogue entries for the robust tables (default 100, quick 10)",
    )
    ap.add_argument("--out", type=out_folder, default=Path("results"))
    args = ap.parse_args(argv)
    n_obj = args.objects if args.objects is not None else (10 if args.quick else 100)
    budgets = QUICK_BUDGETS if args.quick else BUDGETS
    t_start = time.perf_counter()
    load0 = os.getloadavg()[0]

    def log(msg):
        print(msg, flush=True)

    table_a = exhaustive_table(args.quick, args.seed)
    log(table_a)
    t_a = time.perf_counter() - t_start
    objects = test_objects(n_obj)
    runs = robust_runs(objects, budgets, log=log)
    base = runs[BUDGETS[2][0]]
    table_b = robust_table(base)
    table_c = budget_table(runs, budgets)
    table_d = budget_family_table(runs, budgets)
    total = time.perf_counter() - t_start
    cmd = (
        "python -m experiments.bench_planner"
        + (" --quick" if args.quick else "")
        + (f" --objects {args.objects}" if args.objects is not None else "")
    )
    ok = _q([r.seconds for r in base], 95) <= GOAL_S
    text = f"""# Planner benchmark

Made by `{cmd}` ({total:.0f} s in all, {t_a:.0f} s of it the exhaustive table; one core,
{platform.processor() or platform.machine()}, load average {load0:.1f} at the start and
{os.getloadavg()[0]:.1f} at the end on a shared 2-core machine). Wall times are inflated when
other jobs share the cores; CPU seconds of the (single-threaded) process are the one-core cost.

## Exhaustive triplet search (the paper's objective)

Noisy (0.3 mm) clouds of a random convex 9-gon about 12 cm across, point fingers, best of
{1 if args.quick else 3}.

{table_a}

## Robust objective: robustness reached against time spent

**Goals: at most {GOAL_S} s per object on one core, {STRETCH_S} s stretch.** The default
planner's 95th percentile (CPU seconds) is {"within" if ok else "over"} the goal.

The first {n_obj} objects of the env's default test catalogue
(`ObjectSampler("test", pool_size=1000, pool_seed=0)`), planned on
`boundary_cloud(polygon, max(64, len(polygon)))` of the true outline with
`plan_cage(cloud, objective="robust", sigma=0.001, finger_radius=0.005, seed=0)` (no
clearance). Seconds: one call per object, JIT warm, CPU time of the process and wall time.
Robustness: every plan scored by
`robust_success(shape, fingers, 0.001, samples={SCORE_SAMPLES}, seed={SCORE_SEED})` (draws
independent of the search; standard error at most 0.016, 0.009 near 0.9); the last column is
the planner's own 256-draw estimate. The test catalogue keeps only objects whose robustness
by this very planner (its own estimate, seed 0, 64 points) is at least 0.9, so these numbers
are conditioned on the default planner succeeding; the budgets below compare on the same
objects.

{table_b}

### Search budgets

`screen`, `rounds`, `children` and `search_samples` of `SearchSettings` scaled by the factor;
`shrink = 0.6 ** (4 / rounds)` keeps the step schedule's range (the last row keeps 0.6, so
its extra rounds take ever smaller steps). The other settings (96 contact and 256 random
seeds, 8 elites, 4 final candidates on 256 draws) are the defaults; every budget is
`plan_cage(..., objective="robust", search=settings)`; evaluations are placements given to
the exact evaluator (`plan.evaluations`).

{table_c}

Per family: median CPU seconds per plan / 10th percentile of robustness.

{table_d}
"""
    print(text)
    if args.quick:
        if not all(r.robustness > 0 for r in base):
            raise RuntimeError(
                "quick failed: the robust planner found no cage of some test-catalogue object"
            )
        return
    out = Path(args.out)
    atomic_write_text(out / "bench_planner.md", text)  # it makes the folder


if __name__ == "__main__":
    main()
