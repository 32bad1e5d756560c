""":class:`ScorerChosenActorAgent`: the distilled actor's hypotheses, with the scorer choosing.

The distilled actor proposes ``K`` hypotheses in one pass and picks one by its own logits, a
choice learnt from the scorer. Scored on the true object, the best of its hypotheses cages far
more often than its own choice (``experiments.best_of_hypotheses``). This agent keeps the
actor's hypotheses and lets the scorer itself choose: the scorer encodes the image once
and scores the ``K`` triplets (its robust-success logit), and the best-scored hypothesis is the
action. With ``choice="both"`` the score is the sum of the scorer's log-probability of robust
success and the actor's own log-probability of that hypothesis (a log-softmax over its logits).

Two network passes, no perception and no search. An image with no object gives the actor's
placement for the whole view, as :class:`~agents.supervised.policy.SupervisedAgent` does.

>>> import numpy as np
>>> from agents.scorer.model import ScorerNet
>>> from agents.supervised.model import PlacementNet
>>> actor = PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True, refine=2)
>>> agent = ScorerChosenActorAgent(actor, ScorerNet(width=4, embed=8))
>>> obs = np.zeros((64, 64, 1), np.uint8); obs[24:40, 20:44] = 120
>>> a = agent.act(obs, {})
>>> a.shape, a.dtype, bool(np.all(np.abs(a) <= 1))
((6,), dtype('float32'), True)
>>> agent.last_decision.note.startswith("hypothesis ")
True
>>> ScorerChosenActorAgent(actor, ScorerNet(width=4, embed=8), choice="max")
Traceback (most recent call last):
...
ValueError: choice must be one of ('scorer', 'both'), got 'max'
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from ..base import Agent, Decision
from ..supervised.crop import canonical_crop
from .actor import hypotheses_actor
from .cem import height_image, image_tensor
from .model import ScorerEnsemble, ScorerNet, load_scorer

__all__ = ["CHOICES", "ScorerChosenActorAgent"]

#: How the hypothesis is chosen: the scorer's robust logit, or it plus the actor's own choice.
CHOICES = ("scorer", "both")


class ScorerChosenActorAgent(Agent):
    """A crop :class:`~agents.supervised.model.PlacementNet` with several hypotheses (or the
    path of one) proposes; a :class:`~agents.scorer.model.ScorerNet` (or ensemble, or path)
    chooses. ``choice``: one of :data:`CHOICES`."""

    name = "distilled actor + scorer's choice"

    def __init__(self, actor, scorer, *, choice: str = "scorer") -> None:
        super().__init__()
        if choice not in CHOICES:
            raise ValueError(f"choice must be one of {CHOICES}, got {choice!r}")
        self.choice = choice
        self.actor = hypotheses_actor(actor)  # loaded and checked (one CPU thread)
        if not isinstance(scorer, (ScorerNet, ScorerEnsemble)):
            scorer = load_scorer(scorer)
        self.scorer = scorer.eval()
        if choice == "both":
            self.name = "distilled actor + scorer's and own choice"

    @torch.inference_mode()
    def act(self, observation, info: dict) -> np.ndarray:
        img = height_image(observation, "ScorerChosenActorAgent")
        x = image_tensor(img)
        crops, c, s = canonical_crop(x)  # the actor's crop: the image's own size
        hyp, logits = self.actor.place_all_logits(x, crop=(crops, c, s))  # (1, K, 3, 2) action
        k = hyp.shape[1]
        net = self.scorer
        enc = net.encode(x, (crops, c, s))  # the actor's crop, read where the sizes agree
        score = net.score_crop(enc, net.to_crop(enc, hyp))[0, :, 0]  # (K,) robust logits
        if self.choice == "both":
            score = F.logsigmoid(score) + F.log_softmax(logits[0], dim=0)
        i = int(score.argmax())
        self.last_decision = Decision(note=f"hypothesis {i} of {k}, score {float(score[i]):.2f}")
        return hyp[0, i].reshape(6).numpy().astype(np.float32)
