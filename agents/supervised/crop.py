"""Object-centred crops: translation and scale taken out before the network sees the image.

A fixed, non-learned spatial transformer: the pixels higher than ``threshold_m`` above the table
give the object's centre ``c`` and radius ``e`` (action frame, [-1, 1]); the crop is the square
``c +- s`` with ``s = pad * e + margin`` (the fingers sit within ``e`` plus a finger radius),
resampled to the input size. Labels and predictions live in the crop frame: ``a = c + s * p``.
It costs a few tens of microseconds and no perception, planning or evaluator call.

>>> import torch
>>> img = torch.zeros(1, 1, 64, 64)
>>> img[0, 0, 24:40, 32:48] = 0.3  # a square right of the centre
>>> crops, c, s = canonical_crop(img)
>>> [round(v, 3) for v in c[0].tolist()], crops.shape
([0.25, 0.0], torch.Size([1, 1, 64, 64]))
>>> bool(torch.allclose(from_crop(to_crop(torch.zeros(1, 3, 2), c, s), c, s), torch.zeros(1, 3, 2)))
True
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

__all__ = ["canonical_crop", "from_crop", "to_crop"]

THRESHOLD_LEVELS = 16  # uint8 levels (0.5 mm each: 8 mm) above which a pixel is object
PAD = 1.15  # crop half-size in object radii ...
MARGIN = 0.1  # ... plus this (action units; 1 pixel is 2 / 64)


def canonical_crop(
    images: torch.Tensor,
    threshold: float = THRESHOLD_LEVELS / 255.0,
    pad: float = PAD,
    margin: float = MARGIN,
    out_hw: tuple[int, int] | None = None,
):
    """Crops ``(B, 1, h, w)``, centres ``(B, 2)`` and half-sizes ``(B,)`` (action frame) of
    height images ``(B, 1, H, W)`` scaled to [0, 1]. An empty image gives the whole view."""
    b, _, h, w = images.shape
    out_hw = (h, w) if out_hw is None else out_hw
    xs = (torch.arange(w, dtype=images.dtype, device=images.device) + 0.5) * (2.0 / w) - 1.0
    ys = 1.0 - (torch.arange(h, dtype=images.dtype, device=images.device) + 0.5) * (2.0 / h)
    m = (images[:, 0] > threshold).to(images.dtype)  # (B, H, W)
    n = m.sum(dim=(1, 2)).clamp_min(1.0)
    cx = (m * xs.view(1, 1, w)).sum(dim=(1, 2)) / n
    cy = (m * ys.view(1, h, 1)).sum(dim=(1, 2)) / n
    d2 = (xs.view(1, 1, w) - cx.view(b, 1, 1)) ** 2 + (ys.view(1, h, 1) - cy.view(b, 1, 1)) ** 2
    ext = torch.sqrt((d2 * m).amax(dim=(1, 2))) + 1.0 / w  # to the pixel's outer edge
    empty = m.sum(dim=(1, 2)) == 0
    s = torch.where(empty, torch.ones_like(ext), pad * ext + margin)
    c = torch.stack([cx, cy], dim=1) * (~empty)[:, None]
    zero = torch.zeros_like(s)
    theta = torch.stack(
        [torch.stack([s, zero, c[:, 0]], 1), torch.stack([zero, s, -c[:, 1]], 1)], 1
    )  # (B, 2, 3); image y is down
    grid = F.affine_grid(theta, (b, 1, *out_hw), align_corners=False)
    crops = F.grid_sample(images, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    return crops, c, s


def to_crop(fingers: torch.Tensor, c: torch.Tensor, s: torch.Tensor) -> torch.Tensor:
    """Action-frame fingers ``(B, 3, 2)`` -> crop frame."""
    return (fingers - c[:, None, :]) / s[:, None, None]


def from_crop(p: torch.Tensor, c: torch.Tensor, s: torch.Tensor) -> torch.Tensor:
    """Crop-frame fingers ``(B, 3, 2)`` -> action frame."""
    return c[:, None, :] + s[:, None, None] * p
