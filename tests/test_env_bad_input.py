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


# ---------------------------------------------------------------------------- ConvexObject
SQUARE = np.array([[-0.04, -0.04], [0.04, -0.04], [0.04, 0.04], [-0.04, 0.04]])
NOTCHED = np.array([[-0.04, -0.04], [0.04, -0.04], [0.04, 0.04], [0.0, -0.02], [-0.04, 0.04]])


def _pentagram():
    t = np.linspace(0.0, 4 * np.pi, 5, endpoint=False)  # every second vertex of a pentagon
    return 0.05 * np.column_stack([np.cos(t), np.sin(t)])


@pytest.mark.parametrize(
    "polygon, match",
    [
        (NOTCHED, r"strictly convex .*vertex 3 turns right .*notch.*ConvexObject\.from_polygon"),
        (
            np.insert(SQUARE, 1, [0.0, -0.04], axis=0),  # a vertex in the middle of an edge
            r"strictly convex .*vertex 1 is collinear with its neighbours",
        ),
        (np.insert(SQUARE, 1, SQUARE[1], axis=0), r"vertices 1 and 2 coincide"),
        (_pentagram(), r"winds 2 times .*self-intersecting"),
        (SQUARE[::-1], r"counter-clockwise with positive area, got signed area -0\.0064"),
        (SQUARE[:, :1], r"polygon must be a finite \(N >= 3, 2\) array"),
        ("abc", r"polygon must be a finite \(N >= 3, 2\) array of numbers"),
    ],
)
def test_convex_object_refuses_outlines_that_are_not_strictly_convex(polygon, match):
    with pytest.raises(ValueError, match=match):
        cage_env.ConvexObject("bad", "custom", polygon, 0.03)


@pytest.mark.parametrize("height", [np.inf, -np.inf, np.nan, 0.0, -0.01, True, "0.03", None])
def test_convex_object_refuses_non_finite_or_non_positive_heights(height):
    with pytest.raises(ValueError, match=r"height_m must be a finite number of metres > 0"):
        cage_env.ConvexObject("bad", "custom", SQUARE, height)


@pytest.mark.parametrize("params", [(("aspect", np.inf),), (("n", np.nan),), ("ab",), 3])
def test_convex_object_refuses_non_finite_params(params):
    with pytest.raises(ValueError, match=r"params must be a tuple of \(name, value\) pairs"):
        cage_env.ConvexObject("bad", "custom", SQUARE, 0.03, params)


def test_from_polygon_takes_the_hull_of_non_convex_and_collinear_points():
    obj = cage_env.ConvexObject.from_polygon(NOTCHED)
    assert len(obj.polygon) == 4  # the notch vertex is inside the hull
    edge_midpoint = np.insert(SQUARE, 1, [0.0, -0.04], axis=0)
    assert len(cage_env.ConvexObject.from_polygon(edge_midpoint).polygon) == 4
    nearly = np.insert(SQUARE, 1, [0.0, -0.04 - 1e-14], axis=0)  # a hull vertex turning 1e-12 rad
    assert len(cage_env.ConvexObject.from_polygon(nearly).polygon) == 4
    ok = cage_env.ConvexObject("square", "custom", SQUARE, np.float32(0.03), (("side_m", 0.08),))
    assert ok.height_m == pytest.approx(0.03) and ok.params == (("side_m", 0.08),)


def test_env_refuses_a_notched_object_in_reset_options():
    env = make(sensor_noise="none")
    with pytest.raises(ValueError, match="strictly convex"):
        env.reset(seed=0, options={"object": cage_env.ConvexObject("n", "custom", NOTCHED, 0.03)})
    # as an (N, 2) point array the env takes the hull, as documented
    _, info = env.reset(seed=0, options={"object": NOTCHED, "pose": (0, 0, 0)})
    assert info["object_vertex_mask"].sum() == 4
    env.close()


