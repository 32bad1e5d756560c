"""Train a stable-baselines3 policy on ``ThreeFingerCage-v0``.

``python -m agents.train --algo ppo|sac --timesteps N --n-envs K --seed S
--env-kwargs object_set:train finger_radius_m:0.005 --device auto``

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (the rl-baselines3-zoo layout:
one entry per env id; ``policy_kwargs`` as a Python-dict string). The env runs in SB3's
``SubprocVecEnv`` (start method ``forkserver``; each worker builds its own renderer) when
``--n-envs`` > 1, else in a ``DummyVecEnv``. An ``EvalCallback`` scores the policy on a
validation catalogue of *train-family* shapes (``object_seed + 1``; the test set stays
held out) and logs ``eval/success_rate`` from ``info["is_success"]``; tensorboard logs go to
``<out>/tb``. The model is saved as ``<out>/model.zip`` next to ``<out>/config.yml``. ``<out>``
is ``--out``, by default ``runs/<algo>`` under the current working directory: the committed
models in ``models/`` are overwritten only when ``--out`` names them.

Many machines: register the env with Ray (``ray.tune.registry.register_env("cage", lambda
cfg: cage_env.ThreeFingerCageEnv(**cfg))``) and point an RLlib ``PPOConfig().environment(
"cage", env_config={...}).env_runners(num_env_runners=...)`` at a Ray cluster; each env
runner builds its own renderer, as here (see ``agents/README.md``).

>>> cfg = TrainConfig(algo="ppo", timesteps=64, n_envs=1, out_dir=None)
>>> cfg.algo, cfg.n_envs, cfg.out_dir
('ppo', 1, None)
>>> from pathlib import Path
>>> Path(TrainConfig(algo="sac").out_dir) == Path.cwd() / "runs" / "sac"
True
"""

from __future__ import annotations

import argparse
import functools
import time
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

import yaml

from cage_env.defaults import ENV_ID

from .cli import positive_int

__all__ = [
    "ALGOS",
    "DEFAULT_OUT_DIR",
    "TrainConfig",
    "TrainResult",
    "hyperparams_file",
    "load_hyperparams",
    "main",
    "make_env",
    "train",
]

ALGOS = ("ppo", "sac")
#: Default output folder; ``{algo}`` is replaced by the algorithm, and a relative folder is
#: taken from the current working directory.
DEFAULT_OUT_DIR = "runs/{algo}"
_NOT_ALGO_KWARGS = (
    "n_envs",
    "n_timesteps",
    "policy",
    "features_extractor",
    "env_kwargs",
    "policy_kwargs",
    "normalize",
    "frame_stack",
)


@dataclass(frozen=True)
class TrainConfig:
    """One training run.

    ``out_dir``: where the model, its ``config.yml`` and the logs go, made absolute from the
    current working directory; ``{algo}`` in it is replaced by ``algo`` (default
    ``runs/<algo>``, never the committed ``models/`` unless asked); None: nothing is written
    (tests).
    """

    algo: str = "ppo"
    timesteps: int | None = None  # None: the yaml's n_timesteps
    n_envs: int | None = None  # None: the yaml's n_envs
    seed: int = 0
    env_kwargs: dict = field(default_factory=dict)
    device: str = "auto"
    hyperparams: str | None = None  # yaml path; None: agents/hyperparams/<algo>.yml
    out_dir: str | None = DEFAULT_OUT_DIR
    eval_freq: int = 2000  # (env steps, summed over envs) between evaluations
    eval_episodes: int = 50
    progress_bar: bool = True
    vec_env: str = "auto"  # "auto" (subproc when n_envs > 1), "subproc", "dummy"

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        if self.timesteps is not None and int(self.timesteps) < 1:
            raise ValueError(f"timesteps must be >= 1, got {self.timesteps}")
        if self.n_envs is not None and int(self.n_envs) < 1:
            raise ValueError(f"n_envs must be >= 1, got {self.n_envs}")
        if self.vec_env not in ("auto", "subproc", "dummy"):
            raise ValueError(f"vec_env must be auto, subproc or dummy, got {self.vec_env!r}")
        if self.out_dir is not None:
            out = Path(str(self.out_dir).replace("{algo}", self.algo)).expanduser()
            object.__setattr__(self, "out_dir", str(out.absolute()))


@dataclass(frozen=True)
class TrainResult:
    """What a run produced: the model, its saved path (or None) and the wall time (seconds)."""

    model: object
    model_path: Path | None
    seconds: float
    hyperparams: dict


