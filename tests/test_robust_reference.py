"""Robust caging (``analytic.robust_success``, ``robust_success_batch``, ``plan_cage(objective=
"robust")``) against the slow reference in ``tests/reference_robust.py`` (docs/design.md
section 7).

* exactness: the single and batched estimators equal the reference bit for bit (same draws) on
  random convex polygons, point and 5 mm disc fingers, and placements of four kinds (complete
  cages, translational-only cages, non-cages, penetrating placements);
* hand cases: far from any cage, a 48-gon disc with three fingers 1 mm off (the robustness is the
  product of three per-finger probabilities, bounded on paper), a penetrating placement;
* the estimator's spread over seeds is the binomial standard error;
* invariance under rotating and translating everything (exact with rotated draws, and in
  distribution with the same draws);
* the planner: at least the exhaustive grid's best minus 0.05 (re-scored on fresh draws by the
  reference), complete cages as sigma -> 0, invariance, bad input.

Every failure message carries the inputs needed to reproduce it.
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference_robust import (
    Grid,
    exhaustive_best_placement,
    reference_draws,
    reference_robust_success,
    reference_robust_success_vectorised,
    standard_error,
)

import analytic
from analytic import ConvexShape, boundary_cloud, evaluate, evaluate_batch, plan_cage

R_DISC_M = 0.005  # (metres) disc finger radius of the disc-finger cases


def _rs():
    return analytic.robust_success


def _rsb():
    return analytic.robust_success_batch


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _repro(shape, fingers, sigma, samples, seed) -> str:
    return (
        f"vertices = np.array({shape.vertices.tolist()!r}); "
        f"finger_radius = {shape.finger_radius!r}; "
        f"fingers = np.array({np.asarray(fingers).tolist()!r}); "
        f"sigma = {sigma!r}; samples = {samples}; seed = {seed}"
    )


# ----------------------------------------------------------------------------- random cases


def random_convex(rng, size: float) -> np.ndarray:
    """Hull of 3-12 random points, scaled to about ``size`` metres."""
    pts = rng.normal(size=(int(rng.integers(3, 13)), 2))
    pts *= size / np.ptp(pts, axis=0).max()
    return ConvexShape(pts + rng.uniform(-0.5, 0.5, 2)).vertices


def _boundary_points(rng, poly, n):
    """``n`` random boundary points of the CCW polygon and their outward edge normals."""
    e = np.roll(poly, -1, axis=0) - poly
    k = rng.integers(0, len(poly), n)
    t = rng.uniform(0, 1, n)
    t[rng.uniform(size=n) < 0.15] = 0.0  # some exactly at vertices
    q = poly[k] + t[:, None] * e[k]
    nrm = np.c_[e[k, 1], -e[k, 0]]
    return q, nrm / np.linalg.norm(nrm, axis=1, keepdims=True)


KINDS = ("complete", "translational_only", "non_cage", "invalid")


def _placements(rng, shape, want: int):
    """Up to ``want`` near-contact placements of each kind for ``shape``: dict kind -> list."""
    poly = shape.vertices
    r = shape.finger_radius
    out = {k: [] for k in KINDS}
    for _ in range(20):
        if all(len(v) >= want for v in out.values()):
            break
        q, nrm = _boundary_points(rng, poly, 3 * 400)
        d = rng.uniform(0.0, 0.003, 3 * 400)
        d[rng.uniform(size=len(d)) < 0.2] = 0.0  # exact contacts
        f = (q + (r + d)[:, None] * nrm).reshape(400, 3, 2)
        ev = evaluate_batch(shape, f)
        kind = np.where(ev.complete, 0, np.where(ev.translational, 1, 2))
        for i in range(400):
            lst = out[KINDS[kind[i]]]
            if ev.valid[i] and len(lst) < want:
                lst.append(f[i])
        # penetrating: one finger pushed into the (dilated) object by 0.2-2 mm
        for i in range(min(want - len(out["invalid"]), 400)):
            g = f[i].copy()
            j = int(rng.integers(0, 3))
            pen = rng.uniform(0.0002, 0.002)
            g[j] = q[3 * i + j] + (r - pen) * nrm[3 * i + j]
            out["invalid"].append(g)
    return out


def _random_cases(n_shapes: int, per_kind: int, seed: int):
    """(shape, kind, fingers, sigma, samples, seed, reference value) for random cases."""
    rng = np.random.default_rng(seed)
    cases = []
    for n in range(n_shapes):
        r = 0.0 if n % 2 == 0 else R_DISC_M
        shape = ConvexShape(random_convex(rng, rng.uniform(0.03, 0.15)), finger_radius=r)
        for kind, lst in _placements(rng, shape, per_kind).items():
            for f in lst:
                sigma = float(10 ** rng.uniform(-4, math.log10(3e-3)))
                samples = int(rng.choice([1, 7, 64]))
                s = int(rng.integers(0, 2**31))
                ref = reference_robust_success(shape, f, sigma, samples, s)
                cases.append((shape, kind, f, sigma, samples, s, ref))
    return cases


@functools.cache
def random_cases(slow: bool):
    return _random_cases(40, 6, 7) if slow else _random_cases(12, 3, 1)


def _check_exact(cases):
    bad = []
    for shape, kind, f, sigma, samples, seed, ref in cases:
        got = _rs()(shape, f, sigma, samples=samples, seed=seed)
        if got != ref:
            bad.append(
                f"[{kind}] expected {ref!r}, got {got!r}: " + _repro(shape, f, sigma, samples, seed)
            )
    assert not bad, f"{len(bad)} of {len(cases)} differ:\n" + "\n".join(bad[:10])


def _check_batch(cases):
    """One batch per shape: batch == reference == singles, exactly."""
    bad = []
    # every placement of a shape in one batch, under the first case's sigma and seed and 64
    # draws (the reference is recomputed for them)
    by_shape = {}
    for c in cases:
        by_shape.setdefault(id(c[0]), []).append(c)
    for lst in by_shape.values():
        shape = lst[0][0]
        sigma, samples, seed = lst[0][3], 64, lst[0][5]
        F = np.array([c[2] for c in lst])
        got = _rsb()(shape, F, sigma, samples=samples, seed=seed)
        assert isinstance(got, np.ndarray) and got.shape == (len(F),), getattr(got, "shape", got)
        for k, c in enumerate(lst):
            ref = reference_robust_success(shape, c[2], sigma, samples, seed)
            single = _rs()(shape, c[2], sigma, samples=samples, seed=seed)
            if not (got[k] == ref == single):
                bad.append(
                    f"[{c[1]}] reference {ref!r}, single {single!r}, batch[{k}] "
                    f"{got[k]!r}: " + _repro(shape, c[2], sigma, samples, seed)
                )
    assert not bad, f"{len(bad)} differ:\n" + "\n".join(bad[:10])


def test_random_cases_cover_every_kind_and_outcome():
    """The exactness tests are not vacuous: every kind occurs, with 0, 1 and values between."""
    cases = random_cases(False)
    kinds = {c[1] for c in cases}
    assert kinds == set(KINDS), kinds
    vals = np.array([c[6] for c in cases])
    assert (vals == 0).any() and (vals == 1).any() and ((vals > 0) & (vals < 1)).any(), vals
    for r in (0.0, R_DISC_M):
        assert any(c[0].finger_radius == r and c[1] == "complete" for c in cases)


def test_single_equals_reference_exactly():
    _check_exact(random_cases(False))


def test_batch_equals_reference_and_singles_exactly():
    _check_batch(random_cases(False))


@pytest.mark.slow
def test_single_and_batch_equal_reference_exactly_many():
    cases = random_cases(True)
    _check_exact(cases)
    _check_batch(cases)


def test_vectorised_reference_equals_the_loop():
    """Self-check of the helper the stress test below relies on."""
    for shape, kind, f, sigma, n, seed, ref in random_cases(False):
        assert reference_robust_success_vectorised(shape, f, sigma, n, seed) == ref, kind


@pytest.mark.slow
def test_stress_batch_equals_vectorised_reference():
    """Many placements, 256 draws each, sigma from 10 um to 5 mm: the batch estimator against
    the evaluator on every draw."""
    rng = np.random.default_rng(2024)
    bad, n_cases = [], 0
    for n in range(60):
        r = 0.0 if n % 2 == 0 else R_DISC_M
        shape = ConvexShape(random_convex(rng, rng.uniform(0.03, 0.15)), finger_radius=r)
        F = np.array([f for lst in _placements(rng, shape, 8).values() for f in lst])
        for sigma in (1e-5, 3e-4, 1e-3, 5e-3):
            seed = int(rng.integers(0, 2**31))
            got = _rsb()(shape, F, sigma, samples=256, seed=seed)
            for k, f in enumerate(F):
                n_cases += 1
                ref = reference_robust_success_vectorised(shape, f, sigma, 256, seed)
                if got[k] != ref:
                    bad.append(
                        f"expected {ref!r}, got {got[k]!r}: " + _repro(shape, f, sigma, 256, seed)
                    )
    assert not bad, f"{len(bad)} of {n_cases} differ:\n" + "\n".join(bad[:10])


def test_values_in_unit_interval_and_multiples_of_one_over_samples():
    for shape, kind, f, sigma, _n, seed, _ in random_cases(False)[::3]:
        for n in (1, 3, 50):
            v = _rs()(shape, f, sigma, samples=n, seed=seed)
            assert isinstance(v, float), type(v)
            assert 0.0 <= v <= 1.0
            assert abs(v * n - round(v * n)) < 1e-9, (v, n, kind)


def test_default_samples_and_seed():
    """Defaults are ``samples=256, seed=0``."""
    shape, _, f, sigma, *_ = next(c for c in random_cases(False) if 0 < c[6] < 1)
    ref = reference_robust_success(shape, f, sigma, 256, 0)
    assert _rs()(shape, f, sigma) == ref
    np.testing.assert_array_equal(_rsb()(shape, f[None], sigma), [ref])


def test_batch_uses_common_random_numbers():
    """Identical placements in one batch get identical values (the same draws for each)."""
    shape, _, f, sigma, *_ = next(c for c in random_cases(False) if 0 < c[6] < 1)
    got = _rsb()(shape, np.array([f, f, f]), sigma, samples=64, seed=3)
    assert got[0] == got[1] == got[2], got


# ----------------------------------------------------------------------------- bad input


@pytest.fixture
def disc_tri(reference_triangle):
    """conftest's 10 cm equilateral triangle, caged by 5 mm disc fingers."""
    return ConvexShape(reference_triangle, finger_radius=R_DISC_M)


