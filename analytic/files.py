"""How the project writes a file: all or nothing.

Every file that the project keeps (a model, a label set, a dataset, a run's log, the
robustness table and its on-disk cache, a results table or figure) is written through
:func:`atomic_write`, so that a failed or interrupted write leaves the previous file as it was.
It lives in ``analytic``, the bottom layer, and needs only the standard library, so that
``cage_env``, ``agents`` and every experiment import the one writer, the evaluator-only
experiments too (they run without the env's and the agents' extras).

- :func:`atomic_write`: a binary file object whose data replace the file only when the
  ``with`` block ends without an exception;
- :func:`atomic_write_text`: a text file (UTF-8) written through it;
- :func:`save_figure`: a matplotlib figure written through it (its format from the name);
- :func:`writable_out`: whether a command can write its ``--out`` there, checked before its
  work (:func:`out_folder` and :func:`out_file`: the same as ``argparse`` types);
- :func:`is_temporary`: whether a file name is one of its temporary files, which a listing of
  a folder being written can meet.

>>> import shutil, tempfile
>>> folder = Path(tempfile.mkdtemp())
>>> atomic_write_text(folder / "run" / "log.json", '{"seed": 0}').read_text()
'{"seed": 0}'
>>> shutil.rmtree(folder)
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import functools
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

__all__ = [
    "atomic_write",
    "atomic_write_text",
    "is_temporary",
    "out_file",
    "out_folder",
    "save_figure",
    "writable_out",
]

#: The suffix of :func:`atomic_write`'s temporary files (their names start with a dot too).
TEMPORARY_SUFFIX = ".tmp"


@functools.cache
def _umask() -> int:
    """The process's umask, read once (reading it sets it for an instant, which another
    thread creating a file could meet)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_write(path) -> Iterator[BinaryIO]:
    """A binary file object to write ``path`` through, all or nothing.

    The data go to a temporary file in ``path``'s folder (created if missing), which replaces
    ``path`` (``os.replace``, atomic on one file system) only when the ``with`` block ends
    without an exception. On any exception (``KeyboardInterrupt`` included) the temporary file
    is removed and ``path`` is left as it was: a reader sees the old file or the new one, never
    a part. The new file gets an ordinary file's permissions (``0o666`` less the umask) and is
    a new file: a hard link to the old one keeps the
    old data. A ``path`` that is a symbolic link is written through: its target gets the new
    file and the link stays (a dangling link's target folder is created, as ``path``'s own
    folder is; a link loop is an ``OSError``, as with ``open``).

    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> with atomic_write(folder / "a.bin") as fh:
    ...     _ = fh.write(b"old")
    >>> with atomic_write(folder / "a.bin") as fh:
    ...     _ = fh.write(b"half of the n")
    ...     raise OSError("disk full")
    Traceback (most recent call last):
    ...
    OSError: disk full
    >>> (folder / "a.bin").read_bytes(), sorted(p.name for p in folder.iterdir())
    (b'old', ['a.bin'])
    >>> import shutil; shutil.rmtree(folder)
    """
    p = Path(os.path.realpath(path))  # through a symbolic link, to its target
    if p.is_symlink():  # realpath stops at a loop
        raise OSError(errno.ELOOP, "too many levels of symbolic links", str(path))
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=TEMPORARY_SUFFIX)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # as an ordinary file would be, not mkstemp's 0600
        os.replace(tmp, p)
        tmp = None
    finally:
        if tmp is not None:  # a write that failed half way leaves no temporary file
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def atomic_write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_write`, all or nothing, and
    return ``path`` as a :class:`~pathlib.Path`: how a run's ``log.json`` and ``config.yml``
    are written, so that a failed write leaves the previous one as it was.

    >>> import shutil, tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> atomic_write_text(folder / "run" / "log.json", '{"seed": 0}').read_text()
    '{"seed": 0}'
    >>> shutil.rmtree(folder)
    """
    p = Path(path)
    data = text.encode("utf-8")
    with atomic_write(p) as fh:
        fh.write(data)
    return p


def is_temporary(path) -> bool:
    """Whether ``path``'s name is that of one of :func:`atomic_write`'s temporary files (a
    dot, the target's name, random characters and :data:`TEMPORARY_SUFFIX`): a write under
    way, or one killed before it could remove its file.

    >>> is_temporary(".model.pt.k2x9q1.tmp"), is_temporary("model.pt"), is_temporary("a.tmp")
    (True, False, False)
    """
    name = Path(path).name
    return name.startswith(".") and name.endswith(TEMPORARY_SUFFIX)


def save_figure(fig, path, **savefig_kwargs) -> Path:
    """Write the matplotlib figure ``fig`` to ``path`` through :func:`atomic_write`, in the
    format that the name's suffix names (``.png``, ``.pdf``, ``.svg``), and return ``path``
    as a :class:`~pathlib.Path`; ``savefig_kwargs`` go to ``fig.savefig`` (e.g. ``dpi``).
    A figure that fails to draw leaves the previous file as it was. Raises ``ValueError``
    for a name without a suffix (matplotlib would pick its default format silently).

    >>> import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
    >>> import shutil, tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> fig = plt.figure(figsize=(1, 1))
    >>> save_figure(fig, folder / "f.png", dpi=20).read_bytes()[:4]
    b'\\x89PNG'
    >>> save_figure(fig, folder / "f")
    Traceback (most recent call last):
    ...
    ValueError: figure path 'f' has no suffix to name its format (.png, .pdf, .svg)
    >>> plt.close(fig); shutil.rmtree(folder)
    """
    p = Path(path)
    if not p.suffix:
        raise ValueError(
            f"figure path {p.name!r} has no suffix to name its format (.png, .pdf, .svg)"
        )
    with atomic_write(p) as fh:
        fig.savefig(fh, format=p.suffix[1:].lower(), **savefig_kwargs)
    return p


def writable_out(path, kind: str, parser=None) -> Path:
    """``path`` as a :class:`~pathlib.Path` when a run can write its ``kind`` (``"folder"``
    or ``"file"``) there: not an existing file for a folder, nor a folder for a file, under
    a folder that exists or can be made and is writable. A ``ValueError`` saying why not, so
    that a command refuses its ``--out`` before its work, not after it; with ``parser``,
    that :class:`argparse.ArgumentParser`'s error instead (argparse's exit, code 2).

    >>> import shutil, tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> writable_out(d / "runs" / "seed0", "folder") == d / "runs" / "seed0"
    True
    >>> (d / "f").write_text("x") and writable_out(d / "f", "folder")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: --out ... is a file; a folder is written there
    >>> writable_out(d / "f" / "model.pt", "file")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: --out ...model.pt cannot be made: ... is a file, not a folder
    >>> shutil.rmtree(d)
    """
    if kind not in ("folder", "file"):
        raise ValueError(f"kind must be 'folder' or 'file', got {kind!r}")
    p = Path(path)
    problem = _out_problem(p, kind)
    if problem is not None:
        if parser is None:
            raise ValueError(problem)
        parser.error(problem)
    return p


def _out_problem(p: Path, kind: str) -> str | None:
    """Why a run cannot write its ``kind`` at ``p`` (:func:`writable_out`), or None."""
    if kind == "folder" and p.exists() and not p.is_dir():
        return f"--out {p} is a file; a folder is written there"
    if kind == "file" and p.is_dir():
        return f"--out {p} is a folder; a file is written there"
    parent = p if kind == "folder" else p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        return f"--out {p} cannot be made: {parent} is a file, not a folder"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"--out {p} cannot be written: {parent} is not writable"
    return None


def out_folder(text: str) -> str:
    """An ``argparse`` ``type=`` for a command's ``--out`` folder: ``text`` as given when
    :func:`writable_out` takes it as a folder, else argparse's error at the parse (exit code
    2), before the command's work and not after it.

    Give a default as a :class:`~pathlib.Path`: argparse converts (and so checks) only a
    default given as text, and a run that never writes there (a smoke run writing to a
    temporary folder, say) should not be refused for it.

    >>> import argparse
    >>> ap = argparse.ArgumentParser(prog="exp")
    >>> _ = ap.add_argument("--out", type=out_folder, default=Path("results"))
    >>> ap.parse_args([]).out.as_posix(), ap.parse_args(["--out", "runs/a"]).out
    ('results', 'runs/a')
    >>> ap.parse_args(["--out", "/dev/null/x"])
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    return _checked_out(text, "folder")


def out_file(text: str) -> Path:
    """As :func:`out_folder`, for an ``--out`` that names the file a command writes; a
    :class:`~pathlib.Path`."""
    return Path(_checked_out(text, "file"))


def _checked_out(text: str, kind: str) -> str:
    problem = _out_problem(Path(text), kind)
    if problem is not None:
        raise argparse.ArgumentTypeError(problem.removeprefix("--out "))  # argparse names it
    return text
