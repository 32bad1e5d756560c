"""The pair tests of Lemma 1 and the opening search on their fast paths, against the plain
scans they replaced (kept here, written from the kernels' docstrings): whether a finger pair's
difference ``d`` lies deeper than ``PAIR_TOL`` inside ``D`` (every edge, the largest
violation), where the ray along ``d`` leaves ``D`` (every edge in order, the first it leaves
through) and the first opening angles (every edge). The fast paths take ``D``'s edges by
ascending offset and stop early, and find the edge by bisection on the vertices' angles; the
answers must be bitwise the same."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from analytic import ConvexShape
from analytic._kernels import (
    PAIR_TOL,
    _first_openings,
    max_violation,
    pair_inside,
    pair_point,
    pair_point_scan,
    vertex_angles,
)

TWO_PI = 2.0 * math.pi
#: The random objects of the tests: :func:`_shape`'s arguments.
SHAPES = dict(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(3, 40),
    r=st.sampled_from([0.0, 0.002, 0.005, 0.01]),
)


def _shape(seed: int, n: int, r: float) -> ConvexShape:
    """A random convex object (an ellipse's points, or a Gaussian cloud's hull), metres."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        a = np.sort(rng.uniform(0, TWO_PI, n))
        pts = np.stack([np.cos(a) * rng.uniform(0.3, 1.0), np.sin(a)], axis=1) * 0.05
    else:
        pts = rng.normal(size=(max(n, 3), 2)) * 0.03
    return ConvexShape(pts, finger_radius=r)


def _differences(shape: ConvexShape, rng: np.random.Generator, k: int) -> np.ndarray:
    """``(k, 2)`` pair differences from well inside ``D`` to well outside, some of them on
    ``D``'s boundary (a vertex, or an edge's point, scaled by 1 +- 1e-12) and along its
    vertices' directions, where a scan and a bisection could part."""
    t = shape._kernel_tables
    dv = t.diff_vertices
    scale = np.abs(dv).max()
    out = [rng.normal(size=(k, 2)) * scale * rng.uniform(0.1, 1.5, (k, 1))]
    pick = rng.integers(0, len(dv), k)
    lam = rng.uniform(0, 1, (k, 1))
    edge = (1 - lam) * dv[pick] + lam * dv[(pick + 1) % len(dv)]
    out.append(edge * (1 + rng.choice([-1e-12, 0.0, 1e-12, -1e-3], (k, 1))))
    out.append(dv[pick] * rng.uniform(0.2, 0.999, (k, 1)))  # along a vertex's direction
    return np.concatenate(out)


@settings(max_examples=60, deadline=None)
@given(**SHAPES)
def test_pair_inside_is_the_largest_violation_below_the_tolerance(seed, n, r):
    shape = _shape(seed, n, r)
    t = shape._kernel_tables
    for dx, dy in _differences(shape, np.random.default_rng(seed), 200):
        full = max_violation(t.diff_normals, t.diff_offsets, dx, dy) < -PAIR_TOL
        assert pair_inside(t.diff_normals, t.diff_offsets, t.diff_offset_order, dx, dy) == full


@settings(max_examples=60, deadline=None)
@given(**SHAPES)
def test_pair_point_by_bisection_is_the_scans_point(seed, n, r):
    shape = _shape(seed, n, r)
    t = shape._kernel_tables
    args = (t.eval_vertices, t.diff_vertices, t.diff_i, t.diff_j)
    inside = 0
    for dx, dy in _differences(shape, np.random.default_rng(seed), 200):
        if not pair_inside(t.diff_normals, t.diff_offsets, t.diff_offset_order, dx, dy):
            continue  # the kernels ask for the point of overlapping pairs only
        inside += 1
        fast = pair_point(dx, dy, *args, t.diff_vertex_angles)
        assert fast == pair_point_scan(dx, dy, *args)
    assert inside > 0


@njit(cache=False, error_model="numpy")
def _openings_scan(F, DN, DW, DA):
    """The first opening angles ``(ccw, cw)`` over every edge of ``D``: the kernel's loop
    before it took the edges by offset, compiled the same way (numba's float remainder and
    libm, so that the comparison can be bitwise)."""
    op = om = math.inf
    for i in range(3):
        j = (i + 1) % 3
        dx, dy = F[i, 0] - F[j, 0], F[i, 1] - F[j, 1]
        dn = math.hypot(dx, dy)
        delta = math.atan2(dy, dx)
        for k in range(len(DN)):
            w = DW[k] - PAIR_TOL
            if w >= dn:
                continue
            ac = math.acos(w / dn)
            th = (-ac - (DA[k] - delta)) % TWO_PI
            if th < op:
                op = th
            th = ((DA[k] - delta) - ac) % TWO_PI
            if th < om:
                om = th
    return op, om


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(3, 40),
    r=st.sampled_from([0.0, 0.005]),
    spread=st.floats(0.5, 1.6),
)
def test_first_openings_by_offset_are_the_full_scans(seed, n, r, spread):
    shape = _shape(seed, n, r)
    t = shape._kernel_tables
    rng = np.random.default_rng(seed)
    reach = np.linalg.norm(shape.vertices - shape.centroid, axis=1).max() + r
    for _ in range(50):
        ang = rng.uniform(0, TWO_PI) + np.array([0.0, 2.1, 4.2]) + rng.normal(0, 0.3, 3)
        rad = reach * spread * rng.uniform(0.7, 1.0, 3)
        F = np.ascontiguousarray(np.stack([np.cos(ang) * rad, np.sin(ang) * rad], axis=1))
        DN, DW, DA = t.diff_normals, t.diff_offsets, t.diff_normal_angles
        assert _first_openings(F, DN, DW, DA, t.diff_offset_order) == _openings_scan(F, DN, DW, DA)


def test_the_offset_order_and_vertex_angles_by_hand():
    # the unit square's D is the square of side 2 (offsets 1 each, vertices at the four
    # diagonals): a stable order keeps the edges as they are; the vertex angles rise from
    # atan2 of the first by a quarter turn each
    s = ConvexShape([[0, 0], [1, 0], [1, 1], [0, 1]])
    t = s._kernel_tables
    assert np.allclose(t.diff_offsets, 1.0)
    assert t.diff_offset_order.tolist() == [0, 1, 2, 3]
    a = t.diff_vertex_angles
    assert np.allclose(np.diff(a), math.pi / 2) and a[-1] - a[0] < TWO_PI
    assert a[0] == pytest.approx(math.atan2(t.diff_vertices[0, 1], t.diff_vertices[0, 0]))
    # a difference of 0.9 along x is inside (depth 0.1); 1.0 is on the edge, not inside
    args = (t.diff_normals, t.diff_offsets, t.diff_offset_order)
    assert pair_inside(*args, 0.9, 0.0) and not pair_inside(*args, 1.0, 0.0)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(3, 60))
def test_vertex_angles_rise_by_less_than_a_turn(seed, n):
    t = _shape(seed, n, 0.003)._kernel_tables
    a = vertex_angles(np.ascontiguousarray(t.diff_vertices))
    assert np.array_equal(a, t.diff_vertex_angles)
    assert np.all(np.diff(a) > 0) and a[-1] - a[0] < TWO_PI
    back = np.arctan2(t.diff_vertices[:, 1], t.diff_vertices[:, 0])
    assert np.allclose(np.mod(a - back + math.pi, TWO_PI) - math.pi, 0.0, atol=1e-12)
