"""The slow reference (tests/reference_cage.py) against answers worked out by hand.

Only when these pass is the reference trusted to judge the fast evaluator
(tests/test_reference_agreement.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_cage import (
    OPEN_EPS_M,
    CSpace,
    difference_body,
    eroded_vertices,
    object_polygon,
    ref_complete,
    ref_complete_sampled,
    ref_margin,
    ref_translational,
    ref_valid,
)
from shapely.geometry import Point

S = 0.1  # (metres) side of the test triangle / square


def regular_polygon(n: int, circumradius: float, phase: float = 0.0) -> np.ndarray:
    t = phase + 2.0 * np.pi * np.arange(n) / n
    return circumradius * np.stack([np.cos(t), np.sin(t)], axis=1)


def equilateral(s: float = S) -> np.ndarray:
    return np.array([[0.0, 0.0], [s, 0.0], [s / 2.0, s * math.sqrt(3.0) / 2.0]])


def outward_normals(V: np.ndarray) -> np.ndarray:
    E = np.roll(V, -1, axis=0) - V
    return np.stack([E[:, 1], -E[:, 0]], axis=1) / np.hypot(E[:, 0], E[:, 1])[:, None]


def rigid(X: np.ndarray, angle: float, shift) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return X @ np.array([[c, -s], [s, c]]).T + np.asarray(shift)


# ----------------------------------------------------------------- equilateral triangle


def test_equilateral_midpoints_hand_values():
    """Fingers at the edge midpoints touch with outward normals 120 deg apart: they positively
    span the plane, so at theta = 0 the free set is the single point t = 0 (immobilised), which
    is bounded: a translational cage.

    Margin: D = A + (-A) is the regular hexagon with vertices at the +-edge vectors
    (circumradius s, apothem s sqrt(3)/2).  p_i - p_j is half an edge vector: radius s/2 towards a
    hexagon vertex, so its distance to the two adjacent hexagon edges is (s - s/2) sin 60 deg =
    s sqrt(3)/4.

    Complete: rotating by any small delta about the centre keeps each edge line at the inradius
    a but leaves finger k at depth a (1 - cos delta) inside it; summing the three edge constraints
    n_k(delta) . (p_k - c - t) >= a with sum_k n_k(delta) = 0 gives 3 a cos(delta) >= 3 a,
    impossible.  So no free configuration exists at delta != 0 near 0 and the component of
    (0, 0) is the point itself: a complete cage (second-order immobilisation).
    """
    A = equilateral()
    F = (A + np.roll(A, -1, axis=0)) / 2.0
    assert ref_valid(A, F)
    assert ref_translational(A, F)
    assert ref_margin(A, F) == pytest.approx(S * math.sqrt(3.0) / 4.0, abs=1e-12)
    assert ref_complete(A, F) is True
    assert ref_complete_sampled(A, F) is True


@pytest.mark.parametrize("delta", [0.0005, 0.002, 0.005])
def test_equilateral_midpoints_pushed_out_margin_closed_form(delta):
    """The hexagon D has outward normals +-n_k (the triangle's edge normals) and support
    h = s sqrt(3)/2 (the triangle's height) in each, so for x inside D the distance to its boundary
    is s sqrt(3)/2 - max_k |n_k . x|."""
    A = equilateral()
    N = outward_normals(A)
    F = (A + np.roll(A, -1, axis=0)) / 2.0 + delta * N
    expected = min(
        S * math.sqrt(3.0) / 2.0 - np.max(np.abs(N @ (F[i] - F[j])))
        for i, j in ((0, 1), (1, 2), (2, 0))
    )
    assert expected > 0.0
    assert ref_margin(A, F) == pytest.approx(expected, abs=1e-12)
    assert ref_translational(A, F)  # the hole around t = 0 just got bigger


def test_triangle_with_three_edge_contacts_is_translationally_caged():
    """Contacts on all three edges of any triangle: the outward edge normals of a triangle always
    positively span the plane (they sum to zero when weighted by edge lengths)."""
    rng = np.random.default_rng(0)
    A = np.array([[0.0, 0.0], [0.12, 0.01], [0.03, 0.07]])
    for _ in range(10):
        u = rng.uniform(0.05, 0.95, 3)
        F = A + u[:, None] * (np.roll(A, -1, axis=0) - A)
        assert ref_valid(A, F)
        assert ref_translational(A, F)


def test_regular_hexagon_alternate_midpoints_complete():
    """Same argument as the triangle: fingers at the midpoints of three alternate edges of a
    regular hexagon (normals 120 deg apart, summing to zero) are second-order immobilising."""
    A = regular_polygon(6, 0.05)
    M = (A + np.roll(A, -1, axis=0)) / 2.0
    F = M[[0, 2, 4]]
    assert ref_translational(A, F)
    assert ref_complete(A, F) is True


# ----------------------------------------------------------------- square, parallelogram


def _square_margin(F: np.ndarray, s: float) -> float:
    """D of the axis-aligned square of side s is the square [-s, s]^2: a pair inside has
    distance s - max(|dx|, |dy|) to its boundary; outside, minus its distance to the square."""
    vals = []
    for i, j in ((0, 1), (1, 2), (2, 0)):
        dx, dy = np.abs(F[i] - F[j])
        if max(dx, dy) <= s:
            vals.append(s - max(dx, dy))
        else:
            vals.append(-math.hypot(max(dx - s, 0.0), max(dy - s, 0.0)))
    return min(vals)


def test_square_cannot_be_translationally_caged():
    """At a fixed orientation the C-obstacles of a square are three translates of one axis-aligned
    square.  Boxes have Helly number 2: if every pair overlaps, all three share a point, and the
    union of three convex sets with a common point has no hole.  So three point fingers never
    cage a square (nor, by an affine map, any parallelogram) translationally, let alone
    completely -- even when every pair overlaps and Exp. (5) is positive."""
    A = np.array([[0.0, 0.0], [S, 0.0], [S, S], [0.0, S]])
    rng = np.random.default_rng(1)
    placements = [
        np.array([[0.5 * S, 0.0], [S, 0.5 * S], [0.3 * S, S]]),  # contacts, normals don't span
        np.array([[0.5 * S, -0.0005], [-0.0005, 0.5 * S], [S + 0.0003, S + 0.0003]]),
        np.array([[0.4 * S, -0.001], [-0.001, 0.6 * S], [0.7 * S, 0.7 * S + 0.2 * S]]),
    ]
    checked_positive_margin = 0
    while len(placements) < 60:
        F = rng.uniform(-0.3 * S, 1.3 * S, (3, 2))
        if ref_valid(A, F):
            placements.append(F)
    for F in placements:
        m = ref_margin(A, F)
        assert m == pytest.approx(_square_margin(F, S), abs=1e-12)
        checked_positive_margin += m > 0.0
        assert not ref_translational(A, F)
        assert ref_complete(A, F) is False
    assert checked_positive_margin >= 5  # the Helly argument, not just separated pairs

    P = A @ np.array([[1.0, 0.0], [0.6, 1.0]]).T  # a parallelogram (shear of the square)
    for F in placements[:20]:
        Fp = F @ np.array([[1.0, 0.0], [0.6, 1.0]]).T
        if ref_valid(P, Fp):
            assert not ref_translational(P, Fp)


def test_square_with_disc_fingers_can_be_caged():
    """Dilating the square by a disc radius rounds its corners, so the Helly argument no longer
    applies: disc fingers touching three sides near the corners (normals from the rounded
    corners positively span) form a translational cage."""
    r = 0.01
    A = np.array([[0.0, 0.0], [S, 0.0], [S, S], [0.0, S]])
    d = r / math.sqrt(2.0)
    F = np.array([[0.5 * S, -r], [-d, S + d], [S + d, S + d]])  # bottom; top-left, top-right arcs
    assert ref_valid(A, F, r)
    assert ref_translational(A, F, r)
    assert not ref_translational(A, F)  # with point fingers the same points do not cage


# ----------------------------------------------------------------- disc-like 48-gon


R48 = 0.05


def _fingers_120(radius: float, phase: float = 0.3) -> np.ndarray:
    ang = phase + np.radians([90.0, 210.0, 330.0])
    return radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)


def _polygon_margin_closed_form(n: int, R: float, F: np.ndarray) -> float:
    """A regular n-gon (n even) is centrally symmetric, so D = 2 A: outward normals at the edge
    directions, support 2 R cos(pi/n).  Inside distance = min_k (2 R cos(pi/n) - n_k . x)."""
    N = outward_normals(regular_polygon(n, R))
    return min(
        float(np.min(2.0 * R * math.cos(math.pi / n) - N @ (F[i] - F[j])))
        for i, j in ((0, 1), (1, 2), (2, 0))
    )


@pytest.mark.parametrize("delta", [0.0005, 0.002, 0.006])
def test_48gon_three_fingers_at_120_deg_complete(delta):
    """The 48-gon stays inside its circumcircle (radius R) at every orientation, so fingers at
    radius R + delta leave t = 0 free for all theta.  Each pair is sqrt(3)(R + delta) apart, less
    than the apothem 2 R cos(pi/48) of D = 2 A while delta < 0.152 R, so every pair's obstacles
    overlap at every orientation: the ring of obstacles surrounds t = 0 for all theta -- the hole
    persists through a full turn (rotation is free, escape is not): a complete cage."""
    A = regular_polygon(48, R48)
    F = _fingers_120(R48 + delta)
    assert ref_valid(A, F)
    assert ref_margin(A, F) == pytest.approx(_polygon_margin_closed_form(48, R48, F), abs=1e-12)
    assert ref_margin(A, F) > 0.0
    assert ref_translational(A, F)
    assert ref_complete(A, F) is True


def test_48gon_fingers_too_far_apart_escape():
    """With delta > 0.152 R the pairs no longer overlap (margin < 0): not caged."""
    A = regular_polygon(48, R48)
    F = _fingers_120(R48 * 1.2)
    assert ref_margin(A, F) == pytest.approx(_polygon_margin_closed_form(48, R48, F), abs=1e-12)
    assert ref_margin(A, F) < 0.0
    assert not ref_translational(A, F)
    assert ref_complete(A, F) is False


def test_48gon_sampled_follow_agrees_on_full_turn():
    A = regular_polygon(48, R48)
    F = _fingers_120(R48 + 0.002)
    assert ref_complete_sampled(A, F, step_deg=0.5) is True


# ----------------------------------------------------------------- far apart, collinear


def test_fingers_far_apart():
    """Fingers 0.3 m from a 0.1 m square: every pair is at least 0.5 m apart along some axis,
    further than the square's width 0.1 m, so no pair of C-obstacles meets."""
    A = np.array([[0.0, 0.0], [S, 0.0], [S, S], [0.0, S]])
    F = np.array([[-0.3, -0.3], [0.4, -0.3], [0.05, 0.45]])
    m = ref_margin(A, F)
    assert m == pytest.approx(_square_margin(F, S), abs=1e-12)
    # closest pair: (-0.3,-0.3)-(0.05,0.45): dx = 0.35, dy = 0.75 -> -hypot(0.25, 0.65)
    assert m == pytest.approx(-math.hypot(0.25, 0.65), abs=1e-12)
    assert not ref_translational(A, F)
    assert ref_complete(A, F) is False


@pytest.mark.parametrize("shape", ["triangle", "hexagon", "48gon"])
def test_collinear_fingers_never_cage(shape):
    """The C-obstacles p_i - A are translates of one convex set; if the translation vectors are
    collinear, with p_2 between p_1 and p_3, any point of C_1 and C_3 in common is also in C_2
    (convexity), so pairwise overlap implies a triple point and no hole."""
    A = {
        "triangle": equilateral(),
        "hexagon": regular_polygon(6, 0.05),
        "48gon": regular_polygon(48, 0.05),
    }[shape]
    A = A - A.mean(axis=0)
    rng = np.random.default_rng(2)
    tried = 0
    for _ in range(40):
        u = rng.normal(size=2)
        u /= np.linalg.norm(u)
        base = rng.uniform(-0.08, 0.08, 2)
        F = base + np.sort(rng.uniform(-0.12, 0.12, 3))[:, None] * u
        if not ref_valid(A, F):
            continue
        tried += 1
        assert not ref_translational(A, F)
        assert ref_complete(A, F) is False
    # fingers on a tangent line, touching the object: valid, still not caged
    Fl = np.array([[-0.2, 0.0], [0.0, 0.0], [0.2, 0.0]]) + np.array([0.0, A[:, 1].min()])
    assert ref_valid(A, Fl) and not ref_translational(A, Fl)
    assert tried >= 10


# ----------------------------------------------------------------- contacts, penetration


def test_snug_strip_is_not_a_cage():
    """A rectangle squeezed between two fingers on its long sides (p1 - p2 on dD) with a third
    finger touching a short side: normals (0, +-1) and (-1, 0) do not positively span.  The free
    set at theta = 0 is a segment (not a region) leading away from the third finger -- the
    open-obstacle semantics must see it."""
    A = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.02], [0.0, 0.02]])
    F = np.array([[0.07, 0.0], [0.11, 0.02], [0.0, 0.01]])
    assert ref_valid(A, F)
    assert ref_margin(A, F) == pytest.approx(0.0, abs=1e-15)
    assert not ref_translational(A, F)


