"""Achievable robustness of an object, and the table that keeps ``reset`` fast.

An object's **achievable robustness** is the robustness of the best placement that the
privileged robust planner finds on its true outline:
``plan_cage(boundary_cloud(outline, 64), objective="robust", sigma=ROBUSTNESS_SIGMA_M,
finger_radius=r, seed=0).robustness`` (see :mod:`analytic.robust`): the probability that the
planned cage stays a valid complete cage when every finger is off by Gaussian error of 1 mm
per axis. It depends only on the outline and the finger radius (the search is seeded), so it is
computed once per object.

The default ``train`` and ``test`` sets keep only objects whose achievable robustness is at
least :data:`ROBUSTNESS_BAR` (0.9) with the default 5 mm fingers: an episode of the benchmark
can be won in practice. The ``hard`` set keeps the draws of its own families that fall below
the bar, each with its measured robustness.

The values for the default catalogues (``object_seed=0``, 1000 entries of each set, 5 mm
fingers) ship in ``robustness_table.json`` beside this module, keyed by a hash of the outline;
``python -m experiments.object_sets`` rebuilds it. Anything else (another seed, pool size or
finger radius, a custom object) is computed on first use (0.05-1.5 s per object, so 8-25
minutes for a fresh catalogue of 1000 entries per set), memoised in the process, and kept on
disk (catalogue entries; a one-off draw is only memoised) so that later processes read it
instead (:func:`cache_dir`: ``$CAGE_ENV_CACHE``, else
``$XDG_CACHE_HOME/cage_env`` or ``~/.cache/cage_env``; ``CAGE_ENV_CACHE=off`` keeps nothing).
One small file per value, written atomically; an unreadable or out-of-range file is
recomputed and rewritten, and a cache that cannot be written is skipped with one warning.
The files sit in a folder named for :data:`CACHE_VERSION`, which changes whenever
:func:`compute_robustness` would return other values; deleting the folder is always safe.

>>> from cage_env.objects import named_object
>>> round(achievable_robustness(named_object("paper_box").polygon), 2) >= 0.9
True
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
import warnings
from functools import cache
from pathlib import Path

import numpy as np

from analytic.files import atomic_write_text

from .defaults import DEFAULT_FINGER_RADIUS_M

__all__ = [
    "DEFAULT_FINGER_RADIUS_M",
    "ROBUSTNESS_BAR",
    "ROBUSTNESS_SIGMA_M",
    "CACHE_VERSION",
    "achievable_robustness",
    "cache_dir",
    "compute_robustness",
    "load_table",
    "outline_key",
    "table_path",
]

ROBUSTNESS_SIGMA_M = 0.001  # (metres per axis) finger error of the achievable robustness
ROBUSTNESS_BAR = 0.9  # default sets keep objects at or above this achievable robustness
CLOUD_POINTS = 64  # boundary points the privileged planner searches
_PLANNER_SEED = 0  # the privileged planner's search seed
_TABLE = Path(__file__).with_name("robustness_table.json")
#: The on-disk cache's format and meaning: bump it whenever :func:`compute_robustness` (the
#: planner, its cloud, seed or sigma) would return other values for the same outline.
CACHE_VERSION = 1
_lock = threading.Lock()
_memo: dict[str, float] = {}
_use_table = True
_warned = False


def use_shipped_table(flag: bool) -> None:
    """Look values up in the shipped table (the default) or recompute every one (what
    rebuilding the table needs)."""
    global _use_table
    _use_table = bool(flag)


def table_path() -> Path:
    """Where the shipped table lives."""
    return _TABLE


def outline_key(polygon: np.ndarray, finger_radius_m: float) -> str:
    """Hex key of an outline ``(N, 2)`` (object frame, metres) and a finger radius."""
    p = np.ascontiguousarray(np.asarray(polygon, dtype=np.float64))
    h = hashlib.sha1(p.tobytes())
    h.update(np.float64(finger_radius_m).tobytes())
    h.update(np.float64(ROBUSTNESS_SIGMA_M).tobytes())
    return h.hexdigest()[:20]


def load_table(path: Path) -> dict[str, float]:
    """The ``{outline_key: robustness}`` table in ``path`` ({} if there is no file); a file
    that is not such a table raises ValueError naming it."""
    path = Path(path)
    if not path.exists():
        return {}
    try:
        data = json.loads(path.read_text())
        table = {str(k): float(v) for k, v in data["robustness"].items()}
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise ValueError(
            f"{path} is not a robustness table ({type(err).__name__}: {err}); "
            "rebuild it with `python -m experiments.object_sets`"
        ) from None
    bad = [k for k, v in table.items() if not 0.0 <= v <= 1.0]
    if bad:
        raise ValueError(
            f"{path} holds robustness values outside [0, 1] (keys {bad[:3]}); "
            "rebuild it with `python -m experiments.object_sets`"
        )
    return table


@cache
def _shipped() -> dict[str, float]:
    return load_table(_TABLE)


def cache_dir() -> Path | None:
    """The folder of the on-disk cache of computed values, or None when it is off.

    ``$CAGE_ENV_CACHE`` when set (``off``, ``0`` or empty: no cache), else
    ``$XDG_CACHE_HOME/cage_env``, else ``~/.cache/cage_env``; the values live in a subfolder
    named for :data:`CACHE_VERSION` and a fingerprint of the computation's parameters (cloud
    size, sigma, planner seed), so that changing one of them never reads old values.

    >>> import os
    >>> saved = os.environ.get("CAGE_ENV_CACHE")
    >>> os.environ["CAGE_ENV_CACHE"] = "off"
    >>> cache_dir() is None
    True
    >>> os.environ["CAGE_ENV_CACHE"] = "/tmp/cage_cache"
    >>> cache_dir().as_posix()  # doctest: +ELLIPSIS
    '/tmp/cage_cache/robustness-v1-...'
    >>> _ = os.environ.pop("CAGE_ENV_CACHE") if saved is None else os.environ.update(
    ...     CAGE_ENV_CACHE=saved)
    """
    env = os.environ.get("CAGE_ENV_CACHE")
    if env is not None:
        if env.strip().lower() in ("", "off", "0"):
            return None
        root = Path(env).expanduser()
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = (Path(xdg) if xdg else Path.home() / ".cache") / "cage_env"
    return root / f"robustness-v{CACHE_VERSION}-{_fingerprint()}"


@cache
def _fingerprint() -> str:
    """8 hex digits of what :func:`compute_robustness` depends on besides the outline and the
    finger radius (which the key holds): the cloud size, sigma and the planner's seed."""
    h = hashlib.sha1(repr((CLOUD_POINTS, ROBUSTNESS_SIGMA_M, _PLANNER_SEED)).encode())
    return h.hexdigest()[:8]