F_TRI = np.array([[0.05, -0.008], [0.082, 0.047], [0.018, 0.047]])


@pytest.mark.parametrize("sigma", [0.0, -1e-3, float("nan"), float("inf"), -float("inf")])
def test_bad_sigma_raises(sigma, disc_tri):
    with pytest.raises(ValueError):
        _rs()(disc_tri, F_TRI, sigma)
    with pytest.raises(ValueError):
        _rsb()(disc_tri, F_TRI[None], sigma)


@pytest.mark.parametrize("samples", [0, -5])
def test_bad_samples_raises(samples, disc_tri):
    with pytest.raises(ValueError):
        _rs()(disc_tri, F_TRI, 1e-3, samples=samples)
    with pytest.raises(ValueError):
        _rsb()(disc_tri, F_TRI[None], 1e-3, samples=samples)


@pytest.mark.parametrize("shape_", [(2, 2), (3, 3), (3,), (1, 3, 2), (6,)])
def test_bad_fingers_single_raises(shape_, disc_tri):
    with pytest.raises(ValueError):
        _rs()(disc_tri, np.zeros(shape_), 1e-3)


@pytest.mark.parametrize("shape_", [(3, 2), (2, 2, 2), (4, 3, 3), (2, 3, 2, 1)])
def test_bad_fingers_batch_raises(shape_, disc_tri):
    with pytest.raises(ValueError):
        _rsb()(disc_tri, np.zeros(shape_), 1e-3)


