"""ConvexShape construction and the evaluator's handling of bad input."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import analytic
from analytic import ConvexShape, breaking_margin, evaluate, evaluate_batch, translational_cage


class TestConvexShape:
    def test_hull_is_taken_and_ccw(self, rng):
        pts = rng.normal(size=(50, 2))
        s = ConvexShape(pts)
        v = s.vertices
        e = np.roll(v, -1, axis=0) - v
        cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
        assert np.all(cross > 0)
        assert len(v) < 50

    def test_clockwise_input_is_reordered(self, reference_triangle):
        assert np.allclose(
            ConvexShape(reference_triangle[::-1]).area, ConvexShape(reference_triangle).area
        )

    def test_square_area_and_centroid_by_hand(self):
        s = ConvexShape([[0, 0], [0.2, 0], [0.2, 0.1], [0, 0.1]])
        assert s.area == pytest.approx(0.02)
        assert np.allclose(s.centroid, [0.1, 0.05])

    def test_vertices_are_read_only(self, reference_triangle):
        s = ConvexShape(reference_triangle)
        with pytest.raises(ValueError):
            s.vertices[0, 0] = 1.0
        with pytest.raises(AttributeError):
            s.finger_radius = 0.1

    def test_input_array_is_not_modified(self, reference_triangle):
        pts = np.array(reference_triangle, dtype=float)
        before = pts.copy()
        ConvexShape(pts, finger_radius=0.01)
        assert np.array_equal(pts, before)

    @pytest.mark.parametrize(
        "bad, msg",
        [
            ([[0, 0], [1, 1]], "at least 3 points"),
            ([[0, 0], [1, 1], [2, 2]], "collinear"),
            ([[0, 0], [0, 0], [0, 0]], "coincide"),
            ([[0, 0], [1, 0], [np.nan, 1]], "NaN or inf"),
            ([[0, 0], [1, 0], [np.inf, 1]], "NaN or inf"),
            (np.zeros((3, 3)), "shape \\(N, 2\\)"),
            ([1, 2, 3], "shape \\(N, 2\\)"),
            ("abc", "array of numbers"),
        ],
    )
    def test_bad_vertices(self, bad, msg):
        with pytest.raises(ValueError, match=msg):
            ConvexShape(bad)

    def test_duplicates_and_collinear_points_are_dropped(self):
        s = ConvexShape([[0, 0], [0.05, 0], [0.1, 0], [0.1, 0], [0.05, 0.0866], [0, 0]])
        assert s.n_vertices == 3

    def test_strict_rejects_non_convex(self):
        with pytest.raises(ValueError, match="strict=True"):
            ConvexShape([[0, 0], [1, 0], [0.2, 0.2], [0, 1]], strict=True)
        with pytest.raises(ValueError, match="strict=True"):
            ConvexShape([[0, 0], [1, 0], [0, 1], [1, 1]], strict=True)  # self-intersecting order
        ConvexShape([[0, 0], [1, 0], [1, 1], [0, 1]], strict=True)
        ConvexShape([[0, 1], [1, 1], [1, 0], [0, 0]], strict=True)  # clockwise is fine

    @pytest.mark.parametrize("r", [-0.01, np.nan, np.inf])
    def test_bad_finger_radius(self, r, reference_triangle):
        with pytest.raises(ValueError, match="finger_radius"):
            ConvexShape(reference_triangle, finger_radius=r)

    def test_dilated_polygon_is_inscribed_in_the_true_dilation(self, reference_triangle):
        from shapely.geometry import Point, Polygon

        r = 0.01
        s = ConvexShape(reference_triangle, finger_radius=r)
        exact = Polygon(reference_triangle).buffer(r, quad_segs=256)
        for p in s.eval_vertices + s.centroid:
            assert exact.exterior.distance(Point(p)) < 1e-6
        sagitta = r * (1 - np.cos(np.pi / analytic.shape.ARC_SEGMENTS_PER_TURN))
        assert Polygon(s.eval_vertices + s.centroid).area <= exact.area
        assert exact.area - Polygon(s.eval_vertices + s.centroid).area < sagitta * exact.length


def _dilate_per_corner(poly: np.ndarray, r: float) -> np.ndarray:
    """A slow reference for ``analytic.shape._dilate``, written from its docstring on the
    same edge normal angles (``_edge_frames``): corner by corner, an arc of ``np.linspace``
    angles from the incoming to the outgoing edge normal (at most ``2 pi /
    ARC_SEGMENTS_PER_TURN`` a chord), or, for a corner whose arc would be a chord under 1e-6
    of the shape's span, the point where the two offset edges meet."""
    m = len(poly)
    _, _, cum = analytic.shape._edge_frames(poly)  # the normals' angles, as the code has them
    span = float(np.ptp(poly, axis=0).max())
    step = 2 * np.pi / analytic.shape.ARC_SEGMENTS_PER_TURN
    out = []
    for k in range(m):
        a0 = cum[k - 1] if k > 0 else cum[m - 1] - 2 * np.pi
        a1 = cum[k]
        if r * (a1 - a0) < 1e-6 * span:
            mid = 0.5 * (a0 + a1)
            out.append(
                poly[k] + r / np.cos(0.5 * (a1 - a0)) * np.array([[np.cos(mid), np.sin(mid)]])
            )
            continue
        phis = np.linspace(a0, a1, max(1, int(np.ceil((a1 - a0) / step - 1e-12))) + 1)
        out.append(poly[k] + r * np.stack([np.cos(phis), np.sin(phis)], axis=1))
    return np.concatenate(out, axis=0)


