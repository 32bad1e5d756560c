"""A placement policy learned from the privileged oracle (Dex-Net 2.0 style analytic labels).

- :mod:`agents.supervised.dataset`: height images with the privileged oracle's fingers in
  action coordinates (``python -m agents.supervised.dataset``);
- :mod:`agents.supervised.model`: the CNN, the permutation-invariant loss and the symmetries;
- :mod:`agents.supervised.train`: the training script (``python -m agents.supervised.train``);
- :mod:`agents.supervised.policy`: :class:`SupervisedAgent`, the ``act`` wrapper.
"""

from .model import PlacementNet, set_loss
from .policy import SupervisedAgent

__all__ = ["PlacementNet", "SupervisedAgent", "set_loss"]
