"""Object families and sets of cage_env: shapes, sizes, train/test disjointness, the robustness
filter, parallelograms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cage_env import objects, shapes
from cage_env.scene import resample_ring


def _catalogue(split: str, n: int, seed: int = 0):
    """The first ``n`` entries of the default catalogue (their robustness is in the table), or
    of the catalogue of ``seed``."""
    sampler = objects.ObjectSampler(split, pool_size=1000, pool_seed=seed)
    return [sampler.pool_entry(i) for i in range(n)]


def _draws(family: str, split: str, n: int, seed: int = 0):
    """Unfiltered draws of one family's ``split`` ranges."""
    rng = np.random.default_rng(seed)
    return [objects.draw_family(family, split, rng) for _ in range(n)]


@pytest.mark.parametrize("split", ["train", "test", "hard"])
def test_catalogue_objects_are_valid_convex_prisms(split):
    objs = _catalogue(split, 300)
    lo, hi = objects.HARD_SIZE_RANGE_M if split == "hard" else objects.SIZE_RANGE_M
    for o in objs:
        p = o.polygon
        assert p.ndim == 2 and p.shape[1] == 2 and 3 <= len(p) <= 64
        assert np.all(shapes.turn_angles(p) > 0), "strictly convex, counter-clockwise"
        assert np.allclose(shapes.polygon_centroid(p), 0.0, atol=1e-12)
        if o.family != "stick":
            assert lo - 1e-9 <= o.diameter_m <= hi + 1e-9
        assert 0.01 <= o.height_m <= 0.08
        assert o.cageable and not shapes.is_parallelogram(p)
        assert not p.flags.writeable
    families = {o.family for o in objs}
    assert families == set(objects.OBJECT_SETS[split])


@pytest.mark.parametrize("split", ["train", "test", "hard"])
def test_catalogue_keeps_only_objects_on_its_side_of_the_robustness_bar(split):
    from cage_env.catalogue import ROBUSTNESS_BAR, achievable_robustness

    rob = np.array([achievable_robustness(o.polygon) for o in _catalogue(split, 1000)])
    if split == "hard":
        assert np.all(rob < ROBUSTNESS_BAR)
    else:
        assert np.all(rob >= ROBUSTNESS_BAR)
        assert np.mean(rob) > 0.95


def test_the_shipped_table_matches_the_planner():
    """A few shipped values recomputed from scratch (the table is not stale), the validation
    catalogues' (train, edge, beyond and beyond_near, object_seed=1:
    experiments.object_sets.VALIDATION)
    included."""
    from cage_env.catalogue import _shipped, compute_robustness, outline_key

    sets = ("train", "edge", "beyond", "beyond_near")
    validation = [o for st in sets for o in _catalogue(st, 2, seed=1)]
    for o in _catalogue("test", 3) + _catalogue("hard", 2) + validation:
        key = outline_key(o.polygon, 0.005)
        assert key in _shipped()
        assert compute_robustness(o.polygon, 0.005) == _shipped()[key]


def test_train_and_test_are_disjoint_by_parameters():
    def params(family, split, name):
        return [dict(o.params)[name] for o in _draws(family, split, 300, 1)]

    assert max(params("polygon", "train", "n_sides")) <= 9
    assert min(params("polygon", "test", "n_sides")) >= 10
    assert min(params("triangle", "train", "min_angle_rad")) >= np.deg2rad(35) - 1e-12
    assert max(params("triangle", "test", "min_angle_rad")) < np.deg2rad(35)
    assert min(params("triangle", "test", "min_angle_rad")) >= np.deg2rad(25) - 1e-12
    assert max(params("ellipse", "train", "aspect")) <= 1.12
    assert min(params("ellipse", "test", "aspect")) >= 1.12
    assert min(params("rounded_rect", "train", "corner_fraction")) >= 0.85
    assert max(params("rounded_rect", "test", "corner_fraction")) < 0.85
    assert min(params("egg", "train", "width_ratio")) >= 0.88
    assert max(params("egg", "test", "width_ratio")) < 0.88
    # The hard ranges lie outside both.
    assert min(params("ellipse", "hard", "aspect")) >= 1.5
    assert max(params("triangle", "hard", "min_angle_rad")) < np.deg2rad(20)
    assert min(params("rounded_rect", "hard", "aspect")) >= 1.3
    assert all(o.family == "stick" for o in _draws("stick", "hard", 5))
    with pytest.raises(ValueError, match="not in the 'train' set"):
        objects.draw_family("stick", "train", np.random.default_rng(0))
    # And no outline appears in both catalogues.
    keys = {o.polygon.tobytes() for o in _catalogue("train", 1000)}
    assert not any(o.polygon.tobytes() in keys for o in _catalogue("test", 1000))