class TestDilation:
    """The dilation that every cage test runs on, computed for all corners at once, against
    the per-corner reference above: bitwise the same points."""

    @settings(max_examples=300, deadline=None)
    @given(
        n=st.integers(3, 60),
        seed=st.integers(0, 2**32 - 1),
        r=st.sampled_from([0.0, 1e-12, 0.001, 0.005, 0.02]),
        flat=st.floats(0.0, 0.6),
    )
    def test_same_points_as_corner_by_corner(self, n, seed, r, flat):
        from scipy.spatial import ConvexHull

        rng = np.random.default_rng(seed)
        a = np.sort(rng.uniform(0, 2 * np.pi, n))
        pts = np.stack([np.cos(a), np.sin(a)], axis=1) * rng.uniform(0.01, 0.1)
        poly = pts[ConvexHull(pts).vertices]
        corners = []  # nearly flat corners (turns of 1e-6 rad or less) on some edges
        for k in range(len(poly)):
            p, q = poly[k], poly[(k + 1) % len(poly)]
            corners.append(p)
            if rng.random() < flat:
                nrm = np.array([q[1] - p[1], p[0] - q[0]]) / np.linalg.norm(q - p)
                corners.append(0.5 * (p + q) + nrm * rng.uniform(1e-10, 1e-7))
        poly = np.array(corners)
        fast = analytic.shape._dilate(poly, r)
        ref = poly.copy() if r == 0.0 else _dilate_per_corner(poly, r)
        assert fast.shape == ref.shape
        assert np.array_equal(fast, ref)

    def test_flat_corner_gets_one_point_by_hand(self):
        # a unit square with a corner on its bottom edge turning by 1e-9 rad: with r = 0.1 its
        # arc would be 1e-10 long (under 1e-6 of the span), so it is one point, 0.1 below it
        flat = [0.5, -0.5e-9]
        sq = np.array([[0.0, 0.0], flat, [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
        d = analytic.shape._dilate(sq, 0.1)
        assert len(d) == 1 + 4 * 9  # the flat corner, and 4 quarter turns of 8 chords
        assert np.allclose(d[9], [0.5, -0.1], atol=1e-9)


class TestBadFingers:
    @pytest.mark.parametrize("fn", [evaluate, translational_cage, breaking_margin])
    @pytest.mark.parametrize(
        "bad, msg",
        [
            ([[0, 0], [1, 1]], "shape \\(3, 2\\)"),
            (np.zeros((3, 3)), "shape \\(3, 2\\)"),
            ([[0, 0], [1, 1], [np.nan, 0]], "NaN or inf"),
            ([[0, 0], [1, 1], [np.inf, 0]], "NaN or inf"),
            (None, "array of numbers|shape"),
        ],
    )
    def test_single(self, fn, bad, msg, reference_triangle):
        with pytest.raises(ValueError, match=msg):
            fn(ConvexShape(reference_triangle), bad)

    def test_batch_shapes(self, reference_triangle):
        s = ConvexShape(reference_triangle)
        with pytest.raises(ValueError, match="\\(K, 3, 2\\)"):
            evaluate_batch(s, np.zeros((3, 2)))
        with pytest.raises(ValueError, match="NaN"):
            evaluate_batch(s, np.full((2, 3, 2), np.nan))
        assert len(evaluate_batch(s, np.zeros((0, 3, 2)))) == 0

    def test_not_a_shape(self, reference_triangle, reference_triangle_fingers):
        with pytest.raises(ValueError, match="ConvexShape"):
            evaluate(np.array(reference_triangle), reference_triangle_fingers)

    def test_inputs_are_not_modified(self, reference_triangle, reference_triangle_fingers):
        f = np.array(reference_triangle_fingers)
        before = f.copy()
        evaluate(ConvexShape(reference_triangle), f, complete_margin=True)
        assert np.array_equal(f, before)

    def test_all_fingers_inside(self, reference_triangle):
        ev = evaluate(ConvexShape(reference_triangle), [[0.05, 0.03]] * 3)
        assert not ev.valid and not ev.translational and ev.score < -1


def test_import_pulls_in_no_heavy_frameworks():
    import subprocess
    import sys

    code = (
        "import sys, analytic; bad = [m for m in ('gymnasium', 'mujoco', 'torch', "
        "'matplotlib') if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_near_duplicate_and_near_collinear_hull_points_are_merged(reference_triangle):
    """A perceived cloud can hold hull points 1e-13 m apart or turning by 1e-12 rad; their edge
    normals are noise, and once crashed the kernels (division by zero)."""
    from analytic import plan_cage
    from analytic.planner import boundary_cloud

    ang = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    cloud = np.c_[0.05 * np.cos(ang), 0.03 * np.sin(ang)]
    cloud = np.vstack(
        [
            cloud,
            cloud[3] + [4.8e-13, -2e-13],  # near-duplicate hull point
            0.5 * (cloud[7] + cloud[8]) + 1e-15,
        ]
    )  # near-collinear hull point
    for r in (0.0, 0.005):
        s = ConvexShape(cloud, finger_radius=r)
        assert s.n_vertices == 40
        ev = s.eval_vertices
        edges = np.linalg.norm(np.roll(ev, -1, axis=0) - ev, axis=1)
        assert edges.min() > 1e-9 and np.all(np.diff(s._kernel_tables.eval_angles) > 0)
        for clearance in (0.0, 0.002):
            plan = plan_cage(cloud, finger_radius=r, clearance=clearance, max_points=32)
            assert plan.fingers is not None and plan.evaluation is not None
    tri = boundary_cloud(reference_triangle, 30)
    assert ConvexShape(tri).n_vertices == 3  # edge points of a polygon are not vertices


@pytest.mark.parametrize("offset_m", [1e4, 3e4, 1e6])
def test_verdicts_hold_far_from_the_world_origin(
    offset_m, reference_triangle, reference_triangle_fingers
):
    """The centroid and area are computed about a local origin: far from the world origin a
    placement keeps its verdict and margin (a 10 cm triangle, fingers 1 mm out)."""
    tri, f = reference_triangle, reference_triangle_fingers
    near, far = ConvexShape(tri), ConvexShape(tri + offset_m)
    assert np.allclose(far.centroid - offset_m, near.centroid, atol=1e-9)
    assert far.area == pytest.approx(near.area, rel=1e-9)
    a, b = evaluate(near, f), evaluate(far, f + offset_m)
    assert (a.valid, a.translational, a.complete) == (b.valid, b.translational, b.complete)
    assert b.margin == pytest.approx(a.margin, abs=1e-7)


@pytest.mark.parametrize("diameter_m", [1e-8, 5e-5, 200.0, 1e7])
def test_sizes_outside_the_accepted_range_are_refused_with_the_range(
    diameter_m, reference_triangle
):
    """Below 0.1 mm or above 100 m the absolute tolerances (1e-9 m) make verdicts depend on the
    unit (the complete verdict flips at 1e-6 m and 1 km): a clear error, not a drifting verdict."""
    from analytic.shape import MAX_DIAMETER_M, MIN_DIAMETER_M

    assert (MIN_DIAMETER_M, MAX_DIAMETER_M) == (1e-4, 1e2)
    tri = np.array(reference_triangle) * (diameter_m / 0.1)  # reference_triangle is 0.1 m across
    msg = f"diameter {diameter_m:.3g} m) is outside the supported range [0.0001, 100] m"
    with pytest.raises(ValueError, match=re.escape(msg)):
        ConvexShape(tri)
    with pytest.raises(ValueError, match="outside the supported range"):  # and the planner
        analytic.plan_cage(analytic.boundary_cloud(tri, 30))


@pytest.mark.parametrize("diameter_m", [1.001e-4, 0.1, 99.9])
def test_sizes_inside_the_accepted_range_keep_their_verdict(
    diameter_m, reference_triangle, reference_triangle_fingers
):
    s = diameter_m / 0.1
    a = evaluate(ConvexShape(reference_triangle, finger_radius=0.005), reference_triangle_fingers)
    b = evaluate(
        ConvexShape(np.array(reference_triangle) * s, finger_radius=0.005 * s),
        np.array(reference_triangle_fingers) * s,
    )
    assert (a.valid, a.translational, a.complete) == (b.valid, b.translational, b.complete)
    assert b.margin / s == pytest.approx(a.margin, abs=1e-9)


def _circle(n: int, r: float = 0.05) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return r * np.c_[np.cos(t), np.sin(t)]


def test_large_inputs_warn_that_they_are_slow_and_how_to_subsample(monkeypatch):
    import warnings

    from analytic import evaluator, planner

    assert planner.LARGE_CLOUD_POINTS == 5000 and evaluator.LARGE_SHAPE_VERTICES == 2000
    # the thresholds are read at call time: small stand-ins keep the test fast
    monkeypatch.setattr(planner, "LARGE_CLOUD_POINTS", 40)
    with pytest.warns(UserWarning, match=r"plan_cage will search 48 boundary points.*max_points"):
        planner.plan_cage(_circle(48, 0.05))
    monkeypatch.setattr(evaluator, "LARGE_SHAPE_VERTICES", 30)
    big = ConvexShape(_circle(31))
    fingers = [[0.0, -0.06], [0.06, 0.04], [-0.06, 0.04]]
    with pytest.warns(UserWarning, match=r"31 vertices will be slow.*vertices\[::k\]"):
        evaluate(big, fingers)
    with pytest.warns(UserWarning, match="31 vertices"):
        evaluate_batch(big, [fingers])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evaluate(ConvexShape(_circle(31)[::2]), fingers)  # subsampled: no warning
        monkeypatch.setattr(evaluator, "LARGE_SHAPE_VERTICES", 2000)
        planner.plan_cage(_circle(48, 0.05), max_points=24)
