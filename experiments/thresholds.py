"""The paper's Figs. 7 and 11 on the paper box (a 50-60-70 degree triangle).

Run: ``python -m experiments.thresholds`` (``--smoke`` for CI). Writes
``results/thresholds.md`` and ``results/thresholds.png``.

Fig. 11: the paper box is rendered with the Kinect-like sensor, perceived, and planned with
region thresholds 1, 9/10 and 4/5 (Lemma 1, formula (8)); the three placements are drawn over
the depth image, with the evaluator's verdict on the true object.

Fig. 7: on the exact triangle (a dense, noise-free boundary cloud), the set of contact triplets
that reach the maximum of Exp. (5) is computed exhaustively, and compared with the altitudes:
the paper says the maximal regions on the edges are formed by the altitudes' intersections, and
that a ratio ``d_u / d_l`` equals the ratio of two angles. We report the regions, where the
altitude feet lie, and whether the statements hold under the readings we can make precise.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from analytic import ConvexShape, evaluate
from analytic.checks import positive_int, seed_int
from analytic.files import atomic_write_text, out_folder, save_figure
from analytic.perception import extract_boundary
from analytic.planner import boundary_cloud, caging_triplets, plan_cage, project_to_hull
from experiments.table1 import render_depth

REGIONS = (1.0, 0.9, 0.8)


def edge_position(shape: ConvexShape, p: np.ndarray) -> tuple[int, float]:
    """(edge index k, parameter t in [0, 1] from vertex k) of a boundary point."""
    v = shape.vertices
    best = (0, 0.0, np.inf)
    for k in range(len(v)):
        e = v[(k + 1) % len(v)] - v[k]
        t = float(np.clip(np.dot(p - v[k], e) / np.dot(e, e), 0, 1))
        d = float(np.linalg.norm(v[k] + t * e - p))
        if d < best[2]:
            best = (k, t, d)
    return best[0], best[1]


def fig7_analysis(polygon, n_points: int):
    """Maximal Exp. (5) regions on each edge vs the altitude feet. Returns (text, data)."""
    shape = ConvexShape(polygon)
    v = shape.vertices
    cloud = boundary_cloud(v, n_points)
    plan = plan_cage(cloud)
    q, _ = project_to_hull(shape, cloud)
    # all triplets within 1e-9 relative of the maximum: the plateau of Exp. (5)
    size, trip = caging_triplets(shape, q, plan.margin * (1 - 1e-9), limit=1_000_000)
    spans: dict[int, list[float]] = {}
    for i in np.unique(trip.ravel()):
        k, tt = edge_position(shape, q[i])
        spans.setdefault(k, []).append(tt)
    lengths = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    angles = []
    feet = []
    for k in range(3):
        a, b, c = v[k], v[(k + 1) % 3], v[(k + 2) % 3]
        feet.append(float(np.dot(c - a, b - a) / np.dot(b - a, b - a)))
        u, w = b - a, c - a
        angles.append(
            float(np.degrees(np.arccos(np.dot(u, w) / np.linalg.norm(u) / np.linalg.norm(w))))
        )
    lines = [
        f"Exact triangle, {n_points}-point noise-free cloud: max Exp. (5) = "
        f"{1000 * plan.margin:.2f} mm, reached by {size} triplets (a plateau, not a point).",
        "",
        "| edge (from vertex, angle there -> to vertex, angle there) | length (mm) | "
        "maximal region along the edge (mm from its start) | altitude foot (mm) | "
        "foot inside the region? |",
        "|---|---|---|---|---|",
    ]
    holds = []
    for k in range(3):
        lo, hi = (min(spans[k]), max(spans[k])) if k in spans else (np.nan, np.nan)
        foot = feet[k]
        inside = bool(lo - 1e-9 <= foot <= hi + 1e-9)
        holds.append(inside)
        lines.append(
            f"| {k} ({angles[k]:.0f} deg -> {angles[(k + 1) % 3]:.0f} deg) | "
            f"{1000 * lengths[k]:.1f} | {1000 * lo * lengths[k]:.1f} - "
            f"{1000 * hi * lengths[k]:.1f} | {1000 * foot * lengths[k]:.1f} | "
            f"{'yes' if inside else 'no'} |"
        )
    # the ratio statement: on each edge with a proper interval, the distances from the
    # interval's ends to the edge's ends, compared with the ratio of the end angles
    ratio_lines = []
    for k, ts in spans.items():
        lo, hi = min(ts), max(ts)
        if hi - lo < 1e-6:
            continue
        d_l, d_u = lo * lengths[k], (1 - hi) * lengths[k]
        ratio_lines.append(
            f"edge {k}: d_u / d_l = {d_u / d_l:.3f} (distances from the region "
            f"to the edge's ends); angle ratios "
            f"{angles[(k + 1) % 3] / angles[k]:.3f} and "
            f"{angles[k] / angles[(k + 1) % 3]:.3f}"
        )
    verdict = (
        "holds" if all(holds) else "does not hold"
    ) + " (read as: the foot of each altitude lies inside the maximal region on its edge)"
    lines += (
        ["", f"Reading 1 of Fig. 7, 'the maximal regions are formed by the altitudes': {verdict}."]
        + ["", "Reading 2, 'd_u / d_l is the ratio of the angles':"]
        + [f"- {x}" for x in ratio_lines]
    )
    return "\n".join(lines), dict(size=size, spans=spans, feet=feet, angles=angles)


def fig11(seed: int, width: int):
    depth, cam, info = render_depth("paper_box", width, seed)
    cloud = extract_boundary(depth, cam)
    truth = ConvexShape(info["object_polygon"])
    plans = [(reg, plan_cage(cloud, region=reg)) for reg in REGIONS]
    return depth, cam, cloud, truth, plans, float(info["object_height_m"])


def draw(path, depth, cam, cloud, truth, plans, top_m):
    """Placements over the depth image; outlines and fingers are drawn at the object's top
    height, where the camera sees the outline."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zt = cam.table_height_m + top_m
    fig, axes = plt.subplots(1, len(plans), figsize=(4 * len(plans), 4))
    for ax, (reg, plan) in zip(np.atleast_1d(axes), plans):
        ax.imshow(np.where(depth > 0, depth, np.nan), cmap="viridis")
        u, v, _ = cam.project(np.c_[cloud, np.full(len(cloud), zt)])
        ax.plot(u - 0.5, v - 0.5, ".", ms=1, color="w")
        tv = np.vstack([truth.vertices, truth.vertices[:1]])
        u, v, _ = cam.project(np.c_[tv, np.full(len(tv), zt)])
        ax.plot(u - 0.5, v - 0.5, "-", lw=0.7, color="k")
        if plan.fingers is not None:
            ev = evaluate(truth, plan.fingers)
            f = plan.fingers
            u, v, _ = cam.project(np.c_[f, np.full(3, zt)])
            col = "lime" if ev.complete else ("orange" if ev.valid else "red")
            ax.plot(np.r_[u, u[:1]] - 0.5, np.r_[v, v[:1]] - 0.5, "o-", ms=5, color=col)
            lab = "complete" if ev.complete else ("invalid" if not ev.valid else "not complete")
            ax.set_title(
                f"region {reg:g}: Exp.(5) {1000 * plan.chosen_margin:.1f} mm, "
                f"Exp.(8) {1000 * plan.exp8:.1f} mm\n{plan.region_size} triplets in "
                f"region; on true object: {lab}",
                fontsize=7,
            )
        ax.set_axis_off()
    fig.suptitle(
        "Paper box (Figs. 7, 11): placements for region thresholds "
        "(python -m experiments.thresholds)",
        fontsize=8,
    )
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    plt.close(fig)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument("--width", type=positive_int, default=320, help="depth image size (pixels)")
    ap.add_argument("--out", type=out_folder, default=Path("results"))
    ap.add_argument("--smoke", action="store_true", help="small image, coarse cloud (CI)")
    args = ap.parse_args(argv)
    from cage_env.objects import named_object

    t0 = time.perf_counter()
    tri = named_object("paper_box").polygon
    text7, data = fig7_analysis(tri, 120 if args.smoke else 600)
    depth, cam, cloud, truth, plans, top = fig11(args.seed, 96 if args.smoke else args.width)
    rows = [
        "| region | triplets in region | chosen Exp. (5) (mm) | Exp. (8) (mm) | "
        "complete on the true object |",
        "|---|---|---|---|---|",
    ]
    for reg, p in plans:
        comp = evaluate(truth, p.fingers).complete if p.fingers is not None else False
        rows.append(
            f"| {reg:g} | {p.region_size} | {1000 * p.chosen_margin:.2f} | "
            f"{1000 * p.exp8:.2f} | {comp} |"
        )
    cmd = "python -m experiments.thresholds" + (" --smoke" if args.smoke else "")
    text = (
        f"Made by `{cmd}` ({time.perf_counter() - t0:.0f} s, seed {args.seed}).\n\n"
        f"## Fig. 11: region thresholds on the perceived paper box ({len(cloud)} boundary "
        f"points, Lemma 1, formula (8))\n\n"
        + "\n".join(rows)
        + "\n\n![placements](thresholds.png)\n\n## Fig. 7: the maximal Exp. (5) regions of "
        "the exact triangle\n\n" + text7 + "\n"
    )
    print(text)
    if args.smoke:
        if not (data["size"] >= 1 and len(cloud) > 20):
            raise RuntimeError(
                f"smoke failed: Fig. 7 region of size {data['size']} or only "
                f"{len(cloud)} perceived boundary points (need >= 1 and > 20)"
            )
        if not all(p.closure > 0 for _, p in plans):
            raise RuntimeError("smoke failed: a region threshold found no caging triplet")
        return
    out = Path(args.out)
    atomic_write_text(out / "thresholds.md", text)  # it makes the folder
    draw(out / "thresholds.png", depth, cam, cloud, truth, plans, top)


if __name__ == "__main__":
    main()
