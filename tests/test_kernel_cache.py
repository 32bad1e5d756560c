"""numba's on-disk kernel cache under a lock (analytic.kernel_cache).

The race is shown on numba's own save and shown gone on ``locked_save``, with real
``IndexDataCacheFile`` objects in a temporary folder and real processes; the lock and the
order of the two writes are each checked on their own, and a kernel of the package is shown
to save through the lock.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from numba.core.caching import IndexDataCacheFile

from analytic import kernel_cache

REPO = Path(__file__).resolve().parents[1]
STAMP = ("source stamp", 1)
pytestmark = pytest.mark.skipif(not kernel_cache.INSTALLED, reason="no fcntl: numba's own save")


def cache_file(folder) -> IndexDataCacheFile:
    return IndexDataCacheFile(str(folder), "kernel", STAMP)


def save_keys(folder: str, who: int, keys: int, locked: bool, barrier) -> None:
    """One process's saves: ``keys`` new keys ``(who, k)``, each with data naming its key."""
    f = cache_file(folder)
    save = kernel_cache.locked_save if locked else kernel_cache.NUMBA_SAVE
    barrier.wait()
    for k in range(keys):
        save(f, (who, k), ("data of", (who, k)))


def saved_at_once(folder, locked: bool, procs: int = 4, keys: int = 20) -> tuple[int, int]:
    """(entries in the index, entries whose data is another key's) after ``procs`` processes
    each saved ``keys`` new keys of one cache file at once."""
    ctx = mp.get_context("spawn")
    barrier = ctx.Barrier(procs)
    workers = [
        ctx.Process(target=save_keys, args=(str(folder), w, keys, locked, barrier))
        for w in range(procs)
    ]
    for w in workers:
        w.start()
    for w in workers:
        w.join(120)
        if w.exitcode != 0:
            raise RuntimeError(f"a saving process ended with {w.exitcode}")
    f = cache_file(folder)
    index = f._load_index()
    wrong = sum(f.load(key) != ("data of", key) for key in index)
    return len(index), wrong


def test_numbas_own_save_loses_and_mixes_entries_when_processes_save_at_once(tmp_path):
    """Why the lock is there: 4 processes saving 20 new keys each into one index. Measured
    in 5 runs with numba 0.68: 44-58 of the 80 entries kept, 9-17 of them naming another
    key's data (and 80 kept, none wrong, with the lock)."""
    entries, wrong = saved_at_once(tmp_path, locked=False)
    assert entries < 80 or wrong > 0


def test_locked_save_keeps_every_entry_with_its_own_data(tmp_path):
    entries, wrong = saved_at_once(tmp_path, locked=True)
    assert (entries, wrong) == (80, 0)


def test_locked_save_waits_for_the_lock(tmp_path):
    f = cache_file(tmp_path)
    index = Path(f._index_path)
    done = threading.Event()
    saver = threading.Thread(target=lambda: (kernel_cache.locked_save(f, "k", 1), done.set()))
    with kernel_cache.file_lock(str(index) + ".lock"):
        saver.start()
        time.sleep(0.3)  # a save takes about a millisecond
        assert not done.is_set() and not index.exists()
    saver.join(10)
    assert done.is_set() and f.load("k") == 1


def test_locked_save_writes_the_data_before_the_index_names_it(tmp_path):
    """A process that loads without the lock must never find an entry whose file is missing,
    or is a stale file of an older source."""
    f = cache_file(tmp_path)
    seen = []
    save_index = f._save_index

    def spy(overloads):
        seen.append({k: os.path.exists(f._data_path(name)) for k, name in overloads.items()})
        save_index(overloads)

    f._save_index = spy
    for key in ("a", "b", "a"):
        kernel_cache.locked_save(f, key, key.upper())
    assert seen == [{"a": True}, {"a": True, "b": True}]  # "a" again: data rewritten only
    assert (f.load("a"), f.load("b")) == ("A", "B")


def test_locked_save_starts_afresh_on_a_stale_index(tmp_path):
    """A changed source (another stamp) makes numba ignore the old index and reuse its file
    numbers; the new entry's data replaces the old file before the index names it."""
    old = cache_file(tmp_path)
    kernel_cache.locked_save(old, "old key", "old code")
    new = IndexDataCacheFile(str(tmp_path), "kernel", ("source stamp", 2))
    kernel_cache.locked_save(new, "new key", "new code")
    assert new._load_index() == {"new key": "kernel.1.nbc"}
    assert new.load("new key") == "new code" and new.load("old key") is None


def test_importing_analytic_installs_it_and_the_kernels_save_through_it(tmp_path):
    """A fresh process with an empty cache folder compiles a kernel of the package, which
    leaves the lock file beside its index."""
    code = (
        "import analytic, numba.core.caching as c\n"
        "assert c.IndexDataCacheFile.save is analytic.kernel_cache.locked_save\n"
        "analytic.ConvexShape([[0, 0], [0.1, 0], [0.05, 0.08]])\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    subprocess.run([sys.executable, "-c", code], env=env, cwd=REPO, check=True, timeout=300)
    indexes = sorted(p.name for p in tmp_path.rglob("*.nbi"))
    locks = sorted(p.name[: -len(".lock")] for p in tmp_path.rglob("*.nbi.lock"))
    assert indexes and locks == indexes
