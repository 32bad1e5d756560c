"""Hypothesis property tests of the evaluator's invariances (docs/design.md section 11)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from analytic import (
    CONTACT_TOL,
    FIT_TOL,
    PAIR_TOL,
    ConvexShape,
    evaluate,
    evaluate_batch,
    translational_batch,
)
from analytic.shape import ARC_SEGMENTS_PER_TURN
from experiments.rotation_range_accuracy import (
    event_gap,
    event_root,
    fit_depth,
    pair_depth,
    scaled,
)

SETTINGS = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


@st.composite
def convex_shapes(draw, parallelogram=False):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    size = draw(st.floats(0.02, 0.25))
    if parallelogram:
        u = rng.normal(size=2)
        v = rng.normal(size=2)
        assume(abs(u[0] * v[1] - u[1] * v[0]) > 0.2 * np.linalg.norm(u) * np.linalg.norm(v))
        pts = np.array([0 * u, u, u + v, v])
    else:
        n = draw(st.integers(3, 12))
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        pts = np.c_[np.cos(ang), rng.uniform(0.3, 1.0) * np.sin(ang)] * rng.uniform(0.6, 1, (n, 1))
    pts = pts / np.ptp(pts, axis=0).max() * size + rng.uniform(-0.5, 0.5, 2)
    try:
        shape = ConvexShape(pts, finger_radius=draw(st.sampled_from([0.0, 0.0, 0.003])))
    except ValueError:
        assume(False)
    return shape


@st.composite
def placements(draw, shape):
    """Near-contact fingers (boundary points pushed out 0..gap) or random nearby points."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    v = shape.vertices
    n = len(v)
    if draw(st.booleans()):
        idx = rng.choice(n, 3, replace=n < 3)
        t = rng.uniform(0.05, 0.95, (3, 1))
        e = v[(idx + 1) % n] - v[idx]
        nrm = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
        gap = shape.finger_radius + rng.uniform(0, 0.1, (3, 1)) * shape.scale * draw(
            st.sampled_from([0.0, 0.05, 1.0])
        )
        return v[idx] + t * e + gap * nrm
    return shape.centroid + rng.normal(0, 0.7 * shape.scale, (3, 2))


def rigid(points, angle, shift):
    c, s = math.cos(angle), math.sin(angle)
    return np.asarray(points) @ np.array([[c, -s], [s, c]]).T + shift


@SETTINGS
@given(
    data=st.data(),
    angle=st.floats(-math.pi, math.pi),
    shift=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
)
def test_rigid_motion_invariance(data, angle, shift):
    shape = data.draw(convex_shapes())
    f = data.draw(placements(shape))
    ev = evaluate(shape, f)
    moved = ConvexShape(rigid(shape.vertices, angle, shift), finger_radius=shape.finger_radius)
    ev2 = evaluate(moved, rigid(f, angle, shift))
    assert ev2.valid == ev.valid
    assert ev2.margin == pytest.approx(ev.margin, abs=1e-9)
    # verdicts may differ only for placements within rounding of a decision boundary
    if abs(ev.margin) > 1e-7 and ev.penetration < 1e-10 or not ev.valid:
        assert ev2.translational == ev.translational
        if ev.translational and all(
            abs(a - b) > 1e-6 for a in ev.rotation_range for b in ev.escape_angle
        ):
            assert ev2.complete == ev.complete


#: Uniform scales that keep the strategy's shapes (2 to 35 cm across) inside the accepted sizes,
#: ConvexShape's [MIN_DIAMETER_M, MAX_DIAMETER_M] = [0.1 mm, 100 m].
SCALES = [5e-3, 3e-2, 0.3, 3.0, 30.0, 250.0]
#: A 2 m square, CCW (metres).
SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])


