"""How often the random-prism perception property fails, over many more draws than a CI run.

``tests/test_perception.py::test_random_convex_prisms_within_two_pixels`` draws 25 random
prisms per run. A bound that a rare draw breaks makes CI fail now and then, so this script
draws the property's prisms by the thousand, from the test's own helpers, and counts which
bound each failing draw breaks. Run from the repository root (it is not a test module):

    python tests/perception_sweep.py --draws 8000 --seed 11

It prints a markdown table (draws kept, failures of each bound, failures per CI run of 25
draws) and every failing draw, with the arguments that reproduce it in the test's
``@example(seed=..., width=..., tilt_x=..., tilt_y=...)``. Draws that the property does not
claim (under 5 cm across, or not wholly in view) are skipped, as the test skips them.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_perception import check_random_prism, draw_random_prism  # noqa: E402

WIDTHS = (64, 128, 200)  # the test's widths
TILT_DEG = 5.0  # the test's tilts are uniform in [-5, 5] degrees
CI_DRAWS = 25  # the test's max_examples


def main(argv: list[str] | None = None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=2000, help="draws tried (before skipping)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the draws' arguments")
    ap.add_argument("--subpixel", action="store_true", help="the sub-pixel outline")
    a = ap.parse_args(argv)
    if a.draws < 1:
        ap.error("--draws must be >= 1")
    rng = np.random.default_rng(a.seed)
    t0 = time.perf_counter()
    kept, fails = 0, {"segments": [], "fwd": [], "back": [], "height": []}
    for _ in range(a.draws):
        args = dict(
            seed=int(rng.integers(2**32)),
            width=int(rng.choice(WIDTHS)),
            tilt_x=float(rng.uniform(-TILT_DEG, TILT_DEG)),
            tilt_y=float(rng.uniform(-TILT_DEG, TILT_DEG)),
        )
        draw = draw_random_prism(**args)
        if draw is None:
            continue
        kept += 1
        c = check_random_prism(draw, subpixel=a.subpixel)
        broken = [
            name
            for name, bad in (
                ("segments", c.segments != 1),
                ("fwd", c.fwd_px > 2.0),
                ("back", c.back_px > c.back_bound_px),
                ("height", abs(c.height_error_m) >= 0.0015),
            )
            if bad
        ]
        for name in broken:
            fails[name].append((args, draw, c))
    failed = {id(d) for rows in fails.values() for _, d, _ in rows}
    per_run = CI_DRAWS * len(failed) / max(kept, 1)
    lines = [
        f"Command: `python tests/perception_sweep.py --draws {a.draws} --seed {a.seed}"
        f"{' --subpixel' if a.subpixel else ''}` "
        f"({time.perf_counter() - t0:.0f} s).",
        "",
        "| draws kept | one segment | outline out (fwd > 2 px) | outline missed (back) "
        "| top height (>= 1.5 mm) | draws failing | expected failures per CI run |",
        "|---|---|---|---|---|---|---|",
        f"| {kept} | {len(fails['segments'])} | {len(fails['fwd'])} | {len(fails['back'])} "
        f"| {len(fails['height'])} | {len(failed)} | {per_run:.3f} |",
        "",
    ]
    for name, rows in fails.items():
        for args, d, c in rows:
            lines.append(
                f"- {name}: {args} ({1000 * d.height_m:.1f} mm tall, noise "
                f"{1000 * d.noise_m:.2f} mm at 0.5 m): fwd {c.fwd_px:.2f} px, back "
                f"{c.back_px:.2f} px (bound {c.back_bound_px:.2f}), top "
                f"{1000 * c.height_error_m:+.2f} mm"
            )
    text = "\n".join(lines) + "\n"
    print(text)
    return text


if __name__ == "__main__":
    main()
