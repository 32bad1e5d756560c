"""The pair test of Lemma 1 and the opening search on their fast paths, against the plain
scans they replaced (kept here, written from the kernels' docstrings): whether a finger pair's
difference ``d`` lies deeper than ``PAIR_TOL`` inside ``D`` (every edge, the largest
violation) and the first opening angles (every edge). The fast paths read ``D``'s edges by
ascending offset and stop early; the answers must be bitwise the same."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from analytic import ConvexShape
from analytic._kernels import (
    PAIR_TOL,
    _first_openings,
    max_violation,
    pair_inside,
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
    vertices' directions."""
    t = shape._kernel_tables
    dv = t.diff_vertices
    scale = np.abs(dv).max()
    out = [rng.normal(size=(k, 2)) * scale * rng.uniform(0.1, 1.5, (k, 1))]
    pick = rng.integers(0, len(dv), k)
    lam = rng.uniform(0, 1, (k, 1))
    edge = (1 - lam) * dv[pick] + lam * dv[(pick + 1) % len(dv)]
    out.append(edge * (1 + rng.choice([-1e-12, 0.0, 1e-12, -1e-3], (k, 1))))
    out.append(dv[pick] * rng.uniform(0.2, 0.999, (k, 1)))  # along a vertex's direction
    # at the distance of D's nearest edge, where the fast path's bound decides: along that
    # edge's normal (on the edge) and in random directions
    near = t.diff_offset_order[0]
    h = t.diff_offsets[near]
    ang = rng.uniform(0, TWO_PI, k)
    unit = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    unit[: k // 4] = t.diff_normals[near]
    out.append(unit * (h - PAIR_TOL) * (1 + rng.choice([-1e-9, -1e-12, 0.0, 1e-12], (k, 1))))
    return np.concatenate(out)


@settings(max_examples=60, deadline=None)
@given(**SHAPES)
def test_pair_inside_is_the_largest_violation_below_the_tolerance(seed, n, r):
    shape = _shape(seed, n, r)
    t = shape._kernel_tables
    answers, early = set(), 0
    nearest = t.diff_offsets[t.diff_offset_order[0]]
    for dx, dy in _differences(shape, np.random.default_rng(seed), 200):
        full = max_violation(t.diff_normals, t.diff_offsets, dx, dy) < -PAIR_TOL
        assert pair_inside(t.diff_normals, t.diff_offsets, t.diff_offset_order, dx, dy) == full
        answers.add(full)
        early += bool(nearest > (np.hypot(dx, dy) + PAIR_TOL) * (1 + 1e-12))
    assert answers == {True, False} and early > 0  # both answers, and the early one taken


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
    _openings_agree(seed, n, r, spread)


def _openings_agree(seed: int, n: int, r: float, spread: float) -> tuple[int, int]:
    """Asserts the opening search on 50 placements around ``_shape(seed, n, r)`` (radii
    ``spread`` times the object's reach) equals the full scan; returns how many placements
    opened (a finite angle) and how many had a scan cut short (some of D's edges out of the
    pairs' reach, some not)."""
    shape = _shape(seed, n, r)
    t = shape._kernel_tables
    DN, DW, DA = t.diff_normals, t.diff_offsets, t.diff_normal_angles
    rng = np.random.default_rng(seed)
    reach = np.linalg.norm(shape.vertices - shape.centroid, axis=1).max() + r
    opened = cut = 0
    for _ in range(50):
        ang = rng.uniform(0, TWO_PI) + np.array([0.0, 2.1, 4.2]) + rng.normal(0, 0.3, 3)
        rad = reach * spread * rng.uniform(0.7, 1.0, 3)
        F = np.ascontiguousarray(np.stack([np.cos(ang) * rad, np.sin(ang) * rad], axis=1))
        got = _first_openings(F, DN, DW, DA, t.diff_offset_order)
        assert got == _openings_scan(F, DN, DW, DA)
        opened += bool(np.isfinite(got).any())
        dist = np.linalg.norm(F - np.roll(F, -1, axis=0), axis=1).max()
        cut += bool((DW - PAIR_TOL >= dist).any() and (DW - PAIR_TOL < dist).any())
    return opened, cut


def test_the_openings_cases_open_and_stop_early():
    # over a fixed grid, the comparison above meets placements that open and scans that
    # stop before D's last edge (so it is not comparing two searches that never run)
    counts = np.array(
        [_openings_agree(s, n, 0.005, sp) for s in range(6) for n in (5, 20) for sp in (0.8, 1.2)]
    )
    assert counts[:, 0].sum() > 0 and counts[:, 1].sum() > 0


def test_the_offset_order_by_hand():
    # the unit square's D is the square of side 2 (offsets 1 each): a stable order keeps the
    # edges as they are
    s = ConvexShape([[0, 0], [1, 0], [1, 1], [0, 1]])
    t = s._kernel_tables
    assert np.allclose(t.diff_offsets, 1.0)
    assert t.diff_offset_order.tolist() == [0, 1, 2, 3]
    # a difference of 0.9 along x is inside (depth 0.1); 1.0 is on the edge, not inside
    args = (t.diff_normals, t.diff_offsets, t.diff_offset_order)
    assert pair_inside(*args, 0.9, 0.0) and not pair_inside(*args, 1.0, 0.0)
