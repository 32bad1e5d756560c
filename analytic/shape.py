"""Convex planar objects, as the caging evaluator needs them.

A :class:`ConvexShape` holds the object (a convex polygon, metres, world frame, at its current
pose), the finger radius, and the tables the evaluator's kernels read: the polygon the cage tests
run on (the object dilated by the finger radius, public as :attr:`ConvexShape.eval_vertices`),
its edge normals and offsets, and its difference body ``D = A + (-A)`` with, for every vertex of
``D``, the two object vertices whose difference it is. The tables are internal: one named tuple,
``shape._kernel_tables`` (:class:`analytic._kernels.KernelTables`), that the kernels read by name.

Example
-------
>>> import numpy as np
>>> sq = ConvexShape([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
>>> sq.n_vertices, round(sq.area, 6)
(4, 0.01)
>>> ConvexShape([[0, 0], [1, 1], [2, 2]])
Traceback (most recent call last):
...
ValueError: the points are collinear: a convex shape needs at least three non-collinear points
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.spatial import ConvexHull, QhullError

from ._kernels import KernelTables, normal_angles
from .checks import check_flag, check_metres, check_number
from .geometry import as_points, diameter, polygon_centroid, signed_area

__all__ = [
    "ConvexShape",
    "ARC_SEGMENTS_PER_TURN",
    "MAX_DIAMETER_M",
    "MIN_DIAMETER_M",
    "MIN_TURN_RAD",
    "check_shape",
]

#: (metres) The object sizes (diameter of the hull) :class:`ConvexShape` accepts. The
#: evaluator's tolerances are absolute lengths (``CONTACT_TOL = FIT_TOL = 1e-9 m``, docs/design.md
#: section 10) and doubles carry about 16 digits, so a verdict is unit-free only where the object
#: is far larger than 1e-9 m and its coordinates' rounding far below it. Scaling objects and
#: their fingers together (random convex polygons, 14400 near-contact placements, with and
#: without disc fingers) keeps every verdict (valid, translational, complete) and Exp. (5) / scale
#: from 1e-5 m to 500 m; verdicts flip at 1e-6 m and at 1 km. The accepted range keeps a factor
#: of 10 below and 5 above to the first flip and covers every real object (the env's are 2 to
#: 25 cm). Each finite end of ``rotation_range`` is where the fingers first fit FIT_TOL deep, so
#: it lies past the tolerance-free end, to first order by ``FIT_TOL / G'`` (``G`` the fit depth,
#: ``G'`` its rate per radian, about ``0.1 diameter`` for most holes and down to ``1e-4
#: diameter`` for fingers on the outline), which is ``sqrt(FIT_TOL / diameter) / (G' /
#: diameter)`` in units of ``sqrt(FIT_TOL / diameter)``: without a bound as ``G'`` goes to 0
#: (docs/design.md section 10, ``python -m experiments.rotation_range_accuracy``).
MIN_DIAMETER_M = 1e-4
MAX_DIAMETER_M = 1e2

#: Disc fingers dilate the object by their radius; each rounded corner of the dilated object is
#: approximated by chords inscribed in its arc, at most ``2 pi / ARC_SEGMENTS_PER_TURN`` radians
#: each. The chords' sagitta is at most ``r (1 - cos(pi / 32)) = 0.0048 r`` (24 um for a 5 mm
#: finger). Exp. (5) never uses the chords: it is exact.
ARC_SEGMENTS_PER_TURN = 32


def _is_convex_polygon(pts: np.ndarray) -> bool:
    """True when ``pts`` (in the given order, either orientation) is a strictly convex polygon."""
    e = np.roll(pts, -1, axis=0) - pts
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    scale = np.linalg.norm(e, axis=1) * np.roll(np.linalg.norm(e, axis=1), -1)
    if np.any(scale == 0):
        return False
    c = cross / scale
    if not (np.all(c > 1e-12) or np.all(c < -1e-12)):
        return False
    ang = np.arctan2(e[:, 1], e[:, 0])
    turn = np.mod(np.diff(np.append(ang, ang[0])), 2 * np.pi)
    if np.all(c < 0):
        turn = 2 * np.pi - turn
    return bool(abs(turn.sum() - 2 * np.pi) < 1e-6)


def _edge_frames(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Outward unit normals (M, 2), offsets (M,) and cumulative normal angles (M,) of a CCW polygon.

    Edge ``k`` runs from vertex ``k`` to ``k + 1``. The angles increase from the first normal's
    angle by the exterior turns, so they span exactly one turn.
    """
    e = np.roll(poly, -1, axis=0) - poly
    n = np.stack([e[:, 1], -e[:, 0]], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    h = np.einsum("ij,ij->i", n, poly)
    ang = np.arctan2(n[:, 1], n[:, 0])
    turns = np.mod(np.diff(ang), 2 * np.pi)
    cum = np.concatenate([[ang[0]], ang[0] + np.cumsum(turns)])
    return n, h, cum


#: Vertices closer than this fraction of the shape's span are merged away: they carry no
#: geometry and make normals ill-defined.
_MIN_EDGE_REL = 1e-9

#: (radians) The smallest exterior turn a vertex of a :class:`ConvexShape` keeps: vertices
#: turning by less (nearly collinear; the sine of the turn is compared) are merged away, as
#: they carry no geometry and make normals ill-defined. ``cage_env``'s objects refuse an
#: outline with such a vertex, by the same bound.
MIN_TURN_RAD = 1e-9


def _clean(poly: np.ndarray, min_edge_m: float) -> np.ndarray:
    """Drop vertices of a CCW convex polygon that make an edge shorter than ``min_edge_m`` or
    turn by less than :data:`MIN_TURN_RAD` (nearly collinear), until none is left."""
    p = poly
    while len(p) > 3:
        e = np.roll(p, -1, axis=0) - p
        ln = np.linalg.norm(e, axis=1)
        e_in = np.roll(e, 1, axis=0)
        ln_in = np.roll(ln, 1)
        cross = e_in[:, 0] * e[:, 1] - e_in[:, 1] * e[:, 0]
        with np.errstate(invalid="ignore", divide="ignore"):
            turn = cross / (ln_in * ln)
        bad = (ln_in < min_edge_m) | ~(turn > MIN_TURN_RAD)
        if not bad.any():
            break
        p = np.delete(p, int(np.flatnonzero(bad)[0]), axis=0)
    return p


def _dilate(poly: np.ndarray, r: float) -> np.ndarray:
    """CCW polygon inscribed in ``poly + disc(r)``: offset edges joined by chords of the arcs.

    A corner turning so little that its arc would be a chord shorter than about 1e-9 of the
    shape gets one point instead, where the two offset edges meet (outside the arc by at most
    ``r turn^2 / 8``, far below the chords' sagitta). Each arc's angles are those of
    ``np.linspace(a0, a1, segs + 1)`` (the same arithmetic, for every corner at once).

    >>> sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> d = _dilate(sq, 0.5)
    >>> d.shape  # 4 corners of a quarter turn, 8 chords each: 9 points a corner
    (36, 2)
    >>> bool(np.allclose(np.linalg.norm(d[:9] - sq[0], axis=1), 0.5))
    True
    """
    if r == 0.0:
        return poly.copy()
    _, _, cum = _edge_frames(poly)
    m = len(poly)
    span = float(np.ptp(poly, axis=0).max())
    step = 2 * np.pi / ARC_SEGMENTS_PER_TURN
    a0 = np.concatenate([[cum[m - 1] - 2 * np.pi], cum[:-1]])  # incoming edge normal angles
    a1 = cum
    delta = a1 - a0
    point = r * delta < 1e-6 * span  # a corner too flat for an arc: one point
    segs = np.where(point, 0, np.maximum(1, np.ceil(delta / step - 1e-12))).astype(np.int64)
    count = segs + 1  # points per corner: 1 (segs = 0), or an arc's segs + 1
    corner = np.repeat(np.arange(m), count)
    first = np.cumsum(count) - count
    i = (np.arange(len(corner)) - first[corner]).astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        phis = i * (delta / segs)[corner] + a0[corner]
    last = (first + count - 1)[~point]
    phis[last] = a1[~point]
    pts = poly[corner] + r * np.stack([np.cos(phis), np.sin(phis)], axis=1)
    if point.any():
        k = np.flatnonzero(point)
        mid = 0.5 * (a0[k] + a1[k])
        pts[first[k]] = poly[k] + (r / np.cos(0.5 * delta[k]))[:, None] * np.stack(
            [np.cos(mid), np.sin(mid)], axis=1
        )
    return pts


def _difference_body(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``D = poly + (-poly)`` as a CCW polygon, with source indices.

    Returns ``(vertices (L, 2), i (L,), j (L,))`` with ``vertices[l] == poly[i[l]] - poly[j[l]]``.
    Parallel edges of ``poly`` and ``-poly`` are merged, so consecutive vertices differ by one
    or two steps of ``i``/``j``; any point of edge ``l`` is ``a - b`` with ``a`` on the segment
    ``poly[i[l]] -> poly[i[l+1]]`` and ``b`` on ``poly[j[l]] -> poly[j[l+1]]`` (same parameter).

    >>> v, i, j = _difference_body(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    >>> v.tolist()  # the triangle's vertex differences p0-p2, p1-p2, p1-p0, p2-p0, p2-p1, p0-p1
    [[0.0, -1.0], [1.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 1.0], [-1.0, 0.0]]
    >>> i.tolist(), j.tolist()
    ([0, 1, 1, 2, 2, 0], [2, 2, 0, 0, 1, 1])
    """
    ii, jj, n = _merge_edges(np.ascontiguousarray(poly, dtype=np.float64))
    ii, jj = ii[:n].copy(), jj[:n].copy()
    return poly[ii] - poly[jj], ii, jj


@njit(cache=True)
def _merge_edges(poly):
    """The vertex sources of :func:`_difference_body`: the edges of ``poly`` and ``-poly``
    merged in angle order from the lowest vertex of each (``(i (2m,), j (2m,), L)``, the first
    ``L`` entries used); parallel edges in the same direction are taken together."""
    m = poly.shape[0]
    i0, j0 = 0, 0
    for k in range(1, m):  # lowest then leftmost of poly; highest then rightmost of poly
        x, y = poly[k, 0], poly[k, 1]
        if y < poly[i0, 1] or (y == poly[i0, 1] and x < poly[i0, 0]):
            i0 = k
        if y > poly[j0, 1] or (y == poly[j0, 1] and x > poly[j0, 0]):
            j0 = k
    ep = np.empty((m, 2))
    for k in range(m):
        k2 = k + 1 if k + 1 < m else 0
        ep[k, 0], ep[k, 1] = poly[k2, 0] - poly[k, 0], poly[k2, 1] - poly[k, 1]
    two_pi = 2.0 * np.pi
    ii = np.empty(2 * m, dtype=np.int64)
    jj = np.empty(2 * m, dtype=np.int64)
    n = 0
    i, j, si, sj = i0, j0, 0, 0
    while si < m or sj < m:
        ii[n], jj[n] = i, j
        n += 1
        a = np.inf
        b = np.inf
        if si < m:
            a = np.arctan2(ep[i, 1], ep[i, 0])
            a = a + two_pi if a < 0.0 else a
        if sj < m:  # the edge of -poly: -ep[j]
            b = np.arctan2(-ep[j, 1], -ep[j, 0])
            b = b + two_pi if b < 0.0 else b
        # Edges are taken in angle order starting just above 0 (the lowest vertex).
        if si < m and sj < m:
            qx, qy = -ep[j, 0], -ep[j, 1]
            cross = ep[i, 0] * qy - ep[i, 1] * qx
            scale = np.sqrt(ep[i, 0] ** 2 + ep[i, 1] ** 2) * np.sqrt(qx**2 + qy**2)
            if abs(cross) <= 1e-12 * scale and ep[i, 0] * qx + ep[i, 1] * qy > 0:
                i, j, si, sj = (i + 1) % m, (j + 1) % m, si + 1, sj + 1
                continue
        if a <= b:
            i, si = (i + 1) % m, si + 1
        else:
            j, sj = (j + 1) % m, sj + 1
    return ii, jj, n


class ConvexShape:
    """A convex planar object at its current pose, and the finger radius it is caged with.

    Parameters
    ----------
    vertices : (N, 2) array_like
        Points in metres, world (table) frame. The shape is their convex hull (so a cloud of
        boundary points, or a polygon given clockwise, is accepted); collinear and repeated
        points are dropped.
    finger_radius : float, default 0.0
        Radius of the disc fingers in metres. With ``r > 0`` the cage tests run on the object
        dilated by ``r`` (its rounded corners approximated by inscribed chords, see
        :data:`ARC_SEGMENTS_PER_TURN`) with point fingers; Exp. (5) is the exact point-finger
        value plus ``2 r``.
    strict : bool, default False
        Raise ``ValueError`` unless ``vertices``, in the given order, already form a strictly
        convex polygon (no hull is taken silently).

    Raises
    ------
    ValueError
        For points that are not a convex shape (coincident, collinear, zero area, or not
        strictly convex with ``strict``), a ``finger_radius`` that is not a finite number >= 0
        (``True`` is not one), and an object whose diameter is outside ``[MIN_DIAMETER_M,
        MAX_DIAMETER_M]`` = [0.1 mm, 100 m], or a ``finger_radius`` over ``MAX_DIAMETER_M`` (a
        bound on the radius alone, far from where verdicts failed, at 1e15 m): the range where
        a verdict does not depend on the unit (scaling object and fingers together keeps it;
        see :data:`MIN_DIAMETER_M`).

    Attributes
    ----------
    vertices : (N, 2) ndarray, read-only
        The hull, counter-clockwise, not closed, metres, world frame.
    centroid : (2,) ndarray
        Area centroid, metres, world frame.
    area : float
        Square metres.

    Examples
    --------
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.08]], finger_radius=0.005)
    >>> tri.vertices.shape, tri.finger_radius
    ((3, 2), 0.005)
    >>> ConvexShape([[0, 0], [0.1, 0], [0.02, 0.02], [0, 0.1]], strict=True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: strict=True: the vertices do not form a strictly convex polygon in the given ...
    >>> ConvexShape([[0, 0], [1e-6, 0], [0, 1e-6]])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: the object's size (diameter 1.41e-06 m) is outside the supported range ...
    """

    __slots__ = ("vertices", "finger_radius", "centroid", "area", "diameter", "_kernel_tables")

    def __init__(self, vertices, *, finger_radius: float = 0.0, strict: bool = False) -> None:
        pts = as_points(vertices)
        r = check_metres("finger_radius", finger_radius)
        strict = check_flag("strict", strict)  # 1 was taken as True
        span = float(np.ptp(pts, axis=0).max())
        if span == 0.0:
            raise ValueError(
                "all points coincide: a convex shape needs at least three non-collinear points"
            )
        try:
            hull = ConvexHull(pts)
        except QhullError:
            raise ValueError(
                "the points are collinear: a convex shape needs at least three non-collinear points"
            ) from None
        poly = pts[hull.vertices]  # scipy gives 2-D hull vertices counter-clockwise
        if signed_area(poly - poly.mean(axis=0)) < 0:  # about a local origin: far from the
            poly = poly[::-1]  # world's, absolute coordinates cancel and the sign flipped
        poly = _clean(poly, _MIN_EDGE_REL * span)
        size = diameter(poly)
        if not MIN_DIAMETER_M <= size <= MAX_DIAMETER_M:
            raise ValueError(
                f"the object's size (diameter {size:.3g} m) is outside the supported range "
                f"[{MIN_DIAMETER_M:g}, {MAX_DIAMETER_M:g}] m: the evaluator's tolerances are "
                "absolute (1e-9 m), so its verdicts are not reliable at that scale; give the "
                "vertices in metres, or rescale object and fingers into the range"
            )
        if r > MAX_DIAMETER_M:  # a finger larger than the largest object supported
            raise ValueError(
                f"finger_radius ({r:.3g} m) is over {MAX_DIAMETER_M:g} m, the largest supported "
                "object size: the evaluator's tolerances are absolute (1e-9 m), and its "
                "verdicts flipped for radii of 1e15 m; give the radius in metres"
            )
        area = signed_area(poly - poly.mean(axis=0))  # about a local origin, see below
        if not area > 1e-12 * span * span:
            raise ValueError(
                f"the shape has zero area ({area:.3g} m^2): points are (nearly) collinear"
            )
        if strict:
            uniq = np.unique(pts, axis=0)
            if len(uniq) != len(pts) or len(poly) != len(pts) or not _is_convex_polygon(pts):
                raise ValueError(
                    "strict=True: the vertices do not form a strictly convex polygon in the "
                    f"given order (the convex hull has {len(poly)} of the {len(pts)} points)"
                )
        # The centroid formula is taken about a local origin (the vertex mean): in absolute
        # coordinates far from the world origin its cross products lose every digit.
        origin = poly.mean(axis=0)
        centroid = origin + polygon_centroid(poly - origin, area=area)

        local = poly - centroid
        ev = _clean(_dilate(local, r), _MIN_EDGE_REL * span)
        n, h, ang = _edge_frames(ev)
        dv, di, dj = _difference_body(ev)
        on, oh, _ = _edge_frames(local)
        odv, _, _ = _difference_body(local)
        dn, dw, _ = _edge_frames(dv)
        odn, odw, _ = _edge_frames(odv)

        def frozen(a: np.ndarray) -> np.ndarray:
            a = np.ascontiguousarray(a)
            a.setflags(write=False)
            return a

        values = {
            "vertices": frozen(poly),
            "finger_radius": r,
            "centroid": frozen(centroid),
            "area": float(area),
            "diameter": size,
            # internal: the evaluator's and the planner's kernels read these by name
            "_kernel_tables": KernelTables(
                r=r,
                obj_vertices=frozen(local),
                obj_normals=frozen(on),
                obj_offsets=frozen(oh),
                obj_diff_normals=frozen(odn),
                obj_diff_offsets=frozen(odw),
                obj_diff_vertices=frozen(odv),
                eval_vertices=frozen(ev),
                eval_normals=frozen(n),
                eval_offsets=frozen(h),
                eval_angles=frozen(ang),
                diff_vertices=frozen(dv),
                diff_i=frozen(di),
                diff_j=frozen(dj),
                diff_normals=frozen(dn),
                diff_offsets=frozen(dw),
                eval_normal_angles=frozen(normal_angles(np.ascontiguousarray(n))),
                diff_normal_angles=frozen(normal_angles(np.ascontiguousarray(dn))),
                diff_offset_order=frozen(np.argsort(dw, kind="stable").astype(np.int64)),
            ),
        }
        for key, val in values.items():
            object.__setattr__(self, key, val)

    def __setattr__(self, key, value):
        raise AttributeError("ConvexShape is immutable; build a new one")

    @property
    def eval_vertices(self) -> np.ndarray:
        """The polygon the cage tests run on: the object dilated by the finger radius (its
        rounded corners as inscribed chords), ``(E, 2)``, CCW, metres, in the object frame
        (world minus :attr:`centroid`); read-only."""
        return self._kernel_tables.eval_vertices

    @property
    def n_vertices(self) -> int:
        """Number of hull vertices of the object (not of its dilation)."""
        return len(self.vertices)

    @property
    def scale(self) -> float:
        """Characteristic length ``sqrt(area)`` in metres, used to make scores unit-free."""
        return float(np.sqrt(self.area))

    def transformed(self, angle_rad: float, translation=(0.0, 0.0)) -> ConvexShape:
        """The same object rotated by ``angle_rad`` about the world origin, then translated."""
        angle = check_number("angle_rad", angle_rad, low=-np.inf)
        t = np.asarray(translation, dtype=float)
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise ValueError(f"translation must be a finite (2,) vector of metres, got {t.shape}")
        c, s = np.cos(angle), np.sin(angle)
        rot = np.array([[c, -s], [s, c]])
        return ConvexShape(
            self.vertices @ rot.T + t,
            finger_radius=self.finger_radius,
        )

    def __repr__(self) -> str:
        return (
            f"ConvexShape({self.n_vertices} vertices, area={self.area:.4g} m^2, "
            f"finger_radius={self.finger_radius:g} m)"
        )


def check_shape(shape) -> ConvexShape:
    """``shape`` itself if it is a :class:`ConvexShape`, else ValueError (the check of the
    public functions that take a shape).

    >>> check_shape([[0, 0], [1, 0], [0, 1]])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: shape must be an analytic.ConvexShape, got list; build one with ...
    """
    if not isinstance(shape, ConvexShape):
        raise ValueError(
            f"shape must be an analytic.ConvexShape, got {type(shape).__name__}; "
            "build one with ConvexShape(vertices)"
        )
    return shape
