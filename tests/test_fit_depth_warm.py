"""The evaluator's warm-started fit depth (a dual simplex from the last optimal triple) against
its straight-skeleton solve, which it replaces on the fast path.

Three levels:

* the LP itself (``_fit_depth_from`` against ``_fit_depth``) on random normals and offsets,
  from random starting triples, and a case worked by hand;
* the whole kernel with ``warm=True`` (the default) against ``warm=False`` (every fit depth
  by the skeleton) on the random objects and placements of ``test_reference_agreement`` and
  jittered copies of them, batched as the robustness estimate batches its draws (so the warm
  start carries from one placement to the next): identical verdicts, angles to 1e-9 rad;
* a hypothesis invariance: a batch's verdicts do not depend on the order of its placements
  (the warm start is state carried between them).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_reference_agreement import make_cases, make_disc_cases

from analytic import ConvexShape
from analytic import _kernels as K

VERDICT_COLS = [K.Col.VALID, K.Col.TRANSLATIONAL, K.Col.COMPLETE]


def _normals(rng, m: int) -> tuple[np.ndarray, np.ndarray]:
    """m unit normals (m, 2) sorted by angle, with their angles (m,); no gap reaches pi."""
    while True:
        ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, m))
        gaps = np.diff(np.r_[ang, ang[0] + 2.0 * math.pi])
        if gaps.max() < math.pi - 1e-3:
            return np.c_[np.cos(ang), np.sin(ang)], ang


def _spanning_triple(rng, EN) -> np.ndarray:
    """A random sorted triple of rows of EN that strictly positively spans the plane."""
    lam = np.empty(6)
    while True:
        B = np.sort(rng.choice(len(EN), 3, replace=False)).astype(np.int64)
        if K._triple_weights(EN, B, lam):
            return B


def _skeleton(EN, ang, c):
    m = len(EN)
    work = [np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64), np.empty(m), np.empty(m)]
    return K._fit_depth(EN, ang, c, *work)


def test_hexagon_fit_depth_by_hand():
    """A regular hexagon with apothem 1 m holds a point 1 m deep at its centre; moving every
    line in by 0.25 m leaves 0.75 m; the optimal triple is one of alternate sides."""
    ang = np.arange(6) * math.pi / 3
    EN = np.c_[np.cos(ang), np.sin(ang)]
    B, lam = np.array([0, 1, 2], dtype=np.int64), np.empty(6)  # spans only a half-plane
    assert not K._triple_weights(EN, B, lam)
    for c, want in ((np.ones(6), 1.0), (np.full(6, 0.75), 0.75)):
        B = np.array([0, 2, 4], dtype=np.int64)  # alternate sides: gaps of 120 degrees
        z, ok = K._fit_depth_from(EN, c, B, lam)
        assert ok and z == pytest.approx(want, abs=1e-15)
    # shift the hexagon's lines as for a translate by (0.3, 0): the depth stays 1
    c = 1.0 + EN @ np.array([0.3, 0.0])
    B = np.array([1, 3, 5], dtype=np.int64)
    z, ok = K._fit_depth_from(EN, c, B, lam)
    assert ok and z == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("m", [3, 4, 7, 20, 64, 100])
def test_dual_simplex_matches_the_skeleton(m):
    """On random polygons (random offsets, some lines redundant), from random starting
    triples: the same fit depth (to 1e-12 m) as the skeleton, a strictly spanning triple, and
    all three of its lines tight at the optimum."""
    rng = np.random.default_rng(m)
    lam = np.empty(6)
    for _ in range(200):
        EN, ang = _normals(rng, m)
        c = rng.uniform(-0.05, 0.1, m) + EN @ rng.uniform(-0.1, 0.1, 2)
        g_ref = _skeleton(EN, ang, c)[0]
        B = _spanning_triple(rng, EN)
        z, ok = K._fit_depth_from(EN, c, B, lam)
        if not ok:  # allowed (the caller falls back to the skeleton), but should be rare
            continue
        assert z == pytest.approx(g_ref, abs=1e-12)
        assert list(B) == sorted(B) and K._triple_weights(EN, B, lam)
        assert z == pytest.approx(float(lam[:3] @ c[B]), abs=1e-15)


def test_dual_simplex_rarely_falls_back():
    """The pivots succeed from a random start on nearly every random polygon (the skeleton's
    fallback is for degenerate data, not the common case)."""
    rng = np.random.default_rng(7)
    lam, fails, n = np.empty(6), 0, 500
    for _ in range(n):
        EN, _ = _normals(rng, int(rng.integers(3, 90)))
        c = rng.uniform(-0.05, 0.1, len(EN))
        fails += not K._fit_depth_from(EN, c, _spanning_triple(rng, EN), lam)[1]
    assert fails <= n // 100


def _batches(seed: int):
    """(shape, placements (64, 3, 2) object frame) for the reference-agreement cases, each
    jittered by 1 mm in 80% of 64 copies, as the robustness estimate's draws are."""
    rng = np.random.default_rng(seed)
    for case in make_cases(seed, 8) + make_disc_cases(seed + 1, 60):
        try:
            shape = ConvexShape(case.vertices, finger_radius=case.r)
        except ValueError:  # a random case out of the accepted sizes
            continue
        jit = rng.normal(0.0, 0.001, (64, 3, 2)) * (rng.uniform(size=(64, 1, 1)) < 0.8)
        yield shape, np.ascontiguousarray(case.fingers[None] + jit - shape.centroid)


