"""Numba kernels of the caging evaluator (private; the public API is :mod:`analytic.evaluator`).

All coordinates here are in the object frame: world coordinates minus the object's centroid,
metres. Rotating the object by ``theta`` about its centroid is the same, for the cage, as
rotating the fingers by ``-theta`` about it.

Notation (docs/design.md section 4): ``A`` the object (or its dilation by the finger radius),
``n_k, h_k`` its outward edge normals and offsets (``A = {x : n_k . x <= h_k}``), ``D = A + (-A)``
its difference body, ``f_i`` the fingers.

- Pair ``(i, j)`` overlap (C-obstacles ``f_i - A`` and ``f_j - A`` have a common interior
  point) <=> ``f_i - f_j`` is inside ``D``.
- Triple fit depth ``g`` at orientation ``theta``: the largest ``z`` such that some translate of
  the rotated object holds all three fingers at depth ``z``; ``g > 0`` <=> the three
  C-obstacles have a common interior point. It is a 3-variable LP, solved by the straight
  skeleton of a convex polygon (:func:`_fit_depth`, ``O(m^2)`` in the ``m`` edges) or, on the
  default path, by a dual simplex warm-started from the last optimal triple
  (:func:`_fit_depth_from`: a few ``O(m)`` pivots, certified optimal by LP duality, with the
  skeleton behind it where a pivot fails). By LP duality ``g = min`` over positively
  spanning normal triples ``tau`` of ``G_tau``, and the optimal triple gives an upper bound
  ``G_tau >= g`` that is a piecewise sinusoid of ``theta`` with closed-form roots: this is how
  the closing of the hole is found exactly, without sampling orientations.
- Opening of the hole: the first ``theta`` where a pair stops overlapping; ``R(-theta) d``
  leaves ``D`` through the half-plane of one of its edges, in closed form.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np
from numba import njit


class KernelTables(NamedTuple):
    """The tables of one object that the kernels read, built by :class:`analytic.ConvexShape`
    (its ``_kernel_tables``). Object frame (centroid at the origin), metres; arrays read-only
    and C-contiguous. Numba takes the tuple as one argument and reads the fields by name.

    ``A`` is the object dilated by the finger radius (the polygon the cage tests run on), ``D``
    its difference body ``A + (-A)``; the ``obj_`` tables are the undilated object's, for the
    penetration depth and the exact Exp. (5).
    """

    #: Finger radius (metres).
    r: float
    #: The undilated object: vertices (M, 2), CCW.
    obj_vertices: np.ndarray
    #: Its outward unit edge normals (M, 2) and offsets (M,): ``{x : n_k . x <= h_k}``.
    obj_normals: np.ndarray
    obj_offsets: np.ndarray
    #: Normals (L, 2) and offsets (L,) of its difference body, and its vertices (L, 2).
    obj_diff_normals: np.ndarray
    obj_diff_offsets: np.ndarray
    obj_diff_vertices: np.ndarray
    #: ``A``: vertices (E, 2), CCW; normals (E, 2), offsets (E,), cumulative normal angles (E,).
    eval_vertices: np.ndarray
    eval_normals: np.ndarray
    eval_offsets: np.ndarray
    eval_angles: np.ndarray
    #: ``D``: vertices (F, 2), with ``diff_vertices[l] == eval_vertices[diff_i[l]] -
    #: eval_vertices[diff_j[l]]`` (int64 (F,)), normals (F, 2) and offsets (F,).
    diff_vertices: np.ndarray
    diff_i: np.ndarray
    diff_j: np.ndarray
    diff_normals: np.ndarray
    diff_offsets: np.ndarray
    #: The angles (radians, ``atan2``) of ``A``'s normals (E,) and of ``D``'s (F,), for the
    #: closing and opening searches (:func:`normal_angles`).
    eval_normal_angles: np.ndarray
    diff_normal_angles: np.ndarray
    #: ``D``'s edges by ascending offset (int64 (F,), a stable argsort of ``diff_offsets``), for
    #: :func:`pair_inside` and the opening search.
    diff_offset_order: np.ndarray


class Col(IntEnum):
    """Columns of :func:`evaluate_kernel`'s ``(K, N_COLS)`` result (booleans as 0.0 / 1.0)."""

    VALID = 0
    PENETRATION = 1  #: metres, >= 0
    MARGIN = 2  #: Exp. (5), metres
    TRANSLATIONAL = 3
    COMPLETE = 4
    ROTATION_CCW = 5  #: closing angle, radians (nan when not computed)
    ROTATION_CW = 6
    ESCAPE_CCW = 7  #: opening angle where the hole never closes first, radians (inf: none)
    ESCAPE_CW = 8
    TRIANGLE_DISTANCE = 9  #: centroid to the fingers' triangle, metres (0 inside)


N_COLS = len(Col)
#: The (ccw, cw) column pairs, for ``raw[:, ROTATION_RANGE]`` and ``raw[:, ESCAPE_ANGLE]``.
ROTATION_RANGE = [Col.ROTATION_CCW, Col.ROTATION_CW]
ESCAPE_ANGLE = [Col.ESCAPE_CCW, Col.ESCAPE_CW]


class Mode(IntEnum):
    """What :func:`evaluate_kernel` computes."""

    TRANSLATIONAL = 0  #: validity, Lemma 1 and Exp. (5) only (the triangle distance nan)
    COMPLETE = 1  #: everything
    #: the complete verdict without the closing angles where the hole never opens (what the
    #: robustness estimate needs; much cheaper on smooth shapes)
    VERDICT = 2
    #: VERDICT without the penetration depth, Exp. (5) and the triangle distance (nan), nor
    #: the clockwise closing where the hole escapes counter-clockwise (its columns nan): the
    #: verdicts alone
    VERDICT_ONLY = 3


