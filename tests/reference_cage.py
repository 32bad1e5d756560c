"""Slow, direct reference for the three-finger caging evaluator (tests only).

Written separately from ``analytic`` (it never imports it) so that the fast evaluator can be
checked against it.  Pure numpy + shapely; speed is not a goal, readability is.

Semantics (``docs/design.md`` sections 3-4)
-------------------------------------------
* ``A``: a convex polygon, ``(N, 2)`` metres, world frame (its convex hull is taken).
  ``fingers``: ``(3, 2)`` points, metres, same frame.  Disc fingers of radius ``r`` (metres)
  are modelled by dilating the object by ``r`` and using point fingers.
* The object is closed: a finger within ``CONTACT_TOL_M`` of the boundary is a contact (allowed);
  deeper is a penetration (placement invalid, nothing is caged).
* Configuration ``(t, theta)``: the object occupies ``R(theta) (A - c) + c + t``.  At a fixed
  orientation finger ``i`` is in the interior of the moved object exactly when ``t`` lies in the
  interior of the C-obstacle ``C_i(theta) = p_i - (R(theta)(A - c) + c)``.  Obstacles are open
  sets: the free slice is ``R^2`` minus the union of the *interiors* of the three ``C_i``.

How the reference computes things
---------------------------------
* Open obstacles: every C-obstacle is built from the object eroded by ``OPEN_EPS_M`` (1e-9 m).
  The free set of the eroded problem decreases to the true free set as the erosion goes to 0, so
  this is the limit semantics of "obstacles are open": exact contacts, a finger pair squeezing a
  parallel strip, pinch points, and the single free point of an immobilising grasp all become
  thin (1e-9 m) but two-dimensional free regions that shapely can see.
* Free slice: a big box minus the shapely union of the three (eroded) C-obstacles; its parts
  that do not touch the box are the bounded components ("holes").
* Translational cage: the part containing ``t = 0`` is bounded.
* Complete cage: the hole containing ``t = 0`` is followed in orientation, both ways, by
  :func:`ref_complete`.  Steps are *certified* where possible: if the hole at ``theta`` has a
  point ``t*`` at distance ``s`` from every obstacle, the obstacles move at most ``rho`` per radian
  (``rho`` = largest distance of an object point from the rotation centre), so ``t*`` stays free
  for ``|dtheta| < s / rho``; and if every finger pair overlaps with slack ``g`` (distance of
  ``R(-theta)(p_i - p_j)`` inside the difference body), it keeps overlapping for
  ``|dtheta| < g / |p_i - p_j|``, so the ring of obstacles round ``t*`` cannot break.  Where the
  certified step is below ``step_deg`` (near an event) a plain step of ``step_deg`` is taken.  When
  the hole disappears between two orientations the interval is bisected; the event is an
  *escape* if a hole point with clearance provably stays free until an orientation where there
  is no hole (it is then in the unbounded component), else a *closure*.  Consistency checks
  (the certified point must still be in the hole, a closure must leave all pairs overlapping, an
  escape must leave some pair apart) return "ambiguous" (``None``) instead of guessing.  The whole
  follow is run at two step sizes; disagreement is also reported as ``None``.
  :func:`ref_complete_sampled` is the plain fixed-step version (no certification), used as a
  second opinion in the self-check tests.
* Exp. (5): ``D`` = convex hull of all vertex differences (``A + (-A)``); the margin is the
  smallest signed distance (positive inside) from ``p_i - p_j`` to the boundary of ``D``, over
  the three pairs.  With disc fingers, ``D`` of the dilated object is ``D`` dilated by ``2 r``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.spatial import ConvexHull
from shapely.geometry import MultiPoint, Point, Polygon
from shapely.geometry.polygon import orient

CONTACT_TOL_M = 1e-9  # (metres) a finger this close to the boundary is a contact
OPEN_EPS_M = 1e-9  # (metres) erosion that turns the closed obstacles into (almost) open ones
DISC_QUAD_SEGS = 128  # segments per quarter circle when dilating by a disc finger radius
MARGIN_QUAD_SEGS = 1024  # same, for the dilated difference body in ref_margin
_TWO_PI = 2.0 * math.pi
_PAIRS = ((0, 1), (1, 2), (2, 0))

# Outcomes of following the hole in one direction.
ESCAPED = "escaped"
CLOSED = "closed"
TURN = "full turn"
ANOMALY = "anomaly"


# --------------------------------------------------------------------------- geometry helpers


def object_polygon(A, r: float = 0.0) -> Polygon:
    """The closed object as a CCW shapely polygon (convex hull of ``A``), dilated by ``r`` m."""
    pts = np.asarray(A, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise ValueError(f"A must be an (N>=3, 2) array, got shape {pts.shape}")
    hull = MultiPoint(pts).convex_hull
    if not isinstance(hull, Polygon) or hull.area <= 0.0:
        raise ValueError("A has no area")
    hull = orient(hull, 1.0)
    if r > 0.0:
        hull = orient(hull.buffer(r, quad_segs=DISC_QUAD_SEGS), 1.0)
    return hull


def _ring(poly: Polygon) -> np.ndarray:
    """CCW vertices of a polygon, not closed."""
    return np.asarray(orient(poly, 1.0).exterior.coords, dtype=float)[:-1]


def _clip_halfplane(poly: np.ndarray, n: np.ndarray, h: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon with ``n . x <= h``."""
    out = []
    m = len(poly)
    for k in range(m):
        a, b = poly[k], poly[(k + 1) % m]
        fa, fb = n @ a - h, n @ b - h
        if fa <= 0.0:
            out.append(a)
        if (fa < 0.0 < fb) or (fb < 0.0 < fa):
            out.append(a + (b - a) * (fa / (fa - fb)))
    return np.asarray(out, dtype=float).reshape(-1, 2)


