"""Demo of the caging evaluator on a few shapes: prints verdicts and margins, saves a picture.

Run: ``python -m experiments.demo_evaluator`` (writes ``results/demo_evaluator.png`` and
``results/demo_evaluator.md``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from analytic import ConvexShape, evaluate
from analytic.files import atomic_write_text, out_folder, save_figure


def _regular(n, radius, phase=0.0):
    a = phase + np.arange(n) * 2 * np.pi / n
    return radius * np.c_[np.cos(a), np.sin(a)]


def _pushed(shape: ConvexShape, edge_idx, t, gap):
    v = shape.vertices
    i = np.asarray(edge_idx)
    e = np.roll(v, -1, axis=0)[i] - v[i]
    n = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
    return v[i] + np.asarray(t)[:, None] * e + gap * n


def cases():
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])
    sq = ConvexShape([[0, 0], [0.08, 0], [0.08, 0.08], [0, 0.08]])
    disc = ConvexShape(_regular(48, 0.04))
    pent = ConvexShape(_regular(5, 0.05, 0.3))
    tri_r = ConvexShape(tri.vertices, finger_radius=0.005)
    a = np.deg2rad([90, 210, 330])
    return [
        ("triangle, contacts at edge midpoints", tri, _pushed(tri, [0, 1, 2], [0.5, 0.5, 0.5], 0)),
        ("triangle, midpoints 2 mm out", tri, _pushed(tri, [0, 1, 2], [0.5, 0.5, 0.5], 0.002)),
        ("triangle, midpoints 25 mm out", tri, _pushed(tri, [0, 1, 2], [0.5, 0.5, 0.5], 0.025)),
        ("triangle, 5 mm disc fingers", tri_r, _pushed(tri, [0, 1, 2], [0.5, 0.5, 0.5], 0.006)),
        ("square (parallelogram)", sq, _pushed(sq, [0, 1, 3], [0.5, 0.5, 0.5], 0.0005)),
        ("disc (48-gon), 3 fingers 1 mm out", disc, 0.041 * np.c_[np.cos(a), np.sin(a)]),
        ("pentagon, near-contact", pent, _pushed(pent, [0, 2, 3], [0.5, 0.4, 0.6], 0.001)),
        (
            "pentagon, one finger inside",
            pent,
            np.r_[_pushed(pent, [0, 2], [0.5, 0.4], 0.001), pent.centroid[None]],
        ),
    ]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=out_folder, default=Path("results"), help="output folder")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def fmt(x):
        return "inf" if math.isinf(x) else ("-" if math.isnan(x) else f"{math.degrees(x):.2f}")

    lines = [
        "| case | valid | translational | complete | Exp. (5) margin (mm) | "
        "turn before closing ccw / cw (deg) | escape angle ccw / cw (deg) | score |",
        "|---|---|---|---|---|---|---|---|",
    ]
    results = []
    for name, shape, fingers in cases():
        ev = evaluate(shape, fingers)
        results.append((name, shape, fingers, ev))
        lines.append(
            f"| {name} | {ev.valid} | {ev.translational} | {ev.complete} | "
            f"{1000 * ev.margin:.2f} | {fmt(ev.rotation_range[0])} / "
            f"{fmt(ev.rotation_range[1])} | {fmt(ev.escape_angle[0])} / "
            f"{fmt(ev.escape_angle[1])} | {ev.score:.3f} |"
        )
    table = "\n".join(lines)
    print(table)
    atomic_write_text(
        out / "demo_evaluator.md",
        "Made by `python -m experiments.demo_evaluator`.\n\n" + table + "\n",
    )

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no picture (pip install -e '.[plot]')")
        return
    from analytic.plotting import plot_placement

    fig, axes = plt.subplots(2, 4, figsize=(12, 6))
    for ax, (name, shape, fingers, ev) in zip(axes.ravel(), results):
        plot_placement(ax, shape, fingers, ev)
        ax.set_title(f"{name}\n{ax.get_title()}", fontsize=7)
    fig.suptitle(
        "analytic.evaluate: green complete cage, orange translational only, red none; "
        "circles: Exp. (5) margin",
        fontsize=9,
    )
    fig.tight_layout()
    save_figure(fig, out / "demo_evaluator.png", dpi=120)
    print(f"saved {out / 'demo_evaluator.png'}")


if __name__ == "__main__":
    main()
