"""Robustness of a placement to finger error: the probability that it stays a complete cage.

A placement's **robust success at** ``sigma`` is the probability that it is still a valid
complete cage (rotation included, no finger inside the object) when each finger is displaced by
an independent isotropic Gaussian error of standard deviation ``sigma`` per axis (metres). It is
estimated by Monte Carlo with the exact evaluator on every sample:

    p_hat = (1 / S) * #{s : fingers + eps_s is a valid complete cage},   eps_s ~ N(0, sigma^2 I6)

The draws come from ``numpy.random.default_rng(seed).normal(0, sigma, (S, 3, 2))`` and are the
same for every placement of one call (common random numbers): two placements are compared on
the same errors, so the difference of their estimates has far less noise than either, and the
estimate is a smooth function of the placement for a search to climb.

Standard error: ``p_hat`` is a binomial proportion, ``se = sqrt(p (1 - p) / S)`` (at most
``0.5 / sqrt(S)``: 0.031 at the default ``S = 256``); :func:`success_stderr` gives it, and a
Wilson interval is the right one near 0 or 1.

Relation to :func:`analytic.margin.complete_breaking_margin`: that margin is the smallest move
of a *single* finger, the others held still, that breaks the cage (deterministic, the worst
direction). It bounds one-finger errors only: simultaneous errors of all three fingers can break
a cage sooner, and a margin set by one narrow direction may cost little probability. The two
agree in order of magnitude: robust success at ``sigma`` is near 1 when ``sigma`` is well below
a third of the margin, and falls once ``sigma`` reaches it.

Example
-------
>>> import numpy as np
>>> from analytic import ConvexShape
>>> ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
>>> disc = ConvexShape(0.05 * np.c_[np.cos(ang), np.sin(ang)])
>>> a = np.deg2rad([90, 210, 330])
>>> fingers = 0.052 * np.c_[np.cos(a), np.sin(a)]   # 2 mm off a 5 cm disc
>>> robust_success(disc, fingers, sigma=1e-4, samples=64)
1.0
>>> robust_success(disc, 0.2 * np.c_[np.cos(a), np.sin(a)], sigma=1e-3, samples=64)
0.0
"""

from __future__ import annotations

import numpy as np

from .checks import as_fingers, check_count, check_metres, check_seed
from .evaluator import complete_counts
from .shape import ConvexShape, check_shape

__all__ = [
    "robust_success",
    "robust_success_batch",
    "finger_errors",
    "success_stderr",
    "check_errors",
    "check_sigma",
    "complete_fraction",
]


def check_sigma(sigma) -> float:
    """``sigma`` as a float, if it is a finite number > 0 (metres), else ValueError."""
    what = " (the standard deviation of each finger's error per axis)"
    return check_metres("sigma", sigma, positive=True, what=what)


def check_errors(errors) -> np.ndarray:
    """``errors`` as a float array ``(S >= 1, 3, 2)`` of finite metres (finger-error draws),
    else ValueError."""
    try:
        eps = np.asarray(errors, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"errors must be an (S, 3, 2) array of metres: {exc}") from None
    if eps.ndim != 3 or eps.shape[1:] != (3, 2) or len(eps) == 0:
        raise ValueError(f"errors must have shape (S >= 1, 3, 2) metres, got {eps.shape}")
    if not np.all(np.isfinite(eps)):
        raise ValueError("errors contain NaN or inf")
    return eps


def _check_samples(samples) -> int:
    return check_count("samples", samples, 1)


def finger_errors(
    sigma: float, samples: int = 256, seed: int | np.random.Generator = 0
) -> np.ndarray:
    """The draws of :func:`robust_success`: ``(samples, 3, 2)`` metres, i.i.d. N(0, sigma^2).

    ``seed``: an int (``default_rng(seed)``) or a ``numpy.random.Generator``.

    >>> finger_errors(0.001, 4, seed=0).shape
    (4, 3, 2)
    """
    s = check_sigma(sigma)
    n = _check_samples(samples)
    rng = check_seed("seed", seed, generator=True)
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
    return rng.normal(0.0, s, size=(n, 3, 2))