def test_penetration_and_contact_tolerance():
    A = equilateral()
    F = (A + np.roll(A, -1, axis=0)) / 2.0
    N = outward_normals(A)
    assert ref_valid(A, F - 0.5e-9 * N)  # within the contact tolerance: still a contact
    bad = F.copy()
    bad[1] -= 1e-6 * N[1]  # 1 micron inside: a penetration
    assert not ref_valid(A, bad)
    assert not ref_translational(A, bad)
    assert ref_complete(A, bad) is False
    r = 0.004  # disc fingers: valid exactly when at least r from the object
    assert ref_valid(A, F + r * N, r)
    assert not ref_valid(A, F + (r - 1e-6) * N, r)


def test_vertex_contacts_pinch():
    """Fingers exactly at vertices: the free set near t = 0 is bounded by cones; the reference's
    eroded obstacles must not lose the connection through the pinch point.  A finger at each
    vertex of a triangle: the object can move in any direction that keeps the vertices out of the
    (closed) object -- it can slide away (no cage); at theta=0 its C-obstacles meet pairwise in
    single points only (p_i - p_j is a vertex of D), so no pair's interiors overlap."""
    A = equilateral()
    assert ref_valid(A, A)
    assert ref_margin(A, A) == pytest.approx(0.0, abs=1e-15)
    assert not ref_translational(A, A)


