""":class:`SB3Agent`: a trained stable-baselines3 policy behind the shared ``act`` interface.

>>> from agents.rl_policy import SB3Agent
>>> SB3Agent.load("no/such/model.zip")
Traceback (most recent call last):
...
ValueError: no SB3 model at no/such/model.zip; train one with `python -m agents.train`
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .base import Agent

__all__ = ["SB3Agent"]

_EXPECTED = "expected the model.zip that `python -m agents.train` writes (PPO or SAC)"


class SB3Agent(Agent):
    """Deterministic actions of an SB3 ``model`` (PPO or SAC) on the env's observation."""

    def __init__(self, model, name: str | None = None) -> None:
        super().__init__()
        import torch

        torch.set_num_threads(1)
        self.model = model
        self.name = name or type(model).__name__.lower()

    @classmethod
    def load(cls, path, *, device: str = "cpu", name: str | None = None) -> SB3Agent:
        """Load ``model.zip`` (its algorithm is read from the sibling ``config.yml``, or else
        from the hyperparameters the zip records: :func:`_algo_in_zip`)."""
        p = Path(path)
        if not p.exists():
            raise ValueError(f"no SB3 model at {path}; train one with `python -m agents.train`")
        if p.is_dir():
            raise ValueError(
                f"{p} is a directory, not an SB3 model: {_EXPECTED}"
                + (f" (did you mean {p / 'model.zip'}?)" if (p / "model.zip").is_file() else "")
            )
        if p.stat().st_size == 0:
            raise ValueError(f"{p} is empty, not an SB3 model: {_EXPECTED}")
        from stable_baselines3 import PPO, SAC

        algo = None
        cfg = p.parent / "config.yml"
        if cfg.is_file():
            import yaml

            try:
                with open(cfg) as fh:
                    doc = yaml.safe_load(fh) or {}
            except (OSError, yaml.YAMLError) as exc:
                raise ValueError(
                    f"{cfg} (the training record beside {p.name}) is not readable yaml: {exc}"
                ) from exc
            algo = doc.get("algo") if isinstance(doc, dict) else None
        if algo is None:  # no training record, or one that does not say
            algo = _algo_in_zip(p)
        if algo not in ("ppo", "sac"):
            raise ValueError(f"{cfg} names algo {algo!r}; expected 'ppo' or 'sac'")
        try:
            model = (SAC if algo == "sac" else PPO).load(p, device=device)
        except Exception as exc:  # SB3 raises ValueError, AssertionError, KeyError, ...
            raise ValueError(
                f"{p} is not a readable SB3 {algo.upper()} model "
                f"({type(exc).__name__}: {exc}): {_EXPECTED}"
            ) from exc
        return cls(model, name or algo)

    def act(self, observation, info: dict) -> np.ndarray:
        """The policy's deterministic action on the env's uint8 observation ``(H, W, 1)`` (or
        ``(H, W)``); a ``ValueError`` for another dtype (SB3 scales images by 1/255 itself,
        so heights already in [0, 1] would all read as 0)."""
        obs = np.asarray(observation)
        if obs.dtype != np.uint8:
            raise ValueError(
                f"SB3Agent needs the env's uint8 observation (obs_mode='uint8'), got {obs.dtype}"
            )
        obs = obs[..., None] if obs.ndim == 2 else obs
        action, _ = self.model.predict(obs, deterministic=True)
        return np.clip(np.asarray(action, dtype=np.float32).reshape(6), -1.0, 1.0)


def _algo_in_zip(path: Path) -> str:
    """``"ppo"`` or ``"sac"``: the algorithm whose hyperparameters an SB3 ``model.zip``
    records (PPO's ``clip_range``, SAC's ``tau``); ``ValueError`` when it records neither, or
    is not a zip with SB3's ``data`` entry."""
    import json
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise ValueError(
            f"{path} is not a readable SB3 model ({type(exc).__name__}: {exc}): {_EXPECTED}"
        ) from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not a readable SB3 model (no data mapping): {_EXPECTED}")
    if "clip_range" in data:
        return "ppo"
    if "tau" in data:
        return "sac"
    raise ValueError(f"{path} records neither PPO's nor SAC's hyperparameters: {_EXPECTED}")
