"""How much the complete breaking margin's default resolution over-estimates it, and what it
costs: the default search against a twenty-times finer one on random complete cages.

Run: ``python -m experiments.margin_resolution`` (writes ``results/margin_resolution.md``;
``--smoke`` for a few cages in ``runs/smoke``).

:func:`analytic.margin.complete_breaking_margin` moves each finger along ``n_directions``
rays, brackets the first break on a grid of ``n_steps`` and bisects it; a break narrower
than a step, or between two rays, is missed, so the value is an upper estimate. Here the
default (72 rays, 40 steps, 30 bisections) is compared with 1440 rays, 160 steps and 40
bisections on the same cages, the fine value being itself an upper estimate of the true
margin (the table gives how much closer it gets, not the exact error).
"""

from __future__ import annotations

import argparse
import time
from typing import NamedTuple

import numpy as np

from analytic import evaluate
from analytic.checks import positive_int, seed_int
from analytic.files import out_folder
from analytic.margin import complete_breaking_margin
from experiments import write_lines
from experiments.rotation_range_accuracy import draw_case

#: The searches compared: (n_directions, n_steps, bisections).
DEFAULT = (72, 40, 30)
FINE = (1440, 160, 40)
#: The drawn placements' gaps: up to this fraction of the object's sqrt(area).
GAP_FRACTION = 0.05


class MarginPair(NamedTuple):
    """One complete cage's margin at both resolutions (metres) and the default's time."""

    default: float
    fine: float
    exp5: float  # its Exp. (5), metres (the translational margin, an upper bound)
    seconds: float  # one default call


def margin_pairs(
    rng: np.random.Generator, cages: int, fine: tuple[int, int, int] = FINE
) -> list[MarginPair]:
    """``cages`` (>= 1) complete cages drawn by
    :func:`~experiments.rotation_range_accuracy.draw_case` (point fingers, gaps up to
    :data:`GAP_FRACTION`), each at :data:`DEFAULT` and ``fine`` (n_directions, n_steps,
    bisections)."""
    if cages < 1:
        raise ValueError(f"cages must be at least 1, got {cages}")
    out = []
    while len(out) < cages:
        case = draw_case(rng, GAP_FRACTION)
        if case is None or not (ev := evaluate(case.shape, case.fingers)).complete:
            continue
        nd, ns, nb = DEFAULT
        if not out:  # compile the kernels before the first timing
            complete_breaking_margin(case.shape, case.fingers)
        t0 = time.perf_counter()
        m = complete_breaking_margin(
            case.shape, case.fingers, n_directions=nd, n_steps=ns, bisections=nb
        )
        seconds = time.perf_counter() - t0
        nd, ns, nb = fine
        m_fine = complete_breaking_margin(
            case.shape, case.fingers, n_directions=nd, n_steps=ns, bisections=nb
        )
        out.append(MarginPair(m, m_fine, ev.margin, seconds))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cages", type=positive_int, default=60, help="complete cages drawn")
    ap.add_argument("--seed", type=seed_int, default=0, help="the draw's seed")
    ap.add_argument("--smoke", action="store_true", help="3 cages, a 4-times finer search")
    ap.add_argument("--out", type=out_folder, default=None, help="output folder (results/)")
    args = ap.parse_args(argv)
    cages = 3 if args.smoke else args.cages
    fine = (288, 80, 30) if args.smoke else FINE
    rng = np.random.default_rng(args.seed)
    pairs = margin_pairs(rng, cages, fine)
    over = np.array([p.default / p.fine - 1.0 for p in pairs])
    ms = np.array([p.seconds for p in pairs]) * 1e3
    command = "python -m experiments.margin_resolution" + (
        " --smoke" if args.smoke else f" --cages {cages} --seed {args.seed}"
    )
    lines = [
        "# The complete breaking margin's resolution",
        "",
        f"Command: `{command}`",
        "",
        f"{cages} random complete cages (convex polygons 2-25 cm across, point fingers up to "
        f"{GAP_FRACTION:g} sqrt(area) off three edges). The default search "
        f"({DEFAULT[0]} rays, {DEFAULT[1]} steps, {DEFAULT[2]} bisections) against "
        f"{fine[0]} rays, {fine[1]} steps and {fine[2]} bisections: how much larger the "
        "default margin is, relative to the finer one (itself an upper estimate).",
        "",
        "| cages | default = finer (within 1e-6) | median over-estimate | 95th pct | largest "
        "| margin / Exp. (5): median | default call: median ms, largest |",
        "|---|---|---|---|---|---|---|",
        f"| {cages} | {int(np.sum(over <= 1e-6))} | {np.median(over):.2e} | "
        f"{np.quantile(over, 0.95):.2e} | {over.max():.2e} | "
        f"{np.median([p.default / p.exp5 for p in pairs]):.3f} | "
        f"{np.median(ms):.0f}, {ms.max():.0f} |",
    ]
    path = write_lines(args, "margin_resolution.md", lines)
    print("\n".join(lines))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
