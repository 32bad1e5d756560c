"""Planar geometry shared by the shape, the planner and perception: point arrays, signed
area, edge normals, and the paper's K-curve normals of a boundary cloud.

Points are ``(n, 2)`` arrays, metres; polygons are not closed (the first point is not repeated).

>>> import numpy as np
>>> signed_area(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))  # counter-clockwise: positive
0.5
"""

from __future__ import annotations

import numpy as np

__all__ = ["as_points", "signed_area", "unit_right_normal", "k_curve_normals"]


def as_points(points, name: str = "vertices") -> np.ndarray:
    """``points`` as a new float ``(N, 2)`` array with ``N >= 3`` finite rows, else ValueError.

    ``name`` names the argument in the error message.

    >>> as_points([[0, 0], [1, 0], [0, 1]]).dtype
    dtype('float64')
    >>> as_points([[0, 0], [1, 0]], "boundary")
    Traceback (most recent call last):
    ...
    ValueError: boundary needs at least 3 points, got 2
    """
    try:
        pts = np.array(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an (N, 2) array of numbers: {exc}") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {pts.shape}")
    if pts.shape[0] < 3:
        raise ValueError(f"{name} needs at least 3 points, got {pts.shape[0]}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{name} contains NaN or inf; all coordinates must be finite metres")
    return pts


def signed_area(p: np.ndarray) -> float:
    """Shoelace area of the polygon ``p (n, 2)``: positive when counter-clockwise (square
    metres). Far from the origin, subtract a nearby point first: the products lose digits."""
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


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