def eroded_vertices(poly: Polygon, eps: float) -> np.ndarray:
    """Vertices of a convex polygon eroded by ``eps`` (every edge moved inward by ``eps``)."""
    V = _ring(poly)
    out = V.copy()
    for k in range(len(V)):
        e = V[(k + 1) % len(V)] - V[k]
        n = np.array([e[1], -e[0]]) / np.hypot(*e)  # outward normal of a CCW edge
        out = _clip_halfplane(out, n, n @ V[k] - eps)
    return out


def _open_model(A, r: float) -> np.ndarray:
    """Vertices of the object used for the open C-obstacles: dilated by r, eroded by eps."""
    if r > 0.0:
        P = orient(object_polygon(A).buffer(r - OPEN_EPS_M, quad_segs=DISC_QUAD_SEGS), 1.0)
        return _ring(P)
    return eroded_vertices(object_polygon(A), OPEN_EPS_M)


def difference_body(V: np.ndarray) -> Polygon:
    """``D = A + (-A)``: convex hull of all vertex differences of a convex polygon."""
    diffs = (V[:, None, :] - V[None, :, :]).reshape(-1, 2)
    return orient(Polygon(diffs[ConvexHull(diffs).vertices]), 1.0)  # qhull: fast for big V


def _halfplanes(poly: Polygon) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals ``n`` and offsets ``h`` with ``poly = {x : n . x <= h}``."""
    V = _ring(poly)
    E = np.roll(V, -1, axis=0) - V
    N = np.stack([E[:, 1], -E[:, 0]], axis=1) / np.hypot(E[:, 0], E[:, 1])[:, None]
    return N, np.einsum("ij,ij->i", N, V)


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _fingers(fingers) -> np.ndarray:
    P = np.asarray(fingers, dtype=float)
    if P.shape != (3, 2):
        raise ValueError(f"fingers must be a (3, 2) array, got shape {P.shape}")
    return P


# --------------------------------------------------------------------------- validity, Exp. (5)


def ref_signed_distance(A, point) -> float:
    """Signed distance (metres) from a point to the boundary of the closed object, + outside."""
    P = object_polygon(A)
    q = Point(*np.asarray(point, dtype=float))
    d = P.exterior.distance(q)
    return -d if P.contains(q) else d


def ref_valid(A, fingers, r: float = 0.0) -> bool:
    """No finger penetrates the (dilated) object by more than ``CONTACT_TOL_M``."""
    P = _fingers(fingers)
    return all(ref_signed_distance(A, p) >= r - CONTACT_TOL_M for p in P)


def ref_margin(A, fingers, r: float = 0.0) -> float:
    """Exp. (5), signed (metres): min over pairs of the signed distance of p_i - p_j to dD.

    With ``r > 0`` the difference body of the dilated object, ``D + disc(2 r)``, is built
    by shapely's buffer (fine resolution), so the value is the point-finger one plus ``2 r``.
    """
    P = _fingers(fingers)
    D = difference_body(_ring(object_polygon(A)))
    if r > 0.0:
        D = D.buffer(2.0 * r, quad_segs=MARGIN_QUAD_SEGS)
    values = []
    for i, j in _PAIRS:
        q = Point(*(P[i] - P[j]))
        d = D.exterior.distance(q)
        values.append(d if D.covers(q) else -d)
    return float(min(values))


# --------------------------------------------------------------------------- C-space slices


@dataclass(frozen=True)
class Hole:
    """A bounded component of a free slice, with a point deep in it."""

    theta: float  # (radians)
    poly: Polygon  # (metres, translation space)
    centre: np.ndarray  # (metres) a point of the hole ...
    clearance: float  # (metres) ... at this distance from every (eroded) C-obstacle


class CSpace:
    """The free space of the three open C-obstacles, one orientation slice at a time."""

    def __init__(self, A, fingers, r: float = 0.0):
        self.fingers = _fingers(fingers)
        self.V = _open_model(A, r)
        self.c = np.asarray(Polygon(self.V).centroid.coords[0])
        self.rho = float(np.max(np.hypot(*(self.V - self.c).T)))  # (m/rad) obstacle speed bound
        spread = float(np.max(np.abs(self.fingers - self.c))) + 2.0 * self.rho
        L = 20.0 * spread + 1.0  # (metres) half-size of the "infinite" box, far beyond all
        self.box = shapely.box(-L, -L, L, L)
        self.box_ring = self.box.exterior
        self.D_N, self.D_h = _halfplanes(difference_body(self.V))
        self.d = np.array([self.fingers[i] - self.fingers[j] for i, j in _PAIRS])
        self.slices = 0  # how many slices were built (cost)

    def obstacles(self, theta: float) -> list[Polygon]:
        body = (self.V - self.c) @ _rot(theta).T + self.c
        return [Polygon(p - body) for p in self.fingers]

    def free_parts(self, theta: float):
        """(parts of the free slice, bounded flags, obstacles) at orientation theta."""
        self.slices += 1
        obs = self.obstacles(theta)
        free = self.box.difference(shapely.union_all(obs))
        parts = list(shapely.get_parts(free))
        bounded = [not q.intersects(self.box_ring) for q in parts]
        return parts, bounded, obs

    def hole(self, theta: float, prefer=None) -> Hole | None:
        """The hole (bounded free component) at theta, or None.  There is at most one for three
        convex obstacles; should shapely return more, the one covering ``prefer`` (else the
        largest) is taken."""
        parts, bounded, obs = self.free_parts(theta)
        holes = [q for q, b in zip(parts, bounded) if b]
        if not holes:
            return None
        H = None
        if prefer is not None:
            pt = Point(*prefer)
            cover = [q for q in holes if q.distance(pt) <= 1e-13]
            H = cover[0] if cover else None
        if H is None:
            H = max(holes, key=lambda q: q.area)
        mic = shapely.maximum_inscribed_circle(H)
        centre = np.asarray(mic.coords[0], dtype=float)
        cpt = Point(*centre)
        if not H.covers(cpt):  # should not happen; fall back to a surely-inside point
            cpt = H.point_on_surface()
            centre = np.asarray(cpt.coords[0])
        clearance = min(o.distance(cpt) for o in obs)
        return Hole(theta, H, centre, float(clearance))

    def pair_slack(self, theta: float) -> np.ndarray:
        """(metres) for each pair, how deep R(-theta)(p_i - p_j) is inside D (negative: outside,
        not a distance then, but the sign is right).  Positive <=> the pair's obstacles overlap."""
        x = self.d @ _rot(theta)  # rows: R(-theta) d
        return np.min(self.D_h[None, :] - x @ self.D_N.T, axis=1)