# ----------------------------------------------------------------------------- hand cases


def _disc48():
    ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    return ConvexShape(0.05 * np.c_[np.cos(ang), np.sin(ang)])


def _fingers_at(radius_m):
    a = np.deg2rad([90.0, 210.0, 330.0])
    return radius_m * np.c_[np.cos(a), np.sin(a)]


def _phi(x: float) -> float:
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def test_far_from_any_cage_is_zero(disc_tri):
    tri = disc_tri
    far = F_TRI + np.array([1.0, 0.0])
    assert _rs()(tri, far, 1e-3, samples=256, seed=0) == 0.0
    assert _rs()(tri, F_TRI * 3.0, 1e-3, samples=256, seed=0) == 0.0  # fingers spread wide


def test_disc_tends_to_one_as_sigma_goes_to_zero():
    disc = _disc48()
    f = _fingers_at(0.051)
    assert evaluate(disc, f).complete
    assert _rs()(disc, f, 1e-5, samples=256, seed=0) == 1.0
    assert _rs()(disc, f, 1e-4, samples=256, seed=0) == 1.0  # 1 mm gap = 10 sigma


def test_disc_decreases_with_sigma_and_matches_the_hand_bounds():
    """Fingers 1 mm outside the 48-gon's vertices.  While the fingers move by millimetres the
    object stays caged (rotation is free, the fingers' gaps stay below its width), so the cage
    breaks exactly when a finger enters the polygon, independently per finger.  The polygon lies
    in the half-plane 1 mm before each finger and contains the inscribed disc (radius
    ``0.05 cos(pi / 48)``, 1.069 mm before it): ``Phi(1 mm / sigma)^3 <= R <= Phi(1.069 mm /
    sigma + tangential slack)^3``."""
    disc = _disc48()
    f = _fingers_at(0.051)
    n = 1024
    apothem = 0.05 * math.cos(math.pi / 48)
    vals = []
    for sigma in (2e-4, 5e-4, 1e-3, 2e-3):
        v = _rs()(disc, f, sigma, samples=n, seed=11)
        se = max(standard_error(v, n), 1.0 / n)
        lo = _phi(0.001 / sigma) ** 3
        hi = _phi((0.051 - apothem + 2e-5) / sigma) ** 3
        assert lo - 3 * se <= v <= hi + 3 * se, (sigma, lo, v, hi)
        vals.append(v)
    for a, b in zip(vals, vals[1:]):
        assert b <= a + 2 * standard_error(a, n) + 1.0 / n, vals
    assert vals[0] >= 0.99 and vals[-1] <= 0.5, vals


