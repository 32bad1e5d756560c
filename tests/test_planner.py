"""The planner: exactness against brute-force enumeration, semantics, bad input."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from analytic import ConvexShape, breaking_margin, evaluate, translational_cage
from analytic.perception import k_curve_normals
from analytic.planner import boundary_cloud, plan_cage, project_to_hull


def random_polygon(rng, n_sides, size=0.1):
    ang = np.sort(rng.uniform(0, 2 * np.pi, n_sides))
    return np.c_[np.cos(ang), rng.uniform(0.4, 1) * np.sin(ang)] * size / 2


def noisy_cloud(rng, poly, n, sigma=0.0003):
    return boundary_cloud(poly, n) + rng.normal(0, sigma, (n, 2))


def brute_force(boundary, method="lemma1", region=1.0, balance="max_min", r=0.0, k=5):
    """Enumerate every triplet with the public evaluator (or the normal test) directly."""
    shape = ConvexShape(boundary, finger_radius=r)
    q, nrm = project_to_hull(shape, np.asarray(boundary, dtype=float))
    cand = q + r * nrm
    normals = k_curve_normals(np.asarray(boundary, dtype=float), k=k)
    rows = []
    for t in itertools.combinations(range(len(cand)), 3):
        f = cand[list(t)]
        if method == "lemma1":
            cages = translational_cage(shape, f)
        else:
            n3 = normals[list(t)]
            c = [n3[i, 0] * n3[j, 1] - n3[i, 1] * n3[j, 0] for i, j in ((0, 1), (1, 2), (2, 0))]
            cages = all(x > 0 for x in c) or all(x < 0 for x in c)
        if cages:
            d = [
                np.linalg.norm(f[0] - f[1]),
                np.linalg.norm(f[0] - f[2]),
                np.linalg.norm(f[1] - f[2]),
            ]
            rows.append((t, breaking_margin(shape, f), min(d), max(d)))
    if not rows:
        return None
    best = max(r5 for _, r5, _, _ in rows)
    thr = best * region
    region_rows = [row for row in rows if row[1] >= thr]
    if balance == "max_min":
        pick = max(region_rows, key=lambda row: (row[2], row[1]))
        e8 = pick[2]
    else:
        pick = max(region_rows, key=lambda row: (-row[3], row[1]))
        e8 = pick[3]
    return dict(closure=len(rows), exp5=best, region=len(region_rows), exp8=e8, pick=pick[0])


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("method", ["lemma1", "normals"])
def test_exact_against_brute_force(seed, method):
    rng = np.random.default_rng(seed)
    poly = random_polygon(rng, rng.integers(3, 9), size=rng.uniform(0.03, 0.2))
    n = int(rng.integers(9, 19))
    cloud = noisy_cloud(rng, poly, n, sigma=rng.choice([0.0, 0.0005]))
    region = float(rng.choice([1.0, 0.9, 0.8]))
    balance = str(rng.choice(["max_min", "min_max"]))
    r = float(rng.choice([0.0, 0.004]))
    ref = brute_force(cloud, method, region, balance, r, k=2)
    plan = plan_cage(
        cloud, method=method, region=region, balance=balance, finger_radius=r, k_normals=2
    )
    if ref is None:
        assert plan.fingers is None and plan.closure == 0
        return
    assert plan.closure == ref["closure"]
    assert plan.margin == pytest.approx(ref["exp5"], abs=1e-12)
    assert plan.region_size == ref["region"]
    assert plan.exp8 == pytest.approx(ref["exp8"], abs=1e-12)
    assert plan.n_boundary == n and plan.triplets_examined == n * (n - 1) * (n - 2) // 6
    if method == "lemma1":
        assert plan.evaluation.translational  # never a non-caging triplet


def test_closure_counts_every_caging_triplet_on_a_larger_cloud():
    rng = np.random.default_rng(7)
    cloud = noisy_cloud(rng, random_polygon(rng, 6), 26)
    ref = brute_force(cloud)
    plan = plan_cage(cloud)
    assert plan.closure == ref["closure"] > 100
    assert plan.margin == pytest.approx(ref["exp5"], abs=1e-12)


def test_parallelogram_has_no_plan():
    cloud = boundary_cloud([[0, 0], [0.12, 0], [0.15, 0.05], [0.03, 0.05]], 80)
    plan = plan_cage(cloud)
    assert plan.fingers is None and plan.indices is None and plan.closure == 0
    assert not plan.complete and np.isnan(plan.margin)


def test_triangle_plan_is_a_complete_cage_with_the_exp5_optimum():
    tri = np.array([[0, 0], [0.1, 0], [0.05, 0.05 * np.sqrt(3)]])
    plan = plan_cage(boundary_cloud(tri, 60))
    assert plan.complete and plan.evaluation.translational
    # midpoint contacts reach (a - a/2) sin 60, and nothing on the boundary beats it
    assert plan.margin == pytest.approx(0.1 / 2 * np.sin(np.pi / 3), abs=1e-9)


def test_clearance_moves_fingers_outward_and_is_rechecked():
    tri = np.array([[0, 0], [0.1, 0], [0.05, 0.05 * np.sqrt(3)]])
    cloud = boundary_cloud(tri, 60)
    p0 = plan_cage(cloud, finger_radius=0.003)
    p1 = plan_cage(cloud, finger_radius=0.003, clearance=0.002)
    assert np.array_equal(p0.indices, p1.indices)
    shape = ConvexShape(tri)
    from shapely.geometry import Point, Polygon

    poly = Polygon(shape.vertices)
    for f0, f1 in zip(p0.fingers, p1.fingers):
        assert poly.distance(Point(f0)) == pytest.approx(0.003, abs=1e-9)
        assert poly.distance(Point(f1)) == pytest.approx(0.005, abs=1e-9)
    assert p1.evaluation == evaluate(ConvexShape(cloud, finger_radius=0.003), p1.fingers)


def test_max_points_subsamples_evenly(rng):
    cloud = noisy_cloud(rng, random_polygon(rng, 7), 400)
    plan = plan_cage(cloud, max_points=42)
    assert plan.n_boundary == 400 and plan.n_searched == 42
    assert plan.triplets_examined == 42 * 41 * 40 // 6
    assert np.all(plan.indices % 1 == 0) and plan.indices.max() < 400


def test_require_complete_gives_complete_cages():
    rng = np.random.default_rng(5)
    n_plain = 0
    for _ in range(8):
        cloud = boundary_cloud(random_polygon(rng, rng.integers(4, 10)), 90)
        plan = plan_cage(cloud, require_complete=True)
        if plan.fingers is not None:
            assert plan.complete
            n_plain += plan_cage(cloud).complete
    assert n_plain < 8  # the paper's criteria alone miss some (so the option matters)


def test_objective_complete_picks_a_complete_cage_with_a_margin():
    tri = np.array([[0, 0], [0.1, 0], [0.05, 0.05 * np.sqrt(3)]])
    plan = plan_cage(
        boundary_cloud(tri, 30), objective="complete", region=0.8, complete_candidates=8
    )
    assert plan.complete and plan.complete_margin is not None and plan.complete_margin > 0


@pytest.mark.parametrize(
    "kw, msg",
    [
        (dict(method="x"), "method"),
        (dict(balance="x"), "balance"),
        (dict(region=0), "region"),
        (dict(region=1.5), "region"),
        (dict(clearance=-1), "clearance"),
        (dict(max_points=2), "max_points"),
        (dict(objective="x"), "objective"),
    ],
)
def test_bad_options(kw, msg):
    with pytest.raises(ValueError, match=msg):
        plan_cage(boundary_cloud([[0, 0], [1, 0], [0, 1]], 10), **kw)


@pytest.mark.parametrize(
    "bad, msg",
    [
        ([[0, 0], [1, 1]], "at least 3"),
        ([[0, 0], [1, 1], [np.nan, 0]], "NaN"),
        (np.zeros((4, 3)), "shape"),
        ([[0, 0], [1, 1], [2, 2]], "collinear"),
        ([[0, 0], [0, 0], [0, 0]], "coincide"),
    ],
)
def test_bad_boundary(bad, msg):
    with pytest.raises(ValueError, match=msg):
        plan_cage(bad)


def test_duplicate_points_are_handled(reference_triangle):
    cloud = boundary_cloud(reference_triangle, 30)
    plan = plan_cage(np.vstack([cloud, cloud[:5]]))
    assert plan.complete


def test_plan_margin_is_exp5_and_the_old_names_are_deprecated_aliases(reference_triangle):
    plan = plan_cage(boundary_cloud(reference_triangle, 30))
    with pytest.warns(DeprecationWarning, match="margin"):
        assert plan.exp5 == plan.margin
    with pytest.warns(DeprecationWarning, match="chosen_margin"):
        assert plan.chosen_exp5 == plan.chosen_margin
