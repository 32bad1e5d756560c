"""Numba kernels of the planner's triplet search (private; see :mod:`analytic.planner`).

Every quantity of a triplet that the search needs is a function of its three pairs, so it is
computed once per pair (``n^2 / 2`` of them) with the evaluator's own kernels, and the triplet
loop only combines pair tables:

- ``V[a, b]``: the pair's Exp. (5) term (signed depth of ``p_a - p_b`` in D, plus ``2 r``);
- ``OK[a, b]``: the two C-obstacles overlap (Lemma 1 needs every pair to);
- ``X[a, b]``: a point of their intersection (the same canonical point for ``(b, a)``); Lemma 1
  holds when the loop ``X[a, b] -> X[b, c] -> X[c, a]`` winds around the origin, exactly the
  evaluator's test.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernels import pair_inside, pair_point, same_sign, sd_poly


@njit(cache=True, error_model="numpy")
def pair_tables(P, T):
    """Pair tables ``(V, OK, Xx, Xy)`` for candidate finger positions P (n, 2), object frame,
    on the object's tables ``T`` (:class:`analytic._kernels.KernelTables`)."""
    r, ODV, ODN, ODW = T.r, T.obj_diff_vertices, T.obj_diff_normals, T.obj_diff_offsets
    EV, DV, DI = T.eval_vertices, T.diff_vertices, T.diff_i
    DN, DW, DO = T.diff_normals, T.diff_offsets, T.diff_offset_order
    n = P.shape[0]
    V = np.full((n, n), -np.inf)
    OK = np.zeros((n, n), dtype=np.bool_)
    Xx = np.zeros((n, n))
    Xy = np.zeros((n, n))
    for a in range(n):
        for b in range(a + 1, n):
            dx, dy = P[a, 0] - P[b, 0], P[a, 1] - P[b, 1]
            v = -sd_poly(ODV, ODN, ODW, dx, dy) + 2.0 * r
            V[a, b] = v
            V[b, a] = v
            if pair_inside(DN, DW, DO, dx, dy):
                OK[a, b] = True
                OK[b, a] = True
                ax, ay = pair_point(dx, dy, EV, DV, DI)
                Xx[a, b] = Xx[b, a] = P[a, 0] - ax
                Xy[a, b] = Xy[b, a] = P[a, 1] - ay
    return V, OK, Xx, Xy


@njit(cache=True, error_model="numpy")
def best_exp5(V, OK, Xx, Xy, Tx, Ty):
    """Pass 1: (max Exp. (5) over caging triplets, number of caging triplets, triplets examined).

    A triplet ``a < b < c`` cages when its pairs are OK and the loop ``X[a, b], X[b, c],
    X[c, a]`` winds around the origin (``T = X`` transposed, so that ``X[c, a]`` is read along a
    row). Every triplet is examined, since the closure count needs them all.
    """
    n = V.shape[0]
    best = -np.inf
    count = 0
    for a in range(n):
        for b in range(a + 1, n):
            if not OK[a, b]:
                continue
            x0, y0, vab = Xx[a, b], Xy[a, b], V[a, b]
            for c in range(b + 1, n):
                if not (OK[a, c] and OK[b, c]):
                    continue
                x1, y1, x2, y2 = Xx[b, c], Xy[b, c], Tx[a, c], Ty[a, c]
                if same_sign(x0 * y1 - y0 * x1, x1 * y2 - y1 * x2, x2 * y0 - y2 * x0):
                    count += 1
                    v = min(vab, V[a, c], V[b, c])
                    if v > best:
                        best = v
    return best, count, n * (n - 1) * (n - 2) // 6


@njit(cache=True, error_model="numpy")
def best_in_region(V, OK, Xx, Xy, Tx, Ty, D, thr, max_min, limit):
    """Pass 2: among caging triplets with Exp. (5) >= thr, the best Exp. (8).

    ``D`` (n, n): inter-finger distances. ``max_min``: maximise the smallest distance (formula
    (8)); otherwise minimise the largest (the text's reading). Ties go to the larger Exp. (5).
    Only partners above ``thr`` are visited. Also stores up to ``limit`` of the region's triplets.
    Returns ``((a, b, c), exp5, exp8, region_size, stored (m, 3))``.
    """
    n = V.shape[0]
    out = np.empty((limit, 3), dtype=np.int64)
    ba, bb, bc = -1, -1, -1
    best8 = -np.inf
    best5 = -np.inf
    size = 0
    near = np.empty(n, dtype=np.int64)  # partners of a above thr, ascending
    for a in range(n):
        m = 0
        for c in range(a + 1, n):
            if V[a, c] >= thr and OK[a, c]:
                near[m] = c
                m += 1
        for ib in range(m):
            b = near[ib]
            x0, y0 = Xx[a, b], Xy[a, b]
            for ic in range(ib + 1, m):
                c = near[ic]
                if V[b, c] < thr or not OK[b, c]:
                    continue
                x1, y1, x2, y2 = Xx[b, c], Xy[b, c], Tx[a, c], Ty[a, c]
                if not same_sign(x0 * y1 - y0 * x1, x1 * y2 - y1 * x2, x2 * y0 - y2 * x0):
                    continue
                if size < limit:
                    out[size, 0], out[size, 1], out[size, 2] = a, b, c
                size += 1
                v5 = min(V[a, b], V[a, c], V[b, c])
                if max_min:
                    v8 = min(D[a, b], D[a, c], D[b, c])
                else:
                    v8 = -max(D[a, b], D[a, c], D[b, c])
                if v8 > best8 or (v8 == best8 and v5 > best5):
                    best8 = v8
                    best5 = v5
                    ba, bb, bc = a, b, c
    if not max_min:
        best8 = -best8
    return (ba, bb, bc), best5, best8, size, out[: min(size, limit)]