def test_penetrating_placement_with_tiny_sigma_is_zero():
    disc = _disc48()
    f = _fingers_at(0.049)  # 1 mm inside
    assert not evaluate(disc, f).valid
    assert _rs()(disc, f, 1e-5, samples=256, seed=0) == 0.0
    f2 = _fingers_at(0.051)
    f2[1] = 0.049 * f2[1] / np.linalg.norm(f2[1])  # one finger inside
    assert _rs()(disc, f2, 1e-5, samples=256, seed=0) == 0.0


def test_tiny_sigma_follows_the_nominal_verdict():
    """At sigma = 1e-12 (far below the contact tolerance) every draw has the nominal verdict:
    1 for a complete cage, 0 for a translational-only cage, a non-cage or a penetration of at
    least 0.2 mm; translational alone never counts."""
    bad = []
    for shape, kind, f, *_ in random_cases(False):
        want = 1.0 if kind == "complete" else 0.0
        got = _rs()(shape, f, 1e-12, samples=16, seed=0)
        ref = reference_robust_success(shape, f, 1e-12, 16, 0)
        if not got == ref == want:
            bad.append(
                f"[{kind}] want {want}, reference {ref}, got {got}: "
                + _repro(shape, f, 1e-12, 16, 0)
            )
    assert not bad, "\n".join(bad)


# ----------------------------------------------------------------------------- standard error


def _se_case():
    return _disc48(), _fingers_at(0.051), 1e-3  # p about 0.61


