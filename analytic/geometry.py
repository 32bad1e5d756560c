"""Planar geometry, the one home of the formulas that the shape, the planner, perception, the
env's objects, the agents and the experiments share: point arrays, signed area, centroid and
polar moment (the shoelace sums), edge normals, the paper's K-curve normals of a boundary
cloud, resampling a polygon's boundary, random convex polygons and near-contact fingers.

Points are ``(n, 2)`` arrays, metres; polygons are not closed (the first point is not repeated).
Random functions take a ``numpy.random.Generator`` and document the order of their draws, which
seeded experiments rely on.

>>> import numpy as np
>>> signed_area(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))  # counter-clockwise: positive
0.5
"""

from __future__ import annotations

import numpy as np

from .checks import check_count, check_metres, holds_real_numbers

__all__ = [
    "as_points",
    "signed_area",
    "polygon_centroid",
    "centred_ccw",
    "diameter",
    "polygon_mass_moments",
    "unit_right_normal",
    "k_curve_normals",
    "resample_boundary",
    "valtr_polygon",
    "random_star_polygon",
    "near_contact_fingers",
]


def as_points(points, name: str = "vertices", min_points: int = 3) -> np.ndarray:
    """``points`` as a new float ``(N, 2)`` array with ``N >= min_points`` finite rows, else
    ValueError.

    ``name`` names the argument in the error message. ``min_points=0`` takes any number of
    points, none included (candidate finger positions, not a polygon).

    >>> as_points([[0, 0], [1, 0], [0, 1]]).dtype
    dtype('float64')
    >>> as_points([[0, 0], [1, 0]], "boundary")
    Traceback (most recent call last):
    ...
    ValueError: boundary needs at least 3 points, got 2
    >>> as_points(np.zeros((0, 2)), "cand", min_points=0).shape
    (0, 2)
    >>> as_points([["0", "0"], ["1", "0"], ["0", "1"]])
    Traceback (most recent call last):
    ...
    ValueError: vertices must be an (N, 2) array of numbers (metres), got list of dtype <U1
    """
    try:
        raw = np.asarray(points)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an (N, 2) array of numbers: {exc}") from None
    if not holds_real_numbers(raw):  # text was parsed, complex lost its imaginary part
        raise ValueError(
            f"{name} must be an (N, 2) array of numbers (metres), got "
            f"{type(points).__name__} of dtype {raw.dtype}"
        )
    pts = raw.astype(float)  # a new array, whatever it was given
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {pts.shape}")
    if pts.shape[0] < min_points:
        raise ValueError(f"{name} needs at least {min_points} points, got {pts.shape[0]}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{name} contains NaN or inf; all coordinates must be finite metres")
    return pts


def signed_area(p: np.ndarray) -> float:
    """Shoelace area of the polygon ``p (n, 2)``: positive when counter-clockwise (square
    metres). Far from the origin, subtract a nearby point first: the products lose digits."""
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_centroid(p: np.ndarray, *, area: float | None = None) -> np.ndarray:
    """Area centroid ``(2,)`` (metres) of a simple polygon ``p (n, 2)``, either orientation.

    ``area``: the signed area if already known (else the shoelace sum's). Far from the origin,
    subtract a nearby point first and add it back (as :class:`~analytic.shape.ConvexShape`
    does): the cross products lose digits. A polygon of no area has no centroid: the result is
    then inf or NaN.

    >>> polygon_centroid(np.array([[0, 0], [2, 0], [2, 2], [0, 2.0]])).tolist()
    [1.0, 1.0]
    """
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = 0.5 * cross.sum() if area is None else area
    return np.array([np.sum((x + xn) * cross), np.sum((y + yn) * cross)]) / (6.0 * a)


def centred_ccw(poly: np.ndarray) -> np.ndarray:
    """The polygon ``(n, 2)`` counter-clockwise, translated so that its area centroid is 0.

    >>> centred_ccw(np.array([[0, 0], [0, 2], [2, 2], [2, 0.0]]))[0].tolist()  # was clockwise
    [1.0, -1.0]
    """
    poly = np.asarray(poly, dtype=float)
    if signed_area(poly) < 0:
        poly = poly[::-1]
    return np.ascontiguousarray(poly - polygon_centroid(poly))


