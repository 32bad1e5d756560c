"""The robust planner's search: placements that stay complete cages under finger error.

Used by :func:`analytic.planner.plan_cage` with ``objective="robust"``. The space searched is
the continuous space of placements (three finger centres, six numbers), not the contact
triplets of the paper's planner, because the cages that tolerate millimetres of error stand
off the object:

1. **Seeds.** Caging contact triplets from the planner's exhaustive pass (Lemma 1 or the
   normals), each pushed outward along the boundary normals by ``0, 1, 2, 4`` times ``sigma``;
   and random triplets of boundary points, each finger pushed out by a uniform
   ``[0, 6 sigma]``. Every offset is on top of ``clearance``. Seeds that are not complete cages
   at their nominal position, or that come closer than ``clearance`` to the object, are
   dropped.
2. **Screening.** The survivors are ranked by robust success on 32 common draws (raced, the
   widest first: a placement stops at the failure that shows it cannot enter the best 8).
3. **Refinement.** An elitist evolution strategy (a cross-entropy-style local search) on robust
   success with 64 common draws: each of the 8 elites spawns 8 Gaussian perturbations
   (step ``2 sigma``, shrinking by 0.6 per round, 4 rounds), and the best 8 of parents and
   children survive; it stops early once every elite holds on every draw. A child stops
   being scored at the draw whose failure shows it cannot rank among the best of the
   parents and the children before it (``analytic.evaluator.race_counts``): the survivors
   are those of scoring every child on every draw, for fewer evaluations.
4. **Choice.** The 4 best that are complete cages at their nominal position are re-scored on
   256 new draws (raced for the first place); the best of them is returned, with its
   robustness estimated on another 256 fresh draws (no selection bias).

All randomness comes from ``numpy.random.default_rng([seed, k])`` streams, so a plan is
deterministic for a seed. Cost: about 5,000 evaluations of the exact complete-cage test
(median, on the default test catalogue's first 100 objects); see
``experiments/bench_planner.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .checks import as_fingers, check_count, check_metres, check_number, check_seed
from .evaluator import complete_verdicts, exp5_margins, unchecked_race_counts
from .geometry import as_points
from .robust import check_errors, check_sigma, complete_fraction, finger_errors
from .shape import ConvexShape, check_shape

__all__ = [
    "REFINE_RANKS",
    "REFINE_UNTILS",
    "Refined",
    "RobustSearchResult",
    "SearchSettings",
    "clearance_lower_bound",
    "push_clear",
    "refine_placements",
    "robust_search",
]


#: :func:`refine_placements`' stopping rules (``until``) and survivor rankings (``rank``).
REFINE_UNTILS = ("all", "best", "rounds")
REFINE_RANKS = ("score", "margin")


@dataclass(frozen=True)
class SearchSettings:
    """Sizes of the robust search (the defaults meet the planner's 0.5 s budget)."""

    contact_seeds: int = 96  # contact triplets taken, each at 4 offsets
    random_seeds: int = 256
    screen: int = 160  # seeds screened (at most)
    screen_samples: int = 32
    elites: int = 8
    children: int = 8  # per elite and round
    rounds: int = 4
    search_samples: int = 64
    final_candidates: int = 4
    final_samples: int = 256
    step_sigmas: float = 2.0
    shrink: float = 0.6

    def __post_init__(self) -> None:
        """ValueError for a size that is not an integer (>= 1; >= 0 for the seeds and the
        rounds, though one kind of seed is needed), a ``step_sigmas`` that is not a finite
        number > 0, or a ``shrink`` outside (0, 1].

        >>> SearchSettings(final_candidates=0)
        Traceback (most recent call last):
        ...
        ValueError: SearchSettings.final_candidates must be an integer >= 1, got 0
        """
        for name in ("contact_seeds", "random_seeds", "rounds"):
            check_count(f"SearchSettings.{name}", getattr(self, name), 0)
        for name in (
            "screen",
            "screen_samples",
            "elites",
            "children",
            "search_samples",
            "final_candidates",
            "final_samples",
        ):
            check_count(f"SearchSettings.{name}", getattr(self, name), 1)
        if self.contact_seeds == 0 and self.random_seeds == 0:
            raise ValueError("SearchSettings needs contact_seeds or random_seeds >= 1: no seeds")
        check_number("SearchSettings.step_sigmas", self.step_sigmas, low=0.0)
        check_number("SearchSettings.shrink", self.shrink, low=0.0, high=1.0)


@dataclass(frozen=True)
class RobustSearchResult:
    """Outcome of :func:`robust_search`.

    Attributes
    ----------
    fingers : (3, 2) ndarray or None
        World frame, metres; None when no seed was a complete cage.
    robustness : float
        Robust success at ``sigma`` on fresh draws (``final_samples`` of them); 0 when None.
    search_robustness : float
        The same on the draws the choice was made with (biased upward).
    seeds_complete : int
        Seeds that were complete cages at their nominal position.
    evaluations : int
        Placements given to the exact evaluator.
    """

    fingers: np.ndarray | None
    robustness: float
    search_robustness: float
    seeds_complete: int
    evaluations: int


def clearance_lower_bound(shape: ConvexShape, fingers: np.ndarray) -> np.ndarray:
    """A lower bound on each finger's distance to the object ``(K, 3)``, metres.

    The distance is from the finger's centre to the object dilated by the finger radius (so it
    is the gap between the disc finger and the object), bounded below by the largest violated
    edge constraint ``max_k (n_k . p - h_k)``; negative inside.
    """
    return _edge_gaps(shape, fingers).max(axis=-1)


def _edge_gaps(shape: ConvexShape, fingers: np.ndarray) -> np.ndarray:
    """``(K, 3, edges)`` metres: each finger's signed gap ``n_k . p - h_k`` to every edge line
    of the object dilated by the finger radius (local frame; the largest is
    :func:`clearance_lower_bound`, and its edge the one :func:`push_clear` pushes along)."""
    t = shape._kernel_tables
    local = np.asarray(fingers, dtype=float) - shape.centroid  # (K, 3, 2)
    return local @ t.eval_normals.T - t.eval_offsets


def push_clear(shape: ConvexShape, fingers: np.ndarray, clearance: float, iters: int = 4):
    """``fingers (K, 3, 2)`` (world frame, metres) with every finger closer than ``clearance``
    to the object moved out to it: along the outward normal of its most violated edge of the
    dilated object (:func:`clearance_lower_bound`'s constraints), ``iters`` times (a finger
    near a corner can need two moves). Fingers already clear stay where they are. ValueError
    for fingers that are not a finite ``(K, 3, 2)`` array, a negative or non-finite
    ``clearance``, or ``iters < 1``.

    >>> import numpy as np
    >>> from analytic import ConvexShape
    >>> sq = ConvexShape([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]], finger_radius=0.005)
    >>> f = np.array([[[0.05, 0.0], [0.05, 0.2], [0.12, 0.05]]])  # the first inside
    >>> push_clear(sq, f, 0.001)[0].round(4).tolist()
    [[0.05, -0.006], [0.05, 0.2], [0.12, 0.05]]
    """
    shape = check_shape(shape)
    f = as_fingers(fingers, batch=True)
    c = check_metres("clearance", clearance)
    iters = check_count("iters", iters, 1)
    n = shape._kernel_tables.eval_normals  # dilated object's edge normals, local frame
    for _ in range(iters):
        gap = _edge_gaps(shape, f)  # (K, 3, edges)
        k = gap.argmax(axis=-1)
        need = np.clip(c - gap.max(axis=-1), 0.0, None)  # (K, 3) metres
        if not need.any():
            break
        f = f + need[..., None] * n[k]
    return f


def robust_search(
    shape: ConvexShape,
    cand: np.ndarray,
    nrm: np.ndarray,
    contact_triplets: np.ndarray,
    *,
    sigma: float,
    clearance: float = 0.0,
    seed: int = 0,
    settings: SearchSettings | None = None,
) -> RobustSearchResult:
    """Search placements for the largest robust success at ``sigma``.

    Parameters
    ----------
    shape : ConvexShape
        The object with its finger radius.
    cand, nrm : (m, 2) ndarray
        Contact positions of the finger centres on the boundary cloud (world frame, metres) and
        the outward unit normals there.
    contact_triplets : (t, 3) int ndarray
        Caging triplets of indices into ``cand`` (may be empty).
    sigma : float
        Finger error, metres per axis.
    clearance : float
        Every finger keeps at least this gap to the object (metres).
    seed : int >= 0
        Seeds the search's random streams.
    settings : SearchSettings or None
        The search's sizes (default ``SearchSettings()``).

    ValueError for a ``shape`` that is not a :class:`ConvexShape`, ``cand`` and ``nrm`` that
    are not finite ``(m, 2)`` arrays, ``contact_triplets`` that are not integers in ``[0,
    m)`` of shape ``(t, 3)``, or a bad ``sigma``, ``clearance``, ``seed`` or ``settings``.
    """
    shape = check_shape(shape)
    sigma = check_sigma(sigma)
    clearance = check_metres("clearance", clearance)
    seed = check_seed("seed", seed)
    st = SearchSettings() if settings is None else settings
    if not isinstance(st, SearchSettings):
        raise ValueError(f"settings must be a SearchSettings or None, got {type(st).__name__}")
    cand, nrm = (as_points(a, name, min_points=0) for name, a in (("cand", cand), ("nrm", nrm)))
    m = len(cand)
    if nrm.shape != cand.shape:
        raise ValueError(f"nrm must match cand's shape {cand.shape}, got {nrm.shape}")
    tri = np.asarray(contact_triplets)
    if tri.size == 0:
        tri = np.zeros((0, 3), dtype=np.int64)
    if tri.ndim != 2 or tri.shape[1] != 3 or tri.dtype.kind not in "iu":
        raise ValueError(
            f"contact_triplets must be a (t, 3) integer array, got {tri.dtype} {tri.shape}"
        )
    if len(tri) and (tri.min() < 0 or tri.max() >= m):
        raise ValueError(
            f"contact_triplets must index cand's {m} points, got {tri.min()}..{tri.max()}"
        )
    contact_triplets = tri
    rng = np.random.default_rng([seed, 1])
    evals = 0

    seeds = []
    if len(contact_triplets):
        pick = contact_triplets[rng.permutation(len(contact_triplets))[: st.contact_seeds]]
        for k in (0.0, 1.0, 2.0, 4.0):
            off = clearance + k * sigma
            seeds.append(cand[pick] + off * nrm[pick])
    if m >= 3 and st.random_seeds:
        idx = np.sort(np.argsort(rng.random((st.random_seeds, m)), axis=1)[:, :3], axis=1)
        off = clearance + rng.uniform(0.0, 6.0 * sigma, size=(st.random_seeds, 3, 1))
        seeds.append(cand[idx] + off * nrm[idx])
    if not seeds:
        return RobustSearchResult(None, 0.0, 0.0, 0, 0)
    pool = np.concatenate(seeds)
    pool = pool[_clear(shape, pool, clearance)]
    comp, margin = complete_verdicts(shape, pool, with_margin=True)
    evals += len(pool)
    pool, margin = pool[comp], margin[comp]
    n_complete = len(pool)
    if n_complete == 0:
        return RobustSearchResult(None, 0.0, 0.0, 0, evals)

    # screening on a few common draws
    if n_complete > st.screen:
        sel = rng.permutation(n_complete)[: st.screen]
        pool, margin = pool[sel], margin[sel]
    eps = finger_errors(sigma, st.screen_samples, np.random.default_rng([seed, 2]))
    top, _, used = _best_by_race(shape, pool, eps, st.elites, margin)
    evals += used
    pop = pool[top]

    # refinement: elitist evolution strategy on common draws
    eps = finger_errors(sigma, st.search_samples, np.random.default_rng([seed, 3]))
    ref = refine_placements(
        shape,
        pop,
        eps,
        rng,
        step=st.step_sigmas * sigma,
        children=st.children,
        rounds=st.rounds,
        shrink=st.shrink,
        clearance=clearance,
        keep=st.elites,
    )
    pop, evals = ref.fingers, evals + ref.evaluations

    # choice on new draws, estimate on fresh ones; only placements that are complete cages at
    # their nominal position (a child that is not, but cages under a few of the draws, can
    # outrank weak elites)
    final = pop[complete_verdicts(shape, pop)][: st.final_candidates]
    evals += len(pop)
    if len(final) == 0:
        return RobustSearchResult(None, 0.0, 0.0, n_complete, evals)
    eps = finger_errors(sigma, st.final_samples, np.random.default_rng([seed, 4]))
    (k,), (fk,), used = _best_by_race(shape, final, eps, 1)  # the first of the most robust
    evals += used
    eps = finger_errors(sigma, st.final_samples, np.random.default_rng([seed, 5]))
    fresh = float(complete_fraction(shape, final[k : k + 1], eps)[0])
    evals += len(eps)
    return RobustSearchResult(final[k].copy(), fresh, float(fk), n_complete, evals)


class Refined(NamedTuple):
    """Outcome of :func:`refine_placements`: the surviving ``fingers (E, 3, 2)`` (world frame,
    metres, best first), their ``score (E,)`` (complete fraction on the given draws) and the
    ``evaluations`` of the exact test it made."""

    fingers: np.ndarray
    score: np.ndarray
    evaluations: int


def refine_placements(
    shape: ConvexShape,
    fingers: np.ndarray,
    eps: np.ndarray,
    rng: np.random.Generator,
    *,
    step: float,
    children: int = 8,
    rounds: int = 4,
    shrink: float = 0.6,
    clearance: float = 0.0,
    keep: int | None = None,
    until: str = "all",
    rank: str = "score",
) -> Refined:
    """Elitist evolution strategy on robust success: stage 3 of :func:`robust_search`.

    The ``E`` placements ``fingers (E, 3, 2)`` (world frame, metres) are scored on the common
    draws ``eps (S, 3, 2)`` (metres, :func:`analytic.robust.finger_errors`). Each round, every
    survivor spawns ``children`` copies moved by Gaussian steps of ``step`` metres per
    coordinate (the step shrinks by ``shrink`` a round); children closer than ``clearance``
    to the object are dropped, and the best ``keep`` (default ``E``) of parents and children
    survive (parents win ties, so the best score never falls); the children race in order
    for those places (:func:`analytic.evaluator.race_counts`): one whose failures show that
    it cannot rank among the best ``keep`` of the parents and the children before it is not
    scored on the remaining draws, nor at all where no score could (the survivors and their
    scores do not change; ``evaluations`` counts the draws evaluated). ``rank="margin"``
    ranks them by
    score and then, among equal scores, by the larger Exp. (5) margin at the nominal position
    (:func:`analytic.evaluator.exp5_margins`; one more evaluation per placement, the
    start's and every child's), so that the
    equally robust survivors drift towards wider cages; ``"score"`` (the default) by score
    alone. Stops early once every survivor holds on every draw (``until="all"``), or once the
    best does (``until="best"``, for a caller that keeps only the best); ``until="rounds"``
    runs every round (with ``rank="margin"``, the rounds after the survivors hold widen them).
    ValueError for fingers or draws that are not finite ``(E >= 1, 3, 2)`` / ``(S >= 1, 3,
    2)`` arrays, a ``step`` that is not a finite number > 0, a negative ``clearance``,
    ``children`` or ``keep`` < 1, ``rounds`` < 0, ``shrink`` outside (0, 1], or an unknown
    ``until`` or ``rank``.

    >>> import numpy as np
    >>> from analytic import ConvexShape
    >>> from analytic.robust import finger_errors
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=0.005)
    >>> f = np.array([[[0.05, -0.0056], [0.0829, 0.0462], [0.0171, 0.0462]]])  # 0.6 mm off
    >>> eps = finger_errors(0.001, 64, np.random.default_rng(0))
    >>> r = refine_placements(tri, f, eps, np.random.default_rng(1), step=0.002)
    >>> bool(r.score[0] > 0.8), r.fingers.shape
    (True, (1, 3, 2))
    """
    if until not in REFINE_UNTILS:
        raise ValueError(f"until must be one of {REFINE_UNTILS}, got {until!r}")
    if rank not in REFINE_RANKS:
        raise ValueError(f"rank must be one of {REFINE_RANKS}, got {rank!r}")
    shape = check_shape(shape)
    pop = as_fingers(fingers, batch=True)
    if len(pop) == 0:
        raise ValueError("refine_placements needs at least one placement, got fingers (0, 3, 2)")
    eps = check_errors(eps)
    step = check_metres("step", step, positive=True)
    clearance = check_metres("clearance", clearance)
    children = check_count("children", children, 1)
    rounds = check_count("rounds", rounds, 0)
    keep = len(pop) if keep is None else check_count("keep", keep, 1)
    shrink = check_number("shrink", shrink, low=0.0, high=1.0)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    # the start scored on every draw (none is raced out: the places are not yet full), its
    # failures tallied per draw so that the children meet the hardest draws first
    start = unchecked_race_counts(shape, pop, eps, len(pop))  # its inputs checked above
    s = len(eps)
    count, tally = start.complete, start.fails  # (E,) complete draws of each survivor
    evals = len(pop) * len(eps)
    by_margin = rank == "margin"
    if by_margin:  # (E,) metres, the nominal Exp. (5) margin
        margin = exp5_margins(shape, pop)
        evals += len(pop)
        order = np.lexsort((-margin, -count))  # stable: the given order on full ties
        pop, count, margin = pop[order], count[order], margin[order]
    for _ in range(rounds):
        if until != "rounds" and (count.min() if until == "all" else count.max()) >= s:
            break
        kids = np.repeat(pop, children, axis=0)
        kids = kids + rng.normal(0.0, step, size=kids.shape)
        kids = kids[_clear(shape, kids, clearance)]
        if len(kids):
            km = exp5_margins(shape, kids) if by_margin else None
            kc, used = _race(
                shape, kids, eps, count, keep, tally, *((margin, km) if by_margin else ())
            )
            evals += used + (len(kids) if by_margin else 0)
            allp = np.concatenate([pop, kids])
            allc = np.concatenate([count, kc])
            if by_margin:
                allm = np.concatenate([margin, km])
                order = np.lexsort((-allm, -allc))[:keep]  # stable: parents win full ties
                margin = allm[order]
            else:
                order = np.argsort(-allc, kind="stable")[:keep]  # parents win ties
            pop, count = allp[order], allc[order]
        step *= shrink
    # best first even when no round ran or every child was dropped (stable: a no-op otherwise)
    order = np.lexsort((-margin, -count)) if by_margin else np.argsort(-count, kind="stable")
    return Refined(pop[order], count[order] / s, evals)


def _best_by_race(shape, pool, eps, keep, margin=None):
    """The ``keep`` best of ``pool (K, 3, 2)`` (world frame, metres) by complete fraction on
    the draws ``eps (S, 3, 2)``, then (with ``margin (K,)``) the larger margin, then the
    earlier: ``(indices best first, their fractions, evaluations)``, as sorting every
    placement's exact fraction gives them; the others race out early
    (:func:`race_counts`, the widest first)."""
    first = None if margin is None else np.argsort(-margin, kind="stable")
    race = unchecked_race_counts(shape, pool, eps, keep, margins=margin, order=first)
    cand = np.flatnonzero(race.entered)  # every one of the best keep is among them
    m = np.full(len(cand), np.nan) if margin is None else margin[cand]
    top = cand[np.lexsort((-m, -race.complete[cand]))[:keep]]  # stable: the earlier first
    return top, race.complete[top] / len(eps), int(race.used.sum())


def _race(shape, kids, eps, counts, keep, tally, margin=None, kid_margin=None):
    """Complete counts ``(K,)`` of the children ``kids (K, 3, 2)`` on the draws ``eps (S, 3,
    2)`` and the evaluations made, racing them for the best ``keep`` beside the parents'
    ``counts`` (with ``margin`` and ``kid_margin``, ranked by count then margin, the widest
    raced first; by count alone, in order, without): exact for every child that enters them
    (:func:`race_counts`), -1 for
    the others, which stop at the failure that shows they cannot, or, where no score could
    (``rank="margin"``: a child no wider than the ``keep``-th survivor when it already holds
    on every draw), are not scored at all. The draws are taken most failed first by the
    failures ``tally (S,)`` (int, updated in place with this race's). The survivors, their
    scores and the random stream are those of the full evaluation."""
    m = np.full(len(counts), np.nan) if margin is None else margin
    order = np.lexsort((-m, -counts))  # the parents best first, as the survivors are ranked
    # by margin, the widest children race first: they fill the places soonest
    first = None if kid_margin is None else np.argsort(-kid_margin, kind="stable")
    hardest = np.argsort(-tally, kind="stable")
    race = unchecked_race_counts(  # every array built here: no checks to pay each round
        shape,
        kids,
        eps,
        keep,
        counts[order],
        top_margins=m[order],
        margins=kid_margin,
        order=first,
        draw_order=hardest,
    )
    tally += race.fails
    return np.where(race.entered, race.complete, -1), int(race.used.sum())


def _clear(shape: ConvexShape, fingers: np.ndarray, clearance: float) -> np.ndarray:
    """(K,) True where every finger keeps ``clearance`` (a contact counts as 0)."""
    return clearance_lower_bound(shape, fingers).min(axis=1) >= clearance - 1e-9
