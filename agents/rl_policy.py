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
        """Load ``model.zip`` (its algorithm is read from the sibling ``config.yml``, or
        guessed from the path)."""
        p = Path(path)
        if not p.exists():
            raise ValueError(f"no SB3 model at {path}; train one with `python -m agents.train`")
        from stable_baselines3 import PPO, SAC

        algo = "sac" if "sac" in str(p).lower() else "ppo"
        cfg = p.parent / "config.yml"
        if cfg.exists():
            import yaml

            with open(cfg) as fh:
                algo = (yaml.safe_load(fh) or {}).get("algo", algo)
        model = (SAC if algo == "sac" else PPO).load(p, device=device)
        return cls(model, name or algo)

    def act(self, observation, info: dict) -> np.ndarray:
        action, _ = self.model.predict(np.asarray(observation), deterministic=True)
        return np.clip(np.asarray(action, dtype=np.float32).reshape(6), -1.0, 1.0)
