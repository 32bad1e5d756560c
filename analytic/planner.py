"""The paper's optimal-caging planner (Section II-C): Lemma 1 or the normals, Exp. (5), Exp. (8).

The object is the convex hull of an ordered boundary cloud (from :mod:`analytic.perception`, or
sampled from a polygon with :func:`boundary_cloud`). The fingers are restricted to the cloud's
points (projected onto the hull, since a noisy cloud has points slightly inside it; disc fingers
of radius ``r`` sit ``r`` outward so that they touch). Every triplet is a candidate:

1. keep the triplets that cage: ``method="lemma1"`` is the evaluator's translational test,
   ``method="normals"`` the paper's normal test (the K-curve normals at the three points
   positively span the plane);
2. maximise Exp. (5) over them; keep those within ``region`` of the maximum (the paper's Fig. 11
   uses 1, 9/10 and 4/5);
3. among those choose by Exp. (8): ``balance="max_min"`` is formula (8), the largest smallest
   inter-finger distance (the default); ``"min_max"`` is the text's "least maximum finger
   distance".

The search is exact (every triplet of the cloud is examined; nothing is subsampled unless
``max_points`` asks) and fast: the pair terms are computed once, and the triplet loop only
combines them (:mod:`analytic._planner_kernels`).

Example
-------
>>> import numpy as np
>>> tri = np.array([[0, 0], [0.1, 0], [0.05, 0.0866]])
>>> plan = plan_cage(boundary_cloud(tri, 60))
>>> plan.closure > 0, plan.complete, round(plan.margin, 4)
(True, True, 0.0433)
>>> plan_cage(boundary_cloud([[0, 0], [0.1, 0], [0.1, 0.05], [0, 0.05]], 60)).fingers is None
True
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import _planner_kernels as PK
from .checks import check_count, check_metres, check_number, check_seed
from .evaluator import CageEvaluation, evaluate, evaluate_batch
from .geometry import as_points, k_curve_normals, resample_boundary
from .shape import ConvexShape

__all__ = [
    "CagePlan",
    "LARGE_CLOUD_POINTS",
    "plan_cage",
    "boundary_cloud",
    "project_to_hull",
    "pair_tables",
    "caging_triplets",
]

_METHODS = ("lemma1", "normals")
_BALANCES = ("max_min", "min_max")
_OBJECTIVES = ("exp5", "complete", "robust")
#: Searching more boundary points than this makes :func:`plan_cage` warn: the exhaustive search
#: costs O(n^3) time and O(n^2) memory (5000 points: about 2 minutes and 2 GB).
LARGE_CLOUD_POINTS = 5000
#: An ordered cloud's closed path is at most this many times its hull's perimeter.
_ORDERED_PATH_RATIO = 2.0


@dataclass(frozen=True, eq=False)
class CagePlan:
    """The planner's choice.

    Attributes
    ----------
    fingers : (3, 2) ndarray or None
        World frame, metres (clearance applied). None when no triplet cages.
    indices : (3,) ndarray or None
        Indices of the chosen points in the given boundary cloud.
    margin : float
        The maximum of Exp. (5) over all caging triplets of the searched cloud, metres (the
        paper's Table I column; nan when none cages). Exp. (5) is called ``margin`` everywhere
        (:class:`~analytic.evaluator.CageEvaluation`, the env's ``info``); the old name
        ``exp5`` still reads it, deprecated.
    chosen_margin : float
        Exp. (5) of the chosen triplet before clearance (``margin`` when ``region = 1``; old
        name ``chosen_exp5``, deprecated).
    exp8 : float
        Exp. (8) value: the smallest (``max_min``) or largest (``min_max``) inter-finger
        distance of the chosen triplet, metres.
    closure : int
        Number of caging triplets (the paper's Table I "Closure").
    region_size : int
        Caging triplets within ``region`` of the best Exp. (5).
    n_boundary : int
        Points in the given cloud; ``n_searched`` of them were searched (``max_points``).
    seconds : float
        Wall time of the search.
    triplets_examined : int
        Triplets looked at in the exhaustive pass.
    complete : bool
        The evaluator's complete-cage verdict on the final fingers.
    evaluation : CageEvaluation or None
        The evaluator's full verdict on the final fingers.
    complete_margin : float or None
        With ``objective="complete"``: the chosen triplet's actual breaking margin.
    robustness : float or None
        With ``objective="robust"``: the chosen placement's robust success at ``sigma`` (the
        probability that it stays a valid complete cage under Gaussian finger errors, see
        :func:`analytic.robust.robust_success`), estimated on 256 fresh draws (standard error
        at most 0.031); 0.0 when nothing was found. None for the other objectives.
    sigma : float or None
        The finger error the robust plan was made for (metres per axis), else None.
    evaluations : int or None
        With ``objective="robust"``: placements the search gave to the exact evaluator.
    method, region, balance, objective : the options used.
    """

    fingers: np.ndarray | None
    indices: np.ndarray | None
    margin: float
    chosen_margin: float
    exp8: float
    closure: int
    region_size: int
    n_boundary: int
    n_searched: int
    seconds: float
    triplets_examined: int
    complete: bool
    evaluation: CageEvaluation | None
    complete_margin: float | None
    method: str
    region: float
    balance: str
    objective: str
    robustness: float | None = None
    sigma: float | None = None
    evaluations: int | None = None

    @property
    def exp5(self) -> float:
        """Deprecated name of :attr:`margin`."""
        warnings.warn(
            "CagePlan.exp5 is deprecated; use CagePlan.margin", DeprecationWarning, stacklevel=2
        )
        return self.margin

    @property
    def chosen_exp5(self) -> float:
        """Deprecated name of :attr:`chosen_margin`."""
        warnings.warn(
            "CagePlan.chosen_exp5 is deprecated; use CagePlan.chosen_margin",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.chosen_margin


def boundary_cloud(polygon, n_points: int) -> np.ndarray:
    """About ``n_points`` points on a convex polygon's boundary, CCW, (n, 2), metres.

    Every vertex is included (so the cloud's hull is the polygon itself: fingers planned on it
    never cut a corner), and each edge gets a share of the points proportional to its length,
    evenly spaced along it (:func:`analytic.geometry.resample_boundary`, ``rule="share"``).

    >>> boundary_cloud([[0, 0], [1, 0], [1, 1], [0, 1]], 8)[:3].tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]
    >>> len(boundary_cloud([[0, 0], [1, 0], [0, 0.01]], 50))
    50
    """
    v = ConvexShape(polygon).vertices
    n = check_count("n_points", n_points, 3)
    if n < len(v):
        raise ValueError(f"n_points must be at least the number of vertices ({len(v)}), got {n}")
    return resample_boundary(v, n, rule="share")


def project_to_hull(shape: ConvexShape, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest points on the object's boundary (n, 2) and the outward unit normals there (n, 2).

    At a vertex the normal is the bisector of the two edge normals.
    """
    v = shape.vertices
    e = np.roll(v, -1, axis=0) - v
    ll = np.einsum("ij,ij->i", e, e)
    rel = points[:, None, :] - v[None]  # (n, m, 2)
    t = np.clip(np.einsum("nmj,mj->nm", rel, e) / ll, 0.0, 1.0)
    foot = v[None] + t[..., None] * e[None]
    d = np.linalg.norm(points[:, None, :] - foot, axis=-1)
    k = np.argmin(d, axis=1)
    rows = np.arange(len(points))
    q = foot[rows, k]
    tk = t[rows, k]
    en = np.c_[e[:, 1], -e[:, 0]] / np.sqrt(ll)[:, None]
    nrm = en[k].copy()
    at_end = tk >= 1.0 - 1e-12
    at_start = tk <= 1e-12
    nrm[at_end] = en[k[at_end]] + en[(k[at_end] + 1) % len(v)]
    nrm[at_start] = en[k[at_start]] + en[(k[at_start] - 1) % len(v)]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return q, nrm


def pair_tables(shape: ConvexShape, fingers_world: np.ndarray):
    """The planner's pair tables for candidate finger positions ``(m, 2)`` (world, metres).

    Returns ``(P, V, OK, Xx, Xy)``: the candidates in the object frame ``(m, 2)``, each pair's
    Exp. (5) term ``V (m, m)`` (metres), whether its C-obstacles overlap ``OK (m, m)``, and a
    point of their intersection ``(Xx, Xy)`` (see :mod:`analytic._planner_kernels`).
    """
    P = np.ascontiguousarray(np.asarray(fingers_world, dtype=float) - shape.centroid)
    V, OK, Xx, Xy = PK.pair_tables(P, shape._kernel_tables)
    return P, V, OK, Xx, Xy


def caging_triplets(
    shape: ConvexShape, fingers_world, min_margin: float, *, limit: int = 1_000_000
) -> tuple[int, np.ndarray]:
    """The Lemma 1 caging triplets of candidate finger positions ``(m, 2)`` (world, metres)
    whose Exp. (5) is at least ``min_margin`` metres: the search of :func:`plan_cage`, exhaustive.

    Returns ``(count, triplets)``: how many there are, and the first ``min(count, limit)`` as
    ``(a, b, c)`` index rows into ``fingers_world`` (``a < b < c``, in the search's order).

    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])
    >>> n, trip = caging_triplets(tri, [[0.05, 0.0], [0.075, 0.0433], [0.025, 0.0433]], 0.04)
    >>> n, trip.tolist()
    (1, [[0, 1, 2]])
    """
    P, V, OK, Xx, Xy = pair_tables(shape, fingers_world)
    Dm = np.linalg.norm(P[:, None] - P[None], axis=-1)
    _, _, _, size, stored = PK.best_in_region(
        V, OK, Xx, Xy, Xx, Xy, Dm, float(min_margin), True, int(limit)
    )
    return int(size), stored


def plan_cage(
    boundary,
    *,
    method: str = "lemma1",
    region: float = 1.0,
    balance: str = "max_min",
    finger_radius: float = 0.0,
    clearance: float = 0.0,
    max_points: int | None = None,
    objective: str = "exp5",
    k_normals: int = 5,
    complete_candidates: int = 48,
    require_complete: bool = False,
    sigma: float = 0.001,
    seed: int = 0,
    search=None,
) -> CagePlan:
    """Choose three finger positions on a boundary cloud (the paper's approximate optimization).

    Parameters
    ----------
    boundary : (n, 2) array_like
        Ordered boundary cloud, world frame, metres; the object is its convex hull.
    method : {"lemma1", "normals"}
        Cage test of the candidates: the evaluator's Lemma 1, or the normal test with K-curve
        normals (``k_normals``; the cloud must be ordered along the boundary for it).
    region : float in (0, 1]
        Keep triplets whose Exp. (5) is at least ``region`` times the maximum.
    balance : {"max_min", "min_max"}
        Exp. (8) as formula (8), or as the text's "least maximum finger distance".
    finger_radius : float
        Disc fingers (metres): candidates sit this far outward, the evaluator dilates the object.
    clearance : float
        Move each chosen finger this much farther outward (against perception error); the
        verdicts in the plan are the evaluator's on the moved fingers.
    max_points : int or None
        Search only this many evenly spaced points of the cloud (the paper searched about 42).
    objective : {"exp5", "complete", "robust"}
        ``"complete"`` (beyond the paper): among the ``complete_candidates`` caging triplets of
        the region with the best Exp. (5), those that are complete cages, pick the one with
        the largest actual breaking margin (computed coarsely for each).
        ``"robust"`` (beyond the paper): search the continuous placement space, seeded by the
        caging contact triplets and by random boundary triplets pushed outward, for the
        placement that best survives finger errors of ``sigma`` (see
        :mod:`analytic.robust_search`). ``clearance`` is then a constraint of the search
        (every finger keeps that gap to the object), not an offset applied afterwards;
        ``region``, ``balance`` and ``require_complete`` are not used. ``fingers`` is None
        when no complete cage was found.
    require_complete : bool
        (Beyond the paper.) Choose by Exp. (8) only among the region's triplets that the
        evaluator finds to be complete cages; if the region holds none, widen it (region
        times 0.8, down to 0.05) until it does. The paper's criteria alone often pick a
        triplet that is only a translational cage.
    sigma : float
        ``objective="robust"``: the finger error planned for, metres per axis (> 0).
    seed : int
        ``objective="robust"``: seed of the search's random streams (the plan is
        deterministic for a seed).
    search : analytic.robust_search.SearchSettings or None
        ``objective="robust"``: the search's sizes (default ``SearchSettings()``, the 0.5 s
        budget; ``experiments/bench_planner.py`` measures robustness against budget).

    Raises
    ------
    ValueError
        For unknown options; a ``region`` outside (0, 1], a ``clearance`` that is not a
        finite number >= 0, a ``max_points``,
        ``k_normals`` or ``complete_candidates`` that is not an integer (>= 3, 1, 1), a
        ``require_complete`` that is not a bool (``True`` is not a number of metres, nor is
        a string); with ``objective="robust"``, a ``seed`` that is not an integer >= 0, a
        ``sigma`` that is not a finite number > 0 and a ``search`` that is not a
        ``SearchSettings``; and ``method="normals"`` on a cloud that
        is not ordered along the boundary (its closed path is more than twice as long as the
        hull's perimeter: a shuffled cloud), since the K-curve normals need neighbours.

    Warns
    -----
    UserWarning
        When more than :data:`LARGE_CLOUD_POINTS` (5000) points are to be searched: the search
        is exhaustive, O(n^3) in time and O(n^2) in memory (5000 points: about 2 minutes and
        2 GB). ``max_points`` bounds it; a few hundred points are plenty for a cage.
    """
    t0 = time.perf_counter()
    b = as_points(boundary, "boundary")
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    if balance not in _BALANCES:
        raise ValueError(f"balance must be one of {_BALANCES}, got {balance!r}")
    if objective not in _OBJECTIVES:
        raise ValueError(f"objective must be one of {_OBJECTIVES}, got {objective!r}")
    region = check_number("region", region, low=0.0, high=1.0)
    clearance = check_metres("clearance", clearance)
    k_normals = check_count("k_normals", k_normals, 1)
    complete_candidates = check_count("complete_candidates", complete_candidates, 1)
    if require_complete not in (True, False):  # 0 and 1 too, as Python takes them
        raise ValueError(f"require_complete must be True or False, got {require_complete!r}")
    if objective == "robust":  # the other objectives draw nothing: seed and sigma unused
        from .robust import check_sigma
        from .robust_search import SearchSettings

        seed = check_seed("seed", seed)
        sigma = check_sigma(sigma)
        if search is not None and not isinstance(search, SearchSettings):
            raise ValueError(
                "search must be an analytic.robust_search.SearchSettings or None, got "
                f"{type(search).__name__}"
            )
    shape = ConvexShape(b, finger_radius=finger_radius)
    if method == "normals":
        _check_ordered(b, shape)
    n = len(b)
    idx = np.arange(n)
    if max_points is not None:
        max_points = check_count("max_points", max_points, 3)
        if n > max_points:
            idx = np.unique(np.floor(np.arange(int(max_points)) * n / int(max_points)).astype(int))
    if len(idx) > LARGE_CLOUD_POINTS:
        warnings.warn(
            f"plan_cage will search {len(idx)} boundary points exhaustively, which is slow (the "
            f"triplet search is O(n^3) in time and O(n^2) in memory: {LARGE_CLOUD_POINTS} points "
            "take about 2 minutes and 2 GB); pass max_points=500 (or fewer) to search evenly "
            "spaced points of the cloud, or subsample it first (boundary[::k])",
            UserWarning,
            stacklevel=2,
        )
    q, nrm = project_to_hull(shape, b[idx])
    cand = q + shape.finger_radius * nrm  # (m, 2) candidate finger centres, world
    P, V, OK, Xx, Xy = pair_tables(shape, cand)
    Tx, Ty = Xx, Xy  # Lemma 1's pair points are symmetric
    if method == "normals":
        k = max(1, min(k_normals, (n - 1) // 2))
        N = k_curve_normals(b, k=k)[idx]
        m = len(idx)
        OK = np.ones((m, m), dtype=bool)
        Xx = np.ascontiguousarray(np.repeat(N[:, :1], m, axis=1))
        Xy = np.ascontiguousarray(np.repeat(N[:, 1:], m, axis=1))
        Tx, Ty = np.ascontiguousarray(Xx.T), np.ascontiguousarray(Xy.T)
    tables = (V, OK, Xx, Xy, Tx, Ty)
    best, closure, examined = PK.best_exp5(*tables)
    opts = dict(method=method, region=float(region), balance=balance, objective=objective)
    Dm = np.linalg.norm(P[:, None] - P[None], axis=-1)
    if objective == "robust":
        searched = _Searched(shape, tables, cand, nrm, Dm, idx, n, t0, opts)
        return _plan_robust(searched, best, closure, examined, clearance, sigma, seed, search)
    if closure == 0:
        return CagePlan(
            None,
            None,
            float("nan"),
            float("nan"),
            float("nan"),
            0,
            0,
            n,
            len(idx),
            time.perf_counter() - t0,
            int(examined),
            False,
            None,
            None,
            **opts,
        )
    thr = _region_threshold(best, region)
    max_min = balance == "max_min"
    keep = complete_candidates * 50 if objective == "complete" else 1
    keep = 50_000 if require_complete else keep
    tri, v5, v8, size, stored = PK.best_in_region(*tables, Dm, thr, max_min, keep)
    tri = np.array(tri)
    if require_complete:
        reg = float(region)
        while True:
            found = _best_complete_by_exp8(shape, stored, cand + clearance * nrm, V, Dm, max_min)
            if found is not None or reg <= 0.05:
                break
            reg *= 0.8
            thr = _region_threshold(best, reg)
            _, _, _, size, stored = PK.best_in_region(*tables, Dm, thr, max_min, keep)
        if found is not None:
            tri, v5, v8 = found
    cm = None
    if objective == "complete":
        tri, cm = _best_complete(shape, V, stored, cand, complete_candidates, tri)
        v5 = min(V[tri[0], tri[1]], V[tri[0], tri[2]], V[tri[1], tri[2]])
        d3 = [Dm[tri[0], tri[1]], Dm[tri[0], tri[2]], Dm[tri[1], tri[2]]]
        v8 = min(d3) if balance == "max_min" else max(d3)
    fingers = cand[tri] + float(clearance) * nrm[tri]
    ev = evaluate(shape, fingers)
    return CagePlan(
        fingers,
        idx[tri],
        float(best),
        float(v5),
        float(v8),
        int(closure),
        int(size),
        n,
        len(idx),
        time.perf_counter() - t0,
        int(examined),
        ev.complete,
        ev,
        cm,
        **opts,
    )


def _region_threshold(best, region):
    """The least Exp. (5) inside ``region`` (a fraction in (0, 1]) of the best ``best``, metres;
    for a negative best the region reaches ``(1 - region) |best|`` below it."""
    return best * region if best > 0 else best - (1.0 - region) * abs(best)


def _check_ordered(b: np.ndarray, shape: ConvexShape) -> None:
    path = float(np.linalg.norm(np.roll(b, -1, axis=0) - b, axis=1).sum())
    v = shape.vertices
    perim = float(np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum())
    if path > _ORDERED_PATH_RATIO * perim:
        raise ValueError(
            f"method='normals' needs a boundary cloud ordered along the outline (the K-curve "
            f"normals use each point's neighbours); this cloud's closed path is "
            f"{path / perim:.1f} times its hull's perimeter (at most {_ORDERED_PATH_RATIO:g} "
            "allowed). Order it (e.g. by angle about the centroid) or use method='lemma1'"
        )


class _Searched(NamedTuple):
    """The searched cloud of one :func:`plan_cage` call, as the objectives' choices read it."""

    shape: ConvexShape
    tables: tuple  # (V, OK, Xx, Xy, Tx, Ty): the (m, m) pair tables of PK.best_exp5
    cand: np.ndarray  # (m, 2) candidate finger centres, world frame, metres
    nrm: np.ndarray  # (m, 2) outward unit normals at the candidates
    Dm: np.ndarray  # (m, m) distances between the contact points, metres
    idx: np.ndarray  # (m,) indices of the searched points in the given cloud
    n: int  # points in the given cloud
    t0: float  # time.perf_counter() at the start of the call, seconds
    opts: dict  # method, region, balance, objective


def _plan_robust(
    searched: _Searched, best, closure, examined, clearance, sigma, seed, search=None
) -> CagePlan:
    """``objective="robust"``: seeds from the caging contact triplets, then the search."""
    shape, tables, cand, nrm, Dm, idx, n, t0, opts = searched
    from .robust_search import robust_search

    if closure > 0:
        thr = 0.5 * best if best > 0 else 1.5 * best
        _, _, _, size, stored = PK.best_in_region(*tables, Dm, thr, True, 4096)
    else:  # no caging contact triplet: random seeds only
        best, size, stored = float("nan"), 0, np.zeros((0, 3), dtype=np.int64)
    res = robust_search(
        shape,
        cand,
        nrm,
        np.asarray(stored),
        sigma=sigma,
        clearance=clearance,
        seed=seed,
        settings=search,
    )
    common = dict(
        margin=float(best),
        closure=int(closure),
        region_size=int(size),
        n_boundary=n,
        n_searched=len(idx),
        triplets_examined=int(examined),
        complete_margin=None,
        sigma=sigma,
        evaluations=res.evaluations,
        **opts,
    )
    if res.fingers is None:
        return CagePlan(
            None,
            None,
            chosen_margin=float("nan"),
            exp8=float("nan"),
            seconds=time.perf_counter() - t0,
            complete=False,
            evaluation=None,
            robustness=0.0,
            **common,
        )
    f = res.fingers
    ev = evaluate(shape, f)
    d = np.linalg.norm(f[[0, 0, 1]] - f[[1, 2, 2]], axis=1)
    v8 = float(d.min() if opts["balance"] == "max_min" else d.max())
    return CagePlan(
        f,
        None,
        chosen_margin=float(ev.margin),
        exp8=v8,
        seconds=time.perf_counter() - t0,
        complete=ev.complete,
        evaluation=ev,
        robustness=res.robustness,
        **common,
    )


def _best_complete_by_exp8(shape, trip, fingers, V, Dm, max_min, chunk: int = 256):
    """Best Exp. (8) among the triplets ``trip`` (m, 3) that are complete cages, or None.

    Candidates are checked in order of Exp. (8), then Exp. (5), a chunk at a time, so the
    search stops at the first chunk that holds a complete cage.
    """
    if len(trip) == 0:
        return None
    d = np.stack(
        [Dm[trip[:, 0], trip[:, 1]], Dm[trip[:, 0], trip[:, 2]], Dm[trip[:, 1], trip[:, 2]]], axis=1
    )
    v5 = np.min(
        np.stack(
            [V[trip[:, 0], trip[:, 1]], V[trip[:, 0], trip[:, 2]], V[trip[:, 1], trip[:, 2]]],
            axis=1,
        ),
        axis=1,
    )
    v8 = d.min(axis=1) if max_min else -d.max(axis=1)
    order = np.lexsort((-v5, -v8))
    for start in range(0, len(order), chunk):
        sel = order[start : start + chunk]
        comp = evaluate_batch(shape, fingers[trip[sel]]).complete
        if comp.any():
            k = sel[np.argmax(comp)]
            return trip[k], float(v5[k]), float(v8[k] if max_min else -v8[k])
    return None


def _best_complete(shape, V, trip, cand, limit, fallback):
    """Among the ``limit`` region triplets with the best Exp. (5) that are complete cages, the
    one with the largest (coarsely computed) actual breaking margin."""
    from .margin import complete_breaking_margin

    v5 = np.minimum(
        np.minimum(V[trip[:, 0], trip[:, 1]], V[trip[:, 0], trip[:, 2]]), V[trip[:, 1], trip[:, 2]]
    )
    top = trip[np.argsort(-v5, kind="stable")[:limit]]
    comp = evaluate_batch(shape, cand[top]).complete
    best, best_m = fallback, -1.0
    for t in top[comp]:
        m = complete_breaking_margin(shape, cand[t], n_directions=24, n_steps=12, bisections=12)
        if m > best_m:
            best, best_m = t, m
    return np.asarray(best), (best_m if best_m >= 0 else None)
