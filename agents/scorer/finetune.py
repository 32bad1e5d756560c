"""PPO fine-tuning that starts from the distilled actor.

:class:`ActorInitPolicy` is an SB3 ``ActorCriticPolicy`` whose Gaussian mean is the distilled
actor (:class:`~agents.supervised.model.PlacementNet` on the object crop, its chosen hypothesis)
and whose value is a small separate CoordConv net; the log standard deviation starts at
``log_std_init`` (action units: ``-5`` is about 1.3 mm on the table with the default camera),
so that PPO explores a few millimetres round the actor's placement. The actor's weights are
copied in after the model is built, so the deterministic policy at step 0 is exactly the actor.
For the first ``critic_warmup_steps`` env steps (0 in ``ppo_finetune.yml``, 4096 in
``ppo_finetune_warmup.yml``) the actor and the log std are frozen and only the value function
learns. At learning rate 1e-4 PPO's first updates, following the advantages of an untrained
critic, cost 25-30 points of validation success on two of three seeds, and the warm-up did not
prevent it; ``ppo_finetune.yml`` uses 3e-5, at which every seed gains on validation.

``python -m agents.scorer.finetune --actor runs/actor/seed0/actor.pt --seed 0 --device auto``

Hyperparameters: ``agents/hyperparams/ppo_finetune.yml`` (the PPO keys of rl-baselines3-zoo's
layout; ``policy_kwargs`` of this policy). The result is ``<out>/model.zip`` with its
``config.yml``; :class:`agents.SB3Agent` loads it. The run also logs the deterministic policy's
success on validation episodes of *train-family* shapes before and after.

**Fine-tuning on the actor's own ranges.** ``ppo_finetune.yml`` fine-tunes on the ``train``
object set, though the default actor trains on ``wide`` images (the train ranges and
beyond, between which the test ranges lie). On test, PPO from that actor lost 1.4-2.4
points per seed while gaining 2.0-3.5 on its train-family validation: it may be drifting
toward the train ranges. The stand-in asks it between the ranges (the ``wide_proxy`` actor,
``runs/wide_proxy/train/actor/actor.pt``, judged on ``beyond_near``): PPO fine-tuned from it
on ``train`` (``python -m agents.scorer.finetune --actor runs/wide_proxy/train/actor/actor.pt
--seed 0 --out runs/wide_proxy/ppo/train``) against the same on ``wide_proxy``
(``--hyperparams agents/hyperparams/ppo_finetune_wide_proxy.yml --out
runs/wide_proxy/ppo/wide_proxy``), judged with the actor on the train families, ``edge`` and
``beyond_near``, 300 episodes each (``python -m experiments.tune_finetune``,
``results/tune_finetune.md``). Rule, fixed before the run: fine-tuning on ``wide_proxy``
passes when it gains at least 2 points over fine-tuning on ``train`` on ``beyond_near`` and
loses at most 1 point on each of the other two sets. What follows from a pass: the default
PPO fine-tunes on ``wide`` (``ppo_finetune_wide.yml``), one per seed, and
``experiments.compare`` reruns on test; from a fail, it stays on ``train``.
Outcome (train families / edge / beyond_near): the actor 0.810 / 0.753 / 0.450; PPO on
``train`` 0.850 / 0.787 / 0.417 (204 s of training); PPO on ``wide_proxy`` 0.843 / 0.757 /
0.430 (144 s, after about 20 minutes of building the ``wide_proxy`` catalogues). On
``beyond_near`` that is +1.3 points over PPO on ``train``, under the 2, with 3.0 lost on
``edge``: it **fails**, and the recipe stays on ``train``. The stand-in shows the test
set's pattern: PPO gains on the train ranges (+4.0 and +3.3 over its actor) and loses
between them (-3.3), and on its own ranges it loses between them too (-2.0).

**An anchor to the actor** (``actor_anchor``, :func:`anchor_to_start`: after every gradient
step the actor's weights are pulled back toward the distilled actor's by that fraction, the
L2-SP regulariser of transfer learning). If PPO's loss between the ranges is drift away
from what the actor learned on wider images, an anchor should keep it while keeping part of
the in-range gain. With Adam at 3e-5 over the recipe's 256 gradient steps, the rates 0.003,
0.01 and 0.03 hold the drift to roughly 70%, 35% and 13% of the free run's. The stand-in asks
it: PPO on ``train`` from the ``wide_proxy`` actor at each rate (``python -m
agents.scorer.finetune --actor runs/wide_proxy/train/actor/actor.pt --seed 0
--actor-anchor R --out runs/wide_proxy/ppo/anchor_R``), judged beside the actor and the free
PPO on the train families, ``edge`` and ``beyond_near``, 300 episodes each (``python -m
experiments.tune_finetune --table tune_finetune_anchor.md``). Rule, fixed before the runs:
a rate passes when on ``beyond_near`` it gains at least 2 points over the free PPO (0.417)
and is at least the actor's (0.450), and on the train families and ``edge`` it loses at
most 1 point against the actor (0.810, 0.753); of several that pass, the best on
``beyond_near``, ties within 2 episodes to the smallest rate (the most of PPO's in-range
gain). What follows from a pass: ``ppo_finetune.yml`` takes ``actor_anchor`` at that rate,
the three committed models (``models/ppo_finetune/seed<k>``) are retrained with it, and
``experiments.compare`` reruns on test; from a fail, PPO stays unanchored.
Outcome (``results/tune_finetune_anchor.md``; train families / edge / beyond_near; each
run 170-228 s beside other jobs): the actor 0.810 / 0.753 / 0.450, the free PPO 0.850 /
0.787 / 0.417, anchored at 0.003 0.837 / 0.783 / 0.437, at 0.01 0.827 / 0.773 / 0.443, at
0.03 0.840 / 0.770 / 0.433. Every rate narrows the loss between the ranges (to -1.3, -0.7
and -1.7 points against the actor) and keeps most of the in-range gain, but none reaches
the actor's 0.450 on ``beyond_near``: all three **fail**, and PPO stays unanchored
(``actor_anchor`` 0 in ``ppo_finetune.yml``). The mean over the three sets hardly moves
(0.684 free, 0.681-0.686 anchored): the anchor trades the in-range gain for the loss
between the ranges, near one for one.
"""

