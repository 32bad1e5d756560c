"""Anti-aliased depth (``depth_supersample``) and the sub-pixel outline (``subpixel=True``).

- The env and the scene: ``depth_supersample=1`` is the observation as it always was; ``k > 1``
  renders ``k W x k H`` and box-filters it to ``W x H``, so that pixels inside a flat face keep
  their depth and pixels on an outline mix the table and the top; bad values raise.
- Perception: on anti-aliased depth the half-height crossing puts the outline within a fraction
  of a pixel of the truth (the crack outline is off by up to a pixel), and it never does worse
  than the crack outline on ordinary depth or beside a touching object.
- The experiment's signed distance and its smoke run.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage
from test_perception import BOX, PENTAGON, QUAD, errors_px, look_down, pixel_size_m, render_depth

import cage_env  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from analytic import Camera
from analytic.perception import segment_objects
from cage_env.scene import CageScene, box_downsample


# --------------------------------------------------------------------------- scene and env
@pytest.fixture(scope="module")
def scenes(prism_scene):
    """conftest's prism scene rendered with one ray per pixel (1) and 4 x 4 (4)."""
    return {k: prism_scene(depth_supersample=k) for k in (1, 4)}


def _render(scene, tilt):
    cam = Camera.look_down(
        width=64,
        height=48,
        fov_y_rad=np.deg2rad(45.0),
        height_m=0.5,
        target_xy=(0.01, -0.02),
        tilt_x_rad=tilt[0],
        tilt_y_rad=tilt[1],
    )
    scene.set_camera(cam)
    scene.set_target(None, pose=(0.02, 0.01, 0.4), static_index=0)
    return scene.render_depth().copy()


def test_supersample_one_renders_one_ray_per_pixel_centre(scenes):
    scene = scenes[1]
    depth = _render(scene, (0.03, -0.02))
    raw = scene.renderer.render_depth(scene.data, scene.cam_ids["depth"], 64, 48)
    assert depth.dtype == np.float32 and np.array_equal(depth, raw)


@pytest.mark.parametrize("tilt", [(0.0, 0.0), (0.03, -0.02)])
def test_supersampled_faces_keep_their_depth_and_edges_mix(scenes, tilt, scene_prism_top_m):
    d1, d4 = _render(scenes[1], tilt), _render(scenes[4], tilt)
    assert d4.shape == (48, 64) and d4.dtype == np.float32
    lo = ndimage.minimum_filter(d1, size=5)
    hi = ndimage.maximum_filter(d1, size=5)
    flat = hi - lo < 0.002  # 5 x 5 on one face (the top or the table), away from the outline
    assert flat.sum() > 2000 and (flat & (d1 < 0.5 - scene_prism_top_m + 0.002)).sum() > 20
    atol = 0.0 if tilt == (0.0, 0.0) else 2e-5  # both faces are planes of constant depth
    np.testing.assert_allclose(d4[flat], d1[flat], rtol=0, atol=atol)
    edge = ~flat
    near, far = ndimage.minimum_filter(d1, size=3), ndimage.maximum_filter(d1, size=3)
    assert np.all(d4[edge] >= near[edge] - 2e-5) and np.all(d4[edge] <= far[edge] + 2e-5)
    step = edge & (far - near > 0.04)  # beside the top edge, where table meets top
    mixed = step & (d4 > near + 0.005) & (d4 < far - 0.005)  # partial coverage
    assert mixed.sum() > 20
    if tilt == (0.0, 0.0):  # no side wall in view: exact depth has only the top and the table
        assert not (step & (d1 > near + 0.005) & (d1 < far - 0.005)).any()


def test_box_downsample_is_the_block_mean():
    a = np.random.default_rng(0).random((12, 8)).astype(np.float32)
    b = box_downsample(a, 4)
    assert b.shape == (3, 2) and b.dtype == np.float32
    assert b[1, 1] == pytest.approx(float(a[4:8, 4:8].mean()), abs=1e-7)
    with pytest.raises(ValueError, match="multiple of k=5"):
        box_downsample(a, 5)


