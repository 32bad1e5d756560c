"""The native vector env (``gym.make_vec("ThreeFingerCage-v0", num_envs=K)``), the other
vectorisation modes with same-step and next-step autoreset, and the SB3 adapter."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from cage_env import DummyStepWarning, ThreeFingerCageVectorEnv, as_sb3_vec_env

KW = dict(object_pool_size=16)
K = 3
SAME = {"autoreset_mode": AutoresetMode.SAME_STEP}


def _actions(rng, k=K):
    a = rng.uniform(-1.0, 1.0, size=(k, 6)).astype(np.float32)
    a[0, 0] = 1.7  # clipped, as the single env does
    return a


def _same(a, b, where="") -> None:
    """Exact equality of (nested) infos, observations and their dtypes."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (where, sorted(a), sorted(b))
        for key in a:
            _same(a[key], b[key], f"{where}/{key}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, (
            where,
            a.dtype,
            getattr(b, "dtype", None),
            a.shape,
            getattr(b, "shape", None),
        )
        if a.dtype == object:
            for x, y in zip(a.ravel(), b.ravel(), strict=True):
                _same(x, y, where)
        else:
            assert np.array_equal(a, b), where
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), where
        for x, y in zip(a, b, strict=True):
            _same(x, y, where)
    else:
        assert type(a) is type(b) and a == b, (where, a, b)


def _same_row(batched: dict, i: int, single: dict, where="") -> None:
    """Env ``i``'s entries of a batched info equal a single env's info, key for key."""
    assert {k for k in batched if not k.startswith("_")} == set(single), where
    for key, value in single.items():
        assert batched[f"_{key}"][i], (where, key)
        if isinstance(value, dict):
            _same_row(batched[key], i, value, f"{where}/{key}")
            continue
        x = batched[key][i]
        if isinstance(x, np.generic):
            assert x.dtype == np.asarray(value).dtype and x == value, (where, key, x, value)
        else:
            _same(x, value, f"{where}/{key}")


def test_make_vec_default_is_the_native_same_step_env():
    venv = gym.make_vec("ThreeFingerCage-v0", num_envs=2, **KW)
    try:
        assert isinstance(venv.unwrapped, ThreeFingerCageVectorEnv)
        assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        assert venv.observation_space.shape == (2, 64, 64, 1)
        assert venv.action_space.shape == (2, 6)
        assert venv.spec.id == "ThreeFingerCage-v0" and venv.spec.kwargs["num_envs"] == 2
    finally:
        venv.close()


@pytest.mark.parametrize("mode", ["native", "sync", "async"])
def test_four_steps_each_score_every_action(mode):
    """Same-step semantics: every step returns real rewards and verdicts (native, and sync or
    async with ``autoreset_mode=SAME_STEP``)."""
    if mode == "native":
        venv = gym.make_vec("ThreeFingerCage-v0", num_envs=K, **KW)
    else:
        venv = gym.make_vec(
            "ThreeFingerCage-v0", num_envs=K, vectorization_mode=mode, vector_kwargs=SAME, **KW
        )
    rng = np.random.default_rng(0)
    try:
        obs, info = venv.reset(seed=11)
        names = [info["object_name"].tolist()]
        for _ in range(4):
            obs, reward, terminated, truncated, info = venv.step(_actions(rng))
            assert obs.shape == (K, 64, 64, 1) and reward.shape == (K,)
            assert terminated.all() and not truncated.any()
            assert np.all(reward != 0.0), "a real reward, not a dummy step's 0"
            final = info["final_info"]
            assert info["_final_info"].all() and final["_is_success"].all()
            assert final["is_success"].dtype == np.bool_ and final["fingers"].shape == (K, 3, 2)
            np.testing.assert_allclose(
                final["reward_success"]
                + final["reward_margin"]
                + final["reward_near_miss"]
                + final["reward_penetration"],
                reward,
                atol=1e-12,
            )
            assert info["final_obs"].shape == (K,) and info["final_obs"][0].shape == (64, 64, 1)
            names.append(info["object_name"].tolist())  # the next episodes' reset info
        assert len({tuple(n) for n in names}) > 1, "new episodes after every step"
    finally:
        venv.close()


def test_sync_default_next_step_warns_at_first_dummy_step():
    venv = gym.make_vec("ThreeFingerCage-v0", num_envs=K, vectorization_mode="sync", **KW)
    rng = np.random.default_rng(1)
    try:
        venv.reset(seed=0)
        _, reward, terminated, _, info = venv.step(_actions(rng))  # a real step
        assert terminated.all() and np.all(reward != 0) and "is_success" in info
        with pytest.warns(DummyStepWarning, match="dummy reset step"):
            _, reward, terminated, _, info = venv.step(_actions(rng))
        # What the warning is about: the action was ignored.
        assert np.all(reward == 0) and not terminated.any() and "is_success" not in info
        _, reward, _, _, info = venv.step(_actions(rng))
        assert np.all(reward != 0) and "is_success" in info
        with warnings.catch_warnings(record=True) as record:  # warned once only
            warnings.simplefilter("always")
            venv.step(_actions(rng))
        assert not [w for w in record if issubclass(w.category, DummyStepWarning)]
    finally:
        venv.close()


