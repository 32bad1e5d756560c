"""Bad input to ThreeFingerCage-v0 (issue 12, section 5): constructor arguments, reset options,
render sizes, and copying or pickling the env."""

from __future__ import annotations

import copy
import gc
import pickle

import gymnasium as gym
import numpy as np
import pytest

import cage_env
from cage_env.rendering import MAX_IMAGE_SIDE, GLRenderer

SMALL = dict(object_pool_size=16)  # a small catalogue keeps construction fast


def make(**kw):
    return cage_env.ThreeFingerCageEnv(**{**SMALL, **kw})


# ---------------------------------------------------------------------------- constructor
@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(width=2.7), r"width must be an int number of pixels from 1 to 4096, got 2\.7"),
        (dict(width="64"), r"width must be an int .* got '64'"),
        (dict(width=True), "width must be an int"),
        (dict(height=0), r"height must be an int number of pixels from 1 to 4096, got 0"),
        (dict(height=-3), "height must be an int"),
        (dict(width=MAX_IMAGE_SIDE + 1), "width must be an int number of pixels from 1 to 4096"),
        (dict(fov_y_rad=np.nan), r"fov_y_rad must be a finite angle in radians in \(0, pi\)"),
        (dict(fov_y_rad=np.inf), "fov_y_rad must be a finite angle"),
        (dict(fov_y_rad=0.0), "fov_y_rad must be a finite angle"),
        (dict(fov_y_rad=np.pi), "fov_y_rad must be a finite angle"),
        (dict(fov_y_rad="0.7"), "fov_y_rad must be a finite angle"),
        (
            dict(camera_height_m=0.0),
            r"camera_height_m must be a finite number of metres in "
            r"\(0\.01, 5\.0\)",
        ),
        (dict(camera_height_m=-0.5), "camera_height_m must be"),
        (dict(camera_height_m=np.nan), "camera_height_m must be"),
        (dict(camera_height_m=10.0), "camera_height_m must be"),
        (
            dict(camera_target_xy=(0.0, np.nan)),
            r"camera_target_xy must be \(x_m, y_m\), two finite",
        ),
        (dict(camera_target_xy=(0.0,)), "camera_target_xy must be"),
        (dict(camera_target_xy="ab"), "camera_target_xy must be"),
        (dict(camera_target_xy=None), "camera_target_xy must be"),
        (dict(object_pool_size=0), "object_pool_size must be None or an int >= 1, got 0"),
        (dict(object_pool_size=2.5), "object_pool_size must be None or an int >= 1"),
        (dict(object_pool_size="16"), "object_pool_size must be None or an int >= 1"),
        (dict(object_seed=-1), "object_seed must be an int >= 0, got -1"),
        (dict(object_seed=1.5), "object_seed must be an int >= 0"),
        (dict(object_seed="0"), "object_seed must be an int >= 0"),
        (dict(max_distractors=1.5), "max_distractors must be an int >= 0, got 1.5"),
        (dict(max_distractors="2"), "max_distractors must be an int >= 0"),
        (dict(max_distractors=-1), "max_distractors must be an int >= 0"),
        (dict(distractor_prob="0.5"), r"distractor_prob must be a number in \[0, 1\]"),
        (dict(distractor_prob=np.nan), "distractor_prob must be a number in"),
        (dict(distractor_prob=1.5), "distractor_prob must be a number in"),
        (dict(position_jitter_m=-0.01), "position_jitter_m must be a finite number of metres >= 0"),
        (dict(position_jitter_m=np.inf), "position_jitter_m must be"),
        (dict(position_jitter_m="0.03"), "position_jitter_m must be"),
        (dict(position_jitter_m=10**400), "position_jitter_m must be"),
        (dict(height_range_m=(0.0, np.nan)), r"height_range_m must be \(lo, hi\)"),
        (dict(height_range_m=0.1), "height_range_m must be"),
        (
            dict(finger_radius_m="0.005"),
            r"finger_radius_m must be a number of metres in \[0, 0\.05\)",
        ),
        (dict(success_bonus=np.nan), "success_bonus must be a finite number"),
    ],
)
def test_bad_numeric_constructor_arguments_raise_clear_value_errors(kw, match):
    with pytest.raises(ValueError, match=match):
        make(**kw)


