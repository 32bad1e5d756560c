"""ThreeFingerCage-v0 in vector envs (Gymnasium async, SB3 SubprocVecEnv) and a PPO smoke run."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest

import cage_env

KW = dict(object_pool_size=16)


@pytest.mark.parametrize("context", [None, "spawn"])
def test_gymnasium_async_vector_env(context):
    """``None`` is the platform default (fork on Linux), after this process has rendered."""
    parent = gym.make("ThreeFingerCage-v0", **KW)
    parent.reset(seed=0)  # the parent now holds a GL context
    # Gymnasium's default next-step autoreset: cage_env warns that every second step is a
    # dummy one (tests/test_env_vector_native.py); the first step here is a real one.
    with pytest.warns(cage_env.DummyStepWarning):
        venv = gym.make_vec(
            "cage_env:ThreeFingerCage-v0",
            num_envs=2,
            vectorization_mode="async",
            vector_kwargs={"context": context},
            **KW,
        )
    try:
        obs, info = venv.reset(seed=3)
        assert obs.shape == (2, 64, 64, 1) and obs.dtype == np.uint8
        assert info["object_polygon"].shape == (2, 64, 2)
        obs2, reward, terminated, truncated, info = venv.step(venv.action_space.sample())
        assert reward.shape == (2,) and terminated.all() and not truncated.any()
        assert info["is_success"].shape == (2,) and info["fingers"].shape == (2, 3, 2)
        single = gym.make("ThreeFingerCage-v0", **KW)
        ref, _ = single.reset(seed=3)
        assert np.array_equal(obs[0], ref), "worker 0 is seeded like a single env"
        single.close()
    finally:
        venv.close()
        parent.close()


def test_sb3_subproc_vec_env():
    vec_env = pytest.importorskip("stable_baselines3.common.vec_env")
    make = functools.partial(gym.make, "cage_env:ThreeFingerCage-v0", **KW)
    venv = vec_env.SubprocVecEnv([make, make])
    try:
        venv.seed(0)
        obs = venv.reset()
        assert obs.shape == (2, 64, 64, 1)
        obs, reward, done, infos = venv.step(np.zeros((2, 6), np.float32))
        assert done.all() and len(infos) == 2 and "is_success" in infos[0]
        assert "terminal_observation" in infos[0]
    finally:
        venv.close()


def test_ppo_smoke_run_256_steps():
    torch = pytest.importorskip("torch")
    sb3 = pytest.importorskip("stable_baselines3")
    torch.set_num_threads(1)
    env = gym.make("ThreeFingerCage-v0", **KW)
    model = sb3.PPO(
        "CnnPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, verbose=0, device="cpu"
    )
    from agents.train import set_quiet_logger

    set_quiet_logger(model)  # no empty SB3 folder in /tmp
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (6,) and np.all(np.abs(action) <= 1)
    env.close()
