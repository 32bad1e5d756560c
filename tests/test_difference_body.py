"""The difference body's edge merge (a numba loop in ``analytic.shape``) against the plain
Python merge it replaced, kept here as the reference: identical vertices and sources on
random hulls, regular polygons (parallel edges), rectangles and dilated polygons (many
nearly parallel edges), and the support of D in every direction is the object's width."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analytic import ConvexShape
from analytic.shape import _difference_body


def reference_difference_body(poly: np.ndarray):
    """The merge of edge angles as ``analytic.shape`` computed it before its numba loop."""
    m = len(poly)
    i0 = int(np.lexsort((poly[:, 0], poly[:, 1]))[0])
    j0 = int(np.lexsort((-poly[:, 0], -poly[:, 1]))[0])
    ep = np.roll(poly, -1, axis=0) - poly
    eq = -ep

    def angle(v: np.ndarray) -> float:
        return float(np.mod(np.arctan2(v[1], v[0]), 2 * np.pi))

    verts, ii, jj = [], [], []
    i, j, si, sj = i0, j0, 0, 0
    while si < m or sj < m:
        verts.append(poly[i] - poly[j])
        ii.append(i)
        jj.append(j)
        a = angle(ep[i]) if si < m else np.inf
        b = angle(eq[j]) if sj < m else np.inf
        if si < m and sj < m:
            cross = ep[i, 0] * eq[j, 1] - ep[i, 1] * eq[j, 0]
            scale = np.linalg.norm(ep[i]) * np.linalg.norm(eq[j])
            if abs(cross) <= 1e-12 * scale and np.dot(ep[i], eq[j]) > 0:
                i, j, si, sj = (i + 1) % m, (j + 1) % m, si + 1, sj + 1
                continue
        if a <= b:
            i, si = (i + 1) % m, si + 1
        else:
            j, sj = (j + 1) % m, sj + 1
    return np.array(verts), np.array(ii, dtype=np.int64), np.array(jj, dtype=np.int64)


def _polygons(rng, n: int):
    for k in range(n):
        kind = k % 4
        if kind == 0:  # a random hull
            shape = ConvexShape(rng.uniform(-0.1, 0.1, (int(rng.integers(3, 40)), 2)))
        elif kind == 1:  # regular: every edge parallel to one of -poly's when the count is even
            m = int(rng.integers(3, 17))
            t = 2 * math.pi * np.arange(m) / m + rng.uniform(0, 2 * math.pi)
            shape = ConvexShape(0.05 * np.c_[np.cos(t), np.sin(t)])
        elif kind == 2:  # a rectangle, axis-aligned or turned
            w, h, a = rng.uniform(0.01, 0.2), rng.uniform(0.01, 0.2), rng.choice([0.0, 0.3])
            c, s = math.cos(a), math.sin(a)
            box = np.array([[0, 0], [w, 0], [w, h], [0, h]])
            shape = ConvexShape(box @ np.array([[c, -s], [s, c]]).T)
        else:  # dilated by a finger: arcs of many short, nearly parallel edges
            pts = rng.uniform(-0.1, 0.1, (int(rng.integers(3, 30)), 2))
            shape = ConvexShape(pts, finger_radius=float(rng.uniform(0.001, 0.01)))
        yield shape.eval_vertices - shape.centroid
        yield shape.vertices - shape.centroid


def test_merge_matches_the_python_reference():
    rng = np.random.default_rng(0)
    for poly in _polygons(rng, 400):
        want = reference_difference_body(poly)
        got = _difference_body(poly)
        for w, g in zip(want, got, strict=True):
            np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("seed", range(3))
def test_support_of_d_is_the_width(seed):
    """``h_D(u) = h_P(u) + h_P(-u)``: the support of D in each of 64 directions is the
    object's width across it."""
    rng = np.random.default_rng(seed)
    u = np.stack([np.cos(t := np.linspace(0, 2 * np.pi, 64)), np.sin(t)], axis=1)
    for poly in _polygons(rng, 40):
        v, i, j = _difference_body(poly)
        np.testing.assert_allclose(v, poly[i] - poly[j])
        width = (poly @ u.T).max(axis=0) - (poly @ u.T).min(axis=0)
        np.testing.assert_allclose((v @ u.T).max(axis=0), width, atol=1e-15)