def hyperparams_file(algo: str):
    """The packaged ``agents/hyperparams/<algo>.yml`` (an ``importlib.resources`` path, so it
    is found in a wheel or a non-editable install as well as in the source tree)."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    return resources.files("agents").joinpath("hyperparams", f"{algo}.yml")


def load_hyperparams(algo: str, path: str | None = None) -> dict:
    """The zoo-style entry for ``ThreeFingerCage-v0`` of ``<algo>.yml`` (or ``path``)."""
    p = Path(path) if path else hyperparams_file(algo)
    if not p.is_file():
        raise ValueError(f"hyperparameter file {p} does not exist")
    doc = yaml.safe_load(p.read_text()) or {}
    if ENV_ID not in doc:
        raise ValueError(f"{p} has no entry for {ENV_ID!r} (keys: {sorted(doc)})")
    return dict(doc[ENV_ID])


def make_env(env_kwargs: dict, seed: int | None = None):
    """A Monitor-wrapped env; also limits torch to one thread in this process (worker)."""
    import gymnasium as gym
    import torch
    from stable_baselines3.common.monitor import Monitor

    import cage_env  # noqa: F401  (registers the env in the worker)

    torch.set_num_threads(1)
    env = Monitor(gym.make(ENV_ID, **env_kwargs), info_keywords=("is_success",))
    if seed is not None:
        env.reset(seed=seed)
        env.action_space.seed(seed)
    return env


def _vec_env(env_kwargs: dict, n_envs: int, seed: int, kind: str):
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [functools.partial(make_env, dict(env_kwargs), seed + i) for i in range(n_envs)]
    if kind == "subproc" or (kind == "auto" and n_envs > 1):
        return SubprocVecEnv(fns, start_method="forkserver")
    return DummyVecEnv(fns)


def get_class_by_name(name: str) -> type:
    """The class at dotted path ``name`` (``"agents.networks.SmallCNN"``): rl_zoo3's helper of
    that name, which its ``policy_kwargs`` strings may call, so the same yaml reads the same.

    >>> get_class_by_name("agents.networks.SmallCNN").__name__
    'SmallCNN'
    """
    import importlib

    module, _, attr = str(name).rpartition(".")
    if not module:
        raise ValueError(f"expected a dotted path module.Class, got {name!r}")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"cannot import {name!r}: {exc}") from exc


#: The names a ``policy_kwargs`` string is evaluated with: the ones rl_zoo3's experiment
#: manager offers that these files use (``dict``, ``get_class_by_name``, torch's ``nn``).
_POLICY_KWARGS_NAMES = ("dict", "get_class_by_name", "nn")


def _policy_kwargs(hp: dict) -> dict:
    """SB3 ``policy_kwargs`` of a zoo entry: its ``policy_kwargs`` (a dict or the zoo's
    ``"dict(...)"`` string, evaluated with :data:`_POLICY_KWARGS_NAMES`), as rl_zoo3 reads it.
    The legacy ``features_extractor: small|nature`` key (not a zoo key) still fills in SmallCNN
    where ``features_extractor_class`` is not given.

    >>> pk = _policy_kwargs(load_hyperparams("ppo"))
    >>> pk["features_extractor_class"].__name__, pk["features_extractor_kwargs"]
    ('SmallCNN', {'features_dim': 256})
    """
    pk = hp.get("policy_kwargs") or {}
    if isinstance(pk, str):  # the zoo writes "dict(...)"
        import torch.nn as nn

        names = {"dict": dict, "get_class_by_name": get_class_by_name, "nn": nn}
        try:
            pk = eval(pk, {"__builtins__": {}}, names)  # noqa: S307  (trusted repo file)
        except NameError as exc:
            raise ValueError(
                f"policy_kwargs {pk!r}: {exc}; the names available are {_POLICY_KWARGS_NAMES}"
            ) from exc
    if not isinstance(pk, dict):
        raise ValueError(f"policy_kwargs must be a dict or a 'dict(...)' string, got {pk!r}")
    pk = dict(pk)
    fx = hp.get("features_extractor")
    if fx == "small":
        from .networks import SmallCNN

        pk.setdefault("features_extractor_class", SmallCNN)
        pk.setdefault("features_extractor_kwargs", dict(features_dim=256))
    elif fx not in (None, "nature"):
        raise ValueError(f"features_extractor must be 'small' or 'nature', got {fx!r}")
    return pk


def train(cfg: TrainConfig) -> TrainResult:
    """Run one training job (see the module docstring); returns the trained model."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import EvalCallback

    torch.set_num_threads(1)
    hp = load_hyperparams(cfg.algo, cfg.hyperparams)
    n_envs = int(cfg.n_envs or hp.get("n_envs", 1))
    timesteps = int(cfg.timesteps or float(hp.get("n_timesteps", 1e4)))
    env_kwargs = {**(hp.get("env_kwargs") or {}), **cfg.env_kwargs}
    algo_kwargs = {k: v for k, v in hp.items() if k not in _NOT_ALGO_KWARGS}
    if cfg.algo == "ppo":  # keep a rollout no longer than the whole run (tiny test runs)
        per_env = max(8, min(int(algo_kwargs.get("n_steps", 256)), timesteps // n_envs))
        algo_kwargs["n_steps"] = per_env
        algo_kwargs["batch_size"] = min(int(algo_kwargs.get("batch_size", 64)), per_env * n_envs)
    else:
        algo_kwargs["learning_starts"] = min(
            int(algo_kwargs.get("learning_starts", 100)), max(1, timesteps // 2)
        )
    out = Path(cfg.out_dir) if cfg.out_dir else None
    venv = _vec_env(env_kwargs, n_envs, cfg.seed, cfg.vec_env)
    eval_kwargs = {**env_kwargs, "object_seed": int(env_kwargs.get("object_seed", 0)) + 1}
    from stable_baselines3.common.vec_env import VecTransposeImage

    # SB3 transposes the (H, W, C) image of the training env itself; do the same here.
    eval_env = VecTransposeImage(_vec_env(eval_kwargs, 1, cfg.seed + 10_000, "dummy"))
    cls = PPO if cfg.algo == "ppo" else SAC
    model = cls(
        hp.get("policy", "CnnPolicy"),
        venv,
        seed=cfg.seed,
        device=cfg.device,
        policy_kwargs=_policy_kwargs(hp),
        verbose=0,
        tensorboard_log=str(out / "tb") if out else None,
        **algo_kwargs,
    )
    callback = EvalCallback(
        eval_env,
        n_eval_episodes=cfg.eval_episodes,
        eval_freq=max(1, cfg.eval_freq // n_envs),
        deterministic=True,
        best_model_save_path=None,  # the final model only: small files
        log_path=str(out) if out else None,
        verbose=0,
    )
    t0 = time.perf_counter()
    try:
        model.learn(total_timesteps=timesteps, callback=callback, progress_bar=cfg.progress_bar)
    finally:
        venv.close()
        eval_env.close()
    seconds = time.perf_counter() - t0
    path = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        path = out / "model.zip"
        model.save(path)
        record = dict(
            asdict(cfg),
            timesteps=timesteps,
            n_envs=n_envs,
            env_kwargs=env_kwargs,
            hyperparams=hp,
            train_seconds=round(seconds, 1),
            device=str(model.device),
            torch=str(torch.__version__),
        )
        with open(out / "config.yml", "w") as fh:
            yaml.safe_dump(record, fh, sort_keys=False)
    return TrainResult(model, path, seconds, hp)


def _parse_env_kwargs(items: list[str]) -> dict:
    """``["object_set:train", "finger_radius_m:0.005"]`` (or ``key=value``) -> dict; values
    are read as yaml (numbers, booleans, lists)."""
    out = {}
    for item in items or []:
        sep = ":" if ":" in item else "="
        if sep not in item:
            raise ValueError(f"--env-kwargs entries must be key:value, got {item!r}")
        k, v = item.split(sep, 1)
        out[k.strip()] = yaml.safe_load(v)
    return out


def main(argv: list[str] | None = None) -> TrainResult:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--algo", choices=ALGOS, default="ppo")
    ap.add_argument("--timesteps", type=positive_int, default=None)
    ap.add_argument("--n-envs", type=positive_int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY:VALUE")
    ap.add_argument("--device", default="auto", help="auto (CUDA when present), cpu, cuda")
    ap.add_argument(
        "--hyperparams",
        default=None,
        help="zoo-style yaml (default: agents/hyperparams/<algo>.yml)",
    )
    ap.add_argument(
        "--out",
        default=None,
        help="output folder, from the current directory "
        f"(default {DEFAULT_OUT_DIR.replace('{algo}', '<algo>')})",
    )
    ap.add_argument("--eval-freq", type=positive_int, default=2000)
    ap.add_argument("--eval-episodes", type=positive_int, default=50)
    ap.add_argument("--vec-env", choices=("auto", "subproc", "dummy"), default="auto")
    ap.add_argument("--no-progress-bar", action="store_true")
    a = ap.parse_args(argv)
    cfg = TrainConfig(
        algo=a.algo,
        timesteps=a.timesteps,
        n_envs=a.n_envs,
        seed=a.seed,
        env_kwargs=_parse_env_kwargs(a.env_kwargs),
        device=a.device,
        hyperparams=a.hyperparams,
        out_dir=a.out or DEFAULT_OUT_DIR,
        eval_freq=a.eval_freq,
        eval_episodes=a.eval_episodes,
        progress_bar=not a.no_progress_bar,
        vec_env=a.vec_env,
    )
    res = train(cfg)
    print(f"trained {cfg.algo} for {res.seconds:.1f} s; saved {res.model_path}")
    return res


if __name__ == "__main__":
    main()
