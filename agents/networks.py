"""Small CNNs over the 64 x 64 height image: an SB3 features extractor and its torch trunk.

Both add two coordinate channels (CoordConv: the pixel's ``x, y`` in [-1, 1], the action's
frame), since the policy must output positions in the image. Inputs are uint8 heights scaled
to [0, 1] (SB3 does the scaling for its policies; :class:`ConvTrunk` expects floats).

>>> import torch
>>> trunk = ConvTrunk(in_channels=1, features_dim=64)
>>> trunk(torch.zeros(2, 1, 64, 64)).shape
torch.Size([2, 64])
"""

from __future__ import annotations

import torch
from torch import nn

__all__ = [
    "ConvTrunk",
    "SmallCNN",
    "coord_channels",
    "pixel_offsets",
    "resolve_device",
    "sample_map",
]


def resolve_device(name) -> torch.device:
    """The torch device that ``name`` means: ``"auto"`` is CUDA when available, else the CPU;
    else ``torch.device(name)``. A ``ValueError`` saying what is allowed for a name torch
    does not know, and for CUDA on a machine without it.

    >>> resolve_device("cpu")
    device(type='cpu')
    >>> resolve_device("gpu")
    Traceback (most recent call last):
    ...
    ValueError: device must be 'auto' or a torch device ('cpu', 'cuda', 'cuda:1', ...), got 'gpu'
    """
    if isinstance(name, torch.device):
        dev = name
    elif name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    else:
        try:
            dev = torch.device(name)
        except (RuntimeError, TypeError, ValueError):
            raise ValueError(
                "device must be 'auto' or a torch device ('cpu', 'cuda', 'cuda:1', ...), got "
                f"{name!r}"
            ) from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device {name!r}: CUDA is not available here; use 'auto' or 'cpu'")
    if dev.type == "cuda" and dev.index is not None and dev.index >= torch.cuda.device_count():
        raise ValueError(
            f"device {name!r}: this machine has {torch.cuda.device_count()} CUDA device(s)"
        )
    return dev


def coord_channels(x: torch.Tensor) -> torch.Tensor:
    """``x`` (B, C, H, W) with two channels appended: column ``x`` (+1 right) and row ``y``
    (+1 up) of each pixel centre in [-1, 1], the env's action frame."""
    b, _, h, w = x.shape
    xs = (torch.arange(w, device=x.device, dtype=x.dtype) + 0.5) * (2.0 / w) - 1.0
    ys = 1.0 - (torch.arange(h, device=x.device, dtype=x.dtype) + 0.5) * (2.0 / h)
    gx = xs.view(1, 1, 1, w).expand(b, 1, h, w)
    gy = ys.view(1, 1, h, 1).expand(b, 1, h, w)
    return torch.cat([x, gx, gy], dim=1)


def sample_map(fmap: torch.Tensor, pts: torch.Tensor) -> torch.Tensor:
    """Bilinear samples ``(B, ..., C)`` of a map ``fmap (B, C, h, w)`` (covering [-1, 1]^2)
    at points ``pts (B, ..., 2)`` of its frame (``x`` right, ``y`` up, as
    :func:`coord_channels`; zero outside).

    >>> m = torch.arange(4.0).view(1, 1, 2, 2)  # rows top to bottom: [[0, 1], [2, 3]]
    >>> sample_map(m, torch.tensor([[[-0.5, 0.5], [0.5, -0.5]]]))[0, :, 0].tolist()
    [0.0, 3.0]
    """
    b, c = fmap.shape[:2]
    lead = pts.shape[1:-1]
    grid = torch.stack([pts[..., 0], -pts[..., 1]], -1).reshape(b, -1, 1, 2)
    feat = nn.functional.grid_sample(
        fmap, grid, mode="bilinear", padding_mode="zeros", align_corners=False
    )  # (B, C, P, 1)
    return feat[..., 0].permute(0, 2, 1).reshape(b, *lead, c)


def pixel_offsets(radius: int, image_hw: tuple[int, int] = (64, 64)) -> torch.Tensor:
    """The ``(2 radius + 1)^2`` offsets ``(P, 2)`` (map frame, as :func:`sample_map`'s points)
    of a square grid of 1-pixel spacing centred on a point: rows of ``x`` offsets from
    ``-radius`` to ``radius`` pixels, the rows from ``y = -radius`` (below) up.

    >>> (pixel_offsets(1, (4, 4)) / 0.5).tolist()[:4]
    [[-1.0, -1.0], [0.0, -1.0], [1.0, -1.0], [-1.0, 0.0]]
    """
    h, w = (int(x) for x in image_hw)
    px = torch.tensor([2.0 / w, 2.0 / h])  # one pixel, map units
    r = torch.arange(-radius, radius + 1, dtype=torch.float32)
    gy, gx = torch.meshgrid(r, r, indexing="ij")
    return torch.stack([gx, gy], -1).reshape(-1, 2) * px


class ConvTrunk(nn.Module):
    """CoordConv stack (B, C, H, W) floats -> (B, features_dim): a 3x3 convolution (stride
    ``first_stride``) and four stride-2 ones (w, w, 2w, 2w, 4w channels), then a linear layer."""

    def __init__(
        self,
        in_channels: int = 1,
        features_dim: int = 256,
        width: int = 32,
        image_hw: tuple[int, int] = (64, 64),
        first_stride: int = 1,
    ) -> None:
        super().__init__()
        if in_channels < 1 or features_dim < 1 or width < 1:
            raise ValueError("in_channels, features_dim and width must be positive")
        w = int(width)
        self.convs = nn.Sequential(
            nn.Conv2d(in_channels + 2, w, 3, stride=first_stride, padding=1),
            nn.ReLU(),
            nn.Conv2d(w, w, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(w, 2 * w, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(2 * w, 2 * w, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(2 * w, 4 * w, 3, stride=2, padding=1),
            nn.ReLU(),
        )
        with torch.no_grad():
            n = self.convs(torch.zeros(1, in_channels + 2, *image_hw)).numel()
        self.head = nn.Sequential(nn.Flatten(), nn.Linear(n, features_dim), nn.ReLU())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.convs(coord_channels(x)))


try:  # the SB3 extractor is optional: the supervised policy needs only torch
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
except ImportError:  # pragma: no cover
    BaseFeaturesExtractor = nn.Module  # type: ignore[misc,assignment]


class SmallCNN(BaseFeaturesExtractor):
    """SB3 features extractor: :class:`ConvTrunk` on a channel-first image observation.

    Use with ``policy_kwargs=dict(features_extractor_class=SmallCNN,
    features_extractor_kwargs=dict(features_dim=256))``.
    """

    def __init__(self, observation_space, features_dim: int = 256, width: int = 32) -> None:
        super().__init__(observation_space, features_dim)
        c, h, w = observation_space.shape
        self.trunk = ConvTrunk(c, features_dim, width, (h, w))

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.trunk(observations)
