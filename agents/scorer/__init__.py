"""Learned caging by scoring: a cage-quality scorer searched by CEM, and a one-pass actor.

- :mod:`~agents.scorer.labels`: labelled candidate placements (evaluator on the true object);
- :mod:`~agents.scorer.model`: :class:`ScorerNet`, one image encoding, a score per triplet;
- :mod:`~agents.scorer.cem`: :class:`ScorerCEMAgent`, cross-entropy search on the scorer;
- :mod:`~agents.scorer.actor`: the distilled one-pass actor and :class:`ActorAgent`;
- :mod:`~agents.scorer.train`: the training recipes (``python -m agents.scorer.train``).
"""

from .model import Encoding, ScorerNet

__all__ = ["Encoding", "ScorerNet"]
