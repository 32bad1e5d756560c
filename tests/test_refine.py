"""``analytic.robust_search.refine_placements`` (the robust planner's local search, also the
checked agent's refinement) against the slow reference of ``tests/reference_robust.py``.

* every survivor's score is its reference robust success on the given draws (one
  ``analytic.evaluate`` per draw), survivors come best first, and the best never falls below the
  best starting placement (the search is elitist);
* a survivor is a starting placement or keeps the clearance to the object (the reference's
  point-to-polygon distance, minus the finger radius);
* ``rounds=0`` returns the starting placements, and the search is deterministic for its rng;
* a hand case: three fingers 0.6 mm off a triangle's edge midpoints gain robustness.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from reference_cage import ref_margin
from reference_robust import distance_to_polygon, reference_robust_success

from analytic import ConvexShape
from analytic.robust import finger_errors
from analytic.robust_search import clearance_lower_bound, push_clear, refine_placements
from analytic.shape import ARC_SEGMENTS_PER_TURN

R_M = 0.005  # (metres) disc finger radius


def _triangle_midpoint_fingers(shape: ConvexShape, off_m: float) -> np.ndarray:
    """(3, 2) world frame, metres: each edge midpoint of the CCW polygon ``shape`` moved
    ``finger_radius + off_m`` out along the edge normal (a 3-edge polygon only)."""
    v = shape.vertices
    e = np.roll(v, -1, axis=0) - v
    nrm = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1, keepdims=True)
    return v + 0.5 * e + (shape.finger_radius + off_m) * nrm


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    size=st.floats(0.04, 0.12),
    rounds=st.integers(1, 3),
    clearance=st.sampled_from([0.0, 0.0005]),
)
def test_survivors_are_scored_as_the_reference_and_the_best_never_falls(
    seed, size, rounds, clearance
):
    rng = np.random.default_rng(seed)
    # a random, not too thin triangle: corners 120 degrees apart, each moved up to 20 degrees
    ang = rng.uniform(0, 2 * np.pi) + np.array([0.0, 2.094, 4.189]) + rng.uniform(-0.35, 0.35, 3)
    shape = ConvexShape(0.5 * size * np.c_[np.cos(ang), np.sin(ang)], finger_radius=R_M)
    start = np.stack(
        [_triangle_midpoint_fingers(shape, off) for off in rng.uniform(0.0005, 0.004, 3)]
    )
    sigma = float(rng.uniform(0.0005, 0.002))
    eps = finger_errors(sigma, 16, np.random.default_rng([seed, 1]))

    def run():
        return refine_placements(
            shape,
            start,
            eps,
            np.random.default_rng(seed),
            step=2 * sigma,
            children=4,
            rounds=rounds,
            clearance=clearance,
        )

    ref = run()
    assert ref.fingers.shape == start.shape and ref.score.shape == (len(start),)
    want = [reference_robust_success(shape, f, sigma, eps=eps) for f in ref.fingers]
    np.testing.assert_array_equal(ref.score, want)
    assert np.all(np.diff(ref.score) <= 0)  # best first
    first = max(reference_robust_success(shape, f, sigma, eps=eps) for f in start)
    assert ref.score[0] >= first
    for f in ref.fingers:
        if any(np.array_equal(f, s) for s in start):
            continue
        gaps = [distance_to_polygon(shape.vertices, p) - R_M for p in f]
        assert min(gaps) >= clearance - 1e-9, (f.tolist(), gaps)
    np.testing.assert_array_equal(run().fingers, ref.fingers)  # deterministic for its rng


def test_no_rounds_returns_the_start_and_a_hand_case_gains():
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=R_M)
    f = _triangle_midpoint_fingers(tri, 0.0006)[None]  # 0.6 mm off every edge
    eps = finger_errors(0.001, 64, np.random.default_rng(0))
    same = refine_placements(tri, f, eps, np.random.default_rng(1), step=0.002, rounds=0)
    np.testing.assert_array_equal(same.fingers, f)
    before = reference_robust_success(tri, f[0], 0.001, eps=eps)
    assert same.score[0] == before and same.evaluations == 64
    # 0.6 mm off: a finger error of about a millimetre pushes a finger into the object
    assert before < 0.8
    ref = refine_placements(tri, f, eps, np.random.default_rng(1), step=0.002)
    assert ref.score[0] > before and ref.score[0] > 0.8
    assert ref.evaluations > 64


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), clearance=st.floats(0.0, 0.004))
def test_push_clear_moves_only_the_fingers_too_close_and_clears_them(seed, clearance):
    """push_clear against the reference point-to-polygon distance: afterwards every finger
    keeps the clearance to the disc-dilated object, up to the sagitta of the chords that
    stand for its rounded corners (``analytic.shape.ARC_SEGMENTS_PER_TURN``: 24 um for a
    5 mm finger), and exactly by the lower bound those chords give; a finger that already
    kept it is untouched."""
    rng = np.random.default_rng(seed)
    ang = rng.uniform(0, 2 * np.pi) + np.sort(rng.uniform(0, 2 * np.pi, 6))
    shape = ConvexShape(0.04 * np.c_[np.cos(ang), np.sin(ang)], finger_radius=R_M)
    fingers = shape.centroid + rng.uniform(-0.06, 0.06, size=(20, 3, 2))
    out = push_clear(shape, fingers, clearance)

    def gap(p):
        return distance_to_polygon(shape.vertices, p) - R_M

    sagitta = R_M * (1 - np.cos(np.pi / ARC_SEGMENTS_PER_TURN))
    assert clearance_lower_bound(shape, out).min() >= clearance - 1e-12
    for f, g in zip(fingers.reshape(-1, 2), out.reshape(-1, 2)):
        assert gap(g) >= clearance - sagitta - 1e-9, (f.tolist(), g.tolist(), gap(g))
        if gap(f) >= clearance + 1e-6:  # clear with room to spare: left alone
            np.testing.assert_array_equal(g, f)


def test_until_best_stops_once_the_best_holds_and_bad_until_is_rejected():
    """A start that already holds on every draw (1.5 mm off the edge midpoints, 0.2 mm of
    error) and one that never cages (the same fingers 0.3 m away): "best" stops at once,
    "all" goes on trying to lift the second."""
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=R_M)
    f = _triangle_midpoint_fingers(tri, 0.0015)
    start = np.stack([f, f + 0.3])
    eps = finger_errors(0.0002, 32, np.random.default_rng(0))
    assert [reference_robust_success(tri, f, 0.0002, eps=eps) for f in start] == [1.0, 0.0]
    runs = {
        until: refine_placements(
            tri, start, eps, np.random.default_rng(1), step=0.0004, rounds=3, until=until
        )
        for until in ("all", "best")
    }
    best, every = runs["best"], runs["all"]
    np.testing.assert_array_equal(best.fingers, start)  # stopped before the first round
    assert best.evaluations == 2 * 32 < every.evaluations
    np.testing.assert_array_equal(every.fingers[0], start[0])  # the best never changes hands
    with pytest.raises(ValueError, match="until"):
        refine_placements(tri, start, eps, np.random.default_rng(1), step=0.002, until="any")


def test_margin_rank_widens_equally_robust_survivors_every_round():
    """``rank="margin"`` with ``until="rounds"``: a start that already holds on every draw
    (2 mm off the edge midpoints, 0.2 mm of error) is not where it ends. Every round runs,
    survivors come by score and then by the reference Exp. (5) margin (``ref_margin``, the
    shapely reference), the best still holds on every draw and its margin is at least the
    start's (the ranking is elitist in both); with ``rank="score"`` it never moves."""
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=R_M)
    start = np.stack([_triangle_midpoint_fingers(tri, off) for off in (0.002, 0.003)])
    eps = finger_errors(0.0002, 32, np.random.default_rng(0))
    assert [reference_robust_success(tri, f, 0.0002, eps=eps) for f in start] == [1.0, 1.0]
    kw = dict(step=0.0008, children=6, rounds=3, until="rounds")
    wide = refine_placements(tri, start, eps, np.random.default_rng(1), rank="margin", **kw)
    same = refine_placements(tri, start, eps, np.random.default_rng(1), **kw)
    np.testing.assert_array_equal(same.fingers, start)  # nothing beats the start on score
    # ranked by score alone, no child can rank before a start that holds on every draw: the
    # race scores none of them (the start's 2 x 32 draws only); by margin, the wider ones race
    assert same.evaluations == 2 * 32 < wide.evaluations - 2  # (the start's two margins)
    want = [reference_robust_success(tri, f, 0.0002, eps=eps) for f in wide.fingers]
    np.testing.assert_array_equal(wide.score, want)
    assert wide.score[0] == 1.0
    margins = [ref_margin(tri.vertices, f, R_M) for f in wide.fingers]
    start_margin = max(ref_margin(tri.vertices, f, R_M) for f in start)
    assert margins[0] > start_margin + 1e-4
    for k in range(len(margins) - 1):  # by score, then by margin
        assert wide.score[k] > wide.score[k + 1] or margins[k] >= margins[k + 1] - 1e-6
    with pytest.raises(ValueError, match="rank"):
        refine_placements(tri, start, eps, np.random.default_rng(1), step=0.002, rank="width")


