""":class:`ClearedActorAgent`: the distilled actor's placement, pushed clear of the perceived
outline.

A diagnostic of the actor's precision, not the one-pass actor itself. A third or more of the
actor's placements put a finger inside the object, mostly by less than a pixel of its 64 x 64
image (``agents/README.md``). This agent keeps the actor's choice and moves only the fingers
closer than ``clearance_m`` to the outline perceived from the depth view (the depth oracle's
perception, :meth:`agents.oracle.OracleAgent.segment`) out to that distance, along the outward
normal of the outline's dilated edge (:func:`analytic.robust_search.push_clear`); fingers
already clear stay where they are. Unlike the actor's inflation
(:data:`agents.scorer.actor.ACTOR_INFLATE`), which moves every finger outward, it leaves a
placement that is clear of the outline as it was.

It never sees the true object. With no outline perceived it returns the actor's placement as it
is (with a note); with no object in the image, :data:`agents.base.FALLBACK_ACTION`.

>>> import numpy as np
>>> from agents.supervised.model import PlacementNet
>>> agent = ClearedActorAgent(PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True))
>>> agent.obs_mode, agent.clearance_m
('depth_m', 0.002)
>>> ClearedActorAgent(PlacementNet(width=4, features_dim=8), clearance_m=-1.0)
Traceback (most recent call last):
...
ValueError: clearance_m must be a finite number of metres in [0, 0.02], got -1.0
"""

from __future__ import annotations

import numpy as np
import torch

from analytic.checks import is_finite_real
from analytic.frames import actions_to_world, world_to_action

from ..base import FALLBACK_ACTION, Agent, Decision
from ..frames import DEFAULT_HEIGHT_RANGE_M, camera_from_info, check_view, observation_uint8
from ..supervised.policy import SupervisedAgent
from .proposals import silhouette

__all__ = ["CLEARANCE_M", "ClearedActorAgent"]

#: (metres) the clearance of ``experiments.compare``'s row, chosen on the two validation sets
#: (``python -m experiments.tune_actor``, ``results/tune_actor.md``), never on the test set.
CLEARANCE_M = 0.002


class ClearedActorAgent(Agent):
    """The actor (a crop :class:`~agents.supervised.model.PlacementNet` or the path of one, run
    as :class:`~agents.supervised.policy.SupervisedAgent` runs it, uninflated), then every
    finger closer than ``clearance_m`` (metres) to the perceived outline pushed out to it.
    ``perception_kwargs`` go to :func:`analytic.perception.segment_objects`."""

    name = "distilled actor + outline clearance"
    obs_mode = "depth_m"

    def __init__(
        self, actor, *, clearance_m: float = CLEARANCE_M, perception_kwargs: dict | None = None
    ) -> None:
        super().__init__()
        from ..oracle import OracleAgent

        c = clearance_m
        if not (is_finite_real(c) and 0.0 <= c <= 0.02):  # numpy numbers too
            raise ValueError(
                f"clearance_m must be a finite number of metres in [0, 0.02], got {c!r}"
            )
        self.clearance_m = float(c)
        self.actor = SupervisedAgent(actor, inflate=0.0)
        self._perception = OracleAgent(perception_kwargs=perception_kwargs)

    @torch.inference_mode()
    def act(self, observation, info: dict) -> np.ndarray:
        from analytic.robust_search import push_clear

        check_view(observation, info)  # one image of the info's camera, uint8 or metres
        hr = tuple(info.get("height_range_m", DEFAULT_HEIGHT_RANGE_M))
        img = observation_uint8(observation, info, hr)
        if silhouette(img).empty:
            self.last_decision = Decision(note="no object seen in the image: fallback action")
            return FALLBACK_ACTION.copy()
        action = self.actor.act(img, info)  # (6,) action frame
        try:
            seg, shape = self._perception.perceived_shape(observation, info)
        except ValueError as err:  # nothing above the table, or no usable outline
            self.last_decision = Decision(note=f"no outline to clear ({err}): the actor's own")
            return action
        cam = camera_from_info(info)
        world = actions_to_world(action[None], cam, clip=True)  # (1, 3, 2) metres
        pushed = push_clear(shape, world, self.clearance_m)[0]  # (3, 2) metres
        moved = int((np.linalg.norm(pushed - world[0], axis=-1) > 1e-9).sum())
        self.last_decision = Decision(
            pushed, seg.boundary, f"{moved} finger(s) pushed {self.clearance_m * 1e3:g} mm clear"
        )
        return np.clip(world_to_action(pushed, cam), -1.0, 1.0).astype(np.float32)
