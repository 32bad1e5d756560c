"""The MuJoCo scene: the rendered camera matches analytic.Camera, depth is metric, objects change
in place, rendering is headless, fork-safe, and fails clearly without a GL backend."""

from __future__ import annotations

import multiprocessing as mp
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

import cage_env  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from analytic import Camera
from cage_env.objects import named_object
from cage_env.scene import CageScene

REPO = Path(__file__).resolve().parents[1]


def _camera(tilt=(0.0, 0.0), size=(64, 64), fov_deg=45.0, height=0.5, target=(0.0, 0.0)):
    return Camera.look_down(
        width=size[0],
        height=size[1],
        fov_y_rad=np.deg2rad(fov_deg),
        height_m=height,
        target_xy=target,
        tilt_x_rad=tilt[0],
        tilt_y_rad=tilt[1],
    )


@pytest.fixture(scope="module")
def scene(prism_scene):
    """The scalene triangle of conftest as a 5 cm prism, 64 x 48 pixels."""
    return prism_scene()


@pytest.mark.parametrize("tilt", [(0.0, 0.0), (0.05, -0.03), (-0.04, 0.06)])
def test_mujoco_camera_matches_analytic_camera(scene, tilt, scene_triangle):
    import mujoco  # after cage_env, which chose the headless GL backend

    cam = _camera(tilt, size=(64, 48), target=(0.01, -0.02))
    scene.set_camera(cam)
    scene.set_target(None, pose=(0.02, 0.01, 0.4), static_index=0)
    mujoco.mj_kinematics(scene.model, scene.data)
    mujoco.mj_camlight(scene.model, scene.data)
    cid = scene.cam_ids["depth"]
    r_cv = scene.data.cam_xmat[cid].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
    assert np.allclose(r_cv, cam.rotation, atol=1e-9)
    assert np.allclose(scene.data.cam_xpos[cid], cam.position)
    assert scene.model.cam_fovy[cid] == pytest.approx(np.rad2deg(2 * np.arctan(24 / cam.fy)))

    depth = scene.render_depth()
    assert depth.shape == (48, 64) and depth.dtype == np.float32
    # Known points (the centroid of the prism's top face, a table point) land on the right
    # pixel, which sees their plane at the depth the analytic camera predicts.
    c, s = np.cos(0.4), np.sin(0.4)
    top = scene_triangle @ np.array([[c, s], [-s, c]]) + [0.02, 0.01]
    for point in ([*top.mean(0), 0.05], [0.15, -0.12, 0.0]):
        u, v, _ = cam.project(np.array([point]))
        col, row = int(u[0]), int(v[0])
        on_plane = cam.intersect_plane(np.array([col + 0.5]), np.array([row + 0.5]), point[2])
        assert depth[row, col] == pytest.approx(cam.project(on_plane)[2][0], abs=1e-4)
    # Every pixel: back-projected with its rendered depth, it lies on the top face or the table.
    uu, vv = cam.pixel_centres()
    pts = cam.backproject(uu, vv, depth)
    inner = Polygon(top).buffer(-0.008)
    outer = Polygon(top).buffer(0.008)
    for p in pts.reshape(-1, 3):
        if inner.contains(Point(p[0], p[1])):
            assert p[2] == pytest.approx(0.05, abs=3e-4)
        elif not outer.contains(Point(p[0], p[1])):
            assert p[2] == pytest.approx(0.0, abs=3e-4)


def test_depth_is_metric_z_depth_of_the_table(scene, scene_triangle):
    cam = _camera((0.03, 0.02), size=(64, 48))
    scene.set_camera(cam)
    scene.set_target(scene_triangle, 0.05, pose=(1.0, 1.0, 0.0))  # dynamic mesh, out of view
    depth = scene.render_depth()
    uu, vv = cam.pixel_centres()
    assert np.allclose(depth, cam.depth_of_table(uu, vv), atol=1e-4)
    assert 0.45 < depth.min() and depth.max() < 0.55


def test_static_and_dynamic_meshes_render_the_same_prism(scene, scene_triangle):
    cam = _camera((0.02, -0.01), size=(64, 48))
    scene.set_camera(cam)
    pose = (0.03, -0.02, 1.1)
    scene.set_target(None, pose=pose, static_index=0)
    a = scene.render_depth().copy()
    scene.set_target(scene_triangle, 0.05, pose=pose)
    b = scene.render_depth().copy()
    assert np.abs(a - b).max() < 1e-5
    assert (a < 0.49).sum() > 50, "the prism is in view"


def test_changing_the_object_needs_no_new_renderer(scene):
    scene.set_camera(_camera(size=(64, 48)))
    scene.render_depth()
    renderer, con = scene.renderer, scene.renderer._con
    for k in range(5):
        obj = named_object(["mouse", "plate", "tape", "tape_box", "paper_box"][k])
        scene.set_target(obj.polygon, obj.height_m, pose=(0.0, 0.0, 0.3 * k))
        d = scene.render_depth()
        assert d.min() == pytest.approx(0.5 - obj.height_m, abs=1e-3)
    assert scene.renderer is renderer and scene.renderer._con is con


def test_rgb_render_is_headless_uint8(scene):
    scene.set_top_view((0.0, 0.0), 0.4)
    scene.set_fingers(np.array([[0.1, 0.0], [-0.05, 0.09], [-0.05, -0.09]]), rgba=(1, 0, 0, 1))
    img = scene.render_rgb()
    scene.set_fingers(None)
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8
    assert img.std() > 5, "not a blank picture"


def _child_render(q):
    import gymnasium as gym

    env = gym.make("ThreeFingerCage-v0", object_set="paper")
    obs, _ = env.reset(seed=0)
    q.put(int(obs.max()))


def test_forked_child_can_render_after_the_parent_did():
    """The parent holds a GL context; a forked child that renders must not hang."""
    import gymnasium as gym

    env = gym.make("ThreeFingerCage-v0", object_set="paper")
    first, _ = env.reset(seed=0)
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_child_render, args=(q,))
    p.start()
    p.join(90)
    if p.is_alive():
        p.kill()
        pytest.fail("the forked child hung while rendering")
    assert p.exitcode == 0 and q.get(timeout=5) == int(first.max())
    again, _ = env.reset(seed=0)  # and the parent renders again (a fresh context)
    assert np.array_equal(again, first)
    env.close()


def test_missing_gl_backend_names_mujoco_gl_and_the_package():
    code = (
        "import gymnasium as gym, cage_env\n"
        "env = gym.make('ThreeFingerCage-v0', object_set='paper')\n"
        "try:\n    env.reset(seed=0)\n"
        "except cage_env.GLBackendError as e:\n    print('ERR', e)\n"
    )
    env = dict(os.environ, MUJOCO_GL="disabled", PYTHONPATH=str(REPO))
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert "ERR" in out.stdout, out.stderr
    assert "MUJOCO_GL" in out.stdout and "libegl1" in out.stdout


def test_scene_rejects_mismatched_cameras(scene):
    with pytest.raises(ValueError, match="renders 64x48"):
        scene.set_camera(_camera(size=(32, 32)))
    odd = Camera(64, 48, 50.0, 60.0, 32.0, 24.0, np.diag([1.0, -1.0, -1.0]), [0, 0, 0.5])
    with pytest.raises(ValueError, match="fx == fy"):
        scene.set_camera(odd)
    with pytest.raises(ValueError, match="at most 64"):
        CageScene(static_prisms=[(np.random.default_rng(0).normal(size=(65, 2)), 0.1)])