#: Contact tolerance (metres): a finger within this distance inside the object is a contact.
CONTACT_TOL = 1e-9
#: A hole is closed when the fingers fit into the object this deep (metres).
FIT_TOL = 1e-9
#: Two C-obstacles overlap when ``p_i - p_j`` is this deep inside D (metres): two contacts,
#: each within CONTACT_TOL, on parallel sides must not count as overlapping.
PAIR_TOL = 2.0 * CONTACT_TOL
_FIT_EPS = 1e-13
_TWO_PI = 2.0 * math.pi
_MAX_STEPS = 400
#: The dual simplex of the fit depth: a line closer than this to the candidate circle's
#: centre than its radius (metres) enters; after this many pivots the skeleton takes over.
_PIVOT_TOL = 1e-15
_MAX_PIVOTS = 64


@njit(cache=True, error_model="numpy")
def sd_poly(V, N, H, x, y):
    """Signed distance from (x, y) to the convex polygon (V, N, H): negative inside."""
    m = V.shape[0]
    s = -np.inf
    for k in range(m):
        v = N[k, 0] * x + N[k, 1] * y - H[k]
        if v > s:
            s = v
    if s <= 0.0:
        return s
    best = np.inf
    for k in range(m):
        ax, ay = V[k, 0], V[k, 1]
        k2 = k + 1 if k + 1 < m else 0
        ex, ey = V[k2, 0] - ax, V[k2, 1] - ay
        ll = ex * ex + ey * ey
        t = ((x - ax) * ex + (y - ay) * ey) / ll
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
        dx, dy = x - ax - t * ex, y - ay - t * ey
        d = math.sqrt(dx * dx + dy * dy)
        if d < best:
            best = d
    return best


@njit(cache=True, error_model="numpy")
def max_violation(N, H, x, y):
    """``max_k (n_k . x - h_k)``: negative strictly inside the polygon."""
    s = -np.inf
    for k in range(N.shape[0]):
        v = N[k, 0] * x + N[k, 1] * y - H[k]
        if v > s:
            s = v
    return s


@njit(cache=True, error_model="numpy")
def pair_inside(DN, DW, DO, dx, dy):
    """Whether ``d = (dx, dy)`` lies deeper than :data:`PAIR_TOL` inside ``D``: exactly
    ``max_violation(DN, DW, dx, dy) < -PAIR_TOL``. When ``D``'s nearest edge (the first of
    ``DO``, :attr:`KernelTables.diff_offset_order`) is farther from 0 than ``|d| + PAIR_TOL``
    (with a relative slack of 1e-12, far above the rounding of ``n . d``), no edge can be
    violated by that much and the answer is yes at once: finger pairs are usually closer
    than the object is wide. Otherwise every edge is read, as before. ``DO`` is never empty:
    ``D`` of a :class:`~analytic.ConvexShape` has at least 6 edges.
    """
    bound = (math.sqrt(dx * dx + dy * dy) + PAIR_TOL) * (1.0 + 1e-12)
    if DW[DO[0]] > bound:
        return True
    return max_violation(DN, DW, dx, dy) < -PAIR_TOL


@njit(cache=True, error_model="numpy")
def pair_point(dx, dy, EV, DV, DI):
    """A point ``a`` strictly inside ``A`` with ``a - d`` strictly inside ``A``.

    ``d`` must be strictly inside ``D``. The ray from 0 along ``d`` leaves ``D`` at
    ``z = a' - b'`` (``a', b'`` on the boundary of ``A``, ``a'`` read off ``D``'s vertex
    sources ``DI``; ``b' = a' - z`` needs no lookup); then
    ``a = s a'`` and ``b = s b'`` with ``s = |d| / |z| < 1`` (mixing with the centroid, 0).
    """
    L = DV.shape[0]
    for l in range(L):
        l2 = l + 1 if l + 1 < L else 0
        c0 = DV[l, 0] * dy - DV[l, 1] * dx
        c1 = dx * DV[l2, 1] - dy * DV[l2, 0]
        if c0 >= 0.0 and c1 > 0.0:
            ex, ey = DV[l2, 0] - DV[l, 0], DV[l2, 1] - DV[l, 1]
            den = ex * dy - ey * dx
            if den == 0.0:
                continue
            tau = -c0 / den
            zx, zy = DV[l, 0] + tau * ex, DV[l, 1] + tau * ey
            s = math.sqrt((dx * dx + dy * dy) / (zx * zx + zy * zy))
            ia, ia2 = DI[l], DI[l2]
            ax = (1.0 - tau) * EV[ia, 0] + tau * EV[ia2, 0]
            ay = (1.0 - tau) * EV[ia, 1] + tau * EV[ia2, 1]
            return s * ax, s * ay
    return 0.0, 0.0


@njit(cache=True, error_model="numpy")
def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True, error_model="numpy")
def same_sign(c0, c1, c2):
    """All three strictly positive or all strictly negative (a point inside a triangle)."""
    return (c0 > 0.0 and c1 > 0.0 and c2 > 0.0) or (c0 < 0.0 and c1 < 0.0 and c2 < 0.0)


