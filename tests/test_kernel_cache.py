"""numba's on-disk kernel cache under a lock (analytic.kernel_cache).

The race is shown on numba's own save and shown gone on ``locked_save``, with real
``IndexDataCacheFile`` objects in a temporary folder and real processes; the lock and the
order of the two writes are each checked on their own, and a kernel of the package is shown
to save through the lock.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from analytic import kernel_cache
from experiments.kernel_cache_race import cache_file, saved_at_once

REPO = Path(__file__).resolve().parents[1]
#: Sleep after each read of the index in the race tests, so that the processes interleave on
#: one CPU as well as on several.
WIDEN_S = 0.002
pytestmark = pytest.mark.skipif(not kernel_cache.INSTALLED, reason="no fcntl: numba's own save")


def test_numbas_own_save_loses_and_mixes_entries_when_processes_save_at_once(tmp_path):
    """Why the lock is there: 4 processes saving 20 new keys each into one index (without the
    2 ms widening, ``python -m experiments.kernel_cache_race``, ``results/kernel_cache_race.md``,
    measures how much numba's own save loses)."""
    got = saved_at_once(str(tmp_path), locked=False, widen_s=WIDEN_S)
    assert got.entries < 80 or got.wrong > 0


def test_locked_save_keeps_every_entry_with_its_own_data(tmp_path):
    assert saved_at_once(str(tmp_path), locked=True, widen_s=WIDEN_S) == (80, 0, 80)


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
    """A process that loads without the lock must never find an entry whose file is missing."""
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


@pytest.mark.parametrize("other", ["source", "numba version"])
def test_a_reader_of_an_older_index_never_gets_a_newer_entrys_code(tmp_path, other):
    """A changed source (another stamp) or another numba version makes the index count as
    empty, and numba then reuses file number 1: a process that read the old index just
    before would load the new entry's code under its old key. Numbers are never reused now,
    and the old entry's file is removed, so that reader finds no file and compiles."""
    old = cache_file(tmp_path)
    kernel_cache.locked_save(old, "old key", "old code")
    held = old._load_index()  # what a process on the old side has just read
    new = cache_file(tmp_path, stamp=2 if other == "source" else 1)
    if other == "numba version":
        new._version = "0.0.1"
    kernel_cache.locked_save(new, "new key", "new code")
    assert new._load_index() == {"new key": "kernel.2.nbc"}
    assert new.load("new key") == "new code" and new.load("old key") is None
    with pytest.raises(FileNotFoundError):
        old._load_data(held["old key"])
    assert sorted(p.name for p in tmp_path.glob("*.nbc")) == ["kernel.2.nbc"]


def test_numbers_grow_past_every_file_and_entry_and_an_old_key_keeps_its_file(tmp_path):
    f = cache_file(tmp_path)
    (tmp_path / "kernel.7.nbc").write_bytes(b"left by an older source")
    (tmp_path / "other_kernel.9.nbc").write_bytes(b"another function's")
    kernel_cache.locked_save(f, "a", 1)
    kernel_cache.locked_save(f, "b", 2)
    kernel_cache.locked_save(f, "a", 3)  # the same key again: its own file, rewritten
    assert f._load_index() == {"a": "kernel.8.nbc", "b": "kernel.9.nbc"}
    assert (f.load("a"), f.load("b")) == (3, 2)
    names = sorted(p.name for p in tmp_path.glob("*.nbc"))
    assert names == ["kernel.8.nbc", "kernel.9.nbc", "other_kernel.9.nbc"]


def test_numbers_stay_new_when_data_files_were_removed_by_hand(tmp_path):
    """An index of another source stamp counts as empty to numba; with its data files gone
    too, the numbers of the files it names would come back, and a process on that source
    that had just read it would load the new code under its old key."""
    old = cache_file(tmp_path, stamp=1)
    for key in ("a", "b"):
        kernel_cache.locked_save(old, key, key)
    held = old._load_index()  # what a process on source 1 has just read
    for data in tmp_path.glob("*.nbc"):
        data.unlink()  # the data files removed by hand, the index left
    new = cache_file(tmp_path, stamp=2)
    kernel_cache.locked_save(new, "c", "new code")
    assert new._load_index() == {"c": "kernel.3.nbc"}
    for key in ("a", "b"):
        with pytest.raises(FileNotFoundError):
            old._load_data(held[key])


@pytest.mark.parametrize(
    "index", [b"", b"not a pickle", None], ids=["empty", "corrupt", "another version"]
)
def test_an_unreadable_index_names_no_numbers(tmp_path, index):
    f = cache_file(tmp_path)
    path = Path(f._index_path)
    if index is None:  # a well-formed index of another numba version
        import pickle

        path.write_bytes(pickle.dumps("0.0.0") + pickle.dumps((1, {"k": "kernel.5.nbc"})))
    else:
        path.write_bytes(index)
    assert kernel_cache.indexed_names(f) == set()


def test_a_waiter_on_a_removed_lock_file_locks_the_one_the_path_names_now(tmp_path, monkeypatch):
    """A lock file removed while ``a`` holds it and ``c`` waits on it: when ``a`` lets go,
    ``c`` gets the removed file, which excludes no one that opens the path later. It must
    see that and lock the path's file instead, so that a later ``b`` waits for it."""
    path = str(tmp_path / "x.lock")
    inside, events = threading.Lock(), []
    leave = {name: threading.Event() for name in "abc"}
    entered = {name: threading.Event() for name in "abc"}

    def hold(name):
        with kernel_cache.file_lock(path, timeout=10):
            if not inside.acquire(blocking=False):
                events.append(f"{name} beside another")
                return
            events.append(f"{name} in")
            entered[name].set()
            leave[name].wait(10)
            events.append(f"{name} out")
            inside.release()

    opened = threading.Event()
    real_open = os.open

    def open_and_tell(p, *args):
        fd = real_open(p, *args)
        if p == path and threading.current_thread() is threads["c"]:
            opened.set()
        return fd

    threads = {name: threading.Thread(target=hold, args=(name,)) for name in "abc"}
    threads["a"].start()
    assert entered["a"].wait(10)
    monkeypatch.setattr(os, "open", open_and_tell)
    threads["c"].start()  # waits on the first file
    assert opened.wait(10)
    time.sleep(0.05)
    os.unlink(path)
    leave["a"].set()
    assert entered["c"].wait(10)
    threads["b"].start()  # opens the path: the file that c must hold
    time.sleep(0.3)
    assert not entered["b"].is_set()
    leave["c"].set()
    leave["b"].set()
    for t in threads.values():
        t.join(20)
    assert events == ["a in", "a out", "c in", "c out", "b in", "b out"]


def test_a_lock_file_replaced_every_time_counts_as_a_lock_that_cannot_be_taken(
    tmp_path, monkeypatch
):
    """A file system where the locked file never matches the path (or a path replaced again
    and again) must end in the save's warning, not a loop."""
    monkeypatch.setattr(kernel_cache, "names_file", lambda path, fd: False)
    f = cache_file(tmp_path)
    with pytest.warns(RuntimeWarning, match="removed or replaced each of the 8 times"):
        kernel_cache.locked_save(f, "k", 1)
    assert f.load("k") is None


def test_flush_waits_for_the_lock_and_keeps_the_numbers(tmp_path):
    f = cache_file(tmp_path)
    kernel_cache.locked_save(f, "a", 1)
    done = threading.Event()
    flusher = threading.Thread(target=lambda: (f.flush(), done.set()))
    with kernel_cache.file_lock(f._index_path + ".lock"):
        flusher.start()
        time.sleep(0.3)
        assert not done.is_set() and f.load("a") == 1
    flusher.join(10)
    assert done.is_set() and f.load("a") is None
    kernel_cache.locked_save(f, "b", 2)
    assert f._load_index() == {"b": "kernel.2.nbc"}


def test_a_fork_waits_for_a_save_in_another_thread(tmp_path):
    """A child forked while another thread holds the lock would hold it for its whole life."""
    f = cache_file(tmp_path)
    inside, go_on, forked = threading.Event(), threading.Event(), threading.Event()
    write_data = f._save_data

    def held_save_data(name, data):
        inside.set()
        go_on.wait(10)
        write_data(name, data)

    f._save_data = held_save_data
    saver = threading.Thread(target=kernel_cache.locked_save, args=(f, "k", 1))
    saver.start()
    inside.wait(10)
    pids = []

    def fork():
        pid = os.fork()
        if pid == 0:
            os._exit(0)
        pids.append(pid)
        forked.set()

    forker = threading.Thread(target=fork)
    forker.start()
    time.sleep(0.3)
    assert not forked.is_set()
    go_on.set()
    saver.join(10)
    forker.join(10)
    assert forked.is_set()
    for _ in range(1000):  # the child exits at once; never wait unbounded in a test worker
        pid, status = os.waitpid(pids[0], os.WNOHANG)
        if pid:
            break
        time.sleep(0.01)
    else:
        os.kill(pids[0], 9)
        pytest.fail("the forked child did not exit")
    assert status == 0 and f.load("k") == 1 and not kernel_cache.SAVING.locked()


def test_a_lock_that_cannot_be_taken_saves_nothing_and_warns(tmp_path, monkeypatch):
    def no_locks(fd, op):
        raise OSError(37, "No locks available")

    monkeypatch.setattr(kernel_cache.fcntl, "flock", no_locks)
    f = cache_file(tmp_path)
    with pytest.warns(RuntimeWarning, match="not saved: its lock cannot be taken"):
        kernel_cache.locked_save(f, "k", 1)
    assert f.load("k") is None and not list(tmp_path.glob("*.nb[ci]"))  # the lock file only
    assert not kernel_cache.SAVING.locked()


def test_a_lock_held_too_long_saves_nothing_and_warns(tmp_path, monkeypatch):
    """A stopped process that holds the lock must not hang every later compile (and fork)."""
    monkeypatch.setattr(kernel_cache, "LOCK_WAIT_S", 0.2)
    f = cache_file(tmp_path)
    with kernel_cache.file_lock(f._index_path + ".lock"):
        t0 = time.monotonic()
        with pytest.warns(RuntimeWarning, match="was held for more than 0.2 s"):
            kernel_cache.locked_save(f, "k", 1)
        assert time.monotonic() - t0 < 5
    assert f.load("k") is None and not kernel_cache.SAVING.locked()


def test_a_save_that_fails_lets_the_next_one_in(tmp_path):
    f = cache_file(tmp_path)

    def full_disk(name, data):
        raise OSError(28, "No space left on device")

    f._save_data = full_disk
    with pytest.raises(OSError, match="No space"):
        kernel_cache.locked_save(f, "k", 1)  # numba's own save raises too
    assert not kernel_cache.SAVING.locked() and f._load_index() == {}
    g = cache_file(tmp_path)
    kernel_cache.locked_save(g, "k", 2)
    assert g.load("k") == 2


def test_another_users_lock_file_is_locked_read_only(tmp_path, monkeypatch):
    opened = []
    real_open = os.open

    def open_as_another_user(path, flags, *mode):
        opened.append(flags & os.O_ACCMODE)
        if flags & os.O_ACCMODE != os.O_RDONLY:
            raise PermissionError(13, "Permission denied", path)
        return real_open(path, flags, *mode)

    f = cache_file(tmp_path)
    Path(f._index_path + ".lock").touch()
    monkeypatch.setattr(kernel_cache.os, "open", open_as_another_user)
    kernel_cache.locked_save(f, "k", 1)
    monkeypatch.undo()
    assert opened[-1] == os.O_RDONLY and f.load("k") == 1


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