@pytest.mark.parametrize("obs_mode", ["uint8", "depth_m"])
def test_env_default_observation_is_unchanged(obs_mode):
    import gymnasium as gym

    kw = dict(object_set="paper", obs_mode=obs_mode)
    opts = {"object": "paper_box", "pose": (0.01, -0.02, 0.3)}
    envs = [
        gym.make("ThreeFingerCage-v0", **kw),
        gym.make("ThreeFingerCage-v0", depth_supersample=1, **kw),
    ]
    obs = [env.reset(seed=3, options=opts)[0] for env in envs]
    assert obs[0].dtype == obs[1].dtype and np.array_equal(obs[0], obs[1])
    for env in envs:
        env.close()


def test_env_supersampled_observation():
    import gymnasium as gym

    # 8 x 64 = 512 pixels: beyond the 256 x 256 colour render, so the off-screen buffer grows.
    env = gym.make(
        "ThreeFingerCage-v0",
        object_set="paper",
        obs_mode="depth_m",
        depth_supersample=8,
        sensor_noise="none",
    )
    obs, info = env.reset(seed=0, options={"object": "paper_box", "pose": (0.0, 0.0, 0.0)})
    assert obs.shape == (64, 64, 1) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)
    d = obs[..., 0]
    assert d.min() == pytest.approx(0.5 - info["object_height_m"], abs=1e-4)
    top, table = d.min(), d.max()
    assert ((d > top + 0.005) & (d < table - 0.01)).sum() > 10  # mixed outline pixels
    env.close()


@pytest.mark.parametrize("bad", [0, 9, -1, 2.0, "4", True, None])
def test_bad_supersample_raises(bad):
    import gymnasium as gym

    with pytest.raises(ValueError, match="depth_supersample must be an integer from 1 to 8"):
        gym.make("ThreeFingerCage-v0", object_set="paper", depth_supersample=bad)
    with pytest.raises(ValueError, match="depth_supersample"):
        CageScene(obs_size=(8, 8), depth_supersample=bad)


# --------------------------------------------------------------------------- perception
def antialiased_depth(camera: Camera, prisms, k: int = 4) -> np.ndarray:
    """Mean z-depth (metres) of ``k x k`` rays per pixel, like ``depth_supersample=k``."""
    fine = Camera.look_down(
        width=k * camera.width,
        height=k * camera.height,
        fov_y_rad=2 * np.arctan(0.5 * camera.height / camera.fy),
        height_m=camera.position[2],
        target_xy=(0.0, 0.0),
    )
    fine = Camera(
        fine.width,
        fine.height,
        camera.fx * k,
        camera.fy * k,
        camera.cx * k,
        camera.cy * k,
        camera.rotation,
        camera.position,
        camera.table_height_m,
    )
    return box_downsample(render_depth(fine, prisms), k).astype(float)


def _errors_px(seg, poly, cam) -> np.ndarray:
    from experiments.perception_error import signed_distances_m

    return signed_distances_m(seg.boundary, poly) / pixel_size_m(cam)