@njit(cache=True, error_model="numpy")
def _point_triangle_distance(F):
    """Distance from the origin (object centroid) to the triangle of the fingers (0 inside)."""
    c0 = _cross(F[1, 0] - F[0, 0], F[1, 1] - F[0, 1], -F[0, 0], -F[0, 1])
    c1 = _cross(F[2, 0] - F[1, 0], F[2, 1] - F[1, 1], -F[1, 0], -F[1, 1])
    c2 = _cross(F[0, 0] - F[2, 0], F[0, 1] - F[2, 1], -F[2, 0], -F[2, 1])
    if same_sign(c0, c1, c2):
        return 0.0
    best = np.inf
    for i in range(3):
        i2 = (i + 1) % 3
        ax, ay = F[i, 0], F[i, 1]
        ex, ey = F[i2, 0] - ax, F[i2, 1] - ay
        ll = ex * ex + ey * ey
        t = 0.0 if ll == 0.0 else (-ax * ex - ay * ey) / ll
        t = min(1.0, max(0.0, t))
        d = math.hypot(ax + t * ex, ay + t * ey)
        if d < best:
            best = d
    return best


@njit(cache=True, error_model="numpy", inline="always")
def _translational(F, r, OV, ON, OH, ODN, ODW, ODV, EV, DV, DI, DN, DW, DO, values):
    """Validity, penetration depth, Exp. (5) margin and Lemma 1 for fingers F (3, 2).

    Without ``values`` only the verdicts: the penetration and the margin come back nan, and a
    finger whose largest edge violation already reaches ``r - CONTACT_TOL`` (a lower bound of
    its distance to the convex object) is valid without its exact distance.
    """
    if not values:
        for i in range(3):
            s = max_violation(ON, OH, F[i, 0], F[i, 1])
            if s < r - CONTACT_TOL and r - sd_poly(OV, ON, OH, F[i, 0], F[i, 1]) > CONTACT_TOL:
                return False, np.nan, np.nan, False
        pen, margin, valid = np.nan, np.nan, True
    else:
        pen = -np.inf
        for i in range(3):
            p = r - sd_poly(OV, ON, OH, F[i, 0], F[i, 1])
            if p > pen:
                pen = p
        margin = np.inf
        for i in range(3):
            j = (i + 1) % 3
            d = -sd_poly(ODV, ODN, ODW, F[i, 0] - F[j, 0], F[i, 1] - F[j, 1]) + 2.0 * r
            if d < margin:
                margin = d
        valid = pen <= CONTACT_TOL
        if not valid:
            return valid, pen, margin, False
    # every pair of C-obstacles must overlap (open interiors) in the dilated object's D
    for i in range(3):
        j = (i + 1) % 3
        if not pair_inside(DN, DW, DO, F[i, 0] - F[j, 0], F[i, 1] - F[j, 1]):
            return valid, pen, margin, False
    # loop x12 -> x23 -> x31 through the pairwise intersections must wind around t = 0
    xs = np.empty((3, 2))
    for i in range(3):
        j = (i + 1) % 3
        ax, ay = pair_point(F[i, 0] - F[j, 0], F[i, 1] - F[j, 1], EV, DV, DI)
        xs[i, 0] = F[i, 0] - ax
        xs[i, 1] = F[i, 1] - ay
    c0 = _cross(xs[1, 0] - xs[0, 0], xs[1, 1] - xs[0, 1], -xs[0, 0], -xs[0, 1])
    c1 = _cross(xs[2, 0] - xs[1, 0], xs[2, 1] - xs[1, 1], -xs[1, 0], -xs[1, 1])
    c2 = _cross(xs[0, 0] - xs[2, 0], xs[0, 1] - xs[2, 1], -xs[2, 0], -xs[2, 1])
    trans = same_sign(c0, c1, c2)
    return valid, pen, margin, trans


# ----------------------------------------------------------------------------- fit depth (LP)
@njit(cache=True, error_model="numpy")
def _vertex(EN, c, p, k, z):
    """Intersection of the lines ``n_p . s = c_p - z`` and ``n_k . s = c_k - z``."""
    det = EN[p, 0] * EN[k, 1] - EN[p, 1] * EN[k, 0]
    rp = c[p] - z
    rk = c[k] - z
    sx = (rp * EN[k, 1] - rk * EN[p, 1]) / det
    sy = (EN[p, 0] * rk - EN[k, 0] * rp) / det
    return sx, sy


@njit(cache=True, error_model="numpy")
def _edge_line(EN, c, p, k, q):
    """Length of edge k between neighbours p and q as ``a - b z`` of the inset z: (a, b)."""
    tx, ty = -EN[k, 1], EN[k, 0]
    x0, y0 = _vertex(EN, c, p, k, 0.0)
    x1, y1 = _vertex(EN, c, k, q, 0.0)
    u0, w0 = _vertex(EN, c, p, k, 1.0)
    u1, w1 = _vertex(EN, c, k, q, 1.0)
    a = tx * (x1 - x0) + ty * (y1 - y0)
    b = a - (tx * (u1 - u0) + ty * (w1 - w0))
    return a, b