# Each family's parameter, its name in ``params`` and a unit conversion to _RANGES' units.
_PARAM = {
    "polygon": ("n_sides", 1.0),
    "triangle": ("min_angle_rad", 180.0 / np.pi),
    "ellipse": ("aspect", 1.0),
    "rounded_rect": ("corner_fraction", 1.0),
    "egg": ("width_ratio", 1.0),
}
# The test ranges, written out by hand from the module's table (not read from _RANGES).
_TEST = {
    "polygon": (10, 12),
    "triangle": (25.0, 35.0),
    "ellipse": (1.12, 1.25),
    "rounded_rect": (0.7, 0.85),
    "egg": (0.82, 0.88),
}
_TRAIN = {
    "polygon": (4, 9),
    "triangle": (35.0, 60.0),
    "ellipse": (1.0, 1.12),
    "rounded_rect": (0.85, 1.0),
    "egg": (0.88, 0.96),
}

_BEYOND = {
    "polygon": (13, 16),
    "triangle": (20.0, 25.0),
    "ellipse": (1.25, 1.5),
    "rounded_rect": (0.5, 0.7),
    "egg": (0.76, 0.82),
}


@pytest.mark.parametrize("family", sorted(_PARAM))
def test_wide_edge_and_beyond_never_draw_a_test_parameter(family):
    """ "edge" lies inside the train range, on the test's side; "beyond" lies on the far side
    of the test range from the train range; "wide" draws the train range and the beyond range,
    with the test range between them, and never inside it."""
    name, unit = _PARAM[family]
    t_lo, t_hi = _TEST[family]
    tr_lo, tr_hi = _TRAIN[family]
    edge = np.array([dict(o.params)[name] * unit for o in _draws(family, "edge", 300, 2)])
    wide = np.array([dict(o.params)[name] * unit for o in _draws(family, "wide", 600, 3)])
    far = np.array([dict(o.params)[name] * unit for o in _draws(family, "beyond", 300, 4)])
    assert np.all((edge >= tr_lo - 1e-9) & (edge <= tr_hi + 1e-9))
    train_side_of_test = tr_lo >= t_hi - 1e-9  # train above the test range (angles, radii)
    for v in (wide, far):
        inside = (v > t_lo + 1e-9) & (v < t_hi - 1e-9)
        if family == "polygon":  # integer side counts: the test's are 10-12
            inside = (v >= t_lo) & (v <= t_hi)
        assert not inside.any()
    in_train = (wide >= tr_lo - 1e-9) & (wide <= tr_hi + 1e-9)
    beyond = ~in_train
    # About half the draws each side (a binomial of 600 at 1/2 is within 0.4-0.6 here).
    assert 0.4 < beyond.mean() < 0.6
    # The beyond set is wide's other range (written out by hand below).
    b_lo, b_hi = _BEYOND[family]
    for v in (far, wide[beyond]):
        assert np.all((v >= b_lo - 1e-9) & (v <= b_hi + 1e-9))
    if train_side_of_test:
        assert np.all(wide[beyond] < t_lo + 1e-9)  # beyond: the far side of the test range
        assert np.all(far < t_lo + 1e-9)
        assert edge.max() < tr_lo + 0.5 * (tr_hi - tr_lo)  # the edge faces the test range
    else:
        assert np.all(wide[beyond] > t_hi - 1e-9)
        assert np.all(far > t_hi - 1e-9)
        assert edge.min() > tr_lo + 0.5 * (tr_hi - tr_lo)


# beyond's halves, written out by hand: the one next to the test range, and the other.
_BEYOND_NEAR = {
    "polygon": (13, 14),
    "triangle": (22.5, 25.0),
    "ellipse": (1.25, 1.375),
    "rounded_rect": (0.6, 0.7),
    "egg": (0.79, 0.82),
}
_BEYOND_FAR = {
    "polygon": (15, 16),
    "triangle": (20.0, 22.5),
    "ellipse": (1.375, 1.5),
    "rounded_rect": (0.5, 0.6),
    "egg": (0.76, 0.79),
}


def _within(v, lo_hi):
    return (v >= lo_hi[0] - 1e-9) & (v <= lo_hi[1] + 1e-9)


