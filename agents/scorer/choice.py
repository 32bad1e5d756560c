"""The actor's exact chooser: a judge of its own hypotheses, trained on exact labels.

The distilled actor's best hypothesis cages far more often than the one its logits choose
(``experiments.best_of_hypotheses``): its logits learnt the scorer's judgement of its
hypotheses, and the scorer, trained on other candidates, judges them little better than the
logits do (``results/tune_actor_chosen.md``). Labels on the true object are exact and cost
under half a millisecond a placement (the network's pass included: 57 s for the 128,000 of
the committed run), so the actor's own hypotheses can be labelled outright:

1. **Data.** Fresh images that the actor never trained on (``data/chooser_labels.npz``, a
   label set of seed 1; the actor's is seed 0), each under all 8 dihedral symmetries of its
   crop (:func:`~agents.supervised.model.dihedral`). The frozen actor gives every view's
   (refined) hypotheses; each is mapped back to the action frame and labelled by the
   project's one evaluator on the true object, as the env scores an action
   (:func:`agents.scorer.labels.label_actions`: the complete-cage verdict, the env's success,
   and the robust success at 1 mm).
2. **Training.** A :class:`~agents.supervised.chooser.HypothesisChooser` (patch radius
   ``radius`` pixels), a correction added to the actor's own logits, learns which of a
   view's hypotheses to choose by :func:`listwise_loss`: the cross-entropy of the softmax
   over the view's hypotheses against the ``target`` shared out among them (``"complete"``:
   the cages, the env's success, in equal shares; ``"robust"``: in proportion to the robust
   success; ``"check"``: all of it on the hypothesis that the checked agents' outline check
   chooses on the outline perceived in the image, :func:`check_targets`, which failed its
   rule in ``experiments.tune_actor``), on the views where the hypotheses differ in target.
   Only the chooser trains; the actor's trunk, head and refiner are frozen, so its
   hypotheses stay as they were and the labels stay exact.

   The loss was chosen on the held-out images of the chooser of training seed 0 (its own data, not a
   validation set): of the 200 images x 8 views, the actor's own logits choose a cage on
   0.801 and the best hypothesis is one on 0.908; the chooser on the listwise loss chooses
   one on 0.837, on binary cross-entropy of every hypothesis 0.804, on both 0.831
   (``--params loss:<loss> --out runs/chooser_loss/<loss>/seed0``, the log's ``metrics``).
   Before the residual, an ad hoc script (not in the repository, so not a figure of record)
   gave 0.791 for binary cross-entropy and 0.834 for the listwise loss, and on the residual
   6000 steps (0.835) and patch radius 5 (0.833) did no better (the same ad hoc script).

3. **The result** is the actor with the chooser (``PlacementNet(choose=radius)``), whose
   logits are now the chooser's: one view and the dihedral views
   (``SupervisedAgent(views=...)``) both choose by it.

The last ``held_out`` of the images are kept out of training; the log reports, on them, how
often the chosen hypothesis cages under the chooser and under the actor's own logits, and
how often any hypothesis does.

``python -m agents.scorer.train --model chooser --actor models/actor/seed0.pt --seed 0``
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
import torch.nn.functional as F

from ..checkpoints import weights_digest
from ..cli import check_recipe_numbers
from ..paths import ROOT
from ..supervised.crop import canonical_crop, from_crop
from ..supervised.model import PlacementNet, dihedral, undo_dihedral
from ..supervised.policy import load_placement_net
from .actor import save_actor_run
from .labels import LabelSet, label_actions

__all__ = [
    "CHOICE_LOSSES",
    "CHOICE_TARGETS",
    "METRIC_VIEWS",
    "ChoiceData",
    "ChooserRecipe",
    "ChooserTrainResult",
    "check_targets",
    "choice_data",
    "choice_metrics",
    "listwise_loss",
    "OutlineChecks",
    "outline_checks",
    "train_chooser",
    "train_chooser_command",
    "with_chooser",
]

#: What the chooser learns of each view's hypotheses (``ChooserRecipe.target``): the env's
#: success on the true object (``"complete"``), the robust success there (``"robust"``), or
#: the outline check's choice among them (``"check"``: :func:`check_targets`).
CHOICE_TARGETS = ("complete", "robust", "check")
#: The chooser's losses (``ChooserRecipe.loss``): :func:`listwise_loss` over each view's
#: hypotheses, binary cross-entropy of every hypothesis against its target, their sum, or
#: (``"views"``) the listwise loss over each view's hypotheses plus the same over all the
#: hypotheses of an image's views together, so that logits of different views compare
#: (the dihedral views choose the largest among all of them).
CHOICE_LOSSES = ("listwise", "bce", "both", "views")
#: The run-time views that :func:`choice_metrics` also reports (``SupervisedAgent(views=4)``,
#: :data:`agents.scorer.actor.ACTOR_VIEWS`).
METRIC_VIEWS = 4


@dataclass(frozen=True)
class ChooserRecipe:
    """The ``chooser.yml`` block."""

    labels: str = "data/chooser_labels.npz"  # fresh images: never the actor's label set
    radius: int = 3  # the chooser's patch radius (crop pixels)
    views: int = 8  # dihedral views of every image in the data
    target: str = "complete"  # one of CHOICE_TARGETS
    loss: str = "listwise"  # one of CHOICE_LOSSES
    context: bool = True  # the chooser sees the trunk's features (False: its patches alone)
    steps: int = 3000
    batch: int = 256  # image views per step
    lr: float = 1e-3
    weight_decay: float = 1e-4
    held_out: float = 0.1  # share of the images kept out of training (the log's metrics)
    eval_every: int = 500

    def __post_init__(self):
        if self.target not in CHOICE_TARGETS:
            raise ValueError(f"target must be one of {CHOICE_TARGETS}, got {self.target!r}")
        if self.loss not in CHOICE_LOSSES:
            raise ValueError(f"loss must be one of {CHOICE_LOSSES}, got {self.loss!r}")
        # the recipes' one check of their numbers (weight_decay and held_out may be 0 there)
        positive = ("radius", "views", "steps", "batch", "eval_every", "lr")
        check_recipe_numbers(self, positive=positive)
        if self.views > 8:
            raise ValueError(f"views must be in 1..8 (the square's symmetries), got {self.views}")
        if not isinstance(self.labels, str):
            raise ValueError(f"labels must be the path of a label set, got {self.labels!r}")
        if not isinstance(self.context, bool):
            raise ValueError(f"context must be true or false, got {self.context!r}")
        if not (isinstance(self.held_out, float) and 0.0 < self.held_out < 1.0):
            raise ValueError(f"held_out must be a fraction in (0, 1), got {self.held_out!r}")
        if self.target == "check" and self.loss == "views":
            # the views loss's second term would share each view's one-hot over the image's
            # views, not follow the check's choice among all of them
            raise ValueError(
                "target 'check' takes the loss 'listwise', 'bce' or 'both', not 'views'"
            )


class ChoiceData(NamedTuple):
    """The frozen actor's hypotheses on ``N`` images under ``V`` views, ``K`` each, as the
    chooser sees them, and their exact labels."""

    inputs: torch.Tensor  # (N, V, K, 3, D) HypothesisChooser.inputs of every finger
    features: torch.Tensor  # (N, V, F) the trunk's features of every view
    scale: torch.Tensor  # (N,) the crops' half-sizes (action frame)
    own: torch.Tensor  # (N, V, K) the actor's own logits
    complete: torch.Tensor  # (N, V, K) bool, the env's success on the true object
    robust: torch.Tensor  # (N, V, K) float, robust success at the label set's sigma
    # the outline check's scores (choice_data(check=True); else None): robust success and
    # Exp. (5) margin (metres) on the outline perceived from the image; -1 and -inf on an
    # image where it perceives none
    check_robust: torch.Tensor | None = None  # (N, V, K) float32
    check_margin: torch.Tensor | None = None  # (N, V, K) float64, metres


class ChooserTrainResult(NamedTuple):
    net: PlacementNet  # the actor with its chooser
    metrics: dict  # held-out choice rates (choice_metrics)
    curve: list  # held-out metrics during training
    seconds: float  # training
    data_seconds: float  # hypotheses and labels
    before: dict  # the same held-out rates with the actor's own logits, before training


def with_chooser(actor: PlacementNet, radius: int, context: bool = True) -> PlacementNet:
    """A copy of ``actor`` (its weights kept) with an untrained chooser of patch radius
    ``radius`` (``context``: whether it sees the trunk's features); every weight but the
    chooser's is frozen.

    >>> net = with_chooser(PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True), 2)
    >>> net.config["choose"], [n for n, p in net.named_parameters() if p.requires_grad][0]
    (2, 'chooser.finger.0.weight')
    """
    cfg = {k: v for k, v in actor.config.items() if k not in ("choose", "choose_context")}
    net = PlacementNet(**cfg, choose=radius, choose_context=context)
    missing, unexpected = net.load_state_dict(
        {k: v for k, v in actor.state_dict().items() if not k.startswith("chooser.")},
        strict=False,
    )
    if unexpected or any(not k.startswith("chooser.") for k in missing):
        raise ValueError(f"actor weights do not fit: missing {missing}, unexpected {unexpected}")
    for name, p in net.named_parameters():
        p.requires_grad_(name.startswith("chooser."))
    net.extra = dict(getattr(actor, "extra", {}))
    return net


@torch.no_grad()
def choice_data(
    net: PlacementNet, labels: LabelSet, views: int, chunk: int = 250, check: bool = False
) -> ChoiceData:
    """:class:`ChoiceData` of ``net`` (with a chooser, whose :meth:`inputs` it uses; frozen)
    on every image of ``labels``, under its crop's symmetries ``0 .. views - 1``, in
    chunks of ``chunk`` images. Each hypothesis is labelled as it would be played: mapped
    back to the action frame with the net's stored inflation (``net.extra["inflate"]``, as
    :class:`~agents.supervised.policy.SupervisedAgent` applies it) and clipped.

    ``check``: also the outline check's scores of every hypothesis
    (:func:`agents.scorer.checked.judge_outline` at the check's defaults, 2 mm on 16 draws,
    and the Exp. (5) margin), on the outline that the depth oracle's perception sees in the
    label set's uint8 image (the env's observation, dropouts read as table) through the
    image's own camera. It never reads the true object."""
    from analytic import ConvexShape

    if net.chooser is None:
        raise ValueError("choice_data needs a net with a chooser (with_chooser)")
    for key, v, hi in (("views", views, 8), ("chunk", chunk, None)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1 or (hi and v > hi):
            raise ValueError(f"{key} must be an int >= 1{' and <= 8' if hi else ''}, got {v!r}")
    inflate = float(getattr(net, "extra", {}).get("inflate", 0.0))
    net = net.eval()
    n, k = len(labels), net.config["hypotheses"]
    imgs = torch.from_numpy(labels.images).float()[:, None] / 255.0
    inputs, feats, own, actions, scales = [], [], [], [], []
    for lo in range(0, n, chunk):
        crops, c, s = canonical_crop(imgs[lo : lo + chunk])
        b = len(crops)
        per = ([], [], [], [])
        for v in range(views):
            cv = dihedral(crops, crops.new_zeros(b, 0, 2), v)[0]
            fingers, logits, f = net.before_choice(cv, s)
            per[0].append(net.chooser.inputs(cv, fingers, s))
            per[1].append(f)
            per[2].append(logits)
            back = undo_dihedral(fingers, v).reshape(b, 3 * k, 2) * (1.0 + inflate)
            back = from_crop(back, c, s)
            per[3].append(back.reshape(b, k, 6).clamp(-1.0, 1.0))
        for out, p in zip((inputs, feats, own, actions), per):
            out.append(torch.stack(p, 1))
        scales.append(s)
    act = torch.cat(actions).numpy()  # (N, V, K, 6) action frame
    radius = labels.meta.get("finger_radius_m", 0.005)
    sigma, samples = labels.meta.get("sigma_m", 0.001), labels.meta.get("samples", 32)
    rob = np.zeros((n, views * k), np.float32)
    comp = np.zeros((n, views * k), bool)
    for i in range(n):
        shape = ConvexShape(labels.polygon(i), finger_radius=radius)
        rob[i], comp[i] = label_actions(
            shape,
            labels.poses[i],
            labels.camera(i),
            act[i].reshape(-1, 6),
            sigma_m=sigma,
            samples=samples,
            seed=i,
        )
    checked = outline_checks(labels, act.reshape(n, views * k, 6), radius) if check else None
    # check_margin is float64: margins that differ below float32's precision keep their order
    return ChoiceData(
        torch.cat(inputs),
        torch.cat(feats),
        torch.cat(scales),
        torch.cat(own),
        torch.from_numpy(comp).view(n, views, k),
        torch.from_numpy(rob).view(n, views, k),
        *(() if checked is None else (torch.from_numpy(c).view(n, views, k) for c in checked)),
    )


class OutlineChecks(NamedTuple):
    """:func:`outline_checks`' scores of ``M`` actions on each of ``N`` images."""

    robust: np.ndarray  # (N, M) float32, the check's robust success (-1: no outline)
    margin: np.ndarray  # (N, M) float64, the perceived Exp. (5) margin, metres (-inf: none)


def outline_checks(labels: LabelSet, actions: np.ndarray, finger_radius_m: float) -> OutlineChecks:
    """The outline check's robust success and Exp. (5) margin (metres) of ``actions (N, M,
    6)`` (action frame) on every image of ``labels``: the
    outline that :class:`~agents.oracle.OracleAgent`'s perception (its defaults, as the
    checked agents') sees in the uint8 image, through the image's camera, with fingers of
    ``finger_radius_m``. An image where it perceives no outline gets robust -1 and margin
    -inf on every action, so that :func:`check_pick` falls to the scores there."""
    from ..oracle import OracleAgent
    from .checked import NoOutlineError, judge_outline

    a = np.asarray(actions, dtype=np.float32)
    if a.ndim != 3 or a.shape[0] != len(labels) or a.shape[2] != 6:
        raise ValueError(f"actions must be ({len(labels)}, M, 6), got shape {a.shape}")
    perception = OracleAgent()
    rob = np.full(a.shape[:2], -1.0, np.float32)
    margin = np.full(a.shape[:2], -np.inf, np.float64)
    for i in range(len(labels)):
        info = {"camera": labels.camera(i), "finger_radius_m": float(finger_radius_m)}
        try:
            j = judge_outline(perception, a[i], labels.images[i][..., None], info)
        except NoOutlineError:
            continue
        rob[i], margin[i] = j.robust, j.margin
    return OutlineChecks(rob, margin)


def check_targets(data: ChoiceData, together: int = 1) -> torch.Tensor:
    """``(N, V, K)`` float: 1 on the hypothesis the outline check chooses
    (:func:`~agents.scorer.checked.check_pick`: the highest perceived robust success, ties to
    the larger perceived margin, then to the actor's own logit) among each set of
    ``together`` consecutive views' hypotheses (1: each view's own ``K``; it must divide the
    views), 0 elsewhere. Where the check perceives no outline it takes the actor's own choice,
    and where no hypothesis cages the outline the largest perceived margin, as the checked
    agents do; those views get their one-hot too. ``data`` must hold the check's scores
    (``choice_data(check=True)``).

    >>> r = torch.tensor([[[0.5, 1.0], [1.0, 1.0]]])            # 1 image, 2 views, K = 2
    >>> m = torch.tensor([[[0.0, 1e-3], [2e-3, 1e-3]]])
    >>> d = ChoiceData(*([None] * 3), torch.zeros(1, 2, 2), None, None, r, m)
    >>> check_targets(d).tolist(), check_targets(d, together=2).tolist()
    ([[[0.0, 1.0], [1.0, 0.0]]], [[[0.0, 0.0], [1.0, 0.0]]])
    """
    from .checked import check_pick

    if data.check_robust is None or data.check_margin is None:
        raise ValueError("check_targets needs the check's scores: choice_data(check=True)")
    n, v, k = data.own.shape
    ok = isinstance(together, int) and not isinstance(together, bool)
    if not (ok and 1 <= together <= v and v % together == 0):
        raise ValueError(f"together must be an int that divides the {v} views, got {together!r}")
    groups = v // together
    rob, mar, own = (
        t.reshape(n, groups, together * k).numpy()
        for t in (data.check_robust, data.check_margin, data.own)
    )
    out = np.zeros((n, groups, together * k), np.float32)
    for i in range(n):
        for g in range(groups):
            out[i, g, check_pick(rob[i, g], mar[i, g], own[i, g])] = 1.0
    return torch.from_numpy(out).view(n, v, k)


def listwise_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Cross-entropy of ``softmax(logits (..., K))`` against ``target (..., K) >= 0`` shared
    out in proportion (``target / target.sum()``), mean over the sets whose targets are not
    all equal (on the others there is nothing to choose); 0 when there are none.

    >>> lg = torch.tensor([[0.0, 0.0], [3.0, 1.0]])
    >>> y = torch.tensor([[1.0, 0.0], [1.0, 1.0]])   # the second set has nothing to choose
    >>> round(float(listwise_loss(lg, y)), 4)          # -log(1/2)
    0.6931
    """
    share = target / target.sum(-1, keepdim=True).clamp_min(1e-12)
    ce = -(share * F.log_softmax(logits, -1)).sum(-1)
    differ = target.amax(-1) > target.amin(-1)
    return (ce * differ).sum() / differ.sum().clamp_min(1)


def choice_metrics(logits: torch.Tensor, data: ChoiceData, idx: torch.Tensor) -> dict:
    """On images ``idx`` (every view): how often the hypothesis of largest ``logits (N, V,
    K)`` cages (``chooser``), the actor's own logits' choice does (``own``), any does
    (``best``), the same three on view 0 alone (what one view at run time sees) and, when
    there are that many views, on views ``0 .. METRIC_VIEWS - 1`` chosen among together (the
    largest of their ``METRIC_VIEWS K`` logits, as the dihedral views choose at run time).
    When ``data`` holds the outline check's scores, also how often the check's own choice
    cages (``check``, ``check_view0``, ``check_views4``: :func:`check_targets`) and how often
    ``logits`` choose the hypothesis the check chooses in a view (``check_agree``).

    >>> d = ChoiceData(*([None] * 4), torch.tensor([[[False, True]]]), None)
    >>> choice_metrics(torch.tensor([[[0.0, 1.0]]]), d._replace(own=torch.zeros(1, 1, 2)),
    ...                torch.tensor([0]))["chooser"]
    1.0
    """
    comp = data.complete[idx].float()

    def picked(lg):
        return comp.gather(-1, lg[idx].argmax(-1, keepdim=True))[..., 0]

    ch, own = picked(logits), picked(data.own)
    best = comp.amax(-1)
    out = dict(chooser=ch.mean(), own=own.mean(), best=best.mean())
    out.update(
        chooser_view0=ch[:, 0].mean(), own_view0=own[:, 0].mean(), best_view0=best[:, 0].mean()
    )
    checked = data.check_robust is not None
    if checked:  # the outline check's own choice, which the check target imitates
        one = check_targets(data)[idx]
        hit = (comp * one).amax(-1)
        agree = one.gather(-1, logits[idx].argmax(-1, keepdim=True))[..., 0]
        out.update(check=hit.mean(), check_view0=hit[:, 0].mean(), check_agree=agree.mean())
    w = METRIC_VIEWS
    if comp.shape[1] >= w:
        flat = comp[:, :w].flatten(1)  # (n, w K)

        def together(lg):
            return flat.gather(1, lg[idx][:, :w].flatten(1).argmax(1, keepdim=True))[:, 0]

        out[f"chooser_views{w}"] = together(logits).mean()
        out[f"own_views{w}"] = together(data.own).mean()
        out[f"best_views{w}"] = flat.amax(1).mean()
        if checked and comp.shape[1] % w == 0:
            pick = check_targets(data, together=w)[idx][:, :w].flatten(1)
            out[f"check_views{w}"] = (flat * pick).amax(1).mean()
    return {k: round(float(v), 4) for k, v in out.items()}


def train_chooser(
    actor: PlacementNet,
    recipe: ChooserRecipe,
    labels: LabelSet,
    *,
    seed: int = 0,
    device: str = "auto",
    progress: bool = True,
) -> ChooserTrainResult:
    """Train a chooser for the frozen ``actor`` on ``labels``' images (see the module)."""
    from .train import resolve_device

    if actor.config.get("hypotheses", 1) < 2 or not actor.config.get("crop"):
        raise ValueError("the chooser needs a crop actor with several hypotheses")
    n = len(labels)
    n_train = n - max(1, int(round(n * recipe.held_out)))
    if n_train < 1:
        raise ValueError(f"{n} images leave none to train on at held_out={recipe.held_out}")
    torch.manual_seed(seed)
    net = with_chooser(actor, recipe.radius, recipe.context)
    t0 = time.perf_counter()
    data = choice_data(net, labels, recipe.views, check=recipe.target == "check")
    data_seconds = time.perf_counter() - t0
    val = torch.arange(n_train, n)
    if recipe.target == "check":  # one-hot on the check's choice in each view
        target = check_targets(data)
    else:
        target = data.complete.float() if recipe.target == "complete" else data.robust
    before = choice_metrics(data.own, data, val)
    if progress:
        print(
            f"  data: {n} images x {recipe.views} views x {data.own.shape[-1]} hypotheses "
            f"in {data_seconds:.0f} s; a cage {data.complete.float().mean():.3f} of them; "
            f"held out {before}",
            flush=True,
        )
    dev = resolve_device(device)
    ch = net.chooser.to(dev).train()
    x, f, s, own, y = (
        t.to(dev) for t in (data.inputs, data.features, data.scale, data.own, target)
    )
    opt = torch.optim.AdamW(ch.parameters(), lr=recipe.lr, weight_decay=recipe.weight_decay)
    sched = torch.optim.lr_scheduler.OneCycleLR(
        opt, max_lr=recipe.lr, total_steps=recipe.steps, pct_start=0.05
    )
    gen = torch.Generator().manual_seed(seed)
    views = recipe.views

    def logits_of(img: torch.Tensor) -> torch.Tensor:  # (M,) images -> (M, V, K)
        m = len(img)
        xi = x[img].flatten(0, 1)
        fi = f[img].flatten(0, 1)
        si = s[img].repeat_interleave(views)
        return ch.score(xi, fi, si, own[img].flatten(0, 1)).view(m, views, -1)

    curve, t1 = [], time.perf_counter()
    for step in range(recipe.steps):
        img = torch.randint(n_train, (recipe.batch,), generator=gen).to(dev)
        if recipe.loss == "views":  # every view of each image: (B, V, K)
            lg, yb = logits_of(img), y[img]
            loss = listwise_loss(lg, yb) + listwise_loss(lg.flatten(1), yb.flatten(1))
        else:
            v = torch.randint(views, (recipe.batch,), generator=gen).to(dev)
            lg = ch.score(x[img, v], f[img, v], s[img], own[img, v])
            yb = y[img, v]
            loss = listwise_loss(lg, yb) if recipe.loss != "bce" else 0.0
            if recipe.loss != "listwise":
                loss = loss + F.binary_cross_entropy_with_logits(lg, yb)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if (step + 1) % recipe.eval_every == 0 or step + 1 == recipe.steps:
            with torch.no_grad():
                ch.eval()
                held = logits_of(val.to(dev)).cpu()
                ch.train()
            full = torch.zeros_like(data.own)
            full[val] = held
            m = choice_metrics(full, data, val)
            curve.append(
                dict(
                    step=step + 1,
                    seconds=round(time.perf_counter() - t1, 1),
                    loss=round(float(loss.detach()), 5),
                    **m,
                )
            )
            if progress:
                print(f"  step {step + 1}: loss {curve[-1]['loss']:.4f}, held out {m}", flush=True)
    seconds = time.perf_counter() - t1
    net = net.cpu().eval()
    for p in net.parameters():
        p.requires_grad_(True)
    metrics = {k: v for k, v in curve[-1].items() if k not in ("step", "seconds", "loss")}
    return ChooserTrainResult(net, metrics, curve, seconds, data_seconds, before)


def train_chooser_command(
    recipe: ChooserRecipe, *, seed: int, device: str, out: Path, actor: str | None
) -> ChooserTrainResult:
    """``--model chooser`` of :mod:`agents.scorer.train`: ``actor`` (default
    ``models/actor/seed<k>.pt``) with a chooser, to ``out/actor.pt``."""
    ap = Path(actor) if actor else ROOT / "models" / "actor" / f"seed{seed}.pt"
    net = load_placement_net(ap)
    lp = Path(recipe.labels)
    labels = LabelSet.load(lp if lp.is_absolute() else ROOT / lp)
    res = train_chooser(net, recipe, labels, seed=seed, device=device)
    extra = dict(
        getattr(net, "extra", {}),
        chooser=dict(actor=str(ap), seed=seed, seconds=round(res.seconds, 1)),
    )
    save_actor_run(
        out,
        res.net,
        extra,
        dict(
            recipe=asdict(recipe),
            seed=seed,
            actor=str(ap),
            actor_digest=weights_digest(net),
            labels_digest=labels.digest(),
            train_seconds=round(res.seconds, 1),
            data_seconds=round(res.data_seconds, 1),
            metrics=res.metrics,
            before=res.before,  # the actor's own logits on the same held-out images
            curve=res.curve,
        ),
    )
    print(
        f"chooser: {res.seconds:.0f} s training (+ {res.data_seconds:.0f} s data) -> "
        f"{out / 'actor.pt'}; held out {res.metrics}"
    )
    return res