@njit(cache=True, error_model="numpy")
def _fit_depth(EN, EA, c, nxt, prv, ea, eb):
    """``max_s min_k (c_k - n_k . s)`` for the sorted unit normals EN (cumulative angles EA).

    Shrinks the polygon ``{n_k . s <= c_k - z}`` from ``z = -inf`` (all edges present) and
    removes edges as they vanish, until removing one would leave a gap of at least pi between
    normals: the polygon is then a point. Returns ``(z, p, k, q)`` with the three active edges
    (``n_p, n_k, n_q`` positively span the plane). Work arrays: nxt, prv (int), ea, eb (float).
    """
    m = EN.shape[0]
    for k in range(m):
        nxt[k] = k + 1 if k + 1 < m else 0
        prv[k] = k - 1 if k > 0 else m - 1
    for k in range(m):
        ea[k], eb[k] = _edge_line(EN, c, prv[k], k, nxt[k])
    alive = m
    head = 0
    while True:
        best = np.inf
        kb = head
        k = head
        for _ in range(alive):
            zk = ea[k] / eb[k]
            if zk < best:
                best = zk
                kb = k
            k = nxt[k]
        p = prv[kb]
        q = nxt[kb]
        turn = EA[q] - EA[p]
        if turn <= 0.0:
            turn += _TWO_PI
        if alive <= 3 or turn >= math.pi - 1e-12:
            return best, p, kb, q
        nxt[p] = q
        prv[q] = p
        if head == kb:
            head = q
        alive -= 1
        ea[p], eb[p] = _edge_line(EN, c, prv[p], p, q)
        ea[q], eb[q] = _edge_line(EN, c, p, q, nxt[q])


@njit(cache=True, error_model="numpy")
def _triple_weights(EN, B, lam):
    """The weights ``lam[:3]`` of the sorted triple ``B`` (``sum lam_b n_b = 0``, ``sum lam =
    1``), and in ``lam[3:6]`` the cross products they are made of (``n_k x n_q``, ``n_q x n_p``,
    ``n_p x n_k``). Returns their sum (the determinant of the triple's ``(n_b, 1)``), 0.0 when
    ``B`` does not strictly positively span the plane. ``lam``: a (6,) work array."""
    p, k, q = B[0], B[1], B[2]
    lam[3] = _cross(EN[k, 0], EN[k, 1], EN[q, 0], EN[q, 1])
    lam[4] = _cross(EN[q, 0], EN[q, 1], EN[p, 0], EN[p, 1])
    lam[5] = _cross(EN[p, 0], EN[p, 1], EN[k, 0], EN[k, 1])
    if not (lam[3] > 0.0 and lam[4] > 0.0 and lam[5] > 0.0):
        return 0.0
    tot = lam[3] + lam[4] + lam[5]
    for a in range(3):
        lam[a] = lam[3 + a] / tot
    return tot


@njit(cache=True, error_model="numpy")
def _fit_depth_from(EN, c, B, lam):
    """The fit depth of :func:`_fit_depth` by the dual simplex, from the triple ``B`` (int
    (3,), sorted, strictly positively spanning; updated in place to the optimal triple).

    The triple's weights ``lam`` are a feasible point of the dual (``min sum lam_k c_k`` over
    ``sum lam_k n_k = 0``, ``sum lam = 1``, ``lam >= 0``) and its three lines, each at
    distance ``z = sum lam_b c_b`` from a point ``s``, a candidate of the primal. When every
    line keeps ``c_j - n_j . s >= z`` (to ``_PIVOT_TOL``) the two are optimal (LP duality);
    otherwise the most violated line enters and the ratio test picks the one that leaves.
    Returns ``(z, True)``; ``(nan, False)`` when a pivot would leave a triple that does not
    strictly positively span, or after ``_MAX_PIVOTS`` pivots (degenerate data: the caller
    falls back to the skeleton). ``lam`` (float (6,)) is a work array
    (:func:`_triple_weights`).
    """
    m = EN.shape[0]
    for _ in range(_MAX_PIVOTS):
        det = _triple_weights(EN, B, lam)
        if det == 0.0:
            return np.nan, False
        z = lam[0] * c[B[0]] + lam[1] * c[B[1]] + lam[2] * c[B[2]]
        # the point s at distance z from the two lines of the triple that meet most squarely
        # (n_{B[a]} x n_{B[a+1]} is lam[5], lam[3], lam[4] for a = 0, 1, 2)
        best_det, a0, a1 = -1.0, 0, 1
        for a in range(3):
            d = lam[3 + (a + 2) % 3]
            if d > best_det:
                best_det, a0, a1 = d, a, (a + 1) % 3
        sx, sy = _vertex(EN, c, B[a0], B[a1], z)
        worst = -_PIVOT_TOL
        j = -1
        for kk in range(m):
            slack = c[kk] - z - (EN[kk, 0] * sx + EN[kk, 1] * sy)
            if slack < worst:
                worst = slack
                j = kk
        if j < 0:
            return z, True
        # mu: (n_j, 1) in the basis (n_b, 1) of the triple, by Cramer's rule (det: its
        # determinant, the sum of the triple's cross products)
        p, k, q = B[0], B[1], B[2]
        jx, jy = EN[j, 0], EN[j, 1]
        mu0 = (
            lam[3] + _cross(EN[q, 0], EN[q, 1], jx, jy) + _cross(jx, jy, EN[k, 0], EN[k, 1])
        ) / det
        mu1 = (
            _cross(jx, jy, EN[q, 0], EN[q, 1]) + lam[4] + _cross(EN[p, 0], EN[p, 1], jx, jy)
        ) / det
        mu2 = 1.0 - mu0 - mu1
        leave, ratio = -1, np.inf
        for a, mu in ((0, mu0), (1, mu1), (2, mu2)):
            if mu > 0.0 and lam[a] / mu < ratio:
                ratio = lam[a] / mu
                leave = a
        if leave < 0:
            return np.nan, False
        B[leave] = j
        # keep the triple sorted (its cyclic order is the normals' angular order)
        if B[0] > B[1]:
            B[0], B[1] = B[1], B[0]
        if B[1] > B[2]:
            B[1], B[2] = B[2], B[1]
        if B[0] > B[1]:
            B[0], B[1] = B[1], B[0]
    return np.nan, False


