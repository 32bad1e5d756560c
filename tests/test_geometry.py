"""analytic.geometry is the one home of the shared planar geometry (issue 12, section 1): the
env, the agents and the experiments call it, and the seeded generators keep their draws."""

from __future__ import annotations

import numpy as np
import pytest

from analytic import ConvexShape, geometry
from analytic.planner import boundary_cloud

# Values of the seeded generators before they moved to analytic.geometry: a changed order of
# draws would change them completely (the tolerance only allows for another platform's libm).
VALTR_7_SEED0_VERTEX0 = [-0.03083959250241978, 0.03859512630354936]
PHYSICS_SEED3 = (9, [-0.06785769017677615, 0.05010027735996071])
NEAR_BY_LENGTH = [
    [-0.004623321101937724, -0.02571722110681918],
    [0.019105480133350332, 0.009600745609358623],
    [0.03884308237148246, -0.03318676549506179],
]
NEAR_UNIFORM = [
    [0.02615357428828753, -0.02827063563408143],
    [-0.012496211300796619, 0.031808487992062116],
    [0.008921086602303693, -0.024720250964927394],
]
STAR = [-0.011736846575372935, 0.01935430938231304]


def test_the_env_and_the_agents_use_the_one_geometry_module():
    from agents import baselines
    from cage_env import shapes

    assert shapes.polygon_area is geometry.signed_area
    for name in ("polygon_centroid", "centred_ccw", "diameter", "valtr_polygon"):
        assert getattr(shapes, name) is getattr(geometry, name), name
    sq = np.array([[0, 0], [2, 0], [2, 2], [0, 2.0]])
    assert baselines.polygon_centroid(sq).tolist() == geometry.polygon_centroid(sq).tolist()
    assert baselines.polygon_centroid(np.array([[0, 0], [1, 1], [2, 2.0]])).tolist() == [1, 1]


def test_shape_centroid_is_the_shoelace_centroid_about_a_local_origin():
    p = geometry.valtr_polygon(9, 0.1, np.random.default_rng(4)) + [1e3, -2e3]
    s = ConvexShape(p)
    v = s.vertices
    local = geometry.polygon_centroid(v - v.mean(axis=0), area=s.area)
    assert np.array_equal(s.centroid, v.mean(axis=0) + local)
    assert np.allclose(s.centroid, [1e3, -2e3], atol=1e-9)


def test_both_resampling_rules_keep_every_vertex():
    from cage_env.scene import resample_ring

    p = geometry.valtr_polygon(7, 0.1, np.random.default_rng(0))
    for rule in ("share", "extra"):
        pts, mask = geometry.resample_boundary(p, 40, rule=rule, return_mask=True)
        assert pts.shape == (40, 2) and np.array_equal(pts[mask], p), rule
    assert np.array_equal(resample_ring(p, 40), geometry.resample_boundary(p, 40, rule="extra"))
    v = ConvexShape(p).vertices
    assert np.array_equal(boundary_cloud(p, 40), geometry.resample_boundary(v, 40))
    with pytest.raises(ValueError, match="rule"):
        geometry.resample_boundary(p, 40, rule="even")
    with pytest.raises(ValueError, match="at least the number of vertices"):
        geometry.resample_boundary(p, 5)


def test_seeded_generators_keep_their_draws():
    p = geometry.valtr_polygon(7, 0.1, np.random.default_rng(0))
    assert p[0] == pytest.approx(VALTR_7_SEED0_VERTEX0, rel=1e-12)
    f = geometry.near_contact_fingers(
        p, np.random.default_rng(1), 5, gap_max_m=0.002, finger_radius_m=0.003
    )
    assert np.allclose(f[4], NEAR_BY_LENGTH, rtol=1e-12, atol=0)
    f = geometry.near_contact_fingers(
        p, np.random.default_rng(1), 5, gap_max_m=0.002, by_length=False, t_range=(0, 1)
    )
    assert np.allclose(f[4], NEAR_UNIFORM, rtol=1e-12, atol=0)
    s = geometry.random_star_polygon(
        np.random.default_rng(2),
        5,
        semi_axes_m=(0.05, 0.03),
        aspect_range=(0.5, 1),
        radius_range=(0.7, 1),
    )
    assert s[2] == pytest.approx(STAR, rel=1e-12)


def test_physics_experiment_polygons_keep_their_draws():
    physics = pytest.importorskip("experiments.physics")
    q = physics.random_convex_polygon(np.random.default_rng(3))
    assert len(q) == PHYSICS_SEED3[0] and q[0] == pytest.approx(PHYSICS_SEED3[1], rel=1e-12)


def test_near_contact_fingers_sit_outside_the_object_within_the_gap():
    sq = np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    f = geometry.near_contact_fingers(
        sq, np.random.default_rng(0), 200, gap_max_m=0.002, finger_radius_m=0.005
    )
    outside = np.abs(f - 0.05).max(axis=-1) - 0.05  # distance beyond the nearest side
    assert np.all(outside >= 0.005 - 1e-12) and np.all(outside <= 0.007 + 1e-12)
