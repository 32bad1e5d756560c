"""numba's on-disk kernel cache, saved under a file lock so that processes can share it.

The evaluator's and the planner's kernels are compiled with ``cache=True``: numba keeps each
compiled signature of a function in a data file (``<name>.<k>.nbc``) named by an index file
(``<name>.nbi``) beside it, and a later process loads the code instead of compiling it.
numba (0.59 to 0.68 at least) saves a new signature in four steps without a lock
(``numba.core.caching.IndexDataCacheFile.save``): it reads the index, picks the first free
data-file number, writes the index, then writes the data. Each file is replaced atomically;
the sequence is not. Two processes that first save two signatures of one kernel at once (the
spawn pools of label generation, pytest-xdist's workers, Ray's workers) can both pick
``.1.nbc``, and the index can end up naming one signature's file for the other, whose machine
code every later process loads and calls without a check until the source changes. Several
kernels have signatures that differ only by a literal constant, so such a mix-up would bake a
wrong constant into a verdict. A process that reads the index between the other's two writes
can also load a data file left from an older source.

:func:`locked_save` replaces that method when :mod:`analytic` is imported: it holds an
exclusive lock on ``<name>.nbi.lock`` beside the index for the whole read-modify-write, and it
writes the data file before the index entry that names it. A process that loads (and takes no
lock) then finds either no entry, and compiles, or an entry whose data is complete. The lock is
``fcntl.flock``, which the system releases when a process dies, so a killed process leaves no
stale lock. On a system without ``fcntl`` (Windows) numba's own save is left in place, and
:data:`INSTALLED` says so.

>>> import numba.core.caching
>>> INSTALLED == (numba.core.caching.IndexDataCacheFile.save is locked_save)
True
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator
from contextlib import contextmanager

from numba.core import caching

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

#: numba's own save, kept for reference and for the tests that show its race.
NUMBA_SAVE = caching.IndexDataCacheFile.save


@contextmanager
def file_lock(path: str) -> Iterator[None]:
    """Hold an exclusive ``flock`` on *path* (created if missing) for the block.

    Blocks until no other open file description holds it, in this process or another; the
    system releases it when the file is closed or the process dies.

    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with file_lock(os.path.join(folder, "x.lock")):
    ...     os.listdir(folder)
    ['x.lock']
    >>> import shutil; shutil.rmtree(folder)
    """
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def locked_save(self: caching.IndexDataCacheFile, key: object, data: object) -> None:
    """Save a cache entry as ``IndexDataCacheFile.save`` does, under the index's lock.

    The index is read, the entry's data file written, and then (for a new key) the index
    written, all while holding ``<index>.lock``; an existing key's data file is overwritten
    in place, as numba does. Uses the class's own helpers (``_load_index``, ``_data_name``,
    ``_save_data``, ``_save_index``), which numba has kept unchanged since 0.4x.
    """
    with file_lock(self._index_path + ".lock"):
        overloads = self._load_index()
        data_name = overloads.get(key)
        if data_name is None:
            taken = set(overloads.values())
            data_name = next(
                name for name in map(self._data_name, itertools.count(1)) if name not in taken
            )
            self._save_data(data_name, data)
            overloads[key] = data_name
            self._save_index(overloads)
        else:
            self._save_data(data_name, data)


#: Whether :func:`locked_save` is numba's save in this process: False without ``fcntl``, or
#: if a numba release no longer has the helpers it calls (then numba's own save stays).
INSTALLED = fcntl is not None and all(
    hasattr(caching.IndexDataCacheFile, name)
    for name in ("_load_index", "_data_name", "_save_data", "_save_index")
)
if INSTALLED:
    caching.IndexDataCacheFile.save = locked_save