def diameter(poly: np.ndarray) -> float:
    """Largest distance (metres) between two points of ``poly (n, 2)``.

    >>> diameter(np.array([[0, 0], [3, 0], [0, 4.0]]))
    5.0
    """
    d = poly[:, None, :] - poly[None, :, :]
    return float(np.sqrt((d**2).sum(-1).max()))


def polygon_mass_moments(p: np.ndarray) -> tuple[float, float]:
    """``(area, jz)`` of a CCW polygon ``p (n, 2)``: the area (m^2) and the polar second moment
    of area about the origin (m^4); a uniform plate of areal density ``rho`` has mass
    ``rho * area`` and z moment of inertia ``rho * jz``.

    >>> [float(v) for v in polygon_mass_moments(np.array([[-1, -1], [1, -1], [1, 1], [-1, 1.0]]))]
    [4.0, 2.6666666666666665]
    """
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    jz = (cross * (x * x + x * xn + xn * xn + y * y + y * yn + yn * yn)).sum() / 12.0
    return area, jz


def unit_right_normal(e: np.ndarray) -> np.ndarray:
    """(n, 2) unit normals to the right of edge vectors ``e`` (outward for CCW); 0 for e = 0."""
    length = np.linalg.norm(e, axis=1, keepdims=True)
    nrm = np.stack([e[:, 1], -e[:, 0]], axis=1)
    return np.divide(nrm, length, out=np.zeros_like(nrm), where=length > 0)


def k_curve_normals(boundary: np.ndarray, k: int = 5) -> np.ndarray:
    """Outward unit normals of a boundary cloud from two K-curves (the paper's Section III).

    Reading of the paper's ``1/4 (n^1_K1 + n^2_K1 + n^1_K2 + n^2_K2)``: at point ``i`` the
    backward K-curve ``K1`` is the polyline ``p[i-k] -> p[i-m] -> p[i]`` and the forward K-curve
    ``K2`` is ``p[i] -> p[i+m] -> p[i+k]``, with ``m = k // 2`` (indices modulo ``n``), so each
    K-curve spans ``k`` points and has two edges. ``n^e_Kj`` is the unit normal of edge ``e`` of
    ``Kj`` (the edge direction turned clockwise by 90 degrees, outward for a CCW boundary). The
    normal is their mean, normalised. For ``k = 1`` each K-curve is a single edge, counted twice
    (the mean of the two neighbouring edge normals). Zero-length edges (repeated points) add
    nothing; if the four cancel, the normal of the chord ``p[i-k] -> p[i+k]`` is used. A
    clockwise boundary gets its normals flipped, so they point outward either way.

    Parameters
    ----------
    boundary : (n, 2) array
        Ordered closed boundary, not closed (first point not repeated), metres.
    k : int
        K-curve span in points, ``1 <= k < n / 2``.

    Returns
    -------
    (n, 2) float array
        Unit outward normals.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    >>> circle = np.stack([np.cos(t), np.sin(t)], axis=1)
    >>> bool(np.allclose(k_curve_normals(circle, k=3), circle))
    True
    >>> bool(np.allclose(k_curve_normals(circle[::-1], k=3), circle[::-1]))  # clockwise too
    True
    >>> k_curve_normals(circle, k=12)
    Traceback (most recent call last):
    ...
    ValueError: k must satisfy 1 <= k < n / 2 = 12.0, got k=12
    """
    p = as_points(boundary, "boundary")
    n = p.shape[0]
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k < n / 2:
        raise ValueError(f"k must satisfy 1 <= k < n / 2 = {n / 2}, got k={k!r}")
    k = int(k)
    area = signed_area(p)
    if area == 0:
        raise ValueError("boundary encloses no area (collinear points); normals are undefined")
    i = np.arange(n)
    m = k // 2
    if m == 0:
        edges = [(i - 1, i), (i - 1, i), (i, i + 1), (i, i + 1)]
    else:
        edges = [(i - k, i - m), (i - m, i), (i, i + m), (i + m, i + k)]
    total = np.zeros((n, 2))
    for a, b in edges:
        total += unit_right_normal(p[b % n] - p[a % n])
    total /= 4.0
    norm = np.linalg.norm(total, axis=1)
    bad = norm < 1e-12
    if np.any(bad):
        total[bad] = unit_right_normal(p[(i[bad] + k) % n] - p[(i[bad] - k) % n])
        norm = np.linalg.norm(total, axis=1)
        if np.any(norm < 1e-12):
            raise ValueError("degenerate boundary: the K-curves of some point have no direction")
    normals = total / norm[:, None]
    return normals if area > 0 else -normals