@pytest.mark.parametrize(
    ("tilt_deg", "target_xy"), [((0.0, 0.0), (0.0, 0.0)), ((4.0, -3.0), (0.05, 0.04))]
)
@pytest.mark.parametrize("height_m", [0.015, 0.06])
def test_subpixel_outline_of_antialiased_depth(tilt_deg, target_xy, height_m):
    cam = look_down(64, tilt_deg, target_xy=target_xy)
    depth = antialiased_depth(cam, [(PENTAGON, height_m)])
    [crack] = segment_objects(depth, cam)
    [sub] = segment_objects(depth, cam, subpixel=True)
    e_crack, e_sub = _errors_px(crack, PENTAGON, cam), _errors_px(sub, PENTAGON, cam)
    assert np.abs(e_sub).mean() < 0.2 and np.abs(e_sub).max() < 1.0, np.abs(e_sub).max()
    assert np.abs(e_sub).mean() < 0.5 * np.abs(e_crack).mean()
    assert np.abs(np.median(e_sub)) < 0.1  # unbiased; the crack outline shrinks
    # the Segment's conventions hold
    assert sub.pixels.shape == sub.boundary.shape and np.array_equal(sub.pixels, crack.pixels)
    x, y = sub.boundary[:, 0], sub.boundary[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0  # CCW


def test_subpixel_outline_of_noisy_antialiased_depth():
    cam = look_down(64, (2.0, 2.0), target_xy=(0.02, 0.0))
    rng = np.random.default_rng(5)
    clean = antialiased_depth(cam, [(PENTAGON, 0.03)])
    mean_abs = {False: [], True: []}
    for _ in range(3):
        depth = clean + rng.normal(0.0, 0.0012, clean.shape)
        depth[rng.random(clean.shape) < 0.02] = np.nan
        for sp in (False, True):
            [seg] = segment_objects(depth, cam, subpixel=sp)
            mean_abs[sp].append(np.abs(_errors_px(seg, PENTAGON, cam)).mean())
    assert np.mean(mean_abs[True]) < 0.25 and np.mean(mean_abs[True]) < np.mean(mean_abs[False])


@pytest.mark.parametrize("width", [64, 200])
def test_subpixel_on_exact_depth_is_no_worse(width):
    cam = look_down(width, (3.0, -4.0), target_xy=(0.04, 0.05))
    depth = render_depth(cam, [(PENTAGON, 0.04)])  # one ray per pixel: no mixed pixels
    [crack] = segment_objects(depth, cam)
    [sub] = segment_objects(depth, cam, subpixel=True)
    e_crack, e_sub = _errors_px(crack, PENTAGON, cam), _errors_px(sub, PENTAGON, cam)
    assert np.abs(e_sub).mean() <= np.abs(e_crack).mean() + 0.02
    assert max(errors_px(sub.boundary, PENTAGON, cam)) <= 1.5


def test_subpixel_beside_a_touching_lower_object():
    cam = look_down(200, (5.0, 5.0), target_xy=(0.06, 0.1))
    depth = antialiased_depth(cam, [(QUAD, 0.02), (BOX, 0.04)], k=2)
    segs = segment_objects(depth, cam, subpixel=True)
    assert [round(s.height_m, 2) for s in segs] == [0.04, 0.02]
    assert max(errors_px(segs[0].boundary, BOX, cam)) <= 2.0
    assert max(errors_px(segs[1].boundary, QUAD, cam)) <= 3.5


@pytest.mark.parametrize("bad", [1, "yes", None])
def test_subpixel_must_be_a_bool(bad):
    cam = look_down(32)
    with pytest.raises(ValueError, match="subpixel must be True or False"):
        segment_objects(np.full((32, 32), 0.5), cam, subpixel=bad)


# --------------------------------------------------------------------------- the experiment
def test_signed_distance_is_positive_outside():
    from experiments.perception_error import signed_distances_m

    square = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])
    d = signed_distances_m(np.array([[0.05, 0.02], [0.13, 0.05], [0.1, 0.05]]), square)
    np.testing.assert_allclose(d, [-0.02, 0.03, 0.0], atol=1e-12)


def test_experiment_runs(tmp_path):
    from experiments.perception_error import main

    out = tmp_path / "pe.md"
    text = main(
        [
            "--episodes",
            "2",
            "--sizes",
            "32",
            "--supersample",
            "1",
            "2",
            "--object-set",
            "paper",
            "--out",
            str(out),
        ]
    )
    assert out.read_text() == text
    assert "| 32 | 12.94 | 2 | depth_m | subpixel |" in text
