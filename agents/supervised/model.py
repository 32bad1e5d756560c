"""The placement CNN, its set loss and the image symmetries used for augmentation.

:class:`PlacementNet` maps a height image ``(B, 1, H, W)`` (uint8 values scaled to [0, 1]) to
three fingers ``(B, 3, 2)`` in the env's action frame (tanh, so in [-1, 1]).

Three unordered fingers are a set. :func:`set_loss` is the smallest of the six per-ordering
squared errors between prediction and label, so the network may output the fingers in any
order and is never penalised for relabelling (the caging verdict is invariant under it).

:func:`dihedral` applies one of the eight symmetries of the square to images and labels
together: a mirrored or quarter-turned scene is as valid a training example as the original,
and the caging verdict is invariant under rigid motions and reflections.

>>> import torch
>>> pred = torch.tensor([[[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]]])
>>> float(set_loss(pred, pred.flip(1)))  # a relabelling costs nothing
0.0
>>> img = torch.arange(4.0).view(1, 1, 2, 2)
>>> im2, lab2 = dihedral(img, torch.tensor([[[0.5, 0.25]] * 3]), 1)  # mirror left-right
>>> im2[0, 0].tolist(), lab2[0, 0].tolist()
([[1.0, 0.0], [3.0, 2.0]], [-0.5, 0.25])
"""

from __future__ import annotations

import itertools

import torch
from torch import nn

from ..networks import ConvTrunk, pixel_offsets, sample_map

__all__ = [
    "PERMUTATIONS",
    "FingerRefiner",
    "check_refine",
    "consensus_scores",
    "PlacementNet",
    "dihedral",
    "multi_hypothesis_loss",
    "undo_dihedral",
    "set_loss",
]

PERMUTATIONS = torch.tensor(list(itertools.permutations(range(3))))  # (6, 3)


