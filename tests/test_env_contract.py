"""Contract of ThreeFingerCage-v0: registration, API checkers, determinism, spaces, info, reward,
rendering and bad input."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence
from shapely.geometry import Point, Polygon

import cage_env
from analytic import Camera

REPO = Path(__file__).resolve().parents[1]


def _step_world(env, fingers):
    return env.step(env.unwrapped.world_to_action(np.asarray(fingers)))


def _around(centre, radius, angles_deg):
    a = np.deg2rad(angles_deg)
    return np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)])


# ---------------------------------------------------------------------------- registration
def test_import_registers_the_env(make_env):
    assert cage_env.ENV_ID in gym.registry
    env = make_env()
    assert isinstance(env.unwrapped, cage_env.ThreeFingerCageEnv)
    env.close()


def test_module_prefixed_id_works_without_importing_first():
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'cage_env' not in sys.modules\n"
        "env = gym.make('cage_env:ThreeFingerCage-v0', object_set='paper')\n"
        "obs, info = env.reset(seed=0)\n"
        "print(type(env.unwrapped).__name__, obs.shape)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert "ThreeFingerCageEnv (64, 64, 1)" in out.stdout


# ---------------------------------------------------------------------------- checkers
def test_gymnasium_check_env_without_warnings(make_env):
    env = make_env(max_distractors=1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_sb3_check_env_without_warnings(make_env):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = make_env()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env, warn=True)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_spaces(make_env):
    env = make_env()
    assert env.observation_space == gym.spaces.Box(0, 255, (64, 64, 1), np.uint8)
    assert env.action_space == gym.spaces.Box(-1, 1, (6,), np.float32)
    env.close()
    env = make_env(obs_mode="depth_m", width=48, height=32)
    assert env.observation_space.shape == (32, 48, 1)
    assert env.observation_space.dtype == np.float32
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space and 0.4 < np.median(obs) < 0.6
    env.close()


# ---------------------------------------------------------------------------- determinism
def _episodes(make_env, seed, n=4, **kw):
    env = make_env(max_distractors=2, **kw)
    out = []
    rng = np.random.default_rng(123)
    for k in range(n):
        obs, info = env.reset(seed=seed if k == 0 else None)
        step = env.step(rng.uniform(-1, 1, 6).astype(np.float32))
        out.append((obs, info, step))
    env.close()
    return out


def test_same_seed_gives_identical_observations_and_infos(make_env):
    a, b = _episodes(make_env, 7), _episodes(make_env, 7)
    for (oa, ia, sa), (ob, ib, sb) in zip(a, b):
        assert np.array_equal(oa, ob)
        assert data_equivalence(ia, ib, exact=True)
        assert np.array_equal(sa[0], sb[0]) and sa[1] == sb[1]
        assert data_equivalence(sa[4], sb[4], exact=True)
    c = _episodes(make_env, 8)
    assert not np.array_equal(a[0][0], c[0][0])


def test_observations_and_infos_share_no_memory(make_env):
    env = make_env()
    obs0, info0 = env.reset(seed=0)
    obs1, _, _, _, info1 = env.step(env.action_space.sample())
    obs2, info2 = env.reset()
    arrays = [
        obs0,
        obs1,
        obs2,
        info0["object_polygon"],
        info1["object_polygon"],
        info1["fingers"],
        info2["object_polygon"],
        info0["object_pose"],
    ]
    for i in range(len(arrays)):
        for j in range(i + 1, len(arrays)):
            assert not np.shares_memory(arrays[i], arrays[j])
    before = obs1.copy()
    obs0[...] = 0  # the user scribbles on an observation
    assert np.array_equal(obs1, before)
    env.close()


# ---------------------------------------------------------------------------- episodes
def test_single_step_episodes_with_plain_bools(make_env):
    env = make_env()
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert terminated is True and truncated is False and type(reward) is float
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.action_space.sample())
    env.close()


def test_reset_options_pick_object_and_pose(make_env):
    env = make_env()
    pose = (0.02, -0.01, 0.7)
    obs, info = env.reset(seed=0, options={"object": "paper_box", "pose": pose})
    assert info["object_name"] == "paper_box" and np.allclose(info["object_pose"], pose)
    poly = info["object_polygon"][info["object_vertex_mask"]]
    assert poly.shape == (3, 2) and np.allclose(poly, env.unwrapped.object_polygon)
    # pose = (area centroid, orientation): the object-frame outline rotated by theta, then moved
    c, s = np.cos(pose[2]), np.sin(pose[2])
    local = cage_env.named_object("paper_box").polygon
    assert np.allclose(poly, local @ np.array([[c, s], [-s, c]]) + pose[:2], atol=1e-12)
    assert np.allclose(Polygon(poly).centroid.coords[0], pose[:2], atol=1e-9)
    # a quadrilateral, whose vertex mean (0.05, 0.03) is not its area centroid (0.048, 0.0307):
    # the pose puts the area centroid, not the vertex mean, at (0, 0)
    custom = np.array([[0, 0], [0.08, 0.0], [0.1, 0.05], [0.02, 0.07]])
    _, info = env.reset(options={"object": custom, "pose": (0, 0, 0)})
    assert info["object_name"] == "custom" and info["object_vertex_mask"].sum() == 4
    cpoly = info["object_polygon"][info["object_vertex_mask"]]
    assert np.allclose(Polygon(cpoly).centroid.coords[0], (0.0, 0.0), atol=1e-9)
    gap = np.linalg.norm(cpoly[:, None] - (custom - Polygon(custom).centroid.coords[0]), axis=-1)
    assert np.all(gap.min(axis=1) < 1e-9)  # the same vertices (from another starting vertex)
    _, info = env.reset(options={"object": "stick"})
    assert info["object_family"] == "stick"
    for name in cage_env.PAPER_OBJECTS:
        _, info = env.reset(options={"object": name})
        assert info["object_name"] == name
    env.close()


def test_info_after_reset_and_step(make_env):
    env = make_env()
    _, info = env.reset(seed=3)
    assert {"object_polygon", "object_name", "camera"} <= set(info)
    assert info["object_polygon"].shape == (64, 2)
    cam = Camera.from_dict(info["camera"])
    assert np.allclose(cam.rotation, env.unwrapped.camera.rotation)
    _, reward, _, _, info = env.step(env.action_space.sample())
    for key in (
        "object_polygon",
        "fingers",
        "complete",
        "translational",
        "margin",
        "valid",
        "is_success",
        "reward_success",
        "reward_margin",
        "reward_near_miss",
        "reward_penetration",
    ):
        assert key in info
    assert info["fingers"].shape == (3, 2) and info["is_success"] == info["complete"]
    terms = sum(info[k] for k in info if k.startswith("reward_"))
    assert terms == pytest.approx(reward, abs=1e-12)
    env.close()


def test_camera_lets_an_agent_back_project_the_depth_onto_the_object(make_env):
    env = make_env(
        obs_mode="depth_m",
        sensor_noise=cage_env.SensorConfig.preset("none").with_(tilt_max_rad=np.deg2rad(3)),
    )
    obs, info = env.reset(seed=11, options={"object": "tape_box"})
    cam = Camera.from_dict(info["camera"])
    u, v = cam.pixel_centres()
    pts = cam.backproject(u, v, obs[..., 0]).reshape(-1, 3)
    outline = Polygon(info["object_polygon"])
    top = pts[pts[:, 2] > 0.5 * cage_env.named_object("tape_box").height_m]
    assert len(top) > 30
    assert all(outline.buffer(0.004).contains(Point(p[0], p[1])) for p in top)
    env.close()


def test_action_world_round_trip_through_the_tilted_camera(make_env):
    env = make_env()
    for seed in range(5):
        env.reset(seed=seed)
        a = np.random.default_rng(seed).uniform(-1, 1, 6).astype(np.float32)
        w = env.unwrapped.action_to_world(a)
        assert np.allclose(env.unwrapped.world_to_action(w), a, atol=1e-6)
        footprint = Polygon(env.unwrapped.camera.table_footprint())
        assert all(footprint.buffer(1e-9).contains(Point(*p)) for p in w)
    env.close()


# ---------------------------------------------------------------------------- reward
def test_reward_is_positive_exactly_for_complete_cages_and_terms_sum(make_env, rng):
    env = make_env(sensor_noise="none")
    seen = {"complete": 0, "translational": 0, "open": 0, "invalid": 0}
    for k in range(240):
        env.reset(seed=k)
        poly = env.unwrapped.object_polygon
        angles = rng.uniform(0, 360) + np.array([0, 120, 240]) + rng.normal(0, 10, 3)
        if k % 3:  # near contact: the support points in three spread directions, pushed out
            n = np.column_stack([np.cos(np.deg2rad(angles)), np.sin(np.deg2rad(angles))])
            support = poly[np.argmax(poly @ n.T, axis=0)]
            fingers = support + n * (0.005 + rng.uniform(-0.002, 0.004))
        else:  # around the object at about its size
            c = Polygon(poly).centroid.coords[0]
            fingers = _around(
                c, 0.5 * np.ptp(poly, axis=0).max() + rng.uniform(-0.01, 0.02), angles
            )
        _, reward, _, _, info = _step_world(env, fingers)
        terms = [info[k] for k in info if k.startswith("reward_")]
        assert sum(terms) == pytest.approx(reward, abs=1e-12)
        assert (reward > 0) == info["complete"]
        if not info["valid"]:
            seen["invalid"] += 1
            assert reward <= -2 and info["reward_penetration"] < 0 and info["penetration"] > 0
        elif info["complete"]:
            seen["complete"] += 1
            area = Polygon(poly).area
            assert reward == pytest.approx(1 + info["margin"] / np.sqrt(area))
            assert reward == pytest.approx(info["score"])
        else:
            seen["translational" if info["translational"] else "open"] += 1
            assert -1 < reward < 0 and reward == pytest.approx(info["score"] - 1)
    assert all(n > 0 for n in seen.values()), seen
    env.close()


def test_reward_grows_with_the_margin_and_near_misses_are_informative(make_env):
    env = make_env(sensor_noise="none")
    rewards, margins = [], []
    for gap in (0.0005, 0.002, 0.005):
        env.reset(seed=0, options={"object": "disc", "pose": (0.01, 0.0, 0.0)})
        _, r, _, _, info = _step_world(env, _around((0.01, 0), 0.055 + gap, [90, 210, 330]))
        assert info["complete"] and r > 1
        rewards.append(r)
        margins.append(info["margin"])
    assert rewards[0] > rewards[1] > rewards[2] and margins[0] > margins[1] > margins[2]
    # Near misses: not flat, and closer to a cage is better.
    near = []
    for radius in (0.07, 0.09, 0.12):
        env.reset(seed=0, options={"object": "disc", "pose": (0.0, 0.0, 0.0)})
        _, r, _, _, info = _step_world(env, _around((0, 0), radius, [90, 210, 330]))
        assert info["valid"] and not info["complete"]
        near.append(r)
    assert near[0] > near[1] > near[2] and -1 < near[2]
    # A finger on the object is penalised, and more so the deeper it goes.
    pens = []
    for depth in (0.004, 0.02):
        env.reset(seed=0, options={"object": "disc", "pose": (0.0, 0.0, 0.0)})
        f = _around((0, 0), 0.06, [90, 210, 330])
        f[0] = [0.0, 0.055 - depth]
        _, r, _, _, info = _step_world(env, f)
        assert not info["valid"] and info["reward_penetration"] == r
        pens.append(r)
    assert pens[0] > pens[1] and pens[0] <= -2
    env.close()


def test_parallelograms_are_never_complete_cages(make_env):
    env = make_env(sensor_noise="none", finger_radius_m=0.0)
    rng = np.random.default_rng(1)
    for k in range(40):
        env.reset(seed=k, options={"object": "rectangle", "pose": (0, 0, 0)})
        angles = rng.uniform(0, 360) + np.array([0, 120, 240]) + rng.normal(0, 20, 3)
        _, r, _, _, info = _step_world(env, _around((0, 0), rng.uniform(0.06, 0.08), angles))
        assert not info["translational"] and not info["complete"] and r < 0
    env.close()


def test_oracle_ratio_reward(make_env):
    env = make_env(sensor_noise="none", reward_mode="oracle_ratio")
    env.reset(seed=0, options={"object": "disc", "pose": (0.0, 0.0, 0.0)})
    _, r, _, _, info = _step_world(env, _around((0, 0), 0.0555, [90, 210, 330]))
    assert info["complete"] and info["oracle_margin"] > 0
    assert info["reward_margin"] == pytest.approx(info["margin"] / info["oracle_margin"])
    assert r == pytest.approx(1 + info["reward_margin"])
    env.close()


def test_oracle_ratio_plumbing_with_a_stub_planner(monkeypatch, make_env):
    """The ratio, the per-object cache and the no-cage fallback, without the real planner."""
    import types

    import analytic

    calls = []

    def stub(boundary, *, finger_radius=0.0, **kw):
        calls.append((np.asarray(boundary).shape, finger_radius))
        return types.SimpleNamespace(fingers=np.zeros((3, 2)), margin=0.02)

    monkeypatch.setattr(analytic, "plan_cage", stub, raising=False)
    env = make_env(sensor_noise="none", reward_mode="oracle_ratio")
    for pose in [(0.0, 0.0, 0.0), (0.02, 0.0, 1.0)]:
        env.reset(seed=0, options={"object": "disc", "pose": pose})
        f = _around(pose[:2], 0.0555, [90, 210, 330])
        _, r, _, _, info = _step_world(env, f)
        assert info["complete"] and info["oracle_margin"] == 0.02
        assert info["reward_margin"] == pytest.approx(info["margin"] / 0.02)
        assert r == pytest.approx(1 + info["margin"] / 0.02)
    assert calls == [((64, 2), 0.005)], "planned once per object, whatever the pose"
    monkeypatch.setattr(
        analytic, "plan_cage", lambda b, **kw: types.SimpleNamespace(fingers=None, margin=0.0)
    )
    env.reset(seed=0, options={"object": "paper_box", "pose": (0.0, 0.0, 0.0)})
    _, r, _, _, info = env.step(env.action_space.sample())
    assert info["oracle_margin"] == 0.0
    env.close()


# ---------------------------------------------------------------------------- rendering
def test_rgb_render_shows_the_verdict(make_env):
    env = make_env(render_mode="rgb_array", sensor_noise="none")
    env.reset(seed=0, options={"object": "disc", "pose": (0.0, 0.0, 0.0)})
    before = env.render()
    assert before.shape == (256, 256, 3) and before.dtype == np.uint8
    _step_world(env, _around((0, 0), 0.056, [90, 210, 330]))
    after = env.render()
    assert tuple(after[0, 128]) == (25, 204, 51), "green frame for a complete cage"
    assert not np.array_equal(before[8:-8, 8:-8], after[8:-8, 8:-8]), "fingers drawn"
    env.reset(seed=0, options={"object": "disc", "pose": (0.0, 0.0, 0.0)})
    _step_world(env, _around((0, 0), 0.03, [90, 210, 330]))
    assert tuple(env.render()[0, 128]) == (229, 25, 25), "red frame for a penetration"
    env.close()


def test_depth_render_is_metres_and_shows_the_fingers(make_env):
    env = make_env(render_mode="depth_array", sensor_noise="none")
    env.reset(seed=0, options={"object": "disc", "pose": (0.0, 0.0, 0.0)})
    d0 = env.render()
    assert d0.ndim == 2 and d0.dtype == np.float32 and 0.44 < d0.min() < d0.max() < 0.51
    fingers = _around((0, 0), 0.1, [90, 210, 330])
    _step_world(env, fingers)
    d1 = env.render()
    u, v, _ = env.unwrapped.camera.project(np.column_stack([fingers, np.full(3, 0.12)]))
    assert all(d1[int(b), int(a)] < 0.4 for a, b in zip(u, v)), "finger tops, 12 cm tall"
    env.close()


def test_render_without_mode_warns_and_returns_none(make_env):
    env = make_env()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.unwrapped.render() is None
    env.close()


# ---------------------------------------------------------------------------- bad input
def test_nan_and_inf_actions_raise(make_env):
    env = make_env()
    for bad in (np.nan, np.inf, -np.inf):
        env.reset(seed=0)
        a = np.zeros(6, np.float32)
        a[2] = bad
        with pytest.raises(ValueError, match="finite"):
            env.step(a)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="6 values"):
        env.step(np.zeros(5))
    env.close()


def test_out_of_range_actions_are_clipped(make_env):
    env = make_env()
    env.reset(seed=0)
    a = np.array([3.0, -7.0, 0.2, 0.1, -0.3, 1.5])
    _, _, _, _, info = env.step(a)
    assert info["action_clipped"] is True
    assert np.allclose(info["fingers"], env.unwrapped.action_to_world(np.clip(a, -1, 1)))
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.clip(a, -1, 1))
    assert info["action_clipped"] is False
    env.close()


def test_bad_reset_and_constructor_arguments_raise_value_errors(make_env, small_pool):
    env = make_env()
    with pytest.raises(ValueError, match="valid names: .*mouse"):
        env.reset(options={"object": "teapot"})
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"objekt": "mouse"})
    with pytest.raises(ValueError, match="pose"):
        env.reset(options={"object": "mouse", "pose": (0.0, np.nan, 0.0)})
    with pytest.raises(ValueError, match="at most 64"):
        t = np.linspace(0, 2 * np.pi, 80, endpoint=False)
        env.reset(options={"object": 0.05 * np.column_stack([np.cos(t), np.sin(t)])})
    env.close()
    with pytest.raises(RuntimeError, match="reset"):
        make_env().unwrapped.step(np.zeros(6))
    for kw, match in [
        (dict(obs_mode="rgb"), "obs_mode"),
        (dict(reward_mode="x"), "reward_mode"),
        (dict(render_mode="ansi"), "render_mode"),
        (dict(sensor_noise="realsense"), "sensor_noise"),
        (dict(object_set="val"), "object_set"),
        (dict(height_range_m=(0.1, 0.0)), "height_range_m"),
        (dict(finger_radius_m=-0.01), "finger_radius_m"),
    ]:
        with pytest.raises(ValueError, match=match):
            cage_env.ThreeFingerCageEnv(**{**small_pool, **kw})


# ---------------------------------------------------------------------------- options
def test_distractors_change_the_image_not_the_reward(make_env):
    fingers = _around((0, 0), 0.056, [90, 210, 330])
    out = {}
    for k in (0, 2):
        env = make_env(sensor_noise="none", max_distractors=k, distractor_prob=1.0)
        obs, info = env.reset(seed=4, options={"object": "disc", "pose": (0.0, 0.0, 0.0)})
        _, reward, _, _, step_info = _step_world(env, fingers)
        out[k] = (obs, reward, step_info["complete"])
        env.close()
    assert (out[2][0] > 0).sum() > (out[0][0] > 0).sum() + 20, "distractors are seen"
    assert out[2][1] == out[0][1] and out[2][2] and out[0][2]


def test_fixed_camera_tilt_and_precomputed_shapes(make_env, small_pool):
    env = make_env(sensor_noise="none", camera_tilt_rad=(0.05, 0.0))
    _, info = env.reset(seed=0)
    cam = env.unwrapped.camera
    assert np.allclose(cam.rotation, Camera.look_down(tilt_x_rad=0.05).rotation)
    n_families = len(cage_env.objects.FAMILY_NAMES)
    assert env.unwrapped.precompute_shapes() == 16 + len(cage_env.valid_object_names()) - n_families
    with pytest.raises(ValueError, match="camera_tilt_rad"):
        cage_env.ThreeFingerCageEnv(camera_tilt_rad=(1.0, 0.0), **small_pool)
    env.close()
