"""PPO on ``ThreeFingerCage-v0`` with RLlib (Ray's new API stack), scored like every agent.

``python -m agents.rllib_train --iterations 20 --env-runners 2 --eval-episodes 50``
(``--address auto`` or ``HOST:6379``: an existing Ray cluster, ``ray start --head``; default: a
local runtime of ``--env-runners`` CPUs started in this process).

- The env is registered with Ray as :data:`RLLIB_ENV` (:func:`env_creator`); RLlib calls the
  creator inside each EnvRunner actor, so every worker builds its own env and MuJoCo renderer
  (the GL context is made in the worker, never pickled).
- Observations: the env's ``(64, 64, 1)`` uint8 height image, seen by the RLModule as float32
  in [0, 1] (:class:`FloatObservation`); actions: ``Box(-1, 1, (6,))``, a diagonal Gaussian
  from RLlib's default CNN encoder (:data:`CONV_FILTERS`) with a shared value head.
- The learner runs in this process (``num_learners=0``); ``--env-runners`` EnvRunner actors
  sample one-step episodes (1 CPU each).
- The trained RLModule is wrapped in an :class:`agents.base.Agent` (:class:`RLlibAgent`:
  deterministic action, the Gaussian's mean, clipped to [-1, 1]) and scored by
  :func:`agents.evaluation.run_episodes` / :func:`~agents.evaluation.summarise` against the
  privileged robust oracle on the same seeded episodes, as ``experiments/compare.py`` scores
  the SB3 and analytic agents.

>>> RLlibConfig(iterations=0)
Traceback (most recent call last):
...
ValueError: iterations must be >= 1, got 0
>>> import numpy as np
>>> FloatObservation.scale(np.full((64, 64, 1), 255, np.uint8)).max()
np.float32(1.0)
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field

import numpy as np

from analytic.checks import positive_int, seed_int

from .base import Agent

__all__ = [
    "CONV_FILTERS",
    "RLLIB_ENV",
    "FloatObservation",
    "RLlibAgent",
    "RLlibConfig",
    "RLlibResult",
    "build_config",
    "env_creator",
    "evaluate",
    "main",
    "train",
]

#: The name the env is registered under with Ray (``ray.tune.registry.register_env``).
RLLIB_ENV = "ThreeFingerCage-v0-rllib"
#: RLlib conv stack ``[out_channels, kernel, stride]`` ("same" padding): 64 -> 16 -> 8 -> 4.
CONV_FILTERS = [[16, 8, 4], [32, 4, 2], [32, 3, 2]]


def _float_obs_space(space):
    import gymnasium as gym

    return gym.spaces.Box(0.0, 1.0, space.shape, np.float32)


class _FloatObservationBase:
    """Namespace for :meth:`scale` (usable without gymnasium imported at module load)."""

    @staticmethod
    def scale(obs) -> np.ndarray:
        """uint8 heights ``(64, 64, 1)`` (or a batch) -> float32 in [0, 1], same shape."""
        return np.asarray(obs, np.float32) * np.float32(1.0 / 255.0)


def _wrapper_class():
    import gymnasium as gym

    class FloatObservation(gym.ObservationWrapper, _FloatObservationBase):
        """The env with its uint8 image as float32 in [0, 1] (RLlib's conv encoder reads
        floats)."""

        def __init__(self, env):
            if env.observation_space.dtype != np.uint8:
                raise ValueError(
                    "FloatObservation expects the env's uint8 observation "
                    f"(obs_mode='uint8'), got {env.observation_space}"
                )
            super().__init__(env)
            self.observation_space = _float_obs_space(env.observation_space)

        def observation(self, observation):
            return self.scale(observation)

    return FloatObservation


try:  # a real class when gymnasium is there (the env extra), else only the scaling helper
    FloatObservation = _wrapper_class()
except ImportError:  # pragma: no cover - without the env extra
    FloatObservation = _FloatObservationBase


def env_creator(env_config: dict | None = None):
    """``ThreeFingerCage-v0`` with ``env_config`` as its keyword arguments, float observations;
    called by RLlib in each EnvRunner (one torch thread there)."""
    import gymnasium as gym
    import torch

    import cage_env

    torch.set_num_threads(1)
    return FloatObservation(gym.make(cage_env.ENV_ID, **dict(env_config or {})))


@dataclass(frozen=True)
class RLlibConfig:
    """One RLlib PPO run. Batch sizes count env steps (= episodes: one step each)."""

    iterations: int = 20
    env_runners: int = 2
    envs_per_runner: int = 1
    train_batch_size: int = 512  # per learner (one learner, in this process)
    minibatch_size: int = 128
    num_epochs: int = 4
    lr: float = 3e-4
    seed: int = 0
    env_kwargs: dict = field(default_factory=lambda: {"object_set": "train"})
    address: str | None = None  # None: a local runtime; "auto" / "HOST:PORT": a cluster
    num_cpus: int | None = None  # local runtime's CPUs (None: max(1, env_runners))

    def __post_init__(self) -> None:
        for name in (
            "iterations",
            "envs_per_runner",
            "train_batch_size",
            "minibatch_size",
            "num_epochs",
        ):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if int(self.env_runners) < 0:
            raise ValueError(f"env_runners must be >= 0, got {self.env_runners}")
        if self.minibatch_size > self.train_batch_size:
            raise ValueError(
                f"minibatch_size ({self.minibatch_size}) must be <= "
                f"train_batch_size ({self.train_batch_size})"
            )
        if not self.lr > 0:
            raise ValueError(f"lr must be > 0, got {self.lr}")


@dataclass(frozen=True, eq=False)
class RLlibResult:
    """The built algorithm, one dict per iteration (``iteration``, ``env_steps``,
    ``episode_return_mean``, ``seconds``) and the training wall time (seconds)."""

    algo: object
    history: list
    seconds: float

    @property
    def agent(self) -> RLlibAgent:
        return RLlibAgent(self.algo.get_module())


def build_config(cfg: RLlibConfig):
    """The ``PPOConfig`` of ``cfg`` (new API stack: RLModule, Learner, EnvRunners)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    fragment = max(1, -(-cfg.train_batch_size // max(1, cfg.env_runners * cfg.envs_per_runner)))
    return (
        PPOConfig()
        .api_stack(enable_rl_module_and_learner=True, enable_env_runner_and_connector_v2=True)
        .environment(RLLIB_ENV, env_config=dict(cfg.env_kwargs))
        .env_runners(
            num_env_runners=cfg.env_runners,
            num_envs_per_env_runner=cfg.envs_per_runner,
            rollout_fragment_length=fragment,
            num_cpus_per_env_runner=1,
            gym_env_vectorize_mode="sync",
        )
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=cfg.train_batch_size,
            minibatch_size=cfg.minibatch_size,
            num_epochs=cfg.num_epochs,
            lr=cfg.lr,
            gamma=0.99,
            lambda_=0.95,
            clip_param=0.2,
            entropy_coeff=0.0,
        )
        .rl_module(
            model_config=DefaultModelConfig(
                conv_filters=CONV_FILTERS,
                conv_activation="relu",
                head_fcnet_hiddens=[128],
                vf_share_layers=True,
            )
        )
        .debugging(seed=cfg.seed, log_level="ERROR")
    )


def _init_ray(cfg: RLlibConfig) -> bool:
    """Connect to (or start) Ray and register the env; True when this call started Ray."""
    import ray
    from ray.tune.registry import register_env

    started = False
    if not ray.is_initialized():
        kwargs = dict(include_dashboard=False, log_to_driver=False, configure_logging=False)
        if cfg.address is None:
            ray.init(num_cpus=int(cfg.num_cpus or max(1, cfg.env_runners)), **kwargs)
        else:
            ray.init(address=cfg.address, **kwargs)
        started = True
    register_env(RLLIB_ENV, env_creator)
    return started


def _metric(result: dict, *keys, default=float("nan")):
    for k in keys:
        node = result
        for part in k.split("/"):
            if not isinstance(node, dict) or part not in node:
                break
            node = node[part]
        else:
            return node
    return default


def train(cfg: RLlibConfig, *, progress: bool = False) -> RLlibResult:
    """Build the algorithm and run ``cfg.iterations`` training iterations. Ray stays up
    (the algorithm's actors live in it); call ``result.algo.stop()`` and ``ray.shutdown()``
    when done (:func:`main` does)."""
    import torch

    torch.set_num_threads(1)
    _init_ray(cfg)
    algo = build_config(cfg).build_algo()
    history = []
    t0 = time.perf_counter()
    for it in range(1, cfg.iterations + 1):
        r = algo.train()
        row = dict(
            iteration=it,
            env_steps=int(
                _metric(
                    r,
                    "env_runners/num_env_steps_sampled_lifetime",
                    "num_env_steps_sampled_lifetime",
                    default=-1,
                )
            ),
            episode_return_mean=float(_metric(r, "env_runners/episode_return_mean")),
            seconds=round(time.perf_counter() - t0, 2),
        )
        history.append(row)
        if progress:
            print(
                f"  iter {it}: {row['env_steps']} env steps, return "
                f"{row['episode_return_mean']:.3f}, {row['seconds']:.1f} s",
                flush=True,
            )
    return RLlibResult(algo, history, time.perf_counter() - t0)


class RLlibAgent(Agent):
    """A trained RLlib RLModule behind the shared ``act`` interface: the deterministic action
    (the Gaussian's mean) of the uint8 observation ``(64, 64, 1)``, clipped to [-1, 1]."""

    obs_mode = "uint8"

    def __init__(self, module, name: str = "RLlib PPO") -> None:
        super().__init__()
        import torch

        torch.set_num_threads(1)
        if module is None:
            raise ValueError("no RLModule (the algorithm has no local module)")
        self.module = module
        self.name = name

    def act(self, observation, info: dict) -> np.ndarray:
        import torch
        from ray.rllib.core.columns import Columns

        obs = FloatObservation.scale(observation)
        if obs.shape != (64, 64, 1):
            raise ValueError(f"expected a (64, 64, 1) observation, got {obs.shape}")
        with torch.no_grad():
            out = self.module.forward_inference({Columns.OBS: torch.from_numpy(obs[None])})
            dist = self.module.get_inference_action_dist_cls().from_logits(
                out[Columns.ACTION_DIST_INPUTS]
            )
            action = dist.to_deterministic().sample()
        return np.clip(np.asarray(action, np.float32).reshape(6), -1.0, 1.0)


def evaluate(
    agent: Agent,
    *,
    episodes: int = 50,
    seed: int = 0,
    env_kwargs: dict | None = None,
    object_set: str = "test",
):
    """``(summary of agent, summary of the privileged robust oracle)`` (``AgentSummary``) on
    ``episodes`` seeded episodes of ``object_set``, the seeds of ``experiments/compare.py``."""
    import gymnasium as gym

    import cage_env

    from .evaluation import episode_seeds, run_episodes, summarise
    from .oracle import PrivilegedOracleAgent

    if int(episodes) < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    kw = {**(env_kwargs or {}), "object_set": object_set}
    seeds = episode_seeds(episodes, seed)
    env = gym.make(cage_env.ENV_ID, **kw)
    try:
        oracle = PrivilegedOracleAgent()
        ref = run_episodes(oracle, env, seeds)
        recs = run_episodes(agent, env, seeds)
    finally:
        env.close()
    return summarise(agent.name, recs, ref), summarise(oracle.name, ref, ref)


def main(argv: list[str] | None = None) -> RLlibResult:
    import ray

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--iterations", type=positive_int, default=20)
    ap.add_argument("--env-runners", type=int, default=2)
    ap.add_argument("--envs-per-runner", type=positive_int, default=1)
    ap.add_argument("--train-batch-size", type=positive_int, default=512)
    ap.add_argument("--minibatch-size", type=positive_int, default=128)
    ap.add_argument("--num-epochs", type=positive_int, default=4)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument(
        "--address",
        default=None,
        help="Ray cluster (auto or HOST:PORT); default: a local runtime of --env-runners CPUs",
    )
    ap.add_argument("--eval-episodes", type=int, default=50, help="0: no evaluation")
    ap.add_argument("--out", default=None, help="save the algorithm checkpoint here")
    a = ap.parse_args(argv)
    cfg = RLlibConfig(
        iterations=a.iterations,
        env_runners=a.env_runners,
        envs_per_runner=a.envs_per_runner,
        train_batch_size=a.train_batch_size,
        minibatch_size=a.minibatch_size,
        num_epochs=a.num_epochs,
        lr=a.lr,
        seed=a.seed,
        address=a.address,
    )
    res = train(cfg, progress=True)
    try:
        last = res.history[-1]
        print(
            f"trained RLlib PPO: {cfg.iterations} iterations, {last['env_steps']} env steps "
            f"in {res.seconds:.1f} s ({last['env_steps'] / res.seconds:.0f} steps/s)"
        )
        if a.out:
            from pathlib import Path

            print(f"checkpoint -> {res.algo.save_to_path(str(Path(a.out).absolute()))}")
        if a.eval_episodes > 0:
            from .evaluation import AgentSummary

            mine, ref = evaluate(
                res.agent,
                episodes=a.eval_episodes,
                seed=a.seed,
                env_kwargs={k: v for k, v in cfg.env_kwargs.items() if k != "object_set"},
            )
            print(" | ".join(AgentSummary.HEADER))
            for s in (mine, ref):
                print(" | ".join(s.row()))
    finally:
        res.algo.stop()
        ray.shutdown()
    return res


if __name__ == "__main__":
    main()