class PlacementNet(nn.Module):
    """``(B, 1, H, W)`` in [0, 1] -> ``(B, 3, 2)`` fingers in the action frame.

    ``head="fc"``: CoordConv trunk and a linear layer (tanh). ``head="heatmap"``: a small
    encoder-decoder whose three output maps at half resolution are turned into points by a
    spatial soft-argmax (translation-equivariant, sub-pixel). ``hypotheses`` > 1: that many
    placements and a score each (see :func:`multi_hypothesis_loss`). ``crop``: the net works
    on object-centred crops (:mod:`agents.supervised.crop`); ``forward`` and
    ``forward_all`` then take and return crop-frame values, and :meth:`place` does the
    whole image -> action mapping. ``refine`` > 0 (crop nets with the fc head only): a
    :class:`FingerRefiner` with that patch radius (crop pixels) moves every finger of every
    hypothesis by what the crop's heights round it say; ``forward`` and ``forward_all`` then
    need the crops' half-sizes ``scale (B,)`` (:func:`~agents.supervised.crop.canonical_crop`'s
    ``s``), which :meth:`place` and :meth:`place_all` pass. ``choose`` > 0 (crop nets with
    the fc head and hypotheses): a :class:`~agents.supervised.chooser.HypothesisChooser` with
    that patch radius (crop pixels) corrects the head's logits of the (refined) hypotheses
    (``choose_context=False``: without the trunk's features); it also needs ``scale``. It is
    trained after the rest of the net, which it leaves as it was (:mod:`agents.scorer.choice`).
    """

    def __init__(
        self,
        width: int = 24,
        features_dim: int = 256,
        image_hw: tuple[int, int] = (64, 64),
        head: str = "fc",
        hypotheses: int = 1,
        crop: bool = False,
        refine: int = 0,
        choose: int = 0,
        choose_context: bool = True,
    ) -> None:
        super().__init__()
        if head not in ("fc", "heatmap"):
            raise ValueError(f"head must be 'fc' or 'heatmap', got {head!r}")
        if int(hypotheses) < 1 or (head == "heatmap" and hypotheses != 1):
            raise ValueError("hypotheses must be >= 1 (and 1 with the heatmap head)")
        check_refine(refine)
        if refine and (head != "fc" or not crop):
            raise ValueError("refine needs the fc head on crops (head='fc', crop=True)")
        if isinstance(choose, bool) or not isinstance(choose, int) or choose < 0:
            raise ValueError(
                f"choose must be an int >= 0 (patch radius, crop pixels; 0: none), got {choose!r}"
            )
        if not isinstance(choose_context, bool):
            raise ValueError(f"choose_context must be True or False, got {choose_context!r}")
        if choose and (head != "fc" or not crop or int(hypotheses) < 2):
            raise ValueError(
                "choose needs the fc head on crops with hypotheses (head='fc', crop=True, "
                f"hypotheses >= 2), got head={head!r}, crop={crop}, hypotheses={hypotheses}"
            )
        self.config = dict(
            width=int(width),
            features_dim=int(features_dim),
            image_hw=tuple(int(x) for x in image_hw),
            head=head,
            hypotheses=int(hypotheses),
            crop=bool(crop),
        )
        if refine:  # absent from the config of nets saved before it existed
            self.config["refine"] = int(refine)
        if choose:  # likewise
            self.config["choose"] = int(choose)
        if choose and not choose_context:
            self.config["choose_context"] = False
        k = int(hypotheses)
        if head == "fc":
            self.trunk = ConvTrunk(1, features_dim, width, image_hw, first_stride=2)
            self.head = nn.Linear(features_dim, 6 * k + (k if k > 1 else 0))
        else:
            self.heat = HeatmapNet(width)
        self.refiner = FingerRefiner(refine, image_hw) if refine else None
        if choose:
            from .chooser import HypothesisChooser

            self.chooser = HypothesisChooser(
                choose, int(features_dim), image_hw, context=bool(choose_context)
            )
        else:
            self.chooser = None

    def coarse(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The hypotheses ``(B, K, 3, 2)`` before any refinement, and the head's logits
        ``(B, K)`` (None when K = 1)."""
        return self.coarse_features(x)[:2]

    def coarse_features(
        self, x: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor | None]:
        """:meth:`coarse`'s hypotheses ``(B, K, 3, 2)`` and logits ``(B, K)``, and the trunk's
        features ``(B, F)`` (None with the heatmap head)."""
        if self.config["head"] == "heatmap":
            return self.heat(x)[:, None], None, None
        k = self.config["hypotheses"]
        feats = self.trunk(x)
        out = self.head(feats)
        fingers = torch.tanh(out[:, : 6 * k]).view(-1, k, 3, 2)
        return fingers, (out[:, 6 * k :] if k > 1 else None), feats

    def forward_all(
        self, x: torch.Tensor, scale: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """All hypotheses ``(B, K, 3, 2)`` (refined, when the net refines: ``scale (B,)``
        needed) and their logits ``(B, K)`` (None when K = 1; the chooser's, when the net
        has one: ``scale`` needed too)."""
        fingers, logits, feats = self.before_choice(x, scale)
        if self.chooser is not None:
            logits = self.chooser(x, fingers, scale, feats, logits)
        return fingers, logits

    def before_choice(
        self, x: torch.Tensor, scale: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor | None]:
        """What the chooser sees: the (refined) hypotheses ``(B, K, 3, 2)``, the head's own
        logits ``(B, K)`` and the trunk's features ``(B, F)`` (:meth:`coarse_features`, with
        the refiner applied); ``scale (B,)`` as :meth:`forward_all` needs it."""
        fingers, logits, feats = self.coarse_features(x)
        if self.refiner is not None or self.chooser is not None:
            if scale is None:
                raise ValueError(
                    "a refining or choosing PlacementNet needs the crops' half-sizes, scale"
                )
            ok = bool((torch.isfinite(scale) & (scale > 0)).all())
            if scale.shape != (len(x),) or not ok:
                raise ValueError(
                    f"scale must be the {len(x)} crops' half-sizes, finite and > 0 (shape "
                    f"({len(x)},)), got shape {tuple(scale.shape)}"
                )
        if self.refiner is not None:
            fingers = self.refiner(x, fingers, scale)
        return fingers, logits, feats

    def place(
        self,
        images: torch.Tensor,
        inflate: float = 0.0,
        views: int = 1,
        consensus: float | None = None,
    ) -> torch.Tensor:
        """Fingers ``(B, 3, 2)`` in the action frame for whole images ``(B, 1, H, W)`` in
        [0, 1] (crops first when the net was trained on crops). ``inflate`` moves every
        finger away from the crop centre by that fraction of its distance (crop nets only):
        the regression's errors put fingers inside the object far more often than outside
        it, and a finger inside is an invalid placement. ``views`` > 1 (crop nets with
        hypotheses): the hypotheses of the crop's first ``views`` dihedral symmetries
        (:meth:`views_all`), the one with the largest logit chosen, or, with ``consensus``
        (a radius, crop frame), the largest of :func:`consensus_scores`."""
        self.check_images(images)
        if consensus is not None and self.check_views(views) == 1:
            raise ValueError(f"consensus needs views > 1, got views={views!r}")
        if self.check_views(views) == 1 and not self.config.get("crop"):
            return self(images)
        from .crop import canonical_crop, from_crop

        crops, c, s = canonical_crop(images)
        if views == 1:
            chosen = self(crops, s)
        else:
            fingers, logits = self.views_all(crops, s, views)
            if consensus is not None:
                logits = consensus_scores(fingers, logits, views, consensus)
            chosen = fingers[torch.arange(len(fingers)), logits.argmax(dim=1)]
        return from_crop(chosen * (1.0 + inflate), c, s).clamp(-1.0, 1.0)

    def views_all(
        self, crops: torch.Tensor, scale: torch.Tensor, views: int
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The hypotheses of crops ``(B, 1, h, w)`` seen under the dihedral symmetries ``0 ..
        views - 1`` (:func:`dihedral`; the training augments with all 8), mapped back to the
        crop frame: fingers ``(B, views K, 3, 2)``, symmetry-major, and their logits ``(B,
        views K)``. One batched forward pass of ``views B`` crops; ``scale (B,)`` the crops'
        half-sizes, which no symmetry of a square crop changes."""
        self.check_views(views)
        k, b = self.config["hypotheses"], len(crops)
        none = crops.new_zeros(b, 0, 2)
        batch = torch.cat([dihedral(crops, none, v)[0] for v in range(views)])
        fingers, logits = self.forward_all(batch, scale.repeat(views))
        fingers = fingers.view(views, b, k, 3, 2)
        back = torch.stack([undo_dihedral(fingers[v], v) for v in range(views)], 1)
        return back.reshape(b, views * k, 3, 2), logits.view(views, b, k).transpose(0, 1).reshape(
            b, views * k
        )

    def check_images(self, images: torch.Tensor) -> None:
        """ValueError unless ``images`` is ``(B, 1, H, W)`` at the size this net was trained
        on (``config["image_hw"]``): its layers are sized for it."""
        hw = tuple(self.config["image_hw"])
        if images.ndim != 4 or images.shape[1] != 1 or tuple(images.shape[2:]) != hw:
            raise ValueError(
                f"this network reads (B, 1, {hw[0]}, {hw[1]}) images (the size it was trained "
                f"on; an observation (H, W) or (H, W, 1) of it), got {tuple(images.shape)}"
            )

    def check_views(self, views) -> int:
        """``views`` if this net can take that many dihedral views (:meth:`views_all`): an
        int in 1..8, and above 1 only on a crop net with several hypotheses."""
        k, crop = self.config["hypotheses"], bool(self.config.get("crop"))
        ok = isinstance(views, int) and not isinstance(views, bool) and 1 <= views <= 8
        if not ok or (views > 1 and (k < 2 or not crop)):
            raise ValueError(
                "views must be an int in 1..8, above 1 only on a crop net with hypotheses; got "
                f"views={views!r} with {k} hypotheses, crop={crop}"
            )
        return views

    def place_all(self, images: torch.Tensor, views: int = 1, crop=None) -> torch.Tensor:
        """Every hypothesis ``(B, K, 3, 2)`` in the action frame for whole images
        ``(B, 1, H, W)`` in [0, 1] (crop nets only; :meth:`place` returns the chosen one);
        ``views`` > 1: the ``views K`` hypotheses of :meth:`views_all`. ``crop``: the
        ``(crops, c, s)`` of ``canonical_crop(images)``, when the caller has made it already
        (a scorer's, shared); the crops must be the images' own size, as this net's are."""
        return self.place_all_logits(images, views, crop)[0]

    def place_all_logits(
        self, images: torch.Tensor, views: int = 1, crop=None
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """:meth:`place_all`'s hypotheses ``(B, K, 3, 2)`` (action frame) and their logits
        ``(B, K)`` (None when the net has one hypothesis), whose largest is the net's own
        choice, for agents that choose among the hypotheses themselves."""
        if not self.config.get("crop"):
            raise ValueError("place_all needs a net trained on crops (crop=True)")
        self.check_images(images)
        from .crop import canonical_crop, from_crop

        if crop is not None and tuple(crop[0].shape) != tuple(images.shape):
            raise ValueError(
                f"crop must be canonical_crop(images), crops {tuple(images.shape)}, got crops "
                f"{tuple(crop[0].shape)}"
            )
        crops, c, s = canonical_crop(images) if crop is None else crop
        if self.check_views(views) == 1:
            f, logits = self.forward_all(crops, s)  # (B, K, 3, 2) crop frame, (B, K)
        else:
            f, logits = self.views_all(crops, s, views)
        b, k = f.shape[:2]
        acts = from_crop(f.reshape(b, 3 * k, 2), c, s).reshape(b, k, 3, 2).clamp(-1.0, 1.0)
        return acts, logits

    def forward(self, x: torch.Tensor, scale: torch.Tensor | None = None) -> torch.Tensor:
        """The chosen fingers ``(B, 3, 2)``: the hypothesis with the largest logit."""
        fingers, logits = self.forward_all(x, scale)
        if logits is None:
            return fingers[:, 0]
        return fingers[torch.arange(len(fingers)), logits.argmax(dim=1)]


def check_refine(refine) -> int:
    """``refine`` (a :class:`FingerRefiner`'s patch radius in crop pixels, 0 for none) if it
    is an int >= 0, else a ``ValueError``.

    >>> check_refine(2)
    2
    >>> check_refine(-1)
    Traceback (most recent call last):
    ...
    ValueError: refine must be an int >= 0 (patch radius, crop pixels; 0: none), got -1
    """
    if isinstance(refine, bool) or not isinstance(refine, int) or refine < 0:
        raise ValueError(
            f"refine must be an int >= 0 (patch radius, crop pixels; 0: none), got {refine!r}"
        )
    return refine


class FingerRefiner(nn.Module):
    """Moves each finger by what the heights round it say: the crop is sampled on a
    ``(2 radius + 1)^2`` grid of 1-pixel spacing centred on the finger, and an MLP of those
    heights and ``log scale`` (the crop's half-size, which sets how many crop units a
    millimetre is) gives the move, at most ``radius`` pixels in each axis (tanh). The same MLP
    serves every finger, so relabelling the fingers relabels the moves. It starts as the
    identity (its last layer is zero), so a coarse head trained before it is kept.

    A fully connected head regresses positions to about a pixel; a finger that falls a
    fraction of a pixel inside the object makes the placement invalid. The patch shows where
    the object's edge is, at the crop's full resolution.

    >>> ref = FingerRefiner(radius=2)
    >>> crops = torch.zeros(1, 1, 64, 64)
    >>> f = torch.rand(1, 4, 3, 2) * 2 - 1            # (B, K, 3, 2) crop frame
    >>> bool(torch.equal(ref(crops, f, torch.ones(1)), f))  # untrained: the identity
    True
    """

    def __init__(self, radius: int, image_hw: tuple[int, int] = (64, 64), hidden: int = 64):
        super().__init__()
        if isinstance(radius, bool) or not isinstance(radius, int) or radius < 1:
            raise ValueError(f"radius must be an int >= 1 (pixels), got {radius!r}")
        h, w = (int(x) for x in image_hw)
        self.radius = int(radius)
        self.register_buffer("offsets", pixel_offsets(radius, image_hw))
        self.register_buffer("step", torch.tensor([2.0 / w, 2.0 / h]) * radius)  # per axis
        n = len(self.offsets)
        self.mlp = nn.Sequential(
            nn.Linear(n + 1, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU()
        )
        self.out = nn.Linear(hidden, 2)
        nn.init.zeros_(self.out.weight)
        nn.init.zeros_(self.out.bias)

    def patch(self, crops: torch.Tensor, fingers: torch.Tensor) -> torch.Tensor:
        """The heights ``(B, ..., P)`` round each of ``fingers (B, ..., 2)`` (crop frame) in
        ``crops (B, 1, H, W)``: ``P = (2 radius + 1)^2``, rows of ``x`` offsets from
        ``-radius`` to ``radius`` pixels, the rows from ``y = -radius`` (below) up."""
        return sample_map(crops, fingers[..., None, :] + self.offsets)[..., 0]

    def forward(
        self, crops: torch.Tensor, fingers: torch.Tensor, scale: torch.Tensor
    ) -> torch.Tensor:
        """``crops (B, 1, H, W)``, ``fingers (B, ..., 2)`` crop frame, ``scale (B,)`` ->
        moved fingers, same shape."""
        b = fingers.shape[0]
        patch = self.patch(crops, fingers)
        logs = torch.log(scale).view(b, *([1] * (patch.dim() - 1))).expand(*patch.shape[:-1], 1)
        move = torch.tanh(self.out(self.mlp(torch.cat([patch, logs], -1)))) * self.step
        return fingers + move


def _block(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride=stride, padding=1), nn.ReLU())


class HeatmapNet(nn.Module):
    """Encoder (stride 2, 4, 8, 16) and decoder back to stride 2 with skips; three maps, a
    spatial softmax each, and their expected pixel centre in the action frame."""

    def __init__(self, width: int = 16) -> None:
        super().__init__()
        w = int(width)
        self.e1, self.e2 = _block(3, w, 2), _block(w, 2 * w, 2)
        self.e3, self.e4 = _block(2 * w, 2 * w, 2), _block(2 * w, 4 * w, 2)
        self.d3, self.d2 = _block(6 * w, 2 * w), _block(4 * w, 2 * w)
        self.d1 = _block(3 * w, w)
        self.out = nn.Conv2d(w, 3, 1)
        self.up = nn.Upsample(scale_factor=2, mode="nearest")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        from ..networks import coord_channels

        e1 = self.e1(coord_channels(x))
        e2 = self.e2(e1)
        e3 = self.e3(e2)
        e4 = self.e4(e3)
        d3 = self.d3(torch.cat([self.up(e4), e3], 1))
        d2 = self.d2(torch.cat([self.up(d3), e2], 1))
        d1 = self.d1(torch.cat([self.up(d2), e1], 1))
        logits = self.out(d1)  # (B, 3, h, w)
        b, k, h, w = logits.shape
        prob = torch.softmax(logits.view(b, k, h * w), dim=-1).view(b, k, h, w)
        xs = (torch.arange(w, device=x.device, dtype=x.dtype) + 0.5) * (2.0 / w) - 1.0
        ys = 1.0 - (torch.arange(h, device=x.device, dtype=x.dtype) + 0.5) * (2.0 / h)
        px = (prob.sum(dim=2) * xs).sum(dim=-1)
        py = (prob.sum(dim=3) * ys).sum(dim=-1)
        return torch.stack([px, py], dim=-1)  # (B, 3, 2)


def set_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean over the batch of ``min over the 6 orderings`` of the summed squared finger error.

    ``pred``, ``target``: ``(B, 3, 2)``.
    """
    if pred.shape != target.shape or pred.shape[-2:] != (3, 2):
        raise ValueError(
            f"pred and target must both be (B, 3, 2), got {tuple(pred.shape)} and "
            f"{tuple(target.shape)}"
        )
    return _set_err(pred, target).mean()


def multi_hypothesis_loss(
    fingers: torch.Tensor, logits: torch.Tensor | None, target: torch.Tensor, relax: float = 0.05
) -> torch.Tensor:
    """Multiple-choice learning for a multimodal label (a disc or a regular polygon has many
    equally good cages; a single regression would average them into the object).

    ``fingers`` ``(B, K, 3, 2)``, ``logits`` ``(B, K)`` or None, ``target`` ``(B, 3, 2)``:
    the best hypothesis takes the set loss (the others a ``relax`` share, so that none dies),
    and the logits learn, by cross-entropy, which hypothesis is best.
    """
    b, k = fingers.shape[:2]
    per = torch.stack([_set_err(fingers[:, i], target) for i in range(k)], dim=1)  # (B, K)
    best = per.argmin(dim=1)
    wta = per.gather(1, best[:, None])[:, 0]
    loss = (1.0 - relax) * wta.mean() + relax * per.mean()
    if logits is not None:
        loss = loss + 0.1 * nn.functional.cross_entropy(logits, best)
    return loss


def _set_err(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    perm = target[:, PERMUTATIONS.to(target.device)]  # (B, 6, 3, 2)
    return ((pred[:, None] - perm) ** 2).sum(dim=(-1, -2)).min(dim=1).values


def dihedral(images: torch.Tensor, fingers: torch.Tensor, k: int):
    """Symmetry ``k`` in 0..7 of images ``(B, C, H, W)`` (square) and fingers ``(B, 3, 2)``.

    Bit 0 mirrors left-right (x -> -x), bit 1 mirrors top-bottom (y -> -y), bit 2 transposes
    (swaps rows and columns: (x, y) -> (-y, -x)); the transpose is applied last.
    """
    if not 0 <= int(k) < 8:
        raise ValueError(f"k must be in 0..7, got {k}")
    img, f = images, fingers.clone()
    if k & 1:
        img = img.flip(-1)
        f[..., 0] = -f[..., 0]
    if k & 2:
        img = img.flip(-2)
        f[..., 1] = -f[..., 1]
    if k & 4:
        img = img.transpose(-1, -2)
        f = torch.stack([-f[..., 1], -f[..., 0]], dim=-1)
    return img, f


def consensus_scores(
    fingers: torch.Tensor, logits: torch.Tensor, views: int, radius: float
) -> torch.Tensor:
    """Each hypothesis's logit plus ``log(1 + n)``, ``n`` the number of *other* views that
    hold a hypothesis within ``radius`` of it: the largest over fingers of the finger
    distance, under the best of the 6 relabellings (crop frame). ``fingers (B, V K, 3, 2)``
    and ``logits (B, V K)`` as :meth:`PlacementNet.views_all` gives them, view-major.

    >>> f = torch.zeros(1, 4, 3, 2); f[0, 1] += 1.0   # views of 2: view 0 holds 0, 1
    >>> f[0, 2] = f[0, 0][[2, 0, 1]] + 0.01            # view 1: a relabelled copy of 0
    >>> f[0, 3] -= 1.0
    >>> s = consensus_scores(f, torch.zeros(1, 4), views=2, radius=0.05)
    >>> [round(float(x), 3) for x in s[0]]
    [0.693, 0.0, 0.693, 0.0]
    """
    ok = isinstance(radius, (int, float)) and not isinstance(radius, bool) and radius > 0
    if not ok:
        raise ValueError(f"radius must be a number > 0 (crop frame), got {radius!r}")
    if fingers.dim() != 4 or fingers.shape[2:] != (3, 2) or logits.shape != fingers.shape[:2]:
        raise ValueError(
            "fingers must be (B, N, 3, 2) and logits (B, N), got "
            f"{tuple(fingers.shape)} and {tuple(logits.shape)}"
        )
    b, n = fingers.shape[:2]
    whole = isinstance(views, int) and not isinstance(views, bool) and views >= 1
    if not (whole and n % views == 0):
        raise ValueError(f"views must be an int >= 1 that divides N = {n}, got {views!r}")
    k = n // views
    perm = fingers[:, :, PERMUTATIONS.to(fingers.device)]  # (B, N, 6, 3, 2)
    d = (fingers[:, :, None, None] - perm[:, None]).norm(dim=-1).amax(-1)  # (B, N, N, 6)
    near = d.amin(-1) <= radius  # (B, N, N)
    view = torch.arange(n, device=fingers.device) // k
    other = view[:, None] != view[None, :]
    per_view = (near & other).view(b, n, views, k).any(-1)  # (B, N, V)
    return logits + torch.log1p(per_view.sum(-1).float())


def undo_dihedral(points: torch.Tensor, k: int) -> torch.Tensor:
    """Points ``(..., 2)`` seen under symmetry ``k`` of :func:`dihedral`, mapped back: the
    transpose first, then the mirrors (each is its own inverse).

    >>> pts = torch.tensor([[[0.3, -0.5], [0.1, 0.9], [-0.7, 0.2]]])
    >>> all(torch.equal(undo_dihedral(dihedral(torch.zeros(1, 1, 2, 2), pts, k)[1], k), pts)
    ...     for k in range(8))
    True
    """
    if not 0 <= int(k) < 8:
        raise ValueError(f"k must be in 0..7, got {k}")
    f = points.clone()
    if k & 4:
        f = torch.stack([-f[..., 1], -f[..., 0]], dim=-1)
    if k & 2:
        f[..., 1] = -f[..., 1]
    if k & 1:
        f[..., 0] = -f[..., 0]
    return f