def test_survivors_come_best_first_even_when_no_round_runs():
    """The regression the hypothesis test above found: a start given worst first comes back
    best first when the search stops before its first round (``until="best"`` with a start
    that holds, ``rounds=0``) or when every child is dropped (a clearance no child keeps),
    by score and, with ``rank="margin"``, then by the reference margin."""
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=R_M)
    eps = finger_errors(0.0002, 32, np.random.default_rng(0))
    hold = np.stack([_triangle_midpoint_fingers(tri, off) for off in (0.002, 0.003)])
    start = np.concatenate([hold[:1] + 0.3, hold])  # a non-cage first, then two that hold
    want = [reference_robust_success(tri, f, 0.0002, eps=eps) for f in start]
    assert want == [0.0, 1.0, 1.0]
    rng = np.random.default_rng
    for kw in (dict(until="best"), dict(rounds=0), dict(clearance=1.0, until="all")):
        for rank in ("score", "margin"):
            r = refine_placements(tri, start, eps, rng(1), step=0.0004, rank=rank, **kw)
            assert r.score.tolist() == [1.0, 1.0, 0.0], (kw, rank)
            np.testing.assert_array_equal(r.fingers[2], start[0])
            if rank == "score":  # stable: the holding two in their given order
                np.testing.assert_array_equal(r.fingers[:2], start[1:])
            else:  # the wider of the two first
                m = [ref_margin(tri.vertices, f, R_M) for f in r.fingers[:2]]
                assert m[0] >= m[1]