@pytest.mark.parametrize("n_seeds,samples", [(48, 64)])
def test_spread_over_seeds_is_the_binomial_standard_error(n_seeds, samples):
    disc, f, sigma = _se_case()
    vals = np.array([_rs()(disc, f, sigma, samples=samples, seed=s) for s in range(n_seeds)])
    p = vals.mean()
    se = math.sqrt(p * (1 - p) / samples)
    spread = vals.std(ddof=1)
    assert 0.6 * se <= spread <= 1.6 * se, (p, se, spread, vals)
    # the mean over seeds is the robustness (the seed-1000 reference, 1024 draws)
    ref = reference_robust_success(disc, f, sigma, 1024, 1000)
    tol = 4 * math.sqrt(se**2 / n_seeds + standard_error(ref, 1024) ** 2)
    assert abs(p - ref) <= tol, (p, ref, tol)


@pytest.mark.slow
def test_spread_over_seeds_is_the_binomial_standard_error_many():
    test_spread_over_seeds_is_the_binomial_standard_error(200, 128)


# ----------------------------------------------------------------------------- invariance

SET_INV = settings(
    max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)


@functools.cache
def _inv_cases():
    """Complete cages of random shapes with an intermediate robustness at 1 mm."""
    out = []
    rng = np.random.default_rng(5)
    while len(out) < 8:
        r = R_DISC_M if len(out) % 2 else 0.0
        shape = ConvexShape(random_convex(rng, rng.uniform(0.04, 0.12)), finger_radius=r)
        for f in _placements(rng, shape, 8)["complete"]:
            v = reference_robust_success(shape, f, 1e-3, 32, 0)
            if 0.2 <= v <= 0.9:
                out.append((shape, f))
                break
    return out


@given(
    case=st.integers(0, 7),
    theta=st.floats(-math.pi, math.pi),
    tx=st.floats(-0.5, 0.5),
    ty=st.floats(-0.5, 0.5),
    seed=st.integers(0, 2**20),
)
@SET_INV
def test_invariance_exact_with_rotated_draws(case, theta, tx, ty, seed):
    """Rotated placement + world draws eps  ==  original placement + draws eps @ R (row
    vectors): ``(F + e R) R^T + t = F R^T + t + e``.  Equal verdicts on every draw, up to one draw
    lying on a decision boundary within rounding."""
    shape, f = _inv_cases()[case]
    n, sigma = 64, 1e-3
    R = _rot(theta)
    t = np.array([tx, ty])
    shape2 = shape.transformed(theta, t)
    got = _rs()(shape2, f @ R.T + t, sigma, samples=n, seed=seed)
    eps = reference_draws(sigma, n, seed) @ R
    ref = reference_robust_success(shape, f, sigma, eps=eps)
    assert abs(got - ref) <= 1.0 / n + 1e-12, (
        got,
        ref,
        theta,
        tx,
        ty,
        seed,
        _repro(shape, f, sigma, n, seed),
    )


@given(
    case=st.integers(0, 7),
    theta=st.floats(-math.pi, math.pi),
    tx=st.floats(-0.5, 0.5),
    ty=st.floats(-0.5, 0.5),
)
@SET_INV
def test_invariance_in_distribution_same_draws(case, theta, tx, ty):
    """The same world draws on the moved case: equal in distribution (isotropic noise), so
    within a few standard errors."""
    shape, f = _inv_cases()[case]
    n, sigma = 256, 1e-3
    a = _rs()(shape, f, sigma, samples=n, seed=9)
    b = _rs()(
        shape.transformed(theta, (tx, ty)),
        f @ _rot(theta).T + np.array([tx, ty]),
        sigma,
        samples=n,
        seed=9,
    )
    p = 0.5 * (a + b)
    tol = 4 * math.sqrt(2) * max(standard_error(p, n), 1.0 / n)
    assert abs(a - b) <= tol, (a, b, tol, theta, tx, ty)


# ----------------------------------------------------------------------------- the planner


def _regular(n, radius_m, phase=0.0):
    a = phase + np.linspace(0, 2 * np.pi, n, endpoint=False)
    return radius_m * np.c_[np.cos(a), np.sin(a)]


