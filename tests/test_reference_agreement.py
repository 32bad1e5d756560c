"""The fast evaluator (``analytic``) against the slow reference (``tests/reference_cage.py``).

Random convex objects (hulls of random points with 3-12 sides, regular polygons, thin
rectangles, triangles, 24-sided near-discs; 2-25 cm) and placements of four kinds:

* ``contact``: three random boundary points (some exactly at vertices),
* ``near``: boundary points pushed out along the edge normal by 0-3 mm (half of them chosen so
  the normals positively span),
* ``random``: random points around the object (some penetrate: invalid placements),
* ``planner``: boundary triplets whose normals positively span, half of them pushed out by up to
  1 mm (what the planner proposes).

Required: 100 % agreement on validity, the translational verdict and Exp. (5) (to 1e-7 m), and on
the complete verdict wherever the reference is unambiguous (the reference's ambiguous cases are
counted and must stay under 5 %).  A disc-finger subset checks Exp. (5) = point value + 2 r and
the verdicts on the dilated object.  Every failure prints reproducing data (vertices, fingers,
expected, got) that can be pasted into a Python prompt.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from dataclasses import dataclass

import numpy as np
import pytest
from reference_cage import (
    ref_complete,
    ref_margin,
    ref_translational,
    ref_valid,
)
from scipy.spatial import ConvexHull

analytic = pytest.importorskip("analytic")

OBJECT_KINDS = ("hull", "regular", "thin_rect", "triangle", "near_disc")
PLACEMENT_KINDS = ("contact", "near", "random", "planner")
N_PER_CELL = 32  # cases per (object kind, placement kind): 5 * 4 * 32 = 640 in the default run
MARGIN_TOL_M = 1e-7
DISC_BAND_M = 1e-4  # disc fingers: verdicts within this of a decision boundary are ambiguous


# ----------------------------------------------------------------------------- case generation


@dataclass(frozen=True)
class Case:
    obj_kind: str
    place_kind: str
    vertices: np.ndarray  # (N, 2) world frame, metres, CCW
    fingers: np.ndarray  # (3, 2) world frame, metres
    r: float = 0.0  # (metres) disc finger radius

    def repro(self) -> str:
        return (
            f"[{self.obj_kind}/{self.place_kind}] r={self.r!r}\n"
            f"    vertices = np.array({self.vertices.tolist()!r})\n"
            f"    fingers = np.array({self.fingers.tolist()!r})"
        )


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _hull(pts: np.ndarray) -> np.ndarray:
    return pts[ConvexHull(pts).vertices]  # CCW in 2-D


def _area(V: np.ndarray) -> float:
    return 0.5 * float(np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1]))


def _pose(rng, V: np.ndarray, size_m: float) -> np.ndarray:
    V = V - V.mean(axis=0)
    V = V * (size_m / np.max(np.ptp(V, axis=0)))
    a = rng.uniform(0.0, 2.0 * np.pi)
    c, s = math.cos(a), math.sin(a)
    return V @ np.array([[c, -s], [s, c]]).T + rng.uniform(-0.3, 0.3, 2)


def random_object(rng, kind: str) -> np.ndarray:
    size_m = rng.uniform(0.02, 0.25)
    if kind == "hull":
        while True:
            V = _hull(rng.uniform(-1.0, 1.0, (int(rng.integers(3, 25)), 2)))
            if 3 <= len(V) <= 12 and _area(V) > 0.3:
                break
    elif kind == "regular":
        n = int(rng.integers(3, 13))
        t = 2.0 * np.pi * np.arange(n) / n
        V = np.stack([np.cos(t), np.sin(t)], axis=1)
    elif kind == "thin_rect":
        aspect = rng.uniform(4.0, 20.0)
        V = np.array([[0.0, 0.0], [aspect, 0.0], [aspect, 1.0], [0.0, 1.0]])
    elif kind == "triangle":
        while True:
            V = _hull(rng.uniform(-1.0, 1.0, (3, 2)))
            ang = []
            for k in range(3):
                u, w = V[k - 1] - V[k], V[(k + 1) % 3] - V[k]
                ang.append(math.acos(np.dot(u, w) / np.linalg.norm(u) / np.linalg.norm(w)))
            if min(ang) > math.radians(12.0):
                break
    elif kind == "near_disc":
        t = 2.0 * np.pi * np.arange(24) / 24
        V = _hull(np.stack([np.cos(t), np.sin(t)], axis=1) * rng.uniform(1.0, 1.01, (24, 1)))
    else:
        raise ValueError(kind)
    return _pose(rng, V, size_m)


def _edges(V):
    E = np.roll(V, -1, axis=0) - V
    L = np.hypot(E[:, 0], E[:, 1])
    N = np.stack([E[:, 1], -E[:, 0]], axis=1) / L[:, None]  # outward normals (CCW polygon)
    return E, L, N


def boundary_points(rng, V, vertex_prob: float = 0.0):
    """Three random boundary points (uniform in arc length) and the outward edge normals."""
    E, L, N = _edges(V)
    k = rng.choice(len(V), size=3, p=L / L.sum())
    u = rng.uniform(0.02, 0.98, 3)
    u[rng.uniform(size=3) < vertex_prob] = 0.0  # exactly at a vertex
    return V[k] + u[:, None] * E[k], N[k]


def positively_span(N) -> bool:
    c = [_cross(N[(k + 1) % 3] - N[k], -N[k]) for k in range(3)]
    return all(x > 1e-9 for x in c) or all(x < -1e-9 for x in c)


def spanning_boundary_points(rng, V):
    for _ in range(500):
        P, N = boundary_points(rng, V)
        if positively_span(N):
            return P, N
    return P, N  # (thin shapes rarely fail; any triplet will do then)


def placement(rng, V, kind: str) -> np.ndarray:
    size_m = float(np.max(np.ptp(V, axis=0)))
    if kind == "contact":
        return boundary_points(rng, V, vertex_prob=0.1)[0]
    if kind == "near":
        P, N = spanning_boundary_points(rng, V) if rng.uniform() < 0.5 else boundary_points(rng, V)
        return P + N * rng.uniform(0.0, 0.003, (3, 1))
    if kind == "random":
        lo, hi = V.min(axis=0) - 0.4 * size_m, V.max(axis=0) + 0.4 * size_m
        return rng.uniform(lo, hi, (3, 2))
    if kind == "planner":
        P, N = spanning_boundary_points(rng, V)
        return P + N * rng.uniform(0.0, 0.001, (3, 1)) * (rng.uniform(size=(3, 1)) < 0.5)
    raise ValueError(kind)


def make_cases(seed: int, n_per_cell: int) -> list[Case]:
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(n_per_cell):
        for ok in OBJECT_KINDS:
            for pk in PLACEMENT_KINDS:
                V = random_object(rng, ok)
                cases.append(Case(ok, pk, V, placement(rng, V, pk)))
    return cases


def make_disc_cases(seed: int, n: int) -> list[Case]:
    """Disc fingers of radius 1-10 mm, 0.2-3 mm clear of the object (a quarter in contact)."""
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(n):
        ok = OBJECT_KINDS[k % len(OBJECT_KINDS)]
        V = random_object(rng, ok)
        r = float(rng.uniform(0.001, 0.01))
        P, N = spanning_boundary_points(rng, V) if rng.uniform() < 0.6 else boundary_points(rng, V)
        gap = rng.uniform(2e-4, 3e-3, (3, 1)) * (rng.uniform(size=(3, 1)) < 0.75)
        cases.append(Case(ok, "disc", V, P + N * (r + gap), r))
    return cases


# ----------------------------------------------------------------------------- evaluation


@dataclass(frozen=True)
class Verdicts:
    valid: bool
    translational: bool
    complete: bool | None  # None: the reference is ambiguous
    margin: float


def reference_verdicts(c: Case) -> Verdicts:
    return Verdicts(
        ref_valid(c.vertices, c.fingers, c.r),
        ref_translational(c.vertices, c.fingers, c.r),
        ref_complete(c.vertices, c.fingers, c.r),
        ref_margin(c.vertices, c.fingers, c.r),
    )


def fast_verdicts(c: Case):
    """(evaluate(...) as Verdicts, standalone functions as Verdicts)."""
    shape = analytic.ConvexShape(c.vertices, finger_radius=c.r)
    ev = analytic.evaluate(shape, c.fingers)
    via_ev = Verdicts(bool(ev.valid), bool(ev.translational), bool(ev.complete), float(ev.margin))
    alone = Verdicts(
        bool(ev.valid),
        bool(analytic.translational_cage(shape, c.fingers)),
        bool(analytic.complete_cage(shape, c.fingers)),
        float(analytic.breaking_margin(shape, c.fingers)),
    )
    return via_ev, alone


def _report(title: str, rows: list[tuple[Case, object, object]], total: int) -> str:
    lines = [f"{title}: {len(rows)} of {total} cases disagree"]
    for c, expected, got in rows[:6]:
        lines.append(
            f"  {c.repro()}\n    expected (reference) = {expected!r}, got (fast) = {got!r}"
        )
    return "\n".join(lines)


def _reference_all(cases: list[Case]) -> list[Verdicts]:
    """reference_verdicts of every case, in order, on up to two processes: the slow reference
    is 96% of this module's time, and the test run otherwise keeps one core idle. Spawned
    workers import only this module and the reference (no GL context is forked); the verdicts
    are pure functions of the case, so the split cannot change them."""
    workers = min(2, os.cpu_count() or 1)
    if workers < 2 or len(cases) < 200:
        return [reference_verdicts(c) for c in cases]
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        return pool.map(reference_verdicts, cases, chunksize=max(1, len(cases) // 40))


class Agreement:
    """Reference and fast verdicts of a list of cases, and the comparisons the tests assert."""

    def __init__(self, cases: list[Case]):
        self.cases = cases
        self.ref = _reference_all(cases)
        self.fast = [fast_verdicts(c) for c in cases]

    def disagreements(self, field: str):
        rows = []
        for c, ref, (via_ev, alone) in zip(self.cases, self.ref, self.fast):
            want = getattr(ref, field)
            for got in (getattr(via_ev, field), getattr(alone, field)):
                if field == "margin":
                    bad = not abs(got - want) <= MARGIN_TOL_M
                elif field == "complete":
                    bad = want is not None and got != want
                else:
                    bad = got != want
                if bad:
                    rows.append((c, want, got))
                    break
        return rows

    def summary(self) -> str:
        n = len(self.cases)
        count = {
            "valid": sum(r.valid for r in self.ref),
            "translational": sum(r.translational for r in self.ref),
            "complete": sum(r.complete is True for r in self.ref),
            "ambiguous": sum(r.complete is None for r in self.ref),
        }
        return f"{n} cases, reference counts {count}"


@pytest.fixture(scope="module")
def agreement() -> Agreement:
    return Agreement(make_cases(seed=20240611, n_per_cell=N_PER_CELL))


# ----------------------------------------------------------------------------- point fingers


def test_case_mix_is_not_trivial(agreement):
    ref = agreement.ref
    n = len(ref)
    print(agreement.summary())
    assert n == len(OBJECT_KINDS) * len(PLACEMENT_KINDS) * N_PER_CELL >= 500
    n_invalid = sum(not r.valid for r in ref)
    n_trans = sum(r.translational for r in ref)
    n_complete = sum(r.complete is True for r in ref)
    n_trans_only = sum(r.translational and r.complete is False for r in ref)
    assert n_invalid >= 20, "the random kind should produce some penetrations"
    assert n_trans >= 0.15 * n, f"only {n_trans} translational cages"
    assert n_complete >= 0.05 * n, f"only {n_complete} complete cages"
    assert n_trans_only >= 0.03 * n, f"only {n_trans_only} cages that escape by rotation"
    kinds_with_cages = {c.obj_kind for c, r in zip(agreement.cases, ref) if r.complete}
    assert len(kinds_with_cages) >= 3
    # reference self-consistency: complete => translational => valid
    for r in ref:
        assert (not r.complete) or r.translational
        assert (not r.translational) or r.valid


def test_validity_agrees(agreement):
    rows = agreement.disagreements("valid")
    assert not rows, _report("valid", rows, len(agreement.cases))


def test_translational_agrees(agreement):
    rows = agreement.disagreements("translational")
    assert not rows, _report("translational", rows, len(agreement.cases))


def test_margin_agrees(agreement):
    rows = agreement.disagreements("margin")
    assert not rows, _report("Exp. (5) margin (tol 1e-7 m)", rows, len(agreement.cases))


def test_complete_agrees(agreement):
    n = len(agreement.cases)
    n_amb = sum(r.complete is None for r in agreement.ref)
    print(f"complete cage: reference ambiguous in {n_amb} of {n} cases")
    assert n_amb < 0.05 * n
    rows = agreement.disagreements("complete")
    assert not rows, _report("complete", rows, n)


def test_evaluate_batch_matches_per_call():
    rng = np.random.default_rng(99)
    n_checked = n_trans = 0
    for k in range(40):
        V = random_object(rng, OBJECT_KINDS[k % len(OBJECT_KINDS)])
        F = np.stack([placement(rng, V, PLACEMENT_KINDS[j % 4]) for j in range(12)])
        for r in (0.0, 0.004) if k % 4 == 0 else (0.0,):
            shape = analytic.ConvexShape(V, finger_radius=r)
            evb = analytic.evaluate_batch(shape, F)
            for field in ("valid", "translational", "complete", "margin"):
                assert np.shape(getattr(evb, field)) == (len(F),)
            for j, f in enumerate(F):
                ev = analytic.evaluate(shape, f)
                assert bool(evb.valid[j]) == bool(ev.valid)
                assert bool(evb.translational[j]) == bool(ev.translational)
                assert bool(evb.complete[j]) == bool(ev.complete)
                assert float(evb.margin[j]) == pytest.approx(float(ev.margin), abs=1e-12)
                n_checked += 1
                n_trans += bool(ev.translational)
    assert n_checked >= 500 and n_trans >= 40


# ----------------------------------------------------------------------------- disc fingers


@pytest.fixture(scope="module")
def disc_cases() -> list[Case]:
    return make_disc_cases(seed=7, n=60)


def test_disc_finger_margin_is_point_margin_plus_2r(disc_cases):
    rows = []
    for c in disc_cases:
        shape = analytic.ConvexShape(c.vertices, finger_radius=c.r)
        got = float(analytic.breaking_margin(shape, c.fingers))
        want = ref_margin(c.vertices, c.fingers) + 2.0 * c.r  # exact identity
        if not abs(got - want) <= MARGIN_TOL_M:
            rows.append((c, want, got))
        # the reference's direct route (D of the dilated object) agrees to its sagitta
        assert ref_margin(c.vertices, c.fingers, c.r) == pytest.approx(want, abs=1e-8)
    assert not rows, _report("disc-finger margin", rows, len(disc_cases))


def _disc_reference(c: Case) -> tuple[bool, bool | None]:
    """(translational, complete) of the reference on the dilated object, each None when the
    verdict changes with the radius perturbed by DISC_BAND_M (the fast evaluator replaces the arcs
    of the dilated object by chords, so verdicts that close to a decision boundary are not
    judged); a perturbation that makes the placement invalid is not used."""
    verdicts = []
    for dr in (0.0, -DISC_BAND_M, DISC_BAND_M):
        rr = c.r + dr
        if dr and not ref_valid(c.vertices, c.fingers, rr):
            continue
        verdicts.append(
            (ref_translational(c.vertices, c.fingers, rr), ref_complete(c.vertices, c.fingers, rr))
        )
    trans = {v[0] for v in verdicts}
    comp = {v[1] for v in verdicts}
    return (
        verdicts[0][0] if len(trans) == 1 else None,
        verdicts[0][1] if len(comp) == 1 else None,
    )


def test_disc_finger_verdicts_agree(disc_cases):
    rows = []
    n_amb = n_trans = n_complete = 0
    for c in disc_cases:
        trans, comp = _disc_reference(c)
        via_ev, alone = fast_verdicts(c)
        assert via_ev.valid == ref_valid(c.vertices, c.fingers, c.r), c.repro()
        n_amb += trans is None or comp is None
        n_trans += bool(trans)
        n_complete += bool(comp)
        for got in (via_ev, alone):
            if trans is not None and got.translational != trans:
                rows.append((c, ("translational", trans), got.translational))
            if comp is not None and got.complete != comp:
                rows.append((c, ("complete", comp), got.complete))
    print(
        f"disc fingers: {len(disc_cases)} cases, {n_trans} translational, {n_complete} complete,"
        f" {n_amb} ambiguous within {DISC_BAND_M} m"
    )
    assert n_trans >= 8 and n_complete >= 3
    assert n_amb <= 0.25 * len(disc_cases)
    assert not rows, _report("disc-finger verdicts", rows, len(disc_cases))


# ----------------------------------------------------------------------------- larger run


LARGE_PARTS = 5


@pytest.mark.slow
@pytest.mark.parametrize("part", range(LARGE_PARTS))
def test_agreement_large(part):
    """Five times the default run, other seeds: five parts of the default run's size and mix,
    each on a seed of its own, so that a test run on more cores than two spreads them out
    (drawing all 3,200 cases takes 8 s, so no part draws another's)."""
    cases = make_cases(seed=1234567 + part, n_per_cell=N_PER_CELL)
    ag = Agreement(cases)
    print(ag.summary())
    n = len(ag.cases)
    assert sum(r.complete is None for r in ag.ref) < 0.05 * n
    for field in ("valid", "translational", "margin", "complete"):
        rows = ag.disagreements(field)
        assert not rows, _report(field, rows, n)


def test_the_complete_breaking_margin_breaks_where_the_reference_says():
    """The margin is where a break begins: on drawn complete cages (convex polygons 2-25 cm,
    point fingers up to 5% of sqrt(area) off three edges), some ray of the margin's search
    moves one finger by 1.000001 times the margin to a placement that the kernel and the
    reference both call not complete, and by 0.999 times it to one that both call complete;
    and no searched ray breaks the cage (by the kernel) at 0.25, 0.5, 0.9 or 0.999 of the
    margin."""
    import inspect

    from analytic.margin import complete_breaking_margin
    from experiments.rotation_range_accuracy import draw_case

    n = inspect.signature(complete_breaking_margin).parameters["n_directions"].default
    ang = np.linspace(0.0, 2 * np.pi, n, endpoint=False)  # the margin's default rays
    rays = [(i, d) for i in range(3) for d in np.c_[np.cos(ang), np.sin(ang)]]
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(400):  # about 100 draws give the six cages
        case = draw_case(rng, 0.05)
        if case is None or not analytic.evaluate(case.shape, case.fingers).complete:
            continue
        m = complete_breaking_margin(case.shape, case.fingers)

        def moved(i, d, factor, f=case.fingers, m=m):
            g = f.copy()
            g[i] += factor * m * d
            return g

        def breaks(g, shape=case.shape):
            ev = analytic.evaluate(shape, g)
            return ev.valid and not ev.complete

        for factor in (0.25, 0.5, 0.9, 0.999):
            assert not any(breaks(moved(i, d, factor)) for i, d in rays), (factor, m)
        breaking = [(i, d) for i, d in rays if breaks(moved(i, d, 1.000001))]
        assert breaking, f"no ray breaks at the margin {m}: {case.shape.vertices.tolist()}"
        i, d = breaking[0]
        assert ref_complete(case.shape.vertices, moved(i, d, 1.000001)) is False
        assert ref_complete(case.shape.vertices, moved(i, d, 0.999)) is True
        checked += 1
        if checked == 6:
            break
    assert checked == 6
