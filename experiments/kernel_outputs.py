"""Whether a change to the evaluator's kernels changed any of their outputs, bit for bit.

A speed-up of the kernels is meant to leave every verdict, angle and margin as it was. This
computes a battery of kernel outputs at a git revision (``--before``, in a temporary ``git
worktree``; this file runs there with that revision's ``analytic`` on its path) and in the
working tree, and compares them array by array (NaN equal to NaN). The battery
(:func:`battery`): random convex objects (points on ellipses and Gaussian clouds' hulls, 3-40
of them, finger radii 0, 2, 5 and 10 mm), 300 placements around each (three fingers at random
angles and radii near the object), every mode of the evaluator on them through its public
functions, the planner's pair tables and, on every tenth object, a refinement
(:func:`analytic.robust_search.refine_placements`: its survivors, their scores and its
evaluations). It writes ``kernel_outputs.md`` into ``--out`` (default ``results``) and exits
with status 1 when an array differs.

``python -m experiments.kernel_outputs --before <revision>`` (``--objects``, default 400;
``--smoke``: 20 objects, ``--out runs/smoke``)
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["battery", "compare", "main"]

ROOT = Path(__file__).resolve().parents[1]  # this tree, also when run as a file elsewhere


def battery(objects: int, seed: int = 123) -> dict[str, np.ndarray]:
    """The battery's outputs by name (``"<object>_<what>"``), from the ``analytic`` on the
    path, through its public functions only (the same names at every revision since the
    warm-started evaluator): every column of :func:`~analytic.evaluate_batch` (the complete
    mode) and of :func:`~analytic.translational_batch`, the verdicts and margins of
    :func:`analytic.evaluator.complete_verdicts` (the verdict mode), the counts of
    :func:`analytic.evaluator.complete_counts` on 32 draws of 2 mm (the verdict-only mode),
    the planner's :func:`analytic.planner.pair_tables` and a refinement.

    >>> out = battery(2)
    >>> sorted(out)[:3], out["0_complete"].shape
    (['0_complete', '0_counts', '0_pairs'], (300, 10))
    """
    from analytic import ConvexShape, evaluate_batch, translational_batch
    from analytic.evaluator import complete_counts, complete_verdicts
    from analytic.planner import pair_tables
    from analytic.robust import finger_errors
    from analytic.robust_search import refine_placements

    rng = np.random.default_rng(seed)
    out: dict[str, np.ndarray] = {}
    for t in range(objects):
        n = int(rng.integers(3, 40))
        if t % 3 == 0:
            a = np.sort(rng.uniform(0, 2 * np.pi, n))
            pts = np.stack([np.cos(a) * rng.uniform(0.5, 1.5), np.sin(a)], axis=1) * 0.04
        else:
            pts = rng.normal(size=(n, 2)) * 0.03
        r = (0.0, 0.005, 0.002, 0.01)[t % 4]
        try:
            shape = ConvexShape(pts, finger_radius=r)
        except ValueError:  # a degenerate draw: no object
            continue
        reach = np.max(np.linalg.norm(shape.vertices - shape.centroid, axis=1))
        k = 300
        ang = rng.uniform(0, 2 * np.pi, (k, 1)) + np.array([0.0, 2.1, 4.2])
        ang = ang + rng.normal(0, 0.3, (k, 3))
        rad = reach * rng.uniform(0.6, 1.3, (k, 3)) + r
        local = np.stack([np.cos(ang) * rad, np.sin(ang) * rad], axis=-1)
        fingers = local + shape.centroid  # (k, 3, 2) world frame, metres
        b = evaluate_batch(shape, fingers)
        cols = [b.valid, b.penetration, b.translational, b.complete, b.margin, b.score]
        out[f"{t}_complete"] = np.column_stack(
            [np.asarray(c, dtype=float) for c in cols] + [b.rotation_range, b.escape_angle]
        )
        tb = translational_batch(shape, fingers)
        out[f"{t}_translational"] = np.column_stack([tb.translational, tb.margin])
        ok, margin = complete_verdicts(shape, fingers, with_margin=True)
        out[f"{t}_verdicts"] = np.column_stack([ok, margin])
        eps = finger_errors(0.002, 32, np.random.default_rng(t))
        out[f"{t}_counts"] = np.column_stack(complete_counts(shape, fingers[:60], eps))
        _, v, okp, xx, xy = pair_tables(shape, fingers[:20].reshape(-1, 2))
        out[f"{t}_pairs"] = np.stack([v, okp.astype(float), xx, xy])
        if t % 10 == 0:
            ref = refine_placements(
                shape,
                fingers[:4],
                eps,
                np.random.default_rng(t),
                step=0.004,
                children=8,
                rounds=4,
                until="rounds",
                rank="margin",
            )
            out[f"{t}_refined"] = np.concatenate(
                [ref.fingers.ravel(), ref.score, [ref.evaluations]]
            )
    return out


def compare(before: dict[str, np.ndarray], now: dict[str, np.ndarray]) -> list[str]:
    """The names whose arrays differ in dtype, shape or any bit (so -0.0 differs from 0.0,
    and a NaN equals a NaN of the same bits), and those that one side lacks.

    >>> a = {"x": np.array([1.0, np.nan]), "y": np.zeros(2)}
    >>> compare(a, {"x": np.array([1.0, np.nan]), "y": np.array([0.0, -0.0])})
    ['y']
    >>> compare(a, {"x": a["x"]}), compare(a, {"x": a["x"], "y": np.zeros(2, np.float32)})
    (['y'], ['y'])
    """
    names = sorted(set(before) | set(now))
    return [
        k
        for k in names
        if k not in before
        or k not in now
        or before[k].dtype != now[k].dtype
        or before[k].shape != now[k].shape
        or before[k].tobytes() != now[k].tobytes()
    ]


def _dump(path: str, objects: int) -> None:
    import analytic

    out = battery(objects)
    out["analytic_file"] = np.array(analytic.__file__)  # which tree's analytic made it
    np.savez(path, **out)


def _dump_main(argv: list[str]) -> None:
    """The battery's own run (``--dump <file> --objects <n>``), in the tree of a revision: it
    imports nothing from this module's tree beyond ``analytic``'s stable API (that tree's
    ``analytic`` may lack today's helpers, such as the argparse types of ``main``)."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--dump", required=True)
    ap.add_argument("--objects", type=int, required=True)
    a = ap.parse_args(argv)
    _dump(a.dump, a.objects)


def main(argv: list[str] | None = None) -> Path:
    from analytic.checks import positive_int
    from analytic.files import out_folder

    ap = argparse.ArgumentParser(description="the kernels' outputs before and after a change")
    ap.add_argument("--before", required=True, help="git revision to compare with")
    ap.add_argument("--objects", type=positive_int, default=400)
    ap.add_argument("--out", type=out_folder, default=None)
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args(argv)
    objects = 20 if a.smoke else a.objects
    from experiments import revision, worktree, write_lines  # not in --dump (in the worktree)

    short = revision(a.before)
    with worktree(short) as tree, tempfile.TemporaryDirectory() as tmp:
        files = {}
        for side, cwd in (("before", tree), ("now", ROOT)):
            files[side] = Path(tmp) / f"{side}.npz"
            cmd = [sys.executable, str(Path(__file__).resolve()), "--dump", str(files[side])]
            cmd += ["--objects", str(objects)]
            path = os.pathsep.join([str(cwd), *filter(None, [os.environ.get("PYTHONPATH")])])
            subprocess.run(cmd, cwd=cwd, env={**os.environ, "PYTHONPATH": path}, check=True)
        runs = {side: dict(np.load(files[side])) for side in files}
        for side, cwd in (("before", tree), ("now", ROOT)):  # each side's own analytic
            made = Path(str(runs[side].pop("analytic_file"))).resolve()
            if not made.is_relative_to(Path(cwd).resolve()):
                raise SystemExit(f"the {side} battery imported analytic from {made}, not {cwd}")
        before, now = runs["before"], runs["now"]
    differ = compare(before, now)
    cmd = f"python -m experiments.kernel_outputs --before {a.before}"
    cmd += " --smoke" if a.smoke else ("" if objects == 400 else f" --objects {objects}")
    lines = [
        "# The evaluator's kernel outputs before and after a change",
        "",
        f"Command: `{cmd}`: {len(before)} arrays at `{short}` and {len(now)} in the working "
        f"tree, from {objects} random objects (every mode of the evaluator, the planner's "
        "pair tables, and a refinement on every tenth object; `experiments.kernel_outputs."
        "battery`), compared bit for bit.",
        "",
        f"**{len(differ)} of {len(set(before) | set(now))} arrays differ**"
        + (": " + ", ".join(differ[:20]) + (" ..." if len(differ) > 20 else "") if differ else "."),
    ]
    path = write_lines(a, "kernel_outputs.md", lines)
    print("\n".join(lines))
    if differ:
        raise SystemExit(1)
    return path


if __name__ == "__main__":
    if "--dump" in sys.argv[1:]:
        _dump_main(sys.argv[1:])
    else:
        main()