# --------------------------------------------------------------------------- translational cage


def ref_translational(A, fingers, r: float = 0.0) -> bool:
    """At the current orientation the free component of t = 0 is bounded."""
    if not ref_valid(A, fingers, r):
        return False
    cs = CSpace(A, fingers, r)
    parts, bounded, _ = cs.free_parts(0.0)
    origin = Point(0.0, 0.0)
    at_origin = [b for q, b in zip(parts, bounded) if q.distance(origin) <= 1e-13]
    if not at_origin:
        raise RuntimeError("t = 0 not free although the placement is valid")
    return all(at_origin)


# --------------------------------------------------------------------------- complete cage


def _classify(cs: CSpace, Ha: Hole, b: float) -> str:
    """There is a hole at ``Ha.theta`` and none at ``b``: did it open (escape) or close?"""
    while True:
        width = abs(b - Ha.theta)
        if Ha.clearance > 2.0 * cs.rho * width + 1e-13:
            # Ha.centre stays free on [a, b]; at b every free point is in the unbounded part.
            verdict = ESCAPED
            break
        if cs.rho * width < 1e-13:
            verdict = CLOSED  # the hole shrank to (numerically) a point
            break
        m = 0.5 * (Ha.theta + b)
        Hm = cs.hole(m, prefer=Ha.centre)
        if Hm is None:
            b = m
        else:
            Ha = Hm
    # Cross-check with the pair view: a closure keeps all pairs overlapping, an opening does not.
    slack_b = float(np.min(cs.pair_slack(b)))
    if verdict == CLOSED and slack_b <= 0.0:
        return ANOMALY
    if verdict == ESCAPED and slack_b > 0.0:
        return ANOMALY
    return verdict


