"""The evaluator on cases worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analytic import (
    ConvexShape,
    breaking_margin,
    complete_cage,
    evaluate,
    evaluate_batch,
    translational_batch,
    translational_cage,
)
from analytic._kernels import PAIR_TOL

A = 0.1  # side of the test triangle and square, metres
R_IN = A / (2 * math.sqrt(3))  # inradius of the equilateral triangle


def equilateral(side=A):
    return ConvexShape([[0, 0], [side, 0], [side / 2, side * math.sqrt(3) / 2]])


def pushed_midpoints(shape: ConvexShape, gap: float) -> np.ndarray:
    """Edge midpoints of ``shape`` moved outward by ``gap`` along the edge normals."""
    v = shape.vertices
    mids = 0.5 * (v + np.roll(v, -1, axis=0))
    e = np.roll(v, -1, axis=0) - v
    n = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
    return mids + gap * n


def regular(n_sides, radius, phase=0.0):
    a = phase + np.arange(n_sides) * 2 * np.pi / n_sides
    return ConvexShape(radius * np.c_[np.cos(a), np.sin(a)])


class TestEquilateralTriangle:
    def test_midpoint_contacts_cage(self):
        tri = equilateral()
        ev = evaluate(tri, pushed_midpoints(tri, 0.0))
        assert ev.valid and ev.translational and ev.complete
        # pair vectors are half-edges (a/2) pointing at vertices of the hexagon D (at a):
        # distance to D's boundary is (a - a/2) sin 60
        assert ev.margin == pytest.approx(A / 2 * math.sin(math.pi / 3), abs=1e-12)

    @pytest.mark.parametrize("gap", [0.0005, 0.002, 0.005])
    def test_pushed_midpoints_margin_by_hand(self, gap):
        tri = equilateral()
        ev = evaluate(tri, pushed_midpoints(tri, gap))
        pair = math.sqrt(3) * (R_IN + gap)  # side of the finger triangle
        assert ev.margin == pytest.approx((A - pair) * math.sin(math.pi / 3), abs=1e-12)
        assert ev.translational and ev.complete
        # the object can turn a little, but less than the 60 degrees that bring a vertex to a
        # finger's direction
        ccw, cw = ev.rotation_range
        assert 0 < ccw < math.pi / 3 and 0 < cw < math.pi / 3
        assert ccw == pytest.approx(cw, rel=1e-6)  # mirror symmetry

    def test_midpoint_contacts_turn_only_by_tolerance(self):
        # normals at the midpoints meet at the centroid: rotation is blocked only to second
        # order, r_in (1 / cos(theta) - 1) = 1e-9 m at theta = sqrt(2e-9 / r_in)
        tri = equilateral()
        ccw, cw = evaluate(tri, pushed_midpoints(tri, 0.0)).rotation_range
        assert ccw == pytest.approx(math.sqrt(2e-9 / R_IN), rel=0.02)
        assert cw == pytest.approx(ccw, rel=1e-6)

    def test_fingers_on_vertices_are_contacts_but_no_cage(self):
        tri = equilateral()
        ev = evaluate(tri, tri.vertices)
        assert ev.valid
        assert not ev.translational and not ev.complete
        # p_i - p_j are edge vectors, i.e. vertices of D: on its boundary
        assert ev.margin == pytest.approx(0.0, abs=1e-12)

    def test_too_far_apart(self):
        tri = equilateral()
        f = pushed_midpoints(tri, 0.05)
        ev = evaluate(tri, f)
        pair = math.sqrt(3) * (R_IN + 0.05)
        # p_i - p_j points at a vertex of D (at distance a) from beyond it
        assert ev.margin == pytest.approx(A - pair, abs=1e-12)
        assert ev.margin < 0 and not ev.translational and not ev.complete
        assert 0 < ev.score <= 0.5

    def test_finger_inside_is_invalid(self):
        tri = equilateral()
        f = pushed_midpoints(tri, 0.0)
        f[1] = tri.centroid
        ev = evaluate(tri, f)
        assert not ev.valid and not ev.translational and not ev.complete
        assert ev.penetration == pytest.approx(R_IN, abs=1e-12)
        assert "finger 1" in ev.reason
        assert ev.score == pytest.approx(-1 - R_IN / tri.scale)


class TestParallelograms:
    """Three point fingers cannot cage a parallelogram (the paper needs four)."""

    @pytest.mark.parametrize(
        "verts",
        [
            [[0, 0], [A, 0], [A, A], [0, A]],
            [[0, 0], [0.2, 0], [0.2, 0.01], [0, 0.01]],  # a thin stick
            [[0, 0], [0.1, 0], [0.14, 0.05], [0.04, 0.05]],
        ],
    )
    def test_no_cage_at_side_midpoints(self, verts):
        sq = ConvexShape(verts)
        for drop in range(4):
            f = np.delete(pushed_midpoints(sq, 0.0), drop, axis=0)
            ev = evaluate(sq, f)
            assert ev.valid and not ev.translational and not ev.complete
            for gap in (1e-4, 1e-3):
                g = np.delete(pushed_midpoints(sq, gap), drop, axis=0)
                assert not translational_cage(sq, g)

    def test_square_pair_margin_by_hand(self):
        sq = ConvexShape([[0, 0], [A, 0], [A, A], [0, A]])
        f = [[0.05, -0.01], [0.11, 0.05], [0.05, 0.11]]
        # D is the square [-a, a]^2; the pair (0, 2) differs by (0, 0.12): 2 cm outside
        assert breaking_margin(sq, f) == pytest.approx(-0.02, abs=1e-12)


class TestDisc:
    def test_hole_persists_through_full_turn(self):
        disc = regular(48, 0.05)
        a = np.deg2rad([90, 210, 330])
        ev = evaluate(disc, 0.051 * np.c_[np.cos(a), np.sin(a)])
        assert ev.translational and ev.complete
        assert ev.rotation_range == (math.inf, math.inf)
        assert ev.escape_angle == (math.inf, math.inf)

    def test_fingers_too_spread(self):
        # pair distance sqrt(3) rho must stay below the longest chord (about 2 R)
        disc = regular(48, 0.05)
        a = np.deg2rad([90, 210, 330])
        assert translational_cage(disc, 0.056 * np.c_[np.cos(a), np.sin(a)])
        assert not translational_cage(disc, 0.0585 * np.c_[np.cos(a), np.sin(a)])

    def test_fingers_on_one_side_do_not_cage(self):
        disc = regular(48, 0.05)
        a = np.deg2rad([80, 90, 100])
        ev = evaluate(disc, 0.051 * np.c_[np.cos(a), np.sin(a)])
        assert ev.valid and ev.margin > 0 and not ev.translational

    def test_escape_by_rotation_angle_by_hand(self):
        # fingers 2.5 cm out: the pairs (length sqrt(3) (r_in + 2.5 cm)) point at vertices of
        # the hexagon D (inradius a sin 60); turning by psi, a pair leaves D when
        # cos(30 deg - psi) = a sin 60 / pair; the triangle cannot fit before that
        tri = equilateral()
        ev = evaluate(tri, pushed_midpoints(tri, 0.025))
        pair = math.sqrt(3) * (R_IN + 0.025)
        # (the hole counts as open once a pair is within PAIR_TOL of D's boundary)
        psi = math.pi / 6 - math.acos((A * math.sin(math.pi / 3) - PAIR_TOL) / pair)
        assert ev.translational and not ev.complete
        assert ev.escape_angle == pytest.approx((psi, psi), abs=1e-9)
        assert ev.rotation_range == (math.inf, math.inf)


class TestCollinear:
    def test_collinear_fingers_never_cage(self):
        tri = equilateral()
        f = np.array([[-0.01, -0.001], [0.05, -0.001], [0.11, -0.001]])
        ev = evaluate(tri, f)
        assert ev.valid and not ev.translational and not ev.complete
        # the pair (0, 2) is 12 cm apart along x, and D reaches 10 cm that way at this height
        assert ev.margin < 0


class TestDiscFingers:
    def test_margin_is_point_value_plus_two_r(self):
        tri = equilateral()
        f = pushed_midpoints(tri, 0.008)
        point = breaking_margin(tri, f)
        for r in (0.001, 0.004, 0.007):
            assert breaking_margin(ConvexShape(tri.vertices, finger_radius=r), f) == pytest.approx(
                point + 2 * r, abs=1e-12
            )

    def test_disc_finger_touching_dilated_object_is_valid(self):
        tri = equilateral()
        r = 0.004
        f = pushed_midpoints(tri, r)
        ev = evaluate(ConvexShape(tri.vertices, finger_radius=r), f)
        assert ev.valid and ev.translational and ev.complete
        ev_in = evaluate(ConvexShape(tri.vertices, finger_radius=r), pushed_midpoints(tri, r / 2))
        assert not ev_in.valid and ev_in.penetration == pytest.approx(r / 2, abs=1e-12)


class TestApiConsistency:
    def test_functions_agree_with_evaluate_and_batch(self):
        rng = np.random.default_rng(3)
        tri = equilateral()
        fs = pushed_midpoints(tri, 0.002) + rng.normal(0, 0.003, size=(40, 3, 2))
        batch = evaluate_batch(tri, fs)
        tb = translational_batch(tri, fs)
        for k, f in enumerate(fs):
            ev = evaluate(tri, f)
            assert ev.translational == translational_cage(tri, f) == batch.translational[k]
            assert ev.complete == complete_cage(tri, f) == batch.complete[k]
            assert ev.margin == breaking_margin(tri, f) == batch.margin[k] == tb.margin[k]
            assert ev.score == batch.score[k]
            assert ev.valid == tb.valid[k] and ev.translational == tb.translational[k]
        assert batch.translational.sum() > 5 and (~batch.translational).sum() > 5

    def test_score_orders_categories(self):
        tri = equilateral()
        s_invalid = evaluate(tri, [tri.centroid, [0.2, 0.2], [0.3, 0.0]]).score
        s_far = evaluate(tri, pushed_midpoints(tri, 0.05)).score
        near = evaluate(tri, pushed_midpoints(tri, 0.025))
        assert near.translational and not near.complete
        s_near = near.score
        s_cage = evaluate(tri, pushed_midpoints(tri, 0.002)).score
        assert s_invalid < 0 < s_far < s_near <= 1 < s_cage

    def test_complete_margin_on_request(self):
        tri = equilateral()
        f = pushed_midpoints(tri, 0.002)
        assert evaluate(tri, f).complete_margin is None
        ev = evaluate(tri, f, complete_margin=True)
        assert 0 < ev.complete_margin <= ev.margin + 1e-9
        # moving a finger by less than the complete margin keeps the complete cage
        rng = np.random.default_rng(0)
        for _ in range(20):
            g = f.copy()
            i = rng.integers(3)
            u = rng.normal(size=2)
            g[i] += 0.9 * ev.complete_margin * u / np.linalg.norm(u)
            e2 = evaluate(tri, g)
            assert (not e2.valid) or e2.complete
        assert evaluate(tri, pushed_midpoints(tri, 0.05), complete_margin=True).complete_margin == 0