@njit(cache=True, error_model="numpy")
def _fit_offsets(F, EN, EH, phi, c):
    """Offsets ``c_k = h_k - max_i n_k . R(-phi) f_i`` (object rotated by phi); returns
    ``(cos phi, sin phi)``, which the step's :func:`_first_fit_of_triple` reads again."""
    cs, sn = math.cos(phi), math.sin(phi)
    for k in range(EN.shape[0]):
        ux = cs * EN[k, 0] - sn * EN[k, 1]  # R(phi) n_k
        uy = sn * EN[k, 0] + cs * EN[k, 1]
        best = -np.inf
        for i in range(3):
            v = ux * F[i, 0] + uy * F[i, 1]
            if v > best:
                best = v
        c[k] = EH[k] - best
    return cs, sn


@njit(cache=True, error_model="numpy")
def _first_fit_of_triple(
    F, EN, EH, NA, BETA, p, k, q, sigma, t_start, t_end, tol, bps, cos_start, sin_start
):
    """First theta in [t_start, t_end] with ``G_tau(sigma theta) >= tol`` (inf if none).

    ``G_tau = sum_j lam_j (h_j - max_i u(alpha_j + phi) . f_i)`` over the triple
    ``tau = (p, k, q)`` with ``sum_j lam_j n_j = 0``, ``sum lam = 1``: a piecewise sinusoid,
    whose pieces end where a normal crosses the normal of a side of the finger triangle.
    ``NA (m,)``: the angles ``alpha_j`` of the normals ``EN``; ``BETA (3,)``: the angles of
    the finger triangle's side normals (:func:`_side_normal_angles` of ``F``); ``bps``
    (float (20,)): a work array for the breakpoints (no allocation per call);
    ``cos_start``, ``sin_start``: ``cos`` and ``sin`` of ``sigma t_start`` (the first
    piece's start; the caller has them from :func:`_fit_offsets`).
    """
    idx = (p, k, q)
    c0 = _cross(EN[k, 0], EN[k, 1], EN[q, 0], EN[q, 1])
    c1 = _cross(EN[q, 0], EN[q, 1], EN[p, 0], EN[p, 1])
    c2 = _cross(EN[p, 0], EN[p, 1], EN[k, 0], EN[k, 1])
    tot = c0 + c1 + c2
    if not tot > 0.0:  # degenerate triple (not positively spanning): report no fit, i.e.
        return np.inf  # the conservative verdict that the hole does not close here
    lam = (c0 / tot, c1 / tot, c2 / tot)
    hsum = lam[0] * EH[p] + lam[1] * EH[k] + lam[2] * EH[q]
    # breakpoints: alpha_j + phi = angle(f_i - f_i') +- pi/2
    nb = 0
    bps[nb] = t_start
    nb += 1
    for a in range(3):
        alpha = NA[idx[a]]
        for i in range(3):
            phi0 = BETA[i] - alpha  # phi where the normal is perpendicular to side i, mod pi
            # theta = sigma * phi; first values above t_start
            th = sigma * phi0
            th = t_start + ((th - t_start) % math.pi)
            while th < t_end:
                if nb < 20:
                    bps[nb] = th
                    nb += 1
                th += math.pi
    for b in range(1, nb):  # insertion sort: the same order as a sort of these few
        x = bps[b]
        e = b
        while e > 0 and bps[e - 1] > x:
            bps[e] = bps[e - 1]
            e -= 1
        bps[e] = x
    for b in range(nb):
        t0 = bps[b]
        if t0 >= t_end:
            break
        t1 = bps[b + 1] if b + 1 < nb else t_end
        if t1 > t_end:
            t1 = t_end
        tm = 0.5 * (t0 + t1)
        # coefficients on this piece: G = hsum - P cos(sigma t) - Q sin(sigma t)
        P = 0.0
        Q = 0.0
        phim = sigma * tm
        cm, sm = math.cos(phim), math.sin(phim)
        for a in range(3):
            j = idx[a]
            ux = cm * EN[j, 0] - sm * EN[j, 1]
            uy = sm * EN[j, 0] + cm * EN[j, 1]
            bi = 0
            bv = -np.inf
            for i in range(3):
                v = ux * F[i, 0] + uy * F[i, 1]
                if v > bv:
                    bv = v
                    bi = i
            fx, fy = F[bi, 0], F[bi, 1]
            P += lam[a] * (EN[j, 0] * fx + EN[j, 1] * fy)
            Q += lam[a] * (-EN[j, 1] * fx + EN[j, 0] * fy)
        if b == 0:  # t0 is t_start (no breakpoint lies below it)
            cos0, sin0 = cos_start, sin_start
        else:
            cos0, sin0 = math.cos(sigma * t0), math.sin(sigma * t0)
        g0 = hsum - P * cos0 - Q * sin0
        if g0 >= tol:
            return t0
        R = math.hypot(P, Q)
        if R == 0.0:
            continue
        kappa = (hsum - tol) / R
        if kappa < -1.0:
            continue
        if kappa >= 1.0:
            return t0
        ac = math.acos(kappa)
        psi = math.atan2(Q, P)
        x0 = sigma * t0 - psi
        if sigma > 0:
            dx = (ac - x0) % _TWO_PI
        else:
            dx = (x0 + ac) % _TWO_PI
        if dx > _TWO_PI - 1e-12:  # rounding put t0 just past the entry: it is the entry
            dx = 0.0
        te = t0 + dx
        if te <= t1:
            return te
    return np.inf


