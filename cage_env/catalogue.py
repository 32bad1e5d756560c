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
finger radius, a custom object) is computed on first use (0.05-1.5 s per object) and memoised
in the process.

>>> from cage_env.objects import named_object
>>> round(achievable_robustness(named_object("paper_box").polygon), 2) >= 0.9
True
"""

from __future__ import annotations

import hashlib
import json
import threading
from functools import cache
from pathlib import Path

import numpy as np

from .defaults import DEFAULT_FINGER_RADIUS_M

__all__ = [
    "DEFAULT_FINGER_RADIUS_M",
    "ROBUSTNESS_BAR",
    "ROBUSTNESS_SIGMA_M",
    "achievable_robustness",
    "compute_robustness",
    "load_table",
    "outline_key",
    "table_path",
]

ROBUSTNESS_SIGMA_M = 0.001  # (metres per axis) finger error of the achievable robustness
ROBUSTNESS_BAR = 0.9  # default sets keep objects at or above this achievable robustness
CLOUD_POINTS = 64  # boundary points the privileged planner searches
_TABLE = Path(__file__).with_name("robustness_table.json")
_lock = threading.Lock()
_memo: dict[str, float] = {}
_use_table = True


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
        seed=0,
    )
    return float(plan.robustness)


def achievable_robustness(
    polygon: np.ndarray, finger_radius_m: float = DEFAULT_FINGER_RADIUS_M
) -> float:
    """Achievable robustness in [0, 1] of the outline ``polygon (N, 2)`` (metres, any frame:
    the value is invariant under rigid motions up to Monte-Carlo noise, but the table is keyed
    by the object-frame outline), from the table when it is there."""
    key = outline_key(polygon, finger_radius_m)
    hit = _memo.get(key)
    if hit is None and _use_table:
        hit = _shipped().get(key)
    if hit is None:
        hit = compute_robustness(polygon, finger_radius_m)
    with _lock:
        _memo[key] = hit
    return hit


def memoised() -> dict[str, float]:
    """Every value computed or looked up in this process (for rebuilding the table)."""
    with _lock:
        return dict(_memo)
