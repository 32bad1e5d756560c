"""Where the agents' files live, defined once, and how archives are written: the repository
checkout, the packaged hyperparameter folder, and ``.npz`` archives with their metadata.
Every file is written through :func:`analytic.files.atomic_write`, so that a failed or
interrupted save leaves the previous file as it was.

- :data:`ROOT`: the checkout that holds ``agents/``; training commands write their runs under
  ``ROOT / "runs"`` and the committed models are under ``ROOT / "models"``.
- :data:`HYPERPARAMS`: ``agents/hyperparams``, the rl-zoo-style yaml recipes.
- :func:`npz_path`: the file name numpy gives an archive saved at a path (``.npz`` appended
  when missing), and :func:`npz_read_path`, the file a loader reads for a path.
- :func:`save_npz`: named arrays and a JSON ``meta`` written to such an archive, all or
  nothing (how label sets and datasets are saved).
- :func:`plain_data`: metadata as plain Python values (what JSON and
  ``torch.load(weights_only=True)`` read back).

>>> (HYPERPARAMS / "actor.yml").is_file(), HYPERPARAMS.parent.name
(True, 'agents')
"""

from __future__ import annotations

import json
from pathlib import Path, PurePath

from analytic.files import atomic_write

__all__ = [
    "HYPERPARAMS",
    "ROOT",
    "npz_path",
    "npz_read_path",
    "plain_data",
    "save_npz",
]

ROOT = Path(__file__).resolve().parents[1]
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"


def npz_path(path) -> Path:
    """The file that ``numpy.savez`` writes for ``path``: ``path`` itself when its name ends in
    ``.npz``, else ``path`` with ``.npz`` appended. Savers and loaders of ``.npz`` archives use
    it, so that a path without the suffix names the same file for both.

    >>> npz_path("data/labels").as_posix(), npz_path("data/labels.npz").as_posix()
    ('data/labels.npz', 'data/labels.npz')
    >>> npz_path("data/v1.2").as_posix()
    'data/v1.2.npz'
    """
    p = Path(path)
    return p if p.name.endswith(".npz") else p.with_name(p.name + ".npz")


def npz_read_path(path) -> Path:
    """The file a loader of ``.npz`` archives reads for ``path``: ``path`` itself when it is a
    file (whatever its name), else :func:`npz_path` of it, the file a saver wrote for it.

    >>> npz_read_path(HYPERPARAMS / "actor.yml").name, npz_read_path("data/labels").as_posix()
    ('actor.yml', 'data/labels.npz')
    """
    p = Path(path)
    return p if p.is_file() else npz_path(p)


def save_npz(path, arrays: dict, meta: dict) -> Path:
    """Write ``arrays`` (name to array) and ``meta`` to ``npz_path(path)``, compressed, and
    return that path. ``meta`` is stored as the array ``meta``, a JSON string of
    :func:`plain_data` values (numpy scalars become Python numbers, tuples lists); a ``meta``
    that is not plain data raises ``ValueError`` before anything is written. All or nothing,
    through :func:`analytic.files.atomic_write`: a failed save leaves the previous file as it was.

    >>> import numpy as np, shutil, tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> p = save_npz(folder / "set", {"x": np.arange(3)}, {"seed": np.int64(3)})
    >>> with np.load(p) as z:
    ...     p.name, sorted(z.files), z["x"].tolist(), json.loads(str(z["meta"]))
    ('set.npz', ['meta', 'x'], [0, 1, 2], {'seed': 3})
    >>> save_npz(folder / "set", {"x": np.zeros(1)}, {"f": len})
    Traceback (most recent call last):
    ...
    ValueError: meta['f'] is a builtin_function_or_method; only dicts, lists, tuples, str, int,
    float, bool, None, numpy values and paths can be saved
    >>> with np.load(p) as z:
    ...     z["x"].tolist()
    [0, 1, 2]
    >>> shutil.rmtree(folder)
    """
    import numpy as np

    p = npz_path(path)
    text = json.dumps(plain_data(meta, "meta"))
    with atomic_write(p) as fh:
        np.savez_compressed(fh, **arrays, meta=np.array(text))
    return p


_PLAIN = (str, int, float, bool, type(None))


def plain_data(value, where: str = "value"):
    """``value`` as plain Python data: numpy scalars and arrays (anything with ``tolist``) become
    Python numbers and lists and paths become strings, recursively through dicts, lists and
    tuples (which stay dicts, lists and tuples). Such data round-trip through JSON and through
    ``torch.load(weights_only=True)``.

    Raises ``ValueError``, naming the entry by ``where`` (e.g. ``extra['note']``), for any other
    value (a function, a set, an arbitrary object): it could not be read back safely.

    >>> import numpy as np
    >>> plain_data({"seed": np.int64(3), "hw": (64, np.int32(64)), "out": Path("a/b")})
    {'seed': 3, 'hw': (64, 64), 'out': 'a/b'}
    >>> plain_data({"f": len}, "extra")
    Traceback (most recent call last):
    ...
    ValueError: extra['f'] is a builtin_function_or_method; only dicts, lists, tuples, str, int,
    float, bool, None, numpy values and paths can be saved
    """
    if type(value) in _PLAIN:  # exactly: numpy's float64 and str_ are subclasses
        return value
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, dict):
        return {
            plain_data(k, f"{where} key {k!r}"): plain_data(v, f"{where}[{k!r}]")
            for k, v in value.items()
        }
    if isinstance(value, (list, tuple)):
        items = [plain_data(v, f"{where}[{i}]") for i, v in enumerate(value)]
        return items if isinstance(value, list) else tuple(items)
    if callable(getattr(value, "tolist", None)):  # numpy scalars and arrays, torch tensors
        return plain_data(value.tolist(), where)
    for base in (bool, int, float, str):  # subclasses such as an IntEnum
        if isinstance(value, base):
            return base(value)
    raise ValueError(
        f"{where} is a {type(value).__name__}; only dicts, lists, tuples, str, int, float, "
        "bool, None, numpy values and paths can be saved"
    )
