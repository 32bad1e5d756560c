"""Where the agents' files live, defined once: the repository checkout and the packaged
hyperparameter folder.

- :data:`ROOT`: the checkout that holds ``agents/``; training commands write their runs under
  ``ROOT / "runs"`` and the committed models are under ``ROOT / "models"``.
- :data:`HYPERPARAMS`: ``agents/hyperparams``, the rl-zoo-style yaml recipes.

>>> (HYPERPARAMS / "actor.yml").is_file(), HYPERPARAMS.parent.name
(True, 'agents')
"""

from pathlib import Path

__all__ = ["HYPERPARAMS", "ROOT"]

ROOT = Path(__file__).resolve().parents[1]
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"