# --------------------------------------------------------------------------- boundary points
def resample_boundary(poly, n: int, *, rule: str = "share", return_mask: bool = False):
    """``n`` points on the boundary of the polygon ``poly (m, 2)``, in order: every vertex, then
    points evenly spaced along each edge, edges getting points in proportion to their length.

    ``rule`` says how the ``n`` points are shared out (the two callers' rules, kept exactly):

    - ``"share"`` (:func:`analytic.planner.boundary_cloud`): edge ``k`` gets
      ``max(1, floor(n l_k / L))`` points (its start vertex included); the remainder goes one
      at a time to the edge furthest below its share, any excess comes off the edge furthest
      above it;
    - ``"extra"`` (:func:`cage_env.scene.resample_ring`): edge ``k`` gets its vertex plus
      ``trunc((n - m) l_k / L)`` extra points; the remainder goes to the edges that lost the
      most to truncation (ties by edge order).

    Needs ``n >= m``. With ``return_mask``, also the ``(n,)`` bool mask of the vertices.

    >>> sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    >>> resample_boundary(sq, 8)[:3].tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]
    >>> ring, mask = resample_boundary(sq[:3], 6, rule="extra", return_mask=True)
    >>> ring[mask].tolist() == sq[:3].tolist(), int(mask.sum())
    (True, 3)
    """
    v = as_points(poly, "poly")
    m, n = len(v), check_count("n", n, 1)
    if n < m:
        raise ValueError(f"n must be at least the number of vertices ({m}), got {n}")
    e = np.roll(v, -1, axis=0) - v
    if rule == "share":
        seg = np.linalg.norm(e, axis=1)
        share = seg / seg.sum() * n
        counts = np.maximum(1, np.floor(share).astype(int))
        while counts.sum() < n:  # hand out the remainder by largest deficit
            counts[np.argmax(share - counts)] += 1
        while counts.sum() > n:
            counts[np.argmax(np.where(counts > 1, counts - share, -np.inf))] -= 1
    elif rule == "extra":
        lengths = np.sqrt((e**2).sum(1))
        share = lengths * ((n - m) / lengths.sum())
        extra = share.astype(int)
        left = (n - m) - extra.sum()
        if left:
            extra[np.argsort(extra - share, kind="stable")[:left]] += 1
        counts = extra + 1
    else:
        raise ValueError(f"rule must be 'share' or 'extra', got {rule!r}")
    idx = np.repeat(np.arange(m), counts)
    starts = np.cumsum(counts) - counts
    frac = (np.arange(n) - starts[idx]) / counts[idx]
    pts = v[idx] + frac[:, None] * e[idx]
    if not return_mask:
        return pts
    mask = np.zeros(n, dtype=bool)
    mask[starts] = True
    return pts, mask


# --------------------------------------------------------------------------- random polygons
def valtr_polygon(n: int, diameter_m: float, rng: np.random.Generator) -> np.ndarray:
    """A random convex polygon with exactly ``n`` vertices (Valtr's algorithm), CCW, centred
    on its area centroid and scaled to the diameter ``diameter_m``.

    Valtr (1995): split sorted random x and y coordinates into two monotone chains each, pair
    the resulting edge vectors at random and chain them in angular order. Draws, in order:
    ``n`` x values, ``n - 2`` chain sides, ``n`` y values, ``n - 2`` chain sides, a permutation.

    >>> p = valtr_polygon(7, 0.1, np.random.default_rng(0))
    >>> p.shape, signed_area(p) > 0, bool(np.allclose(polygon_centroid(p), 0))
    ((7, 2), True, True)
    """
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 3:
        raise ValueError(f"a polygon needs n >= 3 vertices (an integer), got {n!r}")
    diameter_m = check_metres("diameter_m", diameter_m, positive=True)

    def components(vals: np.ndarray) -> np.ndarray:
        vals = np.sort(vals)
        lo, hi, inner = vals[0], vals[-1], vals[1:-1]
        side = rng.random(n - 2) < 0.5
        c1 = np.concatenate([[lo], inner[side], [hi]])
        c2 = np.concatenate([[lo], inner[~side], [hi]])
        return np.concatenate([np.diff(c1), -np.diff(c2)])

    vx = components(rng.random(n))
    vy = rng.permutation(components(rng.random(n)))
    order = np.argsort(np.arctan2(vy, vx))
    pts = np.cumsum(np.stack([vx[order], vy[order]], axis=1), axis=0)
    poly = centred_ccw(pts)
    return poly * (diameter_m / diameter(poly))


