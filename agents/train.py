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
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

import yaml

from analytic.checks import positive_int
from analytic.files import atomic_write, atomic_write_text, writable_out
from cage_env.defaults import ENV_ID

from .cli import (
    cli_field,
    dataclass_from_args,
    dataclass_parser,
    device_name,
    read_env_block,
)

__all__ = [
    "ALGOS",
    "DEFAULT_OUT_DIR",
    "TrainConfig",
    "TrainResult",
    "VEC_ENVS",
    "hyperparams_file",
    "load_hyperparams",
    "main",
    "make_env",
    "set_quiet_logger",
    "train",
]

ALGOS = ("ppo", "sac")
#: How the envs run: "auto" (SubprocVecEnv when n_envs > 1, else DummyVecEnv), or either one.
VEC_ENVS = ("auto", "subproc", "dummy")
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


def _env_kwarg(text: str) -> tuple[str, object]:
    """One ``--env-kwargs`` entry, ``"key:value"`` or ``"key=value"``, as ``(key, value)``; the
    value is read as yaml (numbers, booleans, lists).

    >>> _env_kwarg("finger_radius_m:0.004"), _env_kwarg("object_set=train")
    (('finger_radius_m', 0.004), ('object_set', 'train'))
    """
    sep = ":" if ":" in text else "="
    if sep not in text:
        raise argparse.ArgumentTypeError(f"--env-kwargs entries must be key:value, got {text!r}")
    k, v = text.split(sep, 1)
    try:
        return k.strip(), yaml.safe_load(v)
    except yaml.YAMLError as exc:
        raise argparse.ArgumentTypeError(
            f"--env-kwargs value of {k.strip()!r} is not yaml: {v!r} ({exc})"
        ) from None


@dataclass(frozen=True)
class TrainConfig:
    """One training run; also the command line of ``python -m agents.train`` (each field is an
    option, its default the option's default: :func:`agents.cli.dataclass_parser`).

    ``out_dir`` (``--out``): where the model, its ``config.yml`` and the logs go, made absolute
    from the current working directory; ``{algo}`` in it is replaced by ``algo`` (default
    ``runs/<algo>``, never the committed ``models/`` unless asked); None: nothing is written
    (tests; not reachable from the command line).

    >>> TrainConfig.parser().parse_args(["--n-envs", "4"]).n_envs
    4
    """

    algo: str = cli_field("ppo", choices=ALGOS, help="the SB3 algorithm")
    timesteps: int | None = cli_field(
        None,
        type=positive_int,
        default_help="None, the yaml's n_timesteps",
        help="env steps to train, summed over envs",
    )
    n_envs: int | None = cli_field(
        None, type=positive_int, default_help="None, the yaml's n_envs", help="parallel envs"
    )
    seed: int = cli_field(0, help="seed of the model and the envs (env i gets seed + i)")
    env_kwargs: dict = cli_field(
        default_factory=dict,
        type=_env_kwarg,
        nargs="*",
        metavar="KEY:VALUE",
        from_cli=dict,
        default_help="none, the yaml's env_kwargs",
        help="env arguments over the yaml's (values read as yaml)",
    )
    device: str = cli_field("auto", type=device_name, help="auto (CUDA when present), cpu, cuda")
    hyperparams: str | None = cli_field(
        None,
        default_help="None, agents/hyperparams/<algo>.yml",
        help="zoo-style yaml of hyperparameters",
    )
    out_dir: str | None = cli_field(
        DEFAULT_OUT_DIR,
        flag="--out",
        metavar="OUT",
        default_help=DEFAULT_OUT_DIR.replace("{algo}", "<algo>"),
        help="output folder, from the current directory ({algo} is replaced)",
    )
    eval_freq: int = cli_field(
        2000, type=positive_int, help="env steps (summed over envs) between evaluations"
    )
    eval_episodes: int = cli_field(50, type=positive_int, help="episodes per evaluation")
    progress_bar: bool = cli_field(True, help="a progress bar while training")
    vec_env: str = cli_field(
        "auto", choices=VEC_ENVS, help="auto (subproc when n_envs > 1), subproc, dummy"
    )

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        for name in ("timesteps", "n_envs"):
            v = getattr(self, name)
            if v is not None and int(v) < 1:
                raise ValueError(f"{name} must be None or >= 1, got {v}")
        for name in ("eval_freq", "eval_episodes"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        if self.out_dir is not None:
            out = Path(str(self.out_dir).replace("{algo}", self.algo)).expanduser()
            object.__setattr__(self, "out_dir", str(out.absolute()))

    @classmethod
    def parser(cls) -> argparse.ArgumentParser:
        """The command line: one option per field (:func:`agents.cli.dataclass_parser`)."""
        return dataclass_parser(cls, description=__doc__.split("\n")[0])

    @classmethod
    def from_argv(cls, argv: list[str] | None = None) -> TrainConfig:
        """The config of a command line (``sys.argv[1:]`` when None); bad values are argparse
        errors (exit code 2).

        >>> TrainConfig.from_argv([]) == TrainConfig()
        True
        >>> TrainConfig.from_argv(["--algo", "sac", "--env-kwargs", "object_set:test"]).env_kwargs
        {'object_set': 'test'}
        """
        parser = cls.parser()
        cfg = dataclass_from_args(cls, parser.parse_args(argv))
        if cfg.out_dir is not None:  # before the training, not after it
            writable_out(cfg.out_dir, "folder", parser)
        return cfg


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
    return read_env_block(Path(path) if path else hyperparams_file(algo), ENV_ID)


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


def set_quiet_logger(model) -> None:
    """Give the SB3 ``model`` a logger that writes nothing anywhere. Without a tensorboard
    folder, SB3's ``learn`` configures its default logger, whose folder defaults to a new,
    empty ``SB3-<date-time>`` folder in the system's temporary folder, one per call, never
    removed; a run without ``--out`` (and every fine-tuning run, which writes no tensorboard
    logs) would leave one behind each time. The values it records are the same.

    >>> from stable_baselines3 import PPO
    >>> import gymnasium as gym
    >>> model = PPO("MlpPolicy", gym.make("CartPole-v1"), n_steps=16, batch_size=16, n_epochs=1)
    >>> set_quiet_logger(model)
    >>> model.learn(16).logger.dir is None  # no folder: SB3's default would be a new one
    True
    """
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(folder=None, output_formats=[]))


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
    if out is None:  # no tensorboard folder: SB3 would make an empty one in /tmp instead
        set_quiet_logger(model)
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
        with atomic_write(path) as fh:  # a file object: SB3 writes it as is, adding no suffix
            model.save(fh)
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
        atomic_write_text(out / "config.yml", yaml.safe_dump(record, sort_keys=False))
    return TrainResult(model, path, seconds, hp)


def _parse_env_kwargs(items: list[str]) -> dict:
    """``["object_set:train", "finger_radius_m:0.005"]`` (or ``key=value``) -> dict; values
    are read as yaml (numbers, booleans, lists); ValueError for an entry that is not one."""
    try:
        return dict(_env_kwarg(item) for item in items or [])
    except argparse.ArgumentTypeError as exc:
        raise ValueError(str(exc)) from None


def main(argv: list[str] | None = None) -> TrainResult:
    cfg = TrainConfig.from_argv(argv)
    res = train(cfg)
    print(f"trained {cfg.algo} for {res.seconds:.1f} s; saved {res.model_path}")
    return res


if __name__ == "__main__":
    main()