def test_valid_numeric_types_are_still_accepted():
    env = make(
        width=np.int64(48),
        height=40,
        fov_y_rad=np.float32(0.8),
        camera_height_m=1,
        camera_target_xy=np.array([0.01, -0.02]),
        object_seed=np.int32(3),
        max_distractors=np.int64(1),
        distractor_prob=1,
        position_jitter_m=0,
        render_size=[64, 32],
    )
    obs, _ = env.reset(seed=0)
    assert obs.shape == (40, 48, 1)
    assert env.observation_space.shape == (40, 48, 1)
    env.close()


@pytest.mark.parametrize("options", [[], (), "object", 3, [("object", "disc")]])
def test_reset_options_must_be_a_dict_or_none(options):
    env = make()
    with pytest.raises(ValueError, match=r"options must be a dict .* or None, got"):
        env.reset(seed=0, options=options)
    env.reset(seed=0, options=None)
    env.reset(seed=0, options={})
    env.close()


# ---------------------------------------------------------------------------- render_size
@pytest.mark.parametrize(
    "size",
    [
        (0, 0),
        (256, 0),
        (-1, 256),
        (-256, -256),
        (256.0, 256),
        (2.5, 3),
        ("256", "256"),
        (256,),
        (256, 256, 3),
        256,
        "256",
        (True, 256),
        (MAX_IMAGE_SIDE + 1, 256),
        (20000, 20000),
    ],
)
def test_bad_render_size_raises_at_construction(size):
    with pytest.raises(
        ValueError,
        match=r"render_size must be \(width, height\), two ints from "
        r"1 to 4096 pixels \(the off-screen GL buffer's limit\)",
    ):
        make(render_mode="rgb_array", render_size=size)


def test_offscreen_buffer_limit_covers_supersampled_depth():
    with pytest.raises(
        ValueError,
        match=r"off-screen buffer, .* = 8192 x 8192 pixels, exceeds "
        r"4096 per side; lower depth_supersample \(8\)",
    ):
        make(width=1024, height=1024, depth_supersample=8)
    with pytest.raises(ValueError, match="render_size must be"):
        cage_env.scene.CageScene(render_size=(0, 0))


def test_small_render_size_renders():
    env = make(render_mode="rgb_array", render_size=(40, 24))
    env.reset(seed=0)
    assert env.render().shape == (24, 40, 3)
    env.close()


# ---------------------------------------------------------------------------- copy and pickle
def _episode(env, seed=3):
    obs, info = env.reset(seed=seed)
    action = np.random.default_rng(seed).uniform(-0.5, 0.5, 6).astype(np.float32)
    _, reward, terminated, _, step_info = env.step(action)
    return obs, info["object_name"], reward, terminated, step_info["margin"]


def _same(a, b):
    assert np.array_equal(a[0], b[0])
    assert a[1:] == b[1:]


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copies_are_fresh_envs_with_the_same_arguments(how, capfd):
    env = make(
        max_distractors=1, distractor_prob=1.0, render_mode="rgb_array", render_size=(32, 32)
    )
    env.reset(seed=1)
    env.render()  # the original holds a GL context
    dup = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert type(dup) is type(env) and dup is not env
    assert dup._scene is not env._scene and dup._scene.renderer is not env._scene.renderer
    assert not dup._scene.renderer.has_context
    assert (dup.max_distractors, dup._scene.render_size) == (1, (32, 32))
    with pytest.raises(RuntimeError, match="reset"):
        _ = dup.object  # not yet reset
    _same(_episode(dup), _episode(env))
    assert dup.render().shape == (32, 32, 3)
    dup.close()
    env.close()
    del dup, env
    gc.collect()
    out, err = capfd.readouterr()
    assert err == "" and "Traceback" not in out


def test_copy_through_gym_make_unwrapped(capfd):
    env = cage_env.ThreeFingerCageEnv(**SMALL)
    wrapped = gym.make("ThreeFingerCage-v0", **SMALL)
    wrapped.reset(seed=0)
    dup = copy.deepcopy(wrapped.unwrapped)
    _same(_episode(dup), _episode(env))
    for e in (env, wrapped, dup):
        e.close()
    del env, wrapped, dup
    gc.collect()
    assert capfd.readouterr().err == ""


def test_renderer_refuses_copies_and_partial_renderers_die_quietly(capfd):
    env = make()
    env.reset(seed=0)
    renderer = env._scene.renderer
    for dup in (copy.deepcopy, copy.copy, pickle.dumps):
        with pytest.raises(TypeError, match="GLRenderer .*cannot be copied or pickled"):
            dup(renderer)
    bare = GLRenderer.__new__(GLRenderer)  # __init__ never ran
    bare.__del__()
    del bare
    gc.collect()
    env.close()
    assert capfd.readouterr().err == ""