def _strictly_convex(obj):
    from cage_env.objects import MIN_TURN_RAD
    from cage_env.shapes import turn_angles

    turns = turn_angles(obj.polygon)
    return bool(np.all(turns > MIN_TURN_RAD) and np.isclose(turns.sum(), 2 * np.pi))


def test_every_shipped_catalogue_object_still_builds():
    from cage_env.objects import FAMILY_NAMES, OBJECT_SETS, ObjectSampler, draw_family

    # The named objects (paper objects and reference shapes).
    for name in cage_env.valid_object_names():
        if name not in FAMILY_NAMES:
            assert _strictly_convex(cage_env.named_object(name)), name
    # The default catalogues whose robustness values ship in robustness_table.json: all 1000
    # entries (table lookups, about a second).
    for object_set in ("train", "test", "hard"):
        sampler = ObjectSampler(object_set, pool_size=1000, pool_seed=0)
        for i in range(1000):
            assert _strictly_convex(sampler.pool_entry(i)), (object_set, i)
    # The other sets' catalogues compute their robustness values on first use (minutes for
    # 1000 entries): their first entries here, and fresh draws of every family in every set
    # (every draw, accepted or not, is a ConvexObject).
    for object_set, families in OBJECT_SETS.items():
        if object_set == "paper":
            continue
        sampler = ObjectSampler(object_set, pool_size=1000, pool_seed=0)
        for i in range(5):
            assert _strictly_convex(sampler.pool_entry(i)), (object_set, i)
        for family in families:
            rng = np.random.default_rng([7, len(object_set), len(family)])
            for _ in range(100):
                assert _strictly_convex(draw_family(family, object_set, rng)), family


@pytest.mark.parametrize("object_set", sorted(cage_env.OBJECT_SETS))
def test_every_object_set_makes_an_env_that_resets(object_set):
    env = gym.make("ThreeFingerCage-v0", object_set=object_set, object_pool_size=4)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        assert (obs > 20).sum() > 10, "the object is in view"
        env.step(env.action_space.sample())
    env.close()


# ---------------------------------------------------------------------------- vector seeds
def test_vector_reset_checks_every_seed_before_any_env_is_reset():
    zeros = np.zeros((2, 6))
    ref = gym.make_vec("ThreeFingerCage-v0", num_envs=2, **SMALL)
    ref.reset(seed=0)
    ref.step(zeros)
    second = ref.step(zeros)[1]  # the second episodes of both envs
    venv = gym.make_vec("ThreeFingerCage-v0", num_envs=2, **SMALL)
    venv.reset(seed=0)
    venv.step(zeros)
    for seed, match in [
        ([0, -1], r"seed\[1\] \(the seed of env 1\) must be an int >= 0 or None, got -1"),
        ([0, True], r"seed\[1\] .* got True"),
        ([1.0, 0], r"seed\[0\] .* got 1\.0"),
        (["0", 0], r"seed\[0\] .* got '0'"),
        (-1, r"seed must be an int >= 0 \(env i gets seed \+ i\), got -1"),
        ([0], r"seed must be None, an int >= 0 or a list of 2"),
        (True, r"seed must be None, an int >= 0"),
    ]:
        with pytest.raises(ValueError, match=match):
            venv.reset(seed=seed)
    assert np.array_equal(venv.step(zeros)[1], second), "no env was reset by a failed reset"
    obs, _ = venv.reset(seed=[np.int64(3), None])  # numpy ints are seeds too
    single = cage_env.ThreeFingerCageEnv(**SMALL)
    assert np.array_equal(obs[0], single.reset(seed=3)[0])
    for e in (ref, venv, single):
        e.close()


# ---------------------------------------------------------------------------- actions
@pytest.fixture(scope="module")
def step_env():
    env = make(sensor_noise="none")
    yield env
    env.close()


