"""Benchmark of the on-disk robustness cache: a fresh catalogue built cold, then again warm.

A catalogue that the shipped table does not hold (another ``object_seed``, or a training set
such as ``wide_proxy``) computes each entry's achievable robustness on first use
(:func:`cage_env.catalogue.achievable_robustness`). Each row builds the first ``--entries``
entries of ``ObjectSampler(--set, pool_size=--entries, pool_seed=--object-seed)`` in a process
of its own (one core: BLAS and numba at one thread), as a worker of ``experiments.label_sets``
or a fresh ``gym.make`` would:

- **cold**: an empty cache folder (every value computed, then written);
- **warm**: the same folder again, in a new process (every value read);
- **off**: ``CAGE_ENV_CACHE=off``, what every process paid before the cache.

It prints a table (seconds, values per second, files in the cache) and checks that the warm
and the uncached builds give the same objects and values as the cold one.

``python -m experiments.bench_catalogue`` (``--set``, default ``train``; ``--object-seed``,
default 99, a seed no shipped table holds; ``--entries``, default 100; ``--smoke``: 3 entries,
the CI check that every row runs). ``results/bench_catalogue.md`` is its output
(``python -m experiments.bench_catalogue > results/bench_catalogue.md``).

>>> _row_line(Row("warm", 10, 0.5, 10)), _row_line(Row("off", 10, 5.0, None))
('| warm | 10 | 0.50 | 20.0 | 10 |', '| off | 10 | 5.00 | 2.0 | - |')
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import NamedTuple

from analytic.checks import positive_int, seed_int

#: what one process runs: build the entries, print their names, values and the seconds taken
_BUILD = """
import json, os, sys, time
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[v] = "1"
from cage_env.catalogue import achievable_robustness
from cage_env.objects import ObjectSampler
achievable_robustness  # imported before the clock starts, as the env has it
s = ObjectSampler(sys.argv[1], pool_size=int(sys.argv[2]), pool_seed=int(sys.argv[3]))
t = time.perf_counter()
objs = [s.pool_entry(i) for i in range(int(sys.argv[2]))]
dt = time.perf_counter() - t
print(json.dumps(dict(seconds=dt, names=[o.name for o in objs], draws=s.draws)))
"""


class Row(NamedTuple):
    """One build: ``label``, ``values`` (achievable robustness values looked up, every draw
    including rejected ones), ``seconds`` (wall, one process), ``files`` (in the cache after;
    None when the build used no cache)."""

    label: str
    values: int
    seconds: float
    files: int | None


def _row_line(r: Row) -> str:
    rate = r.values / r.seconds if r.seconds > 0 else float("inf")
    files = "-" if r.files is None else str(r.files)
    return f"| {r.label} | {r.values} | {r.seconds:.2f} | {rate:.1f} | {files} |"


def _build(object_set: str, entries: int, seed: int, cache: str) -> dict:
    env = {**os.environ, "CAGE_ENV_CACHE": cache}
    out = subprocess.run(
        [sys.executable, "-c", _BUILD, object_set, str(entries), str(seed)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def _files(folder: Path) -> int:
    from analytic.files import is_temporary

    return sum(1 for p in folder.rglob("*") if p.is_file() and not is_temporary(p))


def main(argv: list[str] | None = None) -> list[Row]:

    ap = argparse.ArgumentParser(description="cold and warm builds of a fresh catalogue")
    ap.add_argument("--set", default="train", help="an object set (cage_env.objects)")
    ap.add_argument("--object-seed", type=seed_int, default=99)
    ap.add_argument("--entries", type=positive_int, default=100)
    ap.add_argument("--smoke", action="store_true", help="3 entries")
    a = ap.parse_args(argv)
    entries = 3 if a.smoke else a.entries
    args = " ".join(sys.argv[1:] if argv is None else argv)
    cmd = f"python -m experiments.bench_catalogue {args}".strip()
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_catalogue_") as tmp:
        runs = {}
        for label, cache in (("cold", tmp), ("warm", tmp), ("off", "off")):
            runs[label] = _build(a.set, entries, a.object_seed, cache)
            n = len(runs[label]["draws"])
            files = None if cache == "off" else _files(Path(tmp))
            rows.append(Row(label, n, runs[label]["seconds"], files))
        for other in ("warm", "off"):
            if runs[other]["names"] != runs["cold"]["names"] or [
                d[1] for d in runs[other]["draws"]
            ] != [d[1] for d in runs["cold"]["draws"]]:
                raise RuntimeError(f"the {other} build differs from the cold one")
    print(
        f"# Fresh catalogue builds: `{a.set}`, object_seed={a.object_seed}, {entries} entries, "
        "one process each, one core\n\n"
        f"Command: `{cmd}`"
        "\n\n| build | robustness values | seconds | values per second "
        "| files in the cache folder after |\n|---|---|---|---|---|"
    )
    for r in rows:
        print(_row_line(r))
    cold, warm = rows[0].seconds, rows[1].seconds
    print(
        f"\nwarm against cold: {cold / max(warm, 1e-9):.0f}x faster; the same objects and "
        f"values. Load average when it finished: {os.getloadavg()[0]:.1f} (2 cores)."
    )
    return rows


if __name__ == "__main__":
    main()