def test_async_default_next_step_warns(capfd):
    """The parent warns when the vector env is built; worker 0 at its first dummy step."""
    with pytest.warns(DummyStepWarning):
        venv = gym.make_vec("ThreeFingerCage-v0", num_envs=2, vectorization_mode="async", **KW)
    rng = np.random.default_rng(2)
    try:
        venv.reset(seed=0)
        _, reward, _, _, _ = venv.step(_actions(rng, 2))
        assert np.all(reward != 0)
        _, reward, _, _, info = venv.step(_actions(rng, 2))
        assert np.all(reward == 0) and "is_success" not in info
        venv.step(_actions(rng, 2))
    finally:
        venv.close()
    err = capfd.readouterr().err
    assert err.count("DummyStepWarning") == 1, err


def test_single_env_and_same_step_vector_envs_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DummyStepWarning)
        env = gym.make("ThreeFingerCage-v0", **KW)
        for s in range(2):
            env.reset(seed=s)
            env.step(env.action_space.sample())
        env.close()
        assert type(gym.make("ThreeFingerCage-v0", **KW).unwrapped).__name__ == "ThreeFingerCageEnv"
        venv = gym.make_vec(
            "ThreeFingerCage-v0", num_envs=2, vectorization_mode="sync", vector_kwargs=SAME, **KW
        )
        venv.reset(seed=0)
        for _ in range(2):
            venv.step(venv.action_space.sample())
        venv.close()


@pytest.mark.parametrize(
    "kwargs",
    [
        KW,
        dict(
            object_pool_size=8,
            obs_mode="depth_m",
            reward_mode="robust",
            robust_samples=16,
            max_distractors=2,
            distractor_prob=0.9,
        ),
    ],
    ids=["default", "robust-depth-distractors"],
)
def test_native_matches_single_envs_exactly(kwargs):
    """Sub-env i == a single env reset with seed + i, then reset without a seed after every
    step; and the whole output == SyncVectorEnv(SAME_STEP) over K single envs."""
    native = gym.make_vec("ThreeFingerCage-v0", num_envs=K, **kwargs)
    sync = gym.make_vec(
        "ThreeFingerCage-v0", num_envs=K, vectorization_mode="sync", vector_kwargs=SAME, **kwargs
    )
    singles = [gym.make("ThreeFingerCage-v0", **kwargs) for _ in range(K)]
    rng = np.random.default_rng(3)
    try:
        obs, info = native.reset(seed=21)
        obs_s, info_s = sync.reset(seed=21)
        _same(obs, obs_s)
        _same(info, info_s)
        for i, env in enumerate(singles):
            o, inf = env.reset(seed=21 + i)
            _same(obs[i], o)
            _same_row(info, i, inf)
        for _ in range(3):
            a = _actions(rng)
            out, out_s = native.step(a), sync.step(a)
            for x, y in zip(out, out_s, strict=True):
                _same(x, y)
            obs, reward, _, _, info = out
            for i, env in enumerate(singles):
                o, r, term, trunc, step_info = env.step(a[i])
                assert r == reward[i] and term and not trunc
                _same(info["final_obs"][i], o)
                _same_row(info["final_info"], i, step_info)
                o, reset_info = env.reset()
                _same(obs[i], o)
                _same_row({k: v for k, v in info.items() if "final_" not in k}, i, reset_info)
    finally:
        native.close()
        sync.close()
        for env in singles:
            env.close()


def test_seed_lists_reset_mask_and_options():
    venv = ThreeFingerCageVectorEnv(K, **KW)
    single = gym.make("ThreeFingerCage-v0", **KW)
    try:
        obs, _ = venv.reset(seed=[4, None, 9])
        _same(obs[2], single.reset(seed=9)[0])
        _same(obs[0], single.reset(seed=4)[0])
        before = obs.copy()
        obs, info = venv.reset(
            seed=[None, 30, None], options={"reset_mask": np.array([False, True, False])}
        )
        assert info["_object_name"].tolist() == [False, True, False]
        _same(obs[0], before[0])
        _same(obs[1], single.reset(seed=30)[0])
        obs, info = venv.reset(seed=0, options={"object": "paper_box", "pose": (0, 0, 0.2)})
        assert info["object_name"].tolist() == ["paper_box"] * K
    finally:
        venv.close()
        single.close()