def complete_fraction(shape: ConvexShape, fingers: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """(K,) fraction of the draws ``eps (S, 3, 2)`` under which ``fingers (K, 3, 2)`` stays a
    valid complete cage: :func:`robust_success_batch` without its input checks (for searches
    that score many placements on the same draws)."""
    comp, _ = complete_counts(shape, fingers, eps)  # complete implies valid
    return comp / len(eps)


def robust_success_batch(
    shape: ConvexShape,
    fingers,
    sigma: float,
    *,
    samples: int = 256,
    seed: int | np.random.Generator = 0,
    errors: np.ndarray | None = None,
) -> np.ndarray:
    """Robust success of K placements ``fingers (K, 3, 2)`` (world frame, metres): ``(K,)``.

    Every placement is scored on the same draws (:func:`finger_errors` with ``sigma``,
    ``samples`` and ``seed``), or on the given ``errors (S, 3, 2)`` metres, which then replace
    the draws (``sigma`` is still validated). Values are multiples of ``1 / samples``.

    >>> import numpy as np
    >>> from analytic import ConvexShape
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=0.005)
    >>> f = np.array([[[0.05, -0.0065], [0.0835, 0.0465], [0.0165, 0.0465]]])
    >>> robust_success_batch(tri, np.concatenate([f, f + 0.3]), 0.001, samples=32).tolist()
    [0.9375, 0.0]
    """
    shape = check_shape(shape)
    f = as_fingers(fingers, batch=True)
    if errors is None:
        eps = finger_errors(sigma, samples, seed)
    else:
        check_sigma(sigma)
        eps = check_errors(errors)
    if len(f) == 0:
        return np.zeros(0)
    return complete_fraction(shape, f, eps)


def robust_success(
    shape: ConvexShape,
    fingers,
    sigma: float,
    *,
    samples: int = 256,
    seed: int | np.random.Generator = 0,
) -> float:
    """Probability that ``fingers (3, 2)`` (world frame, metres) stays a valid complete cage
    under independent isotropic Gaussian finger errors of ``sigma`` metres per axis.

    Monte Carlo over ``samples`` draws (seeded by ``seed``) with the exact evaluator; standard
    error ``sqrt(p (1 - p) / samples)`` (:func:`success_stderr`).

    >>> import numpy as np
    >>> from analytic import ConvexShape
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=0.005)
    >>> f = [[0.05, -0.0065], [0.0835, 0.0465], [0.0165, 0.0465]]  # midpoints, 1.5 mm off
    >>> p = robust_success(tri, f, 0.001)
    >>> p, round(success_stderr(p, 256), 3)
    (0.91796875, 0.017)
    >>> robust_success(tri, f, 0.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: sigma must be a finite number > 0 metres ...
    """
    f = as_fingers(fingers, batch=False)
    return float(robust_success_batch(shape, f[None], sigma, samples=samples, seed=seed)[0])


def success_stderr(p, samples: int):
    """Standard error of a robust-success estimate ``p`` (a fraction in [0, 1], or an array
    of them; NaN, no estimate, gives NaN) from ``samples`` draws; ValueError for a ``p``
    outside [0, 1] or not a number.

    >>> round(success_stderr(0.9, 256), 4)
    0.0187
    """
    n = _check_samples(samples)
    if np.asarray(p).dtype.kind not in "iuf":  # None, strings, bools: not estimates
        raise ValueError(f"p must be a fraction in [0, 1] or an array of them, got {p!r}")
    p = np.asarray(p, dtype=float)
    if not np.all(((p >= 0.0) & (p <= 1.0)) | np.isnan(p)):
        raise ValueError(f"p must be fractions in [0, 1] (robust success), got {p}")
    se = np.sqrt(p * (1.0 - p) / n)
    return float(se) if se.ndim == 0 else se