PLANNER_CASES = {
    "equilateral": np.array([[0.0, 0.0], [0.1, 0.0], [0.05, 0.05 * math.sqrt(3)]]),
    "scalene": np.array([[0.0, 0.0], [0.12, 0.0], [0.03, 0.07]]),
    "24gon": _regular(24, 0.04),
    "pentagon": _regular(5, 0.05, 0.3),
}
N_CLOUD = 40
FRESH = 512  # fresh draws of the re-scoring
FRESH_SEED = 987_654
QUALITY_TOL = 0.05
TIMINGS: dict = {}


@functools.cache
def _grid_best(name: str, sigma: float, fine: bool):
    shape = ConvexShape(PLANNER_CASES[name], finger_radius=R_DISC_M)
    if fine:
        grid = Grid(
            n_angles=16, offsets_m=(0.0005, 0.0015, 0.003, 0.0045, 0.006), samples=32, top_k=24
        )
    else:
        scale = max(1.0, sigma / 1e-3)
        grid = Grid(offsets_m=tuple(scale * d for d in (0.001, 0.0025, 0.004, 0.006)))
    return exhaustive_best_placement(shape, sigma, seed=0, grid=grid)


def _plan(cloud, sigma, **kw):
    t0 = time.perf_counter()
    plan = plan_cage(
        cloud,
        objective="robust",
        sigma=sigma,
        finger_radius=R_DISC_M,
        clearance=kw.pop("clearance", 0.0),
        seed=kw.pop("seed", 0),
        **kw,
    )
    return plan, time.perf_counter() - t0


def _check_quality(name, sigma, fine):
    poly = PLANNER_CASES[name]
    shape = ConvexShape(poly, finger_radius=R_DISC_M)
    grid = _grid_best(name, sigma, fine)
    plan, secs = _plan(boundary_cloud(poly, N_CLOUD), sigma)
    assert plan.fingers is not None, (name, "the planner found nothing; grid best", grid.value)
    fingers = np.asarray(plan.fingers)
    assert fingers.shape == (3, 2)
    assert plan.complete, (name, fingers.tolist())
    mine = reference_robust_success(shape, fingers, sigma, FRESH, FRESH_SEED)
    se = standard_error(mine, FRESH)
    TIMINGS[(name, sigma, fine)] = dict(
        grid=grid.value,
        grid_se=grid.value_se,
        grid_s=grid.seconds,
        grid_triplets=grid.n_triplets,
        planner=mine,
        planner_field=plan.robustness,
        planner_s=secs,
    )
    print(
        f"\n[{name} sigma={sigma} fine={fine}] grid best {grid.value:.4f} +- "
        f"{grid.value_se:.4f} ({grid.n_triplets} triplets, {grid.n_screened} screened, "
        f"{grid.seconds:.1f} s); planner {mine:.4f} +- {se:.4f} (field "
        f"{plan.robustness:.4f}), {secs:.1f} s"
    )
    assert mine >= grid.value - QUALITY_TOL, (
        f"{name}: planner robustness {mine} (reference, {FRESH} fresh draws) < grid best "
        f"{grid.value} - {QUALITY_TOL}; fingers {fingers.tolist()}, grid fingers "
        f"{grid.fingers.tolist()}"
    )
    # the plan's own field is an honest estimate of the same quantity
    tol = 4 * math.sqrt(se**2 + standard_error(plan.robustness, 256) ** 2) + 2.0 / FRESH
    assert abs(plan.robustness - mine) <= tol, (name, plan.robustness, mine, tol)


@pytest.mark.parametrize("name", ["equilateral", "pentagon"])
def test_planner_reaches_grid_best(name):
    _check_quality(name, 1e-3, False)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PLANNER_CASES))
@pytest.mark.parametrize("sigma", [1e-3, 2.5e-3])
def test_planner_reaches_grid_best_all(name, sigma):
    _check_quality(name, sigma, False)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PLANNER_CASES))
def test_planner_reaches_fine_grid_best(name):
    _check_quality(name, 1e-3, True)