def random_star_polygon(
    rng: np.random.Generator,
    n: int,
    *,
    semi_axes_m=(1.0, 1.0),
    aspect_range=None,
    radius_range=None,
) -> np.ndarray:
    """``n`` points ``(n, 2)`` at sorted uniform angles around the origin, CCW: on the ellipse
    of semi-axes ``semi_axes_m``, its y axis shrunk by a random aspect ratio drawn from
    ``aspect_range``, each point's radius scaled by a factor drawn from ``radius_range`` (None:
    no draw, factor 1). Star-shaped, not always convex: take its hull
    (:class:`~analytic.shape.ConvexShape`) for a convex object.

    Draws, in order: ``n`` angles, then the aspect ratio, then ``n`` radius factors.

    >>> p = random_star_polygon(np.random.default_rng(0), 6, semi_axes_m=(0.05, 0.05),
    ...                         radius_range=(0.7, 1.0))
    >>> p.shape, bool(np.all(np.hypot(*p.T) <= 0.05))
    ((6, 2), True)
    """
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    ratio = rng.uniform(*aspect_range) if aspect_range is not None else 1.0
    r = rng.uniform(*radius_range, n) if radius_range is not None else 1.0
    a, b = semi_axes_m
    return np.c_[a * r * np.cos(ang), b * (ratio * r) * np.sin(ang)]


def near_contact_fingers(
    vertices,
    rng: np.random.Generator,
    k: int,
    *,
    gap_max_m: float,
    finger_radius_m: float = 0.0,
    by_length: bool = True,
    t_range=(0.02, 0.98),
) -> np.ndarray:
    """``k`` placements ``(k, 3, 2)`` of three fingers near a convex CCW polygon ``vertices``:
    each finger is a random boundary point pushed outward along its edge's normal by
    ``finger_radius_m`` plus a gap uniform in ``[0, gap_max_m]`` (world frame, metres).

    The edge is drawn with probability proportional to its length (``by_length``) or
    uniformly, the point's position along it uniform in ``t_range``. Draws, in order: the
    ``(k, 3)`` edges, the ``(k, 3)`` positions, the ``(k, 3)`` gaps.

    >>> sq = np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    >>> f = near_contact_fingers(sq, np.random.default_rng(0), 4, gap_max_m=0.002)
    >>> f.shape, bool(np.all(np.abs(f - 0.05).max(axis=-1) >= 0.05))  # all outside the square
    ((4, 3, 2), True)
    """
    v = as_points(vertices)
    if signed_area(v) <= 0:  # clockwise: the normals below would point inward
        raise ValueError("vertices must be a counter-clockwise polygon (positive signed area)")
    k = check_count("k", k, 0)
    gap_max_m = check_metres("gap_max_m", gap_max_m)
    finger_radius_m = check_metres("finger_radius_m", finger_radius_m)
    e = np.roll(v, -1, axis=0) - v
    length = np.linalg.norm(e, axis=1)
    nrm = np.c_[e[:, 1], -e[:, 0]] / length[:, None]
    if by_length:
        edge = rng.choice(len(v), size=(k, 3), p=length / length.sum())
    else:
        edge = rng.integers(0, len(v), size=(k, 3))
    t = rng.uniform(t_range[0], t_range[1], (k, 3, 1))
    gap = rng.uniform(0, gap_max_m, (k, 3, 1))
    return v[edge] + t * e[edge] + (finger_radius_m + gap) * nrm[edge]
