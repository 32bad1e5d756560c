"""Train :class:`~agents.supervised.model.PlacementNet` on a privileged-oracle dataset.

``python -m agents.supervised.train --data data/sup_train.npz --epochs 30
--out models/supervised.pt`` (``--out`` defaults to ``runs/supervised.pt``, so that the
committed model is replaced only when asked).

Adam, the permutation-invariant :func:`~agents.supervised.model.set_loss`, a random dihedral
symmetry per batch, cosine learning-rate decay, and a validation split by shape (no shape is
in both). One CPU thread unless told otherwise; CUDA with ``--device auto`` when present.

>>> from agents.supervised.dataset import make_dataset
>>> ds = make_dataset(n_shapes=3, poses_per_shape=2, progress=False)
>>> res = train_placement(ds, epochs=1, width=8, features_dim=16, progress=False)
>>> res.epochs, res.val_loss >= 0
(1, True)
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import torch

from analytic.checks import positive_float, positive_int, seed_int
from analytic.files import writable_out

from ..cli import device_name
from ..networks import resolve_device
from .dataset import PlacementDataset
from .model import PlacementNet, dihedral, multi_hypothesis_loss, set_loss
from .policy import save_placement_net

__all__ = ["TrainResult", "train_placement", "main"]


@dataclass(frozen=True, eq=False)
class TrainResult:
    """The trained net, its final losses (action units squared), epochs and wall seconds."""

    net: PlacementNet
    train_loss: float
    val_loss: float
    epochs: int
    seconds: float


def train_placement(
    ds: PlacementDataset,
    *,
    epochs: int = 30,
    batch_size: int = 128,
    lr: float = 2e-3,
    width: int = 24,
    features_dim: int = 256,
    val_fraction: float = 0.1,
    seed: int = 0,
    device: str = "cpu",
    head: str = "fc",
    hypotheses: int = 1,
    crop: bool = False,
    max_seconds: float | None = None,
    progress: bool = True,
) -> TrainResult:
    """Fit a net on ``ds``; stops early after ``max_seconds`` of training (wall clock)."""
    if len(ds) < 2:
        raise ValueError(f"the dataset needs at least 2 samples, got {len(ds)}")
    if epochs < 1 or batch_size < 1:
        raise ValueError("epochs and batch_size must be >= 1")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    dev = resolve_device(device)
    shapes = np.unique(ds.shape_ids)
    val_shapes = (
        rng.choice(shapes, size=max(1, int(round(val_fraction * len(shapes)))), replace=False)
        if len(shapes) > 1
        else shapes[:0]
    )
    is_val = np.isin(ds.shape_ids, val_shapes)
    if is_val.all() or not is_val.any():
        is_val = np.arange(len(ds)) % 10 == 0
    images = torch.from_numpy(ds.images).unsqueeze(1)  # (N, 1, H, W) uint8
    labels = torch.from_numpy(ds.actions).view(-1, 3, 2)
    if crop:  # object-centred crops, labels in the crop frame (losses too)
        from .crop import canonical_crop, to_crop

        parts = []
        for b in range(0, len(images), 2048):
            cr, c, s = canonical_crop(images[b : b + 2048].float() / 255.0)
            parts.append(
                (
                    (cr * 255.0).round().clamp(0, 255).to(torch.uint8),
                    to_crop(labels[b : b + 2048], c, s),
                )
            )
        images = torch.cat([p[0] for p in parts])
        labels = torch.cat([p[1] for p in parts]).clamp(-1.0, 1.0)
    tr, va = np.flatnonzero(~is_val), np.flatnonzero(is_val)
    net = PlacementNet(
        width, features_dim, ds.images.shape[1:], head=head, hypotheses=hypotheses, crop=crop
    ).to(dev)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    steps = epochs * max(1, int(np.ceil(len(tr) / batch_size)))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=steps, pct_start=0.1)
    t0 = time.perf_counter()
    train_loss = val_loss = float("nan")
    done = 0
    for ep in range(epochs):
        net.train()
        order = rng.permutation(tr)
        losses = []
        for b in range(0, len(order), batch_size):
            idx = torch.from_numpy(order[b : b + batch_size])
            x = images[idx].to(dev, torch.float32) / 255.0
            y = labels[idx].to(dev)
            x, y = dihedral(x, y, int(rng.integers(8)))
            loss = multi_hypothesis_loss(*net.forward_all(x), y)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            if sched.last_epoch < steps - 1:
                sched.step()
            losses.append(loss.item())
        train_loss = float(np.mean(losses))
        val_loss = _evaluate(net, images, labels, va, dev)
        done = ep + 1
        elapsed = time.perf_counter() - t0
        if progress:
            rmse = np.sqrt(val_loss / 3)  # per finger, action (or crop) units
            print(
                f"epoch {done:3d}  train {train_loss:.5f}  val {val_loss:.5f} "
                f"(rmse {rmse:.4f} {'crop' if crop else 'action'} units per finger)  "
                f"{elapsed:.0f} s",
                flush=True,
            )
        if max_seconds is not None and elapsed > max_seconds:
            break
    return TrainResult(net.cpu().eval(), train_loss, val_loss, done, time.perf_counter() - t0)


@torch.no_grad()
def _evaluate(net, images, labels, idx, dev) -> float:
    net.eval()
    tot, n = 0.0, 0
    for b in range(0, len(idx), 512):
        i = torch.from_numpy(idx[b : b + 512])
        x = images[i].to(dev, torch.float32) / 255.0
        tot += float(set_loss(net(x), labels[i].to(dev))) * len(i)
        n += len(i)
    return tot / max(n, 1)


def main(argv: list[str] | None = None) -> TrainResult:
    ap = argparse.ArgumentParser(description="train the supervised placement CNN")
    ap.add_argument("--data", default="data/sup_train.npz")
    ap.add_argument("--epochs", type=positive_int, default=30)
    ap.add_argument("--batch-size", type=positive_int, default=128)
    ap.add_argument("--lr", type=positive_float, default=2e-3)
    ap.add_argument("--width", type=positive_int, default=24)
    ap.add_argument("--head", choices=("fc", "heatmap"), default="fc")
    ap.add_argument("--hypotheses", type=positive_int, default=1, help="multiple-choice outputs")
    ap.add_argument("--crop", action="store_true", help="object-centred crops")
    ap.add_argument(
        "--inflate",
        type=float,
        default=0.0,
        help="stored with the net: the "
        "policy's outward push (see PlacementNet.place); choose it on train-set "
        "episodes",
    )
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument("--device", type=device_name, default="auto")
    ap.add_argument("--max-seconds", type=positive_float, default=None)
    ap.add_argument(
        "--out",
        default="runs/supervised.pt",
        help="output file, from the current "
        "directory (the committed models/supervised.pt only when asked)",
    )
    a = ap.parse_args(argv)
    writable_out(a.out, "file", ap)  # before the training, not after it
    if resolve_device(a.device).type == "cpu":
        torch.set_num_threads(1)
    ds = PlacementDataset.load(a.data)
    res = train_placement(
        ds,
        epochs=a.epochs,
        batch_size=a.batch_size,
        lr=a.lr,
        width=a.width,
        seed=a.seed,
        device=a.device,
        head=a.head,
        hypotheses=a.hypotheses,
        crop=a.crop,
        max_seconds=a.max_seconds,
    )
    path = save_placement_net(
        res.net,
        a.out,
        dict(
            data=a.data,
            n_samples=len(ds),
            epochs=res.epochs,
            inflate=a.inflate,
            train_loss=res.train_loss,
            val_loss=res.val_loss,
            seconds=round(res.seconds, 1),
            dataset_meta=ds.meta,
        ),
    )
    print(f"saved {path} after {res.epochs} epochs, {res.seconds:.0f} s, val {res.val_loss:.5f}")
    return res


if __name__ == "__main__":
    main()