@pytest.mark.parametrize("family", sorted(_PARAM))
def test_wide_proxy_surrounds_beyond_near_as_wide_surrounds_the_test_range(family):
    """beyond_near and beyond_far split beyond, the near half touching the test range;
    wide_proxy draws the train range or beyond_far, so beyond_near lies between its ranges
    (and the test range too), and wide_proxy never draws a test or a beyond_near parameter."""
    name, unit = _PARAM[family]
    near = np.array([dict(o.params)[name] * unit for o in _draws(family, "beyond_near", 300, 5)])
    far = np.array([dict(o.params)[name] * unit for o in _draws(family, "beyond_far", 300, 6)])
    proxy = np.array([dict(o.params)[name] * unit for o in _draws(family, "wide_proxy", 600, 7)])
    assert np.all(_within(near, _BEYOND_NEAR[family]))
    assert np.all(_within(far, _BEYOND_FAR[family]))
    in_train, in_far = _within(proxy, _TRAIN[family]), _within(proxy, _BEYOND_FAR[family])
    assert np.all(in_train | in_far)
    assert 0.4 < in_far.mean() < 0.6
    # the near half touches the test range; the far half does not
    t_lo, t_hi = _TEST[family]
    step = 1 if family == "polygon" else 0
    n_lo, n_hi = _BEYOND_NEAR[family]
    assert n_lo == t_hi + step or n_hi == t_lo - step
    # beyond_near (and the test range) between the proxy's two ranges, on every family
    for lo_hi in (_BEYOND_NEAR[family], _TEST[family]):
        mid = 0.5 * (lo_hi[0] + lo_hi[1])
        below = proxy[proxy < mid]
        above = proxy[proxy > mid]
        assert len(below) and len(above)
        if family == "polygon":
            assert not np.any((proxy >= lo_hi[0]) & (proxy <= lo_hi[1]))
        else:
            assert not np.any((proxy > lo_hi[0] + 1e-9) & (proxy < lo_hi[1] - 1e-9))


def test_beyond_near_validation_catalogue_is_shipped_and_passes_the_bar():
    from cage_env import catalogue

    objs = _catalogue("beyond_near", 1000, seed=1)
    assert {o.family for o in objs} == set(objects.OBJECT_SETS["beyond_near"])
    shipped = catalogue._shipped()
    keys = [catalogue.outline_key(o.polygon, 0.005) for o in objs]
    assert all(k in shipped for k in keys)
    assert all(shipped[k] >= catalogue.ROBUSTNESS_BAR for k in keys)


def test_wide_edge_and_beyond_catalogues_pass_the_bar_and_have_every_family():
    from cage_env.catalogue import ROBUSTNESS_BAR, achievable_robustness

    for split in ("wide", "edge"):
        objs = _catalogue(split, 40)
        assert {o.family for o in objs} == set(objects.OBJECT_SETS[split])
        assert all(achievable_robustness(o.polygon) >= ROBUSTNESS_BAR for o in objs[:10])
    # Most beyond draws of ellipses and rounded rectangles fail the bar (8% and 33% pass):
    # its validation catalogue (object_seed=1, shipped) has them all, but only 2% and 8%.
    objs = _catalogue("beyond", 1000, seed=1)
    fam = [o.family for o in objs]
    assert set(fam) == set(objects.OBJECT_SETS["beyond"])
    assert 0.005 < fam.count("ellipse") / 1000 < 0.05
    assert all(achievable_robustness(o.polygon) >= ROBUSTNESS_BAR for o in objs)
    # The train and test catalogues are what they were (the new sets draw nothing extra from
    # their streams): their entries are still the outlines the shipped table was built from.
    from cage_env import catalogue

    shipped = catalogue._shipped()
    for split in ("train", "test"):
        keys = [catalogue.outline_key(o.polygon, 0.005) for o in _catalogue(split, 30)]
        assert all(k in shipped for k in keys)


def test_family_range_of_a_union_needs_an_rng():
    assert objects.family_range("triangle", "edge") == (35.0, 42.0)
    with pytest.raises(ValueError, match="union"):
        objects.family_range("triangle", "wide")
    for family, split in (("teapot", "train"), ("egg", "hard"), ("egg", "nope")):
        with pytest.raises(ValueError, match="no .* range for family"):
            objects.family_range(family, split)


def test_sets_are_reproducible_from_the_seed():
    a, b = _draws("polygon", "train", 50, 7), _draws("polygon", "train", 50, 7)
    assert all(
        np.array_equal(x.polygon, y.polygon) and x.height_m == y.height_m for x, y in zip(a, b)
    )
    c = _draws("polygon", "train", 50, 8)
    assert not all(np.array_equal(x.polygon, y.polygon) for x, y in zip(a, c))


def test_catalogue_is_fixed_and_independent_of_episode_seeds():
    s1 = objects.ObjectSampler("train", pool_size=8, pool_seed=3)
    s2 = objects.ObjectSampler("train", pool_size=8, pool_seed=3)
    assert all(np.array_equal(s1.pool_entry(i).polygon, s2.pool_entry(i).polygon) for i in range(8))
    picks = {s1.sample(np.random.default_rng(k)).name for k in range(100)}
    assert picks <= {s1.pool_entry(i).name for i in range(8)}
    other = objects.ObjectSampler("train", pool_size=8, pool_seed=4)
    assert not np.array_equal(other.pool_entry(0).polygon, s1.pool_entry(0).polygon)