def test_bad_input_raises_value_error():
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="num_envs"):
            ThreeFingerCageVectorEnv(bad, **KW)
    with pytest.raises(ValueError, match="width"):
        ThreeFingerCageVectorEnv(2, width=0, **KW)
    venv = ThreeFingerCageVectorEnv(2, **KW)
    try:
        with pytest.raises(RuntimeError, match="reset"):
            venv.step(np.zeros((2, 6)))
        venv.reset(seed=0)
        for shape in [(2, 5), (3, 6), (6,), (2, 3, 2), (12,)]:
            with pytest.raises(ValueError, match=r"shape \(2, 6\)"):
                venv.step(np.zeros(shape))
        a = np.zeros((2, 6))
        a[1, 3] = np.nan
        with pytest.raises(ValueError, match=r"finite.*\[1\]"):
            venv.step(a)
        a[1, 3] = np.inf
        with pytest.raises(ValueError, match="finite"):
            venv.step(a)
        with pytest.raises(ValueError, match="seed"):
            venv.reset(seed=[1, 2, 3])
        with pytest.raises(ValueError, match="reset_mask"):
            venv.reset(options={"reset_mask": np.array([False, False])})
        # Nothing was stepped by the rejected calls: the next step is the episode's one step.
        _, reward, terminated, _, _ = venv.step(np.zeros((2, 6)))
        assert terminated.all() and np.all(reward != 0)
    finally:
        venv.close()


def test_render_frames_match_single_envs():
    venv = ThreeFingerCageVectorEnv(2, render_mode="rgb_array", render_size=(64, 64), **KW)
    singles = [
        gym.make("ThreeFingerCage-v0", render_mode="rgb_array", render_size=(64, 64), **KW)
        for _ in range(2)
    ]
    try:
        venv.reset(seed=5)
        frames = venv.render()
        assert len(frames) == 2
        for i, env in enumerate(singles):
            env.reset(seed=5 + i)
            _same(frames[i], env.render())
    finally:
        venv.close()
        for env in singles:
            env.close()


def test_sb3_adapter_steps_and_seeds():
    pytest.importorskip("stable_baselines3")
    sb3_env = as_sb3_vec_env(gym.make_vec("ThreeFingerCage-v0", num_envs=K, **KW))
    single = gym.make("ThreeFingerCage-v0", **KW)
    try:
        sb3_env.seed(7)
        obs = sb3_env.reset()
        assert obs.shape == (K, 64, 64, 1)
        _same(obs[1], single.reset(seed=8)[0])
        assert sb3_env.reset_infos[1]["object_name"] == single.unwrapped.object.name
        rng = np.random.default_rng(4)
        for _ in range(2):
            a = _actions(rng)
            obs2, rewards, dones, infos = sb3_env.step(a)
            assert rewards.shape == (K,) and rewards.dtype == np.float32 and dones.all()
            assert len(infos) == K and all("is_success" in i for i in infos)
            assert infos[0]["terminal_observation"].shape == (64, 64, 1)
            assert not infos[0]["TimeLimit.truncated"]
        assert sb3_env.get_attr("object_set") == ["train"] * K
        assert sb3_env.env_is_wrapped(gym.Wrapper) == [False] * K
    finally:
        sb3_env.close()
        single.close()
    with pytest.raises(ValueError, match="ThreeFingerCageVectorEnv"):
        as_sb3_vec_env(single)


def test_sb3_ppo_learns_on_the_native_vector_env():
    torch = pytest.importorskip("torch")
    sb3 = pytest.importorskip("stable_baselines3")
    torch.set_num_threads(1)
    sb3_env = as_sb3_vec_env(ThreeFingerCageVectorEnv(4, **KW))
    try:
        model = sb3.PPO(
            "CnnPolicy",
            sb3_env,
            n_steps=16,
            batch_size=32,
            n_epochs=1,
            seed=0,
            verbose=0,
            device="cpu",
        )
        from agents.train import set_quiet_logger

        set_quiet_logger(model)  # no empty SB3 folder in /tmp
        model.learn(total_timesteps=128)
        assert model.num_timesteps >= 128
        assert len(model.ep_success_buffer) > 0, "SB3 saw the verdicts (is_success)"
    finally:
        sb3_env.close()


@pytest.mark.skipif(
    tuple(int(x) for x in gym.__version__.split(".")[:2]) < (1, 4),
    reason="gymnasium < 1.4's vector RecordEpisodeStatistics ignores "
    "AutoresetMode.SAME_STEP (ray[rllib] pins 1.2.2)",
)
def test_gymnasium_vector_wrappers_read_same_step_episodes():
    venv = gym.wrappers.vector.RecordEpisodeStatistics(
        gym.make_vec("ThreeFingerCage-v0", num_envs=2, **KW)
    )
    try:
        venv.reset(seed=0)
        for _ in range(2):
            _, reward, _, _, info = venv.step(np.zeros((2, 6), np.float32))
            np.testing.assert_array_equal(info["episode"]["r"], reward)
            assert info["episode"]["l"].tolist() == [1, 1]
    finally:
        venv.close()


def test_pickle_rebuilds_from_the_arguments():
    import pickle

    venv = ThreeFingerCageVectorEnv(2, **KW)
    try:
        venv.reset(seed=1)
        copy = pickle.loads(pickle.dumps(venv))
        try:
            assert copy.num_envs == 2 and copy.envs[0].object_set == "train"
            _same(copy.reset(seed=1)[0], venv.reset(seed=1)[0])
        finally:
            copy.close()
    finally:
        venv.close()
