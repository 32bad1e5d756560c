"""Slow, obviously-correct reference for robust caging (tests only; docs/design.md section 7).

Written from the specification alone, without reading ``analytic/robust.py`` or the robust part
of ``analytic/planner.py``.  The caging verdicts come from the project's one evaluator,
``analytic.evaluate``, called on ONE placement at a time (the evaluator is checked against its own
reference in ``tests/reference_cage.py``); what this module pins down is everything around it:
the draws, the valid-and-complete logic and the counting.

Definitions
-----------
* Robustness of a placement ``fingers`` ``(3, 2)`` (world frame, metres) at ``sigma`` (metres):
  the probability that ``fingers + eps`` is a valid and complete cage, ``eps`` having ``(3, 2)``
  independent ``N(0, sigma^2)`` entries.
* Its estimate with ``samples`` draws and ``seed``: ``eps = default_rng(seed).normal(0, sigma,
  size=(samples, 3, 2))``, and the fraction of ``s`` for which ``evaluate(shape, fingers +
  eps[s])`` is ``valid and complete``.  Its standard error is ``sqrt(p (1 - p) / samples)``.

The exhaustive grid search
--------------------------
:func:`exhaustive_best_placement` restricts each finger to a finite set of candidate centres:
points at distance ``r + d`` from the object (``r`` the finger radius, ``d`` in
``grid.offsets_m``), i.e. on the offset curves of the dilated outline, found along rays from the
object's centroid at ``grid.n_angles`` evenly spaced polar angles (starting at ``grid.angle0``).
Every unordered triplet of candidates (``itertools.combinations``) is a placement.  Then:

1. screen: keep the triplets that are complete cages at their nominal position (and, optionally,
   any that succeed on at least one of ``grid.screen_draws`` draws; see below);
2. score every kept triplet with :func:`reference_robust_success` on ``grid.samples`` draws of
   ``seed`` (the same draws for all: common random numbers);
3. re-score the ``grid.top_k`` best on ``grid.samples`` draws of ``seed + 1``, choose the best by
   the sum of both scores;
4. report the chosen triplet's robustness on ``grid.final_samples`` FRESH draws (``seed + 2``),
   so the reported value is an unbiased estimate for that one placement, with no winner's curse.

Every step can only make the reported best *smaller* than the grid's true best (the screen drops
placements, the choice is noisy, the final draws are fresh), never larger than the true
robustness of a real placement beyond Monte-Carlo noise.  A test "the planner reaches at least
the grid's best minus a tolerance" is therefore never made harder by these shortcuts.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass

import numpy as np

import analytic

__all__ = [
    "Grid",
    "GridResult",
    "candidate_centres",
    "distance_to_polygon",
    "reference_draws",
    "reference_robust_success",
    "reference_robust_success_vectorised",
    "exhaustive_best_placement",
    "standard_error",
]


def reference_draws(sigma: float, samples: int, seed: int) -> np.ndarray:
    """The specified draws: ``(samples, 3, 2)`` metres, world frame."""
    return np.random.default_rng(seed).normal(0.0, sigma, size=(samples, 3, 2))


def reference_robust_success(
    shape,
    fingers,
    sigma: float,
    samples: int = 256,
    seed: int = 0,
    *,
    eps: np.ndarray | None = None,
) -> float:
    """Fraction of the draws for which ``fingers + eps[s]`` is a valid, complete cage.

    One ``analytic.evaluate`` call per draw.  ``eps`` (``(S, 3, 2)``, metres) replaces the
    specified draws when given (``sigma``, ``samples`` and ``seed`` are then ignored); the
    invariance test uses it to feed rotated draws.
    """
    fingers = np.asarray(fingers, dtype=float)
    assert fingers.shape == (3, 2)
    if eps is None:
        eps = reference_draws(sigma, samples, seed)
    successes = 0
    for s in range(len(eps)):
        ev = analytic.evaluate(shape, fingers + eps[s])
        if ev.valid and ev.complete:
            successes += 1
    return successes / len(eps)


def reference_robust_success_vectorised(
    shape, fingers, sigma: float, samples: int = 256, seed: int = 0
) -> float:
    """:func:`reference_robust_success` with one ``analytic.evaluate_batch`` call over all draws
    (checked equal to the one-at-a-time loop in the tests; used for large stress runs)."""
    fingers = np.asarray(fingers, dtype=float)
    assert fingers.shape == (3, 2)
    eps = reference_draws(sigma, samples, seed)
    ev = analytic.evaluate_batch(shape, fingers[None] + eps)
    return int(np.count_nonzero(ev.valid & ev.complete)) / samples


def standard_error(p: float, samples: int) -> float:
    """Binomial standard error of an estimate ``p`` from ``samples`` draws."""
    return math.sqrt(max(p * (1.0 - p), 0.0) / samples)


# ----------------------------------------------------------------------------- grid candidates


def distance_to_polygon(poly: np.ndarray, x: np.ndarray) -> float:
    """Euclidean distance from point ``x`` to the closed convex polygon ``poly`` (CCW); 0 inside."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    e = b - a
    inside = np.all(e[:, 0] * (x[1] - a[:, 1]) - e[:, 1] * (x[0] - a[:, 0]) >= 0.0)
    if inside:
        return 0.0
    t = np.clip(np.einsum("ij,ij->i", x - a, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    foot = a + t[:, None] * e
    return float(np.min(np.linalg.norm(x - foot, axis=1)))


def _point_at_distance(poly: np.ndarray, centre: np.ndarray, phi: float, dist: float) -> np.ndarray:
    """The point on the ray ``centre + t (cos phi, sin phi)`` at distance ``dist`` from ``poly``.

    ``centre`` is inside the convex polygon, so the distance grows monotonically along the ray
    once it leaves the polygon: bisection.
    """
    u = np.array([math.cos(phi), math.sin(phi)])
    lo = 0.0
    hi = float(np.max(np.linalg.norm(poly - centre, axis=1))) + dist + 1e-3
    assert distance_to_polygon(poly, centre + hi * u) > dist
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if distance_to_polygon(poly, centre + mid * u) < dist:
            lo = mid
        else:
            hi = mid
    return centre + hi * u


def candidate_centres(shape, n_angles: int, offsets_m, angle0: float = 0.0) -> np.ndarray:
    """Finger centres at distance ``finger_radius + d`` from the object (``d`` in ``offsets_m``),
    on rays from the centroid at ``n_angles`` polar angles: ``(n_angles * len(offsets_m), 2)``."""
    poly = np.asarray(shape.vertices, dtype=float)
    c = np.asarray(shape.centroid, dtype=float)
    out = []
    for k in range(n_angles):
        phi = angle0 + 2.0 * math.pi * k / n_angles
        for d in offsets_m:
            out.append(_point_at_distance(poly, c, phi, shape.finger_radius + float(d)))
    return np.array(out)


@dataclass(frozen=True)
class Grid:
    """The finite placement grid and the budget of the exhaustive search."""

    n_angles: int = 12
    offsets_m: tuple[float, ...] = (0.001, 0.0025, 0.004, 0.006)
    angle0: float = 0.0
    samples: int = 24  # draws of the scoring passes (steps 2 and 3)
    top_k: int = 12  # re-scored in step 3
    final_samples: int = 512  # fresh draws of the reported value (step 4)
    screen_draws: int = 0  # step 1 also keeps triplets that succeed on one of these draws


@dataclass(frozen=True)
class GridResult:
    fingers: np.ndarray | None  # (3, 2) world frame, metres; None when nothing on the grid cages
    value: float  # robustness of ``fingers`` on fresh draws (0 when None)
    value_se: float  # its standard error
    n_candidates: int
    n_triplets: int
    n_screened: int  # triplets kept by the screen (step 1)
    seconds: float


def exhaustive_best_placement(
    shape, sigma: float, samples: int | None = None, seed: int = 0, grid: Grid | None = None
) -> GridResult:
    """The best placement of a finite grid by the reference robustness (see the module doc).

    ``samples`` (if given) overrides ``grid.samples``.
    """
    t0 = time.perf_counter()
    grid = grid or Grid()
    n_s = int(samples if samples is not None else grid.samples)
    cand = candidate_centres(shape, grid.n_angles, grid.offsets_m, grid.angle0)
    trips = list(itertools.combinations(range(len(cand)), 3))
    placements = cand[np.array(trips)]  # (T, 3, 2)

    # 1. screen (the evaluator on the nominal placements; optionally on a few draws too)
    nominal = analytic.evaluate_batch(shape, placements)
    keep = nominal.valid & nominal.complete
    if grid.screen_draws > 0:
        scr = reference_draws(sigma, grid.screen_draws, seed + 3)
        for e in scr:
            ev = analytic.evaluate_batch(shape, placements + e)
            keep |= ev.valid & ev.complete
    kept = np.flatnonzero(keep)
    if len(kept) == 0:
        return GridResult(None, 0.0, 0.0, len(cand), len(trips), 0, time.perf_counter() - t0)

    # 2. score every kept triplet on common draws
    eps1 = reference_draws(sigma, n_s, seed)
    s1 = np.array([reference_robust_success(shape, placements[t], sigma, eps=eps1) for t in kept])
    # 3. re-score the best on other draws; choose by the sum
    order = np.argsort(-s1, kind="stable")[: grid.top_k]
    eps2 = reference_draws(sigma, n_s, seed + 1)
    s2 = np.array(
        [reference_robust_success(shape, placements[kept[o]], sigma, eps=eps2) for o in order]
    )
    best = kept[order[int(np.argmax(s1[order] + s2))]]
    # 4. fresh draws for the reported value
    fingers = placements[best].copy()
    value = reference_robust_success(shape, fingers, sigma, grid.final_samples, seed + 2)
    return GridResult(
        fingers,
        value,
        standard_error(value, grid.final_samples),
        len(cand),
        len(trips),
        len(kept),
        time.perf_counter() - t0,
    )
