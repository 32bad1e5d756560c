"""numba's on-disk kernel cache, saved under a file lock so that processes can share it.

The evaluator's and the planner's kernels are compiled with ``cache=True``: numba keeps each
compiled signature of a function in a data file (``<name>.<k>.nbc``) named by an index file
(``<name>.nbi``) beside it, and a later process loads the code instead of compiling it.
numba (checked for 0.59 and 0.68, whose ``IndexDataCacheFile`` is the same) saves a new
signature in four steps without a lock (``numba.core.caching.IndexDataCacheFile.save``): it
reads the index, picks the first free data-file number, writes the index, then writes the
data. Each file is replaced atomically; the sequence is not. Two processes that first save
two signatures of one kernel at once (the spawn pools of label generation, pytest-xdist's
workers, Ray's workers) can both pick ``.1.nbc``, and the index can end up naming one
signature's file for the other, whose machine code every later process loads and calls
without a check until the source changes. Several kernels have signatures that differ only
by a literal constant, so such a mix-up would bake a wrong constant into a verdict. Numbers
are also reused after the source changes (an index of another source stamp or another numba
version counts as empty), so a process still on the older source can load the newer one's
code under an older entry.

:func:`locked_save` replaces that method when :mod:`analytic` is imported:

- it holds an exclusive lock on ``<name>.nbi.lock`` beside the index for the whole
  read-modify-write;
- a new entry gets a number that no data file of that kernel has had (one more than the
  largest on disk or named by the index, of any source stamp: the newest file is never
  removed), and its data is written before the index names it;
- data files that the new index does not name are then removed, so a process that read an
  older index finds no file (and compiles) rather than another entry's code.

A process that loads takes no lock: it finds no entry, or an entry whose file holds that
entry's code, or no file. ``flush`` (numba's "forget every entry") takes the same lock. The
lock is ``fcntl.flock``, which the system releases when a process dies; ``os.fork`` waits
for a save in another thread to end, so that no child inherits a held lock. If the lock
cannot be taken (a file system without locks, or a process that has held it for
:data:`LOCK_WAIT_S`), the entry is not saved and a ``RuntimeWarning`` says so: the next
process compiles the kernel again. A process that locks a lock file removed meanwhile (by
hand) sees that the path names another file, or none, and locks that one instead, and the
numbers that an index names count whatever its source stamp, so numbers stay new when data
files are removed by hand. What this does not cover: a lock file removed while a process
holds it (a newcomer locks a new file at once, beside the holder), an index removed,
flushed or of another numba version whose data files are then removed too while an older
process still holds what it read (numbers can then come back), and a network file system
that does not carry ``flock`` across machines.
On a system without ``fcntl`` (Windows) numba's own save is left in place, and
:data:`INSTALLED` says so; processes there that share a cache folder keep numba's race. The
patch is process-wide: other libraries' numba caches in a process that imports
:mod:`analytic` are saved the same way.

>>> import numba.core.caching
>>> INSTALLED == (numba.core.caching.IndexDataCacheFile.save is locked_save)
True
"""

from __future__ import annotations

import os
import pickle
import re
import threading
import time
import warnings
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager

from numba.core import caching

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

#: numba's own save, kept for reference and for the tests that show its race.
NUMBA_SAVE = caching.IndexDataCacheFile.save

#: Held by a thread while it saves; a fork waits for it (:func:`before_fork`), so that a
#: child never starts with a copy of a file that holds a lock.
SAVING = threading.Lock()

#: The longest wait for another process's save (seconds; a save takes milliseconds): past
#: it the lock counts as one that cannot be taken (a stopped process holds it).
LOCK_WAIT_S = 60.0

#: How many times :func:`file_lock` opens a lock file that turns out removed or replaced
#: once locked, before it counts as a lock that cannot be taken.
REOPENS = 8


@contextmanager
def file_lock(path: str, timeout: float | None = None) -> Iterator[None]:
    """Hold an exclusive ``flock`` on *path* (created if missing) for the block.

    Blocks until no other open file description holds it, in this process or another; the
    system releases it when the file is closed or the process dies. A lock file that this
    user cannot write (another user's, in a shared folder) is locked through a read-only
    descriptor. Once locked, the file must still be the one that *path* names: if it was
    removed or replaced meanwhile, the lock is let go and *path* is opened and locked again.
    An ``OSError`` if the file can be neither opened nor locked, or is removed or replaced
    each of :data:`REOPENS` times, and a ``TimeoutError`` (one) if another holds it for more
    than ``timeout`` seconds in all (default :data:`LOCK_WAIT_S`, read at the call).

    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with file_lock(os.path.join(folder, "x.lock")):
    ...     os.listdir(folder)
    ['x.lock']
    >>> import shutil; shutil.rmtree(folder)
    """
    timeout = LOCK_WAIT_S if timeout is None else timeout
    deadline, pause = time.monotonic() + timeout, 0.001
    for _ in range(REOPENS):
        fd = open_lock_file(path)
        try:
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    if time.monotonic() > deadline:
                        raise TimeoutError(f"{path} was held for more than {timeout} s") from None
                    time.sleep(pause)
                    pause = min(2 * pause, 0.05)
            if names_file(path, fd):
                yield
                return
        finally:
            os.close(fd)
    raise OSError(f"{path} was removed or replaced each of the {REOPENS} times it was locked")


