"""Results over training seeds, by rliable's conventions (Agarwal et al., NeurIPS 2021).

- :func:`iqm`: the interquartile mean, the mean of the middle 50 % of the scores of all runs
  (and tasks): ``scipy.stats.trim_mean(scores, 0.25, axis=None)``, as
  ``rliable.metrics.aggregate_iqm``.
- :func:`iqm_ci`: the IQM with its **stratified-bootstrap** 95 % confidence interval
  (percentile method): the runs of each task are resampled with replacement, task by task.
  It uses the ``rliable`` package where it imports (``pip install rliable``; rliable 1.2.0
  does not import under pandas 3, through arch 7.2.0) and ``scipy.stats.bootstrap`` (one
  independent sample per task: the same stratified bootstrap) where it does not;
  ``SeedAggregate.method`` says which. The point estimate is the same in both;
  the interval differs only by bootstrap noise.
- :func:`seed_success`: per-seed success rates with their Wilson 95 % intervals
  (:func:`agents.evaluation.wilson_interval`, the binomial interval every agent table uses).

``scores`` is ``(n_runs,)`` (one score per training seed, one task) or ``(n_runs, n_tasks)``
(e.g. success rate of each seed on each object set), any unit (here a success fraction).

>>> r = iqm_ci([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8], reps=2000, seed=0)
>>> round(r.iqm, 3), r.n_runs, r.n_tasks
(0.45, 8, 1)
>>> 0.1 <= r.ci[0] < r.iqm < r.ci[1] <= 0.8
True
>>> [(rate, tuple(round(x, 3) for x in ci)) for rate, ci in seed_success([45, 40], 50)]
[(0.9, (0.786, 0.957)), (0.8, (0.67, 0.888))]
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .evaluation import wilson_interval

__all__ = ["SeedAggregate", "iqm", "iqm_ci", "seed_success"]

BACKENDS = ("auto", "rliable", "scipy")


@dataclass(frozen=True)
class SeedAggregate:
    """IQM of ``n_runs`` x ``n_tasks`` scores and its ``confidence`` bootstrap interval
    ``ci = (low, high)`` (same unit as the scores); ``method``: ``"rliable"`` or
    ``"scipy"``."""

    iqm: float
    ci: tuple[float, float]
    n_runs: int
    n_tasks: int
    confidence: float
    reps: int
    method: str

    def __str__(self) -> str:
        return (
            f"IQM {self.iqm:.3f} [{self.ci[0]:.3f}, {self.ci[1]:.3f}] "
            f"({self.confidence:.0%} stratified bootstrap, {self.n_runs} runs x "
            f"{self.n_tasks} tasks, {self.method})"
        )


def _as_runs_by_tasks(scores) -> np.ndarray:
    a = np.asarray(scores, dtype=np.float64)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise ValueError(f"scores must be (n_runs,) or (n_runs, n_tasks), got shape {a.shape}")
    if a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"scores must hold at least one run and one task, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("scores must be finite (no nan or inf)")
    return a


def iqm(scores) -> float:
    """Interquartile mean of all scores ``(n_runs,)`` or ``(n_runs, n_tasks)``.

    >>> iqm([0.0, 0.5, 0.5, 0.5, 0.5, 1.0, 1.0, 100.0])   # the outlier is trimmed
    0.625
    """
    from scipy.stats import trim_mean

    return float(trim_mean(_as_runs_by_tasks(scores), 0.25, axis=None))


def _rliable_works() -> bool:
    """Whether ``rliable.library`` imports (it is missing, or broken by its dependencies:
    rliable 1.2.0 imports arch, and arch 7.2.0 fails to import under pandas 3)."""
    try:
        import rliable.library  # noqa: F401
    except Exception:  # ImportError, or TypeError inside arch under pandas 3
        return False
    return True


def _rliable_ci(a: np.ndarray, reps: int, confidence: float, seed: int) -> tuple[float, float]:
    from rliable import library as rly
    from rliable import metrics

    with warnings.catch_warnings():  # arch: "random_state is deprecated" (rliable's call)
        warnings.simplefilter("ignore", FutureWarning)
        _, intervals = rly.get_interval_estimates(
            {"x": a},
            lambda x: np.array([metrics.aggregate_iqm(x)]),
            reps=reps,
            confidence_interval_size=confidence,
            random_state=np.random.RandomState(seed),
        )
    lo, hi = np.asarray(intervals["x"], dtype=np.float64).reshape(2)
    return float(lo), float(hi)


def _scipy_ci(a: np.ndarray, reps: int, confidence: float, seed: int) -> tuple[float, float]:
    from scipy.stats import bootstrap, trim_mean

    def statistic(*tasks, axis=-1):  # each task's runs resampled on their own: stratified
        return trim_mean(np.concatenate(tasks, axis=axis), 0.25, axis=axis)

    res = bootstrap(
        tuple(a.T),
        statistic,
        n_resamples=reps,
        confidence_level=confidence,
        method="percentile",
        vectorized=True,
        paired=False,
        random_state=np.random.default_rng(seed),
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def iqm_ci(
    scores, *, reps: int = 2000, confidence: float = 0.95, seed: int = 0, backend: str = "auto"
) -> SeedAggregate:
    """IQM of ``scores`` with its stratified-bootstrap interval (percentile method, ``reps``
    resamples, seeded by ``seed``). ``backend``: ``"auto"`` (rliable where installed, else
    scipy), ``"rliable"`` or ``"scipy"``."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if int(reps) < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
    if not 0.0 < float(confidence) < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    a = _as_runs_by_tasks(scores)
    if backend == "auto":
        backend = "rliable" if _rliable_works() else "scipy"
    if backend == "rliable":
        if not _rliable_works():
            raise ValueError(
                "backend='rliable' needs an importable rliable (`pip install "
                "rliable`; rliable 1.2 fails to import with pandas 3, through "
                "arch 7.2): use backend='scipy'"
            )
        lo, hi = _rliable_ci(a, int(reps), float(confidence), int(seed))
    else:
        lo, hi = _scipy_ci(a, int(reps), float(confidence), int(seed))
    point = iqm(a)
    # a constant bootstrap distribution gives lo == hi up to rounding; keep lo <= point <= hi
    lo, hi = min(lo, point), max(hi, point)
    return SeedAggregate(
        point, (lo, hi), a.shape[0], a.shape[1], float(confidence), int(reps), backend
    )


def seed_success(successes, episodes) -> list[tuple[float, tuple[float, float]]]:
    """``[(rate, (low, high)), ...]``: each seed's success rate with its Wilson 95 % interval;
    ``successes (n_runs,)`` counts out of ``episodes`` (an int, or ``(n_runs,)``)."""
    s = np.asarray(successes)
    n = np.broadcast_to(np.asarray(episodes), s.shape)
    if s.ndim != 1:
        raise ValueError(f"successes must be (n_runs,), got shape {s.shape}")
    if np.any(n < 1) or np.any(s < 0) or np.any(s > n):
        raise ValueError("need 0 <= successes <= episodes and episodes >= 1 for every seed")
    return [(float(k / m), wilson_interval(int(k), int(m))) for k, m in zip(s, n)]