@pytest.mark.parametrize(
    "action, match",
    [
        (np.zeros((2, 3)), r"laid out \(6,\) or \(3, 2\) \(one row per finger\).*got shape"),
        (np.zeros(5), r"6 values .* got shape \(5,\)"),
        (None, r"6 values .* got shape \(\)"),
        (np.zeros(6, bool), r"action must be real numbers .* got dtype bool"),
        (np.array(["0.1"] * 6), r"action must be real numbers .* got dtype <U3"),
        (np.zeros(6, complex), r"action must be real numbers .* got dtype complex128"),
        (np.zeros(6, object), r"action must be real numbers .* got dtype object"),
        ([[0.0, 0.0], [0.0, 1.0], [1.0]], r"action must be an array of 6 real numbers"),
    ],
)
def test_step_refuses_mis_shaped_and_non_real_actions(step_env, action, match):
    step_env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        step_env.step(action)


def test_step_accepts_the_documented_action_layouts(step_env):
    a = np.array([0.2, 0.1, -0.2, 0.1, 0.0, -0.2], np.float32)
    rewards, fingers = [], []
    layouts = (a.reshape(3, 2), a.reshape(1, 6), a.reshape(6, 1), a.reshape(1, 3, 2))
    for layout in (a, *layouts, a.tolist(), a.astype(np.float64)):
        step_env.reset(seed=0)
        _, reward, _, _, info = step_env.step(layout)
        rewards.append(reward)
        fingers.append(info["fingers"])
    assert all(r == rewards[0] for r in rewards)
    assert all(np.array_equal(f, fingers[0]) for f in fingers)
    step_env.reset(seed=0)
    step_env.step(np.zeros(6, np.int64))  # integer actions are real numbers
    # NaN / inf still raise, out-of-range values are still clipped (as documented)
    step_env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        step_env.step(np.full((3, 2), np.nan))
    _, _, _, _, info = step_env.step(np.full((3, 2), 3.0))
    assert info["action_clipped"] is True


# ---------------------------------------------------------------------------- configuration
@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(success_bonus=True), r"success_bonus must be a finite number \(not a bool\)"),
        (dict(success_bonus=np.bool_(False)), "success_bonus must be a finite number"),
        (
            dict(camera_tilt_rad="ab"),
            r"camera_tilt_rad must be two finite angles in radians, each below 30 degrees",
        ),
        (dict(camera_tilt_rad=(0.1, np.nan)), "camera_tilt_rad must be two finite angles"),
        (dict(camera_tilt_rad=(0.1,)), "camera_tilt_rad must be two finite angles"),
        (
            dict(height_range_m=(-1.0, -0.5)),
            r"height_range_m must contain the table \(0\) and the tallest object of the "
            r"'train' set \(0\.08 m\): lo <= 0 and hi >= 0\.08",
        ),
        (dict(height_range_m=(0.2, 0.3)), "height_range_m must contain the table"),
        (dict(height_range_m=(0.01, 0.2)), "height_range_m must contain the table"),
        (dict(height_range_m=(0.0, 0.07)), r"hi >= 0\.08"),
        (dict(object_set="paper", height_range_m=(0.0, 0.05)), r"'paper' set \(0\.06 m\)"),
        (dict(camera_tilt_rad=(0.45, 0.0)), r"the camera does not see camera_target_xy"),
        (
            dict(camera_height_m=0.05),
            r"camera_height_m must put the camera's near clipping plane \(0\.01 m\) above the "
            r"tallest object of the 'train' set",
        ),
    ],
)
def test_configurations_whose_images_cannot_show_the_object_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        make(**kw)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(position_jitter_m=10.0), r"it sees 0\.2071 m around camera_target_xy"),
        (dict(position_jitter_m=0.21), "more than the nominal camera's view"),
        (dict(camera_height_m=1.0, position_jitter_m=0.42), r"sees 0\.4142 m"),
        (dict(camera_tilt_rad=(0.34, 0.0)), "centred outside the image"),  # 19.5 degrees
        (dict(width=8, height=64), r"sees 0\.02589 m"),  # a narrow view
    ],
)
def test_a_jitter_past_the_view_is_allowed_with_a_warning(kw, match):
    """These were accepted before, and are documented as valid: some episodes' objects
    are centred outside the image, so the env says so."""
    with pytest.warns(UserWarning, match=match):
        make(**kw).close()