def test_a_rejected_draw_is_replaced_by_the_next_of_the_same_stream():
    from cage_env.catalogue import ROBUSTNESS_BAR

    s = objects.ObjectSampler("test", pool_size=1000, pool_seed=0)
    for i in range(200):
        s.pool_entry(i)
    rejected = [d for d in s.draws if not d[2]]
    assert rejected, "some test draws fall below the bar"
    assert all(r < ROBUSTNESS_BAR for _, r, _ in rejected)
    assert sum(ok for _, _, ok in s.draws) == 200


def test_paper_objects_at_realistic_sizes():
    assert objects.PAPER_OBJECTS == (
        "mouse",
        "bottle_cap",
        "plate",
        "tape",
        "tape_box",
        "paper_box",
    )
    sizes = {n: objects.named_object(n).diameter_m for n in objects.PAPER_OBJECTS}
    assert 0.10 < sizes["mouse"] < 0.13
    assert 0.03 < sizes["bottle_cap"] < 0.05
    assert 0.15 < sizes["plate"] < 0.25
    assert 0.08 < sizes["tape"] < 0.11
    assert 0.12 < sizes["tape_box"] < 0.16
    assert 0.19 < sizes["paper_box"] < 0.21
    box = objects.named_object("paper_box").polygon
    assert len(box) == 3, "the paper box is the triangle of Figs. 7 and 11"
    assert not shapes.is_parallelogram(objects.named_object("tape_box").polygon)
    sampler = objects.ObjectSampler("paper")
    names = {sampler.sample(np.random.default_rng(k)).name for k in range(100)}
    assert names == set(objects.PAPER_OBJECTS)


def test_parallelograms_are_named_but_flagged_uncageable():
    for name in ("square", "rectangle", "parallelogram"):
        obj = objects.named_object(name)
        assert shapes.is_parallelogram(obj.polygon) and not obj.cageable
    assert objects.named_object("equilateral_triangle").cageable
    custom = objects.ConvexObject.from_polygon([[0, 0], [0.1, 0], [0.1, 0.05], [0, 0.05]])
    assert not custom.cageable


def test_unknown_object_lists_the_valid_names():
    with pytest.raises(ValueError, match="valid names: .*mouse.*paper_box"):
        objects.named_object("teapot")
    with pytest.raises(ValueError, match="object_set"):
        objects.ObjectSampler("validation")
    with pytest.raises(ValueError):
        objects.ConvexObject.from_polygon([[0, 0], [1, 1], [2, 2]])  # collinear
    with pytest.raises(ValueError):
        objects.ConvexObject.from_polygon([[0, 0], [np.nan, 1], [2, 0]])


def test_family_names_draw_random_members(rng):
    stick = objects.named_object("stick", rng, split="train")  # a hard-only family
    assert stick.family == "stick"
    tri = objects.named_object("triangle", rng, split="test")
    assert np.deg2rad(25) <= dict(tri.params)["min_angle_rad"] < np.deg2rad(35)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(3, 12), seed=st.integers(0, 2**31 - 1))
def test_valtr_polygons_have_exactly_n_vertices(n, seed):
    p = shapes.valtr_polygon(n, 0.1, np.random.default_rng(seed))
    assert p.shape == (n, 2)
    assert np.all(shapes.turn_angles(p) > 0)
    assert np.isclose(shapes.diameter(p), 0.1)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(3, 40), extra=st.integers(0, 40), seed=st.integers(0, 2**31 - 1))
def test_resample_ring_keeps_every_vertex_on_the_outline(n, extra, seed):
    poly = shapes.valtr_polygon(n, 0.1, np.random.default_rng(seed))
    ring, mask = resample_ring(poly, n + extra, return_mask=True)
    assert ring.shape == (n + extra, 2)
    assert np.array_equal(ring[mask], poly)
    # Extra points lie on the edges: the area and the hull do not change.
    assert np.isclose(shapes.polygon_area(ring), shapes.polygon_area(poly))
    assert np.all(shapes.turn_angles(ring) > -1e-9)


def test_triangles_follow_the_law_of_sines():
    t = shapes.triangle_from_angles(np.deg2rad([30.0, 60.0, 90.0]), 0.2)
    sides = sorted(np.linalg.norm(np.roll(t, -1, 0) - t, axis=1))
    assert np.allclose(sides, [0.1, 0.2 * np.sqrt(3) / 2, 0.2])
    with pytest.raises(ValueError):
        shapes.triangle_from_angles([1.0, 1.0, 1.0], 0.1)
