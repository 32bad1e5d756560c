"""Calibration of the object sets: achievable robustness of every catalogue draw.

Builds the default catalogues (``object_seed=0``, 1000 entries each of ``train``, ``test`` and
``hard``, 5 mm fingers) exactly as the env does, which runs the privileged robust planner
(:func:`cage_env.catalogue.achievable_robustness`, 1 mm finger error) on every draw, and

- writes ``cage_env/robustness_table.json`` (the table that keeps ``reset`` fast; it ships with
  the package), unless ``--no-table``; the table also holds the *validation* catalogues (the
  ``train``, ``edge``, ``beyond`` and ``beyond_near`` sets with ``object_seed=1``,
  :data:`VALIDATION`, which
  the learned agents' training curves and tuning scripts use), so that building a validation
  env does not spend minutes recomputing it;
- writes ``results/object_sets.md``: per set and family, the draws, the fraction that pass the
  bar (robustness >= 0.9), and the distribution of achievable robustness (the table in
  ``cage_env/README.md`` is this one).

``python -m experiments.object_sets`` (about 10 minutes on 2 cores); ``--smoke`` builds 12
entries per set into a temporary folder and checks that every kept train/test entry passes;
``--validation-only`` computes only the validation catalogues (``--validation-set NAME``: only
that one) and merges their values into the shipped table (the other values are kept as they
are; about 1 minute each on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import tempfile
import time
from pathlib import Path

import numpy as np

from analytic.checks import positive_int
from analytic.files import atomic_write_text, out_folder

SETS = ("train", "test", "hard")
#: (set, object_seed) of each validation catalogue (agents.scorer.train.Validation)
VALIDATION = (("train", 1), ("edge", 1), ("beyond", 1), ("beyond_near", 1))


def _chunk(args):
    object_set, lo, hi, seed = args
    from cage_env import catalogue
    from cage_env.objects import ObjectSampler

    catalogue.use_shipped_table(False)  # recompute every value: this rebuilds the table
    s = ObjectSampler(object_set, hi, seed)
    entries = []
    for i in range(lo, hi):
        obj = s.pool_entry(i)
        r = catalogue.achievable_robustness(obj.polygon)
        entries.append((obj.family, r))
    return object_set, entries, s.draws, catalogue.memoised()


def _quantiles(v):
    q = np.quantile(v, [0.05, 0.25, 0.5, 0.75]) if len(v) else [np.nan] * 4
    return " / ".join(f"{x:.2f}" for x in q)


def calibrate(pool_size: int, seed: int = 0, workers: int = 2, sets=SETS):
    """Per set: the kept entries [(family, robustness)], every draw [(family, r, passed)], and
    the table of every value computed {key: robustness}."""
    jobs = []
    step = max(1, pool_size // (4 * workers))
    for st in sets:
        for lo in range(0, pool_size, step):
            jobs.append((st, lo, min(pool_size, lo + step), seed))
    kept = {st: [] for st in sets}
    draws = {st: [] for st in sets}
    table = {}
    ctx = mp.get_context("spawn")
    with ctx.Pool(workers) as pool:
        for st, ent, dr, memo in pool.imap(_chunk, jobs):
            kept[st] += ent
            draws[st] += dr
            table.update(memo)
    return kept, draws, table


def write_report(kept, draws, path: Path, command: str, seconds: float) -> str:
    from cage_env.catalogue import ROBUSTNESS_BAR

    lines = [
        "# Object sets: achievable robustness of every draw",
        "",
        f"Command: `{command}` ({seconds / 60:.1f} min). Achievable robustness = the "
        "privileged robust planner's robustness (probability that its cage stays a valid "
        "complete cage under 1 mm Gaussian finger error per axis, 256 fresh draws) on the true "
        "outline, 5 mm disc fingers. `train` and `test` keep a draw only if it is at least "
        f"{ROBUSTNESS_BAR}; `hard` keeps only the draws of its families (sticks, thin ellipses, "
        "near-rectangles, needle triangles) that are below it.",
        "",
        "| set | family | draws | pass (>= 0.9) | kept | robustness of draws: 5% / 25% / 50% / "
        "75% | robustness of kept: 5% / 50% |",
        "|---|---|---|---|---|---|---|",
    ]
    for st in SETS:
        fams = sorted({f for f, _, _ in draws[st]})
        for fam in fams + ["all"]:
            d = [r for f, r, _ in draws[st] if fam in ("all", f)]
            p = [ok for f, _, ok in draws[st] if fam in ("all", f)]
            k = [r for f, r in kept[st] if fam in ("all", f)]
            kq = np.quantile(k, [0.05, 0.5]) if k else [np.nan, np.nan]
            lines.append(
                f"| {st} | {fam} | {len(d)} | {100 * np.mean(p):.0f}% | {len(k)} | "
                f"{_quantiles(d)} | {kq[0]:.2f} / {kq[1]:.2f} |"
            )
    text = "\n".join(lines) + "\n"
    atomic_write_text(path, text)
    return text


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="12 entries per set, no table")
    ap.add_argument("--pool-size", type=positive_int, default=1000)
    ap.add_argument("--workers", type=positive_int, default=2)
    ap.add_argument("--out", type=out_folder, default=Path("results"))
    ap.add_argument("--no-table", action="store_true", help="do not write the shipped table")
    ap.add_argument(
        "--validation-only",
        action="store_true",
        help="compute only the validation catalogue and merge it into the shipped table",
    )
    ap.add_argument(
        "--validation-set",
        action="append",
        choices=[st for st, _ in VALIDATION],
        default=None,
        help="with --validation-only: only this set's catalogue (repeat for several; default all)",
    )
    args = ap.parse_args(argv)
    if args.validation_set and not args.validation_only:
        ap.error("--validation-set needs --validation-only")
    from cage_env.catalogue import ROBUSTNESS_BAR, load_table, table_path

    def validation_table() -> dict:
        out = {}
        for st, seed in VALIDATION:
            if args.validation_set and st not in args.validation_set:
                continue
            kept, draws, table = calibrate(
                args.pool_size, seed=seed, workers=args.workers, sets=(st,)
            )
            passed = np.mean([ok for _, _, ok in draws[st]])
            print(
                f"{st} (object_seed={seed}): {len(kept[st])} entries from {len(draws[st])} "
                f"draws ({100 * passed:.0f}% pass)",
                flush=True,
            )
            out.update(table)
        return out

    def write_table(table: dict) -> None:
        data = {
            "about": "achievable robustness (cage_env.catalogue) keyed by outline_key; "
            "made by python -m experiments.object_sets",
            "robustness": dict(sorted(table.items())),
        }
        atomic_write_text(table_path(), json.dumps(data, indent=0) + "\n")
        print(f"wrote {table_path()} ({len(table)} outlines)")

    if args.validation_only:
        if args.smoke or args.no_table:
            ap.error("--validation-only writes the table: not with --smoke or --no-table")
        t0 = time.perf_counter()
        merged = {**load_table(table_path()), **validation_table()}
        print(f"validation catalogue in {time.perf_counter() - t0:.0f} s")
        write_table(merged)
        return

    n = 12 if args.smoke else args.pool_size
    out = Path(tempfile.mkdtemp()) if args.smoke else Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    kept, draws, table = calibrate(n, workers=args.workers)
    seconds = time.perf_counter() - t0
    cmd = "python -m experiments.object_sets" + (" --smoke" if args.smoke else "")
    print(write_report(kept, draws, out / "object_sets.md", cmd, seconds))
    for st in SETS:
        bad = [r for _, r in kept[st] if (r < ROBUSTNESS_BAR) == (st != "hard")]
        if bad:
            raise RuntimeError(
                f"{len(bad)} kept {st} entries are on the wrong side of the bar: {bad[:5]}"
            )
        if len(kept[st]) != n:
            raise RuntimeError(f"{st}: {len(kept[st])} entries, expected {n}")
    if not (args.smoke or args.no_table):
        write_table({**table, **validation_table()})


if __name__ == "__main__":
    main()