def test_configurations_at_the_limits_are_accepted():
    import warnings

    from cage_env.env import _view_margin

    make(object_set="paper", height_range_m=(0.0, 0.06)).close()  # lo = 0, hi = the tallest
    reach = _view_margin(make().unwrapped._nominal_camera, (0.0, 0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # exactly the view's reach: no warning
        make(position_jitter_m=reach).close()
    env = make(position_jitter_m=0.2, sensor_noise="none")
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        x, y = info["object_pose"][:2]
        assert np.hypot(x, y) <= 0.2
        u, v, _ = env.unwrapped.camera.project(np.array([x, y, 0.0]))
        assert 0 <= u <= 64 and 0 <= v <= 64, "the centre is in the image"
    env.close()


def test_reset_refuses_a_pose_outside_the_view_before_touching_the_episode():
    env = make(sensor_noise="none")
    env.reset(seed=0)
    with pytest.raises(
        ValueError,
        match=r"options\['pose'\] puts the object's centre \(5, 0\) m outside the camera's view "
        r"of the table \(4\.79 m past its edge\)",
    ):
        env.reset(seed=1, options={"pose": (5.0, 0.0, 0.0)})
    with pytest.raises(ValueError, match="outside the camera's view"):
        env.reset(options={"pose": (0.0, -0.21, 0.0)})
    with pytest.raises(ValueError, match=r"options\['pose'\] must be finite"):
        env.reset(options={"pose": "abc"})
    env.reset(options={"pose": (0.2, -0.2, 0.0)})  # inside the corner of the view
    # a refused reset did not reseed the env: the stream goes on from seed 0
    fresh = make(sensor_noise="none")
    fresh.reset(seed=0)
    fresh.reset(options={"pose": (0.2, -0.2, 0.0)})
    assert np.array_equal(env.reset()[0], fresh.reset()[0])
    for e in (env, fresh):
        e.close()


def test_reset_refuses_an_object_wider_than_the_view_and_vertices_that_are_not_numbers():
    """An outline in millimetres (72 m across) and a 0.94 m triangle reset and scored a
    normal reward; a dict of vertices was float()'s TypeError, complex ones lost their
    imaginary part with a warning. The bound is the view's diameter (an object wider is
    never whole in the image), for objects given to reset: drawn ones are the set's."""
    env = make()
    span = 2 * 0.5 * np.tan(np.deg2rad(22.5)) * np.sqrt(2)  # the default view's diagonal
    for vertices, match in (
        ([[0, 0], [60, 0], [0, 40]], r"the object is 72\.1 m across: .* \(0\.586 m across\)"),
        ([[0, 0], [0.8, 0], [0, 0.5]], r"the object is 0\.943 m across"),
        ({"a": 1}, r"array of numbers \(metres\), got dict"),
        ([[0, 0], [0.1j, 0], [0, 0.1]], "got list of dtype complex128"),
    ):
        with pytest.raises(ValueError, match=match):
            env.reset(seed=0, options={"object": vertices})
    stick = np.array([[0, 0], [1, 0], [1, 0.05], [0, 0.05]])  # a thin stick along the diagonal
    env.reset(seed=0, options={"object": stick * [0.99 * span, 0.02]})
    with pytest.raises(ValueError, match="never whole in the camera's view"):
        env.reset(seed=0, options={"object": stick * [1.01 * span, 0.02]})
    env.close()


def test_a_low_camera_still_draws_the_sets_largest_objects():
    """The size bound is for objects given to reset: a camera at 0.2 m (a 0.17 m view) drew
    objects of the train set up to 0.21 m across, and reset refused 12 of 30 of them."""
    env = make(camera_height_m=0.2)
    for seed in range(30):
        env.reset(seed=seed)
    env.close()


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(name=None), "name must be a non-empty str, got None"),
        (dict(family=""), "family must be a non-empty str"),
        (dict(cageable="no"), "cageable must be True or False, got 'no'"),
    ],
)
def test_an_object_refuses_labels_that_are_not_text_and_a_truthy_cageable(kw, match):
    """``cageable="no"`` was truthy: a parallelogram marked uncageable would be scored."""
    args = dict(name="sq", family="custom", polygon=SQUARE, height_m=0.03) | kw
    with pytest.raises(ValueError, match=match):
        cage_env.ConvexObject(**args)