@pytest.mark.parametrize("mode", [K.Mode.COMPLETE, K.Mode.VERDICT])
def test_warm_kernel_matches_the_skeleton(mode):
    """``warm=True`` gives the skeleton's verdicts on every placement and its angles, margin
    and penetration to 1e-9 (the same infinities and nans)."""
    n = 0
    for shape, f in _batches(11):
        T = shape._kernel_tables
        cold = K.evaluate_kernel(f, int(mode), T, False)
        warm = K.evaluate_kernel(f, int(mode), T, True)
        np.testing.assert_array_equal(warm[:, VERDICT_COLS], cold[:, VERDICT_COLS])
        np.testing.assert_array_equal(np.isfinite(warm), np.isfinite(cold))
        np.testing.assert_array_equal(np.isnan(warm), np.isnan(cold))
        both = np.isfinite(warm)
        np.testing.assert_allclose(warm[both], cold[both], rtol=0, atol=1e-9)
        n += int(cold[:, K.Col.COMPLETE].sum())
    assert n > 500  # the batches hold many complete cages, so the closing search ran


def test_verdicts_alone_match_the_full_kernel():
    """``Mode.VERDICT_ONLY`` (the robustness estimate's: no penetration depth, no Exp. (5),
    no triangle distance, validity from the edge violations where they settle it, no
    clockwise closing once the hole escapes counter-clockwise) gives ``Mode.VERDICT``'s
    verdicts and angles exactly, and nan for the values it skips: the clockwise ones only
    where the counter-clockwise closing never came before the opening."""
    skipped = [K.Col.PENETRATION, K.Col.MARGIN, K.Col.TRIANGLE_DISTANCE]
    cw = [K.Col.ROTATION_CW, K.Col.ESCAPE_CW]
    cols = [c for c in K.Col if c not in skipped + cw]
    invalid = escaped = 0
    for shape, f in _batches(31):
        T = shape._kernel_tables
        full = K.evaluate_kernel(f, int(K.Mode.VERDICT), T)
        alone = K.evaluate_kernel(f, int(K.Mode.VERDICT_ONLY), T)
        np.testing.assert_array_equal(alone[:, cols], full[:, cols])
        assert np.isnan(alone[:, skipped]).all()
        gone = np.isnan(alone[:, K.Col.ROTATION_CW]) & ~np.isnan(full[:, K.Col.ROTATION_CW])
        assert np.isinf(full[gone, K.Col.ROTATION_CCW]).all()  # escaped counter-clockwise
        assert np.isfinite(full[gone, K.Col.ESCAPE_CCW]).all()
        np.testing.assert_array_equal(alone[~gone][:, cw], full[~gone][:, cw])
        invalid += int((full[:, K.Col.VALID] == 0).sum())
        escaped += int(gone.sum())
    assert invalid > 500  # fingers inside the object are among the cases
    assert escaped > 50  # and escapes counter-clockwise, whose clockwise search is skipped


_CASES = list(_batches(23))


@settings(max_examples=40, deadline=None)
@given(case=st.integers(0, len(_CASES) - 1), seed=st.integers(0, 2**32 - 1))
def test_verdicts_do_not_depend_on_the_batch_order(case, seed):
    """Shuffling a batch's placements (so each warm start comes from a different neighbour)
    shuffles its result rows and changes nothing else beyond rounding."""
    shape, f = _CASES[case]
    perm = np.random.default_rng(seed).permutation(len(f))
    T = shape._kernel_tables
    a = K.evaluate_kernel(f, int(K.Mode.COMPLETE), T)[perm]
    b = K.evaluate_kernel(np.ascontiguousarray(f[perm]), int(K.Mode.COMPLETE), T)
    np.testing.assert_array_equal(a[:, VERDICT_COLS], b[:, VERDICT_COLS])
    both = np.isfinite(a)
    np.testing.assert_array_equal(both, np.isfinite(b))
    np.testing.assert_allclose(a[both], b[both], rtol=0, atol=1e-9)
