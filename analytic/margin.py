"""The paper's actual breaking margin: how far one finger can move before the complete cage breaks.

Section II-B of the paper accumulates the breaking region over orientations (Eqs. 6-7); here
the same quantity is measured directly with the exact complete-cage test: each finger in turn is
moved along ``n_directions`` rays (stopping where a ray enters the object: a finger is not moved
through it), the first distance at which the complete cage breaks is bracketed on a grid of
``n_steps`` and refined by bisection, and the smallest distance over rays and fingers is the
margin. Breaks narrower than a grid step along a ray, or between two rays, can be missed, so the
value is an upper estimate with angular resolution ``2 pi / n_directions``.

Example
-------
>>> import numpy as np
>>> from analytic import ConvexShape
>>> ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
>>> disc = ConvexShape(0.05 * np.c_[np.cos(ang), np.sin(ang)])
>>> a = np.deg2rad([90, 210, 330])
>>> m = complete_breaking_margin(disc, 0.051 * np.c_[np.cos(a), np.sin(a)])
>>> 0.0 < m < 0.05
True
"""

from __future__ import annotations

import numpy as np

from ._raw import Col, Mode, run_kernel
from .checks import as_fingers, check_count
from .shape import ConvexShape, check_shape

__all__ = ["complete_breaking_margin"]


def _complete_and_valid(shape: ConvexShape, fingers_world: np.ndarray) -> tuple[np.ndarray, ...]:
    raw = run_kernel(shape, fingers_world - shape.centroid, Mode.COMPLETE)
    return raw[:, Col.COMPLETE] > 0, raw[:, Col.VALID] > 0, raw[:, Col.MARGIN]


def complete_breaking_margin(
    shape: ConvexShape,
    fingers: np.ndarray,
    *,
    n_directions: int = 72,
    n_steps: int = 40,
    bisections: int = 30,
) -> float:
    """Smallest single-finger displacement (metres) that breaks the complete cage.

    ``fingers``: (3, 2) world frame, metres, a complete cage (otherwise 0.0 is returned).

    Relation to :func:`analytic.robust.robust_success`: this margin is deterministic and
    worst-case over directions, but moves one finger while the others stay put. Robust success
    at ``sigma`` is the probability of surviving simultaneous Gaussian errors of all three
    fingers. A margin ``m`` guarantees survival of any single-finger error shorter than ``m``
    only; in practice robust success is near 1 for ``sigma`` well below ``m / 3`` and falls
    once ``sigma`` reaches ``m``, and a margin set by one narrow direction can cost little
    probability. Use the margin for a guarantee, robust success to rank placements for real
    error.
    """
    shape = check_shape(shape)
    f = as_fingers(fingers, batch=False)
    n_directions = check_count("n_directions", n_directions, 4)
    n_steps = check_count("n_steps", n_steps, 2)
    bisections = check_count("bisections", bisections, 1)
    comp0, _, margin0 = _complete_and_valid(shape, f[None])
    if not comp0[0]:
        return 0.0
    ang = np.linspace(0.0, 2 * np.pi, n_directions, endpoint=False)
    dirs = np.c_[np.cos(ang), np.sin(ang)]  # (R, 2)
    reach = 2.0 * max(float(margin0[0]), 1e-6)
    for _ in range(6):  # widen the search until some ray breaks the cage
        best = _search(shape, f, dirs, reach, n_steps, bisections)
        if np.isfinite(best):
            return best
        reach *= 2.0
    return reach  # nothing broke within reach: a lower bound


def _search(shape, f, dirs, reach, n_steps, bisections) -> float:
    rays = [(i, d) for i in range(3) for d in dirs]
    n = len(rays)
    steps = reach * np.arange(1, n_steps + 1) / n_steps  # (S,)
    cand = np.repeat(f[None, None], n, axis=0).repeat(n_steps, axis=1)  # (n, S, 3, 2)
    for r, (i, d) in enumerate(rays):
        cand[r, :, i, :] += steps[:, None] * d
    comp, valid, _ = _complete_and_valid(shape, cand.reshape(-1, 3, 2))
    comp = comp.reshape(n, n_steps)
    valid = valid.reshape(n, n_steps)
    lo = np.zeros(n)
    hi = np.full(n, np.inf)
    for r in range(n):
        for s in range(n_steps):
            if not valid[r, s]:
                break  # the ray enters the object: this direction cannot break the cage
            if not comp[r, s]:
                hi[r] = steps[s]
                lo[r] = steps[s - 1] if s > 0 else 0.0
                break
    live = np.flatnonzero(np.isfinite(hi))
    if live.size == 0:
        return np.inf
    for _ in range(bisections):
        mid = 0.5 * (lo[live] + hi[live])
        probe = np.repeat(f[None], live.size, axis=0)
        for k, r in enumerate(live):
            i, d = rays[r]
            probe[k, i] += mid[k] * d
        c, v, _ = _complete_and_valid(shape, probe)
        still = c | ~v
        lo[live] = np.where(still, mid, lo[live])
        hi[live] = np.where(still, hi[live], mid)
    return float(np.min(hi[live]))