# ----------------------------------------------------------------- building blocks


def test_erosion_moves_every_edge_by_eps():
    A = object_polygon(np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.00005], [0.05, 0.07]]))
    E = eroded_vertices(A, OPEN_EPS_M)
    for v in E:
        assert A.exterior.distance(Point(*v)) >= OPEN_EPS_M * (1 - 1e-6)
        assert A.contains(Point(*v))
    assert A.area - object_polygon(E).area == pytest.approx(A.length * OPEN_EPS_M, rel=1e-3)


def test_difference_body_support_is_width():
    """The support function of D = A + (-A) in direction u is the width of A along u."""
    rng = np.random.default_rng(3)
    V = object_polygon(rng.uniform(-0.05, 0.05, (9, 2)))
    Vv = np.asarray(V.exterior.coords)[:-1]
    D = np.asarray(difference_body(Vv).exterior.coords)[:-1]
    for a in np.linspace(0.0, 2 * np.pi, 37):
        u = np.array([math.cos(a), math.sin(a)])
        assert np.max(D @ u) == pytest.approx(np.ptp(Vv @ u), abs=1e-15)


def test_disc_finger_margin_is_point_margin_plus_2r():
    """D of the dilated object is D + disc(2r), so every inside distance grows by exactly 2r and
    every outside one shrinks by 2r.  Cross-check against the difference body of the buffered
    polygon itself (polygonal arcs: agrees to the sagitta)."""
    rng = np.random.default_rng(4)
    for _ in range(8):
        A = np.asarray(object_polygon(rng.uniform(-0.05, 0.05, (8, 2))).exterior.coords)[:-1]
        F = rng.uniform(-0.08, 0.08, (3, 2))
        r = rng.uniform(0.001, 0.01)
        m0, mr = ref_margin(A, F), ref_margin(A, F, r)
        assert mr == pytest.approx(m0 + 2 * r, abs=1e-8)
        Ar = np.asarray(object_polygon(A, r).exterior.coords)[:-1]
        assert ref_margin(Ar, F) == pytest.approx(mr, abs=2e-6)