@pytest.mark.parametrize("name", ["scalene", "24gon"])
def test_planner_tiny_sigma_gives_complete_cage(name):
    poly = PLANNER_CASES[name]
    shape = ConvexShape(poly, finger_radius=R_DISC_M)
    plan, _ = _plan(boundary_cloud(poly, N_CLOUD), 1e-6)
    assert plan.fingers is not None
    ev = evaluate(shape, plan.fingers)
    assert ev.valid and ev.complete, (name, np.asarray(plan.fingers).tolist(), ev)
    assert plan.complete
    v = reference_robust_success(shape, plan.fingers, 1e-6, 256, FRESH_SEED)
    assert v >= 0.99, (name, v)


def test_planner_with_clearance_reports_the_returned_fingers():
    """With a clearance the returned fingers (clearance applied) are what is scored."""
    poly = PLANNER_CASES["scalene"]
    shape = ConvexShape(poly, finger_radius=R_DISC_M)
    plan, _ = _plan(boundary_cloud(poly, N_CLOUD), 1e-3, clearance=0.002)
    assert plan.fingers is not None
    assert plan.complete and evaluate(shape, plan.fingers).complete
    mine = reference_robust_success(shape, plan.fingers, 1e-3, FRESH, FRESH_SEED)
    tol = (
        4 * math.sqrt(standard_error(mine, FRESH) ** 2 + standard_error(plan.robustness, 256) ** 2)
        + 2.0 / FRESH
    )
    assert abs(plan.robustness - mine) <= tol, (plan.robustness, mine)


def _check_planner_invariance(name, sigma, theta, t):
    poly = PLANNER_CASES[name]
    cloud = boundary_cloud(poly, N_CLOUD)
    R = _rot(theta)
    cloud2 = cloud @ R.T + t
    shape = ConvexShape(poly, finger_radius=R_DISC_M)
    shape2 = ConvexShape(cloud2, finger_radius=R_DISC_M)
    p1, _ = _plan(cloud, sigma)
    p2, _ = _plan(cloud2, sigma)
    assert p1.fingers is not None and p2.fingers is not None
    v1 = reference_robust_success(shape, p1.fingers, sigma, FRESH, FRESH_SEED)
    v2 = reference_robust_success(shape2, p2.fingers, sigma, FRESH, FRESH_SEED)
    tol = QUALITY_TOL + 3 * math.sqrt(
        standard_error(v1, FRESH) ** 2 + standard_error(v2, FRESH) ** 2
    )
    assert abs(v1 - v2) <= tol, (name, sigma, theta, t, v1, v2, p1.robustness, p2.robustness)
    assert abs(p1.robustness - p2.robustness) <= tol + 0.05, (p1.robustness, p2.robustness)


def test_planner_invariance():
    _check_planner_invariance("scalene", 1e-3, 1.1, np.array([0.3, -0.2]))


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PLANNER_CASES))
def test_planner_invariance_all(name):
    _check_planner_invariance(name, 2.5e-3, -2.3, np.array([-0.4, 0.7]))


@pytest.mark.parametrize("sigma", [0.0, -1e-3, float("nan")])
def test_planner_bad_sigma_raises(sigma):
    cloud = boundary_cloud(PLANNER_CASES["equilateral"], N_CLOUD)
    with pytest.raises(ValueError):
        plan_cage(cloud, objective="robust", sigma=sigma, finger_radius=R_DISC_M)


@pytest.mark.parametrize("objective", ["exp5", "robust"])
def test_planner_normals_on_shuffled_cloud_raises(objective):
    cloud = boundary_cloud(PLANNER_CASES["pentagon"], N_CLOUD)
    perm = np.random.default_rng(0).permutation(len(cloud))
    assert not np.array_equal(perm, np.arange(len(cloud)))
    kw = dict(sigma=1e-3) if objective == "robust" else {}
    with pytest.raises(ValueError):
        plan_cage(cloud[perm], method="normals", objective=objective, finger_radius=R_DISC_M, **kw)


def test_planner_normals_on_ordered_cloud_works():
    """The order check must not reject an ordered cloud."""
    cloud = boundary_cloud(PLANNER_CASES["pentagon"], N_CLOUD)
    plan = plan_cage(cloud, method="normals", finger_radius=R_DISC_M)
    assert plan.fingers is not None