@njit(cache=True, error_model="numpy")
def _side_normal_angles(F, BETA):
    """Write into ``BETA (3,)`` the angle of a normal of each side ``(f_i, f_i+1)`` of the
    finger triangle ``F (3, 2)``: the side's direction plus pi/2 (radians)."""
    for i in range(3):
        i2 = (i + 1) % 3
        BETA[i] = math.atan2(F[i2, 1] - F[i, 1], F[i2, 0] - F[i, 0]) + 0.5 * math.pi


@njit(cache=True, error_model="numpy")
def _first_closing(
    F, EN, EH, EA, NA, BETA, sigma, t_end, c, nxt, prv, ea, eb, B0, B, lam, BPS, warm
):
    """First rotation (radians, >= 0, in direction sigma) at which the hole closes; inf if none
    before ``t_end``. Steps from one optimal normal triple's exact root to the next.

    With ``warm``, each step's fit depth is found by the dual simplex
    (:func:`_fit_depth_from`) from the previous step's optimal triple, and the first step's
    from ``B0`` (int (3,), the last call's first optimal triple, ``B0[0] < 0`` for none; the
    first step's triple is written back to it): a few ``O(m)`` pivots instead of the
    skeleton's ``O(m^2)``, which takes over where the pivots fail. ``B`` (int (3,)) and
    ``lam`` (float (6,)) are work arrays; ``NA`` and ``BETA`` as in
    :func:`_first_fit_of_triple`.
    """
    theta = 0.0
    have = warm and B0[0] >= 0
    if have:
        B[0], B[1], B[2] = B0[0], B0[1], B0[2]
    for step in range(_MAX_STEPS):
        cs, sn = _fit_offsets(F, EN, EH, sigma * theta, c)
        ok = False
        if have:
            g, ok = _fit_depth_from(EN, c, B, lam)
        if ok:
            p, k, q = B[0], B[1], B[2]
        else:
            g, p, k, q = _fit_depth(EN, EA, c, nxt, prv, ea, eb)
            if warm:  # the skeleton's triple, in cyclic order from its smallest index
                B[0], B[1], B[2] = (
                    min(p, k, q),
                    p + k + q - min(p, k, q) - max(p, k, q),
                    max(p, k, q),
                )
                have = True
        if warm and step == 0:
            B0[0], B0[1], B0[2] = B[0], B[1], B[2]
        if g >= FIT_TOL - _FIT_EPS:
            return theta
        nt = _first_fit_of_triple(
            F, EN, EH, NA, BETA, p, k, q, sigma, theta, t_end, FIT_TOL, BPS, cs, sn
        )
        if nt >= t_end:
            return np.inf
        theta = nt
    return np.inf


@njit(cache=True, error_model="numpy")
def _first_openings(F, DN, DW, DA, DO):
    """First rotations (radians, > 0) at which a pair stops overlapping, counter-clockwise and
    clockwise: ``(op, om)``. ``DA (L,)``: the angles of D's normals ``DN``; ``DO (L,)``: its
    edges by ascending offset (:attr:`KernelTables.diff_offset_order`). A pair can leave ``D``
    only through an edge closer to 0 than the pair's distance, so each pair's scan stops at
    the first edge that is not (the minima do not depend on the order: the same angles)."""
    op = np.inf
    om = np.inf
    for i in range(3):
        j = (i + 1) % 3
        dx, dy = F[i, 0] - F[j, 0], F[i, 1] - F[j, 1]
        dn = math.hypot(dx, dy)
        if DW[DO[0]] - PAIR_TOL >= dn:  # closer than D's nearest edge: it never leaves D
            continue
        delta = math.atan2(dy, dx)
        for o in range(DO.shape[0]):
            l = DO[o]
            w = DW[l] - PAIR_TOL
            if w >= dn:
                break
            ac = math.acos(w / dn)
            mu = DA[l]
            th = (-ac - (mu - delta)) % _TWO_PI
            if th < op:
                op = th
            th = ((mu - delta) - ac) % _TWO_PI
            if th < om:
                om = th
    return op, om


@njit(cache=True, error_model="numpy")
def normal_angles(N):
    """``(L,)`` angles (radians, ``math.atan2``) of the normals ``N (L, 2)``: the tables'
    ``eval_normal_angles`` and ``diff_normal_angles``."""
    out = np.empty(N.shape[0])
    for l in range(N.shape[0]):
        out[l] = math.atan2(N[l, 1], N[l, 0])
    return out


@njit(cache=True, error_model="numpy")
def _work_arrays(T):
    """The scratch arrays of one kernel call on the tables ``T``: the fit depth's offsets,
    links and edge lines (m,), the warm start's triples, a row's finger-side normal angles
    (3,) and a triple's breakpoints (20,)."""
    m = T.eval_normals.shape[0]
    B0 = np.full(3, -1, dtype=np.int64)  # the last first-step triple (warm start)
    return (
        np.empty(m),
        np.empty(m, dtype=np.int64),
        np.empty(m, dtype=np.int64),
        np.empty(m),
        np.empty(m),
        B0,
        np.empty(3, dtype=np.int64),
        np.empty(6),
        np.empty(3),
        np.empty(20),
    )