def test_cspace_pair_slack_sign_matches_overlap():
    rng = np.random.default_rng(5)
    A = rng.uniform(-0.05, 0.05, (7, 2))
    for _ in range(20):
        F = rng.uniform(-0.1, 0.1, (3, 2))
        cs = CSpace(A, F)
        for theta in (0.0, 0.7, -2.0):
            obs = cs.obstacles(theta)
            for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
                overlap = obs[i].intersection(obs[j]).area > 1e-14
                slack = cs.pair_slack(theta)[k]
                if abs(slack) > 1e-9:
                    assert overlap == (slack > 0)


# ----------------------------------------------------------------- invariance, consistency


def _random_convex(rng, n_pts=10, size=0.1):
    pts = rng.uniform(-size / 2, size / 2, (n_pts, 2))
    return np.asarray(object_polygon(pts).exterior.coords)[:-1]


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _caging_triplet(rng, V, max_offset=0.001):
    """Three boundary points whose outward normals positively span, pushed out a little."""
    E = np.roll(V, -1, axis=0) - V
    L = np.hypot(E[:, 0], E[:, 1])
    N = np.stack([E[:, 1], -E[:, 0]], axis=1) / L[:, None]
    while True:
        k = rng.choice(len(V), 3, p=L / L.sum())
        n = N[k]
        c = [_cross(n[(i + 1) % 3] - n[i], -n[i]) for i in range(3)]
        if all(x > 1e-9 for x in c) or all(x < -1e-9 for x in c):
            u = rng.uniform(0.05, 0.95, 3)
            return V[k] + u[:, None] * E[k] + rng.uniform(0, max_offset, (3, 1)) * n


