"""A benchmark's figures before and after a change, on the same machine in the same hour.

The VM's speed moves between hours, so a table made now does not compare with one made at
the last stop. This runs a benchmark of ``experiments`` at a git revision (``--before``, in
a temporary ``git worktree``, with this checkout's Python and models) and in the working
tree, alternating, ``--rounds`` times each (before, now, before, now, ...), so that a drift
of the machine's speed falls on both sides. Each run's own table is kept
(``<bench>_before<i>.md`` and ``<bench>_now<i>.md`` in ``--out``, default
``results/bench_before``); ``<bench>_summary.md`` puts, for the columns that matter
(:data:`BENCHES`: the agents' median and p95 ms, the robust planner's evaluations and CPU
seconds per budget, the evaluator's rates), every row that all runs have, the runs side by
side (the rows that some run lacks are named). The revision's benchmark must accept the
same options as today's.

``python -m experiments.bench_before --before <revision> [--bench bench_agents]``
(``--rounds``, ``--out``; ``--smoke``: the benchmark's smoke mode, one round;
``--resummarize``: the summary again from the runs' tables in ``--out``, running nothing)
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import NamedTuple

from analytic.checks import positive_int
from analytic.files import atomic_write_text, out_folder

from . import ROOT, revision, worktree

__all__ = ["BENCHES", "Bench", "main", "summary_lines", "tables"]


class Bench(NamedTuple):
    """How to run one benchmark and read it: its ``smoke`` options, whether its table is a
    ``"file"`` (``--out``) or its ``"stdout"``, and which of its markdown tables to compare
    (``table``, 0-based), by which leading columns (``keys``, a row's name) and which
    columns' numbers (``values``, by header)."""

    smoke: tuple[str, ...]
    output: str
    table: int
    keys: int
    values: tuple[str, ...]


#: The benchmarks this runs (the robust planner's table of bench_planner: its budgets).
BENCHES = {
    "bench_agents": Bench(("--smoke",), "file", 0, 1, ("median ms", "p95 ms")),
    "bench_planner": Bench(
        ("--quick",),
        "file",
        2,
        1,
        (
            "evaluations, median",
            "CPU s per plan, median",
            "CPU s per plan, p95",
            "robustness, mean",
            "robustness, min",
        ),
    ),
    "bench_evaluator": Bench(
        ("--quick",),
        "stdout",
        0,
        2,
        (
            "translational + margin, batched (placements/s)",
            "complete, batched, translational cages only (placements/s)",
            "robustness draws around those cages, warm / skeleton alone (placements/s)",
        ),
    ),
}


def tables(text: str) -> list[list[list[str]]]:
    """The markdown tables of ``text``, each a list of rows of cells (the header first, the
    separator row left out).

    >>> tables("# t\\n\\n| a | ms |\\n|---|---|\\n| x | 1.5 |\\n\\n| b |\\n|---|\\n| y |")
    [[['a', 'ms'], ['x', '1.5']], [['b'], ['y']]]
    """
    out, cur = [], None
    for line in text.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cur is None:
                cur = []
                out.append(cur)
            if not all(set(c) <= set("-: ") for c in cells):
                cur.append(cells)
        else:
            cur = None
    return out


def summary_lines(bench: str, revision: str, before: list[str], now: list[str]) -> list[str]:
    """Markdown: for each of the benchmark's compared columns, each row that every run has,
    with the runs' numbers side by side.

    >>> t = "| agent | median ms | p95 ms |\\n|---|---|---|\\n| x | 2.0 | 3 |"
    >>> lines = summary_lines("bench_agents", "abc", [t], [t.replace("2.0", "1.0")])
    >>> lines[lines.index("### median ms") + 2 :][:3]
    ['| row | before 1 | now 1 |', '|---|---|---|', '| x | 2.0 | 1.0 |']
    """
    b = BENCHES[bench]
    runs = []
    for text in before + now:
        found = tables(text)
        if len(found) <= b.table:
            raise ValueError(f"{bench}: a run's output has no table {b.table}")
        head, *rows = found[b.table]
        runs.append({" / ".join(r[: b.keys]): dict(zip(head, r, strict=False)) for r in rows})
    names = [r for r in runs[0] if all(r in run for run in runs)]
    dropped = sorted({r for run in runs for r in run} - set(names))
    head = [f"before {i + 1}" for i in range(len(before))] + [
        f"now {i + 1}" for i in range(len(now))
    ]
    lines = [
        f"# `{bench}` at `{revision}` and in the working tree, alternating",
        "",
        f"Command: `python -m experiments.bench_before --before {revision} --bench {bench}"
        f"{'' if len(before) == 2 else f' --rounds {len(before)}'}`; runs in the order before 1, "
        "now 1, before 2, now 2, ... on the same machine; each run's own table is beside "
        "this file.",
    ]
    if dropped:
        lines += ["", "Rows that not every run has, left out: " + "; ".join(dropped) + "."]
    for col in b.values:
        lines += ["", f"### {col}", "", "| row | " + " | ".join(head) + " |"]
        lines += ["|---|" + "---|" * len(head)]
        lines += [
            f"| {r} | " + " | ".join(run[r].get(col, "-") for run in runs) + " |" for r in names
        ]
    return lines


def _run(bench: str, cwd: Path, out: Path, extra: list[str]) -> str:
    """The text of one run of ``bench`` in ``cwd`` (its table file, or its stdout)."""
    how = BENCHES[bench].output
    args = [sys.executable, "-m", f"experiments.{bench}", *extra]
    with tempfile.TemporaryDirectory() as tmp:
        if how == "file":
            args += ["--out", tmp]
        env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(
                f"{bench} failed in {cwd} (exit {done.returncode}):\n{done.stderr[-2000:]}"
            )
        if how == "stdout":
            text = done.stdout
        else:
            text = (Path(tmp) / f"{bench}.md").read_text()
    atomic_write_text(out, text)
    return text


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description="a benchmark before and after a change, alternating")
    ap.add_argument("--before", required=True, help="git revision to compare with")
    ap.add_argument("--bench", default="bench_agents", choices=sorted(BENCHES))
    ap.add_argument("--rounds", type=positive_int, default=2)
    ap.add_argument("--out", type=out_folder, default=None)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument(
        "--resummarize",
        action="store_true",
        help="rebuild the summary from the runs' tables already in --out, running nothing",
    )
    a = ap.parse_args(argv)
    short = revision(a.before)
    out = Path(a.out) if a.out else ROOT / "results" / "bench_before"
    out.mkdir(parents=True, exist_ok=True)
    extra = list(BENCHES[a.bench].smoke) if a.smoke else []
    rounds = 1 if a.smoke else a.rounds
    before, now = [], []
    if a.resummarize:
        for i in range(rounds):
            for side, runs in (("before", before), ("now", now)):
                f = out / f"{a.bench}_{side}{i + 1}.md"
                if not f.is_file():
                    raise SystemExit(f"--resummarize: no {f} (run without it first)")
                runs.append(f.read_text())
    else:
        _run_all(a.bench, short, rounds, extra, out, before, now)
    lines = summary_lines(a.bench, short, before, now)
    path = out / f"{a.bench}_summary.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    print("\n".join(lines))
    return path


def _run_all(bench, short, rounds, extra, out, before, now) -> None:
    """``rounds`` runs of ``bench`` at the revision ``short`` (a temporary worktree) and in
    the working tree, alternating, their texts appended to ``before`` and ``now``."""
    with worktree(short) as tree:
        models = ROOT / "models"
        if models.is_dir() and not (tree / "models").exists():
            (tree / "models").symlink_to(models)
        for i in range(rounds):
            print(f"{bench}: before {i + 1} ({short}) ...", flush=True)
            before.append(_run(bench, tree, out / f"{bench}_before{i + 1}.md", extra))
            print(f"{bench}: now {i + 1} ...", flush=True)
            now.append(_run(bench, ROOT, out / f"{bench}_now{i + 1}.md", extra))


if __name__ == "__main__":
    main()