from __future__ import annotations

import argparse
import inspect
import json
import numbers
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

from analytic.checks import is_finite_real, positive_int, seed_int
from analytic.files import atomic_write, atomic_write_text

from ..cli import read_env_block
from ..paths import HYPERPARAMS, ROOT

__all__ = ["ActorInitPolicy", "anchor_to_start", "check_anchor", "finetune", "main"]


def _policy_base():
    from stable_baselines3.common.policies import ActorCriticPolicy

    return ActorCriticPolicy


class ActorInitPolicy(_policy_base()):
    """Gaussian policy ``N(actor(obs), exp(log_std)^2)`` and a CNN value function.

    ``inflate``: the actor's fingers are moved this fraction further from the crop's centre
    (:meth:`~agents.supervised.model.PlacementNet.place`), as
    :class:`~agents.supervised.SupervisedAgent` runs the actor, so that step 0 is that agent.
    """

    def __init__(
        self,
        observation_space,
        action_space,
        lr_schedule,
        *,
        actor_config: dict,
        log_std_init: float = -5.0,
        value_width: int = 8,
        inflate: float = 0.0,
        **kwargs,
    ):
        if not (is_finite_real(inflate) and -0.5 < inflate < 2.0):
            raise ValueError(f"inflate must be a fraction in (-0.5, 2), got {inflate!r}")
        self._inflate = float(inflate)
        self._actor_config = dict(actor_config)
        self._value_width = int(value_width)
        super().__init__(
            observation_space, action_space, lr_schedule, log_std_init=log_std_init, **kwargs
        )

    def _build(self, lr_schedule) -> None:
        from stable_baselines3.common.distributions import DiagGaussianDistribution

        from ..networks import ConvTrunk
        from ..supervised.model import PlacementNet

        self.actor = PlacementNet(**self._actor_config)
        c, h, w = self.observation_space.shape
        self.value_trunk = ConvTrunk(c, 64, self._value_width, (h, w), first_stride=2)
        self.value_head = nn.Linear(64, 1)
        self.action_dist = DiagGaussianDistribution(6)
        self.log_std = nn.Parameter(torch.full((6,), float(self.log_std_init)))
        self.optimizer = self.optimizer_class(
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    def _images(self, obs: torch.Tensor) -> torch.Tensor:
        from stable_baselines3.common.preprocessing import preprocess_obs

        return preprocess_obs(obs, self.observation_space, normalize_images=True).float()

    def _mean(self, x: torch.Tensor) -> torch.Tensor:
        return self.actor.place(x, self._inflate).reshape(len(x), 6)

    def _dist(self, x: torch.Tensor):
        return self.action_dist.proba_distribution(self._mean(x), self.log_std)

    def _value(self, x: torch.Tensor) -> torch.Tensor:
        return self.value_head(self.value_trunk(x))

    def forward(self, obs, deterministic: bool = False):
        x = self._images(obs)
        dist = self._dist(x)
        actions = dist.get_actions(deterministic=deterministic)
        return actions, self._value(x), dist.log_prob(actions)

    def evaluate_actions(self, obs, actions):
        x = self._images(obs)
        dist = self._dist(x)
        return self._value(x), dist.log_prob(actions), dist.entropy()

    def get_distribution(self, obs):
        return self._dist(self._images(obs))

    def predict_values(self, obs):
        return self._value(self._images(obs))

    def _predict(self, observation, deterministic: bool = False):
        return self.get_distribution(observation).get_actions(deterministic=deterministic)


def _curve_callback(evaluate, every: int, curve: list):
    """An SB3 callback that appends ``dict(samples, seconds, success)`` every ``every`` env
    steps (the evaluation's own time left out of ``seconds``)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Curve(BaseCallback):
        eval_seconds = 0.0

        def _on_training_start(self) -> None:
            self.t0, self.next = time.perf_counter(), every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                self.next += every
                t = time.perf_counter()
                seconds = t - self.t0 - self.eval_seconds
                curve.append(
                    dict(
                        samples=int(self.num_timesteps),
                        seconds=round(seconds, 1),
                        success=evaluate(self.model),
                    )
                )
                self.eval_seconds += time.perf_counter() - t
            return True

    return Curve()


def _warmup_callback(policy, steps: int):
    """An SB3 callback that keeps the actor and the log std frozen (no gradient) for the first
    ``steps`` env steps, so that the value function, which starts from scratch, is fitted
    before the policy follows its advantages."""
    from stable_baselines3.common.callbacks import BaseCallback

    frozen = list(policy.actor.parameters()) + [policy.log_std]

    class Warmup(BaseCallback):
        def _on_training_start(self) -> None:
            for p in frozen:
                p.requires_grad_(steps <= 0)

        def _on_rollout_end(self) -> None:
            if self.num_timesteps > steps:
                for p in frozen:
                    p.requires_grad_(True)

        def _on_step(self) -> bool:
            return True

    return Warmup()


def check_anchor(rate) -> float:
    """``rate`` as the fraction in [0, 1) of :func:`anchor_to_start`, or ValueError.

    >>> check_anchor(0.01)
    0.01
    """
    ok = isinstance(rate, numbers.Real) and not isinstance(rate, (bool, np.bool_))
    if not (ok and 0.0 <= rate < 1.0):
        raise ValueError(f"actor_anchor must be a fraction in [0, 1), got {rate!r}")
    return float(rate)


def anchor_to_start(module: nn.Module, optimizer: torch.optim.Optimizer, rate: float):
    """Pull ``module``'s parameters back toward their values now by the fraction ``rate``
    after every ``optimizer`` step: ``theta <- theta - rate * (theta - theta_0)``.

    This is the L2-SP regulariser of transfer learning (a penalty on the distance from the
    starting weights, not from zero; Li, Grandvalet and Davoine, ICML 2018), applied decoupled
    from the gradient as AdamW applies weight decay, so that Adam's scaling does not undo it
    (unlike AdamW's decay, the pull is not scaled by the learning rate: ``rate`` is the
    fraction per step itself).
    Only ``module`` (the actor) is anchored: the value net and the log std learn freely.
    Returns the hook's handle (``.remove()`` ends the anchor).

    >>> net = nn.Linear(2, 1)
    >>> opt = torch.optim.SGD(net.parameters(), lr=1.0)
    >>> start = net.weight.detach().clone()
    >>> handle = anchor_to_start(net, opt, 0.5)
    >>> net.weight.grad = torch.ones_like(net.weight); net.bias.grad = torch.zeros_like(net.bias)
    >>> opt.step()  # the gradient step moves the weights by -1, the anchor brings half back
    >>> bool(torch.allclose(net.weight, start - 0.5))
    True
    """
    rate = check_anchor(rate)
    start = [(p, p.detach().clone()) for p in module.parameters()]

    def pull(opt, args, kwargs) -> None:
        with torch.no_grad():
            for p, p0 in start:
                p.sub_(rate * (p - p0))

    return optimizer.register_step_post_hook(pull)


def _success(policy_act, env_kwargs: dict, episodes: int, seed: int) -> float:
    import gymnasium as gym

    import cage_env

    env = gym.make(cage_env.ENV_ID, **env_kwargs)
    rng = np.random.default_rng([seed, 99])
    ok = 0
    for s in rng.integers(0, 2**31, episodes):
        obs, info = env.reset(seed=int(s))
        ok += bool(env.step(policy_act(obs))[4]["is_success"])
    env.close()
    return ok / episodes


def finetune(
    actor_path,
    *,
    seed: int = 0,
    device: str = "auto",
    timesteps: int | None = None,
    hyperparams: str | None = None,
    out: Path | None = None,
    val_episodes: int = 200,
    eval_every: int | None = 4096,
    progress: bool = True,
    actor_anchor: float | None = None,
) -> dict:
    """Fine-tune PPO from the actor at ``actor_path``; returns the run's record.

    The deterministic policy's success on ``val_episodes`` validation episodes (train
    families, ``object_seed + 1``) is measured before, every ``eval_every`` env steps (the
    learning curve; None: only before and after) and after. ``actor_anchor`` (None: the
    hyperparameters' ``actor_anchor``, default 0) pulls the actor back toward its starting
    weights after every gradient step (:func:`anchor_to_start`)."""
    import yaml
    from stable_baselines3 import PPO

    from ..networks import resolve_device
    from ..supervised.policy import SupervisedAgent, load_placement_net
    from ..train import _vec_env, set_quiet_logger
    from .actor import ACTOR_INFLATE

    torch.set_num_threads(1)
    hp_path = Path(hyperparams) if hyperparams else HYPERPARAMS / "ppo_finetune.yml"
    hp = read_env_block(hp_path)
    actor = load_placement_net(actor_path)
    n_envs = int(hp.pop("n_envs", 4))
    steps = int(timesteps or float(hp.pop("n_timesteps", 16384)))
    hp.pop("n_timesteps", None)
    env_kwargs = dict(hp.pop("env_kwargs", {}) or {})
    pk = hp.pop("policy_kwargs", {}) or {}
    pk = eval(pk, {"__builtins__": {}}, {"dict": dict}) if isinstance(pk, str) else dict(pk)
    hp.pop("policy", None)
    warmup = int(float(hp.pop("critic_warmup_steps", 0)))
    from_file = hp.pop("actor_anchor", 0.0)
    if isinstance(from_file, str):  # YAML reads 1e-2 (no dot) as a string
        try:
            from_file = float(from_file)
        except ValueError:
            raise ValueError(
                f"actor_anchor in {hp_path} must be a number, got {from_file!r}"
            ) from None
    anchor = check_anchor(from_file if actor_anchor is None else actor_anchor)
    ppo_keys = set(inspect.signature(PPO.__init__).parameters) - {"self", "policy", "env"}
    if unknown := sorted(set(hp) - ppo_keys):  # before the validation episodes, not after
        raise ValueError(
            f"{hp_path}: unknown keys {unknown}; valid: n_envs, n_timesteps, env_kwargs, "
            f"policy_kwargs, critic_warmup_steps, actor_anchor and PPO's {sorted(ppo_keys)}"
        )
    per_env = max(8, min(int(hp.get("n_steps", 512)), steps // n_envs))
    hp["n_steps"] = per_env
    hp["batch_size"] = min(int(hp.get("batch_size", 128)), per_env * n_envs)
    val_kw = {**env_kwargs, "object_seed": int(env_kwargs.get("object_seed", 0)) + 1}
    pk.setdefault("inflate", ACTOR_INFLATE)  # start from the actor as it is run
    init_agent = SupervisedAgent(actor, inflate=float(pk["inflate"]))
    before = _success(lambda o: init_agent.act(o, {}), val_kw, val_episodes, seed)
    venv = _vec_env(env_kwargs, n_envs, seed, "dummy")
    dev = resolve_device(device)
    model = PPO(
        ActorInitPolicy,
        venv,
        seed=seed,
        device=dev,
        verbose=0,
        policy_kwargs=dict(actor_config=actor.config, **pk),
        **hp,
    )
    set_quiet_logger(model)  # no tensorboard folder: nothing left in /tmp
    model.policy.actor.load_state_dict(actor.state_dict())
    if anchor > 0:
        anchor_to_start(model.policy.actor, model.policy.optimizer, anchor)

    def success(m) -> float:
        def act(obs):
            return np.clip(m.predict(obs, deterministic=True)[0], -1, 1)

        return _success(act, val_kw, val_episodes, seed)

    curve = [dict(samples=0, seconds=0.0, success=before)]
    cb = _curve_callback(success, max(1, int(eval_every)), curve) if eval_every else None
    callbacks = [c for c in (cb, _warmup_callback(model.policy, warmup)) if c is not None]
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps, progress_bar=False, callback=callbacks)
    seconds = time.perf_counter() - t0 - (cb.eval_seconds if cb is not None else 0.0)
    venv.close()
    after = success(model)
    if curve[-1]["samples"] < steps:
        curve.append(dict(samples=steps, seconds=round(seconds, 1), success=after))
    record = dict(
        algo="ppo",
        init="distilled actor",
        inflate=float(pk["inflate"]),
        actor=str(actor_path),
        seed=seed,
        critic_warmup_steps=warmup,
        actor_anchor=anchor,
        timesteps=steps,
        n_envs=n_envs,
        env_kwargs=env_kwargs,
        hyperparams=str(hp_path),
        train_seconds=round(seconds, 1),
        device=str(dev),
        val_success_before=before,
        val_success_after=after,
        val_episodes=val_episodes,
        curve=curve,
        log_std=model.policy.log_std.detach().tolist(),
    )
    if progress:
        print(
            f"  PPO fine-tune: {steps} steps in {seconds:.0f} s; validation success "
            f"{before:.3f} -> {after:.3f}",
            flush=True,
        )
    if out is not None:  # the writer makes the folder
        with atomic_write(out / "model.zip") as fh:  # SB3 writes a file object as is (no suffix)
            model.save(fh)
        atomic_write_text(out / "config.yml", yaml.safe_dump(record, sort_keys=False))
        atomic_write_text(out / "log.json", json.dumps(record, indent=1))
    return record


def main(argv: list[str] | None = None) -> dict:
    from analytic.files import writable_out

    from ..cli import device_name

    ap = argparse.ArgumentParser(description="PPO fine-tuning from the distilled actor")
    ap.add_argument("--actor", required=True, help="actor.pt from --model actor")
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument("--device", type=device_name, default="auto")
    ap.add_argument("--timesteps", type=positive_int, default=None)
    ap.add_argument("--hyperparams", default=None)
    ap.add_argument("--val-episodes", type=positive_int, default=200)
    ap.add_argument(
        "--eval-every",
        type=positive_int,
        default=4096,
        help="env steps between validation evaluations (the learning curve)",
    )

    def anchor_arg(text: str) -> float:
        try:
            return check_anchor(float(text))
        except ValueError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    ap.add_argument(
        "--actor-anchor",
        type=anchor_arg,
        default=None,
        help="fraction of the actor's drift from its start undone after each gradient step "
        "(default: the hyperparameters' actor_anchor, else 0)",
    )
    ap.add_argument("--out", default=None, help="folder (default runs/ppo_finetune/seed<k>)")
    a = ap.parse_args(argv)
    out = Path(a.out) if a.out else ROOT / "runs" / "ppo_finetune" / f"seed{a.seed}"
    writable_out(out, "folder", ap)  # before the training, not after it
    return finetune(
        a.actor,
        seed=a.seed,
        device=a.device,
        timesteps=a.timesteps,
        hyperparams=a.hyperparams,
        out=out,
        val_episodes=a.val_episodes,
        eval_every=a.eval_every,
        actor_anchor=a.actor_anchor,
    )


if __name__ == "__main__":
    main()
