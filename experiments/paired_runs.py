"""The same agents in two runs of ``experiments.compare``: did a change of the defaults move
them, beyond the episodes' noise?

``experiments.compare`` fixes its episodes (seeds and objects), so two of its runs at two
commits pair episode by episode. This reads the per-episode table (``--csv``, default
``results/compare_episodes.csv``) as it is now and as it was at a git revision
(``--before``), and for every agent column in both prints its success then and now and the
paired difference now minus then, with its 95% interval and the exact McNemar p
(:func:`agents.evaluation.paired_difference`). It refuses tables whose episodes differ (seed
or object), since they would not pair. Writes ``results/paired_runs.md``.

``python -m experiments.paired_runs --before <revision>`` (``--csv``; ``--now``: another
table to pair, default ``--csv`` in the working tree; ``--out``)
"""

from __future__ import annotations

import argparse
import csv
import io
import subprocess
from pathlib import Path

import numpy as np

from analytic.files import out_folder

from . import ROOT, write_lines

__all__ = ["main", "paired_rows", "read_table"]

#: The per-episode columns that are not agents.
KEYS = ("episode", "seed", "object", "family")


def read_table(text: str) -> dict[str, list[str]]:
    """The columns of a per-episode csv ``text``, by header.

    >>> read_table("episode,seed,a\\n0,5,1\\n1,6,0\\n")
    {'episode': ['0', '1'], 'seed': ['5', '6'], 'a': ['1', '0']}
    """
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or not rows[0]:
        raise ValueError("the table is empty: no header row")
    head, body = rows[0], rows[1:]
    if any(len(r) != len(head) for r in body):
        raise ValueError("the table is ragged: a row has more or fewer cells than its header")
    return {h: [r[i] for r in body] for i, h in enumerate(head)}


def paired_rows(before: dict, now: dict) -> list[tuple]:
    """``(agent, success before, success now, PairedDifference now - before)`` for every agent
    column of both tables, in the order of ``now``. ValueError when the episodes differ.

    >>> b = {"seed": ["1", "2", "3"], "object": ["x", "y", "z"], "a": ["1", "0", "0"]}
    >>> n = {"seed": ["1", "2", "3"], "object": ["x", "y", "z"], "a": ["1", "1", "1"]}
    >>> name, then, later, d = paired_rows(b, n)[0]
    >>> name, round(then, 3), later, d.only_first, d.only_second
    ('a', 0.333, 1.0, 2, 0)
    """
    from agents.evaluation import paired_difference

    for key in ("seed", "object"):
        if before.get(key) != now.get(key):
            raise ValueError(f"the two tables' episodes differ (column {key!r}): they do not pair")
    out = []
    for name, col in now.items():
        if name in KEYS or name not in before:
            continue
        a = np.array([int(x) for x in col], dtype=bool)
        b = np.array([int(x) for x in before[name]], dtype=bool)
        out.append((name, float(b.mean()), float(a.mean()), paired_difference(a, b)))
    return out


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description="paired change of compare's agents across commits")
    ap.add_argument("--before", required=True, help="a git revision of the repository")
    ap.add_argument("--csv", default="results/compare_episodes.csv")
    ap.add_argument("--now", default=None, help="the table now (default: --csv in the tree)")
    ap.add_argument("--out", type=out_folder, default=None)
    a = ap.parse_args(argv)
    try:
        old = subprocess.run(
            ["git", "show", f"{a.before}:{a.csv}"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except subprocess.CalledProcessError as err:
        raise SystemExit(f"cannot read {a.csv} at {a.before!r}: {err.stderr.strip()}") from None
    now = Path(a.now) if a.now else ROOT / a.csv
    rows = paired_rows(read_table(old), read_table(now.read_text()))
    lines = [
        "# The same agents in two runs of `experiments.compare`",
        "",
        f"Command: `python -m experiments.paired_runs --before {a.before} --csv {a.csv}`: the "
        f"per-episode table at `{a.before}` against the one in the working tree, episode by "
        "episode (the same seeds and objects). Difference: now minus then, points, with its "
        "95% interval (Agresti-Min) and the exact McNemar p of equal success.",
        "",
        "| agent | success then | success now | difference (points) [95% CI] | episodes only "
        "now / only then | McNemar p |",
        "|---|---|---|---|---|---|",
    ]
    for name, then, now, d in rows:
        lines.append(
            f"| {name} | {100 * then:.1f}% | {100 * now:.1f}% | {100 * d.difference:+.1f} "
            f"[{100 * d.low:+.1f}, {100 * d.high:+.1f}] | {d.only_first} / {d.only_second} | "
            f"{d.p_value:.2g} |"
        )
    path = write_lines(a, "paired_runs.md", lines)
    print("\n".join(lines))
    return path


if __name__ == "__main__":
    main()