def test_reset_refuses_an_object_as_tall_as_the_camera():
    env = make()
    tall = cage_env.ConvexObject("tall", "custom", SQUARE, 0.6)
    with pytest.raises(ValueError, match=r"the object is 0\.6 m tall: its top must be below"):
        env.reset(seed=0, options={"object": tall})
    env.close()


# ---------------------------------------------------------------- sensor and shaking settings
@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(sigma_base_m="0.001"), r"SensorConfig.sigma_base_m must be finite and >= 0"),
        (dict(focal_px=True), r"SensorConfig.focal_px must be finite and > 0, got True"),
        (dict(baseline_m=float("inf")), r"SensorConfig.baseline_m must be finite and > 0"),
        (dict(edge_dropout_prob="x"), r"SensorConfig.edge_dropout_prob must be in \[0, 1\]"),
        (dict(random_dropout_prob=float("nan")), r"random_dropout_prob must be in \[0, 1\]"),
        (dict(sigma_ref_m=float("nan")), r"SensorConfig.sigma_ref_m must be finite and > 0"),
        (dict(sigma_ref_m=-5.0), r"SensorConfig.sigma_ref_m must be finite and > 0"),
        (dict(depth_noise="no"), r"SensorConfig.depth_noise must be True or False, got 'no'"),
        (dict(quantise=None), r"SensorConfig.quantise must be True or False, got None"),
    ],
)
def test_sensor_config_refuses_non_numbers_with_a_value_error(kw, match):
    """A string or a bool was a TypeError from numpy, or 1 pixel of focal length; a NaN
    ``sigma_ref_m`` made every depth reading NaN (an empty table in the uint8 view), and
    ``depth_noise="no"`` turned the noise on."""
    from cage_env.sensor import SensorConfig

    with pytest.raises(ValueError, match=match):
        SensorConfig(**kw)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(friction="a"), "friction must be a finite number >= 0"),
        (dict(friction=True), "friction must be a finite number >= 0, got True"),
        (dict(timestep_s=np.nan), "timestep_s must be a finite number > 0"),
        (dict(explore="0.5"), r"explore must be a probability in \[0, 1\]"),
        (dict(n_random=2.5), "n_random and n_adversarial must be integers >= 0"),
        (dict(n_random=0, n_adversarial=0), "with at least one episode"),
    ],
)
def test_shake_config_refuses_non_numbers_with_a_value_error(kw, match):
    from cage_env.shaking import ShakeConfig

    with pytest.raises(ValueError, match=match):
        ShakeConfig(**kw)


def test_shaking_refuses_a_bool_or_text_finger_radius():
    from cage_env.shaking import ShakeConfig, build_mjcf

    tri = [[-0.05, -0.03], [0.05, -0.03], [0.0, 0.06]]
    for r in (True, "0.002", float("nan"), 0.0):
        with pytest.raises(ValueError, match="finger_radius_m must be > 0 metres"):
            build_mjcf(tri, r, ShakeConfig())
    assert "<mujoco" in build_mjcf(tri, np.float64(0.002), ShakeConfig())
