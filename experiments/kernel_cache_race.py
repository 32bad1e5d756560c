"""numba's kernel-cache race, measured with numba's own save and with ``analytic``'s locked one.

Real ``numba.core.caching.IndexDataCacheFile`` objects in a temporary folder, real spawned
processes (:mod:`analytic.kernel_cache` says what the race is and what the locked save does):

- **At once**: ``--procs`` processes (default 4) each save ``--keys`` new keys (default 20)
  of one cache file at the same moment; the table counts the entries that the index keeps
  and those whose data file holds another key's data.
- **Two sources**: two processes keep saving three keys each under two source stamps (one
  process's source edited under the other), while two readers, one per stamp, keep loading
  them for ``--seconds``; the table counts the loads that returned the other stamp's data.

Each round runs numba's save and the locked save one after the other. It writes
``kernel_cache_race.md`` into ``--out`` (default ``results``); ``--smoke``: 1 round, 1 s.

``python -m experiments.kernel_cache_race`` (``--rounds``, default 5)
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import tempfile
import time
from typing import NamedTuple

__all__ = ["AtOnce", "TwoSources", "main", "saved_at_once", "two_sources"]

BASE = "kernel"  # the cache file's name (``kernel.nbi``, ``kernel.<k>.nbc``)


class AtOnce(NamedTuple):
    """``entries`` kept in the index of ``expected`` saved, ``wrong`` of them naming another
    key's data."""

    entries: int
    wrong: int
    expected: int


class TwoSources(NamedTuple):
    """``loads`` that found an entry and ``wrong`` of them (another stamp's data), per
    reader."""

    loads: tuple[int, int]
    wrong: tuple[int, int]


def cache_file(folder, stamp: int = 1):
    """numba's cache file ``kernel`` in ``folder`` (a path), as of source stamp ``stamp``."""
    from numba.core.caching import IndexDataCacheFile

    return IndexDataCacheFile(str(folder), BASE, ("source stamp", stamp))


def save_function(locked: bool):
    from analytic import kernel_cache

    return kernel_cache.locked_save if locked else kernel_cache.NUMBA_SAVE


def save_keys(folder: str, who: int, keys: int, locked: bool, widen_s: float, barrier) -> None:
    """One process's saves: ``keys`` new keys ``(who, k)``, each with data naming its key;
    ``widen_s`` seconds of sleep after each read of the index (0: numba's own timing)."""
    f = cache_file(folder)
    if widen_s:
        read_index = f._load_index

        def slow_read():
            index = read_index()
            time.sleep(widen_s)
            return index

        f._load_index = slow_read
    save = save_function(locked)
    barrier.wait()
    for k in range(keys):
        save(f, (who, k), ("data of", (who, k)))


def saved_at_once(
    folder: str, locked: bool, procs: int = 4, keys: int = 20, widen_s: float = 0.0
) -> AtOnce:
    """The index after ``procs`` processes each saved ``keys`` new keys at once.

    >>> import shutil
    >>> folder = tempfile.mkdtemp()
    >>> saved_at_once(folder, locked=True, procs=2, keys=3)
    AtOnce(entries=6, wrong=0, expected=6)
    >>> shutil.rmtree(folder)
    """
    ctx = mp.get_context("spawn")
    barrier = ctx.Barrier(procs)
    workers = [
        ctx.Process(target=save_keys, args=(folder, w, keys, locked, widen_s, barrier))
        for w in range(procs)
    ]
    for w in workers:
        w.start()
    for w in workers:
        w.join(300)
    if any(w.exitcode != 0 for w in workers):
        raise RuntimeError(f"a saving process ended with {[w.exitcode for w in workers]}")
    f = cache_file(folder)
    index = f._load_index()
    wrong = sum(f.load(key) != ("data of", key) for key in index)
    return AtOnce(len(index), wrong, procs * keys)


def keep_saving(folder: str, stamp: int, locked: bool, seconds: float, barrier) -> None:
    f = cache_file(folder, stamp)
    save = save_function(locked)
    barrier.wait()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for k in range(3):
            save(f, k, (stamp, k))


