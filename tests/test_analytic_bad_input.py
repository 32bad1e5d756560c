"""Bad arguments to ``analytic``'s public functions: each is a ValueError that names it.

The cases an audit of the package found answered with a segfault, a read past an array, a
silently wrong result or an error from deep inside numpy: the evaluator's batch kernels
given arrays of the wrong shape or orders that are not permutations, ``True`` and strings
taken as metres, unchecked search sizes, points behind the camera, integer depth images.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from analytic import Camera, ConvexShape, boundary_cloud, plan_cage
from analytic.evaluator import complete_counts, complete_verdicts, exp5_margins, race_counts
from analytic.frames import action_to_world, actions_to_world, points_to_action, world_to_action
from analytic.geometry import near_contact_fingers, resample_boundary, valtr_polygon
from analytic.margin import complete_breaking_margin
from analytic.perception import segment_objects
from analytic.planner import project_to_hull
from analytic.robust import finger_errors, robust_success, success_stderr
from analytic.robust_search import SearchSettings, refine_placements, robust_search

TRI = [[0, 0], [0.1, 0], [0.05, 0.0866]]
CAGE = np.array([[[0.05, -0.0065], [0.0835, 0.0465], [0.0165, 0.0465]]])  # 30 of 32 hold


@pytest.fixture(scope="module")
def tri():
    return ConvexShape(TRI, finger_radius=0.005)


@pytest.fixture(scope="module")
def eps():
    return np.random.default_rng(0).normal(0, 0.001, (32, 3, 2))


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda s, e: exp5_margins(s, np.zeros((1, 2, 2))), r"fingers must have shape \(K, 3, 2\)"),
        (lambda s, e: complete_verdicts(s, np.zeros((3, 2))), r"fingers must have shape"),
        (lambda s, e: complete_counts(s, CAGE, np.zeros((4, 2, 2))), r"eps must have shape"),
        (lambda s, e: race_counts(s, CAGE, e[:, :2], 1), r"eps must have shape"),
        (lambda s, e: race_counts(s, CAGE, e, 1, order=[5_000_000]), "order must be a perm"),
        (lambda s, e: race_counts(s, CAGE, e, 1, draw_order=[0]), "draw_order must be a perm"),
        (
            lambda s, e: race_counts(s, CAGE, e, 1, draw_order=np.full(32, 10**7)),
            "draw_order must be a permutation of range",
        ),
        (
            lambda s, e: race_counts(s, np.repeat(CAGE, 3, 0), e, 1, margins=[0.0]),
            r"margins must have shape \(3,\)",
        ),
        (
            lambda s, e: race_counts(s, np.repeat(CAGE, 2, 0), e, 1, order=[0, 0]),
            "order must be a permutation of range",
        ),
    ],
)
def test_batch_kernels_refuse_what_they_would_index_past(tri, eps, call, match):
    """Each of these read past an array before (or, for an index far out, crashed)."""
    with pytest.raises(ValueError, match=match):
        call(tri, eps)


def test_valid_orders_give_the_unordered_race_result(tri, eps):
    """A permutation is still taken: the best ``keep`` are those of any order."""
    kids = CAGE + np.array([0.0, 0.0004, -0.0004])[:, None, None]

    def best(race):
        idx = np.flatnonzero(race.entered)
        return idx[np.lexsort((idx, -race.complete[idx]))][:2].tolist()

    plain = race_counts(tri, kids, eps, 2)
    ordered = race_counts(tri, kids, eps, 2, order=[2, 0, 1], draw_order=np.arange(32)[::-1])
    assert best(plain) == best(ordered)


@pytest.mark.parametrize("bad", [True, "0.001", None, [0.001], float("nan"), -1.0])
def test_metres_are_numbers_not_bools_or_strings(bad, tri):
    with pytest.raises(ValueError, match="finger_radius must be a finite number >= 0 metres"):
        ConvexShape(TRI, finger_radius=bad)
    with pytest.raises(ValueError, match="sigma must be a finite number > 0 metres"):
        robust_success(tri, CAGE[0], bad)
    with pytest.raises(ValueError, match="clearance must be a finite number >= 0 metres"):
        plan_cage(boundary_cloud(TRI, 30), clearance=bad)
    cam = Camera.look_down(width=16, height=16)
    with pytest.raises(ValueError, match="min_height_m must be a finite number > 0 metres"):
        segment_objects(np.full((16, 16), 0.5), cam, min_height_m=bad)


def test_a_finger_radius_over_the_supported_size_is_refused():
    ConvexShape(TRI, finger_radius=100.0)  # the bound itself is accepted
    with pytest.raises(ValueError, match=r"finger_radius \(1e\+15 m\) is over 100 m, the largest"):
        ConvexShape(TRI, finger_radius=1e15)  # its verdicts flipped before


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(region=True), "region must be a finite number in"),
        (dict(region="0.5"), "region must be a finite number in"),
        (dict(objective="robust", sigma=0.001, seed=None), "seed must be an integer >= 0"),
        (dict(objective="robust", sigma=0.001, seed=-1), "seed must be an integer >= 0"),
        (dict(max_points=3.5), "max_points must be an integer >= 3"),
        (dict(k_normals=0), "k_normals must be an integer >= 1"),
        (dict(complete_candidates=-1), "complete_candidates must be an integer >= 1"),
        (dict(require_complete="no"), "require_complete must be True or False"),
        (dict(objective="robust", sigma=0.001, search={"elites": 2}), "search must be an"),
    ],
)
def test_plan_cage_names_the_bad_option(kw, match):
    with pytest.raises(ValueError, match=match):
        plan_cage(boundary_cloud(TRI, 30), **kw)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(final_candidates=0), "final_candidates must be an integer >= 1"),
        (dict(screen=-1), "screen must be an integer >= 1"),
        (dict(contact_seeds=-1), "contact_seeds must be an integer >= 0"),
        (dict(random_seeds=1.5), "random_seeds must be an integer >= 0"),
        (dict(contact_seeds=0, random_seeds=0), "no seeds"),
        (dict(shrink=0.0), r"shrink must be a finite number in \(0, 1\]"),
        (dict(step_sigmas=float("nan")), "step_sigmas must be a finite number > 0"),
    ],
)
def test_search_settings_are_checked_when_made(kw, match):
    """``final_candidates=0`` returned "no complete cage found" for a shape with hundreds."""
    with pytest.raises(ValueError, match=f"SearchSettings.*{match}"):
        SearchSettings(**kw)


@pytest.fixture(scope="module")
def contacts(tri):
    q, n = project_to_hull(tri, boundary_cloud(tri.vertices, 30))
    return q + tri.finger_radius * n, n


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(clearance=float("nan")), "clearance must be a finite number >= 0 metres"),
        (dict(clearance=-1.0), "clearance must be a finite number >= 0 metres"),
        (dict(sigma=-0.001), "sigma must be a finite number > 0 metres"),
        (dict(seed=None), "seed must be an integer >= 0"),
        (dict(triplets=np.array([[0, 10, 99]])), "contact_triplets must index cand's 30 points"),
        (dict(triplets=np.array([[0, -1, 20]])), "contact_triplets must index"),
        (dict(triplets=np.array([[0.0, 10.0, 20.0]])), r"contact_triplets must be a \(t, 3\)"),
        (dict(settings={"elites": 2}), "settings must be a SearchSettings"),
    ],
)
def test_robust_search_checks_its_inputs(tri, contacts, kw, match):
    cand, nrm = contacts
    args = dict(sigma=0.001, clearance=0.0, seed=0, settings=None) | kw
    triplets = args.pop("triplets", np.array([[0, 10, 20]]))
    with pytest.raises(ValueError, match=match):
        robust_search(tri, cand, nrm, triplets, **args)


def test_robust_search_checks_its_candidate_points(tri, contacts):
    """The candidates and their normals are checked by the one point reader,
    :func:`analytic.geometry.as_points`, naming the argument."""
    cand, nrm = contacts
    bad_cand = cand.copy()
    bad_cand[3, 0] = np.nan
    for c, n, match in (
        (bad_cand, nrm, "cand contains NaN or inf"),
        (cand[:, :1], nrm, r"cand must have shape \(N, 2\)"),
        (cand, [["a", "b"]] * len(cand), r"nrm must be an \(N, 2\) array of numbers"),
        (cand, nrm[:-1], "nrm must match cand's shape"),
    ):
        with pytest.raises(ValueError, match=match):
            robust_search(tri, c, n, [[0, 10, 20]], sigma=0.001)


@pytest.mark.parametrize(
    ("factor", "kept"), [(10.0, True), (2.0, True), (0.5, False), (0.1, False)]
)
def test_one_minimum_turn_for_the_evaluator_and_the_env(factor, kept):
    """The env refuses an outline by the same bound the evaluator merges vertices at: a square
    whose bottom edge is bent outward at its midpoint by an exterior turn of ``factor``
    times :data:`analytic.shape.MIN_TURN_RAD` keeps that vertex in the evaluator's shape and
    is a valid env object above the bound; below it the evaluator merges the vertex away and
    the env refuses the outline as collinear."""
    pytest.importorskip("mujoco")
    from analytic import shape
    from cage_env import objects

    assert objects.MIN_TURN_RAD is shape.MIN_TURN_RAD
    side = 0.05  # metres
    dip = math.tan(factor * shape.MIN_TURN_RAD / 2) * side / 2  # turn = 2 atan(dip / (side / 2))
    poly = np.array([[0, 0], [side / 2, -dip], [side, 0], [side, side], [0, side]]) - side / 2
    assert len(ConvexShape(poly).vertices) == (5 if kept else 4)
    if kept:
        assert len(objects.ConvexObject("bent", "test", poly, 0.03).polygon) == 5
    else:
        with pytest.raises(ValueError, match="vertex 1 is collinear with its neighbours"):
            objects.ConvexObject("bent", "test", poly, 0.03)


def test_robust_search_takes_a_list_of_triplets_and_refuses_a_bare_polygon(tri, contacts):
    cand, nrm = contacts
    settings = SearchSettings(random_seeds=8, screen=8, final_samples=16)
    a = robust_search(tri, cand, nrm, [[0, 10, 20]], sigma=0.001, settings=settings)
    b = robust_search(tri, cand, nrm, np.array([[0, 10, 20]]), sigma=0.001, settings=settings)
    assert a.robustness == b.robustness and np.array_equal(a.fingers, b.fingers)
    with pytest.raises(ValueError, match="analytic.ConvexShape"):
        robust_search(tri.vertices, cand, nrm, [[0, 10, 20]], sigma=0.001)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(samples=None), "samples must be an integer >= 1"),
        (dict(samples=float("inf")), "samples must be an integer >= 1"),
        (dict(samples="4"), "samples must be an integer >= 1"),
        (dict(seed=None), "seed must be an integer >= 0, a sequence of them, a SeedSequence"),
        (dict(seed=1.5), "seed must be an integer >= 0, a sequence of them, a SeedSequence"),
        (dict(seed=-1), "seed must be an integer >= 0, a sequence of them, a SeedSequence"),
    ],
)
def test_draw_counts_and_seeds(kw, match):
    """``seed=None`` made the estimate irreproducible; the others raised TypeError or
    OverflowError from inside numpy."""
    with pytest.raises(ValueError, match=match):
        finger_errors(0.001, **({"samples": 4} | kw))


def test_a_standard_error_needs_a_fraction():
    assert success_stderr(np.array([0.0, 1.0]), 16).tolist() == [0.0, 0.0]
    for bad in (1.5, -0.2, None, "a"):
        with pytest.raises(ValueError, match=r"p must be"):
            success_stderr(bad, 100)


def test_refinement_needs_a_generator_and_a_shrink_in_range(tri, eps):
    for rng in (1, None):
        with pytest.raises(ValueError, match="rng must be a numpy.random.Generator"):
            refine_placements(tri, CAGE, eps, rng, step=0.002, rounds=0)
    with pytest.raises(ValueError, match=r"shrink must be a finite number in \(0, 1\]"):
        refine_placements(tri, CAGE, eps, np.random.default_rng(0), step=0.002, shrink=True)
    ok = refine_placements(tri, CAGE, eps, np.random.default_rng(0), step=0.002, shrink=0.5)
    assert ok.fingers.shape == (1, 3, 2)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(n_directions=4.5), "n_directions must be an integer >= 4"),
        (dict(n_steps=float("nan")), "n_steps must be an integer >= 2"),
        (dict(bisections=None), "bisections must be an integer >= 1"),
    ],
)
def test_breaking_margin_counts(tri, kw, match):
    with pytest.raises(ValueError, match=match):
        complete_breaking_margin(tri, CAGE[0], **kw)


def test_breaking_margin_names_a_bad_shape_and_nan_fingers(tri):
    with pytest.raises(ValueError, match="analytic.ConvexShape"):
        complete_breaking_margin(tri.vertices, CAGE[0])
    with pytest.raises(ValueError, match="NaN or inf"):
        complete_breaking_margin(tri, [[np.nan, 0], [1, 0], [0, 1]])


def test_points_behind_a_tilted_camera_have_no_action():
    """The perspective division mirrored them into the view (x even changed sign). A camera
    tilted 25 degrees still sees the table at every pixel, and its image plane meets the
    table 1.07 m behind its foot: points past that line are behind it."""
    cam = Camera.look_down(width=64, height=64, height_m=0.5, tilt_x_rad=np.deg2rad(25))
    behind = np.array([[0.0, -3.0], [0.1, -3.0], [-0.1, -3.0]])
    with pytest.raises(ValueError, match="point 0 .* is not in front of the camera"):
        world_to_action(behind, cam)
    with pytest.raises(ValueError, match="not in front of the camera"):
        points_to_action(behind[:1], cam)
    front = points_to_action(np.zeros((1, 2)), cam)
    assert np.all(np.isfinite(front))


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(width=2.5), r"camera width \(pixels\) must be an integer >= 1"),
        (dict(width=True), r"camera width \(pixels\) must be an integer >= 1"),
        (dict(fx=None), "camera fx must be a finite number"),
        (dict(fx="1"), "camera fx must be a finite number"),
        (dict(fx=True), "camera fx must be a finite number"),
    ],
)
def test_camera_fields(kw, match):
    args = dict(width=4, height=4, fx=1.0, fy=1.0, cx=2.0, cy=2.0, rotation=np.eye(3))
    args |= dict(position=[0, 0, 1.0]) | kw
    with pytest.raises(ValueError, match=match):
        Camera(**args)


def test_camera_from_a_dict_without_its_size():
    with pytest.raises(ValueError, match=r"a camera dict needs \['height'"):
        Camera.from_dict({"width": 4})
    cam = Camera.look_down(width=8, height=6)
    assert Camera.from_dict(cam.as_dict()).as_dict() == cam.as_dict()


def test_frames_want_a_camera_and_an_action_of_three_fingers():
    cam = Camera.look_down(width=8, height=8)
    a = np.array([0.1, 0.2, -0.3, 0.4, 0.5, -0.6])
    np.testing.assert_array_equal(action_to_world(a[None], cam), action_to_world(a, cam))
    with pytest.raises(ValueError, match=r"laid out \(6,\) or \(3, 2\), .* got shape \(2, 3\)"):
        action_to_world(a.reshape(2, 3), cam)  # rows of x and of y: the wrong fingers
    for call in (lambda: action_to_world(a, None), lambda: actions_to_world(a[None], None)):
        with pytest.raises(ValueError, match="camera must be an analytic.camera.Camera"):
            call()


def test_boundary_helpers_count_and_orientation():
    sq = np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="counter-clockwise"):
        near_contact_fingers(sq[::-1], rng, 4, gap_max_m=0.002)  # its fingers went inside
    with pytest.raises(ValueError, match="gap_max_m must be a finite number >= 0"):
        near_contact_fingers(sq, rng, 2, gap_max_m=-0.01)
    with pytest.raises(ValueError, match="diameter_m must be a finite number > 0"):
        valtr_polygon(5, float("nan"), rng)
    with pytest.raises(ValueError, match="NaN or inf"):
        resample_boundary(np.array([[0, 0], [np.nan, 0], [0, 1.0]]), 6)
    with pytest.raises(ValueError, match="n_points must be an integer >= 3"):
        boundary_cloud(TRI, 3.9)  # was truncated to 3


def test_shape_options(tri):
    with pytest.raises(ValueError, match="strict must be True or False"):
        ConvexShape(TRI, strict="no")
    with pytest.raises(ValueError, match=r"translation must be a finite \(2,\) vector"):
        tri.transformed(0.0, np.zeros((3, 2)))  # moved each vertex on its own before
    moved = tri.transformed(0.0, (0.01, 0.0))
    np.testing.assert_allclose(moved.vertices, tri.vertices + [0.01, 0.0])


def test_the_valid_forms_of_numbers_counts_and_seeds_are_still_taken(tri):
    """What worked before the checks and must still: 0-d arrays, whole floats as counts,
    numpy's own seed forms, a seed that an objective does not use, NaN estimates."""
    ConvexShape(TRI, finger_radius=np.array(0.005))
    assert boundary_cloud(TRI, 64.0).shape == boundary_cloud(TRI, 64).shape
    a = finger_errors(np.array(0.001), samples=16.0, seed=np.random.SeedSequence(3))
    np.testing.assert_array_equal(a, finger_errors(0.001, 16, np.random.default_rng(3)))
    b = finger_errors(0.001, 16, [3, 1])
    np.testing.assert_array_equal(b, finger_errors(0.001, 16, np.random.default_rng([3, 1])))
    plan_cage(boundary_cloud(TRI, 30), seed=None, region=np.array(0.9), max_points=20.0)
    assert np.isnan(success_stderr(np.array([0.5, np.nan]), 16)).tolist() == [False, True]
    cam = Camera.look_down(width=8, height=8, fov_y_rad=np.array(0.8))
    act = np.array([0.1, 0.2, -0.3, 0.4, 0.5, -0.6])
    for layout in (act.reshape(6, 1), act.reshape(1, 3, 2)):
        np.testing.assert_array_equal(action_to_world(layout, cam), action_to_world(act, cam))
    with pytest.raises(ValueError, match="integer >= 1, got 3.9"):
        finger_errors(0.001, 3.9)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Camera.look_down(tilt_x_rad=np.pi), "must look down at the table: .* points up"),
        (lambda: Camera.look_down(tilt_x_rad=np.pi / 2), "image's centre points level"),
        (
            lambda: Camera.from_dict({**Camera.look_down().as_dict(), "rotation": np.eye(3)}),
            "not OpenGL's",
        ),
        (
            lambda: Camera.from_dict({**Camera.look_down().as_dict(), "position": [0, 0, -0.5]}),
            r"must be above the table: position z = -0.5 m",
        ),
        (lambda: Camera.look_down(height_m=True), "height_m must be a finite number, got True"),
        (lambda: Camera.look_down(fov_y_rad=True), "fov_y_rad must be a finite number"),
        (lambda: Camera.look_down(height_m="0.5"), "height_m must be a finite number"),
        (lambda: Camera.look_down(tilt_x_rad="a"), "tilt_x_rad must be a finite number"),
        (lambda: Camera.look_down(target_xy=(0,)), "target_xy must be two finite numbers"),
        (lambda: Camera.from_dict(None), "a camera dict must be a dict"),
        (
            lambda: Camera.from_dict({**Camera.look_down().as_dict(), "rotation": "eye"}),
            r"rotation must be a finite \(3, 3\) array and position",
        ),
    ],
)
def test_a_camera_that_cannot_see_the_table_or_has_bad_numbers_is_refused(make, match):
    """A camera looking up saw a 1 m tall object in a box's depth image, one looking sideways
    three objects, and the oracle blamed an object that fills the image; ``height_m=True``
    was 1 m."""
    with pytest.raises(ValueError, match=match):
        make()


