"""Ray scale-out on a real local Ray runtime (no mocks): label shards as Ray tasks match the
local backend exactly, and RLlib PPO trains on ThreeFingerCage-v0 with 2 env runners.

Needs the ``ray`` extra (``pip install -e ".[env,rl,dev,ray]"``); skipped without it. One
local runtime of 2 CPUs is shared by the tests of this module.
"""

import numpy as np
import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install -e '.[ray]')")
torch = pytest.importorskip("torch")

pytestmark = pytest.mark.slow

TINY = dict(n_objects=4, shard_size=2, n_silhouette=8, n_jitter=4)


@pytest.fixture(scope="module")
def ray_runtime():
    torch.set_num_threads(1)
    if ray.is_initialized():
        ray.shutdown()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        yield ray
    finally:
        ray.shutdown()


def test_label_shards_on_ray_match_the_local_backend(ray_runtime):
    from agents.scorer.labels import LabelSet, label_shard, make_labels

    local = make_labels(workers=1, **TINY)
    remote = make_labels(workers=2, backend="ray", **TINY)
    assert ray.is_initialized(), "a runtime the caller started is left running"
    for k in LabelSet._ARRAYS:
        a, b = getattr(local, k), getattr(remote, k)
        assert a.dtype == b.dtype and a.shape == b.shape, k
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), k
    assert remote.meta["backend"] == "ray" and remote.meta["workers"] == 2
    differ = {k for k in local.meta if local.meta[k] != remote.meta.get(k)}
    assert differ <= {"backend", "workers", "seconds"} and set(local.meta) == set(remote.meta)
    # one shard as a plain Ray task, run in a worker process, is the shard made here
    shard_kw = dict(seed=0, shard_size=2, n_silhouette=8, n_jitter=4)
    far = ray.get(ray.remote(num_cpus=1)(label_shard).remote(1, **shard_kw))
    assert np.array_equal(far.robust, local.robust[2:4])
    assert np.array_equal(far.images, local.images[2:4])


def test_ray_backend_bad_arguments():
    from agents.scorer.labels import make_labels

    with pytest.raises(ValueError, match="backend must be"):
        make_labels(backend="dask", **TINY)
    with pytest.raises(ValueError, match="address is for backend='ray'"):
        make_labels(address="auto", **TINY)


def test_rllib_ppo_two_iterations_with_two_env_runners(ray_runtime):
    from agents.base import Agent
    from agents.rllib_train import RLlibAgent, RLlibConfig, evaluate, train

    cfg = RLlibConfig(
        iterations=2, env_runners=2, train_batch_size=64, minibatch_size=32, num_epochs=1
    )
    res = train(cfg)
    try:
        assert res.algo.env_runner_group.num_healthy_remote_workers() == 2
        assert [h["iteration"] for h in res.history] == [1, 2]
        assert res.history[-1]["env_steps"] >= 2 * cfg.train_batch_size
        assert np.isfinite(res.history[-1]["episode_return_mean"])
        agent = res.agent
        assert isinstance(agent, (Agent, RLlibAgent))
        obs = np.zeros((64, 64, 1), np.uint8)
        a = agent.act(obs, {})
        assert a.shape == (6,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
        np.testing.assert_array_equal(a, agent.act(obs, {}))  # deterministic
        mine, ref = evaluate(agent, episodes=2, seed=0)
        assert mine.episodes == ref.episodes == 2 and 0.0 <= mine.success_rate <= 1.0
    finally:
        res.algo.stop()