def test_verdicts_invariant_under_rigid_motion_and_relabelling():
    rng = np.random.default_rng(6)
    for _ in range(12):
        V = _random_convex(rng)
        F = _caging_triplet(rng, V)
        base = (ref_translational(V, F), ref_complete(V, F), ref_margin(V, F))
        ang, shift = rng.uniform(0, 2 * np.pi), rng.uniform(-0.5, 0.5, 2)
        moved = (
            ref_translational(rigid(V, ang, shift), rigid(F, ang, shift)),
            ref_complete(rigid(V, ang, shift), rigid(F, ang, shift)),
            ref_margin(rigid(V, ang, shift), rigid(F, ang, shift)),
        )
        perm = F[[2, 0, 1]]
        relabelled = (ref_translational(V, perm), ref_complete(V, perm), ref_margin(V, perm))
        for other in (moved, relabelled):
            assert other[0] == base[0]
            if base[1] is not None and other[1] is not None:
                assert other[1] == base[1]
            assert other[2] == pytest.approx(base[2], abs=1e-12)


def test_complete_implies_translational_and_follows_agree():
    """The certified follow (ref_complete) against the plain fixed-step one, and complete =>
    translational, on random near-contact triplets that are translational cages."""
    rng = np.random.default_rng(7)
    n_cage = n_complete = n_escape = 0
    while n_cage < 25:
        V = _random_convex(rng, n_pts=int(rng.integers(3, 14)))
        F = _caging_triplet(rng, V)
        trans = ref_translational(V, F)
        comp = ref_complete(V, F)
        if comp:
            assert trans
        if not trans:
            continue
        n_cage += 1
        if comp is None:
            continue
        n_complete += comp
        n_escape += not comp
        assert ref_complete_sampled(V, F, step_deg=0.05) == comp, (V.tolist(), F.tolist())
    assert n_complete >= 3 and n_escape >= 3