def test_bad_input_gets_a_clear_error():
    """NaN or misshapen fingers and draws, empty starts, bad steps and counts: ValueError
    naming the argument, before any evaluation."""
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=R_M)
    f = _triangle_midpoint_fingers(tri, 0.001)[None]
    eps = finger_errors(0.001, 8, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for kwargs, match in (
        (dict(fingers=f * np.nan), "NaN"),
        (dict(fingers=f[0, :2]), r"\(K, 3, 2\)"),
        (dict(fingers=f[:0]), "at least one placement"),
        (dict(eps=eps[:, :2]), "errors"),
        (dict(eps=eps * np.inf), "errors"),
        (dict(step=-0.001), "step"),
        (dict(step=float("nan")), "step"),
        (dict(children=0), "children"),
        (dict(rounds=-1), "rounds"),
        (dict(keep=0), "keep"),
        (dict(clearance=float("nan")), "clearance"),
        (dict(shrink=0.0), "shrink"),
        (dict(shape=tri.vertices), "ConvexShape"),
    ):
        args = {**dict(shape=tri, fingers=f, eps=eps, step=0.002), **kwargs}
        with pytest.raises(ValueError, match=match):
            refine_placements(args.pop("shape"), args.pop("fingers"), args.pop("eps"), rng, **args)
    for fingers, clearance, iters, match in (
        (f * np.nan, 0.001, 4, "NaN"),
        (f[0], 0.001, 4, r"\(K, 3, 2\)"),
        (f, -0.001, 4, "clearance"),
        (f, float("nan"), 4, "clearance"),
        (f, 0.001, 0, "iters"),
    ):
        with pytest.raises(ValueError, match=match):
            push_clear(tri, fingers, clearance, iters)


def _reference_refine(shape, fingers, eps, rng, *, step, children, rounds, until, rank):
    """The elitist search written out plainly: every child scored on every draw (one
    ``complete_verdicts`` call per child), survivors ranked by score (then margin); a round
    whose children are all too close to the object leaves the survivors in their order."""
    from analytic.evaluator import complete_verdicts

    def score_of(f):
        return complete_verdicts(shape, f[None] + eps).mean()

    def margin_of(f):
        return complete_verdicts(shape, f[None], with_margin=True)[1][0]

    keyed = rank == "margin"
    pop = [np.array(f) for f in fingers]
    sc = [score_of(f) for f in pop]
    mg = [margin_of(f) for f in pop] if keyed else [0.0] * len(pop)
    if keyed:
        order = sorted(range(len(pop)), key=lambda i: (-sc[i], -mg[i]))
        pop, sc, mg = [pop[i] for i in order], [sc[i] for i in order], [mg[i] for i in order]
    keep = len(pop)
    for _ in range(rounds):
        if until != "rounds" and (min(sc) if until == "all" else max(sc)) >= 1.0:
            break
        kids = np.repeat(np.array(pop), children, axis=0)
        kids = kids + rng.normal(0.0, step, size=kids.shape)
        kids = kids[[min(clearance_lower_bound(shape, k[None])[0]) >= -1e-9 for k in kids]]
        if not len(kids):  # every child dropped: the survivors stay as they are, unranked
            step *= 0.6
            continue
        allp = pop + list(kids)
        alls = sc + [score_of(f) for f in kids]
        allm = mg + ([margin_of(f) for f in kids] if keyed else [0.0] * len(kids))
        keys = [(-a, -m) if keyed else (-a,) for a, m in zip(alls, allm, strict=True)]
        order = sorted(range(len(allp)), key=keys.__getitem__)[:keep]  # stable: parents first
        pop, sc, mg = [allp[i] for i in order], [alls[i] for i in order], [allm[i] for i in order]
        step *= 0.6
    # best first, also when no round ran (stable: the given order on ties)
    order = sorted(range(len(pop)), key=lambda i: (-sc[i], -mg[i]) if keyed else (-sc[i],))
    return np.array([pop[i] for i in order]), np.array([sc[i] for i in order])


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@example(seed=3, until="best", rank="score", draws=8)  # no round runs: the start, best first
@example(seed=198588, until="all", rank="score", draws=8)  # round 1 drops every child
@given(
    seed=st.integers(0, 2**31 - 1),
    until=st.sampled_from(["all", "best", "rounds"]),
    rank=st.sampled_from(["score", "margin"]),
    draws=st.sampled_from([8, 16, 40]),
)
def test_children_stopped_early_change_nothing(seed, until, rank, draws):
    """The refinement stops scoring a child once it cannot reach the worst survivor's score;
    the survivors and their scores are those of the search that scores every child on every
    draw, and it makes fewer evaluations than that search's count."""
    rng = np.random.default_rng(seed)
    ang = rng.uniform(0, 2 * np.pi) + np.array([0.0, 2.094, 4.189]) + rng.uniform(-0.35, 0.35, 3)
    shape = ConvexShape(0.04 * np.c_[np.cos(ang), np.sin(ang)], finger_radius=R_M)
    start = np.stack(
        [_triangle_midpoint_fingers(shape, off) for off in rng.uniform(0.0003, 0.003, 3)]
    )
    eps = finger_errors(0.001, draws, np.random.default_rng([seed, 2]))
    kw = dict(step=0.002, children=4, rounds=3, until=until, rank=rank)
    got = refine_placements(shape, start, eps, np.random.default_rng(seed), **kw)
    want_f, want_s = _reference_refine(shape, start, eps, np.random.default_rng(seed), **kw)
    np.testing.assert_array_equal(got.fingers, want_f)
    np.testing.assert_array_equal(got.score, want_s)
    full = len(start) * draws * (1 + 3 * 4) + (len(start) * (1 + 3 * 4) if rank == "margin" else 0)
    assert got.evaluations <= full


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), stop=st.integers(0, 20))
def test_complete_counts_stop_at_the_failure_past_the_bound(seed, stop):
    """``complete_counts`` against the verdicts of every draw: without a bound it counts them
    all; with one, it stops at the draw whose failure passes it, having counted exactly the
    verdicts before."""
    from analytic.evaluator import complete_counts, complete_verdicts

    rng = np.random.default_rng(seed)
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=R_M)
    f = np.stack([_triangle_midpoint_fingers(tri, off) for off in rng.uniform(0, 0.003, 4)])
    eps = finger_errors(0.0015, 24, rng)
    ok = np.stack([complete_verdicts(tri, p[None] + eps) for p in f])  # (4, 24)
    comp, used = complete_counts(tri, f, eps)
    np.testing.assert_array_equal(comp, ok.sum(axis=1))
    np.testing.assert_array_equal(used, 24)
    comp, used = complete_counts(tri, f, eps, stop_fails=stop)
    for k in range(len(f)):
        fails = np.cumsum(~ok[k])
        past = np.flatnonzero(fails > stop)
        n = past[0] + 1 if len(past) else 24
        assert used[k] == n and comp[k] == ok[k, :n].sum()


