"""MuJoCo physics check of the analytic verdicts (cage_env.shaking, experiments.physics).

Hand cases whose answer is known on paper, the escape criterion, the simulated geometry against
the polygon, bad input, and the script's smoke mode. Fast: about 20 s in all.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from analytic import ConvexShape, evaluate  # noqa: E402
from cage_env.shaking import (  # noqa: E402
    ShakeConfig,
    ShakingScene,
    build_mjcf,
    escape_reach,
    has_escaped,
)

R = 0.002  # finger radius, metres
MIDS = np.array([[0.05, 0.0], [0.075, 0.0433], [0.025, 0.0433]])  # edge midpoints


def _out_from_midpoints(tri: np.ndarray, gap_m: float) -> np.ndarray:
    """Fingers (3, 2) on the outward normals through the edge midpoints ``MIDS`` of ``tri`` (the
    reference triangle), gap_m beyond contact."""
    n = MIDS - tri.mean(axis=0)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return MIDS + (R + gap_m) * n


@pytest.fixture(scope="module")
def tri_scene(reference_triangle):
    scene = ShakingScene(reference_triangle, R)
    yield scene
    scene.close()


def test_hand_cage_stays(tri_scene, reference_triangle):
    fingers = _out_from_midpoints(reference_triangle, 0.001)
    assert evaluate(ConvexShape(reference_triangle, finger_radius=R), fingers).complete
    res = tri_scene.shake(fingers, np.random.default_rng(0))
    assert not res.escaped
    assert all(not e.escaped for e in res.episodes)
    assert len(res.episodes) == 4
    # rattled but stayed close, and the contacts stayed stiff
    assert max(e.max_distance_m for e in res.episodes) < 0.5 * res.reach_m
    assert res.max_penetration_m < 1e-4


def test_fingers_too_far_apart_escape(tri_scene, reference_triangle):
    fingers = _out_from_midpoints(reference_triangle, 0.03)
    ev = evaluate(ConvexShape(reference_triangle, finger_radius=R), fingers)
    assert ev.valid and not ev.translational and ev.margin < 0
    res = tri_scene.shake(fingers, np.random.default_rng(0))
    assert res.escaped
    adv = [e for e in res.episodes if e.kind == "adversarial"]
    assert adv and all(e.escaped for e in adv)
    assert all(0 < e.escape_time_s <= 3.0 for e in adv)


def test_translational_only_cage_escapes_by_turning(tri_scene, reference_triangle):
    fingers = _out_from_midpoints(
        reference_triangle, 0.025
    )  # DESIGN demo: escapes after about 8 degrees
    ev = evaluate(ConvexShape(reference_triangle, finger_radius=R), fingers)
    assert ev.translational and not ev.complete
    res = tri_scene.shake(fingers, np.random.default_rng(1))
    assert res.escaped
    assert any(abs(e.final_rotation_rad) > 0.1 for e in res.episodes if e.escaped)


def test_escape_criterion_by_hand():
    sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * 0.05  # circumradius 0.0707 m
    fingers = np.array([[0.06, 0.0], [-0.06, 0.0], [0.0, 0.06]])
    g, reach = escape_reach(sq, fingers, R)
    np.testing.assert_allclose(g, [0.0, 0.02])
    assert reach == pytest.approx(np.hypot(0.06, 0.02) + R + 0.05 * np.sqrt(2))
    assert has_escaped(g + [reach + 1e-6, 0.0], g, reach)
    assert not has_escaped(g + [0.0, reach], g, reach)  # strictly farther
    assert not has_escaped(g, g, reach)


def test_escaped_object_is_separated_from_every_finger(reference_triangle):
    """At the escape distance the object (any orientation) is disjoint from all finger discs."""
    rng = np.random.default_rng(3)
    shape = ConvexShape(reference_triangle)
    fingers = _out_from_midpoints(reference_triangle, 0.001)
    g, reach = escape_reach(reference_triangle, fingers, R)
    local = shape.vertices - shape.centroid
    for _ in range(200):
        a, th = rng.uniform(0, 2 * np.pi, 2)
        centre = g + (reach + 1e-9) * np.array([np.cos(a), np.sin(a)])
        rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        moved = ConvexShape(local @ rot.T + centre, finger_radius=R)
        ev = evaluate(moved, fingers)
        assert ev.valid and not ev.translational


def test_simulated_object_is_the_polygon(tri_scene):
    m = tri_scene._models[0]
    d = mujoco.MjData(m)
    q = np.array([0.01, -0.02, 0.7])
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    gid = m.geom("object").id
    mesh = m.geom_dataid[gid]
    start, n = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
    verts = m.mesh_vert[start : start + n] @ d.geom_xmat[gid].reshape(3, 3).T + d.geom_xpos[gid]
    want = tri_scene.world_vertices(q)
    got = verts[:, :2]
    dist = np.min(np.linalg.norm(got[:, None] - want[None], axis=-1), axis=1)
    assert dist.max() < 1e-7  # mesh vertices are stored in float32
    assert np.ptp(verts[:, 2]) == pytest.approx(ShakeConfig().thickness_m)


def test_contact_depth_matches_geometry(tri_scene, reference_triangle):
    """Sphere fingers give MuJoCo contacts whose depth is the true disc-polygon overlap."""
    m = tri_scene._models[0]
    d = mujoco.MjData(m)
    fingers = _out_from_midpoints(reference_triangle, 0.001)
    fingers[0] = MIDS[0] + [0.0, -(R - 5e-5)]  # 50 um into the bottom edge
    for i, b in enumerate(tri_scene._finger_ids):
        m.body_pos[b, :2] = fingers[i]
    mujoco.mj_forward(m, d)
    depth = [-d.contact[k].dist for k in range(d.ncon)]
    assert d.ncon >= 1
    assert max(depth) == pytest.approx(5e-5, abs=1e-8)


def test_bad_input(tri_scene, reference_triangle):
    with pytest.raises(ValueError, match="penetrates"):
        tri_scene.shake(np.r_[MIDS[:2], [[0.05, 0.03]]], np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"\(3, 2\)"):
        tri_scene.shake(np.zeros((2, 2)), np.random.default_rng(0))
    with pytest.raises(ValueError, match="Generator"):
        tri_scene.shake(_out_from_midpoints(reference_triangle, 0.001), 0)
    with pytest.raises(ValueError, match="finger_radius_m"):
        ShakingScene(reference_triangle, 0.0)
    with pytest.raises(ValueError, match="timestep_s"):
        ShakeConfig(timestep_s=-1.0)
    with pytest.raises(ValueError, match="finger_geom"):
        ShakeConfig(finger_geom="box")
    with pytest.raises(ValueError, match="thickness_m / 2"):
        build_mjcf(reference_triangle - reference_triangle.mean(axis=0), 0.02, ShakeConfig())


def test_script_smoke_mode(tmp_path, capsys):
    from experiments.physics import main

    assert main(["--smoke", "--no-progress", "--workers", "1", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "physics_smoke.md").read_text()
    assert "Made by `python -m experiments.physics --smoke" in text
    assert "| yes | 0 |" in text  # no complete cage escaped
    # the robust planner's cages and their perturbed copies run with the env's 5 mm fingers
    assert "| robust | 5 mm | 2 | 0 |" in text
    assert "| robust_perturbed | 5 mm |" in text
    assert "smoke ok" in capsys.readouterr().out


def test_robust_sets_keep_the_analytic_verdict():
    """Robust cages carry their radius and robustness; perturbed copies keep whatever verdict
    the evaluator gives, and penetrating draws are counted, not kept."""
    from experiments.physics import Skipped, make_placements, perturbed_placements

    r = 0.005
    skipped = Skipped()
    (cage,) = make_placements("robust", 1, r, np.random.default_rng(0), skipped=skipped)
    shape = ConvexShape(cage.vertices, finger_radius=r)
    assert cage.set_name == "robust" and cage.finger_radius_m == r
    assert 0.0 <= cage.robustness <= 1.0
    assert cage.complete == evaluate(shape, cage.fingers).complete
    out = perturbed_placements(cage, np.random.default_rng(1), 40, 0.002, skipped)
    assert skipped.perturbed_drawn == 40
    assert len(out) == 40 - skipped.perturbed_penetrating
    assert skipped.perturbed_penetrating > 0  # 2 mm errors push some 5 mm fingers inside
    for p in out:
        ev = evaluate(shape, p.fingers)
        assert ev.valid and p.complete == ev.complete and p.translational == ev.translational
        assert p.set_name == "robust_perturbed" and p.object_id == cage.object_id
        assert p.finger_radius_m == r and p.robustness == cage.robustness
    assert 0 < len(out)
    with pytest.raises(ValueError, match="perturbed_placements"):
        make_placements("robust_perturbed", 1, r, np.random.default_rng(0))


def test_script_rejects_perturbed_without_robust():
    from experiments.physics import main

    with pytest.raises(SystemExit) as exc:
        main(["--sets", "robust_perturbed", "--no-progress"])
    assert exc.value.code == 2


def test_script_help(capsys):
    from experiments.physics import main

    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "--smoke" in capsys.readouterr().out
