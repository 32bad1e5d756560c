"""The reward of one placement, from :func:`analytic.evaluate` on the true object.

With ``l = sqrt(object area)`` (metres, finger radius excluded) and the evaluator's shaped
``score`` (see :class:`analytic.CageEvaluation`), the reward is

``reward = (score - 1) + success_bonus * complete``

split into four terms, of which at most two are non-zero and which sum to the reward:

=====================  =====================================================================
``reward_success``     ``success_bonus`` (1.0) for a complete cage, else 0; with
                       ``reward_mode="robust"``: ``success_bonus * robust_success`` for any
                       valid placement (the fraction of the episode's finger-error draws
                       under which it is a complete cage)
``reward_margin``      complete cage: ``margin / l`` (``reward_mode="score"``), or
                       ``margin / oracle_margin`` (``"oracle_ratio"``); else 0
``reward_near_miss``   valid but not a complete cage: ``score - 1``, in (-1, -0.01]: from
                       about -1 (far from any cage) through -0.5 (translational cage that
                       escapes at once by rotating) to -0.01 (almost complete); else 0
``reward_penetration`` a finger inside the object: ``score - 1 = -2 - penetration / l``; else 0
=====================  =====================================================================

So the reward is positive exactly for complete cages (``> success_bonus``, growing with the
Exp. (5) margin), negative otherwise, informative for near misses, and every invalid
placement scores below every valid one. With ``reward_mode="score"`` and the default bonus the
reward of a complete cage equals the evaluator's score, ``1 + margin / l``.

When to use which: ``"score"`` (the default) rewards the exact verdict, which is what the
benchmark's success measures; ``"robust"`` rewards cages that survive finger error, so a
learner aims for placements that hold in practice rather than for exact contacts (the
reward of a nominal complete cage that breaks under most errors is about ``margin / l``, and
a near miss that becomes a cage under some errors earns part of the bonus).

``oracle_margin`` is the Exp. (5) value of the analytic planner's placement on the true object
(:func:`analytic.plan_cage`), cached per object. When the planner finds no cage the margin
term falls back to ``margin / l``.

>>> from types import SimpleNamespace as E
>>> t = reward_terms(E(valid=True, complete=True, margin=0.01, score=1.1), scale_m=0.1)
>>> round(t.total, 6), t.success, round(t.margin, 6)
(1.1, 1.0, 0.1)
>>> t = reward_terms(E(valid=False, complete=False, margin=0.0, score=-1.2), scale_m=0.1)
>>> round(t.total, 6), round(t.penetration, 6)
(-2.2, -2.2)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["OracleMargins", "RewardTerms", "reward_terms"]

REWARD_MODES = ("score", "oracle_ratio", "robust")


@dataclass(frozen=True)
class RewardTerms:
    """The reward's additive terms (unit-free); ``total`` is their sum."""

    success: float = 0.0
    margin: float = 0.0
    near_miss: float = 0.0
    penetration: float = 0.0

    @property
    def total(self) -> float:
        return self.success + self.margin + self.near_miss + self.penetration

    def as_info(self) -> dict:
        return {
            "reward_success": self.success,
            "reward_margin": self.margin,
            "reward_near_miss": self.near_miss,
            "reward_penetration": self.penetration,
        }


def reward_terms(
    ev,
    *,
    scale_m: float,
    success_bonus: float = 1.0,
    oracle_margin: float | None = None,
    robust_success: float | None = None,
) -> RewardTerms:
    """Terms for a :class:`analytic.CageEvaluation` ``ev`` on an object of size ``scale_m``
    (``sqrt(area)``, metres); ``oracle_margin`` switches the margin term to the ratio;
    ``robust_success`` (in [0, 1]) replaces the binary success term by
    ``success_bonus * robust_success``.

    >>> from types import SimpleNamespace as E
    >>> t = reward_terms(E(valid=True, complete=False, margin=0.0, score=0.6), scale_m=0.1,
    ...                  robust_success=0.25)
    >>> round(t.success, 6), round(t.near_miss, 6), round(t.total, 6)
    (0.25, -0.4, -0.15)
    """
    score = float(ev.score)
    if not ev.valid:
        return RewardTerms(penetration=score - 1.0)
    if robust_success is not None:
        bonus = float(success_bonus) * float(robust_success)
        if not ev.complete:
            return RewardTerms(success=bonus, near_miss=score - 1.0)
        return RewardTerms(success=bonus, margin=float(ev.margin) / scale_m)
    if not ev.complete:
        return RewardTerms(near_miss=score - 1.0)
    if oracle_margin is not None and oracle_margin > 0:
        margin = float(ev.margin) / oracle_margin
    else:
        margin = float(ev.margin) / scale_m
    return RewardTerms(success=float(success_bonus), margin=margin)


class OracleMargins:
    """Best Exp. (5) margin the analytic planner finds on each object, computed once per object.

    Keys are the object's outline in its own frame (so the pose does not matter) and the finger
    radius. ``get`` returns ``None`` when the planner finds no cage.
    """

    def __init__(self, boundary_points: int = 64) -> None:
        self.boundary_points = int(boundary_points)
        self._cache: dict[bytes, float | None] = {}

    def get(self, polygon_local: np.ndarray, finger_radius_m: float) -> float | None:
        key = np.ascontiguousarray(polygon_local).tobytes() + np.float64(finger_radius_m).tobytes()
        if key not in self._cache:
            self._cache[key] = self._plan(polygon_local, finger_radius_m)
        return self._cache[key]

    def _plan(self, polygon_local: np.ndarray, finger_radius_m: float) -> float | None:
        from analytic import plan_cage

        from .scene import resample_ring

        n = max(self.boundary_points, len(polygon_local))
        plan = plan_cage(resample_ring(polygon_local, n), finger_radius=finger_radius_m)
        if plan.fingers is None or not math.isfinite(plan.margin) or plan.margin <= 0:
            return None
        return float(plan.margin)
