""":class:`HypothesisChooser`: a learned judge of a multiple-hypothesis net's own placements.

A :class:`~agents.supervised.model.PlacementNet` with several hypotheses picks one by its
logits, which come from the trunk's features alone. Whether a placement cages depends on
detail those features blur: a finger a pixel inside the object makes it invalid, a finger a
little too far out leaves a gap. The chooser looks at each hypothesis as it is:

- **per finger**: the crop's heights on a ``(2 radius + 1)^2`` grid of 1-pixel spacing round
  the finger (as the :class:`~agents.supervised.model.FingerRefiner` samples them), the
  finger's position (crop frame), its distances to the other two fingers (sorted) and the log
  of the crop's half-size (which sets how many crop units a millimetre is); one MLP embeds
  every finger;
- **per hypothesis**: the mean and the largest of its three fingers' embeddings (so the
  score does not depend on the fingers' order), with the image's trunk features (unless
  ``context=False``: the crop's log half-size alone), through an
  MLP to one number, added to the net's own logit of that hypothesis: the chooser learns a
  correction of the net's judgement, not a judgement from nothing.

It is trained on the frozen net's own (refined) hypotheses, labelled by the evaluator on the
true object (:mod:`agents.scorer.choice`), and then replaces the net's logits
(``PlacementNet(choose=radius)``).

>>> import torch
>>> ch = HypothesisChooser(radius=3, features_dim=16)
>>> crops, scale = torch.zeros(2, 1, 64, 64), torch.ones(2)
>>> f = torch.rand(2, 4, 3, 2) * 2 - 1                 # (B, K, 3, 2) crop frame
>>> feats, own = torch.zeros(2, 16), torch.zeros(2, 4)
>>> ch(crops, f, scale, feats, own).shape                # one logit per hypothesis
torch.Size([2, 4])
>>> bool(torch.allclose(ch(crops, f, scale, feats, own),
...                     ch(crops, f[:, :, [2, 0, 1]], scale, feats, own), atol=1e-6))
True
"""

from __future__ import annotations

import torch
from torch import nn

from ..networks import pixel_offsets, sample_map

__all__ = ["HypothesisChooser"]


class HypothesisChooser(nn.Module):
    """``(crops (B, 1, H, W), fingers (B, K, 3, 2) crop frame, scale (B,), features (B, F),
    own (B, K))`` -> logits ``(B, K)``, the net's own logits ``own`` plus the chooser's
    correction, invariant under relabelling each hypothesis's fingers."""

    def __init__(
        self,
        radius: int,
        features_dim: int,
        image_hw: tuple[int, int] = (64, 64),
        hidden: int = 64,
        context: bool = True,
    ) -> None:
        super().__init__()
        if isinstance(radius, bool) or not isinstance(radius, int) or radius < 1:
            raise ValueError(f"radius must be an int >= 1 (pixels), got {radius!r}")
        if isinstance(features_dim, bool) or not isinstance(features_dim, int) or features_dim < 1:
            raise ValueError(f"features_dim must be an int >= 1, got {features_dim!r}")
        if not isinstance(context, bool):
            raise ValueError(f"context must be True or False, got {context!r}")
        self.radius = int(radius)
        self.register_buffer("offsets", pixel_offsets(radius, image_hw))
        n = len(self.offsets) + 5  # heights, position (2), two distances, log scale
        self.finger = nn.Sequential(
            nn.Linear(n, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU()
        )
        # context=False: the hypotheses are judged without the trunk's features of the image
        # (its log scale alone), from what is round their fingers
        self.uses_features = bool(context)
        n_ctx = (features_dim if context else 0) + 1
        self.context = nn.Sequential(nn.Linear(n_ctx, hidden), nn.ReLU())
        self.out = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def inputs(self, crops: torch.Tensor, fingers: torch.Tensor, scale: torch.Tensor):
        """Every finger's input ``(B, K, 3, (2 radius + 1)^2 + 5)``: its heights, position,
        sorted distances to the other two fingers (crop units) and ``log scale``."""
        b, k = fingers.shape[:2]
        patch = sample_map(crops, fingers[..., None, :] + self.offsets)[..., 0]  # (B, K, 3, P)
        d = (fingers[..., :, None, :] - fingers[..., None, :, :]).norm(dim=-1)  # (B, K, 3, 3)
        # each finger's distances to the other two (the diagonal's zero dropped), sorted
        others = d.sort(dim=-1).values[..., 1:]
        logs = torch.log(scale).view(b, 1, 1, 1).expand(b, k, 3, 1)
        return torch.cat([patch, fingers, others, logs], -1)

    def score(
        self,
        inputs: torch.Tensor,
        features: torch.Tensor,
        scale: torch.Tensor,
        own: torch.Tensor,
    ) -> torch.Tensor:
        """Logits ``(B, K)`` from :meth:`inputs` ``(B, K, 3, D)``, the trunk's ``features (B,
        F)`` (unused without context), the crops' half-sizes ``scale (B,)`` and the net's own
        logits ``own (B, K)``."""
        e = self.finger(inputs)  # (B, K, 3, hidden)
        pooled = torch.cat([e.mean(2), e.amax(2)], -1)  # (B, K, 2 hidden)
        logs = torch.log(scale)[:, None]
        ctx = self.context(torch.cat([features, logs], -1) if self.uses_features else logs)
        ctx = ctx[:, None].expand(-1, pooled.shape[1], -1)
        return own + self.out(torch.cat([pooled, ctx], -1))[..., 0]

    def forward(
        self,
        crops: torch.Tensor,
        fingers: torch.Tensor,
        scale: torch.Tensor,
        features: torch.Tensor,
        own: torch.Tensor,
    ) -> torch.Tensor:
        """``crops (B, 1, H, W)``, ``fingers (B, K, 3, 2)`` crop frame, ``scale (B,)``,
        ``features (B, F)``, ``own (B, K)`` -> logits ``(B, K)``."""
        return self.score(self.inputs(crops, fingers, scale), features, scale, own)