def _cache_file(folder: Path, key: str) -> Path:
    return folder / key[:2] / key


def _cache_read(key: str) -> float | None:
    """The cached value of ``key``, or None (no cache, no file, or a file that is not a
    number in [0, 1], which is then recomputed)."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        value = float(_cache_file(folder, key).read_text())
    except (OSError, ValueError):
        return None
    return value if 0.0 <= value <= 1.0 else None


def _cache_write(key: str, value: float) -> None:
    """Keep ``value`` under ``key`` (atomically: a reader sees the old file or the new one);
    a folder that cannot be written warns once and is skipped."""
    global _warned
    folder = cache_dir()
    if folder is None:
        return
    try:
        atomic_write_text(_cache_file(folder, key), repr(float(value)))
    except OSError as err:
        if not _warned:
            _warned = True
            warnings.warn(
                f"cannot write the robustness cache in {folder} ({err}); values are "
                "recomputed in each process (set CAGE_ENV_CACHE to a writable folder, or off)",
                stacklevel=3,
            )


def compute_robustness(polygon: np.ndarray, finger_radius_m: float) -> float:
    """The privileged robust planner's robustness at 1 mm on ``polygon`` (no table)."""
    from analytic.planner import boundary_cloud, plan_cage

    poly = np.asarray(polygon, dtype=np.float64)
    cloud = boundary_cloud(poly, max(CLOUD_POINTS, len(poly)))
    plan = plan_cage(
        cloud,
        objective="robust",
        sigma=ROBUSTNESS_SIGMA_M,
        finger_radius=float(finger_radius_m),
        seed=_PLANNER_SEED,
    )
    return float(plan.robustness)


def achievable_robustness(
    polygon: np.ndarray, finger_radius_m: float = DEFAULT_FINGER_RADIUS_M, *, persist: bool = True
) -> float:
    """Achievable robustness in [0, 1] of the outline ``polygon (N, 2)`` (metres, any frame:
    the value is invariant under rigid motions up to Monte-Carlo noise, but the table is keyed
    by the object-frame outline): from this process's memo, the shipped table, the on-disk
    cache (:func:`cache_dir`), or else computed and then cached (on disk only with
    ``persist``: the catalogues pass it, a one-off draw that no later process will meet
    does not, so the cache grows with the catalogues, about 4 KiB on disk per entry). With
    ``use_shipped_table(False)`` neither the table nor the cache is read."""
    key = outline_key(polygon, finger_radius_m)
    hit = _memo.get(key)
    if hit is None and _use_table:
        hit = _shipped().get(key)
        if hit is None:
            hit = _cache_read(key)
    if hit is None:
        hit = compute_robustness(polygon, finger_radius_m)
        if persist:
            _cache_write(key, hit)
    with _lock:
        _memo[key] = hit
    return hit


def memoised() -> dict[str, float]:
    """Every value computed or looked up in this process (for rebuilding the table)."""
    with _lock:
        return dict(_memo)
