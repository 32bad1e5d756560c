"""Planar convex outlines: the generators behind every object family.

Every function returns an ``(N, 2)`` float array: a strictly convex polygon, counter-clockwise,
not closed, in metres, centred on its area centroid (the object's local frame). Curved outlines
(ellipses, rounded corners) are inscribed polygons; that polygon *is* the object, for the
renderer and the evaluator alike.

Randomised generators take a ``numpy.random.Generator`` as ``rng``.

>>> import numpy as np
>>> sq = regular_polygon(4, circumradius_m=0.05)
>>> sq.shape, round(float(polygon_area(sq)), 6)
((4, 2), 0.005)
>>> p = valtr_polygon(7, diameter_m=0.1, rng=np.random.default_rng(0))
>>> p.shape, bool(np.isclose(diameter(p), 0.1)), bool(np.allclose(polygon_centroid(p), 0))
((7, 2), True, True)
>>> is_parallelogram(np.array([[0, 0], [0.1, 0], [0.13, 0.05], [0.03, 0.05]]))
True
"""

from __future__ import annotations

import numpy as np

from analytic.geometry import (
    centred_ccw,
    diameter,
    polygon_centroid,
    signed_area,
    valtr_polygon,
)

__all__ = [
    "CURVE_SEGMENTS",
    "centred_ccw",
    "diameter",
    "ellipse",
    "egg",
    "is_parallelogram",
    "min_width",
    "polygon_area",
    "polygon_centroid",
    "regular_polygon",
    "rounded_rectangle",
    "stadium",
    "triangle_from_angles",
    "turn_angles",
    "valtr_polygon",
]

CURVE_SEGMENTS = 32  # vertices of an inscribed ellipse/disc outline (also 8 per rounded corner)


# ---------------------------------------------------------------------------- measurements
# The shoelace area and centroid, the diameter and centring live in analytic.geometry (one
# home for the geometry of the analytic core, the env and the agents); re-exported here.
polygon_area = signed_area