def _plain_race(counts, margins, kid_counts, kid_margins, keep):
    """The best ``keep`` of the entries ``(counts, margins)`` (already ranked) and the children
    ``(kid_counts, kid_margins)``, every child scored: ranked by more complete draws, then the
    larger margin (nan last), then the earlier (entries first): the children among them."""

    def key(i):
        c, m = (
            (counts[i], margins[i])
            if i < len(counts)
            else (
                kid_counts[i - len(counts)],
                kid_margins[i - len(counts)],
            )
        )
        return (-c, np.isnan(m), 0.0 if np.isnan(m) else -m, i)

    best = sorted(range(len(counts) + len(kid_counts)), key=key)[:keep]
    return sorted(i - len(counts) for i in best if i >= len(counts))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    keep=st.integers(1, 7),
    parents=st.integers(0, 5),
    margins=st.sampled_from(["none", "coarse", "nan"]),
    shuffle=st.booleans(),
)
def test_race_enters_the_children_that_scoring_all_would_keep(
    seed, keep, parents, margins, shuffle
):
    """``race_counts`` against every child scored on every draw and a plain sort: the
    children among the best ``keep`` are entered, with their exact counts, whatever order the
    children and the draws are raced in (by count alone and in order, exactly those that beat
    the ``keep``-th best before them); ties of counts and margins (margins on a
    coarse grid, some nan) go to the entries, then to the earlier child; the failures tallied
    per draw are the failures the children met."""
    from analytic.evaluator import complete_counts, race_counts

    rng = np.random.default_rng(seed)
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=R_M)
    kids = np.stack([_triangle_midpoint_fingers(tri, off) for off in rng.uniform(0, 0.003, 8)])
    eps = finger_errors(0.0015, 16, rng)
    exact, _ = complete_counts(tri, kids, eps)
    km = {"none": None, "coarse": rng.integers(0, 3, 8) * 1e-3}.get(margins)
    if margins == "nan":
        km = np.where(rng.random(8) < 0.3, np.nan, rng.integers(0, 3, 8) * 1e-3)
    tc = np.sort(rng.integers(0, 17, parents))[::-1]  # entries ranked by count (ties: margin)
    tm = None
    if km is not None:
        tm = rng.integers(0, 3, parents) * 1e-3
        order = np.lexsort((-tm, -tc))
        tc, tm = tc[order], tm[order]
    first = rng.permutation(8) if shuffle else None
    draws = rng.permutation(16) if shuffle else None
    race = race_counts(
        tri, kids, eps, keep, tc, top_margins=tm, margins=km, order=first, draw_order=draws
    )
    plain_m = np.full(8, np.nan) if km is None else km
    want = _plain_race(
        tc[:keep],
        np.full(len(tc), np.nan)[:keep] if tm is None else tm[:keep],
        exact,
        plain_m,
        keep,
    )
    assert set(want) <= set(np.flatnonzero(race.entered))  # (a later child may push one out)
    np.testing.assert_array_equal(race.complete[race.entered], exact[race.entered])
    if first is None and km is None and len(tc) >= keep:  # by count alone, in order: the
        # entrants are the children that beat the keep-th best before them, entries included
        for k in range(8):
            before = np.sort(np.r_[tc[:keep], exact[:k][race.entered[:k]]])[::-1][keep - 1]
            assert race.entered[k] == (exact[k] > before)
    assert (race.used <= 16).all() and race.fails.sum() == (race.used - race.complete).sum()


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_exp5_margins_are_the_verdicts_margins(seed):
    """``exp5_margins`` (the refinement's ranking key, without the rotation test) is the
    margin column of ``complete_verdicts(with_margin=True)``, number for number, on
    placements inside, touching and off a random triangle."""
    from analytic.evaluator import complete_verdicts, exp5_margins

    rng = np.random.default_rng(seed)
    ang = rng.uniform(0, 2 * np.pi) + np.array([0.0, 2.094, 4.189]) + rng.uniform(-0.35, 0.35, 3)
    shape = ConvexShape(0.04 * np.c_[np.cos(ang), np.sin(ang)], finger_radius=R_M)
    f = np.stack([_triangle_midpoint_fingers(shape, off) for off in rng.uniform(-0.004, 0.01, 12)])
    f = f + rng.normal(0.0, 0.002, f.shape)
    np.testing.assert_array_equal(
        exp5_margins(shape, f), complete_verdicts(shape, f, with_margin=True)[1]
    )


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), keep=st.integers(1, 9), coarse=st.booleans())
def test_the_planners_screening_by_race_is_the_plain_sort(seed, keep, coarse):
    """The robust planner's screening and final choice (``_best_by_race``): the ``keep``
    best of a pool by complete fraction, then margin, then index, best first, with their
    fractions, exactly as a stable sort of every placement's full score gives them (margins
    on a coarse grid so that ties happen), for fewer evaluations than scoring them all."""
    from analytic.evaluator import complete_counts
    from analytic.robust_search import _best_by_race

    rng = np.random.default_rng(seed)
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=R_M)
    pool = np.stack([_triangle_midpoint_fingers(tri, off) for off in rng.uniform(0, 0.004, 12)])
    pool = pool + rng.normal(0.0, 0.0005, pool.shape)
    eps = finger_errors(0.0015, 24, rng)
    full, _ = complete_counts(tri, pool, eps)
    margin = rng.integers(0, 3, 12) * 1e-3 if coarse else rng.uniform(0, 0.01, 12)
    for m in (margin, None):
        key = np.zeros(12) if m is None else m
        want = np.lexsort((-key, -full))[:keep]
        top, score, used = _best_by_race(tri, pool, eps, keep, m)
        np.testing.assert_array_equal(top, want)
        np.testing.assert_array_equal(score, full[want] / 24)
        assert used <= 12 * 24


@pytest.mark.parametrize("keep", [0, -1, 1.5, True])
def test_race_asks_for_at_least_one_place(keep):
    # the kernel reads the keep-th place: no place to race for is a clear error, not a read
    # past the end of its table
    from analytic.evaluator import race_counts

    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=0.005)
    f = np.array([[[0.05, -0.0065], [0.0835, 0.0465], [0.0165, 0.0465]]])
    with pytest.raises(ValueError, match="keep must be an integer >= 1"):
        race_counts(tri, f, np.zeros((4, 3, 2)), keep)
