""":class:`CheckedActorAgent`: the distilled actor's hypotheses, chosen by the outline check.

A diagnostic beside the one-pass actor, not the actor itself: it perceives. The actor proposes
its ``K`` hypotheses on each of ``views`` dihedral views of its crop in one batched pass
(:meth:`~agents.supervised.model.PlacementNet.views_all`, 32 on the default 4 views); the
checked agents' outline check chooses among them on the outline that the depth oracle's
perception sees (:func:`agents.scorer.checked.judge_outline`: robust success at 2 mm on 16
draws, then :func:`~agents.scorer.checked.check_pick`: ties to the larger perceived Exp. (5)
margin, then to the actor's own probability). No scorer, no search and no refinement: the
action is one of the actor's hypotheses, as played.

On the 500 test episodes it cages 75.0%, 76.8% and 73.6% on 4 views (the three seeds, mean
75.1%; ``experiments.compare``'s row ``distilled actor, 4 dihedral views + outline check``,
``results/compare.md``), against the actors' own choices' 61.0%, and 69.7% on one view
(``python -m experiments.best_of_hypotheses --actor models/actor/seed0.pt --actor
models/actor/seed1.pt --actor models/actor/seed2.pt --views 4 --check``,
``results/best_of_hypotheses_checked.md``, whose choice is this agent's). In one run of
``python -m experiments.bench_agents --out results/bench_checked_actor`` it took 7.0 ms a
decision on 4 views and 5.2 ms on one, where the refined agent took 18.9 ms and the actor
alone 0.6 ms (a slower hour than ``results/bench_agents.md``'s).

It never sees the true object. With no outline perceived it plays the actor's own choice (with
a note); with no object in the image, :data:`agents.base.FALLBACK_ACTION`.

>>> import numpy as np
>>> from agents.supervised.model import PlacementNet
>>> agent = CheckedActorAgent(PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True))
>>> agent.obs_mode, agent.views
('depth_m', 4)
>>> CheckedActorAgent(PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True), views=9)
Traceback (most recent call last):
...
ValueError: views must be an int in 1..8, above 1 only on a crop net with hypotheses; ...
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from analytic.checks import check_count, check_metres

from ..base import FALLBACK_ACTION, Agent, Decision
from ..frames import DEFAULT_HEIGHT_RANGE_M, check_view, observation_uint8, with_camera
from .actor import ACTOR_VIEWS, hypotheses_actor
from .cem import image_tensor
from .checked import CHECK_SAMPLES, CHECK_SIGMA_M, NoOutlineError, check_pick, judge_outline
from .proposals import silhouette

__all__ = ["CheckedActorAgent", "Choice"]


class Choice(NamedTuple):
    """:meth:`CheckedActorAgent.choose`'s outcome: the chosen hypothesis's ``index``, the
    actor's own choice ``own`` (its largest logit), and whether no outline was perceived
    (``no_outline``: then ``index == own``)."""

    index: int
    own: int
    no_outline: bool


class CheckedActorAgent(Agent):
    """The actor (a crop :class:`~agents.supervised.model.PlacementNet` with several
    hypotheses, or the path of one, run uninflated as
    :class:`~agents.supervised.policy.SupervisedAgent` runs it) on ``views`` dihedral views,
    its hypotheses chosen by the outline check at ``sigma_m`` (metres) on ``samples`` draws.
    ``perception_kwargs`` go to :func:`analytic.perception.segment_objects`; ``perception``
    is the :class:`~agents.oracle.OracleAgent` whose perception the check reads."""

    name = "distilled actor + outline check"
    obs_mode = "depth_m"

    def __init__(
        self,
        actor,
        *,
        views: int = ACTOR_VIEWS,
        sigma_m: float = CHECK_SIGMA_M,
        samples: int = CHECK_SAMPLES,
        perception_kwargs: dict | None = None,
    ) -> None:
        super().__init__()
        from ..oracle import OracleAgent

        self.net = hypotheses_actor(actor)  # loaded and checked (one CPU thread)
        self.views = self.net.check_views(views)
        self.sigma_m = check_metres("sigma_m", sigma_m, positive=True)
        self.samples = check_count("samples", samples, 1)
        self.perception = OracleAgent(perception_kwargs=perception_kwargs)
        if views != 1:
            self.name = f"distilled actor, {views} dihedral views + outline check"

    @torch.inference_mode()
    def hypotheses(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The actor's hypotheses of the uint8 height image ``image (H, W)``: actions
        ``(views K, 6)`` (action frame, clipped to [-1, 1]; view-major) and their
        probabilities ``(views K,)`` (a softmax over all their logits, whose largest is the
        actor's own choice, as ``SupervisedAgent(views=views)`` chooses)."""
        img = np.asarray(image)
        if img.dtype != np.uint8 or img.ndim != 2:
            raise ValueError(
                f"image must be the (H, W) uint8 height image, got dtype {img.dtype} and shape "
                f"{img.shape}"
            )
        hyp, logits = self.net.place_all_logits(image_tensor(img), self.views)  # (1, V K, 3, 2)
        return hyp[0].reshape(-1, 6).numpy(), torch.softmax(logits[0], 0).numpy()

    def choose(self, actions: np.ndarray, prob: np.ndarray, observation, info: dict) -> Choice:
        """The check's choice among ``actions (K, 6)`` (action frame) whose probabilities are
        ``prob (K,)``, on the outline perceived in ``observation`` (either ``obs_mode``;
        perception reads a uint8 one's dropouts as table) with ``info``'s camera."""
        p = np.asarray(prob, dtype=np.float64)
        if p.shape != (len(np.asarray(actions)),) or not np.isfinite(p).all():
            raise ValueError(
                f"prob must be {len(np.asarray(actions))} finite numbers, one per action, got "
                f"shape {p.shape}"
            )
        own = int(np.argmax(p))
        try:
            j = judge_outline(
                self.perception,
                actions,
                observation,
                info,
                sigma_m=self.sigma_m,
                samples=self.samples,
            )
        except NoOutlineError:
            return Choice(own, own, True)
        return Choice(check_pick(j.robust, j.margin, p), own, False)

    def act(self, observation, info: dict) -> np.ndarray:
        """The check's choice; :data:`agents.base.FALLBACK_ACTION` (and a note) when the image
        shows no object. An observation that is not one image of the info's camera, or an
        info without a camera, is a ``ValueError`` (:func:`agents.frames.check_view`)."""
        check_view(observation, info)
        info = with_camera(info)  # built once: the image's encoding and the check read it
        hr = tuple(info.get("height_range_m", DEFAULT_HEIGHT_RANGE_M))
        img = observation_uint8(observation, info, hr)
        if silhouette(img).empty:
            self.last_decision = Decision(note="no object seen in the image: fallback action")
            return FALLBACK_ACTION.copy()
        actions, prob = self.hypotheses(img)
        ch = self.choose(actions, prob, observation, info)
        if ch.no_outline:
            note = "no outline perceived: the actor's own choice"
        else:
            note = f"hypothesis {ch.index + 1} of {len(actions)} (the actor's own: {ch.own + 1})"
        self.last_decision = Decision(note=note)
        return actions[ch.index].astype(np.float32)