def min_width(poly: np.ndarray) -> float:
    """Smallest width (metres) of a convex polygon, over the directions of its edge normals."""
    e = np.roll(poly, -1, axis=0) - poly
    n = np.stack([e[:, 1], -e[:, 0]], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    proj = poly @ n.T  # (N vertices, N normals)
    return float((proj.max(0) - proj.min(0)).min())


def turn_angles(poly: np.ndarray) -> np.ndarray:
    """Exterior (turning) angle at each vertex, radians; all in (0, pi) for a strictly convex CCW
    polygon, summing to 2 pi."""
    e = np.roll(poly, -1, axis=0) - poly
    e_prev = np.roll(e, 1, axis=0)
    cross = e_prev[:, 0] * e[:, 1] - e_prev[:, 1] * e[:, 0]
    dot = (e_prev * e).sum(1)
    return np.arctan2(cross, dot)


def is_parallelogram(poly: np.ndarray, tol_rad: float = np.deg2rad(5.0)) -> bool:
    """True for a quadrilateral whose two pairs of opposite edges are both parallel within
    ``tol_rad``. Three point fingers cannot cage a parallelogram: its four edge normals come
    in two opposite pairs, and no three of them positively span the plane."""
    if len(poly) != 4:
        return False
    e = np.roll(poly, -1, axis=0) - poly
    ang = np.arctan2(e[:, 1], e[:, 0])

    def parallel(a: float, b: float) -> bool:
        d = (a - b) % np.pi
        return min(d, np.pi - d) < tol_rad

    return bool(parallel(ang[0], ang[2]) and parallel(ang[1], ang[3]))


# ---------------------------------------------------------------------------- deterministic
def regular_polygon(n: int, circumradius_m: float, phase_rad: float = np.pi / 4) -> np.ndarray:
    """Regular ``n``-gon (``n >= 3``) of circumradius ``circumradius_m``."""
    if n < 3:
        raise ValueError(f"a polygon needs n >= 3 vertices, got {n}")
    t = phase_rad + 2 * np.pi * np.arange(n) / n
    return centred_ccw(circumradius_m * np.stack([np.cos(t), np.sin(t)], axis=1))


def ellipse(a_m: float, b_m: float, n: int = CURVE_SEGMENTS) -> np.ndarray:
    """Inscribed ``n``-gon of the ellipse with semi-axes ``a_m`` (along x) and ``b_m``."""
    t = 2 * np.pi * np.arange(n) / n
    return centred_ccw(np.stack([a_m * np.cos(t), b_m * np.sin(t)], axis=1))


def egg(length_m: float, width_m: float, taper: float = 0.15, n: int = CURVE_SEGMENTS):
    """A convex egg (a computer mouse from above): an ellipse whose half-width grows by
    ``taper`` towards +x. Convex for ``taper <= 0.2``."""
    t = 2 * np.pi * np.arange(n) / n
    x = 0.5 * length_m * np.cos(t)
    y = 0.5 * width_m * np.sin(t) * (1.0 + taper * np.cos(t))
    return centred_ccw(np.stack([x, y], axis=1))


def rounded_rectangle(w_m: float, h_m: float, r_m: float, per_corner: int = 8) -> np.ndarray:
    """Rectangle ``w_m x h_m`` with corners rounded to radius ``r_m`` (``0 < r_m <=
    min(w, h) / 2``), each quarter arc inscribed with ``per_corner`` vertices."""
    if not 0 < r_m <= 0.5 * min(w_m, h_m) + 1e-12:
        raise ValueError(f"corner radius must be in (0, min(w, h)/2], got {r_m}")
    r_m = min(r_m, 0.5 * min(w_m, h_m))
    cx, cy = 0.5 * w_m - r_m, 0.5 * h_m - r_m
    pts = []
    for k, (sx, sy) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)]):
        t = np.linspace(0, np.pi / 2, per_corner) + k * np.pi / 2
        pts.append(np.stack([sx * cx + r_m * np.cos(t), sy * cy + r_m * np.sin(t)], axis=1))
    poly = np.concatenate(pts)
    # Drop repeated points where two arcs meet (r = half a side): keep the outline strict.
    keep = np.linalg.norm(poly - np.roll(poly, 1, axis=0), axis=1) > 1e-9
    return centred_ccw(poly[keep])


def stadium(length_m: float, width_m: float, per_cap: int = 12) -> np.ndarray:
    """A thin stick: a rectangle ``length_m`` long with two semicircular caps of diameter
    ``width_m`` (``length_m`` includes the caps)."""
    r = 0.5 * width_m
    c = 0.5 * length_m - r
    t1 = np.linspace(-np.pi / 2, np.pi / 2, per_cap)
    t2 = t1 + np.pi
    right = np.stack([c + r * np.cos(t1), r * np.sin(t1)], axis=1)
    left = np.stack([-c + r * np.cos(t2), r * np.sin(t2)], axis=1)
    return centred_ccw(np.concatenate([right, left]))


def triangle_from_angles(angles_rad, longest_side_m: float) -> np.ndarray:
    """Triangle with interior angles ``angles_rad`` (three, summing to pi) whose longest side is
    ``longest_side_m``."""
    a = np.asarray(angles_rad, dtype=float)
    if a.shape != (3,) or np.any(a <= 0) or not np.isclose(a.sum(), np.pi):
        raise ValueError(f"need three positive angles summing to pi, got {angles_rad}")
    # Law of sines: side opposite angle i is proportional to sin(a_i).
    s = np.sin(a)
    scale = longest_side_m / s.max()
    c_len = s[2] * scale  # side from vertex A to B, opposite angle C
    b_len = s[1] * scale  # side from A to C
    p = np.array([[0.0, 0.0], [c_len, 0.0], [b_len * np.cos(a[0]), b_len * np.sin(a[0])]])
    return centred_ccw(p)