def test_a_wide_or_tilted_camera_that_sees_the_table_is_taken():
    """The bound is the ray through the image's centre: a 170-degree view straight down, a
    25-degree tilt of the default view and a 120-degree view tilted 29 degrees (whose top
    rows see past the horizon) are cameras, and the table is in front of the centre pixel."""
    for cam in (
        Camera.look_down(fov_y_rad=np.deg2rad(170)),
        Camera.look_down(tilt_y_rad=0.44),
        Camera.look_down(fov_y_rad=np.deg2rad(120), tilt_x_rad=np.deg2rad(29)),
    ):
        assert cam.depth_of_table(cam.width / 2, cam.height / 2) > 0


def test_switches_are_true_or_false_not_truthy():
    """``complete_margin="yes"`` and ``warm="no"`` were taken by their truth, ``strict=1`` as
    True."""
    from analytic import evaluate, evaluate_batch

    tri = ConvexShape([[0, 0], [0.1, 0], [0, 0.1]])
    for call, match in (
        (lambda: evaluate(tri, np.zeros((3, 2)), complete_margin="yes"), "complete_margin"),
        (lambda: evaluate_batch(tri, np.zeros((1, 3, 2)), warm="no"), "warm must be True"),
        (lambda: ConvexShape([[0, 0], [0.1, 0], [0, 0.1]], strict=1), "strict must be True"),
    ):
        with pytest.raises(ValueError, match=match):
            call()
    assert evaluate_batch(tri, np.zeros((1, 3, 2)), warm=np.False_).valid.shape == (1,)


