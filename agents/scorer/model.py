"""The cage-quality scorer: one image encoding, then a score for any number of finger triplets.

:class:`ScorerNet` predicts, for a height image and a finger triplet (env action frame), two
logits: the probability that the triplet is a complete cage of the true object under 1 mm
Gaussian finger error (its robust success, :mod:`analytic.robust`) and the probability that it
is a complete cage as placed (the env's success verdict).

Structure (one pass of the encoder per observation; the head is cheap per candidate):

- The image is cropped round its silhouette and rescaled (:func:`agents.supervised.crop.
  canonical_crop`, a fixed spatial transformer): crop centre ``c`` and half-size ``s`` in the
  action frame; a finger ``a`` has crop coordinates ``p = (a - c) / s``. ``log s`` (the
  object's size) is an input of the global code.
- A CoordConv encoder gives a feature map ``F`` (``2 width`` channels at a quarter of the crop
  resolution) and a global code ``g``.
- The head is a function of the **set** of fingers: per finger ``phi(p_i, F(p_i))``, per pair
  ``psi((p_i + p_j) / 2, |p_i - p_j|, F((p_i + p_j) / 2))`` (the gap between two fingers is
  where an object escapes), each summed and max-pooled, then ``rho`` with ``g``. Sums and maxima
  over fingers and over pairs do not depend on the fingers' order, so the score is invariant
  under the 6 relabellings exactly.

>>> import torch
>>> net = ScorerNet(width=8, embed=16)
>>> img = torch.zeros(2, 1, 64, 64); img[:, :, 24:40, 24:40] = 0.3
>>> enc = net.encode(img)
>>> cand = torch.rand(2, 5, 3, 2) * 2 - 1            # (B, M, 3, 2) action frame
>>> out = net.score(enc, cand)
>>> out.shape
torch.Size([2, 5, 2])
>>> bool(torch.allclose(out, net.score(enc, cand[:, :, [2, 0, 1]]), atol=1e-6))
True
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
from torch import nn

from ..networks import coord_channels, sample_map
from ..supervised.crop import canonical_crop

__all__ = ["Encoding", "PAIRS", "ScorerEnsemble", "ScorerNet", "load_scorer", "save_scorer"]

PAIRS = ((0, 1), (1, 2), (2, 0))


class Encoding(NamedTuple):
    """One pass of the encoder: ``fmap (B, C, h, w)``, global code ``g (B, E)``, crop centre
    ``c (B, 2)`` and half-size ``s (B,)`` (action frame)."""

    fmap: torch.Tensor
    g: torch.Tensor
    c: torch.Tensor
    s: torch.Tensor


def _mlp(sizes: list[int], last_relu: bool = True) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if last_relu or i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class ScorerNet(nn.Module):
    """Height images ``(B, 1, H, W)`` in [0, 1] and triplets ``(B, M, 3, 2)`` (action frame)
    -> logits ``(B, M, 2)``: ``[..., 0]`` robust success at 1 mm, ``[..., 1]`` complete cage."""

    def __init__(
        self, width: int = 24, embed: int = 64, crop_hw: tuple[int, int] = (64, 64)
    ) -> None:
        super().__init__()
        if width < 1 or embed < 1:
            raise ValueError("width and embed must be >= 1")
        w, e = int(width), int(embed)
        self.config = dict(width=w, embed=e, crop_hw=tuple(int(x) for x in crop_hw))
        self.local = nn.Sequential(
            nn.Conv2d(3, w, 3, padding=1),
            nn.ReLU(),
            nn.Conv2d(w, w, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(w, 2 * w, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(2 * w, 2 * w, 3, padding=1),
            nn.ReLU(),
        )
        self.glob = nn.Sequential(
            nn.Conv2d(2 * w, 2 * w, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(2 * w, 2 * w, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.AdaptiveAvgPool2d(4),
            nn.Flatten(),
        )
        self.g_fc = _mlp([2 * w * 16 + 1, e])
        c = 2 * w
        self.phi = _mlp([2 + c, e, e])
        self.psi = _mlp([3 + c, e, e])
        self.rho = _mlp([4 * e + e, 2 * e, 2], last_relu=False)

    @property
    def crop_hw(self) -> tuple[int, int]:
        """The size ``(h, w)`` of the crops that the encoder reads."""
        return tuple(self.config["crop_hw"])

    def encode(self, images: torch.Tensor, crop=None) -> Encoding:
        """Encoding of whole height images ``(B, 1, H, W)`` in [0, 1]. ``crop``: the
        ``(crops, c, s)`` that :func:`~agents.supervised.crop.canonical_crop` made of these
        images already (an actor's, shared), read when its crops are :attr:`crop_hw` in
        size; otherwise the crop is made here."""
        if crop is None or tuple(crop[0].shape[-2:]) != self.crop_hw:
            crop = canonical_crop(images, out_hw=self.crop_hw)
        return self.encode_crops(*crop)

    def encode_crops(self, crops: torch.Tensor, c: torch.Tensor, s: torch.Tensor) -> Encoding:
        """Encoding of crops ``(B, 1, h, w)`` already made (training augments them)."""
        fmap = self.local(coord_channels(crops))
        g = self.g_fc(torch.cat([self.glob(fmap), torch.log(s)[:, None]], dim=1))
        return Encoding(fmap, g, c, s)

    @staticmethod
    def to_crop(enc: Encoding, fingers: torch.Tensor) -> torch.Tensor:
        """Action-frame fingers ``(B, M, 3, 2)`` -> crop frame ``p = (a - c) / s``."""
        return (fingers - enc.c[:, None, None, :]) / enc.s[:, None, None, None]

    @staticmethod
    def from_crop(enc: Encoding, p: torch.Tensor) -> torch.Tensor:
        """Crop-frame fingers ``(B, M, 3, 2)`` -> action frame."""
        return enc.c[:, None, None, :] + enc.s[:, None, None, None] * p

    def score(self, enc: Encoding, fingers: torch.Tensor) -> torch.Tensor:
        """Logits ``(B, M, 2)`` of action-frame triplets ``(B, M, 3, 2)``."""
        return self.score_crop(enc, self.to_crop(enc, fingers))

    @staticmethod
    def sample_features(fmap: torch.Tensor, pts: torch.Tensor) -> torch.Tensor:
        """Bilinear samples ``(B, ..., C)`` of ``fmap (B, C, h, w)`` (aligned with the crop)
        at crop-frame points ``pts (B, ..., 2)`` (:func:`agents.networks.sample_map`)."""
        return sample_map(fmap, pts)

    def score_crop(self, enc: Encoding, p: torch.Tensor) -> torch.Tensor:
        """Logits ``(B, M, 2)`` of crop-frame triplets ``p (B, M, 3, 2)``."""
        b, m = p.shape[:2]
        mids = torch.stack([(p[:, :, i] + p[:, :, j]) * 0.5 for i, j in PAIRS], 2)
        gaps = torch.stack([(p[:, :, i] - p[:, :, j]).norm(dim=-1) for i, j in PAIRS], 2)
        feat = self.sample_features(enc.fmap, torch.cat([p, mids], 2))  # (B, M, 6, C)
        f1 = self.phi(torch.cat([p, feat[:, :, :3]], -1))  # (B, M, 3, E)
        f2 = self.psi(torch.cat([mids, gaps[..., None], feat[:, :, 3:]], -1))
        g = enc.g[:, None, :].expand(b, m, -1)
        z = torch.cat([f1.sum(2), f1.amax(2), f2.sum(2), f2.amax(2), g], -1)
        return self.rho(z)

    def forward(self, images: torch.Tensor, fingers: torch.Tensor) -> torch.Tensor:
        return self.score(self.encode(images), fingers)


class ScorerEnsemble(nn.Module):
    """Several :class:`ScorerNet` (e.g. the training seeds) scored as one, for the search:
    logits ``mean - kappa * std`` over the members (``kappa > 0``: pessimistic, a triplet
    that the members disagree on scores lower). The crop depends on the image only, so all
    members share it; :meth:`encode` keeps each member's feature map and code in lists.

    >>> nets = [ScorerNet(width=4, embed=8) for _ in range(2)]
    >>> ens = ScorerEnsemble(nets, kappa=1.0)
    >>> img = torch.zeros(1, 1, 64, 64); img[:, :, 24:40, 24:40] = 0.3
    >>> cand = torch.rand(1, 5, 3, 2) * 2 - 1
    >>> enc = ens.encode(img)
    >>> each = torch.stack([n.score(n.encode(img), cand) for n in nets])
    >>> ref = each.mean(0) - each.std(0, unbiased=False)
    >>> bool(torch.allclose(ens.score_crop(enc, ens.to_crop(enc, cand)), ref, atol=1e-6))
    True
    """

    to_crop = staticmethod(ScorerNet.to_crop)
    from_crop = staticmethod(ScorerNet.from_crop)

    def __init__(self, nets, kappa: float = 0.0) -> None:
        super().__init__()
        nets = [n if isinstance(n, ScorerNet) else load_scorer(n) for n in nets]
        if not nets:
            raise ValueError("a scorer ensemble needs at least one ScorerNet")
        if isinstance(kappa, bool) or not (
            isinstance(kappa, (int, float)) and math.isfinite(kappa)
        ):
            raise ValueError(f"kappa must be a finite number, got {kappa!r}")
        self.nets = nn.ModuleList(nets)
        self.kappa = float(kappa)

    def encode(self, images: torch.Tensor, crop=None) -> Encoding:
        """Each member's :meth:`ScorerNet.encode` (``crop`` as there)."""
        encs = [n.encode(images, crop) for n in self.nets]
        return Encoding([e.fmap for e in encs], [e.g for e in encs], encs[0].c, encs[0].s)

    def score_crop(self, enc: Encoding, p: torch.Tensor) -> torch.Tensor:
        each = torch.stack(
            [
                n.score_crop(Encoding(f, g, enc.c, enc.s), p)
                for n, f, g in zip(self.nets, enc.fmap, enc.g, strict=True)
            ]
        )
        return each.mean(0) - self.kappa * each.std(0, unbiased=False)


def save_scorer(net: ScorerNet, path, extra: dict | None = None):
    """Write a :class:`ScorerNet` checkpoint (:func:`agents.checkpoints.save_checkpoint`)."""
    from ..checkpoints import save_checkpoint

    return save_checkpoint(net, path, extra)


def load_scorer(path) -> ScorerNet:
    """Inverse of :func:`save_scorer`; a ``ValueError`` naming the file on any bad file.

    >>> load_scorer("no/such/scorer.pt")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: no cage scorer at no/such/scorer.pt; train one with ...
    """
    from ..checkpoints import load_checkpoint

    return load_checkpoint(
        path,
        ScorerNet,
        what="cage scorer",
        writer="agents.scorer.model.save_scorer",
        hint="train one with `python -m agents.scorer.train`",
    )