@SETTINGS
@given(data=st.data(), scale=st.sampled_from(SCALES))
def test_verdicts_are_invariant_under_uniform_scaling_within_the_accepted_sizes(data, scale):
    """Object, fingers and finger radius scaled together (docs/design.md section 10): the same
    verdicts, Exp. (5) scaled, and the rotation range within its accuracy, from 0.1 mm to 100 m."""
    shape = data.draw(convex_shapes())
    f = data.draw(placements(shape))
    ev = evaluate(shape, f)
    big = scaled(shape, scale)
    ev2 = evaluate(big, f * scale)
    assert ev2.valid == ev.valid
    assert ev2.margin / scale == pytest.approx(ev.margin, abs=1e-9)
    # verdicts may differ only within the absolute tolerances (1e-9 m) of a decision boundary
    if abs(ev.margin) > 1e-6 and ev.penetration < 1e-10 or not ev.valid:
        assert ev2.translational == ev.translational
        if ev.translational and all(
            abs(a - b) > 1e-4 for a in ev.rotation_range for b in ev.escape_angle
        ):
            assert ev2.complete == ev.complete
            # each end lies about FIT_TOL / G' past the tolerance-free end (G the fit depth;
            # test_the_hole_closes_and_opens_where_independent_depths_say checks the end
            # against it): within 2 sqrt(FIT_TOL / size) where the hole closes at G' / size
            # above sqrt(FIT_TOL / size) / 2, as every hole left by fingers clear of the
            # object did in experiments.rotation_range_accuracy (0.2 units at most). Fingers
            # on the outline leave holes that close at G' / size down to 1e-4 (3.8 units
            # measured at 0.1-1.2 mm): only their finiteness is checked here.
            tol = 2.0 * math.sqrt(1e-9 / min(shape.diameter, big.diameter)) + 1e-6
            outline = Polygon(shape.vertices).exterior
            gaps = [outline.distance(Point(p)) - shape.finger_radius for p in f]
            clear = min(gaps) * min(scale, 1.0) > CONTACT_TOL
            for a, b in zip(ev.rotation_range, ev2.rotation_range):
                assert math.isinf(a) == math.isinf(b)
                if clear and not math.isinf(a):
                    assert b == pytest.approx(a, abs=tol)


@SETTINGS
@given(data=st.data(), scale=st.sampled_from([1.0, 3e-2, 5e-3]))
def test_the_hole_closes_and_opens_where_independent_depths_say(data, scale):
    """Each side of a translational cage, by depths computed without the kernel
    (experiments.rotation_range_accuracy; docs/design.md section 10): a finite end of
    ``rotation_range`` is where the fit depth G reaches FIT_TOL, a finite end of
    ``escape_angle`` where the pair depth P falls to PAIR_TOL, and before the end (on a grid)
    G stays under FIT_TOL and P over PAIR_TOL; a side with neither end keeps both so through a
    full turn. At small sizes this is what moves the ends by tol / depth' past the
    tolerance-free ones."""
    shape = data.draw(convex_shapes())
    shape = scaled(shape, scale)
    f = data.draw(placements(shape))
    ev = evaluate(shape, f)
    assume(ev.translational)
    V, F = shape.eval_vertices, f - shape.centroid
    for closes, opens, sigma in zip(ev.rotation_range, ev.escape_angle, (1.0, -1.0)):
        assert math.isinf(closes) or math.isinf(opens)
        if math.isfinite(closes):
            assert fit_depth(V, F, sigma * closes) == pytest.approx(FIT_TOL, abs=1e-12)
        if math.isfinite(opens):
            assert pair_depth(V, F, sigma * opens) == pytest.approx(PAIR_TOL, abs=1e-12)
        end = min(closes, opens, 2 * math.pi)
        for t in np.linspace(0.0, end, 40, endpoint=False):
            assert fit_depth(V, F, sigma * t) < FIT_TOL + 1e-12
            assert pair_depth(V, F, sigma * t) > PAIR_TOL - 1e-12


@pytest.mark.parametrize(
    "call, says",
    [
        (lambda: fit_depth(np.zeros((2, 2)), np.zeros((3, 2)), 0.0), "vertices must be"),
        (lambda: fit_depth(SQUARE[::-1], np.zeros((3, 2)), 0.0), "counter-clockwise"),
        (lambda: pair_depth(SQUARE, np.zeros((3, 2)), math.nan), "must be finite"),
        (lambda: event_root("closing", SQUARE, np.zeros((3, 2)), 1.0, 0.0, 0.0), "guess"),
        (lambda: event_root("closing", SQUARE, np.zeros((3, 2)), 2.0, 0.0, 1.0), "sigma"),
        (lambda: event_gap("slipping", SQUARE, np.zeros((3, 2)), 0.0), "event must be"),
    ],
)
def test_the_independent_depths_refuse_bad_input(call, says):
    with pytest.raises(ValueError, match=says):
        call()


@SETTINGS
@given(data=st.data())
def test_relabelling_changes_nothing(data):
    shape = data.draw(convex_shapes())
    f = data.draw(placements(shape))
    base = evaluate(shape, f)
    batch = evaluate_batch(shape, np.array([f[list(p)] for p in itertools.permutations(range(3))]))
    assert np.all(batch.valid == base.valid)
    assert np.all(batch.translational == base.translational)
    assert np.all(batch.complete == base.complete)
    np.testing.assert_allclose(batch.margin, base.margin, atol=1e-12)