def _sweep(cs: CSpace, H0: Hole, sign: int, h_min: float, h_max: float) -> str:
    """Follow the hole from theta = 0 in direction ``sign`` until it opens, closes, or turns."""
    H = H0
    travelled = 0.0
    dnorm = np.hypot(cs.d[:, 0], cs.d[:, 1])
    while travelled < _TWO_PI:
        slack = cs.pair_slack(H.theta)
        h_cert = 0.9 * min(H.clearance / cs.rho, float(np.min(np.maximum(slack, 0.0) / dnorm)))
        certified = h_cert >= h_min
        h = min(h_cert if certified else h_min, h_max)
        nxt = cs.hole(H.theta + sign * h, prefer=H.centre)
        if nxt is not None:
            if certified and not nxt.poly.covers(Point(*H.centre)):
                return ANOMALY
            H = nxt
            travelled += h
            continue
        if certified:
            return ANOMALY  # a certified step cannot lose the hole
        return _classify(cs, H, H.theta + sign * h)
    return TURN


def _follow(cs: CSpace, h_min: float, h_max: float) -> bool | None:
    H0 = cs.hole(0.0, prefer=(0.0, 0.0))
    if H0 is None or H0.poly.distance(Point(0.0, 0.0)) > 1e-13:
        return False  # not even a translational cage
    results = []
    for sign in (+1, -1):
        res = _sweep(cs, H0, sign, h_min, h_max)
        if res == TURN:
            return True
        results.append(res)
        if res == ESCAPED:
            break
    if ESCAPED in results:
        return False
    if ANOMALY in results:
        return None
    return True


def ref_complete(
    A, fingers, r: float = 0.0, step_deg: float = 0.01, max_step_deg: float = 10.0
) -> bool | None:
    """Complete (rotation-aware) cage: the C-space component of (0, 0) is bounded.

    ``None`` means ambiguous: the follows at ``step_deg`` and ``step_deg / 4`` disagree, or a
    consistency check failed.  ``step_deg`` is the plain step used near events, where the
    certified step would be smaller; ``max_step_deg`` caps the certified steps.
    """
    if not ref_valid(A, fingers, r):
        return False
    cs = CSpace(A, fingers, r)
    h_max = math.radians(max_step_deg)
    v1 = _follow(cs, math.radians(step_deg), h_max)
    v2 = _follow(cs, math.radians(step_deg) / 4.0, h_max)
    return v1 if v1 == v2 else None


def ref_complete_sampled(A, fingers, r: float = 0.0, step_deg: float = 0.05) -> bool:
    """The plain version: fixed orientation steps, no certification (may miss events narrower
    than a step).  The hole is assumed to be the same hole while it exists (there is at most one
    per slice); when it vanishes, the step is bisected and the event is an escape if most of the
    last hole is free just after it (it then lies in the unbounded component), else a closure."""
    if not ref_valid(A, fingers, r):
        return False
    cs = CSpace(A, fingers, r)
    H0 = cs.hole(0.0, prefer=(0.0, 0.0))
    if H0 is None or H0.poly.distance(Point(0.0, 0.0)) > 1e-13:
        return False
    h = math.radians(step_deg)
    n_steps = int(math.ceil(_TWO_PI / h))
    for sign in (+1, -1):
        prev = H0.poly
        for k in range(1, n_steps + 1):
            theta = sign * k * h
            parts, bounded, obs = cs.free_parts(theta)
            holes = [q for q, b in zip(parts, bounded) if b]
            if holes:
                prev = max(holes, key=lambda q: q.intersection(prev).area + 1e-30 * q.area)
                continue
            # Bisect (theta - step, theta] so that the obstacles hardly move across the event.
            a, b = theta - sign * h, theta
            for _ in range(40):
                m = 0.5 * (a + b)
                parts, bounded, obs_m = cs.free_parts(m)
                holes = [q for q, hb in zip(parts, bounded) if hb]
                if holes:
                    a, prev = m, max(holes, key=lambda q: q.area)
                else:
                    b, obs = m, obs_m
            free_frac = prev.difference(shapely.union_all(obs)).area / prev.area
            if free_frac > 0.5:
                return False  # escaped
            break  # closed on this side
        else:
            return True  # survived a full turn
    return True
