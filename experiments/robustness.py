"""The paper's central claim, measured: how finger-position error breaks each kind of cage.

Run: ``python -m experiments.robustness`` (``--smoke`` for the CI run). Writes
``results/robustness.md`` and ``results/robustness.png``.

For held-out objects (the first entries of the environment's default ``test`` catalogue, or of
``hard`` with ``--set hard``) and disc fingers of radius ``r``, these placements are compared:

- ``paper``: the paper's margin-optimal placement (Lemma 1, Exp. (5), then Exp. (8));
- ``paper_verified``: the same, choosing by Exp. (8) only among triplets that the evaluator
  finds to be complete cages (``require_complete=True``, beyond the paper);
- ``complete_margin``: the planner with ``objective="complete"`` (largest actual breaking
  margin among the best Exp. (5) triplets, beyond the paper);
- ``robust``: the robust planner (``objective="robust"``, planned for sigma = 1 mm, every
  finger at least the clearance from the object), beyond the paper;
- ``centroid_triangle``: the "daily cage" heuristic: an equilateral triangle of fingers around
  the object's centroid, each finger the clearance outside the object along its ray;
- ``random_cage``: a random near-contact triplet of boundary points that is a complete cage.

Every placement keeps a clearance (default 2 mm) between fingers and object, since a finger
that lands on the object fails. Each finger is then perturbed by independent Gaussian noise of
standard deviation sigma (0 to 10 mm, per axis), and the success rate is the share of
perturbed placements that are still complete cages (a perturbed finger inside the object
counts as a failure), all decided
by the one evaluator, ``analytic.evaluate_batch``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from analytic import ConvexShape, evaluate, evaluate_batch
from analytic.checks import nonnegative_float, positive_int, seed_int
from analytic.files import atomic_write_text, out_folder, save_figure
from analytic.planner import boundary_cloud, plan_cage

METHODS = (
    "paper",
    "paper_verified",
    "complete_margin",
    "robust",
    "centroid_triangle",
    "random_cage",
)
ROBUST_SIGMA_M = 0.001  # (metres) the finger error the robust planner plans for


def centroid_triangle_fingers(shape: ConvexShape, phase_rad: float, gap_m: float = 0.001):
    """Three fingers at 120 degrees around the centroid, each ``gap_m`` outside the (dilated)
    object along its ray. (3, 2) world metres."""
    from shapely.geometry import LineString, Polygon

    poly = Polygon(shape.vertices).buffer(shape.finger_radius + gap_m, quad_segs=32)
    far = 10 * np.sqrt(shape.area) + shape.diameter
    out = []
    for k in range(3):
        u = np.array([np.cos(phase_rad + 2 * np.pi * k / 3), np.sin(phase_rad + 2 * np.pi * k / 3)])
        ray = LineString([shape.centroid, shape.centroid + far * u])
        hit = ray.intersection(poly.exterior)
        pts = np.array(
            [hit.coords[0]] if hit.geom_type == "Point" else [g.coords[0] for g in hit.geoms]
        )
        out.append(pts[np.argmax(np.linalg.norm(pts - shape.centroid, axis=1))])
    return np.array(out)


def random_complete_cage(
    shape: ConvexShape, cloud: np.ndarray, rng, clearance_m: float, tries: int = 400
):
    """A random triplet of cloud points (moved out to touch with disc fingers) that is a
    complete cage, or None."""
    from analytic.planner import project_to_hull

    q, nrm = project_to_hull(shape, cloud)
    cand = q + (shape.finger_radius + clearance_m) * nrm
    idx = np.array([rng.choice(len(cand), 3, replace=False) for _ in range(tries)])
    comp = evaluate_batch(shape, cand[idx]).complete
    good = np.flatnonzero(comp)
    return None if good.size == 0 else cand[idx[good[0]]]


def placements_for(obj_polygon, r, clearance, rng):
    shape = ConvexShape(obj_polygon, finger_radius=r)
    cloud = boundary_cloud(shape.vertices, 120)
    out = {}
    out["paper"] = plan_cage(cloud, finger_radius=r, clearance=clearance).fingers
    p = plan_cage(cloud, finger_radius=r, clearance=clearance, require_complete=True)
    out["paper_verified"] = p.fingers if p.complete else None
    p = plan_cage(
        cloud,
        finger_radius=r,
        clearance=clearance,
        objective="complete",
        region=0.8,
        complete_candidates=24,
    )
    out["complete_margin"] = p.fingers if p.complete else None
    p = plan_cage(
        cloud, finger_radius=r, clearance=clearance, objective="robust", sigma=ROBUST_SIGMA_M
    )
    out["robust"] = p.fingers
    out["centroid_triangle"] = centroid_triangle_fingers(
        shape, rng.uniform(0, 2 * np.pi), clearance
    )
    out["random_cage"] = random_complete_cage(shape, cloud, rng, clearance)
    return shape, out


def run(
    n_objects: int,
    n_samples: int,
    sigmas_m,
    r: float,
    clearance: float,
    seed: int,
    progress=True,
    object_set: str = "test",
):
    from cage_env.objects import ObjectSampler

    sampler = ObjectSampler(object_set, pool_size=1000, pool_seed=0)
    succ = {m: np.zeros(len(sigmas_m)) for m in METHODS}
    counts = {m: 0 for m in METHODS}
    base_complete = {m: 0 for m in METHODS}
    it = range(n_objects)
    if progress:
        try:
            from tqdm import tqdm

            it = tqdm(it, desc="objects", file=sys.stderr)
        except ImportError:
            pass
    for i in it:
        # one stream per object, so that one method's draws never shift another object's
        rng = np.random.default_rng([seed, i])
        obj = sampler.pool_entry(i)
        if not obj.cageable:
            continue
        shape, places = placements_for(obj.polygon, r, clearance, rng)
        for m, f in places.items():
            if f is None:
                continue
            counts[m] += 1
            base_complete[m] += evaluate(shape, f).complete
            noise = rng.normal(size=(len(sigmas_m), n_samples, 3, 2))
            batch = f[None, None] + np.asarray(sigmas_m)[:, None, None, None] * noise
            comp = evaluate_batch(shape, batch.reshape(-1, 3, 2)).complete
            succ[m] += comp.reshape(len(sigmas_m), n_samples).mean(axis=1)
    rates = {m: succ[m] / max(counts[m], 1) for m in METHODS}
    return rates, counts, base_complete


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", type=positive_int, default=100, help="held-out objects")
    ap.add_argument("--samples", type=positive_int, default=200, help="perturbations per sigma")
    ap.add_argument("--finger-radius", type=nonnegative_float, default=0.005, help="metres")
    ap.add_argument("--clearance", type=nonnegative_float, default=0.002, help="metres")
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument(
        "--set", default="test", choices=("test", "hard", "train"), help="object catalogue"
    )
    ap.add_argument("--out", type=out_folder, default=Path("results"))
    ap.add_argument("--smoke", action="store_true", help="a few objects, for CI")
    args = ap.parse_args(argv)
    if args.smoke:
        args.objects, args.samples = 4, 20
    sigmas_mm = (
        np.array([0, 0.25, 0.5, 1, 1.5, 2, 3, 4, 6, 8, 10])
        if not args.smoke
        else np.array([0, 1, 4])
    )
    t0 = time.perf_counter()
    rates, counts, base = run(
        args.objects,
        args.samples,
        sigmas_mm / 1000.0,
        args.finger_radius,
        args.clearance,
        args.seed,
        progress=not args.smoke,
        object_set=args.set,
    )
    dt = time.perf_counter() - t0
    cmd = (
        "python -m experiments.robustness"
        + (" --smoke" if args.smoke else "")
        + (f" --set {args.set}" if args.set != "test" else "")
    )
    head = (
        "| placement | objects | complete at sigma 0 | "
        + " | ".join(f"{s:g} mm" for s in sigmas_mm)
        + " |"
    )
    lines = [head, "|" + "---|" * (3 + len(sigmas_mm))]
    for m in METHODS:
        lines.append(
            f"| {m} | {counts[m]} | {base[m]}/{counts[m]} | "
            + " | ".join(f"{100 * x:.1f}%" for x in rates[m])
            + " |"
        )
    table = "\n".join(lines)
    text = (
        f"Made by `{cmd}` ({dt:.0f} s). Complete-cage success rate under Gaussian finger "
        f"error (per-axis sigma), {args.samples} perturbations per object and sigma, "
        f"finger radius {1000 * args.finger_radius:g} mm, clearance "
        f"{1000 * args.clearance:g} mm, the first {args.objects} objects of the default "
        f"`{args.set}` catalogue, seed {args.seed}. The robust planner plans for "
        f"{1000 * ROBUST_SIGMA_M:g} mm.\n\n{table}\n"
    )
    print(text)
    if args.smoke:
        if not all(counts[m] > 0 for m in ("paper", "centroid_triangle", "robust")):
            raise RuntimeError(
                f"smoke failed: a baseline placed nothing (objects per method: {counts})"
            )
        if counts["paper_verified"] and rates["paper_verified"][0] != 1.0:
            raise RuntimeError(
                "smoke failed: paper_verified placements are not all complete "
                f"cages at sigma 0 (rate {rates['paper_verified'][0]})"
            )
        for m in METHODS:
            if counts[m] and not 0.0 <= rates[m].min() <= rates[m].max() <= 1.0:
                raise RuntimeError(f"smoke failed: {m} success rates outside [0, 1]: {rates[m]}")
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "robustness" if args.set == "test" else f"robustness_{args.set}"
    atomic_write_text(out / f"{stem}.md", text)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for m in METHODS:
        ax.plot(sigmas_mm, 100 * rates[m], marker="o", ms=3, label=f"{m} (n={counts[m]})")
    ax.set_xlabel("finger position error sigma (mm, per axis)")
    ax.set_ylabel("complete cages kept (%)")
    ax.set_title(f"Robustness to finger error ({cmd})", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out / f"{stem}.png", dpi=130)


if __name__ == "__main__":
    main()
