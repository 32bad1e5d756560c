"""Small torch checkpoints: a network's constructor config and weights, and a loader whose
errors name the bad file.

A checkpoint is a ``.pt`` file holding ``{"config": dict, "state_dict": dict, "extra": dict,
"digest": str}``; the network class is rebuilt with ``cls(**config)``. Every failure
(missing, a directory, empty, corrupt, another kind of file, weights that do not fit) is a
``ValueError`` naming the file, what was expected and how to make one. Weights that are not
finite are refused too, and so are weights that differ from the :func:`weights_digest`
stored when the file was saved (bytes changed inside the archive, which ``torch.load`` does
not check). Files saved before the digest was stored load without that check.

Files are read with ``torch.load(weights_only=True)``: only tensors and plain Python values are
unpickled, so a crafted file cannot run code (it is refused with the same ``ValueError``). The
saver therefore stores ``config`` and ``extra`` as plain values
(:func:`agents.paths.plain_data`), and writes through :func:`analytic.files.atomic_write`, so a
failed save leaves the previous file as it was.

>>> from torch import nn
>>> class Lin(nn.Linear):
...     def __init__(self, n: int):
...         super().__init__(n, 1)
...         self.config = dict(n=n)
>>> load_checkpoint("no/such.pt", Lin, what="linear net", writer="save_checkpoint",
...                 hint="train one")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: no linear net at no/such.pt; train one
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import torch

from analytic.files import atomic_write

from .paths import plain_data

__all__ = ["load_checkpoint", "save_checkpoint", "weights_digest"]


def weights_digest(net: torch.nn.Module) -> str:
    """SHA-256 (hex, first 16 characters) of ``net``'s weights: every state-dict entry's
    name, dtype, shape and values, on the CPU. Equal digests, equal weights.

    >>> from torch import nn
    >>> torch.manual_seed(0); a = nn.Linear(2, 1)  # doctest: +ELLIPSIS
    <...>
    >>> b = nn.Linear(2, 1); b.load_state_dict(a.state_dict())  # doctest: +ELLIPSIS
    <...>
    >>> weights_digest(a) == weights_digest(b)
    True
    >>> with torch.no_grad():
    ...     _ = b.bias.add_(1e-6)
    >>> weights_digest(a) == weights_digest(b)
    False
    """
    import hashlib

    h = hashlib.sha256()
    for name, t in net.state_dict().items():
        x = t.detach().cpu().contiguous()
        h.update(f"{name}:{x.dtype}:{tuple(x.shape)}".encode())
        if x.dtype == torch.bfloat16:  # numpy has no bfloat16: its bits, as int16
            x = x.view(torch.int16)
        h.update(x.numpy().tobytes())
    return h.hexdigest()[:16]


def save_checkpoint(net: torch.nn.Module, path, extra: dict | None = None) -> Path:
    """Write ``net.config``, the weights and ``extra`` (a small ``.pt`` file) to ``path``, all or
    nothing (the previous file survives a failed save); returns ``path``.

    ``config`` and ``extra`` are stored as plain Python values (numpy scalars become numbers,
    paths strings); any other value in them is a ``ValueError`` naming it, raised before the
    file is touched.
    """
    p = Path(path)
    blob = {
        "config": plain_data(net.config, "config"),
        "state_dict": net.state_dict(),
        "extra": plain_data(extra or {}, "extra"),
        "digest": weights_digest(net),
    }
    with atomic_write(p) as fh:
        torch.save(blob, fh)
    return p


def _unreadable(exc: Exception) -> str:
    """Why ``torch.load`` refused a file, in one line (not torch's advice to load it unsafely)."""
    text = str(exc)
    if not (isinstance(exc, pickle.UnpicklingError) and "Weights only load failed" in text):
        return f"unreadable: {type(exc).__name__}: {text}"
    found = re.search(r"GLOBAL (\S+)", text)
    if found:
        return (
            f"it holds a pickled {found.group(1)}, and only tensors and plain Python values are "
            "loaded, since unpickling anything else can run code"
        )
    detail = text.partition("WeightsUnpickler error:")[2].strip().split("\n")[0]
    return f"unreadable: UnpicklingError: {detail or 'not a weights-only pickle'}"


def load_checkpoint(path, cls, *, what: str, writer: str, hint: str) -> torch.nn.Module:
    """``cls(**config)`` with the weights of the checkpoint at ``path``, on the CPU, in eval
    mode, with ``.extra`` set. ``what`` names the network in errors, ``writer`` the function
    that writes such files, ``hint`` how to make one."""
    p = Path(path)
    expected = f"expected a .pt file written by {writer} (a dict with 'config' and 'state_dict')"
    if not p.exists():
        raise ValueError(f"no {what} at {p}; {hint}")
    if p.is_dir():
        raise ValueError(f"{p} is a directory, not a {what}: {expected}")
    if p.stat().st_size == 0:
        raise ValueError(f"{p} is empty, not a {what}: {expected}")
    try:
        blob = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as exc:  # unpickling (refused objects too), zip and EOF errors of every kind
        raise ValueError(f"{p} is not a {what} ({_unreadable(exc)}): {expected}") from exc
    if not (
        isinstance(blob, dict)
        and isinstance(blob.get("config"), dict)
        and isinstance(blob.get("state_dict"), dict)
    ):
        got = (
            f"a dict with keys {sorted(map(str, blob))}"
            if isinstance(blob, dict)
            else f"a {type(blob).__name__}"
        )
        raise ValueError(f"{p} is not a {what} (it holds {got}): {expected}")
    try:
        net = cls(**blob["config"])
        net.load_state_dict(blob["state_dict"])
    except (TypeError, ValueError, RuntimeError) as exc:
        raise ValueError(
            f"{p} is not a {what} (its config or weights do not fit "
            f"{cls.__name__}: {type(exc).__name__}: {exc}): {expected}"
        ) from exc
    bad = [
        name
        for name, t in blob["state_dict"].items()  # the weights just loaded into net
        if t.is_floating_point() and not bool(torch.isfinite(t).all())
    ]
    if bad:
        raise ValueError(
            f"{p} is not a usable {what}: its weights {bad[:3]} hold NaN or inf "
            f"(a diverged training run or a corrupt file): {expected}"
        )
    stored, now = blob.get("digest"), weights_digest(net)
    if stored is not None and stored != now:
        raise ValueError(
            f"{p} is corrupt: its weights do not match the digest stored when it was saved "
            f"({stored}, now {now}): {expected}"
        )
    net.extra = dict(blob.get("extra") or {})
    return net.eval()