@SETTINGS
@given(data=st.data())
def test_complete_implies_translational_implies_positive_margin(data):
    shape = data.draw(convex_shapes())
    f = data.draw(placements(shape))
    ev = evaluate(shape, f)
    if ev.complete:
        assert ev.translational
    if ev.translational:
        assert ev.valid and ev.margin > 0
        assert not (math.isnan(ev.rotation_range[0]) or math.isnan(ev.rotation_range[1]))
    else:
        assert math.isnan(ev.rotation_range[0]) and not ev.complete


@SETTINGS
@given(shape=convex_shapes(parallelogram=True), data=st.data())
def test_parallelograms_are_never_caged(shape, data):
    f = data.draw(placements(shape))
    ev = evaluate(shape, f)
    if shape.finger_radius == 0:
        assert not ev.translational and not ev.complete


@SETTINGS
@given(data=st.data())
def test_balanced_contact_normals_form_translational_cage(data):
    """The paper's normal test: contacts on three edges whose normals positively span."""
    shape = data.draw(convex_shapes())
    assume(shape.finger_radius == 0)
    v = shape.vertices
    n = len(v)
    e = np.roll(v, -1, axis=0) - v
    nrm = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
    triples = [t for t in itertools.combinations(range(n), 3) if _positively_span(nrm[list(t)])]
    assume(triples)
    t = list(triples[data.draw(st.integers(0, len(triples) - 1))])
    s = np.array(data.draw(st.lists(st.floats(0.1, 0.9), min_size=3, max_size=3)))[:, None]
    f = v[t] + s * e[t]
    assert evaluate(shape, f).translational


def _positively_span(n3: np.ndarray) -> bool:
    c = [
        n3[1, 0] * n3[2, 1] - n3[1, 1] * n3[2, 0],
        n3[2, 0] * n3[0, 1] - n3[2, 1] * n3[0, 0],
        n3[0, 0] * n3[1, 1] - n3[0, 1] * n3[1, 0],
    ]
    return bool(all(x > 1e-3 for x in c) or all(x < -1e-3 for x in c))


@SETTINGS
@given(data=st.data(), r=st.floats(0.0005, 0.01))
def test_disc_fingers_add_twice_the_radius(data, r):
    shape = data.draw(convex_shapes())
    f = data.draw(placements(shape))
    point = ConvexShape(shape.vertices)
    disc = ConvexShape(shape.vertices, finger_radius=r)
    assert evaluate(disc, f).margin == pytest.approx(evaluate(point, f).margin + 2 * r, abs=1e-12)


@SETTINGS
@given(data=st.data(), frac=st.floats(0.0, 0.95))
def test_moving_a_finger_by_less_than_the_margin_keeps_the_translational_cage(data, frac):
    """A finger moved by less than the margin, on a path clear of the object, keeps the
    translational cage. The margin (Exp. (5)) is exact for disc fingers, but the cage test runs
    on the dilated object with its rounded corners as inscribed chords
    (``analytic.shape.ARC_SEGMENTS_PER_TURN``), whose difference body lies inside the exact one
    by at most twice the chords' sagitta ``r (1 - cos(pi / segments))``. So the move is a
    fraction of the margin less that allowance: within it the verdict follows the chords, as
    documented (a pentagon whose 3 mm fingers lost the cage at 4.8e-6 m of margin left, inside
    the 2.9e-5 m allowance, was found by this test; the shapely reference, on its own finer
    chords, kept it)."""
    shape = data.draw(convex_shapes())
    f = data.draw(placements(shape))
    ev = evaluate(shape, f)
    assume(ev.translational)
    chords = 2.0 * shape.finger_radius * (1.0 - math.cos(math.pi / ARC_SEGMENTS_PER_TURN))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    moved = np.repeat(f[None], 16, axis=0)
    u = rng.normal(size=(16, 2))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    idx = rng.integers(0, 3, 16)
    moved[np.arange(16), idx] += frac * max(0.0, ev.margin - chords) * u
    b = translational_batch(shape, moved)
    # only moves whose straight path stays out of the object's interior count
    obj = Polygon(shape.vertices).buffer(shape.finger_radius, quad_segs=64)
    clear = np.array(
        [not obj.relate_pattern(LineString([f[i], g[i]]), "T********") for g, i in zip(moved, idx)]
    )
    assert np.all(b.translational | ~b.valid | ~clear)