def open_lock_file(path: str) -> int:
    """A descriptor of the lock file *path*, created if missing; read-only when this user
    cannot write it."""
    try:
        return os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except PermissionError:
        return os.open(path, os.O_RDONLY)


def names_file(path: str, fd: int) -> bool:
    """Whether *path* still names the file open as *fd* (not removed, not replaced)."""
    try:
        now = os.stat(path)
    except FileNotFoundError:
        return False
    held = os.fstat(fd)
    return (now.st_dev, now.st_ino) == (held.st_dev, held.st_ino)


@contextmanager
def index_lock(cache_file: caching.IndexDataCacheFile) -> Iterator[bool]:
    """Hold :data:`SAVING` and the lock of ``cache_file``'s index; yields False (after a
    ``RuntimeWarning``) when the lock cannot be taken, and the caller then writes nothing.
    Under ``python -W error`` that warning is an exception, as every warning is, and the
    compile that saves fails with it."""
    with SAVING, ExitStack() as stack:
        try:
            stack.enter_context(file_lock(cache_file._index_path + ".lock"))
        except OSError as e:
            warnings.warn(
                f"numba's cache entry for {cache_file._index_path} is not saved: its lock "
                f"cannot be taken ({e}); this process runs the code it compiled, and the "
                "next process compiles it again",
                RuntimeWarning,
                stacklevel=4,  # numba's save_overload
            )
            yield False
        else:
            yield True


def indexed_names(cache_file: caching.IndexDataCacheFile) -> set[str]:
    """The data-file names that ``cache_file``'s index on disk names, whatever its source
    stamp (numba's ``_load_index`` counts an index of another stamp as empty); none for a
    missing index, one of another numba version, or one that cannot be read."""
    try:
        with open(cache_file._index_path, "rb") as f:
            if pickle.load(f) != cache_file._version:
                return set()
            overloads = pickle.loads(f.read())[1]
        return {name for name in overloads.values() if isinstance(name, str)}
    except Exception:  # missing, truncated or foreign: numba's own load decides what it is
        return set()


def data_numbers(cache_file: caching.IndexDataCacheFile, names) -> dict[str, int]:
    """``{data-file name: its number}`` for the names among ``names`` that are this cache
    file's data files (``<base>.<k>.nbc``)."""
    prefix, suffix = cache_file._data_name_pattern.split("{number:d}")
    pattern = re.compile(re.escape(prefix) + r"([0-9]+)" + re.escape(suffix) + r"\Z")
    return {n: int(m.group(1)) for n in names if (m := pattern.match(n))}


def locked_save(self: caching.IndexDataCacheFile, key: object, data: object) -> None:
    """Save a cache entry as ``IndexDataCacheFile.save`` does, under the index's lock, with a
    data-file number never used before by this kernel (module docstring).

    An existing key's data file is overwritten in place, as numba does (the same key under
    the same source is the same code). Uses the class's own helpers (``_load_index``,
    ``_data_name``, ``_save_data``, ``_save_index``), the same in numba 0.59 and 0.68.
    """
    with index_lock(self) as locked:
        if not locked:
            return
        overloads = self._load_index()
        data_name = overloads.get(key)
        if data_name is not None:
            self._save_data(data_name, data)
            return
        on_disk = data_numbers(self, os.listdir(self._cache_path))
        named = {*overloads.values(), *indexed_names(self)}
        used = [*on_disk.values(), *data_numbers(self, named).values()]
        data_name = self._data_name(max(used, default=0) + 1)
        self._save_data(data_name, data)
        overloads[key] = data_name
        self._save_index(overloads)
        for name in on_disk.keys() - set(overloads.values()):
            try:
                os.unlink(os.path.join(self._cache_path, name))
            except FileNotFoundError:
                pass


def locked_flush(self: caching.IndexDataCacheFile) -> None:
    """``IndexDataCacheFile.flush`` (an empty index) under the index's lock; the data files
    stay until the next save removes them, and their numbers are not reused."""
    with index_lock(self) as locked:
        if locked:
            self._save_index({})


#: Whether this process's fork took :data:`SAVING` (a signal can interrupt the wait, and
#: the fork then goes on without it).
FORK_HELD: list[bool] = []


def before_fork() -> None:
    """Wait for a save in another thread to end, and keep others from starting."""
    SAVING.acquire()
    FORK_HELD.append(True)


def after_fork() -> None:
    """In the parent and in the child: let saves start again."""
    if FORK_HELD:
        FORK_HELD.pop()
        SAVING.release()


#: Whether :func:`locked_save` is numba's save in this process: False without ``fcntl``, or
#: if a numba release no longer has the helpers it calls (then numba's own save stays).
INSTALLED = fcntl is not None and all(
    hasattr(caching.IndexDataCacheFile, name)
    for name in ("_load_index", "_data_name", "_save_data", "_save_index")
)
if INSTALLED:
    caching.IndexDataCacheFile.save = locked_save
    caching.IndexDataCacheFile.flush = locked_flush
    os.register_at_fork(before=before_fork, after_in_parent=after_fork, after_in_child=after_fork)