@njit(cache=True, error_model="numpy", inline="always")
def _translational_columns(F, mode, T, out, t):
    """Validity, penetration, Exp. (5) and Lemma 1 of fingers F (3, 2), object frame, into row
    ``t`` of ``out (K, N_COLS)`` (the other columns their defaults: not complete, angles nan,
    the triangle distance nan in the lean modes); returns whether the placement is a
    translational cage. The whole of :data:`Mode.TRANSLATIONAL`, and the first part of
    :func:`_evaluate_row`."""
    valid, pen, margin, trans = _translational(
        F,
        T.r,
        T.obj_vertices,
        T.obj_normals,
        T.obj_offsets,
        T.obj_diff_normals,
        T.obj_diff_offsets,
        T.obj_diff_vertices,
        T.eval_vertices,
        T.diff_vertices,
        T.diff_i,
        T.diff_normals,
        T.diff_offsets,
        T.diff_offset_order,
        mode != Mode.VERDICT_ONLY,
    )
    out[t, Col.VALID] = 1.0 if valid else 0.0
    out[t, Col.PENETRATION] = max(pen, 0.0) if mode != Mode.VERDICT_ONLY else np.nan
    out[t, Col.MARGIN] = margin
    out[t, Col.TRANSLATIONAL] = 1.0 if trans else 0.0
    out[t, Col.COMPLETE] = 0.0
    out[t, Col.ROTATION_CCW] = np.nan
    out[t, Col.ROTATION_CW] = np.nan
    out[t, Col.ESCAPE_CCW] = np.nan
    out[t, Col.ESCAPE_CW] = np.nan
    lean = mode == Mode.VERDICT_ONLY or mode == Mode.TRANSLATIONAL  # no triangle distance
    out[t, Col.TRIANGLE_DISTANCE] = np.nan if lean else _point_triangle_distance(F)
    return trans


@njit(cache=True, error_model="numpy", inline="always")
def _evaluate_row(F, mode, T, W, out, t, warm):
    """Evaluate fingers F (3, 2), object frame, into row ``t`` of ``out (K, N_COLS)``; ``W``:
    the :func:`_work_arrays` of ``T``. Inlined into its kernels with the translational part
    (a call per placement cost the fast translational mode a quarter of its rate); the
    closing search, which only cages whose hole opens need and which takes microseconds, is
    a call (:func:`_closing_columns`) after the opening search, so that the loop stays small.
    ``mode`` is never :data:`Mode.TRANSLATIONAL`, whose loop in :func:`evaluate_kernel` calls
    :func:`_translational_columns` alone."""
    if not _translational_columns(F, mode, T, out, t):
        return
    op, om = _first_openings(
        F, T.diff_normals, T.diff_offsets, T.diff_normal_angles, T.diff_offset_order
    )
    if op == np.inf and mode >= Mode.VERDICT:
        # verdict only: no pair ever separates, so the hole never opens (caged); the
        # closing angles (rotation_range) are not computed and stay nan.
        out[t, Col.COMPLETE] = 1.0
        out[t, Col.ESCAPE_CCW] = np.inf
        out[t, Col.ESCAPE_CW] = np.inf
        return
    _closing_columns(F, mode, T, W, out, t, warm, op, om)


@njit(cache=True, error_model="numpy")
def _closing_columns(F, mode, T, W, out, t, warm, op, om):
    """The closing angles and the complete verdict of the translational cage F (3, 2), object
    frame, whose hole opens at ``op`` / ``om`` (radians; inf: never, in the complete mode),
    into row ``t`` of ``out (K, N_COLS)`` (:func:`_evaluate_row`)."""
    c, nxt, prv, ea, eb, B0, B, lam, BETA, BPS = W
    EN, EH, EA = T.eval_normals, T.eval_offsets, T.eval_angles
    NA = T.eval_normal_angles
    verdict_only = mode == Mode.VERDICT_ONLY
    _side_normal_angles(F, BETA)
    ccw, cw = (_TWO_PI, _TWO_PI) if op == np.inf else (op, om)
    cp = _first_closing(
        F, EN, EH, EA, NA, BETA, 1.0, ccw, c, nxt, prv, ea, eb, B0, B, lam, BPS, warm
    )
    if verdict_only and cp == np.inf and op < np.inf:  # escapes counter-clockwise: no cage
        out[t, Col.ROTATION_CCW] = cp
        out[t, Col.ESCAPE_CCW] = op
        return
    cm = _first_closing(
        F, EN, EH, EA, NA, BETA, -1.0, cw, c, nxt, prv, ea, eb, B0, B, lam, BPS, warm
    )
    complete = op == np.inf or (cp < np.inf and cm < np.inf)
    out[t, Col.COMPLETE] = 1.0 if complete else 0.0
    out[t, Col.ROTATION_CCW] = cp
    out[t, Col.ROTATION_CW] = cm
    out[t, Col.ESCAPE_CCW] = op if cp == np.inf else np.inf
    out[t, Col.ESCAPE_CW] = om if cm == np.inf else np.inf


@njit(cache=True, error_model="numpy")
def evaluate_kernel(FF, mode, T, warm=True):
    """Evaluate K placements FF (K, 3, 2), object frame, on the tables ``T``
    (:class:`KernelTables`). ``mode``: a :class:`Mode` (as an int). Returns a ``(K, N_COLS)``
    float array, columns :class:`Col`. ``warm=False`` finds every fit depth by the skeleton
    alone (the slow path the tests hold the warm-started dual simplex to).
    """
    K = FF.shape[0]
    out = np.empty((K, N_COLS))
    if mode == Mode.TRANSLATIONAL:  # a loop of its own: the rotation analysis is not compiled
        for t in range(K):  # into it (it ran a quarter slower inside the general loop)
            _translational_columns(FF[t], mode, T, out, t)
        return out
    W = _work_arrays(T)
    for t in range(K):
        _evaluate_row(FF[t], mode, T, W, out, t, warm)
    return out