def keep_loading(folder: str, stamp: int, seconds: float, barrier, out) -> None:
    import analytic  # noqa: F401  (as every process of the project does)

    f = cache_file(folder, stamp)
    barrier.wait()
    loads = wrong = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for k in range(3):
            data = f.load(k)
            if data is not None:
                loads += 1
                wrong += data != (stamp, k)
    out.put((stamp, loads, wrong))


def two_sources(folder: str, locked: bool, seconds: float = 4.0) -> TwoSources:
    """Loads and wrong loads of the two readers (stamps 1 and 2) while the two savers run."""
    ctx = mp.get_context("spawn")
    barrier, out = ctx.Barrier(4), ctx.Queue()
    procs = [
        ctx.Process(target=keep_saving, args=(folder, s, locked, seconds, barrier)) for s in (1, 2)
    ]
    procs += [
        ctx.Process(target=keep_loading, args=(folder, s, seconds, barrier, out)) for s in (1, 2)
    ]
    for p in procs:
        p.start()
    got = dict((s, (n, w)) for s, n, w in (out.get(timeout=300 + seconds) for _ in range(2)))
    for p in procs:
        p.join(300)
    if any(p.exitcode != 0 for p in procs):
        raise RuntimeError(f"a process ended with {[p.exitcode for p in procs]}")
    return TwoSources((got[1][0], got[2][0]), (got[1][1], got[2][1]))


def main(argv: list[str] | None = None):
    from analytic.checks import positive_float, positive_int
    from analytic.files import out_folder
    from experiments import write_lines

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=positive_int, default=5)
    ap.add_argument("--procs", type=positive_int, default=4)
    ap.add_argument("--keys", type=positive_int, default=20)
    ap.add_argument("--seconds", type=positive_float, default=4.0)
    ap.add_argument("--out", type=out_folder, default=None)
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args(argv)
    rounds, seconds = (1, 1.0) if a.smoke else (a.rounds, a.seconds)
    at_once, sources = [], []
    for r in range(rounds):
        for locked in (False, True):
            with tempfile.TemporaryDirectory() as folder:
                at_once.append((r, locked, saved_at_once(folder, locked, a.procs, a.keys)))
            with tempfile.TemporaryDirectory() as folder:
                sources.append((r, locked, two_sources(folder, locked, seconds)))
    name = {False: "numba's own", True: "locked (analytic.kernel_cache)"}
    cmd = "python -m experiments.kernel_cache_race" + (" --smoke" if a.smoke else "")
    lines = [
        "# numba's kernel-cache race: numba's own save against the locked one",
        "",
        f"Command: `{cmd}`",
        "",
        f"At once: {a.procs} spawned processes each save {a.keys} new keys of one cache file "
        "at the same moment.",
        "",
        "| round | save | entries kept | of them naming another key's data |",
        "|---|---|---|---|",
        *(
            f"| {r + 1} | {name[lk]} | {x.entries} of {x.expected} | {x.wrong} |"
            for r, lk, x in at_once
        ),
        "",
        f"Two sources: two processes keep saving 3 keys under two source stamps while a "
        f"reader of each stamp keeps loading them, for {seconds:g} s.",
        "",
        "| round | save | loads (stamp 1, stamp 2) | wrong loads (the other stamp's data) |",
        "|---|---|---|---|",
        *(
            f"| {r + 1} | {name[lk]} | {x.loads[0]:,}, {x.loads[1]:,} | "
            f"{x.wrong[0]:,}, {x.wrong[1]:,} |"
            for r, lk, x in sources
        ),
    ]
    print("\n".join(lines))
    locked_wrong = [x.wrong for _, lk, x in at_once if lk] + [
        sum(x.wrong) for _, lk, x in sources if lk
    ]
    locked_lost = [x.expected - x.entries for _, lk, x in at_once if lk]
    if any(locked_wrong) or any(locked_lost):
        raise RuntimeError("the locked save lost an entry or gave a wrong load")
    return write_lines(a, "kernel_cache_race.md", lines)


if __name__ == "__main__":
    main()
