""":class:`SupervisedAgent`: the learned placement network behind the shared ``act`` interface.

The decision is one forward pass of :class:`~agents.supervised.model.PlacementNet` on the
observation (no perception, no planning, no evaluator call), on one CPU thread by default.

>>> import numpy as np
>>> from agents.supervised.model import PlacementNet
>>> agent = SupervisedAgent(PlacementNet(width=8, features_dim=16))
>>> a = agent.act(np.zeros((64, 64, 1), np.uint8), {})
>>> a.shape, a.dtype, bool(np.all(np.abs(a) <= 1))
((6,), dtype('float32'), True)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from analytic.checks import check_count, is_finite_real

from ..base import Agent, Decision
from ..checkpoints import load_checkpoint, save_checkpoint
from ..frames import one_image
from ..networks import resolve_device
from .crop import THRESHOLD_LEVELS
from .model import PlacementNet

__all__ = ["SupervisedAgent", "load_placement_net", "save_placement_net"]


def save_placement_net(net: PlacementNet, path, extra: dict | None = None) -> Path:
    """Write the weights and the constructor config (a small ``.pt`` file)."""
    return save_checkpoint(net, path, extra)


def load_placement_net(path) -> PlacementNet:
    """Inverse of :func:`save_placement_net` (on the CPU).

    Raises ``ValueError``, naming the file, when it is missing, a directory, empty, corrupt or
    not a saved :class:`PlacementNet`.

    >>> load_placement_net("no/such/net.pt")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: no placement network at no/such/net.pt; train one with ...
    """
    return load_checkpoint(
        path,
        PlacementNet,
        what="placement network",
        writer="agents.supervised.policy.save_placement_net",
        hint="train one with `python -m agents.supervised.train`",
    )


class SupervisedAgent(Agent):
    """Acts with a :class:`PlacementNet` (or the path of a saved one) on uint8 observations."""

    name = "supervised CNN"

    def __init__(
        self,
        net: PlacementNet | str | Path,
        *,
        device: str = "cpu",
        num_threads: int | None = 1,
        inflate: float | None = None,
        views: int = 1,
        consensus: float | None = None,
    ) -> None:
        super().__init__()
        if num_threads is not None:  # 0 was torch's RuntimeError, 1.7 one thread, True taken
            torch.set_num_threads(check_count("num_threads", num_threads, 1))
        if isinstance(net, (str, Path)):
            net = load_placement_net(net)
        elif not isinstance(net, PlacementNet):
            raise ValueError(
                "net must be a PlacementNet or the path of a saved one (.pt), got "
                f"{type(net).__name__}"
            )
        self.net = net.eval()
        self.device = resolve_device(device)
        # inflate: see PlacementNet.place; None takes the value stored with the saved net
        # (chosen on train-set episodes, never on the test set).
        stored = inflate is None
        if stored:
            inflate = getattr(self.net, "extra", {}).get("inflate", 0.0)
        if not (is_finite_real(inflate) and -0.5 < inflate < 2.0):
            where = " (the value stored with the net)" if stored else ""
            raise ValueError(f"inflate must be a fraction in (-0.5, 2), got {inflate!r}{where}")
        self.inflate = float(inflate)
        # views > 1: the crop's dihedral views, one batched pass (PlacementNet.views_all)
        self.views = self.net.check_views(views)
        # consensus: choose among the views by agreement too (PlacementNet.place)
        if consensus is not None and not (
            self.views > 1 and is_finite_real(consensus) and consensus > 0
        ):  # True was a radius of 1, inf taken
            raise ValueError(
                f"consensus needs views > 1 and a finite radius > 0, got {consensus!r}"
            )
        self.consensus = None if consensus is None else float(consensus)
        self.net.to(self.device)

    @torch.inference_mode()
    def act(self, observation, info: dict) -> np.ndarray:
        obs = np.asarray(observation)
        if obs.dtype != np.uint8:
            raise ValueError(
                "SupervisedAgent needs the env's uint8 observation (obs_mode="
                f"'uint8'), got dtype {obs.dtype}"
            )
        view = one_image(obs)
        if view is None:
            raise ValueError(
                f"SupervisedAgent needs one (H, W) or (H, W, 1) observation, got {obs.shape}"
            )
        x = torch.from_numpy(np.ascontiguousarray(view)).to(self.device, torch.float32)
        img = x.view(1, 1, *view.shape) / 255.0
        out = self.net.place(img, self.inflate, self.views, self.consensus)
        seen = bool((view > THRESHOLD_LEVELS).any())  # the crop's own test of an object pixel
        self.last_decision = (
            None
            if seen
            else Decision(
                note="no object seen in the image: the network's placement on the whole view"
            )
        )
        return out.view(6).cpu().numpy().astype(np.float32)