@njit(cache=True, error_model="numpy", inline="always")
def _count_draws(FW, k, EPS, DORD, FT, centroid, stop, T, W, row, F):
    """How many of the draws ``EPS (S, 3, 2)`` leave the placement ``FW[k] (3, 2)`` (world
    frame, metres) a valid complete cage, and how many draws it took: ``(complete, used)``.
    The draws are taken in the order ``DORD (S,)``, stopping once the failures exceed
    ``stop``; each failure of draw ``s`` adds one to ``FT[s]``. ``row (1, N_COLS)`` and
    ``F (3, 2)`` are work arrays, ``W`` the :func:`_work_arrays` of ``T``."""
    complete = 0
    used = 0
    fails = 0
    for o in range(DORD.shape[0]):
        s = DORD[o]
        for i in range(3):
            for d in range(2):
                F[i, d] = (FW[k, i, d] + EPS[s, i, d]) - centroid[d]
        _evaluate_row(F, Mode.VERDICT_ONLY, T, W, row, 0, True)
        used += 1
        if row[0, Col.COMPLETE] > 0:
            complete += 1
        else:
            FT[s] += 1
            fails += 1
            if fails > stop:
                break
    return complete, used


@njit(cache=True, error_model="numpy")
def complete_counts_kernel(FW, EPS, centroid, stop_fails, T):
    """For each placement ``FW[k] (3, 2)`` (world frame, metres), how many of the draws
    ``EPS (S, 3, 2)`` leave it a valid complete cage (``Mode.VERDICT_ONLY`` on
    ``FW[k] + EPS[s] - centroid``, draws in order), and how many draws it took: a placement
    stops once its failures exceed ``stop_fails[k]`` (``S`` or more: never). Returns
    ``(complete (K,), used (K,))``, int64; a placement that stopped has ``complete < used``
    and ``used - complete = stop_fails[k] + 1`` failures.
    """
    K = FW.shape[0]
    W = _work_arrays(T)
    row = np.empty((1, N_COLS))
    F = np.empty((3, 2))
    DORD = np.arange(EPS.shape[0])
    FT = np.zeros(EPS.shape[0], dtype=np.int64)
    complete = np.zeros(K, dtype=np.int64)
    used = np.zeros(K, dtype=np.int64)
    for k in range(K):
        complete[k], used[k] = _count_draws(
            FW, k, EPS, DORD, FT, centroid, stop_fails[k], T, W, row, F
        )
    return complete, used


@njit(cache=True, error_model="numpy")
def _ranks_before(count, margin, idx, count2, margin2, idx2):
    """Whether the entry ``(count, margin, idx)`` ranks before ``(count2, margin2, idx2)``:
    more complete draws, or as many and the larger margin (a nan margin ranks last, as in a
    sort by ``(-count, -margin)``), or a full tie and the smaller index."""
    if count != count2:
        return count > count2
    n1, n2 = math.isnan(margin), math.isnan(margin2)
    if n1 != n2:
        return n2
    if not n1 and margin != margin2:
        return margin > margin2
    return idx < idx2


@njit(cache=True, error_model="numpy")
def race_counts_kernel(FW, EPS, DORD, FT, centroid, KM, ORD, TC, TM, TI, n_top, T):
    """The children ``FW (K, 3, 2)`` (world frame, metres; margins ``KM (K,)``, index ``n_top
    + k`` for full ties) raced, in the order ``ORD (K,)``, for a place in the best ``keep``
    entries ``(TC (keep,) complete counts, TM (keep,) margins, TI (keep,) indices)``, best
    first by :func:`_ranks_before`, of which the first ``n_top`` are filled (indices below
    ``n_top``). A child whose complete count on the draws ``EPS (S, 3, 2)`` cannot rank
    before the ``keep``-th entry stops at the failure that shows it, or is not evaluated at
    all; one that finishes takes its place in the entries. Each child takes the draws in the
    order ``DORD (S,)``, and its failures are tallied per draw in ``FT (S,)``. The final
    best ``keep`` and their counts depend on neither order; which others are entered on the
    way, and how many draws each takes, do (``ORD`` changes how soon the entries fill with
    strong ones, ``DORD`` how soon a loser meets its failures). Returns
    ``(complete (K,), used (K,), entered (K,) bool)``; ``complete`` is exact where
    ``entered``. ``TC``, ``TM``, ``TI`` and ``FT`` are updated in place.
    """
    K, S = FW.shape[0], EPS.shape[0]
    keep = TC.shape[0]
    base = n_top
    W = _work_arrays(T)
    row = np.empty((1, N_COLS))
    F = np.empty((3, 2))
    complete = np.zeros(K, dtype=np.int64)
    used = np.zeros(K, dtype=np.int64)
    entered = np.zeros(K, dtype=np.bool_)
    for o in range(K):
        k = ORD[o]
        idx = base + k
        need = 0  # the fewest complete draws that rank before the keep-th entry
        if n_top >= keep:
            need = TC[keep - 1]
            if not _ranks_before(need, KM[k], idx, need, TM[keep - 1], TI[keep - 1]):
                need += 1
        if need > S:
            continue
        complete[k], used[k] = _count_draws(FW, k, EPS, DORD, FT, centroid, S - need, T, W, row, F)
        if used[k] - complete[k] > S - need:  # stopped
            continue
        entered[k] = True
        last = min(n_top, keep - 1)
        p = last  # the child's place: after every entry it does not rank before
        while p > 0 and _ranks_before(complete[k], KM[k], idx, TC[p - 1], TM[p - 1], TI[p - 1]):
            p -= 1
        for q in range(last, p, -1):
            TC[q], TM[q], TI[q] = TC[q - 1], TM[q - 1], TI[q - 1]
        TC[p], TM[p], TI[p] = complete[k], KM[k], idx
        n_top = min(n_top + 1, keep)
    return complete, used, entered