def test_a_shape_far_from_the_origin_keeps_its_orientation():
    """At 1e9 m from the origin the orientation test in absolute coordinates cancelled and
    flipped: the triangle was refused for a zero area of -0.0043 m^2."""
    tri = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]])
    for offset in (1e6, 1e9):
        shape = ConvexShape(tri + offset)
        assert shape.area == pytest.approx(0.005, rel=1e-3)


@pytest.mark.parametrize(
    "points",
    [
        [["0", "0"], ["0.1", "0"], ["0", "0.1"]],
        np.array([[0, 0], [0.1, 0], [0, 0.1]]) + 0j,
        np.array([[0, 0], [1, 0], [0, 1]], bool),
    ],
)
def test_vertices_that_are_not_numbers_are_refused(points):
    """Text was parsed into numbers, complex vertices lost their imaginary part with only a
    ComplexWarning, and bools were taken as 0 and 1 metres."""
    with pytest.raises(ValueError, match=r"vertices must be an \(N, 2\) array of numbers"):
        ConvexShape(points)


def test_real_numbers_in_object_arrays_and_tiny_images_are_still_taken():
    """Review of the checks above: Fractions and Decimals worked as vertices and still do;
    the default 3 x 3 median still reads a 2 x 2 image."""
    from decimal import Decimal
    from fractions import Fraction

    from analytic.perception import segment_objects

    shape = ConvexShape([[Fraction(0), 0], [Fraction(1, 10), 0], [0, Decimal("0.1")]])
    assert shape.area == pytest.approx(0.005)
    cam = Camera.look_down(width=2, height=2)
    assert segment_objects(cam.depth_of_table(*cam.pixel_centres()), cam) == []
